"""The same scene on 1, 2 and 3 MPI ranks gives the same particles and pair
sums, bit for bit (DESIGN.md section 3: sums in a canonical order), and the
work is balanced."""

from __future__ import annotations

import shutil

import h5py
import numpy as np
import pytest

import consph_tools as ct
from snapshot_util import by_id, number

FIELDS = ("Coordinates", "Masses", "Density", "SmoothingLength", "PartitionOfUnity",
          "NeighbourCount")


def read(path):
    with h5py.File(path, "r") as f:
        g = f["PartType0"]
        tol = number(f["Parameters"].attrs["sph.h_tolerance"])
        return by_id(g["ParticleIDs"][...], *(g[k][...] for k in FIELDS)), tol


@pytest.mark.parametrize("ranks", [2, 3])
def test_ranks_match_one(make_case, scene, tmp_path, ranks):
    mpirun = shutil.which("mpirun")
    if mpirun is None:
        pytest.fail("mpirun not found (scripts/setup installs mpich)", pytrace=False)
    one = make_case("periodic")
    out = tmp_path / f"ranks_{ranks}"
    ct.run(scene, out, one.sets, threads=1, mpirun=f"{mpirun} -n {ranks}", timeout=600)
    (ids1, *a1), tol = read(one.snapshot)
    (ids2, *a2), _ = read(out / "snapshot_0000.hdf5")
    assert np.array_equal(ids1, ids2)
    for name, x1, x2 in zip(FIELDS, a1, a2):
        assert np.array_equal(x1, x2), name
    d1, d2 = ct.step_row(one.diagnostics, 0), ct.step_row(out, 0)
    assert d2["pair_interactions"] == d1["pair_interactions"]
    # Means are MPI reductions: their last bits may differ.
    for col in ("n_particles", "m0_mean", "m0_std", "neighbours_mean"):
        assert d2[col] == pytest.approx(d1[col], rel=10 * tol), col
    assert d1["imbalance"] == 1.0
    assert 1.0 <= d2["imbalance"] < 1.1
