"""Hydrodynamics at reduced sizes: the Sod tube and the Sedov blast against
their exact solutions, conservation, one rank against two, and the hard
cases (a cold blast, pairing, non-finite values, a barotropic gas).
scripts/validation/validate_hydro.py runs the full-size checks (about 100k particles)."""

from __future__ import annotations

import os
import shutil

import h5py
import numpy as np
import pytest

from consph import tools as ct
from consph.validation import sedov as validate_sedov
from consph.validation import sod as validate_sod

ROOT = ct.POU_SCENE.parents[1]
SOD = ROOT / "problems" / "sod.toml"
SEDOV = ROOT / "problems" / "sedov.toml"
#: 48 x 24 x 24 + 24 x 12 x 12 particles.
SOD_SMALL = {"initial_conditions.n_particles": 31104}


@pytest.fixture(scope="module")
def sod_small(tmp_path_factory):
    out = tmp_path_factory.mktemp("sod")
    ct.run(SOD, out, SOD_SMALL, timeout=900)
    return out


#: Measured at 31 104 particles (t = 0.2; scripts/validation/validate_sod.py): wave offsets
#: of -0.038 H (shock), +0.076 H (contact), -0.61 H (rarefaction head, its
#: 1 % level sits in the smoothed foot) and +0.41 H (the tail's level).
SOD_OFFSET_IN_H = {"shock": 0.12, "contact": 0.25, "rarefaction_head": 1.0}
#: Plateau densities against the exact ones, measured: left +0.15 %,
#: rho*_L -3.3 %, rho*_R -2.0 %, right +3.8 % (a thin slab beyond the
#: shock at t = 0.2).
SOD_DENSITY_REL = {"left": 0.005, "star_left": 0.10, "star_right": 0.06, "right": 0.11}
#: Wave speeds between t = 0.1 and 0.2, measured: head +0.67 %, contact
#: +2.5 %, shock +6.5 % (at t = 0.1 the shock is still forming: rho*_R is
#: 11 % high). The tail is not checked by speed: at t = 0.1 the fan spans
#: 1.4 H and its tail level moves at -0.16 against the exact -0.44.
SOD_SPEED_REL = {"rarefaction_head": 0.02, "contact": 0.075, "shock": 0.2}


@pytest.mark.slow
def test_sod_matches_the_exact_solution(sod_small):
    r = validate_sod.analyse(sod_small / "snapshot_0002.hdf5")
    assert r["time"] == pytest.approx(0.2, rel=1e-12)
    # 100k particles give 0.0103 (scripts/validation/validate_hydro.py); 31k 0.0148.
    assert r["L1"] <= 0.025, r["L1"]
    for name, f in r["features"].items():
        assert abs(f["offset_in_h"]) <= SOD_OFFSET_IN_H[name], (name, f)
    tail = r["positions"]
    offset = (tail["measured"]["rarefaction_tail"] - tail["exact"]["rarefaction_tail"]) / \
        r["features"]["rarefaction_head"]["h"]
    assert abs(offset) <= 0.6, offset  # +0.41 H measured (in the head's H)
    for name, rel in r["densities"]["rel"].items():
        assert abs(rel) <= SOD_DENSITY_REL[name], (name, r["densities"])
    # star state: u -2.3 %, P +0.12 % measured
    assert abs(r["plateau"]["u_rel"]) <= 0.05, r["plateau"]
    assert abs(r["plateau"]["p_rel"]) <= 0.004, r["plateau"]


@pytest.mark.slow
def test_sod_shock_and_rarefaction_speeds(sod_small):
    """The shock's mean speed (x_s - x0)/t at t = 0.2 against the exact
    S_R (Toro 2009, eq. 4.59): -1.4 % measured, so a shock 35 % fast or
    slow fails, which the bound of 1 H allowed. The head, contact and
    shock speeds between the snapshots at t = 0.1 and 0.2."""
    late = validate_sod.analyse(sod_small / "snapshot_0002.hdf5")
    early = validate_sod.analyse(sod_small / "snapshot_0001.hdf5")
    assert early["time"] == pytest.approx(0.1, rel=1e-12)
    x0, t = late["x0"], late["time"]
    shock = late["features"]["shock"]
    mean_speed = (shock["measured"] - x0) / t
    exact = (shock["exact"] - x0) / t
    assert abs(mean_speed / exact - 1.0) <= 0.04, (mean_speed, exact)
    speeds = validate_sod.wave_speeds(early, late)
    for name, bound in SOD_SPEED_REL.items():
        assert abs(speeds[name]["rel"]) <= bound, (name, speeds[name])


@pytest.mark.slow
def test_sod_conserves_momentum_and_energy(sod_small):
    p, e = ct.conservation(sod_small)
    rows = ct.read_diagnostics(sod_small)
    assert p <= 1e-12, p
    assert e <= 1e-3, e
    assert "wall_force" in rows[0] and "wall_gravity" not in rows[0]
    assert rows[-1]["time"] == pytest.approx(0.2, rel=1e-12)


@pytest.mark.slow
def test_sedov_shock_radius_and_compression(tmp_path):
    """32^3 on the scene's glass start (problems/sedov.toml), snapshots at
    t = 0.025 and 0.05."""
    out = tmp_path / "sedov"
    ct.run(SEDOV, out, {"initial_conditions.n_particles": 32768,
                        "output.snapshot_times": [0.025]}, timeout=900)
    # The blast energy on the particles at t = 0, to round-off (1.1e-16).
    dep = validate_sedov.deposited_energy(out / "snapshot_0000.hdf5")
    assert abs(dep["rel_error"]) <= 1e-12, dep
    early = validate_sedov.analyse(out / "snapshot_0001.hdf5")
    r = validate_sedov.analyse(out / "snapshot_0002.hdf5")
    assert (early["time"], r["time"]) == pytest.approx((0.025, 0.05), rel=1e-12)
    # The half-maximum radius: +5.4 % measured at 32^3 (+7.3 % at t = 0.025;
    # 48^3 gives +4.3 %, scripts/validation/validate_sedov.py); it sits outside the
    # shock by the smoothing, so it bounds the energy only loosely.
    assert abs(r["R_rel_error"]) <= 0.08, r
    # The shock's speed between the two snapshots, which the smoothing
    # offset leaves out: -0.46 % measured. E goes as its fifth power, so
    # 1.5 % holds E to 8 %.
    speed = validate_sedov.shock_speed(early, r)
    assert abs(speed["rel"]) <= 0.015, speed
    assert r["peak_compression"] >= 1.8, r  # 2.02 measured
    p, e = ct.conservation(out)
    # Energy: 6.2e-5 measured. Momentum: 1.0e-5 of sum m |v| measured. On
    # the lattice start it was below 1e-12, by the symmetry of the lattice
    # about the blast; on a glass the individual steps (pairs kicked at
    # different times, the limiter's cut steps) leave this much.
    assert e <= 2e-4, e
    assert p <= 3e-5, p


@pytest.mark.slow
def test_sod_two_ranks_match_one(tmp_path):
    mpirun = shutil.which("mpirun")
    assert mpirun, "mpirun not found (scripts/setup installs mpich)"
    sets = {"initial_conditions.n_particles": 9216, "sph.neighbours.n": 100,
            "time.end": 0.1, "output.snapshot_times": []}
    one, two = tmp_path / "one", tmp_path / "two"
    # One rank on two threads against two ranks on one: the bits may depend
    # on neither.
    ct.run(SOD, one, sets, threads=2, timeout=600)
    ct.run(SOD, two, sets, threads=1, mpirun=f"{mpirun} -n 2", timeout=600)
    assert len(ct.read_diagnostics(one)) > 20
    fields = ("Coordinates", "Velocities", "InternalEnergy", "Density", "SmoothingLength",
              "Pressure", "PartitionOfUnity")
    assert ct.differing_fields(one / "snapshot_0001.hdf5", two / "snapshot_0001.hdf5",
                               fields) == []


def test_cold_blast_keeps_energy_positive(tmp_path):
    """A blast into gas a million times colder than its centre."""
    out = tmp_path / "cold"
    ct.run(SEDOV, out, {"initial_conditions.n_particles": 4096, "sph.neighbours.n": 100,
                        "initial_conditions.ambient_pressure": 1e-9, "time.end": 0.01},
           timeout=600)
    with h5py.File(out / "snapshot_0001.hdf5") as f:
        g = f["PartType0"]
        u, p = g["InternalEnergy"][...], g["Pressure"][...]
    assert np.all(np.isfinite(u)) and np.all(u > 0)
    assert p.max() / p.min() > 1e6


@pytest.fixture(scope="module")
def glass(tmp_path_factory):
    """A 4096-particle glass (Wendland C4, n = 100, 120 damped steps)."""
    path = tmp_path_factory.mktemp("glass") / "glass.hdf5"
    ct.ic(ct.POU_SCENE, path, {"initial_conditions.generator": "glass",
                                "initial_conditions.n_particles": 4096,
                                "sph.neighbours.n": 100}, timeout=600)
    return path


@pytest.mark.slow
def test_glass_is_regular(glass):
    from scipy.spatial import cKDTree
    with h5py.File(glass) as f:
        x = f["PartType0/Coordinates"][...]
    d, _ = cKDTree(x, boxsize=1.0).query(x, k=2)
    spacing = len(x) ** (-1 / 3)
    assert d[:, 1].min() / spacing > 0.5
    rng = np.random.default_rng(3)
    y = rng.random(x.shape)
    d2, _ = cKDTree(y, boxsize=1.0).query(y, k=2)
    assert d2[:, 1].min() / spacing < 0.1  # Poisson points do come close


@pytest.mark.parametrize("kernel,stays_regular", [("wendland_c4", True),
                                                  ("cubic_spline", False)])
@pytest.mark.slow
def test_pairing_diagnostic_tells_kernels_apart(glass, tmp_path, kernel, stays_regular):
    """A glass run at n = 400 for about five sound-crossing times of the
    kernel (H = 0.29 of the box, c0 = 1): Wendland C4 keeps its particles
    apart, the cubic spline pairs them up (the pairing instability; Dehnen
    & Aly 2012), and the min_separation column shows which. (Measured: C4
    stays at 0.76 of the spacing, the cubic spline falls to 0.13.)"""
    scene = tmp_path / "pairing.toml"
    scene.write_text(f"""
[initial_conditions]
generator = "file"
file = "{glass}"
[sph]
kernel = "{kernel}"
[sph.neighbours]
n = 400
[hydro]
[eos]
kind = "isothermal"
c0 = 1.0
[viscosity]
alpha = 0.1
[time]
end = 1.6
""")
    out = tmp_path / kernel
    ct.run(scene, out, timeout=900)
    rows = ct.read_diagnostics(out)
    first, last = rows[0]["min_separation"], rows[-1]["min_separation"]
    assert first > 0.5, first
    if stays_regular:
        assert last > 0.5, f"{kernel}: smallest separation {last:.3f} of the spacing"
    else:
        assert last < 0.3, f"{kernel}: expected pairs, smallest separation {last:.3f}"


def test_nan_stops_the_run_with_an_emergency_snapshot(tmp_path):
    out = tmp_path / "nan"
    argv = ct.command("run", SOD, out, {"initial_conditions.n_particles": 9216,
                                        "sph.neighbours.n": 100})
    proc = ct.call(argv, timeout=300, env={**os.environ, "CONSPH_FAULT": "nan_force:0"})
    assert proc.returncode == 1, proc.stderr
    err = [ln for ln in proc.stderr.splitlines() if ln.startswith("error")]
    assert len(err) == 1 and "step 2" in err[0] and "particle" in err[0], proc.stderr
    assert "non-finite Velocities" in err[0] or "non-finite Acceleration" in err[0], err
    assert (out / "snapshot_emergency.hdf5").is_file()


def test_barotropic_gas_has_no_energy_equation(tmp_path):
    """An isothermal tube: u is the compression energy c0^2 ln(rho/rho_ref)
    of every particle at every output, never integrated."""
    out = tmp_path / "iso"
    ct.run(SOD, out, {"initial_conditions.n_particles": 9216, "sph.neighbours.n": 100,
                      "eos.kind": "isothermal", "eos.c0": 1.0, "time.end": 0.05,
                      "output.snapshot_times": []}, timeout=600)
    with h5py.File(out / "snapshot_0001.hdf5") as f:
        g = f["PartType0"]
        u, rho, p = g["InternalEnergy"][...], g["Density"][...], g["Pressure"][...]
    assert np.allclose(u, np.log(rho), rtol=0, atol=1e-12)
    assert np.allclose(p, rho, rtol=1e-12)
    rows = ct.read_diagnostics(out)
    assert "wall_force" in rows[-1]


@pytest.mark.slow
def test_clustered_hydro_two_ranks_match_one(tmp_path):
    """The scatter side on two ranks where H varies 67-fold: a
    Plummer sphere of isothermal gas (no gravity) for a few steps; every
    field identical to one rank's, bit for bit."""
    mpirun = shutil.which("mpirun")
    assert mpirun, "mpirun not found (scripts/setup installs mpich)"
    scene = tmp_path / "plummer_gas.toml"
    scene.write_text("""
[initial_conditions]
generator = "plummer"
n_particles = 20000
[sph.neighbours]
n = 100
[hydro]
[eos]
kind = "isothermal"
c0 = 0.5
[viscosity]
alpha = 1.0
[time]
end = 0.05
""")
    one, two = tmp_path / "one", tmp_path / "two"
    # One rank on two threads against two ranks on one: the bits may depend
    # on neither.
    ct.run(scene, one, threads=2, timeout=600)
    ct.run(scene, two, threads=1, mpirun=f"{mpirun} -n 2", timeout=600)
    rows = ct.read_diagnostics(two)
    assert len(rows) > 3 and rows[-1]["ghosts"] > 0
    with h5py.File(one / "snapshot_0000.hdf5") as f:
        h = f["PartType0/SmoothingLength"][...]
    assert h.max() / h.min() > 50, "H should vary by well over an order of magnitude"
    fields = ("Coordinates", "Velocities", "InternalEnergy", "Density", "SmoothingLength")
    assert ct.differing_fields(one / "snapshot_0001.hdf5", two / "snapshot_0001.hdf5",
                               fields) == []


@pytest.mark.slow
def test_viscosity_switch_rises_at_the_shock_only(tmp_path):
    """Morris & Monaghan (1997): α decays to alpha_min in smooth flow and
    rises where the gas is compressed."""
    out = tmp_path / "switch"
    ct.run(SOD, out, {"initial_conditions.n_particles": 9216, "sph.neighbours.n": 100,
                      "viscosity.switch": "morris_monaghan", "viscosity.alpha_min": 0.05,
                      "output.snapshot_times": []}, timeout=600)
    r = validate_sod.analyse(out / "snapshot_0001.hdf5")
    with h5py.File(out / "snapshot_0001.hdf5") as f:
        g = f["PartType0"]
        x, alpha = g["Coordinates"][:, 0], g["ViscosityAlpha"][...]
    shock = r["features"]["shock"]["exact"]
    h = r["features"]["shock"]["h"]
    quiet = (x > 0.3) & (x < 0.6)  # undisturbed left gas
    near = np.abs(x - shock) < h
    assert np.median(alpha[quiet]) < 0.06, np.median(alpha[quiet])
    assert alpha[near].max() > 0.3, alpha[near].max()
    assert r["L1"] <= 0.03, r["L1"]  # 0.0205 measured


@pytest.mark.slow
def test_snapshots_land_on_their_times(tmp_path):
    """output.snapshot_times and output.snapshot_every shorten the steps
    that would pass them; the first and the last snapshot are always
    written."""
    out = tmp_path / "times"
    ct.run(SOD, out, {"initial_conditions.n_particles": 9216, "sph.neighbours.n": 100,
                      "time.end": 0.1, "output.snapshot_times": [0.05],
                      "output.snapshot_every": 0.04}, timeout=600)
    times = []
    for path in sorted(out.glob("snapshot_0*.hdf5")):
        with h5py.File(path) as f:
            times.append(float(f["Header"].attrs["Time"]))
    assert times == pytest.approx([0.0, 0.04, 0.05, 0.08, 0.1], rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("generator", ["glass", "sedov", "polytrope"])
def test_a_relaxed_start_carries_nothing_of_its_relaxation(tmp_path, generator):
    """A run straight from a relaxed set (generator = "glass" with an
    ideal gas, the Sedov scene's glass start, a relaxed polytrope) takes
    its first step by the run's own criteria: the relaxation's state once
    made the first step span the whole run (0.2 of 0.2 for the glass, 0.05
    of 0.05 for the blast, which then blew up, 0.5 of 0.5 for the star).
    Measured first steps: glass 6.4e-3 (a lattice 1.28e-2), Sedov 1.56e-4
    at 4096 particles, polytrope 8.5e-3 at 3000."""
    if generator == "polytrope":
        out = tmp_path / "polytrope"
        ct.run(ROOT / "problems" / "polytrope.toml", out, {
            "initial_conditions.n_particles": 3000, "initial_conditions.relax_steps": 50,
            "time.end": 0.5}, timeout=600)
        rows = ct.read_diagnostics(out)
        assert len(rows) > 2 and rows[1]["dt"] <= 0.025, rows[1]["dt"]
        return
    extra = {"initial_conditions.n_particles": 4096, "sph.neighbours.n": 100}
    if generator == "glass":
        scene = tmp_path / "glass.toml"
        scene.write_text("""
[initial_conditions]
generator = "glass"
n_particles = 4096
internal_energy = 1.0
[hydro]
[eos]
kind = "ideal"
gamma = 1.6666666666666667
[viscosity]
alpha = 1.0
[time]
end = 0.2
""")
        bound = 0.02
    else:
        scene, bound = SEDOV, 5e-4
        extra["time.end"] = 0.002
    out = tmp_path / generator
    ct.run(scene, out, extra, timeout=600)
    rows = ct.read_diagnostics(out)
    assert len(rows) > 2 and rows[1]["dt"] <= bound, rows[1]["dt"]
