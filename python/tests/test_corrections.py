"""The consistency corrections (`[sph] correction`) through the binary:
interpolation on a glass (`consph interpolate`), the partition of unity of
consistent Shepard, the uncorrected error against n, the fallback counter
at a free surface, and Sod and Sedov run with corrected gradients.
The random and low-discrepancy sets are tested in the Rust unit tests
(`src/hydro/correction/tests.rs`); scripts/studies/accuracy_cost.py runs the full
study."""

from __future__ import annotations

import csv
import subprocess

import numpy as np
import pytest

from consph import tools as ct
from consph.validation import sedov as validate_sedov
from consph.validation import sod as validate_sod

ROOT = ct.POU_SCENE.parents[1]
SOD = ROOT / "problems" / "sod.toml"
SEDOV = ROOT / "problems" / "sedov.toml"
BOX = ROOT / "problems" / "uniform_box.toml"
GLASS_N = 4096
#: MSPH's 10x10 system needs more neighbours than the 3x3/4x4 schemes
#: (at n = 64 ~1 % of an unstructured set is singular).
MSPH_N = 100
GRADIENT_SCHEMES = ["cspm", "fpm", "iad", "msph", "kgf"]


@pytest.fixture(scope="module")
def glass(tmp_path_factory):
    path = tmp_path_factory.mktemp("glass") / "glass.hdf5"
    ct.ic(ct.POU_SCENE, path, {"initial_conditions.generator": "glass",
                               "initial_conditions.n_particles": GLASS_N,
                               "sph.neighbours.n": 64}, timeout=600)
    return path


def interpolate(ic_sets: dict, correction: str, n: float, tmp_path) -> dict:
    """``consph interpolate`` rows by function, as floats where numeric."""
    out = tmp_path / f"interp_{correction}_{n}.csv"
    argv = [str(ct.find_binary()), "interpolate", str(ct.POU_SCENE), "--out", str(out)]
    argv += ct.set_args({**ic_sets, "sph.neighbours.n": n, "sph.correction": correction})
    subprocess.run(argv, check=True, capture_output=True, text=True, timeout=600)
    rows = {}
    with open(out) as f:
        for r in csv.DictReader(f):
            rows[r["function"]] = {k: (float(v) if v not in ("",) and k not in (
                "kernel", "correction", "distribution", "function") else v)
                for k, v in r.items()}
    return rows


def on_glass(glass):
    return {"initial_conditions.generator": "file", "initial_conditions.file": str(glass),
            "initial_conditions.n_particles": GLASS_N}


@pytest.mark.slow
@pytest.mark.parametrize("scheme", GRADIENT_SCHEMES)
def test_gradient_of_a_linear_function_is_exact_on_a_glass(glass, tmp_path, scheme):
    n = MSPH_N if scheme == "msph" else 64
    r = interpolate(on_glass(glass), scheme, n, tmp_path)["linear"]
    assert r["correction_fallbacks"] == 0, r
    assert r["max_err_grad"] < 1e-10, r
    if scheme in ("fpm", "msph", "kgf"):
        assert r["err_f"] < 1e-10, r
    # The uncorrected gradient of the same function is off by percents.
    plain = interpolate(on_glass(glass), "none", n, tmp_path)["linear"]
    assert plain["err_grad"] > 1e-3, plain


@pytest.mark.slow
def test_msph_second_derivatives_of_a_quadratic_are_exact_on_a_glass(glass, tmp_path):
    r = interpolate(on_glass(glass), "msph", MSPH_N, tmp_path)["quadratic"]
    assert r["correction_fallbacks"] == 0, r
    assert r["max_err_hess"] < 1e-8, r
    assert r["max_err_grad"] < 1e-8, r


@pytest.mark.slow
def test_consistent_shepard_lowers_sigma_m0_a_hundredfold_on_a_glass(glass, tmp_path):
    plain = interpolate(on_glass(glass), "none", 64, tmp_path)["linear"]
    shep = interpolate(on_glass(glass), "shepard", 64, tmp_path)["linear"]
    cons = interpolate(on_glass(glass), "consistent_shepard", 64, tmp_path)["linear"]
    ratio = plain["sigma_m0"] / cons["sigma_m0"]
    # Within the default cap (30 products); the figures go to the note.
    assert cons["shepard_iterations"] <= 30
    assert ratio >= 100, (plain["sigma_m0"], shep["sigma_m0"], cons["sigma_m0"],
                          cons["shepard_iterations"])
    # Plain Shepard, whose factor uses the uncorrected volumes, does less.
    assert shep["sigma_m0"] > 10 * cons["sigma_m0"]
    # ...and both reproduce a constant: the linear value error falls too.
    assert cons["err_f"] < plain["err_f"] and shep["err_f"] < plain["err_f"]


@pytest.mark.slow
def test_uncorrected_error_falls_with_n(tmp_path):
    """As the partition-of-unity experiment shows (halton set)."""
    sets = {"initial_conditions.generator": "halton", "initial_conditions.n_particles": 8000}
    errs = [interpolate(sets, "none", n, tmp_path)["linear"] for n in (64, 128, 256, 512)]
    sig = [e["sigma_m0"] for e in errs]
    err_f = [e["err_f"] for e in errs]
    assert all(a > b for a, b in zip(sig, sig[1:])), sig
    assert all(a > b for a, b in zip(err_f, err_f[1:])), err_f


def box_fallbacks(tmp_path, sets: dict, correction: str, n: float) -> list[float]:
    out = tmp_path / f"box_{correction}_{len(list(tmp_path.iterdir()))}"
    ct.run(BOX, out, {"initial_conditions.n_particles": 4096, "sph.neighbours.n": n,
                      "sph.correction": correction, "time.end": 5e-4, **sets}, timeout=600)
    return [r["correction_fallbacks"] for r in ct.read_diagnostics(out)]


@pytest.mark.slow
def test_fallbacks_rise_on_a_set_with_free_surfaces(tmp_path):
    """MSPH's 10x10 system needs neighbours on every side in every
    direction. In a periodic box it never falls back at n = 100; in a slab
    whose two free faces are closer than H (0.01 thick, H ~ 0.04) nearly
    every neighbourhood is flat and falls back, every step. (The free
    faces of a 3D body alone do not: with H solved per particle a surface
    particle keeps its n neighbours, on one side, and the matrices stay
    well conditioned.)"""
    periodic = box_fallbacks(tmp_path, {}, "msph", MSPH_N)
    slab = box_fallbacks(tmp_path, {"initial_conditions.boundary": "open",
                                    "initial_conditions.box_size": [1.0, 1.0, 0.01]},
                         "msph", MSPH_N)
    assert max(periodic) == 0, periodic
    assert min(slab) > 0.9 * 4096, slab
    # The first-order schemes hold out longer: CSPM only in a thinner slab.
    thin = box_fallbacks(tmp_path, {"initial_conditions.boundary": "open",
                                    "initial_conditions.box_size": [1.0, 1.0, 0.001]},
                         "cspm", 64)
    assert min(thin) > 0, thin


@pytest.mark.parametrize("scheme", ["none", "shepard", "consistent_shepard", "iad0"])
def test_conservative_schemes_conserve_momentum(tmp_path, scheme):
    """The schemes whose pair force stays antisymmetric (see
    `CorrectionKind::conservative`) keep the 1e-12 momentum bound; CSPM,
    FPM, IAD, MSPH and KGF act on P_b - P_a and are exempt."""
    out = tmp_path / scheme
    ct.run(BOX, out, {"initial_conditions.n_particles": 4096, "sph.correction": scheme,
                      "time.end": 5e-4}, timeout=600)
    rows = ct.read_diagnostics(out)
    p = max(np.hypot(np.hypot(r["px"], r["py"]), r["pz"]) for r in rows)
    e_kin = max(r["e_kin"] for r in rows)
    # |p| against the momentum scale sqrt(2 M E_kin) of the noise-driven flow.
    assert p <= 1e-12 * max(np.sqrt(2.0 * e_kin), 1e-30) or p <= 1e-15, (p, e_kin)


@pytest.fixture(scope="module")
def sod_runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("sod_corr")
    outs = {}
    for scheme in GRADIENT_SCHEMES + ["iad0"]:
        out = base / scheme
        n = MSPH_N
        ct.run(SOD, out, {"initial_conditions.n_particles": 9216, "sph.neighbours.n": n,
                          "sph.correction": scheme}, timeout=900)
        outs[scheme] = out
    return outs


#: Measured on this tube (9216 particles, n = 100; uncorrected: L1 = 0.0208,
#: energy 1e-6): L1 0.031 (CSPM), 0.057 (FPM), 0.052 (IAD), 0.022 (IAD0),
#: 0.079 (MSPH); energy error 1.3e-4 (CSPM), 3.3e-5 (IAD0), 4.0e-2 (FPM),
#: 3.0e-2 (MSPH), 2.6e-2 (IAD). FPM and MSPH keep the pair b = a of their
#: corrected gradient (before it was dropped: L1 0.032 and 0.036). The
#: bounds leave ~25 % room.
SOD_L1 = {"cspm": 0.04, "fpm": 0.07, "iad": 0.065, "iad0": 0.03, "msph": 0.10}
SOD_ENERGY = {"cspm": 1e-3, "iad0": 1e-3, "fpm": 0.05, "iad": 0.05, "msph": 0.05}
#: KGF with its consistent operator (the pair b = a kept) creates energy on
#: the tube: e_kin doubles every ~0.015 from t ~ 0.09, e_tot rises from 0.41
#: to 0.65 by t = 0.2 and L1 reaches 1.09 (docs/corrections.md).
KGF_UNSTABLE = pytest.mark.xfail(
    strict=True, reason="KGF's sum-form force with the self pair creates energy on Sod "
    "from t ~ 0.09 (docs/corrections.md); test_kgf_sod_is_accurate_early tests t = 0.05")


@pytest.mark.slow
@pytest.mark.parametrize("scheme", GRADIENT_SCHEMES[:-1] + ["iad0", pytest.param(
    "kgf", marks=KGF_UNSTABLE)])
def test_sod_runs_stably_with_corrected_gradients(sod_runs, scheme):
    """Every corrected gradient but KGF runs the tube to t = 0.2 with its
    waves in place (within 1.5 H; measured at most 1.05 H, FPM's
    rarefaction head). None sharpens the shock: the corrected kernel
    gradients cost accuracy here, and the non-conservative schemes lose
    energy across the shock (see docs/corrections.md)."""
    out = sod_runs[scheme]
    r = validate_sod.analyse(ct.snapshot_paths(out)[-1])
    assert r["time"] == pytest.approx(0.2, rel=1e-12)
    assert r["L1"] <= SOD_L1.get(scheme, 0.1), r["L1"]
    for name, f in r["features"].items():
        assert abs(f["offset_in_h"]) <= 1.5, (scheme, name, f)
    rows = ct.read_diagnostics(out)
    assert max(r["correction_fallbacks"] for r in rows) == 0
    _, e = ct.conservation(out)
    assert e <= SOD_ENERGY.get(scheme, 0.05), e


def test_kgf_sod_is_accurate_early(tmp_path):
    """KGF before its instability grows (t = 0.05): the three waves in
    place and the energy held. Measured: L1 0.030 (uncorrected 0.014),
    offsets -0.05 H (rarefaction head), -0.09 H (contact), -0.14 H (shock),
    energy error 1.8e-3 (1.8e-2 by t = 0.1)."""
    out = tmp_path / "kgf"
    ct.run(SOD, out, {"initial_conditions.n_particles": 9216, "sph.neighbours.n": MSPH_N,
                      "sph.correction": "kgf", "time.end": 0.05,
                      "output.snapshot_times": []}, timeout=900)
    r = validate_sod.analyse(ct.snapshot_paths(out)[-1])
    assert r["time"] == pytest.approx(0.05, rel=1e-12)
    assert r["L1"] <= 0.045, r["L1"]
    for name, f in r["features"].items():
        assert abs(f["offset_in_h"]) <= 0.45, (name, f)
    _, e = ct.conservation(out)
    assert e <= 5e-3, e


@pytest.mark.slow
@pytest.mark.parametrize("scheme", ["cspm"])
def test_sedov_runs_stably_with_corrected_gradients(tmp_path, scheme):
    """A non-conservative scheme in a strong blast (IAD0, conservative,
    behaves as the uncorrected code: 24^3 gives R within 5 %)."""
    out = tmp_path / f"sedov_{scheme}"
    ct.run(SEDOV, out, {"initial_conditions.n_particles": 13824, "sph.correction": scheme},
           timeout=900)
    r = validate_sedov.analyse(ct.snapshot_paths(out)[-1])
    # 24^3: the kernel is twice as wide as at 48^3 and the shock with it.
    assert abs(r["R_rel_error"]) <= 0.12, r
    assert r["peak_compression"] >= 1.5, r
