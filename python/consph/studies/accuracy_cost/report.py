"""The texts and figures of the accuracy-cost study (see
:mod:`consph.studies.accuracy_cost`): the error measures, the cost table, the
Pareto fronts, summary.txt and the two plots.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ...plotting import pyplot, save_figure
from .measure import (CORRECTIONS, FIRST_TIMED_STEP, RESOLUTION_KERNEL, RESOLUTION_N, as_n,
                      fit_power_law, number, pareto_front)

def _sine(case: dict) -> dict:
    for row in case["interpolation"]:
        if row.get("function") == "sine":
            return row
    return {}


def measures(cases: list[dict]) -> dict:
    """Error measures for the plot and the Pareto fronts: name ->
    list of error values (None when not measured), one per case."""
    out = {"err_grad (sine)": [number(_sine(c).get("err_grad")) for c in cases]}
    sod = [c["sod_l1"] for c in cases]
    if any(v is not None for v in sod):
        out["sod_l1"] = sod
    out["sigma_m0"] = [number((c["interpolation"] or [{}])[0].get("sigma_m0"))
                       for c in cases]
    return out


def _positive(values) -> list:
    return [v if (v is not None and v > 0) else None for v in values]


def cost_table(cases: list[dict], kernels, corrections, neighbours) -> str:
    """Each correction's seconds_per_step and pair_interactions relative to
    none, per kernel and n."""
    lookup = {(c["kernel"], c["correction"], c["n"]): c for c in cases}
    ns = [as_n(n) for n in neighbours]
    width = 17
    lines = ["Cost relative to none: seconds_per_step ratio (pair_interactions ratio)"]
    for kernel in kernels:
        lines.append("")
        lines.append(f"{kernel:<20}" + "".join(f"{'n=' + str(n):>{width}}" for n in ns))
        for correction in corrections:
            cells = []
            for n in ns:
                case = lookup.get((kernel, correction, n))
                base = lookup.get((kernel, "none", n))
                if (case and base and case["seconds_per_step"] and base["seconds_per_step"]
                        and case["pair_interactions"] and base["pair_interactions"]):
                    cells.append(f"{case['seconds_per_step'] / base['seconds_per_step']:.2f} "
                                 f"({case['pair_interactions'] / base['pair_interactions']:.2f})")
                else:
                    cells.append("-")
            lines.append(f"{correction:<20}" + "".join(f"{c:>{width}}" for c in cells))
        for label, key, fmt in (("(none: s/step)", "seconds_per_step",
                                 lambda v: f"{v * 1e3:.2f} ms"),
                                ("(none: pairs/step)", "pair_interactions",
                                 lambda v: f"{v:.4g}"),
                                ("(none: neighbours)", "box_neighbours",
                                 lambda v: f"{v:.1f}")):
            cells = []
            for n in ns:
                base = lookup.get((kernel, "none", n))
                cells.append(fmt(base[key]) if base and base.get(key) else "-")
            lines.append(f"{label:<20}" + "".join(f"{c:>{width}}" for c in cells))
    return "\n".join(lines)


def pareto_text(cases: list[dict]) -> tuple[str, dict]:
    """The Pareto-front points of each error measure against
    seconds_per_step: text and name -> indices into *cases*."""
    times = [c["seconds_per_step"] for c in cases]
    fronts = {}
    lines = ["Pareto front (error against seconds_per_step; no other point is "
             "faster and more accurate):"]
    for name, errors in measures(cases).items():
        front = pareto_front(times, _positive(errors))
        fronts[name] = front
        lines.append(f"  {name}:")
        for i in front:
            c = cases[i]
            lines.append(f"    {c['kernel']:<12} {c['correction']:<19} n={c['n']:<7} "
                         f"{c['seconds_per_step'] * 1e3:9.2f} ms/step  error {errors[i]:.3e}")
        if not front:
            lines.append("    (no point measured)")
    return "\n".join(lines), fronts


def summary_text(config: dict, cases: list[dict], resolution: list[dict],
                 exponents: dict, notes: list[str], binary) -> str:
    """The text of summary.txt."""
    sod = (f"Sod N={config['sod_particles']}" if config["sod_particles"]
           else "Sod not run (sod_l1 empty)")
    head = (f"Accuracy-cost study: glass N={config['glass_particles']} (interpolate), "
            f"{sod}, uniform_box N={config['box_particles']} (cost, mean over steps >= "
            f"{FIRST_TIMED_STEP}); {config['threads']} threads, 1 rank; binary {binary}")
    parts = [head, "", cost_table(cases, config["kernels"], config["corrections"],
                                  config["neighbours"]), "", pareto_text(cases)[0], ""]
    n_min = min(config["resolution_particles"])
    parts.append(f"Resolution cost at Zhu scaling n = {RESOLUTION_N} (N/{n_min})^0.5, "
                 f"{RESOLUTION_KERNEL}, correction none:")
    parts.append(f"  {'N':>8} {'n':>8} {'ms/step':>10} {'pairs/step':>12} {'neighbours':>11}")
    for r in resolution:
        parts.append(f"  {r['n_particles']:>8} {r['n']:>8} {r['seconds_per_step'] * 1e3:>10.2f} "
                     f"{r['pair_interactions']:>12.4g} {r['neighbours_mean']:>11.2f}")
    parts.append(f"  exponent of seconds_per_step against N:   {exponents['seconds_per_step']:.3f}")
    parts.append(f"  exponent of pair_interactions against N:  "
                 f"{exponents['pair_interactions']:.3f} (1.5 if the neighbour count "
                 "were proportional to n)")
    parts.append(f"  exponent of neighbours_mean against N:    "
                 f"{exponents['neighbours_mean']:.3f} (n: 0.5; the random box has "
                 "fewer neighbours than n, the more so the smaller n)")
    parts.append(f"  exponent of pair_interactions / (N neighbours_mean) against N: "
                 f"{exponents['pairs_per_neighbour']:.3f} (0 if the pair count is "
                 "proportional to N x neighbours)")
    parts.append("")
    parts.append("Notes:" if notes else "Notes: none")
    parts += [f"  - {note}" for note in notes]
    return "\n".join(parts) + "\n"


# -- plots -----------------------------------------------------------------

MARKERS = "osD^vP*Xph"


def plot_accuracy_cost(cases: list[dict], path: Path, config: dict) -> None:
    """Error against seconds per step, one panel per error measure, with
    the Pareto front (see the module doc)."""
    import matplotlib.ticker
    from matplotlib.lines import Line2D

    plt = pyplot()
    from matplotlib.patches import Patch

    colours = {c: plt.get_cmap("tab10")(i % 10) for i, c in enumerate(CORRECTIONS)}
    for c in config["corrections"]:
        colours.setdefault(c, "k")
    ns = config["neighbours"]
    markers = {n: MARKERS[i % len(MARKERS)] for i, n in enumerate(ns)}
    kernels = config["kernels"]
    panels = measures(cases)
    times = [c["seconds_per_step"] for c in cases]
    fig, axes = plt.subplots(1, len(panels), figsize=(5.2 * len(panels) + 2.6, 4.8),
                             squeeze=False)
    for ax, (name, errors) in zip(axes[0], panels.items()):
        errors = _positive(errors)
        for i, case in enumerate(cases):
            if times[i] is None or errors[i] is None:
                continue
            filled = case["kernel"] == kernels[0]
            colour = colours[case["correction"]]
            ax.loglog(times[i], errors[i], markers.get(case["n"], "o"), ms=7,
                      mec=colour, mfc=colour if filled else "none", mew=1.4)
        front = pareto_front(times, errors)
        if front:
            ft = [times[i] for i in front]
            fe = [errors[i] for i in front]
            ax.step(ft, fe, where="post", color="k", lw=1.0, alpha=0.7)
            ax.loglog(ft, fe, "o", ms=13, mfc="none", mec="k", mew=0.9)
        for axis, values in ((ax.xaxis, times), (ax.yaxis, errors)):
            shown = [v for v, e in zip(values, errors) if v is not None and e is not None]
            if shown and max(shown) > 3 * min(shown):  # minor labels would crowd
                axis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xlabel("seconds per step (uniform_box)")
        ax.set_ylabel(name)
        ax.set_title(name)
        ax.grid(True, which="both", alpha=0.3)
    handles = [Patch(color=colours[c], label=c) for c in config["corrections"]]
    handles += [Line2D([], [], ls="", marker=markers[n], color="0.4", label=f"n = {n}")
                for n in ns]
    if len(kernels) > 1:
        handles += [Line2D([], [], ls="", marker="o", mec="0.4",
                           mfc="0.4" if k == kernels[0] else "none", label=k)
                    for k in kernels]
    handles.append(Line2D([], [], color="k", marker="o", mfc="none", ms=10,
                          label="Pareto front"))
    fig.legend(handles=handles, loc="center right", fontsize=8, frameon=False)
    sod = (f", Sod N = {config['sod_particles']}" if config["sod_particles"] else "")
    fig.suptitle(f"Accuracy against cost: glass N = {config['glass_particles']}{sod}, "
                 f"uniform_box N = {config['box_particles']}", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1 - 2.4 / fig.get_figwidth(), 1))
    save_figure(fig, path, dpi=120)


def plot_resolution(rows: list[dict], path: Path) -> None:
    """Seconds per step against N (log-log) with the power-law fit."""
    plt = pyplot()

    fig, ax = plt.subplots(figsize=(6, 4.5))
    x = np.array([r["n_particles"] for r in rows], float)
    y = np.array([r["seconds_per_step"] for r in rows], float)
    if len(x):
        ax.loglog(x, y, "o", label="uniform_box, correction none")
        for r in rows:
            ax.annotate(f"n={r['n']}", (r["n_particles"], r["seconds_per_step"]),
                        textcoords="offset points", xytext=(4, -10), fontsize=7)
    p, a = fit_power_law(x, y)
    if math.isfinite(p):
        xx = np.geomspace(x.min(), x.max(), 50)
        ax.loglog(xx, a * xx ** p, "k--", lw=1, label=f"fit: $N^{{{p:.2f}}}$")
    ax.set_xlabel("N (particles)")
    ax.set_ylabel("seconds per step")
    ax.set_title(f"Cost of resolution at Zhu scaling, n ∝ N$^{{1/2}}$ ({RESOLUTION_KERNEL})")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
