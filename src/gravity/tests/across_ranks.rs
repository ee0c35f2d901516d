//! `tree_field` and `direct_field` across two ranks with active flags
//! (run under `mpirun -n 2` by the test itself).

use super::*;

/// `tree_field` and `direct_field` with flags across ranks: rank r keeps
/// the particles i ≡ r (mod ranks) of a Plummer set; on rank 0 one
/// particle in ten is active, on the others none (a rank without targets
/// still takes part in every collective). The active fields match direct
/// summation, masked direct summation matches the unmasked one to the bit,
/// and inactive entries are zero. A process can initialise MPI once, and
/// the point is two ranks, so the test runs itself under `mpirun -n 2`
/// (this test binary, this test only, `CONSPH_TEST_MPI_RANKS` set in the
/// ranks, which then run [`tree_field_across_ranks_on_each_rank`]), with a
/// deadline, and checks that both ranks ran it and passed.
#[test]
fn tree_field_across_ranks_with_active_flags() {
    if std::env::var_os("CONSPH_TEST_MPI_RANKS").is_some() {
        tree_field_across_ranks_on_each_rank();
        return;
    }
    use std::io::Read;
    use std::os::unix::process::CommandExt;
    use std::process::{Command, Stdio};
    use std::time::{Duration, Instant};
    let name = "gravity::tests::across_ranks::tree_field_across_ranks_with_active_flags";
    let mut c = Command::new("mpirun");
    c.args(["-n", "2"])
        .arg(std::env::current_exe().expect("the test binary"))
        .args(["--exact", name, "--nocapture", "--test-threads", "1"])
        .env("CONSPH_TEST_MPI_RANKS", "2")
        .env("RAYON_NUM_THREADS", "1")
        .process_group(0)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let mut child = c
        .spawn()
        .expect("cannot start mpirun (scripts/setup installs mpich)");
    let (mut so, mut se) = (child.stdout.take().unwrap(), child.stderr.take().unwrap());
    let t_out = std::thread::spawn(move || {
        let mut v = String::new();
        let _ = so.read_to_string(&mut v);
        v
    });
    let t_err = std::thread::spawn(move || {
        let mut v = String::new();
        let _ = se.read_to_string(&mut v);
        v
    });
    // Seconds alone; the margin is for a shared machine.
    let timeout = Duration::from_secs(300);
    let deadline = Instant::now() + timeout;
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait for mpirun") {
            break s;
        }
        if Instant::now() >= deadline {
            let _ = Command::new("kill")
                .args(["-KILL", "--", &format!("-{}", child.id())])
                .status();
            let _ = child.wait();
            panic!("mpirun -n 2 did not finish within {timeout:?} (a hang)");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let (out, err) = (t_out.join().unwrap(), t_err.join().unwrap());
    assert!(status.success(), "mpirun -n 2: {status}\n{out}\n{err}");
    // Both ranks ran the body (a filter that matched nothing would pass).
    for rank in 0..2 {
        assert!(
            out.contains(&format!("rank {rank}/2: ")),
            "rank {rank}:\n{out}\n{err}"
        );
    }
    assert_eq!(out.matches("1 passed").count(), 2, "{out}");
    print!("{out}");
}

/// The body of [`tree_field_across_ranks_with_active_flags`], on each rank.
fn tree_field_across_ranks_on_each_rank() {
    let comm = crate::comm::Comm::init();
    let (rank, size) = (comm.rank(), comm.size());
    let case = plummer();
    let mine: Vec<usize> = (rank..case.pos.len()).step_by(size).collect();
    let pick = |v: &[f64]| mine.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    let pos: Vec<Vec3> = mine.iter().map(|&i| case.pos[i]).collect();
    let (mass, eps) = (pick(&case.mass), pick(&case.eps));
    let a_old = pick(&case.acc.iter().map(|a| norm(*a)).collect::<Vec<f64>>());
    let mask: Vec<bool> = random_mask(pos.len(), 0.1, 13)
        .into_iter()
        .map(|x| x && rank == 0)
        .collect();
    let opening = Opening::Relative { tolerance: 0.0025 };
    let (f, sent) = tree_field::<WendlandC4>(
        &comm,
        &pos,
        &mass,
        &eps,
        Some(&a_old),
        opening,
        1.0,
        Some(&mask),
    );
    // Only rank 0 has targets: the others export to it, it to nobody.
    assert_eq!(sent.nodes > 0, rank != 0, "{sent:?}");
    let on: Vec<usize> = (0..pos.len()).filter(|&i| mask[i]).collect();
    if !on.is_empty() {
        // The field by global index, against the direct sums of the whole set.
        let mut acc = vec![[0.0; 3]; case.pos.len()];
        for &i in &on {
            acc[mine[i]] = f.acc[i];
        }
        let at: Vec<usize> = on.iter().map(|&i| mine[i]).collect();
        let name = format!("tree_field rank {rank}/{size}, 10% active");
        let e = errors_at(case, &name, &acc, &at);
        // Measured on rank 0 of 2: p99 8.16e-4, max 9.12e-4.
        assert!(e[2] < 2e-3 && e[3] < 3e-3, "{e:?}");
    }
    let d_all = direct_field::<WendlandC4>(&comm, &pos, &mass, &eps, 1.0, None);
    let d = direct_field::<WendlandC4>(&comm, &pos, &mass, &eps, 1.0, Some(&mask));
    for i in 0..pos.len() {
        let (fa, fp, fi) = (f.acc[i], f.potential[i], f.interactions[i]);
        if mask[i] {
            assert_eq!(d.acc[i].map(f64::to_bits), d_all.acc[i].map(f64::to_bits));
            assert_eq!(d.potential[i].to_bits(), d_all.potential[i].to_bits());
            assert_eq!(d.interactions[i], d_all.interactions[i]);
            assert!(fi > 0);
        } else {
            assert_eq!((fa, fp, fi), ([0.0; 3], 0.0, 0));
            assert_eq!(
                (d.acc[i], d.potential[i], d.interactions[i]),
                ([0.0; 3], 0.0, 0)
            );
        }
    }
    // No target anywhere.
    let none = vec![false; pos.len()];
    let (f, sent) =
        tree_field::<WendlandC4>(&comm, &pos, &mass, &eps, None, opening, 1.0, Some(&none));
    assert_eq!(sent, crate::gravity::Exported::default());
    assert!(f.acc.iter().all(|a| *a == [0.0; 3]) && f.interactions.iter().all(|&c| c == 0));
    let d = direct_field::<WendlandC4>(&comm, &pos, &mass, &eps, 1.0, Some(&none));
    assert!(d.acc.iter().all(|a| *a == [0.0; 3]) && d.potential.iter().all(|&p| p == 0.0));
    println!("rank {rank}/{size}: {} active of {}", on.len(), pos.len());
}
