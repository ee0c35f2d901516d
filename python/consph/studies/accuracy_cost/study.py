"""The accuracy-cost study as a whole: :func:`study` (every case, the
resolution sweep, the CSVs, summary.txt and the plots) and :func:`main`, the
command line of scripts/studies/accuracy_cost.py.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from ... import tools as ct
from .measure import (COLUMNS, CORRECTIONS, FULL, QUICK, RESOLUTION_COLUMNS, THREADS,
                      accuracy_rows, as_n, cell, make_glass, number, resolution_exponents,
                      resolution_sweep, run_case, write_csv, write_text)
from .report import _sine, pareto_text, plot_accuracy_cost, plot_resolution, summary_text

def study(out, kernels=FULL["kernels"], corrections=FULL["corrections"],
          neighbours=FULL["neighbours"], glass_particles=FULL["glass_particles"],
          sod_particles=FULL["sod_particles"], box_particles=FULL["box_particles"],
          resolution_particles=FULL["resolution_particles"], threads=THREADS,
          binary=None, sod_timeout: float | None = 3600, keep_snapshots=False,
          plot=True, log=print) -> dict:
    """Run the study into *out* (see the module doc); ``sod_particles=None``
    skips Sod. Returns a dict: ``rows`` (of accuracy_cost.csv), ``cases``,
    ``resolution`` (rows of resolution_cost.csv), ``exponents``
    (:func:`resolution_exponents`), ``fronts`` (measure -> case
    indices), ``notes`` and ``summary`` (the text of summary.txt)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    binary = ct.find_binary(binary)
    neighbours = [as_n(n) for n in neighbours]
    config = dict(kernels=list(kernels), corrections=list(corrections),
                  neighbours=neighbours, glass_particles=int(glass_particles),
                  sod_particles=int(sod_particles) if sod_particles else None,
                  box_particles=int(box_particles),
                  resolution_particles=[int(n) for n in resolution_particles],
                  threads=threads)
    glass = make_glass(out, config["glass_particles"], threads, binary, log)

    cases: list[dict] = []
    notes: list[str] = []
    header = None
    for kernel in config["kernels"]:
        for correction in config["corrections"]:
            for n in neighbours:
                start = time.perf_counter()
                case = run_case(out, glass, kernel, correction, n,
                                config["glass_particles"], config["sod_particles"],
                                config["box_particles"], threads, binary, sod_timeout,
                                keep_snapshots)
                cases.append(case)
                notes += case["notes"]
                if case["interpolation"] and header is None:
                    header = list(case["interpolation"][0])
                sine = _sine(case)
                sigma = number((case["interpolation"] or [{}])[0].get("sigma_m0"))
                sps = case["seconds_per_step"]
                log(f"{kernel} {correction:<19} n={n:<6} "
                    f"err_grad(sine)={cell(number(sine.get('err_grad'))) or '-':<22} "
                    f"sigma_m0={cell(sigma) or '-':<22} sod_l1={cell(case['sod_l1']) or '-':<20} "
                    f"{(f'{sps * 1e3:.2f} ms/step' if sps else '- ms/step')} "
                    f"[{time.perf_counter() - start:.1f} s]")
                for note in case["notes"]:
                    log("  note: " + note)
                write_csv(out / "accuracy_cost.csv", COLUMNS,
                          accuracy_rows(cases, config["glass_particles"]))
                if header:
                    write_csv(out / "interpolation.csv", header,
                              [r for c in cases for r in c["interpolation"]])

    resolution = resolution_sweep(out, config["resolution_particles"], threads, binary,
                                  keep_snapshots=keep_snapshots, log=log, notes=notes)
    write_csv(out / "resolution_cost.csv", RESOLUTION_COLUMNS, resolution)
    exponents = resolution_exponents(resolution)

    summary = summary_text(config, cases, resolution, exponents, notes, binary)
    write_text(out / "summary.txt", summary)
    log("")
    log(summary)
    _, fronts = pareto_text(cases)
    if plot:
        plot_accuracy_cost(cases, out / "accuracy_cost.png", config)
        plot_resolution(resolution, out / "resolution_cost.png")
        log(f"wrote {out / 'accuracy_cost.png'} and {out / 'resolution_cost.png'}")
    log(f"wrote {out / 'accuracy_cost.csv'}, {out / 'interpolation.csv'}, "
        f"{out / 'resolution_cost.csv'}, {out / 'summary.txt'}")
    return {"rows": accuracy_rows(cases, config["glass_particles"]), "cases": cases,
            "resolution": resolution, "exponents": exponents, "fronts": fronts,
            "notes": notes, "summary": summary, "config": config}


# -- command line ----------------------------------------------------------

def main(argv=None) -> int:
    from . import __doc__ as doc
    p = argparse.ArgumentParser(description=doc.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog="Sizes default to the full study, or to the "
                                       "quick one with --quick.")
    p.add_argument("--out", type=Path, default=ct.REPO / "output" / "accuracy_cost")
    p.add_argument("--quick", action="store_true", help="the reduced study (see above)")
    p.add_argument("--sod", action="store_true", help="with --quick: run Sod too")
    p.add_argument("--no-sod", action="store_true", help="skip Sod (sod_l1 empty)")
    p.add_argument("--binary", default=None,
                   help="consph binary (default target/release/consph or $CONSPH_BINARY)")
    p.add_argument("--kernels", nargs="+", default=None)
    p.add_argument("--corrections", nargs="+", default=None, choices=CORRECTIONS)
    p.add_argument("--neighbours", nargs="+", type=float, default=None)
    p.add_argument("--glass-particles", type=int, default=None)
    p.add_argument("--sod-particles", type=int, default=None)
    p.add_argument("--box-particles", type=int, default=None)
    p.add_argument("--resolution-particles", nargs="+", type=int, default=None)
    p.add_argument("--threads", type=int, default=THREADS)
    p.add_argument("--sod-timeout", type=float, default=3600,
                   help="seconds before a Sod run counts as failed (default 3600)")
    p.add_argument("--keep-snapshots", action="store_true",
                   help="keep the uniform_box snapshots")
    p.add_argument("--no-plot", action="store_true")
    args = p.parse_args(argv)

    config = dict(QUICK if args.quick else FULL)
    for key in ("kernels", "corrections", "neighbours", "glass_particles",
                "box_particles", "resolution_particles"):
        if getattr(args, key) is not None:
            config[key] = getattr(args, key)
    if args.sod_particles is not None:
        config["sod_particles"] = args.sod_particles
    elif args.quick and args.sod:
        config["sod_particles"] = FULL["sod_particles"]
    if args.no_sod:
        config["sod_particles"] = None
    try:
        study(args.out, **config, threads=args.threads, binary=args.binary,
              sod_timeout=args.sod_timeout, keep_snapshots=args.keep_snapshots,
              plot=not args.no_plot)
    except (ct.ConsphError, FileNotFoundError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    return 0
