"""The convergence study as a whole: :func:`study` (every problem x series x
N, convergence.csv, summary.txt and the plots) and :func:`main`, the
command line of scripts/studies/convergence.py.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from ... import tools as ct
from ..accuracy_cost.measure import read_csv, short_error, write_csv, write_text
from .cases import FULL, QUICK, QUICK_SERIES, SERIES, SERIES_BY_NAME, check_slab
from .measure import COLUMNS, run_case
from .report import plot_error_vs_n, plot_error_vs_seconds, summary_text

#: Threads of every run (one rank): the machine's two cores.
THREADS = 2


def _key(row) -> tuple:
    return (row["problem"], row["series"], int(row["n_particles"]))


def _previous(out: Path) -> dict:
    """The rows of an earlier convergence.csv in *out*, by case."""
    path = Path(out) / "convergence.csv"
    if not path.is_file():
        return {}
    return {_key(r): r for r in read_csv(path)}


def study(out, problems=None, series=None, quick=False, threads=THREADS, binary=None,
          resume=False, keep_snapshots=False, plot=True, timeout=ct.SCRIPT_TIMEOUT,
          report_only=False, max_particles=None, log=print) -> dict:
    """Run the study into *out* (see the package doc). *problems* and
    *series* are names (default: all of the full or quick study); with
    *resume*, cases already in OUT/convergence.csv are not run again; with
    *report_only*, none is run: the summary and plots are made from those
    cases alone (the missing ones are listed in the notes); cases with more
    than *max_particles* particles are not run (listed in the notes too).
    Returns ``rows``, ``notes``, ``summary`` and ``seconds``."""
    start = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    binary = None if report_only else ct.find_binary(binary)
    table = QUICK if quick else FULL
    problems = list(problems or table)
    unknown = [p for p in problems if p not in table]
    if unknown:
        raise ValueError(f"unknown problem(s) {unknown}; known: {list(table)}")
    names = list(series or (QUICK_SERIES if quick else [s.name for s in SERIES]))
    bad = [s for s in names if s not in SERIES_BY_NAME]
    if bad:
        raise ValueError(f"unknown series {bad}; known: {list(SERIES_BY_NAME)}")
    chosen = [SERIES_BY_NAME[s] for s in names]
    if "gresho" in problems:
        check_slab(table["gresho"], chosen)
    earlier = _previous(out)
    done = earlier if (resume or report_only) else {}
    rows, notes = [], []

    def save():
        # The cases of OUT/convergence.csv outside this selection are kept.
        mine = {_key(r) for r in rows}
        write_csv(out / "convergence.csv", COLUMNS,
                  rows + [r for k, r in earlier.items() if k not in mine])

    for name in problems:
        problem = table[name]
        for s in chosen:
            for n_particles in problem.particles:
                key = (name, s.name, int(n_particles))
                if key in done:
                    rows.append(done[key])
                    continue
                if report_only:
                    notes.append(f"{name} {s.name} N={n_particles}: not run yet")
                    continue
                if max_particles is not None and n_particles > max_particles:
                    notes.append(f"{name} {s.name} N={n_particles}: not run "
                                 f"(above --max-particles {max_particles})")
                    continue
                t0 = time.perf_counter()
                try:
                    row = run_case(out, problem, s, n_particles, threads, binary, timeout,
                                   keep_snapshots)
                except (ct.ConsphError, OSError, ValueError, KeyError) as err:
                    note = f"{name} {s.name} N={n_particles}: {short_error(err)}"
                    notes.append(note)
                    log("  FAILED " + note)
                    continue
                rows.append(row)
                log(f"{name:<10} {s.name:<11} N={n_particles:<7} n={row['n']:<7g} "
                    f"err_l1={row['err_l1']:.4g} err2={row['err_secondary']:.4g} "
                    f"sigma_m0={row['sigma_m0']:.3g} {row['seconds']:.1f} s "
                    f"[{time.perf_counter() - t0:.1f} s]")
                save()
    save()
    seconds = time.perf_counter() - start
    config = {"problems": problems, "series": names}
    summary = summary_text(rows, config, seconds, notes)
    write_text(out / "summary.txt", summary)
    log("")
    log(summary)
    if plot and rows:
        plot_error_vs_n(rows, out / "convergence_n.png")
        plot_error_vs_seconds(rows, out / "convergence_cost.png", threads)
        log(f"wrote {out / 'convergence_n.png'} and {out / 'convergence_cost.png'}")
    log(f"wrote {out / 'convergence.csv'} and {out / 'summary.txt'}")
    return {"rows": rows, "notes": notes, "summary": summary, "seconds": seconds}


def main(argv=None) -> int:
    from . import __doc__ as doc
    p = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    p.add_argument("--out", type=Path, default=ct.REPO / "output" / "convergence")
    p.add_argument("--quick", action="store_true",
                   help="small sizes, Gresho and the sound wave, three series (< 2 min)")
    p.add_argument("--problems", nargs="+", default=None,
                   help="gresho, sound_wave, sod (default: all of the chosen study)")
    p.add_argument("--series", nargs="+", default=None,
                   help=f"of {', '.join(SERIES_BY_NAME)} (default: all)")
    p.add_argument("--threads", type=int, default=THREADS)
    p.add_argument("--binary", default=None,
                   help="consph binary (default target/release/consph or $CONSPH_BINARY)")
    p.add_argument("--resume", action="store_true",
                   help="keep the cases already in OUT/convergence.csv")
    p.add_argument("--report-only", action="store_true",
                   help="run nothing: summary and plots from OUT/convergence.csv")
    p.add_argument("--max-particles", type=int, default=None,
                   help="run no case with more particles than this (the costliest series "
                        "to a smaller N)")
    p.add_argument("--keep-snapshots", action="store_true")
    p.add_argument("--no-plot", action="store_true")
    args = p.parse_args(argv)
    if args.max_particles is not None and args.max_particles < 1:
        p.error(f"--max-particles must be a positive particle count, not {args.max_particles}")
    try:
        study(args.out, args.problems, args.series, args.quick, args.threads, args.binary,
              args.resume, args.keep_snapshots, not args.no_plot,
              report_only=args.report_only, max_particles=args.max_particles)
    except (ct.ConsphError, FileNotFoundError, ValueError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    return 0
