//! The command line: check, run, ic and --set, end to end on the binary.

mod common;
use common::*;

#[test]
fn check_prints_resolved_parameters_and_pipeline() {
    let d = scratch("check");
    let s = scene(
        &d,
        "[initial_conditions]\ngenerator = \"halton\"\nn_particles = 40000\n\n\
         [sph.neighbours]\nscaling = \"zhu\"\nn_ref = 100\nn_particles_ref = 10000\n",
    );
    let o = run(&["check", s.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    // n = 100 (40000 / 10000)^0.5 = 200.
    assert!(text.contains("sph.neighbours.n = 200"), "{text}");
    assert!(
        text.contains("pipeline") && text.contains("density") && text.contains("pou"),
        "{text}"
    );
    assert!(text.contains("G = 1.0"), "{text}");
    assert!(!d.join("output").exists());
}

#[test]
fn set_overrides_reach_the_snapshot() {
    let d = scratch("set");
    let s = scene(&d, &small_scene("random", 3000, 100));
    let out = d.join("out");
    let o = run(&[
        "run",
        s.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--set",
        "initial_conditions.generator=halton",
        "--set",
        "sph.neighbours.n=120",
        "--set",
        "sph.kernel=wendland_c6",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let f = hdf5::File::open(out.join("snapshot_0000.hdf5")).unwrap();
    let p = f.group("Parameters").unwrap();
    let n: f64 = p.attr("sph.neighbours.n").unwrap().read_scalar().unwrap();
    assert_eq!(n, 120.0);
    let k: hdf5::types::FixedAscii<16> = p.attr("sph.kernel").unwrap().read_scalar().unwrap();
    assert_eq!(k.as_str(), "wendland_c6");
    let g: hdf5::types::FixedAscii<16> = p
        .attr("initial_conditions.generator")
        .unwrap()
        .read_scalar()
        .unwrap();
    assert_eq!(g.as_str(), "halton");
}

#[test]
fn gadget_style_ic_with_f32_coordinates_u32_ids_and_mass_table() {
    let d = scratch("gadget");
    let ic = d.join("ic.hdf5");
    let pos = random_positions(3000, 21);
    {
        let f = hdf5::File::create(&ic).unwrap();
        let h = f.create_group("Header").unwrap();
        h.new_attr::<f64>()
            .create("BoxSize")
            .unwrap()
            .write_scalar(&1.0)
            .unwrap();
        h.new_attr_builder()
            .with_data(&[1.0 / 3000.0, 0.0, 0.0, 0.0, 0.0, 0.0])
            .create("MassTable")
            .unwrap();
        let g = f.create_group("PartType0").unwrap();
        let flat: Vec<f32> = pos.iter().flatten().map(|&x| x as f32).collect();
        let arr = ndarray::Array2::from_shape_vec((3000, 3), flat).unwrap();
        g.new_dataset_builder()
            .with_data(&arr)
            .create("Coordinates")
            .unwrap();
        let ids: Vec<u32> = (0..3000).map(|i| 10 + 2 * i).collect();
        g.new_dataset_builder()
            .with_data(&ndarray::Array1::from(ids))
            .create("ParticleIDs")
            .unwrap();
    }
    let s = scene(
        &d,
        &format!(
            "[initial_conditions]\ngenerator = \"file\"\nfile = \"{}\"\n\n[sph.neighbours]\nn = 100\n",
            ic.display()
        ),
    );
    let out = d.join("out");
    let o = run(&["run", s.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let snap = out.join("snapshot_0000.hdf5");
    let mut ids = read_u64(&snap, "PartType0/ParticleIDs");
    ids.sort_unstable();
    assert_eq!(ids, (0..3000).map(|i| 10 + 2 * i).collect::<Vec<u64>>());
    let m = read_f64(&snap, "PartType0/Masses");
    assert!(m.iter().all(|&x| (x - 1.0 / 3000.0).abs() < 1e-18));
    let rho = read_f64(&snap, "PartType0/Density");
    let h = read_f64(&snap, "PartType0/SmoothingLength");
    for i in 0..rho.len() {
        let n_eff = 4.0 * std::f64::consts::PI / 3.0 * h[i].powi(3) * rho[i] / m[i];
        assert!((n_eff / 100.0 - 1.0).abs() < 1.01e-6, "n_eff {n_eff}");
    }
}

#[test]
fn snapshot_and_diagnostics_do_not_depend_on_threads() {
    let d = scratch("threads");
    let s = scene(&d, &small_scene("random", 6000, 128));
    let mut snaps = Vec::new();
    for t in ["1", "2"] {
        let out = d.join(format!("out{t}"));
        let o = run(&[
            "run",
            s.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--threads",
            t,
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        snaps.push(out.join("snapshot_0000.hdf5"));
    }
    for name in [
        "Density",
        "SmoothingLength",
        "PartitionOfUnity",
        "Coordinates",
    ] {
        let key = format!("PartType0/{name}");
        assert_eq!(
            read_f64(&snaps[0], &key),
            read_f64(&snaps[1], &key),
            "{name}"
        );
    }
    assert_eq!(
        read_u64(&snaps[0], "PartType0/ParticleIDs"),
        read_u64(&snaps[1], "PartType0/ParticleIDs")
    );
    // diagnostics.csv: every column but the wall times, row by row, as text.
    let diags: Vec<Vec<Vec<String>>> = snaps
        .iter()
        .map(|s| diagnostics_without_wall_times(&s.with_file_name("diagnostics.csv")))
        .collect();
    assert!(diags[0].len() >= 2, "no rows in diagnostics.csv: {diags:?}");
    assert_eq!(diags[0][0], diags[1][0], "diagnostics.csv columns");
    for (i, (a, b)) in diags[0].iter().zip(&diags[1]).enumerate().skip(1) {
        assert_eq!(a, b, "diagnostics.csv row {i} ({:?})", diags[0][0]);
    }
    assert_eq!(diags[0].len(), diags[1].len(), "diagnostics.csv rows");
}

/// The cells of a diagnostics.csv, header first, without the columns whose
/// names begin with `wall` (wall-clock times differ between runs).
fn diagnostics_without_wall_times(path: &std::path::Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let keep: Vec<usize> = (0..header.len())
        .filter(|&i| !header[i].starts_with("wall"))
        .collect();
    assert!(keep.len() > 3, "too few columns kept: {header:?}");
    std::iter::once(header.join(","))
        .chain(lines.map(str::to_string))
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            assert_eq!(cells.len(), header.len(), "ragged row: {l}");
            keep.iter().map(|&i| cells[i].to_string()).collect()
        })
        .collect()
}

#[test]
fn failed_write_leaves_no_partial_snapshot() {
    let d = scratch("readonly");
    let s = scene(&d, &small_scene("random", 3000, 100));
    // The output "folder" is a file: the run must fail cleanly.
    let out = d.join("out");
    std::fs::write(&out, b"in the way").unwrap();
    let o = run(&["run", s.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("output folder"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&out).unwrap(), b"in the way");
}

/// Every build of the pair loops (baseline SSE2, AVX2, AVX-512) gives the
/// same bits: a Sod tube (periodic, viscosity with Balsara, conduction)
/// and an Evrard sphere (tree gravity, adaptive softening and its ζ sums)
/// over several steps, every field of the last snapshot compared. Levels
/// this CPU lacks fall back to the widest it has (the comparison is then
/// partly with itself, and says so).
#[test]
fn every_simd_level_gives_the_same_bits() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    // The level each CONSPH_SIMD value runs at, as `consph check` reports
    // it: baseline must run the baseline build (else the comparison is of
    // one build with itself), and a level the CPU lacks runs the widest
    // it has.
    let sod = root.join("problems").join("sod.toml");
    let mut ran = Vec::new();
    for simd in ["baseline", "avx2", "avx512"] {
        let mut c = consph();
        c.args(["check", sod.to_str().unwrap()])
            .env("CONSPH_SIMD", simd);
        let o = output(c);
        assert!(o.status.success(), "check {simd}: {}", stderr(&o));
        let text = String::from_utf8_lossy(&o.stdout).into_owned();
        let level = text
            .split("pair loops at SIMD level ")
            .nth(1)
            .and_then(|rest| rest.split_whitespace().next())
            .unwrap_or_else(|| panic!("check {simd} names no SIMD level:\n{text}"))
            .to_string();
        if level != simd {
            eprintln!("note: this CPU has no {simd}: that level runs the {level} build");
        }
        ran.push(level);
    }
    assert_eq!(
        ran[0], "baseline",
        "CONSPH_SIMD=baseline must cap the build"
    );
    let d = scratch("simd");
    let cases: [(&str, &[&str], &str); 2] = [
        (
            "sod",
            &[
                "initial_conditions.n_particles=9216",
                "time.end=0.05",
                "output.snapshot_times=[]",
            ],
            "snapshot_0001.hdf5",
        ),
        (
            "evrard",
            &[
                "initial_conditions.n_particles=4000",
                "time.end=0.3",
                "output.snapshot_times=[]",
            ],
            "snapshot_0001.hdf5",
        ),
    ];
    for (problem, sets, last) in cases {
        let scene = root.join("problems").join(format!("{problem}.toml"));
        let mut snaps = Vec::new();
        for simd in ["baseline", "avx2", "avx512"] {
            let out = d.join(format!("{problem}-{simd}"));
            let mut c = consph();
            c.args([
                "run",
                scene.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ])
            .args(["--threads", "1", "-q"]);
            for s in sets {
                c.args(["--set", s]);
            }
            c.env("CONSPH_SIMD", simd);
            let o = output(c);
            assert!(o.status.success(), "{problem} {simd}: {}", stderr(&o));
            snaps.push(out.join(last));
        }
        for name in [
            "Coordinates",
            "Velocities",
            "InternalEnergy",
            "Density",
            "SmoothingLength",
            "PartitionOfUnity",
            "Pressure",
        ] {
            let key = format!("PartType0/{name}");
            let base = read_f64(&snaps[0], &key);
            assert!(!base.is_empty(), "{problem}: no {name}");
            for (snap, simd) in snaps[1..].iter().zip(["avx2", "avx512"]) {
                let got = read_f64(snap, &key);
                let same = got.len() == base.len()
                    && got
                        .iter()
                        .zip(&base)
                        .all(|(a, b)| a.to_bits() == b.to_bits());
                assert!(
                    same,
                    "{problem}: {name} differs between baseline and {simd}"
                );
            }
        }
    }
}

#[test]
fn plummer_sphere_density_follows_the_model() {
    let d = scratch("plummer");
    let s = scene(
        &d,
        "[initial_conditions]\ngenerator = \"plummer\"\nn_particles = 20000\nseed = 2\n\n\
         [sph.neighbours]\nn = 200\n",
    );
    let out = d.join("out");
    let o = run(&[
        "run",
        s.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--threads",
        "2",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let snap = out.join("snapshot_0000.hdf5");
    let x = read_f64(&snap, "PartType0/Coordinates");
    let rho = read_f64(&snap, "PartType0/Density");
    let m = read_f64(&snap, "PartType0/Masses");
    assert!((m.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    let f = hdf5::File::open(&snap).unwrap();
    let periodic: i32 = f
        .group("Header")
        .unwrap()
        .attr("Periodic")
        .unwrap()
        .read_scalar()
        .unwrap();
    assert_eq!(periodic, 0);
    // ρ(r) = 3/(4π) (1 + r²)^{-5/2} / M(<10): the SPH estimate of a Poisson
    // sample sits a few per cent high (its self-contribution); in the core
    // the median per shell stays within 12 %. (Further out, where H reaches
    // 0.4 r in a profile falling as r⁻⁴, smoothing adds 15 % and more.)
    let m_max = consph::problems::plummer_mass_within(consph::problems::PLUMMER_R_MAX);
    for (lo, hi) in [(0.0, 0.3), (0.3, 1.0)] {
        let mut ratio: Vec<f64> = (0..rho.len())
            .filter_map(|i| {
                let r = (x[3 * i].powi(2) + x[3 * i + 1].powi(2) + x[3 * i + 2].powi(2)).sqrt();
                let model = 3.0 / (4.0 * std::f64::consts::PI) * (1.0 + r * r).powf(-2.5) / m_max;
                (r >= lo && r < hi).then_some(rho[i] / model)
            })
            .collect();
        ratio.sort_by(|a, b| a.partial_cmp(b).unwrap());
        let median = ratio[ratio.len() / 2];
        assert!(
            (median - 1.0).abs() < 0.15,
            "shell [{lo}, {hi}): median ρ/ρ_model {median}"
        );
    }
}
