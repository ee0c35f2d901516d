"""yt and pynbody read consph snapshots (through python/consph/yt_frontend.py) and
see the same positions, masses and densities as h5py, in code and cgs units."""

from __future__ import annotations

import warnings

import h5py
import numpy as np
import pytest

from consph import yt_frontend as consph_yt
from snapshot_util import by_id, units


def h5_gas(case):
    """IDs, coordinates, masses, densities, smoothing lengths (sorted by ID) and units."""
    with h5py.File(case.snapshot, "r") as f:
        g = f["PartType0"]
        arrays = by_id(g["ParticleIDs"][...], g["Coordinates"][...], g["Masses"][...],
                       g["Density"][...], g["SmoothingLength"][...])
        return arrays, units(f)


def test_yt(case):
    (ids, x, m, rho, H), U = h5_gas(case)
    ds = consph_yt.load(case.snapshot)
    ad = ds.all_data()
    yid, yx, ym, yrho, yH = by_id(
        ad["PartType0", "ParticleIDs"].d.astype(np.uint64),
        ad["PartType0", "Coordinates"], ad["PartType0", "Masses"],
        ad["PartType0", "Density"], ad["PartType0", "SmoothingLength"])
    assert np.array_equal(yid, ids)
    code = ds.arr(yx, "code_length")
    assert np.allclose(code.to("code_length").d, x, rtol=1e-12, atol=0)
    assert np.allclose(code.to("cm").d, x * U["L"], rtol=1e-10)
    assert np.allclose(ds.arr(ym, "code_mass").to("g").d, m * U["M"], rtol=1e-10)
    assert np.allclose(ds.arr(yrho, "code_mass/code_length**3").to("g/cm**3").d,
                       rho * U["M"] / U["L"] ** 3, rtol=1e-10)
    assert np.allclose(ds.arr(yH, "code_length").to("code_length").d, H, rtol=1e-12)
    assert float(ds.length_unit.to("cm")) == pytest.approx(U["L"], rel=1e-10)
    assert float(ds.mass_unit.to("g")) == pytest.approx(U["M"], rel=1e-10)
    assert float(ds.time_unit.to("s")) == pytest.approx(U["T"], rel=1e-8)
    assert not ds.cosmological_simulation
    lo, hi = ds.domain_left_edge.to("code_length").d, ds.domain_right_edge.to("code_length").d
    assert np.all(lo <= x.min(axis=0)) and np.all(hi >= x.max(axis=0))
    if case.is_open:
        assert not any(ds.periodicity)
    else:
        assert np.allclose(lo, 0) and np.allclose(hi, 1) and all(ds.periodicity)


def test_pynbody(case):
    (ids, x, m, rho, H), U = h5_gas(case)
    snap = consph_yt.load_pynbody(case.snapshot)
    gas = snap.gas
    assert len(gas) == len(ids)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Unable to infer units")
        pid, px, pm, prho, pH = by_id(np.asarray(gas["iord"]), gas["pos"].in_units("cm"),
                                      gas["mass"].in_units("g"),
                                      gas["rho"].in_units("g cm**-3"),
                                      gas["smooth"].in_units("cm"))
    assert np.array_equal(pid.astype(np.uint64), ids)
    assert np.allclose(px, x * U["L"], rtol=1e-10)
    assert np.allclose(pm, m * U["M"], rtol=1e-10)
    assert np.allclose(prho, rho * U["M"] / U["L"] ** 3, rtol=1e-10)
    assert np.allclose(pH, H * U["L"], rtol=1e-10)
    assert float(snap.properties["time"].in_units("s")) == 0.0
