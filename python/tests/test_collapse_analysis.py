"""scripts/analyse_collapse.py on synthetic data with known answers (no consph
binary): mass conservation of the projected maps, the 180-degree symmetry
error, the dense-gas principal axes, dense groups and the command line.
Snapshots are written as in test_gravity_analysis.py (shuffled rows,
/Header Time, diagnostics.csv columns)."""

from __future__ import annotations

import json
import math
import sys

import numpy as np
import pytest

import consph.collapse as ac
from consph import tools as ct
from synthetic import write_diagnostics, write_snapshot

SCRIPT = ct.REPO / "scripts" / "analyse_collapse.py"


# -- synthetic data (writers in synthetic.py) -------------------------------------

def snap_dict(pos, mass, rho, H, time=0.0):
    """An in-memory snapshot in the layout of ac.load_snapshot (code units)."""
    n = len(pos)
    return {"path": "synthetic", "pos": np.asarray(pos, float),
            "mass": np.broadcast_to(np.asarray(mass, float), (n,)).copy(),
            "rho": np.asarray(rho, float), "H": np.broadcast_to(np.asarray(H, float), (n,)).copy(),
            "time": time, "rho0": 3 / (4 * math.pi), "t_ff": math.pi / math.sqrt(8),
            "units": {"length_cm": 5e16, "mass_g": 1.989e33, "G": 1.0,
                      "density_g_cm3": 1.989e33 / 5e16 ** 3, "column_g_cm2": 1.989e33 / 5e16 ** 2}}


def test_projected_kernel_is_normalised():
    s = np.linspace(0.0, 1.0, 200001)
    assert np.trapezoid(2 * np.pi * s * ac.projected_kernel(s), s) == pytest.approx(1.0, abs=1e-5)
    # Central value: 2 int_0^1 W(z) dz with W = 495/(32 pi) (1-q)^6 (1 + 6q + 35/3 q^2).
    z = np.linspace(0.0, 1.0, 200001)
    w = 495 / (32 * np.pi) * (1 - z) ** 6 * (1 + 6 * z + 35 / 3 * z * z)
    assert ac.projected_kernel(0.0) == pytest.approx(2 * np.trapezoid(w, z), rel=1e-4)
    assert ac.projected_kernel(np.array([1.0, 1.5]))[...].tolist() == [0.0, 0.0]


@pytest.mark.parametrize("axis", ["x", "y", "z"])
def test_map_conserves_mass(axis):
    rng = np.random.default_rng(3)
    n = 4000
    pos = rng.normal(scale=0.3, size=(n, 3))
    # Supports from well below a pixel to several times the grid (both deposit paths).
    H = np.exp(rng.uniform(np.log(0.005), np.log(3.0), n))
    mass = rng.uniform(0.5, 1.5, n) / n
    snap = snap_dict(pos, mass, np.ones(n), H)
    half = float(np.abs(pos).max() + H.max()) * 1.01
    sigma, ext = ac.column_density_map(snap, axis, pixels=64, extent=(-half, half, -half, half))
    area = (ext[1] - ext[0]) * (ext[3] - ext[2]) / sigma.size
    assert sigma.shape == (64, 64)
    assert sigma.sum() * area == pytest.approx(mass.sum(), rel=1e-2)
    # Small supports only: conserved to rounding (renormalised footprints).
    small = snap_dict(pos, mass, np.ones(n), np.full(n, 0.02))
    sigma, ext = ac.column_density_map(small, axis, 64, (-2.5, 2.5, -2.5, 2.5))
    assert sigma.sum() * (5.0 / 64) ** 2 == pytest.approx(mass.sum(), rel=1e-12)


def test_default_extent_holds_the_dense_gas():
    rng = np.random.default_rng(4)
    pos = rng.normal(scale=0.5, size=(2000, 3))
    rho = np.full(2000, 1.0)
    dense = np.linalg.norm(pos, axis=1) < 0.3
    rho[dense] = 1000.0
    snap = snap_dict(pos, 1 / 2000, rho, 0.05)
    x0, x1, y0, y1 = ac.default_extent(snap, "z")
    c = ac.centre_of_mass(snap)
    assert (x0 + x1) / 2 == pytest.approx(c[0]) and (y0 + y1) / 2 == pytest.approx(c[1])
    assert x1 - x0 == pytest.approx(y1 - y0)
    assert np.all((pos[dense, 0] > x0) & (pos[dense, 0] < x1)
                  & (pos[dense, 1] > y0) & (pos[dense, 1] < y1))
    assert (x1 - x0) / 2 < 0.3 * 1.2


def test_symmetry_error():
    rng = np.random.default_rng(5)
    half = rng.normal(scale=[0.4, 0.15, 0.05], size=(1500, 3)) + [0.1, 0.0, 0.0]
    h = rng.uniform(0.01, 0.3, 1500)
    m = rng.uniform(0.5, 1.5, 1500) / 3000
    sym = snap_dict(np.concatenate([half, -half]), np.concatenate([m, m]),
                    np.ones(3000), np.concatenate([h, h]))
    sigma, _ = ac.column_density_map(sym, "z", 64, (-1.2, 1.2, -1.2, 1.2))
    assert ac.symmetry_error(sigma) < 1e-10
    sigma, _ = ac.column_density_map(sym, "z", 48)      # default extent, centred on the CoM
    assert ac.symmetry_error(sigma) < 1e-10
    lopsided = snap_dict(half, m, np.ones(1500), h)      # one side only (offset in x)
    sigma, _ = ac.column_density_map(lopsided, "z", 64, (-1.2, 1.2, -1.2, 1.2))
    assert ac.symmetry_error(sigma) > 0.3


@pytest.mark.parametrize("angle", [30.0, -60.0])
def test_dense_gas_axes_of_a_gaussian_bar(angle):
    rng = np.random.default_rng(6)
    n = 40000
    a, b = 0.3, 0.1
    local = rng.normal(size=(n, 3)) * [a, b, 0.05]
    rho = np.exp(-0.5 * ((local[:, 0] / a) ** 2 + (local[:, 1] / b) ** 2 + (local[:, 2] / 0.05) ** 2))
    t = math.radians(angle)
    rot = np.array([[math.cos(t), -math.sin(t), 0], [math.sin(t), math.cos(t), 0], [0, 0, 1]])
    pos = local @ rot.T + [0.2, -0.1, 0.0]
    res = ac.dense_gas_axes(snap_dict(pos, 1 / n, rho, 0.02), fraction=0.01)
    assert res["ratio"] == pytest.approx(a / b, rel=0.05)
    assert res["angle_deg"] == pytest.approx(angle, abs=2.0)
    assert res["centre"] == pytest.approx([0.2, -0.1], abs=0.01)
    assert res["n"] < n


def test_two_blobs_make_two_groups():
    rng = np.random.default_rng(7)
    n1, n2, sig = 3000, 2000, 0.02
    c1, c2 = np.array([0.1, 0.0, 0.0]), np.array([-0.1, 0.05, 0.0])
    p1 = rng.normal(scale=sig, size=(n1, 3)) + c1
    p2 = rng.normal(scale=sig, size=(n2, 3)) + c2
    pos = np.concatenate([p1, p2])
    r2 = np.minimum(((pos - c1) ** 2).sum(1), ((pos - c2) ** 2).sum(1))
    rho = 1e4 * np.exp(-0.5 * r2 / sig ** 2)
    m = np.full(n1 + n2, 1e-5)
    snap = snap_dict(pos, m, rho, sig)                     # ~100 neighbours at 2 sigma
    thr = 1e4 * math.exp(-0.5 * 2.0 ** 2)                 # inside 2 sigma of each centre
    g = ac.dense_groups(snap, thr)
    assert g["count"] == 2
    above = rho > thr
    in1 = np.arange(n1 + n2) < n1
    assert g["masses"] == pytest.approx([m[above & in1].sum(), m[above & ~in1].sum()], rel=1e-12)
    assert g["masses_msun"][0] == pytest.approx(g["masses"][0])    # M = 1 M_sun
    d = float(np.linalg.norm(c1 - c2))
    assert g["separations"][0] == pytest.approx(d, rel=0.02)
    assert g["separations_au"][0] == pytest.approx(g["separations"][0] * 5e16 / 1.496e13)
    assert np.allclose(g["centres"][0], c1, atol=0.005)
    assert ac.dense_groups(snap, 2 * rho.max())["count"] == 0


@pytest.mark.parametrize("scipy", [True, False])
def test_linking_rule_and_small_groups(scipy, monkeypatch):
    if not scipy:                                        # the numpy fallback
        for name in ("scipy.spatial", "scipy.sparse", "scipy.sparse.csgraph"):
            monkeypatch.setitem(sys.modules, name, None)
    # A chain with spacing 0.9 H and one gap of 1.1 H: two groups (20 and 30 members).
    x = np.concatenate([np.arange(20) * 0.9, 17.1 + 1.1 + np.arange(30) * 0.9])
    pos = np.stack([x, np.zeros_like(x), np.zeros_like(x)], axis=1)
    snap = snap_dict(pos, 0.01, np.full(50, 10.0), 1.0)
    g = ac.dense_groups(snap, 1.0)
    assert g["count"] == 2 and sorted(g["n_particles"]) == [20, 30]
    assert g["masses"] == pytest.approx([0.30, 0.20])
    assert ac.dense_groups(snap, 1.0, link=1.2)["count"] == 1
    assert ac.dense_groups(snap, 1.0, min_particles=25)["count"] == 1


def fake_run(out):
    """Two snapshots of a flattened, point-symmetric bar and a diagnostics.csv."""
    rng = np.random.default_rng(8)
    n = 3000
    half = rng.normal(size=(n // 2, 3)) * [0.2, 0.06, 0.02]
    pos = np.concatenate([half, -half])
    rho = 1e3 * np.exp(-0.5 * ((pos / [0.2, 0.06, 0.02]) ** 2).sum(1))
    tff = math.pi / math.sqrt(8)
    for i, t in enumerate((1.2, 1.3)):
        write_snapshot(out / f"snapshot_{i:04d}.hdf5", t * tff, pos * (1 - 0.1 * i), 1.0 / n,
                       seed=i, Density=rho * (1 + i), SmoothingLength=np.full(n, 0.03),
                       Velocities=np.zeros((n, 3)))
    k = 40
    time = np.linspace(0, 1.3 * tff, k)
    n_part = np.full(k, n)
    write_diagnostics(out, {"time": time, "n_particles": n_part,
                            "n_active": np.where(np.arange(k) % 4 == 0, n, 10),
                            "e_kin": np.linspace(0.1, 0.5, k), "e_pot": np.linspace(-0.6, -1.0, k),
                            "e_int": np.full(k, 0.01), "e_tot": np.full(k, -0.49),
                            "lz": 0.28 * (1 + 1e-5 * np.sin(np.arange(k))),
                            "rho_max": np.geomspace(0.24, 1e3, k),
                            "m0_mean": np.full(k, 0.999), "m0_std": np.linspace(0.05, 0.08, k)})


@pytest.mark.slow
def test_cli_writes_the_plots(tmp_path):
    run = tmp_path / "run"
    fake_run(run)
    plots = tmp_path / "plots"
    proc = ct.call([sys.executable, str(SCRIPT), str(run), "--out", str(plots),
                    "--times", "1.3", "--pixels", "32", "--json"], timeout=120)
    assert proc.returncode == 0, proc.stderr
    for name in ("face_on_0001.png", "edge_on_0001.png", "peak_density.png",
                 "partition_of_unity.png", "energies.png"):
        assert (plots / name).is_file() and (plots / name).stat().st_size > 1000, name
    assert not (plots / "face_on_0000.png").exists()         # only --times 1.3
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    snaps = result["snapshots"]
    assert [round(s["t_tff"], 6) for s in snaps] == [1.2, 1.3]
    assert all(s["symmetry_error"] < 1e-10 for s in snaps)
    assert result["run"]["max_dlz"] == pytest.approx(1e-5 * np.abs(np.sin(np.arange(40))).max(),
                                                     rel=1e-6)
    assert result["run"]["synchronised_rows"] == 10
    assert "max |dLz/Lz|" in proc.stdout


def test_density_marks_and_the_summary(tmp_path):
    """The snapshot of a density mark is the first at or above it; --summary
    prints a row for each mark that was passed (and the last snapshot when it
    is no mark's), --report writes the per-snapshot table to a file."""
    import h5py
    run = tmp_path / "run"
    fake_run(run)                       # peak densities 1.6e-14 and 3.2e-14 g/cm3
    marks = [5e-15, 2e-14, 1e-12]
    for path in ct.snapshot_paths(run):
        with h5py.File(path, "a") as f:
            params = f.create_group("Parameters")
            params.attrs["output.snapshot_densities_g_cm3"] = marks
            params.attrs["time.stop_density_g_cm3"] = 1e-12
            params.attrs["sph.neighbours.n"] = 64.0
    snaps = [ac.load_snapshot(p) for p in ct.snapshot_paths(run)]
    assert snaps[0]["density_marks_g_cm3"] == marks
    assert snaps[0]["stop_density_g_cm3"] == 1e-12 and snaps[0]["n_neighbours"] == 64
    assert ac.mark_snapshot(snaps, 5e-15)["path"] == snaps[0]["path"]
    assert ac.mark_snapshot(snaps, 2e-14)["path"] == snaps[1]["path"]
    assert ac.mark_snapshot(snaps, 1e-12) is None
    report = tmp_path / "report.txt"
    proc = ct.call([sys.executable, str(SCRIPT), str(run), "--report", str(report),
                    "--summary"], timeout=120)
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    assert "N = 3000 particles, n = 64" in out
    assert "stop density 1e-12 g/cm3 not reached" in out
    assert "first > 5e-15" in out and "first > 2e-14" in out
    assert "first > 1e-12" not in out and "last snapshot" not in out
    assert "max |dLz/Lz|" in out
    assert "snapshot_0001.hdf5" in report.read_text() and "snapshot_0001.hdf5" not in out


def test_jeans_resolution_of_the_boss_bodenheimer_gas(tmp_path):
    """The summary's Jeans check against Bate & Burkert (1997, §2) evaluated
    in cgs: c0 = 1.66e4 cm/s and rho_crit = 5e-14 g/cm3 give M_J =
    (pi^(5/2)/6) c0^3 / (G^(3/2) rho_crit^(1/2)) = 3.459e30 g; a snapshot in
    code units (G = 1) with n m equal to 0.8 M_J is resolved, and the
    stricter Wendland C4 figure is 2 (1.825742/2.207940)^3 = 1.1308 times it
    (Dehnen & Aly 2012, Table 1)."""
    import h5py
    g_cgs, msun, length = 6.6743e-8, 1.989e33, 5e16
    c0_cgs, rho_crit_cgs = 1.66e4, 5e-14
    m_jeans_g = math.pi ** 2.5 / 6 * c0_cgs ** 3 / (g_cgs ** 1.5 * math.sqrt(rho_crit_cgs))
    assert m_jeans_g == pytest.approx(3.459e30, rel=1e-3)
    time_s = math.sqrt(length ** 3 / (g_cgs * msun))      # G = 1 in code units
    run = tmp_path / "run"
    fake_run(run)
    n, n_part = 64.0, 3000
    for path in ct.snapshot_paths(run):
        with h5py.File(path, "a") as f:
            f["PartType0/Masses"][...] = 0.8 * m_jeans_g / msun / n
            p = f.create_group("Parameters")
            p.attrs["sph.neighbours.n"] = n
            p.attrs["sph.kernel"] = np.bytes_(b"wendland_c4")
            p.attrs["eos.c0"] = c0_cgs / (length / time_s)
            p.attrs["eos.rho_crit"] = rho_crit_cgs / (msun / length ** 3)
            for key, value in (("UnitLength_in_cm", length), ("UnitMass_in_g", msun),
                               ("UnitTime_in_s", time_s), ("GravitationalConstant", 1.0)):
                f.require_group("Units").attrs[key] = value
    j = ac.jeans_resolution(ct.snapshot_paths(run)[0])
    assert j["m_jeans"] * msun == pytest.approx(m_jeans_g, rel=1e-12)
    assert j["ratio"] == pytest.approx(0.8, rel=1e-12)
    assert j["ratio_strict"] == pytest.approx(0.8 * 2 * (1.825742 / 2.207940) ** 3, rel=1e-12)
    proc = ct.call([sys.executable, str(SCRIPT), str(run), "--summary"], timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "M_res/M_J = n m / M_J = 0.800 (resolved" in proc.stdout
    assert n_part == len(ac.load_snapshot(ct.snapshot_paths(run)[0])["mass"])
