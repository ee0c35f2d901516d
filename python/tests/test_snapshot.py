"""The snapshot and diagnostics.csv contracts (docs/design.md §5), read with h5py.

Runs on the small halton snapshots of conftest.CASES: periodic, open box and
cgs units (N = 4096, n = 128).
"""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from consph import tools as ct
from snapshot_util import (CONV, G_CGS, MSUN_G, N_NEIGH, N_SMALL, PC_CM, attr_dtype,
                           box_volume, by_id, number, text, units)

#: dataset -> (shape after N, dtype kind+size, conversion factor as f(units))
DATASETS = {
    "Coordinates": ((3,), "f8", lambda u: u["L"]),
    "Velocities": ((3,), "f8", lambda u: u["V"]),
    "Masses": ((), "f8", lambda u: u["M"]),
    "ParticleIDs": ((), "u8", lambda u: 1.0),
    "Density": ((), "f8", lambda u: u["M"] / u["L"] ** 3),
    "SmoothingLength": ((), "f8", lambda u: u["L"]),
    "InternalEnergy": ((), "f8", lambda u: u["V"] ** 2),
    "Pressure": ((), "f8", lambda u: u["M"] / (u["L"] * u["T"] ** 2)),
    "NeighbourCount": ((), "u4", lambda u: 1.0),
    "PartitionOfUnity": ((), "f8", lambda u: 1.0),
}
DIAG_COLUMNS = ("step time dt n_particles e_kin e_int e_pot e_tot px py pz lx ly lz "
                "rho_max m0_mean m0_std m0_min m0_max m1_mean m1_max grad_m0_mean "
                "grad_m0_max neighbours_mean neighbours_min neighbours_max "
                "pair_interactions wall_step").split()
FLAGS = ("Flag_Sfr", "Flag_Cooling", "Flag_StellarAge", "Flag_Metals",
         "Flag_Feedback", "Flag_DoublePrecision")


def gas(case, name):
    with h5py.File(case.snapshot, "r") as f:
        return f["PartType0"][name][...]


def test_header(case):
    with h5py.File(case.snapshot, "r") as f:
        h = f["Header"]
        for name in ("NumPart_ThisFile", "NumPart_Total", "NumPart_Total_HighWord"):
            a = h.attrs[name]
            assert a.shape == (6,) and a.dtype.kind in "iu", (name, a)
        assert list(h.attrs["NumPart_Total"]) == [N_SMALL, 0, 0, 0, 0, 0]
        assert list(h.attrs["NumPart_ThisFile"]) == [N_SMALL, 0, 0, 0, 0, 0]
        assert not np.any(h.attrs["NumPart_Total_HighWord"])
        mt = h.attrs["MassTable"]
        assert mt.shape == (6,) and mt.dtype.kind == "f" and not np.any(mt)
        for name in ("Time", "Redshift"):
            assert np.shape(h.attrs[name]) == () and float(h.attrs[name]) == 0.0, name
        assert number(h.attrs["NumFilesPerSnapshot"]) == 1
        assert number(h.attrs["Dimension"]) == 3
        code_type = attr_dtype(h, "Code")
        info = h5py.check_string_dtype(code_type)
        assert info is not None and info.length is not None, \
            f"Code must be a fixed-length string, is {code_type}"
        assert text(h.attrs["Code"]).rstrip("\0").split()[0] == "consph"
        if not case.is_open:
            assert np.shape(h.attrs["BoxSize"]) == (), "BoxSize must be scalar for a cube"
            assert float(h.attrs["BoxSize"]) == 1.0


def test_header_gadget_flags(case):
    with h5py.File(case.snapshot, "r") as f:
        missing = [k for k in FLAGS if k not in f["Header"].attrs]
        assert not missing, f"Header lacks {missing}"
        assert number(f["Header"].attrs["Flag_DoublePrecision"]) == 1


def test_units(case):
    with h5py.File(case.snapshot, "r") as f:
        u = f["Units"].attrs
        swift = {"Unit length in cgs (U_L)": "UnitLength_in_cm",
                 "Unit mass in cgs (U_M)": "UnitMass_in_g",
                 "Unit time in cgs (U_t)": "UnitTime_in_s"}
        for key in [*swift, *swift.values(), "UnitVelocity_in_cm_per_s",
                    "Unit current in cgs (U_I)", "Unit temperature in cgs (U_T)"]:
            assert key in u, f"/Units lacks {key!r}"
            assert number(u[key]) > 0, key
        for s, g in swift.items():
            assert number(u[s]) == pytest.approx(number(u[g]), rel=1e-12), s
        U = units(f)
    assert U["V"] == pytest.approx(U["L"] / U["T"], rel=1e-10)
    L, M = (PC_CM, MSUN_G) if case.name == "cgs" else (1.0, 1.0)
    assert (U["L"], U["M"]) == (pytest.approx(L, rel=1e-12), pytest.approx(M, rel=1e-12))


def test_units_time_makes_g_one(case):
    """With no time unit given, the time unit is chosen so that G = 1."""
    with h5py.File(case.snapshot, "r") as f:
        U = units(f)
    assert G_CGS * U["M"] * U["T"] ** 2 / U["L"] ** 3 == pytest.approx(1.0, rel=1e-3)


def test_parameters(case):
    with h5py.File(case.snapshot, "r") as f:
        p = f["Parameters"].attrs
        for key in ("sph.neighbours.n", "initial_conditions.generator",
                    "initial_conditions.n_particles", "sph.kernel"):
            assert key in p, f"/Parameters lacks {key!r} (has {sorted(p)[:20]}...)"
        assert number(p["sph.neighbours.n"]) == N_NEIGH
        assert number(p["initial_conditions.n_particles"]) == N_SMALL
        assert text(p["initial_conditions.generator"]) == "halton"
        if case.is_open:
            assert text(p["initial_conditions.boundary"]) == "open"
        if case.name == "cgs":
            assert number(p["units.length_cm"]) == pytest.approx(PC_CM)


def test_datasets(case):
    with h5py.File(case.snapshot, "r") as f:
        U = units(f)
        g = f["PartType0"]
        for name, (shape, dtype, conv) in DATASETS.items():
            assert name in g, f"PartType0 lacks {name}"
            d = g[name]
            assert d.shape == (N_SMALL, *shape), (name, d.shape)
            assert d.dtype == np.dtype(dtype), (name, d.dtype)
            for key in ("Description", CONV, "a-scale exponent", "h-scale exponent"):
                assert key in d.attrs, f"{name} lacks attribute {key!r}"
            assert text(d.attrs["Description"]), f"{name}: empty Description"
            assert number(d.attrs[CONV]) == pytest.approx(conv(U), rel=1e-6), name
            assert number(d.attrs["a-scale exponent"]) == 0
            assert number(d.attrs["h-scale exponent"]) == 0


def test_particle_values(case):
    with h5py.File(case.snapshot, "r") as f:
        volume = box_volume(f)
        g = {k: f["PartType0"][k][...] for k in DATASETS}
    assert len(np.unique(g["ParticleIDs"])) == N_SMALL, "ParticleIDs not unique"
    assert np.all(g["Masses"] > 0)
    assert g["Masses"].sum() == pytest.approx(volume, rel=1e-10), "total mass != rho*V"
    assert np.all(g["SmoothingLength"] > 0)
    assert np.all(g["NeighbourCount"] >= 1)
    assert np.all(np.isfinite(g["Density"])) and np.all(g["Density"] > 0)
    assert np.all(np.isfinite(g["PartitionOfUnity"]))
    if not case.is_open:
        assert np.all((g["Coordinates"] >= 0) & (g["Coordinates"] < 1.0))
        # SPH density is biased high by the self term m W(0, H) = 20.6 rho / n
        # (C4) on irregular particles: +4.7 % for these halton ones at n = 128,
        # +16 % for Poisson ones; test_brute_force checks the values exactly.
        assert abs(g["Density"].mean() - 1) < 0.1, g["Density"].mean()
        assert abs(g["PartitionOfUnity"].mean() - 1) < 1e-2, g["PartitionOfUnity"].mean()
        assert g["NeighbourCount"].mean() == pytest.approx(N_NEIGH, rel=0.1)


def test_open_box_interior_matches_periodic(make_case):
    """An open box has the periodic box's particles; where a particle's kernel
    does not reach a face, its density and H are the periodic ones, to the
    h solve's tolerance (the first guesses come from cells of different
    boxes, so the iterations may stop at different points inside it)."""
    periodic, opened = make_case("periodic"), make_case("open")
    ids_p, x_p, rho_p, H_p = by_id(*(gas(periodic, k) for k in (
        "ParticleIDs", "Coordinates", "Density", "SmoothingLength")))
    ids_o, x_o, rho_o, H_o = by_id(*(gas(opened, k) for k in (
        "ParticleIDs", "Coordinates", "Density", "SmoothingLength")))
    assert np.array_equal(ids_p, ids_o) and np.array_equal(x_p, x_o)
    inner = np.all((x_o > H_o[:, None]) & (x_o < 1 - H_o[:, None]), axis=1)
    assert inner.sum() > 100, "too few interior particles to test"
    tol = 10 * 1e-6  # 10 x sph.h_tolerance
    assert np.allclose(rho_o[inner], rho_p[inner], rtol=tol, atol=0)
    assert np.allclose(H_o[inner], H_p[inner], rtol=tol, atol=0)
    edge = np.any((x_o < 0.02) | (x_o > 0.98), axis=1)
    assert rho_o[edge].mean() < 0.9 * rho_p[edge].mean(), "edges should miss neighbours"


def test_smoothing_length_relation(case):
    """(4 pi / 3) H^3 rho = n m per particle (docs/design.md §3)."""
    H, rho, m = (gas(case, k) for k in ("SmoothingLength", "Density", "Masses"))
    ratio = 4 * np.pi / 3 * H ** 3 * rho / (N_NEIGH * m)
    assert np.max(np.abs(ratio - 1)) < 1e-2, (ratio.min(), ratio.max())


def test_diagnostics(case):
    cols = ct.columns(case.diagnostics)
    missing = [c for c in DIAG_COLUMNS if c not in cols]
    assert not missing, f"diagnostics.csv lacks {missing}"
    assert any(c.startswith("wall_") and c != "wall_step" for c in cols)
    row = ct.step_row(case.diagnostics, 0)
    m0, rho, nn = (gas(case, k) for k in ("PartitionOfUnity", "Density", "NeighbourCount"))
    assert row["n_particles"] == N_SMALL
    assert row["m0_mean"] == pytest.approx(m0.mean(), rel=1e-6)
    assert row["m0_std"] == pytest.approx(m0.std(), rel=1e-3)
    assert row["m0_min"] == pytest.approx(m0.min(), rel=1e-6)
    assert row["m0_max"] == pytest.approx(m0.max(), rel=1e-6)
    assert row["rho_max"] == pytest.approx(rho.max(), rel=1e-6)
    assert row["neighbours_min"] == nn.min() and row["neighbours_max"] == nn.max()
    assert row["neighbours_mean"] == pytest.approx(nn.mean(), rel=1e-6)


def test_diagnostics_only_active_stages(make_case):
    """A density-only scene has no force or gravity timer columns."""
    cols = ct.columns(make_case("periodic").diagnostics)
    assert "wall_density" in cols
    assert not {"wall_force", "wall_gravity"} & set(cols), cols
