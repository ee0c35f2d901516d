"""Direct summation is the same bit for bit on any number of ranks
(docs/gravity.md: "`solver = "direct"` gathers every rank's particles and
sums them in global order, so its accelerations are the same bit for bit on
any number of ranks"; README and docs/gravity.md "Two ranks ... Direct
summation is the same bit for bit").

A 4000-particle Plummer sphere at time.end = 0 with `gravity.solver =
"direct"`, on 1, 2 and 3 ranks: after sorting by ParticleIDs, Acceleration
and Potential are compared for exact equality of their bits (no tolerance).
A few seconds per run on 2 cores.
"""

from __future__ import annotations

import numpy as np
import pytest

from consph import tools as ct

PLUMMER = ct.REPO / "problems" / "plummer.toml"
SETS = {"initial_conditions.n_particles": 4000, "time.end": 0.0,
        "gravity.solver": "direct"}
TIMEOUT = 300  # seconds per run: a hang fails instead of stalling


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict:
    base = tmp_path_factory.mktemp("direct_ranks")
    out = {}
    for ranks in (1, 2, 3):
        out[ranks] = base / f"ranks{ranks}"
        ct.run(PLUMMER, out[ranks], SETS, threads=1, mpirun=ct.mpirun_prefix(ranks),
               timeout=TIMEOUT)
    return out


def fields(run) -> dict:
    return ct.read_by_id(run / "snapshot_0000.hdf5",
                         ["Acceleration", "Potential", "Coordinates", "Masses"])


def bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


@pytest.mark.parametrize("ranks", [2, 3])
def test_direct_summation_is_the_same_bit_for_bit_on_more_ranks(runs, ranks):
    one, many = fields(runs[1]), fields(runs[ranks])
    assert np.array_equal(one["ParticleIDs"], many["ParticleIDs"])
    # The inputs are the same bits (else the comparison would mean nothing).
    for name in ("Coordinates", "Masses"):
        assert np.array_equal(bits(one[name]), bits(many[name])), name
    for name in ("Acceleration", "Potential"):
        a, b = one[name], many[name]
        assert np.all(np.isfinite(a)) and np.any(a != 0.0), name
        same = bits(a) == bits(b)
        if not same.all():
            rel = np.abs(a - b) / np.maximum(np.abs(a), np.finfo(float).tiny)
            pytest.fail(f"{name}: {np.count_nonzero(~same)} of {same.size} values differ "
                        f"between 1 and {ranks} ranks (largest relative difference "
                        f"{rel.max():.2e})")
