//! The `gresho` and `sound_wave` generators' refusals (issue 19): each bad
//! key refused by `consph run` with one line naming the file, the key and
//! what is accepted, and no output folder.

use super::support::*;

/// A Gresho scene (16 × 16 × 8 in [1, 1, 0.5]) with `extra` keys in
/// `[initial_conditions]`.
fn gresho(extra: &str) -> String {
    format!(
        "[scene]\nname = \"g\"\n\n[initial_conditions]\ngenerator = \"gresho\"\n\
         n_particles = 2048\nbox_size = [1.0, 1.0, 0.5]\n{extra}\n\n[sph.neighbours]\nn = 64\n\n\
         [hydro]\n\n[eos]\nkind = \"ideal\"\ngamma = 1.6666666666666667\n\n[time]\nend = 0.0\n"
    )
}

/// A sound-wave scene (40 × 10 × 10 in [1, 0.25, 0.25]) with `extra`.
fn wave(extra: &str) -> String {
    format!(
        "[scene]\nname = \"w\"\n\n[initial_conditions]\ngenerator = \"sound_wave\"\n\
         n_particles = 4000\nbox_size = [1.0, 0.25, 0.25]\n{extra}\n\n[sph.neighbours]\nn = 64\n\n\
         [hydro]\n\n[eos]\nkind = \"ideal\"\ngamma = 1.6666666666666667\n\n[viscosity]\n\
         alpha = 0.0\nalpha_min = 0.0\n\n[time]\nend = 0.0\n"
    )
}

fn refused_scene(name: &str, text: &str) -> String {
    refused(&super::scratch(name), text, &[])
}

#[test]
fn flow_scenes_at_t0_are_accepted() {
    for (name, text) in [("g_ok", gresho("")), ("w_ok", wave(""))] {
        let d = super::scratch(name);
        let s = scene(&d, &text);
        let out = d.join("out");
        let o = run(&["run", s.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        assert!(out.join("snapshot_0000.hdf5").exists(), "{name}");
    }
}

#[test]
fn open_boundaries_refused() {
    for (name, text) in [
        ("g_open", gresho("boundary = \"open\"")),
        ("w_open", wave("boundary = \"open\"")),
    ] {
        let line = refused_scene(name, &text);
        assert_names(
            &line,
            &[
                "DIR/scene.toml",
                "initial_conditions.boundary = \"open\"",
                "boundary = \"periodic\"",
            ],
        );
    }
}

#[test]
fn gresho_box_other_than_unit_cross_section_refused() {
    let text = gresho("").replace("[1.0, 1.0, 0.5]", "[2.0, 2.0, 0.5]");
    let line = refused_scene("g_box", &text);
    assert_names(
        &line,
        &[
            "initial_conditions.box_size = [2.0, 2.0, 0.5]",
            "Lx = Ly = 1",
        ],
    );
}

#[test]
fn gresho_lattice_count_refused_with_the_nearest() {
    let text = gresho("").replace("n_particles = 2048", "n_particles = 2000");
    let line = refused_scene("g_count", &text);
    assert_names(&line, &["initial_conditions.n_particles", "nearest such N"]);
}

#[test]
fn gresho_relax_steps_without_a_glass_refused() {
    let line = refused_scene("g_relax", &gresho("relax_steps = 10"));
    assert_names(
        &line,
        &["initial_conditions.relax_steps", "positions = \"glass\""],
    );
}

#[test]
fn sound_wave_nonlinear_amplitude_refused() {
    for (a, shown) in [("0.1", "0.1"), ("-0.5", "-0.5")] {
        let line = refused_scene("w_amp", &wave(&format!("amplitude = {a}")));
        assert_names(
            &line,
            &[
                &format!("initial_conditions.amplitude = {shown}"),
                "|A| < 0.1",
            ],
        );
    }
}

#[test]
fn sound_wave_wavelength_not_dividing_the_box_refused() {
    let line = refused_scene("w_lambda", &wave("wavelength = 0.3"));
    assert_names(
        &line,
        &["initial_conditions.wavelength = 0.3", "must divide Lx = 1"],
    );
}

#[test]
fn sound_wave_bad_pressure_refused() {
    let line = refused_scene("w_p", &wave("pressure = -1.0"));
    assert_names(
        &line,
        &["initial_conditions.pressure = -1", "positive and finite"],
    );
}

#[test]
fn sound_wave_keys_refused_with_other_generators() {
    let line = refused_scene("g_amp", &gresho("amplitude = 1e-4"));
    assert_names(
        &line,
        &["initial_conditions.amplitude is only read with generator = \"sound_wave\""],
    );
}
