//! Hard inputs: each is handled correctly or refused with a message that
//! names the problem (file, line or key, particle IDs), a non-zero exit and
//! no output written; never a panic or a hang.

mod common;
use common::*;
use std::path::Path;

/// Runs a scene expecting refusal; returns stderr with `dir` replaced by
/// `DIR` (so that digits of the temporary path never match an ID). No
/// output folder may appear.
fn refused(dir: &Path, scene_text: &str, extra: &[&str]) -> String {
    let s = scene(dir, scene_text);
    let out = dir.join("out");
    let mut args = vec!["run", s.to_str().unwrap(), "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = run(&args);
    let err = stderr(&o);
    assert!(!o.status.success(), "expected failure, got success: {err}");
    assert_eq!(o.status.code(), Some(1), "exit code; stderr: {err}");
    assert!(!err.contains("panicked"), "panic: {err}");
    assert!(!out.exists(), "output written despite the error");
    err.replace(dir.to_str().unwrap(), "DIR")
}

#[test]
fn misspelt_key_names_file_line_and_accepted_keys() {
    let d = scratch("misspelt");
    let text = small_scene("random", 2000, 100).replace("kernel =", "kernal =");
    let e = refused(&d, &text, &[]);
    assert!(e.contains("scene.toml"), "{e}");
    assert!(e.contains("scene.toml:10:"), "{e}");
    assert!(e.contains("kernal") && e.contains("`kernel`"), "{e}");
}

#[test]
fn wrong_type_names_line() {
    let d = scratch("wrongtype");
    let text =
        small_scene("random", 2000, 100).replace("n_particles = 2000", "n_particles = \"many\"");
    let e = refused(&d, &text, &[]);
    assert!(
        e.contains("scene.toml:6:") && e.contains("invalid type"),
        "{e}"
    );
}

#[test]
fn unknown_generator_lists_the_accepted_ones() {
    let d = scratch("generator");
    let e = refused(&d, &small_scene("sobol", 2000, 100), &[]);
    assert!(e.contains("sobol") && e.contains("halton"), "{e}");
}

#[test]
fn bad_override_is_blamed() {
    let d = scratch("override");
    let e = refused(
        &d,
        &small_scene("random", 2000, 100),
        &["--set", "sph.kernel=gauss"],
    );
    assert!(
        e.contains("--set sph.kernel=gauss") && e.contains("wendland_c4"),
        "{e}"
    );
    let e = refused(&d, &small_scene("random", 2000, 100), &["--set", "sph"]);
    assert!(e.contains("section.key=value"), "{e}");
}

#[test]
fn fewer_particles_than_neighbours_refused() {
    let d = scratch("fewparticles");
    let e = refused(&d, &small_scene("random", 50, 100), &[]);
    assert!(
        e.contains("N = 50") && e.contains("sph.neighbours.n"),
        "{e}"
    );
    assert!(e.contains("scene.toml:14:"), "{e}");
    // Periodic: a kernel may reach at most half the box.
    let e = refused(&d, &small_scene("random", 300, 200), &[]);
    assert!(e.contains("half"), "{e}");
}

#[test]
fn too_few_neighbours_for_the_kernel_refused() {
    let d = scratch("lown");
    let e = refused(&d, &small_scene("random", 2000, 40), &[]);
    assert!(
        e.contains("self-contribution") && e.contains("n ≥ 62"),
        "{e}"
    );
}

#[test]
fn missing_ic_file_refused() {
    let d = scratch("missingic");
    let text = "[initial_conditions]\ngenerator = \"file\"\nfile = \"nowhere.hdf5\"\n";
    let e = refused(&d, text, &[]);
    assert!(
        e.contains("nowhere.hdf5") && e.contains("no such file"),
        "{e}"
    );
}

fn file_scene(ic: &Path) -> String {
    format!(
        "[initial_conditions]\ngenerator = \"file\"\nfile = \"{}\"\n\n[sph.neighbours]\nn = 100\n",
        ic.display()
    )
}

#[test]
fn nan_coordinates_refused_with_ids() {
    let d = scratch("nan");
    let mut pos = random_positions(1000, 4);
    pos[10][1] = f64::NAN;
    let ic = d.join("ic.hdf5");
    write_ic(&ic, &pos, &vec![1e-3; 1000], Some(1.0));
    let e = refused(&d, &file_scene(&ic), &[]);
    // The 11th particle, ID 11, and no other.
    assert!(
        e.contains("1 particle with non-finite (NaN or infinite) coordinates (IDs 11)\n"),
        "{e}"
    );
}

#[test]
fn zero_and_negative_masses_refused_with_ids() {
    let d = scratch("mass");
    let pos = random_positions(1000, 5);
    let mut mass = vec![1e-3; 1000];
    mass[4] = 0.0;
    mass[7] = -1.0;
    let ic = d.join("ic.hdf5");
    write_ic(&ic, &pos, &mass, Some(1.0));
    let e = refused(&d, &file_scene(&ic), &[]);
    assert!(e.contains("mass") && e.contains("5, 8"), "{e}");
}

#[test]
fn coincident_particles_refused_with_ids() {
    let d = scratch("coincident");
    let mut pos = random_positions(1000, 6);
    pos[20] = pos[500];
    pos[21] = pos[500];
    let ic = d.join("ic.hdf5");
    write_ic(&ic, &pos, &vec![1e-3; 1000], Some(1.0));
    let e = refused(&d, &file_scene(&ic), &[]);
    // IDs 21, 22 and 501 share a position: three pairs, each named.
    assert!(
        e.contains("3 particles with exactly the same position as another, in 3 pair(s) (IDs "),
        "{e}"
    );
    for (a, b) in [(21, 22), (21, 501), (22, 501)] {
        assert!(
            e.contains(&format!("{a} and {b}")) || e.contains(&format!("{b} and {a}")),
            "pair {a}, {b} not named: {e}"
        );
    }
}

#[test]
fn periodic_file_without_box_refused() {
    let d = scratch("nobox");
    let pos = random_positions(1000, 7);
    let ic = d.join("ic.hdf5");
    write_ic(&ic, &pos, &vec![1e-3; 1000], None);
    let e = refused(&d, &file_scene(&ic), &[]);
    assert!(e.contains("BoxSize"), "{e}");
}

#[test]
fn far_particle_in_open_box_runs() {
    let d = scratch("far");
    let mut pos = random_positions(2000, 8);
    pos.push([50.0, 50.0, 50.0]);
    let ic = d.join("ic.hdf5");
    write_ic(&ic, &pos, &vec![1e-3; 2001], None);
    let text = file_scene(&ic) + "\n";
    let s = scene(&d, &text);
    let out = d.join("out");
    let o = run(&[
        "run",
        s.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--set",
        "initial_conditions.boundary=open",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let snap = out.join("snapshot_0000.hdf5");
    let ids = read_u64(&snap, "PartType0/ParticleIDs");
    let h = read_f64(&snap, "PartType0/SmoothingLength");
    let x = read_f64(&snap, "PartType0/Coordinates");
    let far = ids.iter().position(|&i| i == 2001).unwrap();
    let hf = h[far];
    assert!(hf.is_finite(), "H of the far particle {hf}");
    // Its kernel must reach the cloud: its nearest neighbour (≈ √3 · 49 =
    // 84.9 away) and at least n = 100 neighbours. Measured: H = 111.56,
    // nearest 84.92, all 2000 within H (the cloud spans 84.9–86.6, where
    // W(r/H ≈ 0.77) is small, so the mass-weighted n needs them all).
    let xf = [x[3 * far], x[3 * far + 1], x[3 * far + 2]];
    let mut dist: Vec<f64> = (0..ids.len())
        .filter(|&i| i != far)
        .map(|i| {
            (0..3)
                .map(|k| (x[3 * i + k] - xf[k]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .collect();
    dist.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let within = dist.iter().filter(|&&r| r < hf).count();
    assert!(
        hf > dist[0],
        "H = {hf} of the far particle does not reach its nearest neighbour at {}",
        dist[0]
    );
    assert!(
        within >= 100,
        "H = {hf} of the far particle reaches only {within} neighbours (n = 100)"
    );
    // Bounded, too: measured 111.56.
    assert!(hf < 1.5 * 111.56, "H = {hf} of the far particle");
}

#[test]
fn unreadable_ic_file_refused() {
    let d = scratch("garbage");
    let ic = d.join("ic.hdf5");
    std::fs::write(&ic, b"not an hdf5 file").unwrap();
    let e = refused(&d, &file_scene(&ic), &[]);
    assert!(e.contains("ic.hdf5") && e.contains("HDF5"), "{e}");
}

#[test]
fn particle_number_that_contradicts_the_file_refused() {
    let d = scratch("mismatch");
    let ic = d.join("ic.hdf5");
    write_ic(
        &ic,
        &random_positions(1000, 9),
        &vec![1e-3; 1000],
        Some(1.0),
    );
    let text = file_scene(&ic).replace(
        "generator = \"file\"",
        "generator = \"file\"\nn_particles = 999",
    );
    let e = refused(&d, &text, &[]);
    assert!(
        e.contains("999") && e.contains("1000") && e.contains("scene.toml:3:"),
        "{e}"
    );
}
