"""Accuracy and cost of the gravity tree against direct summation, on the
Plummer sphere of problems/plummer.toml (G = M = a = 1, fixed softening).

Every run stops at time.end = 0, so that snapshot_0000.hdf5 holds the
initial accelerations (gravity only in this scene). Direct summation
(`gravity.solver = "direct"`, same softening) is run once as the reference;
then the tree with the geometric criterion at theta = 0.7, 0.5, 0.3, 0.2 and
the relative criterion at alpha = 0.005, 0.0025, 0.001, 0.0005. For each
setting the table gives the 50th, 90th and 99th percentile and the maximum
over the particles of

    |a_tree - a_direct| / |a_direct|      (particles matched by ParticleIDs),

the wall_gravity of step 0 (diagnostics.csv) and its ratio to the direct
run's. (The relative criterion needs |a| of the previous step; at step 0 the
binary walks the tree twice, the first walk with a geometric fallback, so
its step-0 time counts both walks.) `--check` requires p99 <= 1e-2 at the default setting (relative,
alpha = 0.0025) and p99 <= 1e-3 at one at least of the settings, and exits
non-zero otherwise.

Runs go to OUT/direct, OUT/geometric_0.7, OUT/relative_0.0025, ...;
`--from DIR` analyses such a folder again without running anything.

    .venv/bin/python scripts/validation/gravity_accuracy.py [--n-particles 100000]
        [--ranks 1|2] [--threads T] [--out DIR | --from DIR] [--csv FILE] [--check]

The reduced version of these checks runs in python/tests/test_gravity.py.
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

from .. import tools as ct

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "problems" / "plummer.toml"
#: (opening, parameter) of the tree runs; the parameter is theta or alpha.
SETTINGS = [("geometric", 0.7), ("geometric", 0.5), ("geometric", 0.3), ("geometric", 0.2),
            ("relative", 0.005), ("relative", 0.0025), ("relative", 0.001),
            ("relative", 0.0005)]
DEFAULT = ("relative", 0.0025)
DEFAULT_P99 = 1e-2  # bound on p99 at DEFAULT
STRICT_P99 = 1e-3  # bound some setting must reach
COLUMNS = ("setting", "opening", "parameter", "p50", "p90", "p99", "max",
           "wall_gravity", "ratio_to_direct", "interactions_per_particle")


def setting_name(opening: str, parameter: float) -> str:
    """The run folder of a tree setting: ``geometric_0.7``, ``relative_0.0025``."""
    return f"{opening}_{parameter:g}"


def setting_overrides(opening: str, parameter: float) -> dict:
    """--set overrides selecting the tree with this opening criterion."""
    key = "gravity.theta" if opening == "geometric" else "gravity.tolerance"
    return {"gravity.solver": "tree", "gravity.opening": opening, key: parameter}


def base_overrides(n_particles: int | None) -> dict:
    sets = {"time.end": 0.0}
    if n_particles:
        sets["initial_conditions.n_particles"] = int(n_particles)
    return sets


def vector_errors(a, b) -> np.ndarray:
    """|a - b| / |b| per row (a, b: N x 3 in the same row order)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return np.linalg.norm(a - b, axis=1) / np.linalg.norm(b, axis=1)


def matched_errors(snapshot, reference, field: str = "Acceleration") -> np.ndarray:
    """Per-particle relative difference of *field* between two snapshots,
    rows matched by ParticleIDs: |x - x_ref| / |x_ref| (vectors by norm)."""
    a = ct.read_by_id(snapshot, [field])
    b = ct.read_by_id(reference, [field])
    if not np.array_equal(a["ParticleIDs"], b["ParticleIDs"]):
        raise ValueError(f"{snapshot} and {reference} hold different particles")
    x, y = a[field], b[field]
    if x.ndim == 2:
        return vector_errors(x, y)
    return np.abs(x - y) / np.abs(y)


def summary(errors) -> dict:
    """p50, p90, p99 (numpy's linear interpolation) and max of *errors*."""
    e = np.asarray(errors, dtype=float)
    p50, p90, p99 = np.percentile(e, [50, 90, 99])
    return {"p50": float(p50), "p90": float(p90), "p99": float(p99), "max": float(e.max())}


def wall_gravity(run) -> float:
    """wall_gravity of step 0 of the run in folder *run*."""
    row = ct.step_row(run, 0)
    if "wall_gravity" not in row:
        raise KeyError(f"{run}/diagnostics.csv has no wall_gravity column: is [gravity] on?")
    return row["wall_gravity"]


def run_all(out: Path, n_particles=None, ranks=1, threads=None, scene=SCENE,
            settings=SETTINGS, timeout=ct.SCRIPT_TIMEOUT) -> None:
    """The direct reference and every tree setting, each into its folder."""
    mpirun = ct.mpirun_prefix(ranks)
    if ranks > 1 and threads is None:
        threads = 1
    sets = base_overrides(n_particles)
    print(f"direct summation -> {out / 'direct'}", flush=True)
    ct.run(scene, out / "direct", {**sets, "gravity.solver": "direct"}, threads=threads,
           mpirun=mpirun, timeout=timeout)
    for opening, parameter in settings:
        name = setting_name(opening, parameter)
        print(f"tree, {name} -> {out / name}", flush=True)
        ct.run(scene, out / name, {**sets, **setting_overrides(opening, parameter)},
               threads=threads, mpirun=mpirun, timeout=timeout)


def analyse(out, settings=SETTINGS) -> dict:
    """Compare every tree run in *out* with *out*/direct; returns
    {"n_particles", "direct_wall_gravity", "rows": [one dict per setting]}."""
    out = Path(out)
    reference = out / "direct" / "snapshot_0000.hdf5"
    t_direct = wall_gravity(out / "direct")
    rows = []
    n = None
    for opening, parameter in settings:
        name = setting_name(opening, parameter)
        err = matched_errors(out / name / "snapshot_0000.hdf5", reference)
        n = len(err)
        t = wall_gravity(out / name)
        # Counted for the final walk only (step 0 of the relative criterion
        # walks twice), so it measures the cost of one walk of any step.
        inter = ct.step_row(out / name, 0).get("gravity_interactions", float("nan"))
        rows.append({"setting": name, "opening": opening, "parameter": parameter,
                     **summary(err), "wall_gravity": t,
                     "ratio_to_direct": t / t_direct if t_direct > 0 else float("nan"),
                     "interactions_per_particle": inter / n})
    return {"n_particles": n, "direct_wall_gravity": t_direct, "rows": rows}


def table(result: dict) -> str:
    lines = [f"tree against direct summation, N = {result['n_particles']}, "
             f"direct wall_gravity {result['direct_wall_gravity']:.3f} s",
             f"{'setting':<18} {'p50':>9} {'p90':>9} {'p99':>9} {'max':>9} "
             f"{'gravity s':>10} {'/direct':>8} {'inter/part':>10}"]
    for r in result["rows"]:
        lines.append(f"{r['setting']:<18} {r['p50']:>9.2e} {r['p90']:>9.2e} {r['p99']:>9.2e} "
                     f"{r['max']:>9.2e} {r['wall_gravity']:>10.3f} {r['ratio_to_direct']:>8.4f} "
                     f"{r['interactions_per_particle']:>10.0f}")
    return "\n".join(lines)


def write_csv(result: dict, path) -> None:
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=COLUMNS)
        writer.writeheader()
        for r in result["rows"]:
            writer.writerow({k: r[k] for k in COLUMNS})


def checks(result: dict) -> list[tuple[bool, str]]:
    """(passed, description) of the two --check conditions."""
    rows = {(r["opening"], r["parameter"]): r for r in result["rows"]}
    out = []
    if DEFAULT in rows:
        p99 = rows[DEFAULT]["p99"]
        out.append((p99 <= DEFAULT_P99, f"default {setting_name(*DEFAULT)}: p99 = {p99:.2e} "
                                        f"(<= {DEFAULT_P99:g})"))
    else:
        out.append((False, f"default setting {setting_name(*DEFAULT)} was not run"))
    best = min(result["rows"], key=lambda r: r["p99"])
    out.append((best["p99"] <= STRICT_P99, f"strictest result {best['setting']}: p99 = "
                                           f"{best['p99']:.2e} (some setting <= {STRICT_P99:g})"))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n-particles", type=int, default=100000)
    ap.add_argument("--ranks", type=int, choices=(1, 2), default=1)
    ap.add_argument("--threads", type=int, help="threads per rank (default: the binary's)")
    ap.add_argument("--scene", type=Path, default=SCENE)
    ap.add_argument("--out", type=Path, default=ROOT / "output" / "gravity_accuracy")
    ap.add_argument("--from", dest="from_dir", type=Path, metavar="DIR",
                    help="analyse the runs already in DIR (no runs)")
    ap.add_argument("--csv", type=Path, metavar="FILE", help="also write the table as CSV")
    ap.add_argument("--check", action="store_true", help="exit non-zero when a bound fails")
    args = ap.parse_args(argv)

    out = args.from_dir or args.out
    if args.from_dir is None:
        run_all(out, args.n_particles, args.ranks, args.threads, args.scene)
    result = analyse(out)
    print(table(result))
    if args.csv:
        write_csv(result, args.csv)
        print(f"table written to {args.csv}")
    if args.check:
        ok = True
        for passed, text in checks(result):
            print(("  pass  " if passed else "  FAIL  ") + text)
            ok &= passed
        print("all checks passed" if ok else "SOME CHECKS FAILED")
        return 0 if ok else 1
    return 0
