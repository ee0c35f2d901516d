"""The fits of the convergence study: each series' convergence exponents
(log-log least squares of the error against N, against the mean support
radius H and against wall seconds, over the whole sweep and over its
largest decade of N), and the cheapest way to a target error.
"""

from __future__ import annotations

import math

import numpy as np

from ..accuracy_cost.measure import fit_power_law, number


def _finite(rows, key):
    return [number(r.get(key)) for r in rows]



def series_rows(rows: list[dict], problem: str, series: str) -> list[dict]:
    """The rows of one problem and series with an error, by N."""
    keep = [r for r in rows if r["problem"] == problem and r["series"] == series
            and number(r.get("err_l1")) is not None]
    return sorted(keep, key=lambda r: int(r["n_particles"]))


def exponent(x, y) -> float:
    """p of y ~ A x^p; NaN with fewer than two usable points or one x."""
    xs = {v for v, w in zip(x, y) if v is not None and w is not None and v > 0 and w > 0}
    return fit_power_law(x, y)[0] if len(xs) >= 2 else float("nan")


def exponents(rows: list[dict], key: str = "err_l1") -> dict:
    """(problem, series) -> dict of exponents of *key*: ``N`` (whole sweep),
    ``N_last_decade`` (the points with N >= N_max / 10), ``H`` (against the
    mean H) and ``seconds`` (against wall time), and ``points``."""
    out = {}
    for problem in sorted({r["problem"] for r in rows}):
        for series in sorted({r["series"] for r in rows if r["problem"] == problem}):
            sr = series_rows(rows, problem, series)
            n = [int(r["n_particles"]) for r in sr]
            if not sr:
                continue
            last = [r for r in sr if int(r["n_particles"]) * 10 >= max(n) * (1 - 1e-12)]
            out[(problem, series)] = {
                "N": exponent(n, _finite(sr, key)),
                "N_last_decade": exponent([int(r["n_particles"]) for r in last],
                                          _finite(last, key)),
                "H": exponent(_finite(sr, "h_mean"), _finite(sr, key)),
                "seconds": exponent(_finite(sr, "seconds"), _finite(sr, key)),
                "points": len(sr)}
    return out


def cost_to_reach(rows: list[dict], problem: str, series: str, target: float,
                  key: str = "err_l1") -> dict | None:
    """Where one series first reaches *target*: the measured case if one
    does (``measured``: True), else None. With two bracketing cases, also
    the log-log interpolated N and seconds at the target (``n_particles``,
    ``seconds``)."""
    sr = series_rows(rows, problem, series)
    for i, r in enumerate(sr):
        err = number(r.get(key))
        if err is None or err > target:
            continue
        out = {"series": series, "measured_n_particles": int(r["n_particles"]),
               "measured_seconds": number(r["seconds"]), "measured_error": err,
               "n": number(r["n"]), "n_particles": float(r["n_particles"]),
               "seconds": number(r["seconds"])}
        if i > 0:
            prev = sr[i - 1]
            e0, e1 = number(prev[key]), err
            if e0 and e1 and e0 > target >= e1 and e0 != e1:
                f = math.log(target / e0) / math.log(e1 / e0)
                lerp = lambda a, b: math.exp(math.log(a) + f * (math.log(b) - math.log(a)))  # noqa: E731
                out["n_particles"] = lerp(float(prev["n_particles"]), float(r["n_particles"]))
                out["seconds"] = lerp(number(prev["seconds"]), number(r["seconds"]))
        return out
    return None


def cheapest(rows: list[dict], problem: str, target: float, key: str = "err_l1"):
    """The series reaching *target*, cheapest first: :func:`cost_to_reach`
    of each, sorted by the seconds at the target (interpolated between the
    bracketing cases where there are two, else the measured case's)."""
    reached = [c for s in sorted({r["series"] for r in rows if r["problem"] == problem})
               if (c := cost_to_reach(rows, problem, s, target, key)) is not None]
    return sorted(reached, key=lambda c: c["seconds"])


def flattening(exps: dict, problem: str, fixed="fixed64", zhu="zhu64") -> dict:
    """The issue's test of the zeroth-order floor: the fixed-n series'
    exponent over its largest decade against the Zhu series' (``ratio`` =
    fixed / Zhu; the fixed series flattens when it is at most 1/2)."""
    a = exps.get((problem, fixed), {}).get("N_last_decade", float("nan"))
    b = exps.get((problem, zhu), {}).get("N_last_decade", float("nan"))
    ratio = a / b if (np.isfinite(a) and np.isfinite(b) and b != 0) else float("nan")
    return {"fixed": a, "zhu": b, "ratio": ratio,
            "flattens": bool(np.isfinite(ratio) and ratio <= 0.5)}


def extrapolate_to(rows: list[dict], problem: str, series: str, target: float,
                   key: str = "err_l1") -> dict | None:
    """Where one series would reach *target*, from power laws fitted over
    its largest decade of N: the error's (err ~ N^p) and the wall time's
    (seconds ~ N^q). None when the error does not fall there (p > -0.01,
    flat to the fit's rounding) or fewer than two points. ``n_particles``,
    ``seconds``, ``p``, ``q``."""
    sr = series_rows(rows, problem, series)
    if len(sr) < 2:
        return None
    n_max = max(int(r["n_particles"]) for r in sr)
    last = [r for r in sr if int(r["n_particles"]) * 10 >= n_max]
    n = [int(r["n_particles"]) for r in last]
    p = exponent(n, _finite(last, key))
    q = exponent(n, _finite(last, "seconds"))
    if not (np.isfinite(p) and p < -0.01 and np.isfinite(q)):
        return None
    end = last[-1]
    n_star = n_max * (target / number(end[key])) ** (1.0 / p)
    return {"series": series, "n_particles": n_star, "p": p, "q": q,
            "seconds": number(end["seconds"]) * (n_star / n_max) ** q}
