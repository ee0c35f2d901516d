"""`consph ic` writes initial conditions that `consph run` with
generator = "file" reads back unchanged (coordinates, IDs, masses)."""

from __future__ import annotations

import h5py
import numpy as np

import consph_tools as ct
from snapshot_util import by_id

SETS = {"initial_conditions.generator": "random", "initial_conditions.seed": 7,
        "initial_conditions.n_particles": 4096, "sph.neighbours.n": 64}


def read(path):
    with h5py.File(path, "r") as f:
        g = f["PartType0"]
        return by_id(g["ParticleIDs"][...], g["Coordinates"][...], g["Masses"][...])


def test_ic_then_run_from_file(scene, tmp_path):
    ic_file = tmp_path / "ic.hdf5"
    ct.ic(scene, ic_file, SETS)
    assert ic_file.is_file(), "consph ic wrote no file"
    with h5py.File(ic_file, "r") as f:
        assert {"Header", "Units", "PartType0"} <= set(f)
        assert list(f["Header"].attrs["NumPart_Total"])[0] == 4096
    out = tmp_path / "run"
    ct.run(scene, out, {**SETS, "initial_conditions.generator": "file",
                        "initial_conditions.file": str(ic_file)})
    ids0, x0, m0 = read(ic_file)
    ids1, x1, m1 = read(out / "snapshot_0000.hdf5")
    assert len(ids0) == 4096 and len(np.unique(ids0)) == 4096
    assert np.array_equal(ids0, ids1)
    assert np.array_equal(x0, x1), "coordinates changed through ic -> run"
    assert np.array_equal(m0, m1), "masses changed through ic -> run"


def test_bad_input_fails_cleanly(scene, tmp_path):
    """A bad --set value exits non-zero with a message and no snapshot."""
    out = tmp_path / "bad"
    try:
        ct.run(scene, out, {"sph.kernel": "no_such_kernel"}, timeout=120)
    except ct.ConsphError as err:
        assert "stderr" in str(err) and "kernel" in str(err)
    else:
        raise AssertionError("consph accepted sph.kernel = no_such_kernel")
    assert not (out / "snapshot_0000.hdf5").exists()
