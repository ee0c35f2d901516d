"""The decomposition (docs/design.md §4) against one-rank runs.

The same scene on 1, 2, 3 and 4 MPI ranks gives the same particles and pair
sums, bit for bit, with snapshot rows in the same order, also with
hydrodynamics, direct-summation gravity and individual time steps together
(with tree gravity: within the tree's error); the clustered case
keeps the work balanced; particles that cross rank boundaries and the
periodic edge keep their IDs, masses and fields; a failure on one rank
stops every rank with one message and leaves no output behind.
scripts/validation/validate_decomposition.py runs the full-size checks (N = 64^3 and a
100k Plummer sphere)."""

from __future__ import annotations

import shutil

import h5py
import numpy as np
import pytest

from consph import tools as ct
from snapshot_util import by_id, number

FIELDS = ("Coordinates", "Velocities", "Masses", "Density", "SmoothingLength",
          "PartitionOfUnity", "NeighbourCount")

#: A strongly clustered set: a Plummer sphere in its open bounding box.
PLUMMER = {"initial_conditions.generator": "plummer",
           "initial_conditions.n_particles": 20000,
           "initial_conditions.boundary": "open",
           "sph.neighbours.n": 100}


def mpirun(ranks: int) -> str:
    exe = shutil.which("mpirun")
    if exe is None:
        pytest.fail("mpirun not found (scripts/setup installs mpich)", pytrace=False)
    return f"{exe} -n {ranks}"


def read(path, fields=FIELDS):
    with h5py.File(path, "r") as f:
        g = f["PartType0"]
        raw_ids = g["ParticleIDs"][...]
        tol = number(f["Parameters"].attrs["sph.h_tolerance"])
        return raw_ids, by_id(raw_ids, *(g[k][...] for k in fields)), tol


def assert_same(one, many, fields=FIELDS):
    """Snapshots *one* and *many* hold the same particles, bit for bit, in
    the same row order."""
    raw1, (ids1, *a1), _ = read(one, fields)
    raw2, (ids2, *a2), _ = read(many, fields)
    assert np.array_equal(raw1, raw2), "row order depends on the rank count"
    assert np.array_equal(ids1, ids2)
    for name, x1, x2 in zip(fields, a1, a2):
        assert np.array_equal(x1, x2), name


@pytest.fixture(scope="module")
def plummer_one(scene, tmp_path_factory):
    out = tmp_path_factory.mktemp("plummer_1")
    ct.run(scene, out, PLUMMER, threads=2, timeout=600)
    return out


@pytest.mark.parametrize("ranks", [2, pytest.param(3, marks=pytest.mark.slow),
                                   pytest.param(4, marks=pytest.mark.slow)])
def test_ranks_match_one(make_case, scene, tmp_path, ranks):
    one = make_case("periodic")
    out = tmp_path / f"ranks_{ranks}"
    ct.run(scene, out, one.sets, threads=1, mpirun=mpirun(ranks), timeout=600)
    assert_same(one.snapshot, out / "snapshot_0000.hdf5")
    d1, d2 = ct.step_row(one.diagnostics, 0), ct.step_row(out, 0)
    assert d2["pair_interactions"] == d1["pair_interactions"]
    tol = 1e-6
    # Means are MPI reductions: their last bits may differ.
    for col in ("n_particles", "m0_mean", "m0_std", "neighbours_mean"):
        assert d2[col] == pytest.approx(d1[col], rel=10 * tol), col
    assert d1["imbalance"] == 1.0 and d1["ghosts"] == 0
    assert 1.0 <= d2["imbalance"] < 1.1
    assert d2["ghosts"] > 0 and d2["bytes_sent"] > 0


def test_open_box_two_ranks_match_one(make_case, scene, tmp_path):
    one = make_case("open")
    out = tmp_path / "open_2"
    ct.run(scene, out, one.sets, threads=1, mpirun=mpirun(2), timeout=600)
    assert_same(one.snapshot, out / "snapshot_0000.hdf5")


@pytest.mark.parametrize("ranks", [2, pytest.param(3, marks=pytest.mark.slow),
                                   pytest.param(4, marks=pytest.mark.slow)])
def test_clustered_ranks_match_one_and_balance(plummer_one, scene, tmp_path, ranks):
    out = tmp_path / f"plummer_{ranks}"
    ct.run(scene, out, PLUMMER, threads=1, mpirun=mpirun(ranks), timeout=600)
    assert_same(plummer_one / "snapshot_0000.hdf5", out / "snapshot_0000.hdf5")
    row = ct.step_row(out, 0)
    assert row["imbalance"] <= 1.10, f"most loaded rank does {row['imbalance']:.3f}x the mean"
    assert row["pair_interactions"] >= ct.step_row(plummer_one, 0)["pair_interactions"]


#: Hydrodynamics, self-gravity and individual time steps together: the
#: Evrard collapse (problems/evrard.toml: ideal gas, viscosity with Balsara,
#: adaptive softening, individual steps by default) at 2000 particles for 28
#: steps to t = 0.4, where the steps spread over the bins (n_active from 1 to
#: N) and the gas falls in.
EVRARD = ct.REPO / "problems" / "evrard.toml"
EVRARD_SMALL = {"initial_conditions.n_particles": 2000, "time.end": 0.4,
                "output.snapshot_times": []}
EVRARD_FIELDS = ("Coordinates", "Velocities", "Acceleration", "Density", "InternalEnergy",
                 "SmoothingLength")
#: Tree gravity on 3 and 4 ranks against 1, at t = 0.4: bounds on the p99 over
#: the particles of |x_n - x_1| / mean |x_1| for vectors and |x_n / x_1 - 1| for
#: scalars, about 3x the larger p99 measured on 3 and 4 ranks (in the comment).
TREE_BOUNDS = {"Coordinates": 1.2e-4,      # measured 2.6e-5 (3 ranks), 3.7e-5 (4)
               "Velocities": 7.5e-4,       # measured 1.8e-4, 2.5e-4
               "Acceleration": 2e-3,       # measured 6.2e-4, 6.6e-4
               "Density": 5e-4,            # measured 1.1e-4, 1.6e-4
               "InternalEnergy": 5e-4,     # measured 1.2e-4, 1.7e-4
               "SmoothingLength": 1.6e-4}  # measured 3.7e-5, 5.2e-5
#: Energies in diagnostics.csv are sums reduced over the ranks: their last
#: bits may differ (largest relative difference measured 4.2e-14, e_int).
ENERGY_RTOL = 1.3e-13


@pytest.fixture(scope="module")
def evrard_one(tmp_path_factory):
    """Factory: the one-rank Evrard run with gravity.solver *solver*, run once."""
    done = {}

    def get(solver: str):
        if solver not in done:
            out = tmp_path_factory.mktemp(f"evrard_{solver}_1")
            ct.run(EVRARD, out, {**EVRARD_SMALL, "gravity.solver": solver}, threads=2,
                   timeout=600)
            done[solver] = out
        return done[solver]

    return get


def run_evrard(tmp_path, solver: str, ranks: int):
    out = tmp_path / f"evrard_{solver}_{ranks}"
    ct.run(EVRARD, out, {**EVRARD_SMALL, "gravity.solver": solver}, threads=1,
           mpirun=mpirun(ranks), timeout=900)
    return out


def assert_same_steps(one, many, cols=("step", "time", "dt", "synchronised")):
    """The same number of steps, with the same *cols* in diagnostics.csv."""
    r1, rn = ct.read_diagnostics(one), ct.read_diagnostics(many)
    assert len(r1) == len(rn), (len(r1), len(rn))
    for col in cols:
        assert [r[col] for r in r1] == [r[col] for r in rn], col
    return r1, rn


@pytest.mark.slow
@pytest.mark.parametrize("ranks", [3, 4])
def test_hydro_gravity_individual_steps_ranks_match_one(evrard_one, tmp_path, ranks):
    """With direct-summation gravity (summed in global order) every snapshot
    on 3 and 4 ranks is the one-rank file, bit for bit: every dataset (rows
    in the same order) and every attribute; the time line and the bins are
    the same, and the energies agree to the rounding of their reductions.
    Most steps keep the last sort's order and places (`sorted` 0, nothing
    migrated), which must not break the identity."""
    one = evrard_one("direct")
    many = run_evrard(tmp_path, "direct", ranks)
    snaps1, snapsn = ct.snapshot_paths(one), ct.snapshot_paths(many)
    assert [p.name for p in snaps1] == [p.name for p in snapsn] and len(snaps1) == 2, snapsn
    assert ct.snapshot_time(snaps1[-1]) == pytest.approx(0.4, rel=1e-12)
    for a, b in zip(snaps1, snapsn):
        diff = ct.hdf5_differences(a, b)
        assert not diff, f"{b.name} on {ranks} ranks differs from 1 rank: {diff}"
    r1, rn = assert_same_steps(one, many)
    assert len({r["n_active"] for r in r1}) > 10, "the run used few bins"
    assert min(r["n_active"] for r in r1) < 0.01 * EVRARD_SMALL["initial_conditions.n_particles"]
    unsorted = [r for r in rn if r["sorted"] == 0]
    assert len(unsorted) > len(rn) / 3, [r["sorted"] for r in rn]
    assert all(r["migrated"] == 0 for r in unsorted)
    for col in ("n_active", "n_woken", "sorted", "rho_max", "min_separation", "gravity_interactions",
                *(c for c in r1[0] if c.startswith("bin_"))):
        assert [r[col] for r in r1] == [r[col] for r in rn], col
    for col in ("e_kin", "e_int", "e_pot", "e_tot", "e_visc"):
        for x, y in zip(r1, rn):
            if np.isnan(x[col]):  # e_pot, e_tot: NaN on unsynchronised rows
                assert np.isnan(y[col]), (col, x["step"])
            else:
                assert y[col] == pytest.approx(x[col], rel=ENERGY_RTOL, abs=1e-300), \
                    (col, x["step"])


BOSS = ct.POU_SCENE.parents[1] / "problems" / "boss_bodenheimer_nosinks.toml"


@pytest.mark.slow
def test_limiter_wake_ups_across_ranks_match_one_rank(tmp_path):
    """The limiter's later passes (from particles a bound shortened, in
    groups whose halos need not hold their neighbours on other ranks) give
    the one-rank wake-ups on 2 ranks: the 4000-particle collapse with
    direct gravity to 1e-15 g/cm3 wakes particles (step 102: 4 of them) and
    every snapshot, the two density marks' included, is the one-rank file
    bit for bit. (Before the later passes paired the shortened particles
    with every rank's own particles, the 2-rank run woke none at step 102
    and its snapshots from the first mark on differed: Coordinates by
    3e-9.)"""
    sets = {"initial_conditions.n_particles": 4000, "time.stop_density_g_cm3": 1e-15,
            "output.snapshot_densities_g_cm3": [1e-16, 3e-16], "gravity.solver": "direct"}
    one, two = tmp_path / "one", tmp_path / "two"
    # One rank on both cores (the results do not depend on the threads).
    ct.run(BOSS, one, sets, threads=2, timeout=600)
    ct.run(BOSS, two, sets, threads=1, mpirun=mpirun(2), timeout=900)
    r1, r2 = assert_same_steps(one, two, cols=("step", "time", "dt", "n_active", "n_woken"))
    assert sum(r["n_woken"] for r in r1) > 0, "no wake-ups: the test tests nothing"
    snaps1, snaps2 = ct.snapshot_paths(one), ct.snapshot_paths(two)
    assert [p.name for p in snaps1] == [p.name for p in snaps2] and len(snaps1) == 6, snaps2
    for a, b in zip(snaps1, snaps2):
        diff = ct.hdf5_differences(a, b)
        assert not diff, f"{b.name} on 2 ranks differs from 1 rank: {diff}"


@pytest.mark.slow
@pytest.mark.parametrize("ranks", [3, 4])
def test_hydro_tree_gravity_individual_steps_ranks_match_one(evrard_one, tmp_path, ranks):
    """With tree gravity the ranks' locally essential trees differ from the
    one-rank tree, so the accelerations agree within the tree's error only
    (README, docs/gravity.md): after 28 steps the final snapshot's fields
    agree within TREE_BOUNDS, and the steps nearly so."""
    one = evrard_one("tree")
    many = run_evrard(tmp_path, "tree", ranks)
    a = ct.read_by_id(ct.snapshot_paths(one)[-1], EVRARD_FIELDS)
    b = ct.read_by_id(ct.snapshot_paths(many)[-1], EVRARD_FIELDS)
    assert a["Time"] == b["Time"] == pytest.approx(0.4, rel=1e-12)
    assert np.array_equal(a["ParticleIDs"], b["ParticleIDs"])
    for name, bound in TREE_BOUNDS.items():
        x1, xn = a[name], b[name]
        if x1.ndim == 2:
            d = np.linalg.norm(xn - x1, axis=1) / np.linalg.norm(x1, axis=1).mean()
        else:
            d = np.abs(xn / x1 - 1)
        p99 = float(np.percentile(d, 99))
        assert p99 <= bound, f"{name}: p99 {p99:.2e} on {ranks} ranks (bound {bound:.1e})"
        assert p99 > 0 or name == "Coordinates", f"{name} identical: is the tree in use?"
    # The same 29 rows with the same synchronised pattern; the step sizes
    # follow the accelerations: largest relative difference 8.9e-4 on 3 ranks,
    # 2.8e-3 on 4.
    r1, rn = assert_same_steps(one, many, ("step", "synchronised"))
    for x, y in zip(r1[1:], rn[1:]):
        assert y["dt"] == pytest.approx(x["dt"], rel=9e-3), x["step"]
    n = EVRARD_SMALL["initial_conditions.n_particles"]
    for x, y in zip(r1, rn):  # the bins may differ by a particle or two (878 vs 879 seen)
        assert abs(x["n_active"] - y["n_active"]) <= 0.01 * n, (x["step"], x["n_active"],
                                                                y["n_active"])


def write_moving_ic(path, n=3000, seed=5):
    """Random particles in the periodic unit box with random velocities of
    order one box per unit time, and unequal masses."""
    rng = np.random.default_rng(seed)
    with h5py.File(path, "w") as f:
        h = f.create_group("Header")
        h.attrs["BoxSize"] = 1.0
        h.attrs["Periodic"] = 1
        g = f.create_group("PartType0")
        g["Coordinates"] = rng.random((n, 3))
        g["Velocities"] = rng.normal(0.0, 1.0, (n, 3))
        g["Masses"] = (1.0 + rng.random(n)) / (1.5 * n)
        g["InternalEnergy"] = rng.random(n)
        g["ParticleIDs"] = rng.permutation(np.arange(10, 10 + n, dtype=np.uint64) * 7)
    return n


def test_drifting_particles_keep_ids_masses_and_fields(scene, tmp_path):
    """Particles that cross rank boundaries and the periodic edge over five
    steps keep their IDs, masses and internal energies, land where the
    drift puts them, and give the same densities as on one rank, also when
    the ranges are rebalanced at every step."""
    ic = tmp_path / "moving.hdf5"
    n = write_moving_ic(ic)
    sets = {"initial_conditions.generator": "file", "initial_conditions.file": str(ic),
            "initial_conditions.n_particles": n, "sph.neighbours.n": 64,
            "time.end": 0.25, "time.max_dt": 0.05}
    one, two = tmp_path / "one", tmp_path / "two"
    ct.run(scene, one, sets, threads=2, timeout=600)
    ct.run(scene, two, {**sets, "domain.max_imbalance": 1.0}, threads=1,
           mpirun=mpirun(2), timeout=600)
    fields = FIELDS + ("InternalEnergy",)
    assert_same(one / "snapshot_0001.hdf5", two / "snapshot_0001.hdf5", fields)
    rows = ct.read_diagnostics(two)
    assert [int(r["step"]) for r in rows] == list(range(6))
    assert sum(r["migrated"] for r in rows[1:]) > 0.05 * n * 5
    with h5py.File(ic) as f:
        g = f["PartType0"]
        ids0, x0, v0, m0, u0 = by_id(g["ParticleIDs"][...], g["Coordinates"][...],
                                     g["Velocities"][...], g["Masses"][...],
                                     g["InternalEnergy"][...])
    with h5py.File(two / "snapshot_0001.hdf5") as f:
        g = f["PartType0"]
        t = float(f["Header"].attrs["Time"])
        ids, x, v, m, u = by_id(g["ParticleIDs"][...], g["Coordinates"][...],
                                g["Velocities"][...], g["Masses"][...],
                                g["InternalEnergy"][...])
    assert t == pytest.approx(0.25, rel=1e-12)
    assert np.array_equal(ids, ids0)
    assert np.array_equal(m, m0) and np.array_equal(u, u0) and np.array_equal(v, v0)
    crossed = np.floor(x0 + v0 * t) != 0
    assert crossed.any(axis=1).mean() > 0.1, "too few particles crossed the edge"
    d = x - np.mod(x0 + v0 * t, 1.0)
    d -= np.round(d)
    assert np.abs(d).max() < 1e-12
    assert ((x >= 0) & (x < 1)).all()


def run_expect_failure(argv, env=None):
    proc = ct.call(argv, timeout=120, env=env)
    assert proc.returncode != 0, "a failing rank let the run succeed"
    return proc.stderr


def test_bad_slab_on_one_rank_stops_all(scene, tmp_path):
    """A bad value in the rows that rank 1 reads stops both ranks with one
    message naming the file; no output is written."""
    ic = tmp_path / "bad.hdf5"
    n = write_moving_ic(ic, n=2000)
    with h5py.File(ic, "r+") as f:
        m = f["PartType0/Masses"]
        bad = m[...]
        bad[n - 10] = -1.0  # in the second half: rank 1's slab
        m[...] = bad
    out = tmp_path / "out"
    argv = ct.command("run", scene, out, {"initial_conditions.generator": "file",
                                          "initial_conditions.file": str(ic),
                                          "initial_conditions.n_particles": n,
                                          "sph.neighbours.n": 64},
                      threads=1, mpirun=mpirun(2))
    err = run_expect_failure(argv)
    lines = [ln for ln in err.splitlines() if ln.startswith("error")]
    assert len(lines) == 1, err
    assert str(ic) in lines[0] and "rank 1" in lines[0], err
    assert not (out / "snapshot_0000.hdf5").exists()


def test_failed_write_on_one_rank_stops_all(scene, tmp_path):
    """A snapshot write that fails on rank 1 stops both ranks with one
    message, and neither the snapshot nor its temporary file is left."""
    import os
    out = tmp_path / "out"
    argv = ct.command("run", scene, out, {"initial_conditions.generator": "halton",
                                          "initial_conditions.n_particles": 4096,
                                          "sph.neighbours.n": 64},
                      threads=1, mpirun=mpirun(2))
    err = run_expect_failure(argv, env={**os.environ, "CONSPH_FAULT": "snapshot_write:1"})
    lines = [ln for ln in err.splitlines() if ln.startswith("error")]
    assert len(lines) == 1 and "snapshot" in lines[0], err
    left = [p.name for p in (out.iterdir() if out.exists() else [])
            if p.suffix in (".hdf5", ".partial")]
    assert not left, left


def test_ic_file_from_two_ranks_matches_one(scene, tmp_path):
    """`consph ic` on two ranks writes the one-rank file: each rank its slab
    of the rows, in the generator's order."""
    sets = {"initial_conditions.generator": "random", "initial_conditions.n_particles": 5000}
    one, two = tmp_path / "one.hdf5", tmp_path / "two.hdf5"
    ct.ic(scene, one, sets, timeout=120)
    argv = ct.command("ic", scene, two, sets, mpirun=mpirun(2))
    proc = ct.call(argv, timeout=120)
    assert proc.returncode == 0, proc.stderr
    with h5py.File(one) as a, h5py.File(two) as b:
        for k in ("ParticleIDs", "Coordinates", "Velocities", "Masses", "InternalEnergy"):
            assert np.array_equal(a["PartType0"][k][...], b["PartType0"][k][...]), k
        assert int(b["Header"].attrs["NumPart_Total"][0]) == 5000


@pytest.mark.parametrize("correction", ["shepard", "consistent_shepard"])
def test_shepard_schemes_on_two_ranks_match_one(tmp_path, correction):
    """The Shepard schemes' snapshots on 2 ranks are the one-rank files bit
    for bit, PartitionOfUnity included: the reduced Sod tube (9216, n = 100,
    to t = 0.02). (Before the factors were kept by own-particle order, the
    scatter halo's ghosts in front of the own particles made the 2-rank
    PartitionOfUnity skip its division by S: 4606 of 9216 rows differed,
    1.0 against 0.785.)"""
    sets = {"initial_conditions.n_particles": 9216, "time.end": 0.02,
            "sph.correction": correction, "sph.neighbours.n": 100,
            "output.snapshot_times": []}
    sod = ct.REPO / "problems" / "sod.toml"
    one, two = tmp_path / "one", tmp_path / "two"
    ct.run(sod, one, sets, threads=1, timeout=600)
    ct.run(sod, two, sets, threads=1, mpirun=mpirun(2), timeout=900)
    snaps1, snaps2 = ct.snapshot_paths(one), ct.snapshot_paths(two)
    assert [p.name for p in snaps1] == [p.name for p in snaps2] and len(snaps1) == 2
    for a, b in zip(snaps1, snaps2):
        diff = ct.hdf5_differences(a, b)
        assert not diff, f"{b.name} on 2 ranks differs from 1 rank: {diff}"
