//! Bad scene files and overrides: each refused with one line naming the
//! file and line (and column, for TOML syntax), or the `--set`, the key,
//! and what would be accepted.

use super::support::*;

/// A density-only scene; the comments are the line numbers the tests
/// expect.
const BASE: &str = "[scene]
name = \"t\"

[initial_conditions]
generator = \"random\"
n_particles = 2000
seed = 3
box_size = 1.0

[sph]
kernel = \"wendland_c4\"
h_tolerance = 1e-6

[sph.neighbours]
n = 100

[time]
courant = 0.15
end = 0.0

[output]
snapshot_times = []
";

/// BASE with `from` replaced by `to` (which must occur).
fn with(from: &str, to: &str) -> String {
    assert!(BASE.contains(from), "{from}");
    BASE.replacen(from, to, 1)
}

fn refused_scene(name: &str, text: &str, extra: &[&str]) -> String {
    refused(&super::scratch(name), text, extra)
}

#[test]
fn misspelt_section_names_file_line_and_the_sections() {
    let text = format!("{BASE}\n[gravty]\nsolver = \"tree\"\n");
    let line = refused_scene("gravty", &text, &[]);
    assert_names(&line, &["DIR/scene.toml:24:2:", "`gravty`", "`gravity`"]);
}

#[test]
fn toml_syntax_error_names_line_and_column() {
    let line = refused_scene("syntax", &with("seed = 3", "seed = = 3"), &[]);
    assert_names(&line, &["DIR/scene.toml:7:8:"]);
    let line = refused_scene("syntax2", &with("[sph]", "[sph"), &[]);
    assert_names(&line, &["DIR/scene.toml:10:"]);
}

#[test]
fn missing_scene_file_refused() {
    let d = super::scratch("noscene");
    let s = d.join("nowhere.toml");
    let o = run(&[
        "run",
        s.to_str().unwrap(),
        "--out",
        d.join("out").to_str().unwrap(),
    ]);
    let line = refusal(&o).replace(d.to_str().unwrap(), "DIR");
    assert_names(&line, &["DIR/nowhere.toml", "No such file"]);
    assert!(!d.join("out").exists());
}

#[test]
fn non_positive_sizes_and_factors_refused_with_their_line() {
    for (from, to, at, key) in [
        (
            "n_particles = 2000",
            "n_particles = 0",
            6,
            "initial_conditions.n_particles",
        ),
        ("n_particles = 2000", "n_particles = -5", 6, "n_particles"),
        (
            "box_size = 1.0",
            "box_size = 0.0",
            8,
            "initial_conditions.box_size",
        ),
        (
            "box_size = 1.0",
            "box_size = -1.0",
            8,
            "initial_conditions.box_size",
        ),
        (
            "box_size = 1.0",
            "box_size = [1.0, 0.0, 1.0]",
            8,
            "initial_conditions.box_size",
        ),
        (
            "h_tolerance = 1e-6",
            "h_tolerance = 0.0",
            12,
            "sph.h_tolerance",
        ),
        (
            "h_tolerance = 1e-6",
            "h_tolerance = -1e-6",
            12,
            "sph.h_tolerance",
        ),
        ("courant = 0.15", "courant = 0.0", 18, "time.courant"),
        ("courant = 0.15", "courant = -0.1", 18, "time.courant"),
        ("end = 0.0", "end = -1.0", 19, "time.end"),
    ] {
        let line = refused_scene("nonpositive", &with(from, to), &[]);
        assert_names(&line, &[&format!("DIR/scene.toml:{at}:"), key]);
    }
}

#[test]
fn unsorted_snapshot_times_refused() {
    let text = with("snapshot_times = []", "snapshot_times = [0.5, 0.2, 0.8]");
    let line = refused_scene("unsorted", &text, &[]);
    assert_names(
        &line,
        &[
            "DIR/scene.toml:22:",
            "output.snapshot_times",
            "increasing",
            "[0.2, 0.5, 0.8]",
        ],
    );
    let line = refused_scene(
        "repeated",
        &with("snapshot_times = []", "snapshot_times = [0.5, 0.5]"),
        &[],
    );
    assert_names(&line, &["output.snapshot_times", "increasing"]);
}

#[test]
fn nan_through_set_refused_and_blamed_on_the_set() {
    for key in [
        "time.end",
        "time.courant",
        "sph.h_tolerance",
        "sph.neighbours.exponent",
        "initial_conditions.box_size",
        "initial_conditions.density",
    ] {
        let set = format!("{key}=nan");
        let line = refused_scene("nan_set", BASE, &["--set", &set]);
        assert_names(
            &line,
            &[&format!("error: DIR/scene.toml: --set {set}: "), "NaN"],
        );
    }
    // A bad value from --set is blamed on the --set, not on the file's line.
    let line = refused_scene("zero_set", BASE, &["--set", "time.courant=0"]);
    assert_names(
        &line,
        &[
            "error: DIR/scene.toml: --set time.courant=0: ",
            "time.courant",
        ],
    );
    // NaN in the file: its line.
    let line = refused_scene("nan_file", &with("courant = 0.15", "courant = nan"), &[]);
    assert_names(&line, &["DIR/scene.toml:18:", "time.courant", "NaN"]);
}

#[test]
fn negative_sort_after_refused_naming_the_key_and_the_range() {
    let line = refused_scene("sort_after", BASE, &["--set", "domain.sort_after=-0.5"]);
    assert_names(
        &line,
        &[
            "error: DIR/scene.toml: --set domain.sort_after=-0.5: ",
            "domain.sort_after = -0.5",
            "≥ 0",
        ],
    );
}
