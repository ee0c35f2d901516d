"""Partition-of-unity experiment: how sigma(M0) falls with neighbour number n.

For each particle distribution (``random``: Poisson, ``halton``: low
discrepancy, and with ``--distributions ... glass`` a relaxed glass, made
once per N by ``consph ic`` and read back as a file) and n = n_min, 2 n_min, ..., n_max (64 ... 2048 by default),
runs the density-only scene ``problems/partition_of_unity.toml`` with N
particles (64^3 by default), reads mean and standard deviation of M0 from the
step-0 row of ``diagnostics.csv``, and:

- writes ``OUT/pou_scaling.csv`` (distribution, n, sigma_m0, mean_m0, seconds);
- fits the slope of log sigma(M0) against log n over [fit_min, fit_max]
  (expected: about -1/2 for random, about -1 for halton);
- checks slopes and mean M0 (see :data:`SLOPE_RANGE`, :data:`MEAN_TOL`) and
  prints PASS/FAIL per check (exit 1 on a FAIL with ``--check``);
- plots sigma(M0) against n with reference slopes into ``OUT/pou_scaling.png``.

Example (about 2 minutes at the default N = 64^3 on 2 cores)::

    .venv/bin/python scripts/studies/pou_scaling.py --check
    .venv/bin/python scripts/studies/pou_scaling.py --n-particles 32768 --mpirun "mpirun -n 2" --threads 1
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import numpy as np

from .. import tools as ct
from ..plotting import pyplot, save_figure

DISTRIBUTIONS = ("random", "halton")
#: Every distribution the sweep knows (glass costs a relaxation run first).
ALL_DISTRIBUTIONS = DISTRIBUTIONS + ("glass",)
#: Neighbour number of the glass relaxation.
GLASS_N = 128
#: Accepted range of the fitted slope d log sigma(M0) / d log n.
SLOPE_RANGE = {"random": (-0.65, -0.35), "halton": (-1.3, -0.8)}
#: Accepted |mean M0 - 1| for n >= MEAN_N_MIN.
MEAN_TOL = {"random": 1e-2, "halton": 1e-3}
MEAN_N_MIN = 256


def powers_of_two(n_min: int, n_max: int) -> list[int]:
    """n_min, 2 n_min, ... up to n_max (n_min rounded up to a power of two)."""
    n = 1 << max(0, int(np.ceil(np.log2(n_min))))
    out = []
    while n <= n_max:
        out.append(n)
        n *= 2
    return out


def sweep(out: Path, n_particles: int, ns, distributions=DISTRIBUTIONS,
          scene=ct.POU_SCENE, threads=None, mpirun=None, binary=None,
          extra_sets=None, log=print) -> list[dict]:
    """Run every (distribution, n); return rows of the results table."""
    rows = []
    for dist in distributions:
        source = {"initial_conditions.generator": dist}
        if dist == "glass":
            glass = Path(out) / f"glass_N{n_particles}.hdf5"
            if not glass.is_file():
                seconds = ct.ic(scene, glass, {"initial_conditions.generator": "glass",
                                               "initial_conditions.n_particles": int(n_particles),
                                               "sph.neighbours.n": GLASS_N})
                log(f"  glass N={n_particles} relaxed in {seconds:.1f} s: {glass}")
            source = {"initial_conditions.generator": "file",
                      "initial_conditions.file": str(glass)}
        for n in ns:
            run_dir = Path(out) / f"{dist}_N{n_particles}_n{n}"
            sets = {**source,
                    "initial_conditions.n_particles": int(n_particles),
                    "sph.neighbours.n": int(n), **(extra_sets or {})}
            seconds = ct.run(scene, run_dir, sets, threads=threads,
                             mpirun=mpirun, binary=binary)
            step0 = ct.step_row(run_dir, 0)
            row = {"distribution": dist, "n": int(n), "sigma_m0": step0["m0_std"],
                   "mean_m0": step0["m0_mean"], "seconds": seconds}
            log(f"{dist:>7} n={n:<5} sigma(M0)={row['sigma_m0']:.3e} "
                f"mean(M0)={row['mean_m0']:.6f} {seconds:7.2f} s")
            rows.append(row)
    return rows


def write_csv(rows, path: Path) -> None:
    """Write the results table."""
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=["distribution", "n", "sigma_m0",
                                                "mean_m0", "seconds"])
        writer.writeheader()
        writer.writerows(rows)


def slopes(rows, fit_min, fit_max) -> dict:
    """Fitted slope of log sigma(M0) vs log n per distribution (NaN when
    fewer than two runs lie in [fit_min, fit_max])."""
    out = {}
    for dist in sorted({r["distribution"] for r in rows}):
        sel = [r for r in rows if r["distribution"] == dist]
        try:
            out[dist] = ct.fit_slope([r["n"] for r in sel], [r["sigma_m0"] for r in sel],
                                     fit_min, fit_max)
        except ValueError:  # fewer than two runs in the fit range
            out[dist] = float("nan")
    return out


def checks(rows, fit_min=256, fit_max=2048) -> list[tuple[str, bool, str]]:
    """(name, ok, detail) for the slope and mean-M0 checks."""
    results = []
    for dist, slope in slopes(rows, fit_min, fit_max).items():
        if dist not in SLOPE_RANGE:
            results.append((f"slope {dist}", True, f"{slope:+.3f} (reported, not checked)"))
            continue
        lo, hi = SLOPE_RANGE[dist]
        results.append((f"slope {dist}", lo <= slope <= hi,
                        f"{slope:+.3f} over n in [{fit_min}, {fit_max}], "
                        f"expected [{lo}, {hi}]"))
    for r in rows:
        if r["n"] >= MEAN_N_MIN and r["distribution"] in MEAN_TOL:
            tol = MEAN_TOL[r["distribution"]]
            dev = abs(r["mean_m0"] - 1.0)
            results.append((f"mean M0 {r['distribution']} n={r['n']}", dev <= tol,
                            f"|mean-1| = {dev:.2e}, tolerance {tol:g}"))
    return results


def plot(rows, path: Path, n_particles: int) -> None:
    """Two panels: sigma(M0) against n (log-log, with n^-1/2 and n^-1
    references), and sigma(M0) against the wall time of the run: what the
    accuracy costs."""
    import matplotlib.ticker

    plt = pyplot()

    fig, (ax, cost) = plt.subplots(1, 2, figsize=(11, 4.5))
    refs = {"random": (0.5, ":", "$n^{-1/2}$"), "halton": (1.0, "--", "$n^{-1}$")}
    for dist, marker in zip(ALL_DISTRIBUTIONS, "os^"):
        sel = sorted((r for r in rows if r["distribution"] == dist), key=lambda r: r["n"])
        if not sel:
            continue
        n = np.array([r["n"] for r in sel], float)
        s = np.array([r["sigma_m0"] for r in sel], float)
        t = np.array([r["seconds"] for r in sel], float)
        ax.loglog(n, s, marker + "-", label=dist)
        if dist in refs:  # reference slope, a little below the data
            power, style, label = refs[dist]
            ax.loglog(n, 0.7 * s[-1] * (n / n[-1]) ** -power, "k" + style, lw=0.8, label=label)
        cost.loglog(t, s, marker + "-", label=dist)
        for ni, ti, si in zip(n, t, s):
            cost.annotate(f"{ni:g}", (ti, si), textcoords="offset points", xytext=(4, 4),
                          fontsize=7)
    ax.set_xlabel("neighbour number n")
    ax.set_ylabel(r"$\sigma(M_0)$")
    ax.set_title(f"Partition of unity, N = {n_particles}")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    cost.set_xlabel("wall time of the run [s] (labels: n)")
    cost.set_ylabel(r"$\sigma(M_0)$")
    cost.set_title("What the accuracy costs")
    cost.grid(True, which="both", alpha=0.3)
    cost.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    cost.legend()
    fig.tight_layout()
    save_figure(fig, path, dpi=120)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--n-particles", type=int, default=64 ** 3, help="N (default 64^3)")
    p.add_argument("--n-min", type=int, default=64,
                   help="smallest n (default 64: consph rejects n < 62 for wendland_c4)")
    p.add_argument("--n-max", type=int, default=2048)
    p.add_argument("--fit-min", type=int, default=256)
    p.add_argument("--fit-max", type=int, default=2048)
    p.add_argument("--distributions", nargs="+", default=list(DISTRIBUTIONS),
                   choices=ALL_DISTRIBUTIONS)
    p.add_argument("--out", type=Path, default=ct.REPO / "output" / "pou_scaling")
    p.add_argument("--scene", type=Path, default=ct.POU_SCENE)
    p.add_argument("--binary", default=None, help="default target/release/consph")
    p.add_argument("--threads", type=int, default=None)
    p.add_argument("--mpirun", default=None, help='prefix, e.g. "mpirun -n 2"')
    p.add_argument("--check", action="store_true", help="exit 1 if a check fails")
    p.add_argument("--no-plot", action="store_true")
    args = p.parse_args(argv)

    args.out.mkdir(parents=True, exist_ok=True)
    ns = powers_of_two(args.n_min, args.n_max)
    try:
        rows = sweep(args.out, args.n_particles, ns, args.distributions, args.scene,
                     args.threads, args.mpirun, args.binary)
    except (ct.ConsphError, FileNotFoundError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    write_csv(rows, args.out / "pou_scaling.csv")
    print(f"wrote {args.out / 'pou_scaling.csv'}")
    if not args.no_plot:
        plot(rows, args.out / "pou_scaling.png", args.n_particles)
        print(f"wrote {args.out / 'pou_scaling.png'}")

    ok_all = True
    for name, ok, detail in checks(rows, args.fit_min, args.fit_max):
        ok_all &= ok
        print(f"{'PASS' if ok else 'FAIL'}  {name}: {detail}")
    return 0 if ok_all or not args.check else 1
