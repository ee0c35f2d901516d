"""The Poisson-summation error bound of Sigalotti et al. beside measured
interpolation errors (issue 19).

The bound
---------
Sigalotti, Rendón, Klapp, Vargas & Cruz (2019), "A new insight into the
consistency of the SPH interpolation formula", Applied Mathematics and
Computation 356, 50-73 (arXiv:1608.05883), summarised in Sigalotti, Klapp &
Gómez Gesteira (2021), Front. Appl. Math. Stat. 7, 797455, section 4.3 (our
copy: ``../shared/references/sph-consistency-review.txt``), eqs. 80-81:

- eq. 80: the neighbour number n = (ρ/m) (4π/3) (kh)^3, the particles in the
  kernel support of radius kh (consph: H, the support radius);
- eq. 81: the uniform-norm error of the SPH estimate of f is bounded by a
  *particle-approximation* term, proportional to a0 = W(0) (the kernel's
  peak) and to the Euler-Mascheroni constant γ through a term that decays
  with n and survives at fixed n as h -> 0, plus a *smoothing* term ∝ h^2
  (the kernel approximation), the two multiplied by derivatives of f.

What could not be recovered: the equations of the review and of the paper are
images in every copy we could reach (the search tool returns the abstracts and
the prose only), so the exact prefactors of eq. 81 are unknown. What the text
gives, and what is implemented here:

- the particle term's form is taken from the abstract of arXiv:1608.05883,
  "a dominant error term of the form (ln 𝒩)^d / 𝒩" in d dimensions, with the
  harmonic number H_𝒩 ≈ ln 𝒩 + γ that brings γ into eq. 81:

      P(n) = â0 (ln n + γ)^d / n,            d = 3 (``dim``; dim=1 gives the
                                              one-dimensional (ln n + γ)/n);

  â0 is a0 = W(0, H) made dimensionless by the support volume, â0 = W(0, H)
  (4π/3) H^3 = (4π/3) σ f(0) (the kernel's peak over its mean on the support;
  495/24 = 20.625 for Wendland C4 in consph's convention, python/consph/kernels.py).
  Where a0 enters eq. 81 with another normalisation, only the overall constant
  differs: that constant is fitted (below), the *dependence* on n is the paper's;
- the smoothing term is the kernel approximation's leading error, a standard
  result the bound's h^2 term stands for (Monaghan 1992, ARA&A 30, 543, §2;
  Sigalotti et al. 2019 eq. for the kernel consistency integrals):

      <f> - f = (1/6) ∇²f ∫ r² W d³r = (κ2/6) ∇²f H²,  κ2 = 4π σ ∫_0^1 q^4 f(q) dq,

  (κ2 = 3 / (2 H/h)^2 with the H/h of Dehnen & Aly 2012, Table 1: 0.15385 for
  Wendland C4); S(H) = (κ2/6) H² per unit |∇²f|, and for each test function of
  ``consph interpolate`` (src/study/interpolation.rs: a linear, a quadratic and
  a sine on the unit box, err_f = RMS(error)/RMS(f)) the factor
  c_f = RMS(∇²f)/RMS(f) (0, 0.7/RMS(f), 4π²).

The predictions compared with the measurements:

- σ(M0), the spread of M0 = Σ (m/ρ) W, is the particle term of f = 1 (no
  smoothing error): σ(M0) ≲ C0 P(n);
- err_f ≲ Cp P(n) + Cs c_f S(H).

The *derived* bound is C0 = Cp = Cs = 1; the *fitted* one has C0 the geometric
mean of σ(M0)/P(n) and (Cp, Cs) non-negative least squares on the relative
residuals of err_f, per distribution (glass, random, lattice). The bound
"holds" as an inequality where the measured values lie below the derived
bound; its *dependence* holds where the measured log-log slopes against n (at
fixed N) and against H (at fixed n) match the predicted ones within
``tolerance``.

API: :func:`bound_terms`, :func:`static_rows`, :func:`fit_bound`,
:func:`verdict`, :func:`plot_bound`, :func:`main` (``--out DIR --quick
--binary``: DIR/poisson_bound.csv, DIR/poisson_bound.png and a summary).
"""

from __future__ import annotations

import argparse
import json
import math
import os
from pathlib import Path

import numpy as np

from ... import kernels as ck
from ... import tools as ct
from ..accuracy_cost import measure

#: The Euler-Mascheroni constant γ (the review prints 0.5572..., a typo).
EULER_GAMMA = 0.5772156649015329
#: Spatial dimension of the bound (the abstract's (ln 𝒩)^d / 𝒩).
DIMENSION = 3
#: The interpolation test functions (``consph interpolate``, in its row order).
FUNCTIONS = measure.FUNCTIONS
#: Gradient and Hessian constants of the test functions, as in
#: src/study/interpolation.rs (G, Q), on the unit box.
_G = np.array([0.3, -0.7, 0.5])
_Q = np.array([[0.4, 0.1, -0.2], [0.1, -0.3, 0.15], [-0.2, 0.15, 0.25]])
#: Box volume of the partition-of-unity scene (box_size = 1).
BOX_VOLUME = 1.0
#: Full run: glasses and random sets of these N, lattices of these N (cubes).
#: (n steps by 2^(1/2); consph refuses n < 3 â0 = 62 for Wendland C4.)
FULL = dict(particles=(2048, 4096, 8192, 16384, 32768),
            neighbours=(64, 91, 128, 181, 256, 362, 512),
            lattice=(4096, 13824), random=(4096, 16384))
#: ``--quick``.
QUICK = dict(particles=(1024, 2048), neighbours=(64, 91), lattice=(1000,),
             random=(1024,))
#: A neighbour number is used on a set of N only when n < N / MIN_SET_OVER_N.
MIN_SET_OVER_N = 8
#: consph refuses n below this many times the self-contribution â0
#: (src/scene: "the h solve is ill-posed"): such n are skipped.
MIN_N_OVER_PEAK = 3.0
#: A σ(M0) below this is round-off (a lattice: ~2e-16): left out of the fit of
#: c0 and of the slopes (the bound holds there, trivially, but has no n or H
#: dependence to compare).
ROUNDOFF = 1e-12
#: Where the figure draws a σ(M0) below it (a lattice's round-off).
SIGMA_FLOOR = 1e-5
#: Columns of poisson_bound.csv.
COLUMNS = ("distribution", "n_particles", "n", "H", "neighbours_mean", "function",
           "sigma_m0", "err_f", "err_grad", "particle_term", "smoothing_term",
           "bound_sigma_m0", "bound_err_f", "pred_sigma_m0", "pred_err_f",
           "ratio_sigma_m0", "ratio_err_f")


# -- the bound -------------------------------------------------------------

def peak(kernel: str = "wendland_c4") -> float:
    """â0 = W(0, H) (4π/3) H^3 = (4π/3) σ f(0): the kernel's peak over its
    mean on the support (20.625 for Wendland C4)."""
    k = ck.get(kernel)
    return float(4.0 * math.pi / 3.0 * k.sigma * k.f(0.0))


def second_moment(kernel: str = "wendland_c4") -> float:
    """κ2 = ∫ r² W d³r / H² = 4π σ ∫_0^1 q^4 f(q) dq (64-point Gauss-Legendre;
    the Wendland kernels are polynomials, so it is exact)."""
    k = ck.get(kernel)
    x, w = np.polynomial.legendre.leggauss(64)
    q = 0.5 * (x + 1.0)
    return float(4.0 * math.pi * k.sigma * 0.5 * np.sum(w * q ** 4 * k.f(q)))


def particle_term(n, kernel: str = "wendland_c4", dim: int = DIMENSION):
    """P(n) = â0 (ln n + γ)^dim / n (see the module doc)."""
    n = np.asarray(n, dtype=float)
    return peak(kernel) * (np.log(n) + EULER_GAMMA) ** dim / n


def smoothing_term(h, kernel: str = "wendland_c4"):
    """S(H) = (κ2/6) H²: the kernel approximation's error per unit |∇²f|."""
    h = np.asarray(h, dtype=float)
    return second_moment(kernel) / 6.0 * h ** 2


def bound_terms(n, h, kernel: str = "wendland_c4", dim: int = DIMENSION):
    """(particle, smoothing): P(n) and S(h) broadcast together (numpy);
    *h* is the support radius H (consph's convention)."""
    n, h = np.broadcast_arrays(np.asarray(n, dtype=float), np.asarray(h, dtype=float))
    return particle_term(n, kernel, dim), smoothing_term(h, kernel)


def _test_function(name: str, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(f, ∇²f) of a test function of ``consph interpolate`` at scaled
    positions s = x - centre (unit box), shape (..., 3)."""
    lin = 1.0 + s @ _G
    if name == "linear":
        return lin, np.zeros_like(lin)
    if name == "quadratic":
        q = np.einsum("...i,ij,...j->...", s, _Q, s)
        return lin + q, np.full_like(lin, 2.0 * np.trace(_Q))
    if name == "sine":
        arg = 2.0 * math.pi * s.sum(axis=-1)
        return 2.0 + np.sin(arg), -12.0 * math.pi ** 2 * np.sin(arg)
    raise ValueError(f"unknown test function {name!r}")


def laplacian_factor(function: str, cells: int = 48) -> float:
    """c_f = RMS(∇²f) / RMS(f) of a test function over the unit box (midpoint
    rule on cells³ points): 0 (linear), 0.7/RMS(f) (quadratic), 4π² (sine)."""
    x = (np.arange(cells) + 0.5) / cells - 0.5
    s = np.stack(np.meshgrid(x, x, x, indexing="ij"), axis=-1).reshape(-1, 3)
    f, lap = _test_function(function, s)
    return float(np.sqrt(np.mean(lap ** 2)) / np.sqrt(np.mean(f ** 2)))


def support_radius(n, n_particles, volume: float = BOX_VOLUME):
    """H from eq. 80: n = (4π/3) H^3 N / V."""
    n = np.asarray(n, float)
    n_particles = np.asarray(n_particles, float)
    return (3.0 * n * volume / (4.0 * math.pi * n_particles)) ** (1.0 / 3.0)


# -- the measurements ------------------------------------------------------

def make_set(out: Path, generator: str, n_particles: int, threads=2, binary=None,
             log=print, timeout: float = 3600) -> Path:
    """A particle set of the partition-of-unity scene: the relaxed glass
    (:func:`measure.make_glass`), or the scene's ``lattice`` / ``random``
    generator written by ``consph ic`` (``{generator}_N{N}.hdf5`` in *out*)."""
    if generator == "glass":
        return measure.make_glass(out, n_particles, threads=threads, binary=binary,
                                  log=log, timeout=timeout)
    path = Path(out) / f"{generator}_N{n_particles}.hdf5"
    if not path.is_file():
        tmp = path.with_name(f".tmp_{path.name}")
        tmp.unlink(missing_ok=True)
        ct.invoke(ct.command("ic", ct.POU_SCENE, tmp,
                             {"initial_conditions.generator": generator,
                              "initial_conditions.n_particles": int(n_particles)},
                             threads=threads, binary=binary), timeout)
        os.replace(tmp, path)
    return path


def _set_rows(out: Path, distribution: str, n_particles: int, neighbours, kernel,
              threads, binary, log) -> list[dict]:
    """Rows of one particle set at each admissible n."""
    path = make_set(out, distribution, n_particles, threads, binary, log)
    rows = []
    for n in neighbours:
        if not (n < n_particles / MIN_SET_OVER_N and n >= MIN_N_OVER_PEAK * peak(kernel)):
            continue
        raw = measure.interpolate(path, n_particles, kernel, "none", n, out, threads, binary)
        for r in raw:
            rows.append({
                "distribution": distribution, "n_particles": int(n_particles),
                "n": measure.as_n(n), "H": float(support_radius(n, n_particles)),
                "neighbours_mean": measure.number(r.get("neighbours_mean")),
                "function": r.get("function"),
                "sigma_m0": measure.number(r.get("sigma_m0")),
                "err_f": measure.number(r.get("err_f")),
                "err_grad": measure.number(r.get("err_grad"))})
        log(f"{distribution:8s} N={n_particles:<6d} n={n:<4} H={rows[-1]['H']:.4f} "
            f"sigma_m0={rows[-1]['sigma_m0']:.3e} err_f(sine)={rows[-1]['err_f']:.3e}")
    return rows


def static_rows(out, particles=FULL["particles"], neighbours=FULL["neighbours"],
                binary=None, threads=2, kernel: str = "wendland_c4",
                lattice=FULL["lattice"], random=FULL["random"], log=print) -> list[dict]:
    """Measured σ(M0), err_f and err_grad of every test function (correction
    none) on glasses of each N in *particles*, lattices of each N in *lattice*
    (cubes) and random sets of each N in *random*, at each n in *neighbours*
    with n < N/8 and n ≥ 3 â0 (consph's minimum). One row per set x n x
    function: distribution, n_particles, n, H (from eq. 80 on the unit box:
    ``consph interpolate`` writes no H), neighbours_mean, function, sigma_m0,
    err_f, err_grad."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for distribution, sizes in (("glass", particles), ("lattice", lattice or ()),
                                ("random", random or ())):
        for n_particles in sizes:
            rows += _set_rows(out, distribution, int(n_particles), neighbours, kernel,
                              threads, binary, log)
    return rows


# -- the fit and the verdict -----------------------------------------------

def _nnls(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    from scipy.optimize import nnls
    return nnls(a, b)[0]


def fit_bound(rows: list[dict], kernel: str = "wendland_c4", dim: int = DIMENSION) -> dict:
    """Fit the constants per distribution and predict every row.

    Returns {"constants": {distribution: {"c0", "c0_spread", "cp", "cs"}},
    "rows": the rows with particle_term, smoothing_term (c_f S(H)),
    bound_sigma_m0 and bound_err_f (derived constants 1), pred_sigma_m0 =
    c0 P, pred_err_f = cp P + cs c_f S, ratio_* = measured / pred_*}.
    c0 is the geometric mean of σ(M0)/P(n) over the rows with σ(M0) above
    :data:`ROUNDOFF` (NaN when none is);
    c0_spread max/min of that ratio; (cp, cs) non-negative least squares of
    1 ≈ (cp P + cs c_f S) / err_f."""
    factors = {f: laplacian_factor(f) for f in FUNCTIONS}
    out_rows = []
    for r in rows:
        p, s = bound_terms(r["n"], r["H"], kernel, dim)
        s = float(s) * factors.get(r["function"], float("nan"))
        out_rows.append({**r, "particle_term": float(p), "smoothing_term": s,
                         "bound_sigma_m0": float(p), "bound_err_f": float(p) + s})
    constants = {}
    for dist in sorted({r["distribution"] for r in out_rows}):
        sel = [r for r in out_rows if r["distribution"] == dist]
        # σ(M0) is per set x n: take one row (the first function) each.
        one = [r for r in sel if r["function"] == FUNCTIONS[0]
               and r["sigma_m0"] is not None and r["sigma_m0"] > ROUNDOFF]
        ratio = np.array([r["sigma_m0"] / r["particle_term"] for r in one])
        c0 = float(np.exp(np.mean(np.log(ratio)))) if ratio.size else float("nan")
        spread = float(ratio.max() / ratio.min()) if ratio.size else float("nan")
        good = [r for r in sel if r["err_f"] is not None and r["err_f"] > 0]
        if good:
            a = np.array([[r["particle_term"] / r["err_f"], r["smoothing_term"] / r["err_f"]]
                          for r in good])
            cp, cs = (float(v) for v in _nnls(a, np.ones(len(good))))
        else:
            cp = cs = float("nan")
        constants[dist] = {"c0": c0, "c0_spread": spread, "cp": cp, "cs": cs}
        for r in sel:
            r["pred_sigma_m0"] = c0 * r["particle_term"]
            r["pred_err_f"] = cp * r["particle_term"] + cs * r["smoothing_term"]
            r["ratio_sigma_m0"] = (r["sigma_m0"] / r["pred_sigma_m0"]
                                   if r["sigma_m0"] is not None and r["pred_sigma_m0"] > 0
                                   else None)
            r["ratio_err_f"] = (r["err_f"] / r["pred_err_f"]
                                if r["err_f"] is not None and r["pred_err_f"] > 0 else None)
    return {"constants": constants, "rows": out_rows, "kernel": kernel, "dim": dim,
            "peak": peak(kernel), "second_moment": second_moment(kernel),
            "laplacian_factors": factors}


def _slope(x, y) -> float:
    return measure.fit_exponent(x, y)


def verdict(fit: dict, tolerance: float = 0.25, function: str = "sine") -> dict:
    """Where the bound holds, per distribution:

    - ``derived_sigma`` / ``derived_err_f``: the fraction of rows with the
      measured value ≤ the derived bound (constants 1);
    - ``n_slopes``: per N, the log-log slope of σ(M0) against n measured
      and predicted (of P(n) over the same n), and whether they agree within
      *tolerance*; the same for err_f of *function* against the fitted
      prediction (``err_f_measured``, ``err_f_predicted``);
    - ``h_slopes``: per n (≥ 2 sizes N), the slopes against H of σ(M0)
      (predicted 0: P does not depend on H) and of err_f of *function*
      (predicted: of cp P + cs c_f S over the same H);
    - ``holds_sigma`` / ``holds_err_f``: every slope of σ(M0) / of err_f
      agrees (None when none could be measured: a lattice's σ(M0));
      ``holds``: both that could be measured do. A slope entry whose σ(M0) is
      round-off has sigma_measured, sigma_predicted and sigma_agrees None.
    """
    result = {}
    rows = fit["rows"]
    for dist in sorted({r["distribution"] for r in rows}):
        sel = [r for r in rows if r["distribution"] == dist]
        every = [r for r in sel if r["function"] == FUNCTIONS[0] and r["sigma_m0"] is not None]
        sig = [r for r in every if r["sigma_m0"] > ROUNDOFF]
        errs = [r for r in sel if r["err_f"] is not None]
        fun = [r for r in sel if r["function"] == function and r["err_f"] is not None]
        entry = {
            "derived_sigma": float(np.mean([r["sigma_m0"] <= r["bound_sigma_m0"]
                                            for r in every])) if every else float("nan"),
            "roundoff": float(np.mean([r["sigma_m0"] <= ROUNDOFF for r in every]))
            if every else float("nan"),
            "derived_err_f": float(np.mean([r["err_f"] <= r["bound_err_f"] for r in errs]))
            if errs else float("nan"),
            "n_slopes": [], "h_slopes": []}
        for n_particles in sorted({r["n_particles"] for r in fun}):
            s = sorted((r for r in sig if r["n_particles"] == n_particles), key=lambda r: r["n"])
            f = sorted((r for r in fun if r["n_particles"] == n_particles), key=lambda r: r["n"])
            if len(f) < 2:
                continue
            n = [r["n"] for r in s]
            meas = _slope(n, [r["sigma_m0"] for r in s]) if len(s) >= 2 else None
            pred = _slope(n, [r["particle_term"] for r in s]) if len(s) >= 2 else None
            fm = _slope([r["n"] for r in f], [r["err_f"] for r in f])
            fp = _slope([r["n"] for r in f], [r["pred_err_f"] for r in f])
            entry["n_slopes"].append({
                "n_particles": n_particles, "n": n, "sigma_measured": meas,
                "sigma_predicted": pred,
                "sigma_agrees": None if meas is None else bool(abs(meas - pred) <= tolerance),
                "err_f_measured": fm, "err_f_predicted": fp,
                "err_f_agrees": bool(abs(fm - fp) <= tolerance)})
        for n in sorted({r["n"] for r in fun}):
            s = sorted((r for r in sig if r["n"] == n), key=lambda r: r["H"])
            f = sorted((r for r in fun if r["n"] == n), key=lambda r: r["H"])
            if len(f) < 2:
                continue
            h = [r["H"] for r in s]
            meas = _slope(h, [r["sigma_m0"] for r in s]) if len(s) >= 2 else None
            fm = _slope([r["H"] for r in f], [r["err_f"] for r in f])
            fp = _slope([r["H"] for r in f], [r["pred_err_f"] for r in f])
            entry["h_slopes"].append({
                "n": n, "H": h, "sigma_measured": meas, "sigma_predicted": 0.0,
                "sigma_agrees": None if meas is None else bool(abs(meas) <= tolerance),
                "err_f_measured": fm, "err_f_predicted": fp,
                "err_f_agrees": bool(abs(fm - fp) <= tolerance)})
        for key, name in (("sigma_agrees", "holds_sigma"), ("err_f_agrees", "holds_err_f")):
            checks = [e[key] for e in entry["n_slopes"] + entry["h_slopes"]
                      if e[key] is not None]
            entry[name] = all(checks) if checks else None
        both = [entry[k] for k in ("holds_sigma", "holds_err_f") if entry[k] is not None]
        entry["holds"] = bool(both) and all(both)
        result[dist] = entry
    return result


# -- the figure ------------------------------------------------------------

def plot_bound(static: dict | list, gresho=None, path="poisson_bound.png",
               function: str = "sine", kernel: str = "wendland_c4", dim: int = DIMENSION) -> Path:
    """Left: σ(M0) (filled) and err_f of *function* (open) against n at each
    N of the glass (points; lattice and random sets in grey), the fitted bound
    (lines: c0 P(n) and cp P + cs c_f S(H(n, N))). Right: the same against H.
    *static* is :func:`fit_bound`'s result (or its rows, refitted); *gresho*
    an optional list of dicts with n_particles, n, h (mean H), sigma_m0 (time
    mean) and err_l1, drawn as stars (σ(M0)) and crosses (err_l1)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fit = static if isinstance(static, dict) else fit_bound(static, kernel, dim)
    rows = fit["rows"]
    fig, axes = plt.subplots(1, 2, figsize=(13, 8), sharey=True)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    markers = {"glass": "o", "random": "s", "lattice": "^"}
    for dist in ("glass", "random", "lattice"):
        sel = [r for r in rows if r["distribution"] == dist]
        c = fit["constants"].get(dist)
        for i, n_particles in enumerate(sorted({r["n_particles"] for r in sel})):
            colour = colours[i % len(colours)] if dist == "glass" else \
                ("0.45" if dist == "random" else "0.7")
            sig = sorted((r for r in sel if r["n_particles"] == n_particles
                          and r["function"] == FUNCTIONS[0]), key=lambda r: r["n"])
            fun = sorted((r for r in sel if r["n_particles"] == n_particles
                          and r["function"] == function), key=lambda r: r["n"])
            for ax, key in ((axes[0], "n"), (axes[1], "H")):
                # σ(M0) of a lattice is round-off (~1e-16): drawn at SIGMA_FLOOR.
                ax.plot([r[key] for r in sig], [max(r["sigma_m0"], SIGMA_FLOOR) for r in sig],
                        markers[dist], color=colour, ls="none",
                        label=f"{dist} N={n_particles} σ(M0)"
                        + (f" (≤ {SIGMA_FLOOR:g})" if dist == "lattice" else ""))
                ax.plot([r[key] for r in fun], [r["err_f"] for r in fun], markers[dist],
                        mfc="none", color=colour, ls="none",
                        label=f"{dist} N={n_particles} err_f({function})")
                if dist != "lattice":
                    ax.plot([r[key] for r in sig], [r["pred_sigma_m0"] for r in sig], "-",
                            color=colour, lw=1)
                ax.plot([r[key] for r in fun], [r["pred_err_f"] for r in fun], "--",
                        color=colour, lw=1)
        if c and dist == "glass":
            axes[0].plot([], [], "k-", lw=1, label=f"c0 P(n), c0={c['c0']:.2g}")
            axes[0].plot([], [], "k--", lw=1,
                         label=f"cp P + cs c_f S, cp={c['cp']:.2g} cs={c['cs']:.2g}")
    # The one-dimensional form (ln n + γ)/n, fitted, on the largest glass.
    glass = [r for r in rows if r["distribution"] == "glass" and r["function"] == FUNCTIONS[0]]
    if glass and fit["dim"] != 1:
        alt = fit_bound([r for r in rows if r["distribution"] == "glass"], fit["kernel"], 1)
        big = max(r["n_particles"] for r in glass)
        sel = sorted((r for r in alt["rows"] if r["n_particles"] == big
                      and r["function"] == FUNCTIONS[0]), key=lambda r: r["n"])
        axes[0].plot([r["n"] for r in sel], [r["pred_sigma_m0"] for r in sel], "k:", lw=1.5,
                     label=f"glass N={big}: c0 â0 (ln n + γ)/n, c0="
                     f"{alt['constants']['glass']['c0']:.2g}")
    if gresho:
        for ax, key in ((axes[0], "n"), (axes[1], "h")):
            ax.plot([g[key] for g in gresho], [g["sigma_m0"] for g in gresho], "k*",
                    ms=10, ls="none", label="Gresho σ(M0) (time mean)")
            ax.plot([g[key] for g in gresho], [g["err_l1"] for g in gresho], "kx",
                    ms=8, ls="none", label="Gresho L1 error")
    for ax, label in ((axes[0], "neighbour number n"), (axes[1], "support radius H")):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(label)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("σ(M0), relative RMS err_f")
    axes[0].set_title(f"{fit['kernel']}: P(n) = â0 (ln n + γ)^{fit['dim']} / n")
    axes[1].set_title("S(H) = (κ2/6) H², κ2 = ∫ r² W / H²")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=7, ncol=4, loc="lower center")
    fig.tight_layout(rect=(0, 0.02 + 0.025 * math.ceil(len(labels) / 4), 1, 1))
    path = Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


# -- the CLI ---------------------------------------------------------------

def _num(x) -> str:
    return "   n/a" if x is None else f"{x:+.3f}"


def _ok(x) -> str:
    return "n/a" if x is None else ("ok" if x else "NO")


def _yes(x) -> str:
    return "n/a" if x is None else ("yes" if x else "no")


def summary(fit: dict, verdicts: dict) -> str:
    """The printed summary: constants, slopes, where the bound holds."""
    lines = [f"kernel {fit['kernel']}: â0 = {fit['peak']:.4g}, κ2 = {fit['second_moment']:.5g}, "
             f"P(n) = â0 (ln n + γ)^{fit['dim']}/n, S(H) = κ2/6 H²; c_f = "
             + ", ".join(f"{k} {v:.4g}" for k, v in fit["laplacian_factors"].items())]
    for dist, c in fit["constants"].items():
        v = verdicts[dist]
        lines.append(f"{dist}: c0 = {c['c0']:.3g} (σ(M0)/P spread {c['c0_spread']:.3g}), "
                     f"cp = {c['cp']:.3g}, cs = {c['cs']:.3g}; below the derived bound: "
                     f"σ(M0) {v['derived_sigma']:.0%} ({v['roundoff']:.0%} round-off), "
                     f"err_f {v['derived_err_f']:.0%}; n, H dependence holds: σ(M0) "
                     f"{_yes(v['holds_sigma'])}, err_f {_yes(v['holds_err_f'])}")
        for e in v["n_slopes"]:
            lines.append(f"  N={e['n_particles']:<6d} slope vs n: σ(M0) "
                         f"{_num(e['sigma_measured'])} (P: {_num(e['sigma_predicted'])}) "
                         f"{_ok(e['sigma_agrees'])}; err_f {e['err_f_measured']:+.3f} "
                         f"(fit: {e['err_f_predicted']:+.3f}) {_ok(e['err_f_agrees'])}")
        for e in v["h_slopes"]:
            lines.append(f"  n={e['n']:<4} slope vs H: σ(M0) {_num(e['sigma_measured'])} "
                         f"(0) {_ok(e['sigma_agrees'])}; err_f {e['err_f_measured']:+.3f}"
                         f" (fit: {e['err_f_predicted']:+.3f}) {_ok(e['err_f_agrees'])}")
    return "\n".join(lines)


def alternative_summary(fit: dict) -> str:
    """The σ(M0) slopes against n of *fit* (another ``dim``), one line per
    distribution: measured and predicted per N."""
    lines = [f"with P(n) = â0 (ln n + γ)^{fit['dim']}/n instead:"]
    for dist, v in verdict(fit).items():
        parts = [f"N={e['n_particles']} {_num(e['sigma_measured'])} "
                 f"(P: {_num(e['sigma_predicted'])}) {_ok(e['sigma_agrees'])}"
                 for e in v["n_slopes"]]
        lines.append(f"  {dist}: σ(M0) slope vs n: " + "; ".join(parts))
    return "\n".join(lines)


def gresho_points(path) -> list[dict]:
    """The Gresho runs to plot: a JSON list of {n_particles, n, h, sigma_m0,
    err_l1} (series and correction optional), or the convergence study's
    convergence.csv (its gresho rows, h from h_mean)."""
    path = Path(path)
    if path.suffix != ".csv":
        return json.loads(path.read_text())
    keys = ("n_particles", "n", "sigma_m0", "err_l1")
    return [{**{k: float(r[k]) for k in keys}, "h": float(r["h_mean"]), "series": r["series"],
             "correction": r["correction"]}
            for r in measure.read_csv(path) if r["problem"] == "gresho" and r["err_l1"]]


def gresho_verdict(points: list[dict], kernel: str = "wendland_c4", dim: int = DIMENSION,
                   tolerance: float = 0.25) -> list[dict]:
    """Where the bound's particle term describes the Gresho runs' σ(M0)
    (time means of flows started from a lattice): per series of *points*
    (:func:`gresho_points`) without a correction of M0 (consistent Shepard's
    σ(M0) is its own target, not the particle term's), the log-log slope of
    σ(M0) against n where n varies (the Zhu series; predicted: P's slope over
    the same n) and against H where it does not (fixed n; predicted 0, as P
    does not depend on H), each with whether they agree within *tolerance*,
    and σ(M0)/P at the series' largest N (the constant c0 of the flow)."""
    out = []
    for name in sorted({p.get("series", "") for p in points}):
        sel = sorted((p for p in points if p.get("series", "") == name and p["sigma_m0"] > 0),
                     key=lambda p: p["n_particles"])
        if len(sel) < 2 or any(p.get("correction") == "consistent_shepard" for p in sel):
            continue
        ns = np.array([p["n"] for p in sel])
        hs = np.array([p["h"] for p in sel])
        sig = np.array([p["sigma_m0"] for p in sel])
        pred = particle_term(ns, kernel, dim)
        varies = ns.max() / ns.min() > 1.01
        against = "n" if varies else "H"
        measured = _slope(ns, sig) if varies else _slope(hs, sig)
        predicted = _slope(ns, pred) if varies else 0.0
        out.append({"series": name, "against": against, "measured": measured,
                    "predicted": predicted, "agrees": abs(measured - predicted) <= tolerance,
                    "c0": float(sig[-1] / pred[-1]), "n_range": (float(ns[0]), float(ns[-1])),
                    "h_range": (float(hs[0]), float(hs[-1]))})
    return out


def gresho_summary(rows: list[dict]) -> str:
    """The printed lines of :func:`gresho_verdict`."""
    lines = ["Gresho runs (σ(M0) time means) against the particle term P(n):"]
    for r in rows:
        rng = r["n_range"] if r["against"] == "n" else r["h_range"]
        lines.append(f"  {r['series']:<11} slope vs {r['against']} over {rng[0]:.3g} … "
                     f"{rng[1]:.3g}: {r['measured']:+.3f} (predicted {r['predicted']:+.3f}) "
                     f"{_ok(r['agrees'])}; σ(M0)/P at the largest N {r['c0']:.3g}")
    return "\n".join(lines)


def main(argv=None) -> int:
    """``--out DIR [--quick] [--binary PATH] [--threads T] [--gresho FILE.json]
    [--dim D]``: measure, fit, write DIR/poisson_bound.csv and .png, print
    the summary."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--quick", action="store_true", help="small sets (seconds)")
    ap.add_argument("--binary", default=None)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--dim", type=int, default=DIMENSION,
                    help="the exponent d of (ln n + γ)^d / n (3; 1 for the 1D form)")
    ap.add_argument("--gresho", type=Path, default=None,
                    help="JSON list of {n_particles, n, h, sigma_m0, err_l1}, or the "
                         "convergence study's convergence.csv")
    args = ap.parse_args(argv)
    sizes = QUICK if args.quick else FULL
    args.out.mkdir(parents=True, exist_ok=True)
    rows = static_rows(args.out, sizes["particles"], sizes["neighbours"], args.binary,
                       args.threads, lattice=sizes["lattice"], random=sizes["random"])
    fit = fit_bound(rows, dim=args.dim)
    verdicts = verdict(fit)
    measure.write_csv(args.out / "poisson_bound.csv", COLUMNS, fit["rows"])
    gresho = gresho_points(args.gresho) if args.gresho else None
    plot_bound(fit, gresho, args.out / "poisson_bound.png")
    alt = 1 if args.dim != 1 else DIMENSION
    text = summary(fit, verdicts) + "\n" + alternative_summary(fit_bound(rows, dim=alt))
    if gresho:
        text += "\n" + gresho_summary(gresho_verdict(gresho, dim=args.dim))
    measure.write_text(args.out / "poisson_bound.txt", text + "\n")
    print(text)
    print(f"wrote {args.out / 'poisson_bound.csv'}, {args.out / 'poisson_bound.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
