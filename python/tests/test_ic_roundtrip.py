"""`consph ic` writes initial conditions that `consph run` with
generator = "file" reads back unchanged (coordinates, IDs, masses)."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from consph import tools as ct
from snapshot_util import by_id

SETS = {"initial_conditions.generator": "random", "initial_conditions.seed": 7,
        "initial_conditions.n_particles": 4096, "sph.neighbours.n": 64}


def read(path):
    with h5py.File(path, "r") as f:
        g = f["PartType0"]
        return by_id(g["ParticleIDs"][...], g["Coordinates"][...], g["Masses"][...])


def test_ic_then_run_from_file(scene, tmp_path):
    ic_file = tmp_path / "ic.hdf5"
    ct.ic(scene, ic_file, SETS, timeout=300)
    assert ic_file.is_file(), "consph ic wrote no file"
    with h5py.File(ic_file, "r") as f:
        assert {"Header", "Units", "PartType0"} <= set(f)
        assert list(f["Header"].attrs["NumPart_Total"])[0] == 4096
    out = tmp_path / "run"
    ct.run(scene, out, {**SETS, "initial_conditions.generator": "file",
                        "initial_conditions.file": str(ic_file)}, timeout=300)
    ids0, x0, m0 = read(ic_file)
    ids1, x1, m1 = read(out / "snapshot_0000.hdf5")
    assert len(ids0) == 4096 and len(np.unique(ids0)) == 4096
    assert np.array_equal(ids0, ids1)
    assert np.array_equal(x0, x1), "coordinates changed through ic -> run"
    assert np.array_equal(m0, m1), "masses changed through ic -> run"


def test_bad_input_fails_cleanly(scene, tmp_path):
    """A bad --set value exits non-zero with one `error:` line on stderr that
    names the key and the bad value, no panic, and no output folder. The
    checks read the process's own stderr (ConsphError.stderr), not the error
    message, which holds the argv and so every word of the --set."""
    out = tmp_path / "bad"
    with pytest.raises(ct.ConsphError) as info:
        ct.run(scene, out, {"sph.kernel": "no_such_kernel"}, timeout=120)
    err = info.value
    assert not err.timed_out, err
    assert err.returncode not in (None, 0), err
    lines = err.stderr.strip().splitlines()
    errors = [line for line in lines if line.startswith("error:")]
    assert len(errors) == 1, f"want one error: line on stderr, got:\n{err.stderr}"
    line = errors[0]
    # e.g. "error: problems/partition_of_unity.toml: --set sph.kernel="no_such_kernel":
    #       unknown variant `no_such_kernel`, expected one of `wendland_c2`, ...; in `sph.kernel`"
    assert "--set sph.kernel=" in line, line
    assert "unknown variant `no_such_kernel`" in line, line
    assert "`wendland_c2`" in line and "`cubic_spline`" in line, line
    assert "panicked" not in err.stderr, err.stderr
    assert not out.exists(), f"a refused run left {out} behind"
