#!/usr/bin/env python3
"""Issue 20's table: consph against the reference SPH code, row by row.

Runs each row with the built binary on 1 rank x 2 threads (``--threads``)
and prints per row:

- wall: this script's clock around the run, the best of ``--repeat``; and
  the run's cpu seconds (user + system): cpu / wall well below the threads
  says the machine was not quiet;
- updates: the sum of ``n_active`` over the steps of diagnostics.csv, the
  initial state's computation left out (``consph.diag.particle_updates``);
- us per update: wall / updates; and over the steps alone (their
  ``wall_step`` / updates), without the set-up and the initial state;
- hydro loops' pairs per second per core: the ``pair_interactions``
  column, which counts every kernel evaluation of the h solve, the
  M0/gradient pass and the force loop, over the seconds of those three
  stages (``wall_density + wall_pou + wall_force``) over the threads;
- force loop >= pairs per second per core: n_active x the mean neighbour
  count, per step, over ``wall_force`` over the threads; a lower bound, as a
  force pair lies within max(H_a, H_b) and the count within H_a;
- h solve: iterations per particle of the last step (the run's printed
  "h solve: X iterations per particle"; the last step ends a block, so
  every particle is active in it);
- stage shares: each ``wall_<stage>`` over ``wall_step``, summed over the
  run (``other``: what no stage timer holds);
- the Sod rows' L1 density error of the last snapshot on 0.5 <= x <= 1.5
  against the exact Riemann solution (``consph.validation.sod``, as
  scripts/validation/validate_sod.py);
- beside ours, the reference code's figures from the issue, the ratio
  consph / reference and the issue's target.

The rows (``--rows``, default all):

- ``sod85``, ``sod200``: problems/sod.toml (104 976 particles) at
  ``sph.neighbours.n`` 85 and 200, to t = 0.2;
- ``sod400``: the same at n = 400, to t = 0.05;
- ``evrard``: problems/evrard.toml at 20 000 particles, n = 100 (the
  scene's), with self-gravity, 40 global steps of 1e-3 (consph has no
  fixed-step key: ``time.stepping = "global"`` with ``time.max_dt = 1e-3``
  and ``time.end = 0.04``, every criterion wanting more there; the steps
  taken are printed).

Every row runs at ``time.courant = 0.2`` (the reference's CFL 0.1 multiplies
2H), a constant ``viscosity.alpha = 0.8`` (``switch = "none"``) with
``balsara = true``, ``beta = 3`` and ``conductivity = 0``.

The longest step of the Sod rows. The reference puts every step on its time
line, (t_end - t_begin) / 2^k, below its ``dt_max`` 0.01: its longest step
is 0.2/32 = 0.05/8 = 0.00625 in all three rows. consph cuts its bins from
the block, the largest step any particle wants capped by ``time.max_dt``.
With ``max_dt = 0.01`` the block at n = 200 is the undisturbed right
state's Courant step, 0.00873; the left state's 0.00390 falls below half of
it, and its 93 312 particles take a quarter, 0.00218, against the
reference's 0.003125: 36 % more updates (4.57e7 against 3.36e7 per unit
time, at t = 0.044). ``time.max_dt`` at the reference's longest step gives
both codes the same time line, so by default the Sod rows run at
``max_dt`` = the largest t_end / 2^k <= 0.01 (``--max-dt 0.01`` runs the
issue's literal setting). Measured so at n = 200 to t = 0.2: 6.612e6
updates against the reference's 6.7e6, L1 0.00835 against 0.0083.

    .venv/bin/python scripts/bench/bench_reference.py [--rows sod85,sod200,sod400,evrard]
        [--repeat 1] [--quick] [--threads 2] [--max-dt DT] [--bin target/release/consph]
        [--out DIR] [--csv FILE] [--set KEY=VALUE ...]

``--set``: a scene key on top of every row's settings, e.g. ``--set
sph.h_tolerance=1e-4`` for what the h solve's tolerance costs and buys.

``--quick``: the same rows at 1/8 of the particles (13 122 in the tube,
2 500 in the sphere), n = 200 for the n = 400 row (n = 400 would need H
beyond half the box's 0.5 edge) and a tenth of the end time, in well under
a minute for the test suite (python/tests/test_bench_reference.py); its
figures are not comparable with the reference's.
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import re
import resource
import sys
import tempfile
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path

from consph import tools as ct
from consph.validation import sod as vsod

#: This checkout (scripts/bench/ -> ../..): its scenes and its release build,
#: which need not be the checkout the installed package lives in.
REPO = Path(__file__).resolve().parents[2]
SOD = REPO / "problems" / "sod.toml"
EVRARD = REPO / "problems" / "evrard.toml"
BINARY = REPO / "target" / "release" / "consph"
STAGES = ("drift", "domain", "halo", "tree", "density", "eos", "switches", "pou", "force",
          "gravity", "kick", "io")
LOOPS = ("density", "pou", "force")
COMMON = {"time.courant": 0.2, "viscosity.alpha": 0.8, "viscosity.switch": "none",
          "viscosity.balsara": True, "viscosity.beta": 3.0, "viscosity.conductivity": 0.0,
          "output.snapshot_times": []}
#: The reference's dt_max.
REFERENCE_MAX_DT = 0.01
#: The largest neighbour number of --quick.
QUICK_MAX_N = 200
H_SOLVE = re.compile(r"h solve: ([0-9.eE+-]+) iterations per particle")


@dataclass
class Row:
    """One row of the table: the scene, its overrides, the reference
    code's figures (None where the issue gives none) and the target."""
    name: str
    title: str
    scene: Path
    n_particles: int
    end: float
    sets: dict
    ref_us: float
    ref_updates: float | None
    ref_wall: float | None
    ref_l1: float | None
    target_us: float
    sod: bool = True
    fixed_dt: float | None = None


ROWS = {
    "sod85": Row("sod85", "Sod, n = 85, to t = 0.2", SOD, 104976, 0.2,
                 {"sph.neighbours.n": 85}, 2.77, 1.15e7, 31.8, None, 1.4),
    "sod200": Row("sod200", "Sod, n = 200, to t = 0.2", SOD, 104976, 0.2,
                  {"sph.neighbours.n": 200}, 5.67, 6.7e6, 38.1, 0.0083, 2.8),
    "sod400": Row("sod400", "Sod, n = 400, to t = 0.05", SOD, 104976, 0.05,
                  {"sph.neighbours.n": 400}, 9.63, 1.73e6, 16.6, None, 4.8),
    "evrard": Row("evrard", "Evrard, 20k, 40 global steps of 1e-3, gravity", EVRARD, 20000,
                  0.04, {"sph.neighbours.n": 100, "time.stepping": "global"}, 11.0, None,
                  None, None, 6.0, sod=False, fixed_dt=1e-3),
}


def timeline_step(end: float, cap: float = REFERENCE_MAX_DT) -> float:
    """The reference's longest step: the largest end / 2^k not above *cap*."""
    k = 0
    while end / 2 ** k > cap * (1.0 + 1e-12):
        k += 1
    return end / 2 ** k


def overrides(row: Row, quick: bool, max_dt: float | None) -> dict:
    """The ``--set`` values of *row* (at 1/8 of the particles, n at most
    ``QUICK_MAX_N`` and a tenth of the end time when *quick*)."""
    n = row.n_particles // 8 if quick else row.n_particles
    end = row.end / 10 if quick else row.end
    sets = dict(row.sets)
    if quick and "sph.neighbours.n" in sets:
        # n = 400 would need H beyond half the 0.5 box edge at 1/8 of the particles.
        sets["sph.neighbours.n"] = min(sets["sph.neighbours.n"], QUICK_MAX_N)
    if row.fixed_dt is not None:
        dt = row.fixed_dt
    else:
        dt = max_dt if max_dt is not None else timeline_step(end)
    return {**COMMON, "initial_conditions.n_particles": n, "time.end": end,
            "time.max_dt": dt, **sets}


def run_once(row: Row, out: Path, sets: dict, threads: int, binary) -> dict:
    """One run of *row* into *out*: wall seconds and the printed h solve."""
    argv = ct.command("run", row.scene, out, sets, threads=threads, binary=binary)
    cpu0 = children_cpu()
    start = time.perf_counter()
    proc = ct.call(argv, timeout=ct.SCRIPT_TIMEOUT)
    wall = time.perf_counter() - start
    cpu = children_cpu() - cpu0
    if proc.returncode != 0:
        raise ct.ConsphError(f"consph failed (exit {proc.returncode}): {' '.join(argv)}\n"
                             f"{proc.stderr.strip()}", argv=argv, returncode=proc.returncode,
                             stderr=proc.stderr, stdout=proc.stdout)
    found = H_SOLVE.search(proc.stderr + proc.stdout)
    return {"wall": wall, "cpu": cpu,
            "h_iterations": float(found.group(1)) if found else math.nan}


def children_cpu() -> float:
    """User + system seconds of the finished child processes."""
    use = resource.getrusage(resource.RUSAGE_CHILDREN)
    return use.ru_utime + use.ru_stime


def measure(row: Row, out: Path, sets: dict, threads: int, binary, repeat: int) -> dict:
    """Best of *repeat* runs of *row*; the figures of the module doc."""
    runs = []
    for k in range(repeat):
        d = out / (row.name if repeat == 1 else f"{row.name}_{k}")
        runs.append((run_once(row, d, sets, threads, binary), d))
    best, d = min(runs, key=lambda r: r[0]["wall"])
    rows = ct.read_diagnostics(d)
    steps = rows[1:]
    updates = ct.particle_updates(rows)
    total = lambda key: sum(r.get(key, 0.0) for r in rows)  # noqa: E731
    step_seconds = total("wall_step")
    loops = sum(total(f"wall_{s}") for s in LOOPS)
    force_pairs = sum(r["n_active"] * r["neighbours_mean"] for r in steps)
    res = {
        "row": row.name,
        "particles": int(sets["initial_conditions.n_particles"]),
        "n": sets.get("sph.neighbours.n", math.nan),
        "end": sets["time.end"],
        "max_dt": sets["time.max_dt"],
        "threads": threads,
        "wall": best["wall"],
        "walls": " ".join(f"{r['wall']:.2f}" for r, _ in runs),
        "cpu": best["cpu"],
        "steps": len(steps),
        "updates": updates,
        "us_per_update": 1e6 * best["wall"] / updates,
        "step_us_per_update": 1e6 * sum(r["wall_step"] for r in steps) / updates,
        "pairs": total("pair_interactions"),
        "loop_pairs_per_s_core": total("pair_interactions") / loops / threads,
        "force_pairs_per_s_core_min": force_pairs / total("wall_force") / threads,
        "h_iterations": best["h_iterations"],
        "step_seconds": step_seconds,
    }
    for s in STAGES:
        res[f"share_{s}"] = total(f"wall_{s}") / step_seconds
    res["share_other"] = 1.0 - sum(res[f"share_{s}"] for s in STAGES)
    res["l1"] = math.nan
    if row.sod:
        res["l1"] = vsod.analyse(ct.snapshot_paths(d)[-1])["L1"]
    nan = lambda v: math.nan if v is None else v  # noqa: E731
    res.update({"ref_us": row.ref_us, "ref_updates": nan(row.ref_updates),
                "ref_wall": nan(row.ref_wall), "ref_l1": nan(row.ref_l1),
                "target_us": row.target_us})
    res["ratio_us"] = res["us_per_update"] / row.ref_us
    res["ratio_updates"] = updates / res["ref_updates"]
    res["ratio_wall"] = best["wall"] / res["ref_wall"]
    res["ratio_l1"] = res["l1"] / res["ref_l1"]
    return res


def report(row: Row, r: dict, quick: bool) -> str:
    """The printed block of one row."""
    shares = ", ".join(f"{s} {r[f'share_{s}']:.1%}" for s in (*STAGES, "other")
                       if abs(r[f"share_{s}"]) >= 0.0005)
    met = "met" if r["us_per_update"] <= r["target_us"] else "not met"
    lines = [f"{row.title}{' (quick: not comparable)' if quick else ''}: "
             f"{r['particles']} particles, n = {r['n']:g}, to t = {r['end']:g}, "
             f"max_dt {r['max_dt']:g}, "
             f"{r['threads']} thread(s)",
             f"  wall {r['wall']:.2f} s (runs: {r['walls']}; cpu {r['cpu']:.2f} s, "
             f"{r['cpu'] / r['wall']:.2f} cores busy), {r['steps']} steps, "
             f"{r['updates']:.4g} updates, {r['us_per_update']:.3f} us per update "
             f"(target {r['target_us']:g}: {met}; {r['step_us_per_update']:.3f} over the "
             f"steps alone)",
             f"  hydro loops {r['loop_pairs_per_s_core']:.3g} pairs/s/core, force loop >= "
             f"{r['force_pairs_per_s_core_min']:.3g} pairs/s/core, h solve "
             f"{r['h_iterations']:.2f} iterations per particle (last step)",
             f"  stages: {shares}"]
    if row.sod:
        lines.append(f"  L1 density error (0.5 <= x <= 1.5): {r['l1']:.5f}")
    ref = [f"{r['ref_us']:g} us (x{r['ratio_us']:.2f})"]
    if math.isfinite(r["ref_updates"]):
        ref.append(f"{r['ref_updates']:.3g} updates (x{r['ratio_updates']:.2f})")
    if math.isfinite(r["ref_wall"]):
        ref.append(f"{r['ref_wall']:g} s (x{r['ratio_wall']:.2f})")
    if math.isfinite(r["ref_l1"]):
        ref.append(f"L1 {r['ref_l1']:g} (x{r['ratio_l1']:.2f})")
    lines.append("  reference: " + ", ".join(ref) + " (consph / reference in brackets)")
    return "\n".join(lines)


def table(results: list) -> str:
    """The rows side by side, as the issue's table (Markdown)."""
    fmt = lambda v, f: "-" if not math.isfinite(v) else format(v, f)  # noqa: E731
    lines = ["| row | us/update (reference, x) | target | updates (reference, x) | L1 "
             "(reference) | wall s |", "|---|---|---|---|---|---|"]
    for r in results:
        lines.append(
            f"| {r['row']} | {r['us_per_update']:.3g} ({r['ref_us']:g}, x{r['ratio_us']:.2f}) "
            f"| {r['target_us']:g} | {r['updates']:.3g} ({fmt(r['ref_updates'], '.3g')}, "
            f"x{fmt(r['ratio_updates'], '.2f')}) | {fmt(r['l1'], '.4f')} "
            f"({fmt(r['ref_l1'], 'g')}) | {r['wall']:.1f} |")
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rows", default=",".join(ROWS),
                    help=f"comma-separated, of {', '.join(ROWS)} (default all)")
    ap.add_argument("--repeat", type=int, default=1, help="best of this many runs (default 1)")
    ap.add_argument("--quick", action="store_true",
                    help="1/8 of the particles, a tenth of the end time")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--max-dt", type=float, default=None,
                    help="time.max_dt of the Sod rows (default: the reference's longest "
                         "step, the largest t_end / 2^k <= 0.01)")
    ap.add_argument("--bin", default=None, help="the consph binary (default "
                    "$CONSPH_BINARY, else this checkout's target/release/consph)")
    ap.add_argument("--out", type=Path, default=None, help="run directories (default: a "
                    "new temporary directory)")
    ap.add_argument("--csv", type=Path, default=None, help="write one line per row here")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a scene key for every row on top of the table's settings (a TOML "
                         "value), e.g. --set sph.h_tolerance=1e-4; repeatable")
    a = ap.parse_args()
    extra = {}
    for item in a.set:
        key, eq, value = item.partition("=")
        if not eq or not key.strip():
            ap.error(f"--set {item!r}: expected KEY=VALUE, e.g. sph.h_tolerance=1e-4")
        try:
            extra[key.strip()] = tomllib.loads(f"v = {value}")["v"]
        except tomllib.TOMLDecodeError:
            extra[key.strip()] = value
    names = [s.strip() for s in a.rows.split(",") if s.strip()]
    unknown = [s for s in names if s not in ROWS]
    if unknown or not names or a.repeat < 1:
        ap.error(f"--rows: unknown {unknown} (known: {', '.join(ROWS)})" if unknown or not names
                 else "--repeat must be at least 1")
    binary = a.bin or os.environ.get("CONSPH_BINARY") or BINARY
    base = a.out or Path(tempfile.mkdtemp(prefix="bench_reference_"))
    print(f"consph {ct.find_binary(binary)}, 1 rank x {a.threads} thread(s), runs in {base}")
    results = []
    for name in names:
        row = ROWS[name]
        sets = {**overrides(row, a.quick, a.max_dt), **extra}
        r = measure(row, base, sets, a.threads, binary, a.repeat)
        results.append(r)
        print(report(row, r, a.quick), flush=True)
    print(table(results))
    if a.csv:
        with open(a.csv, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(results[0]))
            w.writeheader()
            w.writerows(results)
        print(f"wrote {a.csv}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
