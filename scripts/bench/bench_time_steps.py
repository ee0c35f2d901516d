#!/usr/bin/env python3
"""What individual time steps save: the Evrard collapse with power-of-two
time bins against one global step, in one run of this script.

Runs problems/evrard.toml (N particles, default 100k) to t = 0.8 twice,
``time.stepping = "individual"`` (the default) and ``"global"``, with the
same threads and ranks, and prints for each: steps, particle updates (the
sum of ``n_active`` over the steps: densities and forces computed),
energy error at the synchronised steps, wall seconds and the wall seconds
per stage; then the two ratios, global over individual, of updates and of
wall time. The last block's bins are printed too.

    .venv/bin/python scripts/bench/bench_time_steps.py [--n-particles 100000]
        [--end 0.8] [--ranks 1] [--threads 2] [--out DIR] [--json]

Wall time is the script's own clock around each run (the machine's load
is the same for both only when nothing else runs).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

from consph import tools as ct

EVRARD = ct.REPO / "problems" / "evrard.toml"
STAGES = ("domain", "halo", "tree", "density", "eos", "switches", "pou", "force", "gravity",
          "drift", "kick", "io")


def measure(out: Path, n: int, end: float, stepping: str, ranks: int, threads: int) -> dict:
    sets = {"initial_conditions.n_particles": n, "time.end": end,
            "time.stepping": stepping, "output.snapshot_times": []}
    mpirun = ct.mpirun_prefix(ranks) if ranks > 1 else None
    wall = ct.run(EVRARD, out, sets, threads=threads, mpirun=mpirun, timeout=ct.SCRIPT_TIMEOUT)
    rows = ct.read_diagnostics(out)
    last = rows[-1]
    bins = {k: int(v) for k, v in last.items() if k.startswith("bin_") and v > 0}
    return {
        "stepping": stepping,
        "steps": len(rows) - 1,
        "updates": ct.particle_updates(rows),
        "energy_error": ct.energy_error(out),
        "wall": wall,
        "stages": {s: sum(r.get(f"wall_{s}", 0.0) for r in rows) for s in STAGES},
        "bins": bins,
    }


def run_lines(r: dict, n: int) -> list:
    st = ", ".join(f"{k} {v:.1f}" for k, v in r["stages"].items() if v > 0.05)
    return [f"{r['stepping']:>10}: {r['steps']:5d} steps, {r['updates']:.4e} updates "
            f"({r['updates'] / n:.1f} per particle), energy {r['energy_error']:.2e}, "
            f"wall {r['wall']:.1f} s",
            f"{'':>12}stages (s): {st}",
            f"{'':>12}last bins: {r['bins']}"]


def report(res: dict, n: int) -> str:
    lines = [line for r in res.values() for line in run_lines(r, n)]
    ind, glob = res["individual"], res["global"]
    lines.append(f"global / individual: updates {glob['updates'] / ind['updates']:.2f}x, "
                 f"wall time {glob['wall'] / ind['wall']:.2f}x")
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n-particles", type=int, default=100000)
    ap.add_argument("--end", type=float, default=0.8)
    ap.add_argument("--ranks", type=int, default=1)
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    base = a.out or Path(tempfile.mkdtemp(prefix="bench_time_steps_"))
    res = {}
    for stepping in ("individual", "global"):
        res[stepping] = measure(base / stepping, a.n_particles, a.end, stepping, a.ranks,
                                a.threads)
        print(run_lines(res[stepping], a.n_particles)[0], flush=True)
    print(report(res, a.n_particles))
    if a.json:
        print(json.dumps(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())
