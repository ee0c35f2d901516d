//! Failures of one rank of two (`mpirun -n 2`): a rank killed mid-run, and
//! a NaN that appears on rank 1 only.

use super::ic_file::{file_scene, Ic, ID0};
use super::support::*;
use std::path::Path;
use std::time::{Duration, Instant};

/// A drift of 4000 random particles in steps of 0.01 to `end`.
fn drift_scene(dir: &Path, end: f64) -> std::path::PathBuf {
    let ic = dir.join("ic.hdf5");
    let mut f = Ic::random(4000, 31);
    let v: Vec<f64> = (0..12000).map(|i| 0.1 * ((i % 5) as f64 - 2.0)).collect();
    f.set("Velocities", vec![4000, 3], v);
    f.set("InternalEnergy", vec![4000], vec![1.0; 4000]);
    f.write(&ic);
    let text = file_scene(&ic, &format!("\n[time]\nend = {end}\nmax_dt = 0.01\n"));
    scene(dir, &text)
}

/// The processes whose command line holds `marker`, with their
/// `PMI_RANK` (None for mpirun and hydra's proxy).
fn processes_with(marker: &str) -> Vec<(u32, Option<String>)> {
    let mut found = Vec::new();
    for e in std::fs::read_dir("/proc").unwrap().filter_map(|e| e.ok()) {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(cmd) = std::fs::read(e.path().join("cmdline")) else {
            continue;
        };
        if !String::from_utf8_lossy(&cmd).contains(marker) {
            continue;
        }
        let env = std::fs::read(e.path().join("environ")).unwrap_or_default();
        let rank = env
            .split(|&b| b == 0)
            .filter_map(|v| std::str::from_utf8(v).ok())
            .find_map(|v| v.strip_prefix("PMI_RANK=").map(str::to_string));
        found.push((pid, rank));
    }
    found
}

#[test]
fn rank_killed_mid_run_stops_the_others_without_a_hang() {
    let d = super::scratch("killed_rank");
    let s = drift_scene(&d, 1000.0);
    let out = d.join("out");
    let args = ["run", s.to_str().unwrap(), "--out", out.to_str().unwrap()];
    let child = spawn(command(&args, 2, &[]));
    // Mid-run: a few rows of diagnostics.csv written.
    let marker = out.to_str().unwrap().to_string();
    let deadline = Instant::now() + TIMEOUT;
    let (victim, pids) = loop {
        let rows =
            std::fs::read_to_string(out.join("diagnostics.csv")).map_or(0, |t| t.lines().count());
        let ranks = processes_with(&marker);
        let rank1 = ranks.iter().find(|(_, r)| r.as_deref() == Some("1"));
        if let (true, Some((pid, _))) = (rows >= 4, rank1) {
            let pids: Vec<u32> = ranks
                .iter()
                .filter(|(_, r)| r.is_some())
                .map(|(p, _)| *p)
                .collect();
            break (*pid, pids);
        }
        assert!(Instant::now() < deadline, "the run never got going");
        std::thread::sleep(Duration::from_millis(100));
    };
    let killed = std::process::Command::new("kill")
        .args(["-KILL", &victim.to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    // The other rank stops, with mpirun, well before the deadline: a hang
    // fails in `wait`.
    let o = wait(child, Duration::from_secs(120));
    assert!(!o.status.success());
    let text = format!("{}{}", String::from_utf8_lossy(&o.stdout), stderr(&o));
    // mpiexec (MPICH's hydra) SIGKILLs the other ranks and reports once,
    // naming a process of the run and the signal: the killed one, or the
    // rank it SIGKILLed after it when hydra sees that one end first (seen
    // once on a loaded machine: the report named rank 0's PID).
    assert_eq!(text.matches("BAD TERMINATION").count(), 1, "{text}");
    assert_names(&text, &["signal 9"]);
    assert!(
        pids.iter().any(|p| text.contains(&format!("PID {p} "))),
        "no PID of the run ({pids:?}, killed {victim}) in: {text}"
    );
    assert!(!text.contains("panicked"), "{text}");
    let left = processes_with(&marker);
    assert!(left.is_empty(), "still running: {left:?}");
    // What was written is whole: rows of the header's columns (but the
    // last, which a SIGKILL can cut between two pages of its write; a
    // restart cuts the rows back to its checkpoint), no temporary file.
    let csv = std::fs::read_to_string(out.join("diagnostics.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    let n = lines[0].split(',').count();
    for l in &lines[..lines.len() - 1] {
        assert_eq!(l.split(',').count(), n, "{l}");
    }
    let partial: Vec<String> = listing(&out)
        .into_iter()
        .filter(|n| n.ends_with(".partial"))
        .collect();
    assert!(partial.is_empty(), "{partial:?}");
}

#[test]
fn nan_on_rank_1_stops_every_rank_with_one_message() {
    let d = super::scratch("nan_rank1");
    let ic = d.join("ic.hdf5");
    let mut f = Ic::random(4000, 32);
    f.set("InternalEnergy", vec![4000], vec![1.0; 4000]);
    f.write(&ic);
    let s = scene(&d, &file_scene(&ic, "\n[hydro]\n\n[time]\nend = 0.05\n"));
    let out = d.join("out");
    let args = ["run", s.to_str().unwrap(), "--out", out.to_str().unwrap()];
    // CONSPH_FAULT=nan_force:1: in step 2, rank 1 gives one of its
    // particles a NaN acceleration, which the kick makes a NaN velocity.
    let o = run_env(&args, 2, &[("CONSPH_FAULT", "nan_force:1")]);
    let line = error_line(&o).replace(d.to_str().unwrap(), "DIR");
    assert_names(
        &line,
        &["rank 1", "step 2", "DIR/out/snapshot_emergency.hdf5"],
    );
    // The acceleration itself, or the velocity the kick made of it (when
    // the particle's step ended), of one particle of the file.
    assert!(
        line.contains("non-finite Acceleration") || line.contains("non-finite Velocities"),
        "{line}"
    );
    let id: u64 = line
        .split("particle ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|i| i.parse().ok())
        .unwrap_or_else(|| panic!("no particle ID in: {line}"));
    assert!((ID0..ID0 + 4000).contains(&id), "{line}");
    // The emergency snapshot holds every particle, with the NaN velocity
    // (if the kick made one) on that particle only.
    let f = hdf5::File::open(out.join("snapshot_emergency.hdf5")).unwrap();
    let v = f
        .dataset("PartType0/Velocities")
        .unwrap()
        .read_raw::<f64>()
        .unwrap();
    let ids = f
        .dataset("PartType0/ParticleIDs")
        .unwrap()
        .read_raw::<u64>()
        .unwrap();
    assert_eq!(ids.len(), 4000);
    let bad: Vec<u64> = (0..ids.len())
        .filter(|&i| v[3 * i..3 * i + 3].iter().any(|x| x.is_nan()))
        .map(|i| ids[i])
        .collect();
    assert!(bad.is_empty() || bad == [id], "NaN velocities of {bad:?}");
}
