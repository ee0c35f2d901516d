"""What a pair costs in a thin periodic slab against a cube (issue 20, "steps
of few active particles": a slab whose thinnest periodic side is close to 2H
must cost no more per pair than a cube; docs/hydrodynamics.md, "Thin
periodic slabs").

Runs problems/uniform_box.toml (gas at rest, Halton positions, a few global
steps of its ``max_dt``) twice at the same N and n: in a slab
``1 x 1 x thin`` and in the unit cube, on 1 rank and on 2 ranks, one thread
per rank. From each run's ``diagnostics.csv`` (the steps after the first)
it takes the stage times ``wall_density``, ``wall_pou`` (with a
correction; without one its sums ride on the other two) and ``wall_force``
and divides them by the neighbour pairs of the step, N x ``neighbours_mean``
(every stage visits the same pairs: the density solve once per iteration,
the gradient/M0 pass and the force loop once); the density stage also per
kernel evaluation (``pair_interactions``, every iteration's pairs). From
the run's closing report it takes the h solve's iterations per particle and
their maximum (counts, independent of the clock). It prints per rank count
ns per pair in each stage for both boxes and the slab/cube ratio.

Before the fix in src/neighbours/tree.rs a group query whose radius (H plus
the group's extent) passed half the thin edge returned every particle, and
the ratio of the density and gradient stages was about 35; it is about 1
now.

``--quick`` runs N = 16384 at n = 64 in a 1 x 1 x 0.125 slab (2H is 0.78 of
the thin edge; four runs, under 40 s) for python/tests/test_thin_slab.py;
the full set N = 65536 at n = 90 in a 1 x 1 x 0.0625 slab (2H = 0.85 of it).
``--binary`` measures another build (the "before" figures).
"""

from __future__ import annotations

import argparse
import math
import re
from pathlib import Path

import numpy as np

from consph import tools as ct
from consph.diag import read_diagnostics

SCENE = ct.REPO / "problems" / "uniform_box.toml"

#: (N, n, thin edge) of the full set and of --quick.
FULL = (65_536, 90, 0.0625)
QUICK = (16_384, 64, 0.125)
RANKS = [1, 2]
#: The pair loops' stages; "pou" runs only with a correction (without one
#: its sums ride on the density and force loops).
STAGES = ["density", "pou", "force"]

_ITER = re.compile(r"h solve: ([0-9.]+) iterations per particle \(max (\d+)\)")


def run_case(out: Path, box: str, size: tuple, ranks: int, binary=None,
             timeout: float = 600) -> tuple[Path, str]:
    """One run at low priority (nice 19), one thread per rank; its folder
    and its output (the closing report comes on stderr)."""
    n_part, n_neigh, thin = size
    edges = [1.0, 1.0, thin] if box == "slab" else 1.0
    folder = out / f"{box}_N{n_part}_n{n_neigh}_p{ranks}"
    sets = {"initial_conditions.generator": "halton",
            "initial_conditions.n_particles": n_part,
            "initial_conditions.box_size": edges,
            "sph.neighbours.n": n_neigh}
    prefix = ct.mpirun_prefix(ranks)
    mpirun = f"nice -n 19 {prefix}" if prefix else None
    argv = ct.command("run", SCENE, folder, sets, threads=1, mpirun=mpirun, binary=binary)
    if not prefix:
        argv = ["nice", "-n", "19"] + argv
    proc = ct.call(argv, timeout)
    if proc.returncode != 0:
        raise ct.ConsphError(f"run failed: {' '.join(argv)}\n{proc.stderr.strip()}",
                             argv=argv, returncode=proc.returncode, stderr=proc.stderr)
    return folder, proc.stdout + proc.stderr


def measure(folder: Path, stdout: str, box: str, ranks: int) -> dict:
    """Per stage ms per step and ns per pair, the mean over the steps
    after the first (which solves H from scratch)."""
    rows = read_diagnostics(folder)
    later = rows[1:] or rows
    mean = {k: float(np.mean([r[k] for r in later])) for k in later[0]}
    pairs = mean["n_particles"] * mean["neighbours_mean"]
    out = {"box": box, "ranks": ranks, "n_particles": int(mean["n_particles"]),
           "neighbours_mean": mean["neighbours_mean"], "steps": len(later),
           "pairs": pairs, "kernel_evaluations": mean["pair_interactions"]}
    for s in STAGES:
        if f"wall_{s}" not in mean:
            continue
        out[f"{s}_ms"] = 1e3 * mean[f"wall_{s}"]
        out[f"{s}_ns_per_pair"] = 1e9 * mean[f"wall_{s}"] / pairs
    out["density_ns_per_evaluation"] = 1e9 * mean["wall_density"] / mean["pair_interactions"]
    out["step_ms"] = 1e3 * mean["wall_step"]
    m = _ITER.search(stdout)
    out["iterations_per_particle"] = float(m.group(1)) if m else math.nan
    out["max_iterations"] = float(m.group(2)) if m else math.nan
    return out


def sweep(out: Path, quick: bool, binary=None, timeout: float = 600, log=print) -> list[dict]:
    """Runs every case (slab and cube on 1 and 2 ranks); the rows of :func:`measure`."""
    size = QUICK if quick else FULL
    rows = []
    for ranks in RANKS:
        for box in ["slab", "cube"]:
            folder, stdout = run_case(out, box, size, ranks, binary, timeout)
            rows.append(measure(folder, stdout, box, ranks))
            r = rows[-1]
            log(f"{box} P={ranks}: " + ", ".join(
                f"{s} {r[f'{s}_ms']:.1f} ms ({r[f'{s}_ns_per_pair']:.1f} ns/pair)"
                for s in present([r])) + f", step {r['step_ms']:.1f} ms, "
                f"h iterations {r['iterations_per_particle']:.2f} (max {r['max_iterations']:.0f})")
    return rows


def present(rows: list[dict]) -> list[str]:
    """The stages of :data:`STAGES` that every row timed."""
    return [s for s in STAGES if all(f"{s}_ms" in r for r in rows)]


def ratios(rows: list[dict]) -> list[dict]:
    """Per rank count, slab over cube of each stage's ns per pair (and of
    the h solve's iterations per particle)."""
    out = []
    for ranks in RANKS:
        slab = next(r for r in rows if r["box"] == "slab" and r["ranks"] == ranks)
        cube = next(r for r in rows if r["box"] == "cube" and r["ranks"] == ranks)
        ratio = {"ranks": ranks}
        for s in present(rows):
            ratio[s] = slab[f"{s}_ns_per_pair"] / cube[f"{s}_ns_per_pair"]
        ratio["iterations"] = slab["iterations_per_particle"] / cube["iterations_per_particle"]
        out.append(ratio)
    return out


def table(rows: list[dict], rat: list[dict]) -> str:
    """The measurements and the ratios, as Markdown."""
    cols = ["box", "ranks", "n_particles", "neighbours_mean"] + [
        f"{s}_{u}" for s in present(rows) for u in ("ms", "ns_per_pair")] + [
        "density_ns_per_evaluation", "step_ms", "iterations_per_particle", "max_iterations"]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in rows:
        lines.append("| " + " | ".join(
            f"{r[c]:.4g}" if isinstance(r[c], float) else str(r[c]) for c in cols) + " |")
    stages = present(rows)
    lines += ["", "| ranks | " + " | ".join(f"slab/cube {s}" for s in stages)
              + " | h iterations |", "|---|" + "---|" * (len(stages) + 1)]
    for q in rat:
        lines.append(f"| {q['ranks']} | " + " | ".join(f"{q[s]:.2f}" for s in stages)
                     + f" | {q['iterations']:.2f} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    for flag, kw in [
        ("--out", dict(type=Path, default=Path("thin_slab"), help="folder of the runs")),
        ("--quick", dict(action="store_true", help="the small set (under 40 s)")),
        ("--binary", dict(help="the consph binary (default: this checkout's release build)")),
        ("--timeout", dict(type=float, default=600, help="seconds per run")),
    ]:
        ap.add_argument(flag, **kw)
    args = ap.parse_args(argv)
    rows = sweep(args.out, args.quick, args.binary, args.timeout)
    print(table(rows, ratios(rows)))
    return 0
