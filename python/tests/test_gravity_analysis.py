"""The gravity analyses (scripts/validation/gravity_accuracy.py, scripts/validation/validate_gravity.py)
and the numpy softening reference, on synthetic data with known answers:
no consph binary needed. Synthetic snapshots follow the contract (rows in a
shuffled order, matched by ParticleIDs; /Header Time; diagnostics.csv
columns), so that the same code reads the binary's output."""

from __future__ import annotations

import csv
import math
import sys

import numpy as np
import pytest

from consph import tools as ct
from synthetic import write_diagnostics, write_snapshot
from consph.validation import gravity_accuracy as ga
import gravity_reference as gr
from consph.validation import gravity as vg

SCRIPTS = ct.REPO / "scripts" / "validation"


# -- synthetic data --------------------------------------------------------------

def directions(n, rng):
    u = 2 * rng.random(n) - 1
    phi = 2 * np.pi * rng.random(n)
    s = np.sqrt(1 - u * u)
    return np.stack([s * np.cos(phi), s * np.sin(phi), u], axis=1)


def mirrored(radii, rng):
    """Points at *radii* in random directions, each with its mirror image
    (so the centre of mass is exactly the origin): 2 len(radii) points."""
    d = radii[:, None] * directions(len(radii), rng)
    return np.concatenate([d, -d])


def plummer_radius(x):
    """Radius within which the fraction x of an (untruncated) Plummer
    sphere's mass lies, a = 1."""
    return 1.0 / np.sqrt(np.asarray(x) ** (-2.0 / 3.0) - 1.0)


def plummer_points(n, seed=1):
    """n points of a Plummer sphere at stratified mass coordinates."""
    x = (np.arange(n // 2) + 0.5) / (n // 2)
    return mirrored(plummer_radius(x), np.random.default_rng(seed))


def polytrope_points(n, seed=2):
    """n points of the n = 1 polytrope (M = R = 1) at stratified mass
    coordinates: M(<x) = (sin pi x - pi x cos pi x) / pi."""
    grid = np.linspace(0.0, 1.0, 200001)
    m = (np.sin(np.pi * grid) - np.pi * grid * np.cos(np.pi * grid)) / np.pi
    x = (np.arange(n // 2) + 0.5) / (n // 2)
    return mirrored(np.interp(x, m, grid), np.random.default_rng(seed))


def rotation(seed):
    q, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    return q


# -- the softening reference --------------------------------------------------------

def test_wendland_c4_softening_reference():
    eps = 0.7
    assert gr.enclosed_fraction(1.0) == pytest.approx(1.0, abs=1e-14)
    q = np.linspace(0, 1, 101)
    assert np.all(np.diff(gr.enclosed_fraction(q)) >= 0)
    # Newtonian at and beyond the support radius, continuous across it.
    r = np.array([eps * (1 - 1e-9), eps, 2 * eps, 10.0])
    assert np.allclose(gr.potential(r, eps), -1 / r, rtol=1e-8)
    assert np.allclose(gr.force_factor(r, eps), r ** -3.0, rtol=1e-8)
    # The force is minus the gradient of the potential.
    r = np.linspace(0.05, 0.95, 19) * eps
    h = 1e-6 * eps
    dphi = (gr.potential(r + h, eps) - gr.potential(r - h, eps)) / (2 * h)
    assert np.allclose(dphi, gr.force_factor(r, eps) * r, rtol=1e-7)
    # The central potential is that of a Plummer softening 16/55 eps
    # (the contract's Plummer-equivalent length of Wendland C4).
    assert -1.0 / (gr.potential(0.0, eps) * eps) == pytest.approx(16 / 55, rel=1e-12)


def test_reference_direct_sum_is_newtonian_and_conserves_momentum():
    pos = np.array([[0.0, 0, 0], [2.0, 0, 0]])
    acc, phi = gr.direct_sum([0, 1], pos, np.array([3.0, 5.0]), eps=0.5, g_const=2.0)
    assert acc[0] == pytest.approx([2 * 5 / 4, 0, 0], rel=1e-14)
    assert acc[1] == pytest.approx([-2 * 3 / 4, 0, 0], rel=1e-14)
    assert phi == pytest.approx([-5.0, -3.0], rel=1e-14)
    rng = np.random.default_rng(4)
    pos, mass = rng.random((300, 3)), 0.5 + rng.random(300)
    acc, _ = gr.direct_sum(np.arange(300), pos, mass, eps=0.2)
    total = np.abs((mass[:, None] * acc).sum(axis=0)).max()
    assert total <= 1e-13 * np.sum(mass * np.linalg.norm(acc, axis=1))


# -- consph.tools helpers ---------------------------------------------------------------

def test_snapshot_lookup_and_rows_by_id(tmp_path):
    pos = np.random.default_rng(0).random((50, 3))
    for k, t in enumerate((0.0, 0.4, 0.8)):
        write_snapshot(tmp_path / f"snapshot_{k:04d}.hdf5", t, pos + t, 0.02, seed=k,
                       Density=np.arange(50.0))
    (tmp_path / "snapshot_emergency.hdf5").write_bytes(b"")
    assert [p.name for p in ct.snapshot_paths(tmp_path)] == [
        "snapshot_0000.hdf5", "snapshot_0001.hdf5", "snapshot_0002.hdf5"]
    assert ct.snapshot_at(tmp_path, 0.8).name == "snapshot_0002.hdf5"
    with pytest.raises(ValueError, match="times present: 0, 0.4, 0.8"):
        ct.snapshot_at(tmp_path, 0.5)
    s = ct.read_by_id(tmp_path / "snapshot_0001.hdf5", ["Coordinates", "Density"])
    assert np.array_equal(s["ParticleIDs"], np.arange(1, 51))
    assert np.allclose(s["Coordinates"], pos + 0.4)
    assert np.array_equal(s["Density"], np.arange(50.0))
    assert s["Time"] == 0.4
    assert ct.mpirun_prefix(1) is None


# -- gravity_accuracy ------------------------------------------------------------------

def fake_accuracy_runs(out, n=4000, scale=1.0, seed=3):
    """out/direct and out/<setting> runs whose tree accelerations differ from
    the direct ones by exactly the relative errors returned per setting."""
    rng = np.random.default_rng(seed)
    pos = rng.normal(size=(n, 3))
    ids = rng.permutation(np.arange(100, 100 + n, dtype=np.uint64))
    a = rng.normal(size=(n, 3))
    write_snapshot(out / "direct" / "snapshot_0000.hdf5", 0.0, pos, 1 / n, ids, seed=0,
                   Acceleration=a, Potential=-1 - rng.random(n))
    write_diagnostics(out / "direct", {"time": [0.0], "e_tot": [-0.25],
                                       "wall_gravity": [10.0], "wall_step": [11.0]})
    errors = {}
    for k, (opening, p) in enumerate(ga.SETTINGS):
        size = scale * (p * p / 50 if opening == "geometric" else p / 10)
        e = size * rng.lognormal(0.0, 0.7, n)
        u = directions(n, rng)
        tree = a + (np.linalg.norm(a, axis=1) * e)[:, None] * u
        name = ga.setting_name(opening, p)
        write_snapshot(out / name / "snapshot_0000.hdf5", 0.0, pos, 1 / n, ids, seed=k + 1,
                       Acceleration=tree)
        write_diagnostics(out / name, {"time": [0.0], "wall_gravity": [1.0 + k]})
        errors[name] = e
    return errors


def test_accuracy_percentiles_match_by_particle_id(tmp_path):
    errors = fake_accuracy_runs(tmp_path)
    result = ga.analyse(tmp_path)
    assert result["n_particles"] == 4000 and result["direct_wall_gravity"] == 10.0
    assert [r["setting"] for r in result["rows"]] == list(errors)
    for k, row in enumerate(result["rows"]):
        e = errors[row["setting"]]
        want = np.percentile(e, [50, 90, 99])
        assert [row["p50"], row["p90"], row["p99"]] == pytest.approx(want, rel=1e-9)
        assert row["max"] == pytest.approx(e.max(), rel=1e-9)
        assert row["wall_gravity"] == 1.0 + k
        assert row["ratio_to_direct"] == pytest.approx((1.0 + k) / 10.0)
    assert all(ok for ok, _ in ga.checks(result))
    assert "relative_0.0025" in ga.table(result)


def test_accuracy_check_fails_when_the_tree_is_poor(tmp_path):
    fake_accuracy_runs(tmp_path, scale=100.0)
    result = ga.analyse(tmp_path)
    ok = [passed for passed, _ in ga.checks(result)]
    assert ok == [False, False]


def test_accuracy_command_line(tmp_path):
    fake_accuracy_runs(tmp_path / "runs")
    table = tmp_path / "table.csv"
    proc = ct.call([sys.executable, str(SCRIPTS / "gravity_accuracy.py"), "--from",
                    str(tmp_path / "runs"), "--csv", str(table), "--check"], timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "all checks passed" in proc.stdout
    with open(table) as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 8 and set(ga.COLUMNS) == set(rows[0])
    fake_accuracy_runs(tmp_path / "bad", scale=100.0)
    proc = ct.call([sys.executable, str(SCRIPTS / "gravity_accuracy.py"), "--from",
                    str(tmp_path / "bad"), "--check"], timeout=120)
    assert proc.returncode == 1 and "FAIL" in proc.stdout


# -- Plummer --------------------------------------------------------------------------

def test_lagrangian_radii_of_an_analytic_plummer_sphere():
    n = 20000
    pos = plummer_points(n) + [3.0, -1.0, 2.0]  # off the origin: about the centre of mass
    radii = vg.lagrangian_radii(pos, np.full(n, 1 / n))
    assert radii == pytest.approx(plummer_radius(np.array(vg.FRACTIONS)), rel=2e-3)
    assert radii[1] == pytest.approx(vg.PLUMMER_R_HALF, rel=2e-3)


def fake_plummer_run(out, late_scale=1.02, drift=2e-4, n=20000):
    """Snapshots at t = 0, 0.75 (rotated, shifted) and 1.5 (expanded by
    *late_scale* about the moving centre of mass); e_tot = E0 (1 + drift sin t)."""
    pos = plummer_points(n)
    m = np.full(n, 1 / n)
    write_snapshot(out / "snapshot_0000.hdf5", 0.0, pos, m, seed=1)
    write_snapshot(out / "snapshot_0001.hdf5", 0.75, pos @ rotation(5).T + [0.1, 0, 0], m,
                   seed=2)
    write_snapshot(out / "snapshot_0002.hdf5", 1.5, late_scale * pos + [0.2, 0.1, 0], m,
                   seed=3)
    t = np.linspace(0.0, 1.5, 151)
    write_diagnostics(out, {"time": t, "e_tot": -0.25 * (1 + drift * np.sin(t))})


def test_plummer_analysis(tmp_path):
    fake_plummer_run(tmp_path)
    r = vg.analyse_plummer(tmp_path)
    assert r["times"] == pytest.approx([0.0, 0.75, 1.5])
    assert np.allclose(r["change"][1], 0.0, atol=1e-12)  # a rotation and a shift
    assert r["max_change"] == pytest.approx([0.02] * 3, rel=1e-9)
    assert r["energy"]["max"] == pytest.approx(2e-4 * math.sin(1.5), rel=1e-9)
    assert r["n_particles"] == 20000 and r["t_dyn"] == pytest.approx(1.491, abs=1e-3)
    assert all(ok for ok, _ in vg.check_plummer(r))
    assert "50%" in vg.report_plummer(r)
    vg.plot_plummer(r, tmp_path / "p.png")
    assert (tmp_path / "p.png").stat().st_size > 1000


def test_plummer_check_catches_expansion_and_energy_drift(tmp_path):
    fake_plummer_run(tmp_path / "a", late_scale=1.05)
    ok = [passed for passed, _ in vg.check_plummer(vg.analyse_plummer(tmp_path / "a"))]
    assert ok == [False, False, False, True]
    fake_plummer_run(tmp_path / "b", drift=3e-3)
    ok = [passed for passed, _ in vg.check_plummer(vg.analyse_plummer(tmp_path / "b"))]
    assert ok == [True, True, True, False]


def run_validate(*args):
    return ct.call([sys.executable, str(SCRIPTS / "validate_gravity.py"), *map(str, args)],
                   timeout=300)


@pytest.mark.slow
def test_validate_command_line_plummer(tmp_path):
    fake_plummer_run(tmp_path / "good")
    proc = run_validate("plummer", "--from", tmp_path / "good", "--check")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert (tmp_path / "good" / "plummer_lagrangian.png").is_file()
    fake_plummer_run(tmp_path / "bad", late_scale=0.95)
    proc = run_validate("plummer", "--from", tmp_path / "bad", "--check")
    assert proc.returncode == 1 and "SOME CHECKS FAILED" in proc.stdout, proc.stdout


# -- polytrope -------------------------------------------------------------------------

def fake_polytrope_run(out, factors=(1.0, 1.01, 1.02), n=50000):
    """Snapshots whose Density is the exact profile times each factor."""
    pos = polytrope_points(n)
    rho = vg.polytrope_density(np.linalg.norm(pos, axis=1))
    m = np.full(n, 1 / n)
    for k, fac in enumerate(factors):
        shift = [0.01 * k, 0, 0]
        write_snapshot(out / f"snapshot_{k:04d}.hdf5", 2.0 * k, pos + shift, m, seed=k,
                       Density=fac * rho)
    t = np.linspace(0, 2.0 * (len(factors) - 1), 50)
    write_diagnostics(out, {"time": t, "e_tot": np.full(len(t), -0.4)})


def test_polytrope_central_density_and_profile(tmp_path):
    fake_polytrope_run(tmp_path)
    r = vg.analyse_polytrope(tmp_path)
    # Mass-weighted mean of the exact profile within 0.1 R: 0.990 rho_c.
    assert r["rho_c"][0] == pytest.approx(0.99018 * math.pi / 4, rel=2e-3)
    assert abs(r["initial_vs_exact"]) < 2e-3
    assert r["core_counts"][0] == pytest.approx(0.00325 * 50000, rel=0.05)
    assert r["change"] == pytest.approx([0.0, 0.01, 0.02], abs=1e-12)
    p = r["profile"]
    assert len(p["r"]) == 20
    # The last snapshot is 2 % denser than the exact profile everywhere; the
    # bin means carry a small curvature bias where rho -> 0 at the surface.
    inner = p["r"] < 0.9
    assert np.all(np.abs(p["rel"][inner] - 0.02) < 2e-3), p["rel"]
    assert np.all(np.abs(p["rel"] - 0.02) < 5e-3), p["rel"]
    assert r["t_sound_crossing"] == pytest.approx(1.8759, abs=1e-3)
    assert all(ok for ok, _ in vg.check_polytrope(r))
    vg.plot_polytrope(r, tmp_path / "poly.png")
    assert "sound-crossing" in vg.report_polytrope(r)


def test_polytrope_check_fails_when_the_centre_changes(tmp_path):
    fake_polytrope_run(tmp_path, factors=(1.0, 0.96))
    r = vg.analyse_polytrope(tmp_path)
    assert r["max_change"] == pytest.approx(0.04, rel=1e-9)
    assert [ok for ok, _ in vg.check_polytrope(r)] == [False]


# -- Evrard ----------------------------------------------------------------------------

def evrard_fields(n_half=20000, seed=6):
    """Points log-uniform in 0.004 < r < 1.6 (mirrored) with known profiles:
    rho = 1/(2 pi r), P = 0.01 r^-2 and an infall v_r = -r/0.2 inside r = 0.2,
    -(0.2/r)^(1/2) outside (fastest at r = 0.2)."""
    rng = np.random.default_rng(seed)
    radii = np.exp(rng.uniform(math.log(0.004), math.log(1.6), n_half))
    pos = mirrored(radii, rng)
    r = np.linalg.norm(pos, axis=1)
    v_r = np.where(r < 0.2, -r / 0.2, -np.sqrt(0.2 / r))
    return pos, r, v_r


def evrard_rho(r):
    return 1 / (2 * np.pi * r)


def evrard_p(r):
    return 0.01 * r ** -2.0


def fake_evrard_run(out, t_peak=1.15, drift=4e-3, t_end=3.0):
    pos, r, v_r = evrard_fields()
    n = len(pos)
    m = np.full(n, 1 / n)
    vel = (v_r / r)[:, None] * pos + [0.3, 0.0, 0.0]  # plus a bulk motion
    for k, t in enumerate((0.0, 0.5, 0.8, 1.0)):
        right = t == 0.8
        write_snapshot(out / f"snapshot_{k:04d}.hdf5", t, pos + [1.0, 2.0, 3.0], m, seed=k,
                       Velocities=vel if right else 0 * vel,
                       Density=evrard_rho(r) * (1 if right else 2),
                       Pressure=evrard_p(r) * (1 if right else 2))
    t = np.linspace(0.0, t_end, int(round(100 * t_end)) + 1)
    e_int = 0.05 + 0.6 * np.exp(-((t - t_peak) / 0.15) ** 2 / 2)
    e_kin = 0.3 * np.sin(np.pi * t / t_end) ** 2
    e_tot = vg.EVRARD_E0 * (1 + drift * np.sin(t))
    write_diagnostics(out, {"time": t, "e_kin": e_kin, "e_int": e_int,
                            "e_pot": e_tot - e_kin - e_int, "e_tot": e_tot,
                            "n_particles": np.full(len(t), n)})


def test_evrard_energies_peak_and_profiles(tmp_path):
    fake_evrard_run(tmp_path)
    r = vg.analyse_evrard(tmp_path)
    assert r["t_peak_int"] == pytest.approx(1.15, abs=2e-3)
    assert r["energy"]["max"] == pytest.approx(4e-3, rel=1e-3)  # sin(pi/2) at t = 1.57
    assert r["n_particles"] == 40000 and r["t_end"] == 3.0
    p = r["profile"]
    assert p["time"] == 0.8
    assert np.allclose(p["rho"], evrard_rho(p["r"]), rtol=0.02)
    assert np.allclose(p["P"], evrard_p(p["r"]), rtol=0.03)
    want_v = np.where(p["r"] < 0.2, -p["r"] / 0.2, -np.sqrt(0.2 / p["r"]))
    smooth = ~((p["lo"] < 0.2) & (p["hi"] > 0.2))  # not the bin of the kink
    assert np.allclose(p["v_r"][smooth], want_v[smooth], atol=0.01)  # bulk motion removed
    assert r["r_fastest_infall"] == pytest.approx(0.2, rel=0.15)
    assert all(ok for ok, _ in vg.check_evrard(r))
    text = vg.report_evrard(r)
    assert "thermal energy peaks at t = 1.15" in text
    vg.plot_evrard(r, tmp_path / "e.png", tmp_path / "prof.png")
    assert (tmp_path / "prof.png").stat().st_size > 1000


@pytest.mark.parametrize("kwargs,expected", [
    ({"t_peak": 1.6}, [True, True, False]),
    ({"drift": 0.02}, [True, False, True]),
    ({"t_end": 2.0}, [False, True, True]),
])
def test_evrard_check_failures(tmp_path, kwargs, expected):
    """check_evrard gives [reaches t = 3, energy within 1 %, peak in 0.9..1.4]."""
    fake_evrard_run(tmp_path, **kwargs)
    ok = [passed for passed, _ in vg.check_evrard(vg.analyse_evrard(tmp_path))]
    assert ok == expected, kwargs


def test_evrard_peak_at_the_end_is_no_peak(tmp_path):
    fake_evrard_run(tmp_path, t_peak=5.0, t_end=2.0)
    r = vg.analyse_evrard(tmp_path)
    assert math.isnan(r["t_peak_int"])
    assert not vg.check_evrard(r, t_required=None)[1][0]


def test_evrard_needs_the_t08_snapshot(tmp_path):
    fake_evrard_run(tmp_path)
    (tmp_path / "snapshot_0002.hdf5").unlink()
    with pytest.raises(ValueError, match="no snapshot at t = 0.8"):
        vg.analyse_evrard(tmp_path)


def test_evrard_reference_overlay(tmp_path):
    fake_evrard_run(tmp_path)
    x = np.logspace(-3, 0.3, 50)
    np.savetxt(tmp_path / "ref.txt", np.column_stack([x, evrard_rho(x), -0.5 * x, evrard_p(x)]))
    proc = run_validate("evrard", "--from", tmp_path, "--reference", tmp_path / "ref.txt",
                        "--check")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert (tmp_path / "evrard_profiles.png").is_file()
    assert (tmp_path / "evrard_energy.png").is_file()


@pytest.mark.slow
def test_validate_all_from_a_folder(tmp_path):
    fake_plummer_run(tmp_path / "plummer")
    fake_polytrope_run(tmp_path / "polytrope")
    fake_evrard_run(tmp_path / "evrard")
    proc = run_validate("all", "--from", tmp_path, "--check")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert proc.stdout.count("  pass  ") == 4 + 1 + 3, proc.stdout
    (tmp_path / "polytrope" / "snapshot_0000.hdf5").unlink()
    (tmp_path / "polytrope" / "snapshot_0001.hdf5").unlink()
    (tmp_path / "polytrope" / "snapshot_0002.hdf5").unlink()
    proc = run_validate("all", "--from", tmp_path, "--check")
    assert proc.returncode == 1 and "FAIL  polytrope: no snapshot" in proc.stdout, proc.stdout
    assert (tmp_path / "evrard" / "evrard_energy.png").is_file()  # evrard still ran
