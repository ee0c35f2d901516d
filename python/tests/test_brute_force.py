"""consph's density, neighbour counts and partition-of-unity moments equal a
brute-force numpy sum over all pairs (sph_reference.py), to rounding."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from consph import tools as ct
from snapshot_util import CASES, KERNEL_CASES, text

RTOL = 1e-9  # summation order only


@pytest.fixture(scope="module", params=[*CASES, *(pytest.param(k, marks=pytest.mark.slow)
                                                  for k in KERNEL_CASES)])
def checked(request, make_case):
    """(case, code values, reference values) per case."""
    from sph_reference import pair_sums

    case = make_case(request.param)
    with h5py.File(case.snapshot, "r") as f:
        g = f["PartType0"]
        code = {k: g[k][...] for k in ("Coordinates", "SmoothingLength", "Masses",
                                       "Density", "NeighbourCount", "PartitionOfUnity")}
        kernel = text(f["Parameters"].attrs["sph.kernel"])
    ref = pair_sums(code["Coordinates"], code["SmoothingLength"], code["Masses"],
                    kernel, box=None if case.is_open else 1.0)
    return case, code, ref


def test_density(checked):
    _, code, ref = checked
    assert np.allclose(code["Density"], ref["rho"], rtol=RTOL, atol=0)


def test_neighbour_count(checked):
    _, code, ref = checked
    assert np.array_equal(code["NeighbourCount"], ref["count"])


def test_partition_of_unity(checked):
    _, code, ref = checked
    assert np.allclose(code["PartitionOfUnity"], ref["m0"], rtol=RTOL, atol=0)


def test_moment_diagnostics(checked):
    case, _, ref = checked
    row = ct.step_row(case.diagnostics, 0)
    for name in ("grad_m0", "m1"):
        assert row[f"{name}_mean"] == pytest.approx(ref[name].mean(), rel=1e-8), name
        assert row[f"{name}_max"] == pytest.approx(ref[name].max(), rel=1e-8), name
