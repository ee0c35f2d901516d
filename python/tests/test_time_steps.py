"""Individual (block) time steps: power-of-two bins and the limiter.

The Sedov blast is the hard case of individual steps: cold gas at rest
wants steps as long as the run, while the blast's centre needs thousands
of steps. With the limiter (Saitoh & Makino 2009) it must give the
global-step answer at a fraction of the particle updates; without it the
cold gas sleeps through the shock, which runs into it unanswered, and
energy is lost.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest

from consph import tools as ct
from consph.validation import sedov as validate_sedov

ROOT = ct.REPO
SEDOV = ROOT / "problems" / "sedov.toml"
SOD = ROOT / "problems" / "sod.toml"
#: 24^3: the three runs take about 80 s (32^3, docs/time_steps.md's
#: table, would take 200 s; the figures below are measured at 24^3).
SEDOV_N = {"initial_conditions.n_particles": 13824}
VARIANTS = {
    "individual": {},
    "no_limiter": {"time.limiter": False},
    "global": {"time.stepping": "global"},
}
BINS = 24


@pytest.fixture(scope="module")
def sedov(tmp_path_factory):
    """The three runs of the blast to t = 0.05 (about 80 s in all)."""
    out = {}
    for name, sets in VARIANTS.items():
        d = tmp_path_factory.mktemp(f"sedov_{name}")
        ct.run(SEDOV, d, {**SEDOV_N, **sets}, timeout=900)
        out[name] = d
    return out


def analyse(d: Path) -> dict:
    return validate_sedov.analyse(d / "snapshot_0001.hdf5")


@pytest.mark.slow
def test_individual_steps_give_the_global_step_blast(sedov):
    ind, glob = analyse(sedov["individual"]), analyse(sedov["global"])
    # R +7.38 % measured at 24^3 on the scene's glass start (the global
    # step +7.37 %; the kernel is twice as wide as at 48^3's +4.3 %), and
    # the global step's answer: R within 9.5e-5, compression 1.748 both.
    assert abs(ind["R_rel_error"]) <= 0.12, ind
    assert abs(ind["R_measured"] / glob["R_measured"] - 1.0) <= 3e-4, (ind, glob)
    assert ind["peak_compression"] == pytest.approx(glob["peak_compression"], rel=1e-3)
    assert ind["cold_fraction"] == 0.0
    # Energy at the block ends, where every particle is synchronised:
    # 1.2e-4 measured (the global step 5.5e-4).
    assert ct.energy_error(sedov["individual"]) <= 4e-4
    # Momentum: 3.4e-6 of sum m |v| measured. Pairs kicked at different
    # times (and the limiter's cut steps) do not cancel exactly; the
    # lattice start hid this by its symmetry about the blast (< 1e-12).
    p, _ = ct.conservation(sedov["individual"])
    assert p <= 1e-5, p


@pytest.mark.slow
def test_without_the_limiter_cold_gas_sleeps_through_the_shock(sedov):
    off = analyse(sedov["no_limiter"])
    # Most of the gas the shock should have reached has not responded
    # (0.78 measured at 24^3), no shock forms (peak compression 1.28
    # against 1.75 with the limiter, so the half-maximum radius is noise
    # of the glass), and energy is not conserved (0.32 lost, measured).
    assert off["cold_fraction"] >= 0.5, off["cold_fraction"]
    assert off["peak_compression"] <= 1.45, off["peak_compression"]
    assert ct.energy_error(sedov["no_limiter"]) >= 0.1
    rows = ct.read_diagnostics(sedov["no_limiter"])
    assert sum(r["n_woken"] for r in rows) == 0
    rows = ct.read_diagnostics(sedov["individual"])
    assert sum(r["n_woken"] for r in rows) > 0


@pytest.mark.slow
def test_individual_steps_update_fewer_particles(sedov):
    ind = ct.particle_updates(ct.read_diagnostics(sedov["individual"]))
    glob = ct.particle_updates(ct.read_diagnostics(sedov["global"]))
    # 4.2x measured at this size (5.9x at 32^3).
    assert glob / ind >= 3.0, (glob, ind)


@pytest.mark.slow
def test_bins_and_active_counts_in_the_diagnostics(sedov):
    cols = ct.columns(sedov["individual"] / "diagnostics.csv")
    bins = [f"bin_{k:02d}" for k in range(BINS)]
    assert [c for c in cols if c.startswith("bin_")] == bins
    assert "n_active" in cols and "n_woken" in cols
    rows = ct.read_diagnostics(sedov["individual"])
    n = rows[0]["n_particles"]
    assert all(sum(r[b] for b in bins) == n for r in rows)
    assert rows[0]["n_active"] == n and rows[-1]["n_active"] == n
    assert min(r["n_active"] for r in rows) < n / 10
    assert max(max(k for k, b in enumerate(bins) if r[b] > 0) for r in rows) >= 4
    for r in ct.read_diagnostics(sedov["global"]):
        assert r["bin_00"] == n and r["n_active"] == n


@pytest.mark.slow
def test_sod_individual_steps_match_the_global_step(tmp_path):
    """Sod's steps are nearly uniform: the bins must change nothing but
    the step, and the result stays within its tolerance."""
    from consph.validation import sod as validate_sod
    sets = {"initial_conditions.n_particles": 9216, "sph.neighbours.n": 100}
    res = {}
    for name, extra in (("individual", {}), ("global", {"time.stepping": "global"})):
        d = tmp_path / name
        ct.run(SOD, d, {**sets, **extra}, timeout=600)
        res[name] = validate_sod.analyse(d / "snapshot_0002.hdf5")
        assert ct.energy_error(d) <= 1e-3
    # 0.0208 measured for this tube (test_corrections.py, uncorrected)
    assert res["individual"]["L1"] <= 0.025, res["individual"]["L1"]
    assert abs(res["individual"]["L1"] - res["global"]["L1"]) <= 0.002, res


def test_sedov_two_ranks_match_one_with_the_limiter(tmp_path):
    """Waking crosses ranks (the limiter's bounds travel back to the
    owners of ghosts): the snapshots must agree bit for bit."""
    mpirun = shutil.which("mpirun")
    assert mpirun, "mpirun not found (scripts/setup installs mpich)"
    sets = {"initial_conditions.n_particles": 4096, "sph.neighbours.n": 100,
            "time.end": 0.01}
    one, two = tmp_path / "one", tmp_path / "two"
    # One rank on two threads against two ranks on one: the bits may depend
    # on neither.
    ct.run(SEDOV, one, sets, threads=2, timeout=600)
    ct.run(SEDOV, two, sets, threads=1, mpirun=f"{mpirun} -n 2", timeout=600)
    rows = ct.read_diagnostics(two)
    assert sum(r["n_woken"] for r in rows) > 0
    assert min(r["n_active"] for r in rows) < rows[0]["n_particles"]
    fields = ("Coordinates", "Velocities", "InternalEnergy", "Density", "SmoothingLength",
              "Pressure", "PartitionOfUnity")
    assert ct.differing_fields(one / "snapshot_0001.hdf5", two / "snapshot_0001.hdf5",
                               fields) == []
    with h5py.File(two / "snapshot_0001.hdf5") as f:
        assert np.all(np.isfinite(f["PartType0/InternalEnergy"][...]))


@pytest.mark.slow
def test_peak_density_marks_write_synchronised_snapshots_and_stop(tmp_path):
    """A small rotating collapse: a snapshot when the peak density first
    passes each mark, with every particle synchronised there, and the end
    of the run, with a snapshot, once it passes the stop density."""
    scene = ROOT / "problems" / "boss_bodenheimer_nosinks.toml"
    unit = 1.989e33 / 5e16 ** 3  # the scene's density unit, g/cm^3
    marks, stop = [1e-16, 3e-16], 1e-15
    ct.run(scene, tmp_path, {"initial_conditions.n_particles": 4000,
                             "output.snapshot_densities_g_cm3": marks,
                             "time.stop_density_g_cm3": stop}, timeout=300)
    rows = ct.read_diagnostics(tmp_path)
    times = {}
    for path in ct.snapshot_paths(tmp_path):
        with h5py.File(path) as f:
            times[float(f["Header"].attrs["Time"])] = float(f["PartType0/Density"][...].max())
    t_end = rows[-1]["time"]
    assert rows[-1]["rho_max"] * unit >= stop and t_end < 1.666
    assert rows[-1]["n_active"] == rows[-1]["n_particles"]
    assert max(times) == pytest.approx(t_end, rel=1e-12)
    by_time = {r["time"]: r for r in rows}
    for mark in marks:
        first = next(r for r in rows if r["rho_max"] * unit >= mark)
        # The snapshot of the mark: the first one written after the crossing,
        # at a step where every particle ended its step.
        t = min(t for t in times if t >= first["time"])
        assert times[t] * unit >= mark
        row = by_time[min(by_time, key=lambda x: abs(x - t))]
        assert row["n_active"] == row["n_particles"]
        assert t - first["time"] <= 0.02, (t, first["time"])
