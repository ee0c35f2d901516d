"""Sink particles end to end (issue 17), through the binary:

- accretion: a sink at rest in an IC file (``/PartType3``) with two gas
  particles inside f_acc·h_acc takes them in the initial state: the sink's
  mass, position and velocity are the mass-weighted values, the gas is gone
  from the snapshot, and momentum and angular momentum (orbits + spin) are
  what the file held;
- creation: a uniform cold sphere (Phantom's test, Price et al. 2018 §5.9.2:
  R = 0.2, h_acc = 0.15; here R = 1 and h_acc = 0.75) collapses and forms
  exactly one sink, at the centre; momentum and angular momentum kept;
- the 4000-particle collapse with sinks on 1 and 2 ranks (direct gravity,
  whose sums are rank invariant): the same sinks bit for bit, the mass kept,
  L_z with the spins kept, and the energy budget e_tot + e_visc + e_accreted;
- a run with sinks killed after a checkpoint and restarted from it writes
  the uninterrupted run's snapshots and sinks.csv, byte for byte.

Every run has a timeout; the bounds sit near 3× the measured values, which
are in the comments."""

from __future__ import annotations

import csv
import math
import os
import shlex
import signal
import subprocess
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from consph import tools as ct
from consph.snapshot import snapshot_paths

BB = ct.REPO / "problems" / "boss_bodenheimer.toml"
TIMEOUT = 600


def read_csv(path: Path) -> list[dict]:
    with open(path) as f:
        return [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]


def sinks_of(path: Path) -> dict:
    with h5py.File(path) as f:
        g = f["PartType3"]
        return {k: g[k][()] for k in g}


def gas_of(path: Path) -> dict:
    with h5py.File(path) as f:
        g = f["PartType0"]
        return {k: g[k][()] for k in ("Coordinates", "Velocities", "Masses", "ParticleIDs")}


def totals(gas: dict, sinks: dict) -> tuple:
    """Mass, momentum and angular momentum (orbits + spins) of gas and
    sinks, and Σ m|v| and Σ m|x × v| as their scales."""
    m = np.concatenate([gas["Masses"], sinks["Masses"]])
    x = np.concatenate([gas["Coordinates"], sinks["Coordinates"]])
    v = np.concatenate([gas["Velocities"], sinks["Velocities"]])
    p = (m[:, None] * v).sum(0)
    lv = np.cross(x, m[:, None] * v)
    spin = sinks.get("SpinAngularMomentum", np.zeros((0, 3)))
    l_tot = lv.sum(0) + spin.sum(0)
    return (m.sum(), p, l_tot, (m * np.linalg.norm(v, axis=1)).sum(),
            np.linalg.norm(lv, axis=1).sum())


ACCRETION_SCENE = """[scene]
name = "accretion"
[initial_conditions]
generator = "file"
file = "ic.hdf5"
boundary = "open"
[sph]
kernel = "wendland_c4"
[sph.neighbours]
n = 64
[hydro]
[eos]
kind = "isothermal"
c0 = 0.1
[gravity]
softening = "fixed"
softening_length = 0.05
[sinks]
density = 1e6
accretion_radius = 0.05
[time]
end = 0.002
[output]
snapshot_times = []
"""


def write_accretion_ic(path: Path) -> dict:
    """A 12³ lattice of gas in [0, 1]³ with a hole of radius 0.3 about the
    centre, where a sink sits at rest with two gas particles inside
    f_acc·h_acc = 0.04 of it."""
    k = (np.arange(12) + 0.5) / 12
    x = np.stack(np.meshgrid(k, k, k, indexing="ij"), -1).reshape(-1, 3)
    c = np.array([0.5, 0.5, 0.5])
    x = x[np.linalg.norm(x - c, axis=1) > 0.3]
    near = c + np.array([[0.021, 0.004, -0.003], [-0.005, -0.029, 0.012]])
    x = np.vstack([x, near])
    n = len(x)
    rng = np.random.default_rng(7)
    v = 0.01 * rng.standard_normal((n, 3))
    v[-2:] = [[0.3, -0.1, 0.2], [-0.05, 0.4, 0.1]]
    m = np.full(n, 1.0 / n)
    m[-2:] = [2.0 / n, 3.0 / n]
    with h5py.File(path, "w") as f:
        g = f.create_group("PartType0")
        g["Coordinates"], g["Velocities"], g["Masses"] = x, v, m
        g["ParticleIDs"] = np.arange(1, n + 1, dtype=np.uint64)
        g["InternalEnergy"] = np.full(n, 0.015)
        s = f.create_group("PartType3")
        s["Coordinates"] = c[None, :]
        s["Velocities"] = np.zeros((1, 3))
        s["Masses"] = np.array([0.05])
    return {"Coordinates": x, "Velocities": v, "Masses": m,
            "ParticleIDs": np.arange(1, n + 1)}, {
        "Coordinates": c[None, :], "Velocities": np.zeros((1, 3)), "Masses": np.array([0.05])}


def test_a_sink_takes_the_gas_inside_its_accretion_radius(tmp_path):
    gas0, sink0 = write_accretion_ic(tmp_path / "ic.hdf5")
    (tmp_path / "scene.toml").write_text(ACCRETION_SCENE)
    ct.run(tmp_path / "scene.toml", tmp_path / "out", {}, threads=1, timeout=TIMEOUT)
    snap = tmp_path / "out" / "snapshot_0000.hdf5"
    gas, sink = gas_of(snap), sinks_of(snap)
    n = len(gas0["Masses"])
    # The two particles inside f_acc h_acc (IDs n - 1, n) are gone.
    assert sorted(gas["ParticleIDs"]) == list(range(1, n - 1))
    assert len(sink["Masses"]) == 1 and sink["NumberOfAccretedParticles"][0] == 2
    m_in = np.concatenate([sink0["Masses"], gas0["Masses"][-2:]])
    x_in = np.vstack([sink0["Coordinates"], gas0["Coordinates"][-2:]])
    v_in = np.vstack([sink0["Velocities"], gas0["Velocities"][-2:]])
    m = m_in.sum()
    assert abs(sink["Masses"][0] - m) <= 1e-14 * m
    x_cm = (m_in[:, None] * x_in).sum(0) / m
    v_cm = (m_in[:, None] * v_in).sum(0) / m
    # The issue asks 1e-14; measured: 0 and 0 (positions ~0.5, velocities
    # ~0.2), so the bound is a few ulps.
    assert np.abs(sink["Coordinates"][0] - x_cm).max() <= 4e-16
    assert np.abs(sink["Velocities"][0] - v_cm).max() <= 4e-16
    before = totals(gas0, sink0 | {"SpinAngularMomentum": np.zeros((1, 3))})
    after = totals(gas, sink)
    assert abs(after[0] - before[0]) <= 1e-14 * before[0]
    # Momentum and angular momentum (with the spin): measured 1.9e-17 and
    # 4.2e-17 of the scales Σ m|v| and Σ m|x × v| (the issue asks 1e-14).
    assert np.abs(after[1] - before[1]).max() <= 6e-17 * before[3]
    assert np.abs(after[2] - before[2]).max() <= 1.3e-16 * before[4]
    assert np.linalg.norm(sink["SpinAngularMomentum"][0]) > 0
    rows = read_csv(tmp_path / "out" / "sinks.csv")
    assert rows[0]["accreted_mass"] == pytest.approx(m_in[1:].sum(), rel=1e-14)
    diag = read_csv(tmp_path / "out" / "diagnostics.csv")
    # e_accreted = E_before - E_after: the two particles' heat and kinetic
    # energy about the new centre of mass, less their binding to the sink
    # (the budget itself is tested on the collapse below).
    assert diag[0]["n_sinks"] == 1 and diag[0]["m_sinks"] == pytest.approx(m, rel=1e-14)
    assert math.isfinite(diag[0]["e_accreted"]) and diag[0]["e_accreted"] != 0


COLD_SPHERE = """[scene]
name = "cold_sphere"
[initial_conditions]
generator = "boss_bodenheimer"
n_particles = 2000
seed = 1
angular_velocity_rad_s = 0.0
perturbation_amplitude = 0.0
[sph]
kernel = "wendland_c4"
[sph.neighbours]
n = 64
[hydro]
[eos]
kind = "isothermal"
c0 = 0.01
[viscosity]
alpha = 1.0
beta = 2.0
balsara = true
[gravity]
softening = "adaptive"
[sinks]
density = 20.0
[time]
end = 1.3
courant = 0.15
[output]
snapshot_times = []
"""


@pytest.mark.parametrize("how", ["direct_global", "tree_individual"])
def test_a_cold_sphere_forms_one_sink_at_its_centre(how, tmp_path):
    """A uniform sphere (R = 1, M = 1 in code units; t_ff = 1.11) with
    c = 0.01 (α = E_th/|E_pot| = 2.5e-4) collapses; its density passes 20
    (84 ρ0) at t = 1.06 and exactly one sink forms there. With direct
    gravity and one global step, whose pair forces are equal and opposite
    and central, momentum and angular momentum are kept to rounding through
    the collapse and the creation (Phantom's h_acc = 0.75 R, which takes the
    whole sphere); with the tree and individual steps (h_acc = 0.3 R) the
    sink forms from 96 % of the mass and accretes the rest."""
    sets = {"sinks.accretion_radius": 0.75}
    if how == "direct_global":
        sets |= {"gravity.solver": "direct", "time.stepping": "global"}
    else:
        sets |= {"sinks.accretion_radius": 0.3}
    (tmp_path / "scene.toml").write_text(COLD_SPHERE)
    ct.run(tmp_path / "scene.toml", tmp_path / "out", sets, threads=2, timeout=TIMEOUT)
    rows = read_csv(tmp_path / "out" / "sinks.csv")
    assert {r["id"] for r in rows} == {2001}
    first, last = rows[0], rows[-1]
    assert 1.0 < first["time"] < 1.1, first["time"]
    # The centre: measured 5e-3 (0.3 R) and 1e-18 (0.75 R) at formation,
    # 2e-5 at the end.
    assert max(abs(first[k]) for k in "xyz") <= 0.02
    assert max(abs(last[k]) for k in "xyz") <= 1e-4
    diag = read_csv(tmp_path / "out" / "diagnostics.csv")
    mass = [r["m_sinks"] + r["n_particles"] / 2000 for r in diag]
    # Mass: the gas's equal masses and the sink's sum to 1 (measured 5e-14:
    # the sink's mass is a sum of 2000 terms of 5e-4).
    assert max(abs(m - 1.0) for m in mass) <= 2e-13, max(abs(m - 1.0) for m in mass)
    assert diag[0]["m_sinks"] == 0.0 and diag[-1]["n_particles"] == 0 and last["n_accreted"] == 2000
    if how == "direct_global":
        scale = max(math.sqrt(2.0 * r["e_kin"]) for r in diag)  # M v_rms, M = 1
        p = max(math.hypot(r["px"], r["py"], r["pz"]) for r in diag)
        ell = max(math.hypot(r["lx"], r["ly"], r["lz"]) for r in diag)
        # Measured: |p| 1.1e-15, |L| 4.1e-18 (with the spin) against
        # M v_rms = 1.8 and M R v_rms = 1.8 (the issue asks 1e-12).
        assert p <= 2e-15 * scale and ell <= 7e-18 * scale, (p, ell, scale)


#: The 4000-particle collapse with sinks: a threshold and an accretion
#: radius that this resolution reaches (H ≈ 60 AU at 1e-14 g/cm³), and
#: direct gravity, whose sums are the same on any number of ranks. Five
#: sinks form between 1.28 and 1.48 t_ff; 27 s on 2 ranks.
COLLAPSE = {
    "initial_conditions.n_particles": 4000,
    "sinks.density_g_cm3": 1e-14,
    "sinks.accretion_radius_au": 100.0,
    # Isothermal at 1e-14 g/cm³ (below rho_crit): the full tests of Bate,
    # Bonnell & Price (1995) pass there, and this test runs them.
    "sinks.energy_criteria": True,
    "gravity.solver": "direct",
}

#: The same with a checkpoint every 200 steps (all runs below, so that
#: their /Parameters agree).
CHECKPOINTED = COLLAPSE | {"output.checkpoint_every_steps": 200}


def mpirun(ranks: int) -> list[str]:
    return shlex.split(ct.mpirun_prefix(ranks) or "")


def run_argv(out: Path, ranks: int, sets: dict, threads: int = 1) -> list[str]:
    return mpirun(ranks) + [str(ct.find_binary()), "run", str(BB), "--out", str(out),
                            "--threads", str(threads), "-q"] + ct.set_args(sets)


def run_env() -> dict:
    return {**os.environ, "HDF5_USE_FILE_LOCKING": "FALSE"}


@pytest.fixture(scope="module")
def collapse_two_ranks(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("sinks") / "r2"
    subprocess.run(run_argv(out, 2, CHECKPOINTED),
                   check=True, capture_output=True, timeout=TIMEOUT, env=run_env())
    return out


def mass_of(path: Path) -> float:
    with h5py.File(path) as f:
        gas = f["PartType0/Masses"][()].sum()
        return gas + f["PartType3/Masses"][()].sum()


@pytest.mark.slow
def test_the_collapse_with_sinks_is_the_same_on_one_and_two_ranks(collapse_two_ranks, tmp_path):
    two = collapse_two_ranks
    one = tmp_path / "r1"
    # One rank on both cores (the results do not depend on the threads):
    # 24 s against 40 s on one thread.
    subprocess.run(run_argv(one, 1, CHECKPOINTED, threads=2), check=True, capture_output=True,
                   timeout=TIMEOUT, env=run_env())
    rows = read_csv(two / "sinks.csv")
    ids = sorted({int(r["id"]) for r in rows})
    # Measured: 5 sinks, IDs 4001–4005 (above the 4000 gas IDs), the first
    # at 1.28 t_ff.
    assert len(ids) >= 3 and ids == list(range(4001, 4001 + len(ids)))
    # The same sinks and the same gas, bit for bit.
    assert (one / "sinks.csv").read_bytes() == (two / "sinks.csv").read_bytes()
    names = [p.name for p in snapshot_paths(two)]
    assert names == [p.name for p in snapshot_paths(one)]
    for name in names:
        assert ct.hdf5_differences(one / name, two / name) == [], name
    # Mass: gas + sinks against the start (measured 0 and 2.2e-16).
    m0 = mass_of(two / names[0])
    assert all(abs(mass_of(two / n) - m0) <= 1e-14 * m0 for n in names)
    diag = read_csv(two / "diagnostics.csv")
    lz = np.array([r["lz"] for r in diag])
    # L_z with the sinks' orbits and spins: measured 2.2e-4 (the tree-free
    # run's individual steps; the bound is 1e-3).
    assert np.abs(lz / lz[0] - 1).max() <= 1e-3
    sync = [r for r in diag if r["synchronised"] == 1]
    e0 = sync[0]["e_tot"]
    budget = max(abs(r["e_tot"] + r["e_visc"] + r["e_accreted"] - e0) for r in sync) / abs(e0)
    drop = max(abs(r["e_tot"] - e0) for r in sync) / abs(e0)
    accreted = abs(sync[-1]["e_accreted"]) / abs(e0)
    # Measured: the budget holds to 8.2e-3 of |E0| while e_tot moves by
    # 4.5e-2 and accretion takes 0.24 |E0| out: each creation and accretion
    # is booked to ~1e-6 of |E0|; what is left is the gas's answer to
    # losing particles (its next densities, and the half kick after an
    # accretion made with the forces from before it; docs/sinks.md).
    assert accreted >= 0.1 and budget <= 0.025 and budget <= 0.2 * accreted, \
        (budget, drop, accreted)


@pytest.mark.slow
def test_a_run_with_sinks_restarts_bit_for_bit(collapse_two_ranks, tmp_path):
    whole = collapse_two_ranks
    out = tmp_path / "killed"
    argv = run_argv(out, 2, CHECKPOINTED)
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True, env=run_env())
    deadline = time.monotonic() + TIMEOUT
    # Past the first sink (step 395) and a checkpoint after it (600).
    while time.monotonic() < deadline:
        n = len((out / "diagnostics.csv").read_text().splitlines()) if \
            (out / "diagnostics.csv").exists() else 0
        if n > 700 or proc.poll() is not None:
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=60)
    with h5py.File(out / "checkpoint" / "checkpoint.h5") as f:
        assert f["State"].attrs["Format"].decode() == "consph checkpoint 6"
        assert len(f["Sinks/Ids"]) >= 1 and int(f["State"].attrs["Step"]) >= 600
    done = subprocess.run(mpirun(2) + [str(ct.find_binary()), "run", "--restart", str(out),
                                       "--threads", "1", "-q"],
                          capture_output=True, text=True, timeout=TIMEOUT, env=run_env())
    assert done.returncode == 0, done.stderr
    for p in snapshot_paths(whole):
        assert p.read_bytes() == (out / p.name).read_bytes(), p.name
    assert (out / "sinks.csv").read_bytes() == (whole / "sinks.csv").read_bytes()
