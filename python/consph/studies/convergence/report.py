"""The texts and figures of the convergence study: the exponent table,
the verdicts the issue asks for, the cheapest series to a target error
(summary.txt), and the two plots (error against N, and against wall time,
the accuracy-cost front), the fitted slopes in their legends.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...plotting import pyplot, save_figure
from ..accuracy_cost.measure import number
from .cases import SERIES_BY_NAME
from .fits import cheapest, exponents, extrapolate_to, flattening, series_rows

#: The Gresho errors the summary prices (the issue's example, 0.02, and
#: one the full study's sizes reach).
GRESHO_TARGETS = (0.1, 0.02)
PROBLEM_TITLES = {"gresho": "Gresho-Chan vortex: L1 of v_phi",
                  "sound_wave": "sound wave: L1 of delta rho / A",
                  "sod": "Sod: L1 of rho"}


def _fmt(value, spec=".3g") -> str:
    value = number(value)
    return "-" if value is None else format(value, spec)


def exponent_table(rows: list[dict]) -> str:
    """Per problem and series: the exponents of err_l1 against N (whole
    sweep and last decade), H and wall seconds, and of err_secondary
    against N."""
    main, secondary = exponents(rows), exponents(rows, "err_secondary")
    lines = [f"{'problem':<11} {'series':<12} {'pts':>3} {'err~N^p':>9} {'last dec.':>9} "
             f"{'err~H^p':>9} {'err~s^p':>9} {'2nd~N^p':>9}"]
    for (problem, series), e in sorted(main.items()):
        s = secondary.get((problem, series), {})
        lines.append(f"{problem:<11} {series:<12} {e['points']:>3} {_fmt(e['N']):>9} "
                     f"{_fmt(e['N_last_decade']):>9} {_fmt(e['H']):>9} "
                     f"{_fmt(e['seconds']):>9} {_fmt(s.get('N')):>9}")
    return "\n".join(lines)


def verdicts(rows: list[dict]) -> list[str]:
    """The issue's statements, each with its numbers."""
    exps = exponents(rows)
    out = []
    if any(r["problem"] == "gresho" for r in rows):
        f = flattening(exps, "gresho")
        out.append(f"Gresho, largest decade of N: fixed n = 64 exponent {_fmt(f['fixed'])}, "
                   f"Zhu n_ref = 64 {_fmt(f['zhu'])} (ratio {_fmt(f['ratio'])}; the fixed "
                   f"series flattens if <= 0.5): {'yes' if f['flattens'] else 'NO'}")
        zhu = series_rows(rows, "gresho", "zhu64")
        if zhu:
            errs = [number(r["err_l1"]) for r in zhu]
            falling = all(b < a for a, b in zip(errs, errs[1:]))
            out.append("Gresho, Zhu n_ref = 64 error falls at every N step: "
                       f"{'yes' if falling else 'NO'} (" + ", ".join(_fmt(e) for e in errs) + ")")
    for series in ("zhu64", "zhu128"):
        e = exps.get(("sound_wave", series))
        if e:
            p = e["H"]
            ok = bool(np.isfinite(p) and 1.0 <= p <= 4.0)
            out.append(f"sound wave, {series}: err ~ H^{_fmt(p)} over H = "
                       f"{_span(rows, series, 'h_mean')} (second order within a factor "
                       f"of two: 1 <= p <= 4): {'yes' if ok else 'NO'}")
            sr = series_rows(rows, "sound_wave", series)
            rates = [number(r.get("damping_rate")) for r in sr]
            if all(v is not None for v in rates) and len(rates) > 1:
                falls = abs(rates[-1]) < abs(rates[0])
                out.append(f"sound wave, {series}: damping rate from {_fmt(rates[0])} to "
                           f"{_fmt(rates[-1])} over N (negative: the mode grew): |rate| falls "
                           f"with resolution: {'yes' if falls else 'NO'}")
    return out


def _span(rows: list[dict], series: str, key: str) -> str:
    values = [number(r.get(key)) for r in series_rows(rows, "sound_wave", series)]
    values = [v for v in values if v is not None]
    return f"{max(values):.3g} ... {min(values):.3g}" if values else "-"


def target_text(rows: list[dict], target: float) -> str:
    """The series that reach the Gresho *target*, cheapest first; when none
    does, where each would, extrapolated from its largest decade."""
    if not any(r["problem"] == "gresho" for r in rows):
        return ""
    reached = cheapest(rows, "gresho", target)
    lines = []
    if reached:
        lines.append(f"Gresho L1 = {target:g}, cheapest first (the first measured case reaching "
                     "it; log-log interpolated N and seconds at the target in brackets):")
        for c in reached:
            lines.append(f"  {c['series']:<12} N = {c['measured_n_particles']} "
                         f"(n = {_fmt(c['n'])}) err {_fmt(c['measured_error'])} in "
                         f"{_fmt(c['measured_seconds'], '.1f')} s  "
                         f"[N ~ {_fmt(c['n_particles'], '.0f')}, "
                         f"~{_fmt(c['seconds'], '.1f')} s]")
        return "\n".join(lines)
    best = min((number(r["err_l1"]) for r in rows if r["problem"] == "gresho"
                and number(r["err_l1"]) is not None), default=None)
    lines.append(f"Gresho L1 = {target:g}: no case reaches it (best {_fmt(best)}). Extrapolated "
                 "from each series' largest decade (err ~ N^p, seconds ~ N^q), cheapest first:")
    guesses = [g for s in sorted({r["series"] for r in rows if r["problem"] == "gresho"})
               if (g := extrapolate_to(rows, "gresho", s, target)) is not None]
    for g in sorted(guesses, key=lambda g: g["seconds"]):
        lines.append(f"  {g['series']:<12} N ~ {g['n_particles']:.3g} in ~{g['seconds']:.3g} s "
                     f"(p = {g['p']:.2f}, q = {g['q']:.2f})")
    return "\n".join(lines)


def summary_text(rows: list[dict], config: dict, seconds: float, notes=()) -> str:
    lines = ["consph convergence study (issue 19)",
             f"problems {', '.join(config['problems'])}; series {', '.join(config['series'])}; "
             f"{len(rows)} cases; {seconds:.0f} s in all", "",
             "Exponents p of the error ~ x^p (log-log least squares):", exponent_table(rows),
             "", *verdicts(rows), "", *[target_text(rows, t) for t in GRESHO_TARGETS]]
    if notes:
        lines += ["", "Notes:", *[f"  {n}" for n in notes]]
    return "\n".join(lines) + "\n"


def _plot(rows: list[dict], path: Path, xkey: str, xlabel: str) -> Path:
    plt = pyplot()
    problems = [p for p in ("gresho", "sound_wave", "sod") if any(r["problem"] == p for r in rows)]
    fig, axes = plt.subplots(1, len(problems), figsize=(5.2 * len(problems), 4.4),
                             squeeze=False)
    exps = exponents(rows)
    for ax, problem in zip(axes[0], problems):
        for name in [s for s in SERIES_BY_NAME if any(r["series"] == s for r in rows)]:
            sr = series_rows(rows, problem, name)
            if not sr:
                continue
            x = [number(r[xkey]) for r in sr]
            y = [number(r["err_l1"]) for r in sr]
            p = exps[(problem, name)]["N" if xkey == "n_particles" else "seconds"]
            ax.loglog(x, y, "o-", ms=4,
                      label=f"{SERIES_BY_NAME[name].label()}: p = {_fmt(p, '.2f')}")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("L1 error")
        ax.set_title(PROBLEM_TITLES.get(problem, problem), fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
        # Labels at 1, 2 and 5 per decade only: a narrow axis would print its
        # minor ticks' labels over each other.
        ax.xaxis.set_major_locator(plt.LogLocator(base=10.0, subs=(1.0, 2.0, 5.0)))
        ax.xaxis.set_minor_formatter(plt.NullFormatter())
        ax.legend(fontsize=7)
    return save_figure(fig, path, tight=True)


def plot_error_vs_n(rows: list[dict], path: Path) -> Path:
    """err_l1 against N per problem and series."""
    return _plot(rows, path, "n_particles", "N (particles)")


def plot_error_vs_seconds(rows: list[dict], path: Path, threads: int = 2) -> Path:
    """err_l1 against wall seconds: the accuracy-cost front."""
    return _plot(rows, path, "seconds", f"wall seconds (1 rank x {threads} threads)")
