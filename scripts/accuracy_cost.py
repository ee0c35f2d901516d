#!/usr/bin/env python3
"""Accuracy against cost of the consistency corrections (`[sph] correction`).

For each kernel, correction and neighbour number n, measures

1. the accuracy on a glass: ``consph interpolate`` on one relaxed glass of
   N particles (a periodic unit box, made once by ``consph ic`` with
   ``initial_conditions.generator = "glass"`` at n = 64 and read back as a
   file IC for every case): RMS relative errors err_f and err_grad of a
   linear, a quadratic and a sine function and of their gradients, and
   sigma(M0);
2. the Sod L1 density error: ``problems/sod.toml`` at reduced size to
   t = 0.2, the last snapshot compared with the exact solution by
   scripts/validate_sod.py; a run that fails (non-zero exit: unstable, or
   rejected) or times out is recorded as an empty cell and a note;
3. the cost of a step: a few global steps of ``problems/uniform_box.toml``
   (every particle active every step): seconds_per_step and
   pair_interactions are the means of ``wall_step`` and
   ``pair_interactions`` of diagnostics.csv over the steps >= 2 (steps 0
   and 1 warm up);
4. the cost of resolution at Zhu scaling: ``uniform_box`` with correction
   none and wendland_c4 for N in a sweep and n = 64 (N / N_min)^(1/2), N_min
   the smallest N of the sweep (8192 by default, so n = 64 (N/8192)^(1/2);
   quick mode starts at N = 2048 with n = 64 because wendland_c4 rejects
   n < 62), and the log-log least-squares exponents of seconds_per_step and
   pair_interactions against N. The pair count is proportional to N times
   the actual neighbour count (neighbours_mean), which on the random
   (Poisson) box is about n - 16 for wendland_c4, not n: so the pair
   exponent is 1.5 plus a bias that shrinks with n (about 1.6 in quick
   mode, 1.58 at full size); the summary also gives the exponents of
   neighbours_mean and of pair_interactions / (N neighbours_mean).

Writes into OUT:

- ``accuracy_cost.csv``: one row per kernel x correction x n x function,
  columns :data:`COLUMNS` (n_particles = the glass N, distribution = glass,
  an empty cell where a figure does not apply or was not measured);
- ``interpolation.csv``: the rows of ``consph interpolate`` as the binary
  wrote them (its distribution column says "file": the glass);
- ``resolution_cost.csv``: n_particles, n, seconds_per_step, pair_interactions;
- ``accuracy_cost.png``: error against seconds per step (log-log), one panel
  per error measure (err_grad of the sine function, sod_l1 when measured,
  sigma_m0), colour = correction, marker = n, filled = first kernel, and
  the Pareto front (points no other point beats in both time and error)
  ringed and joined by a step line;
- ``resolution_cost.png``: seconds per step against N with the fit;
- ``summary.txt`` (also printed): each correction's cost relative to none
  per kernel and n (ratios of seconds_per_step and of pair_interactions),
  the Pareto fronts, the exponents, and notes on failed runs, correction
  fallbacks and consistent Shepard iterations.

The CSVs are rewritten (to a temporary name, then renamed) after every
case, so an interrupted study leaves the cases done so far. Run
directories are kept in OUT/runs (the uniform_box snapshots are deleted
unless --keep-snapshots).

Examples (1 rank, 2 threads per binary call by default)::

    .venv/bin/python scripts/accuracy_cost.py --out output/accuracy_cost
    .venv/bin/python scripts/accuracy_cost.py --out /tmp/ac --quick   # ~1 min
    .venv/bin/python scripts/accuracy_cost.py --out /tmp/ac --quick --sod \\
        --corrections none cspm --neighbours 64

The full study (2 kernels x 9 corrections x 3 n, glass N = 16384, Sod
N = 9216, box N = 32768, resolution up to N = 131072) is dominated by the
54 Sod runs, about half a minute each at n = 64 on 2 cores and more at
larger n: expect an hour or more. Quick mode (wendland_c4; none, shepard,
consistent_shepard, cspm, fpm, iad0, msph; n = 64, 100; glass N = 2048, box
N = 4096, resolution N = 2048 ... 8192; no Sod unless --sod) takes well
under a minute.
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import re
import shutil
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import consph_tools as ct  # noqa: E402
import validate_sod  # noqa: E402

POU_SCENE = ct.POU_SCENE
SOD_SCENE = ct.REPO / "problems" / "sod.toml"
BOX_SCENE = ct.REPO / "problems" / "uniform_box.toml"

#: Every correction, in the order of the docs (src/hydro/correction/params.rs).
CORRECTIONS = ("none", "shepard", "consistent_shepard", "cspm", "fpm", "iad",
               "iad0", "msph", "kgf")
#: The test functions of ``consph interpolate``, in its row order.
FUNCTIONS = ("linear", "quadratic", "sine")
#: Columns of accuracy_cost.csv, in order.
COLUMNS = ("kernel", "correction", "n", "n_particles", "distribution", "function",
           "err_f", "err_grad", "sigma_m0", "sod_l1", "seconds_per_step",
           "pair_interactions")
#: Columns of resolution_cost.csv, in order.
RESOLUTION_COLUMNS = ("n_particles", "n", "seconds_per_step", "pair_interactions")
#: Neighbour number of the glass relaxation.
GLASS_NEIGHBOURS = 64
#: Steps before this one are warm-up and not timed.
FIRST_TIMED_STEP = 2
#: Threads per binary call (one rank).
THREADS = 2
#: Kernel and correction of the resolution sweep; n at its smallest N.
RESOLUTION_KERNEL = "wendland_c4"
RESOLUTION_N = 64
#: The power-step cap of consistent Shepard (`sph.shepard_iterations` default).
SHEPARD_ITERATION_CAP = 30

#: The full-size study.
FULL = dict(kernels=("wendland_c4", "wendland_c2"), corrections=CORRECTIONS,
            neighbours=(64, 128, 256), glass_particles=16384, sod_particles=9216,
            box_particles=32768,
            resolution_particles=(8192, 16384, 32768, 65536, 131072))
#: ``--quick``: one kernel, seven corrections, small sizes, no Sod.
QUICK = dict(kernels=("wendland_c4",),
             corrections=("none", "shepard", "consistent_shepard", "cspm", "fpm",
                          "iad0", "msph"),
             neighbours=(64, 100), glass_particles=2048, sod_particles=None,
             box_particles=4096, resolution_particles=(2048, 4096, 8192))


# -- small helpers ---------------------------------------------------------

def sod_end_time(scene: Path = SOD_SCENE) -> float:
    """``time.end`` of the Sod scene (0.2)."""
    with open(scene, "rb") as fh:
        return float(tomllib.load(fh)["time"]["end"])


def as_n(value):
    """A neighbour number as an int when it is whole, else a float."""
    value = float(value)
    return int(value) if value.is_integer() else value


def number(text) -> float | None:
    """A CSV cell as a float; None for an empty or non-numeric cell or NaN."""
    if text is None:
        return None
    if isinstance(text, (int, float)):
        value = float(text)
    else:
        text = str(text).strip()
        if not text:
            return None
        try:
            value = float(text)
        except ValueError:
            return None
    return value if math.isfinite(value) else None


def cell(value) -> str:
    """A value for a CSV cell: empty for None/NaN, repr for floats."""
    if value is None:
        return ""
    if isinstance(value, str):
        return value
    if isinstance(value, (bool, np.bool_)):
        return str(value)
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    value = float(value)
    return repr(value) if math.isfinite(value) else ""


def write_csv(path: Path, columns, rows) -> None:
    """Write *rows* (dicts) with *columns* to *path* atomically: to a
    temporary name in the same folder, then renamed."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(columns)
        for row in rows:
            writer.writerow([cell(row.get(c)) for c in columns])
    os.replace(tmp, path)


def write_text(path: Path, text: str) -> None:
    """Write *text* to *path* atomically."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def read_csv(path) -> list[dict]:
    """Rows of a CSV file as dicts of stripped strings."""
    with open(path, newline="") as fh:
        reader = csv.reader(fh)
        header = [h.strip() for h in next(reader)]
        return [dict(zip(header, (v.strip() for v in raw))) for raw in reader if raw]


def call(argv: list[str], timeout: float | None) -> float:
    """Run *argv*; return the wall seconds. Raises ct.ConsphError on a
    non-zero exit or a timeout."""
    start = time.perf_counter()
    try:
        proc = subprocess.run(argv, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired as err:
        raise ct.ConsphError(f"timed out after {timeout:g} s: {' '.join(argv)}") from err
    seconds = time.perf_counter() - start
    if proc.returncode != 0:
        raise ct.ConsphError(
            f"command failed (exit {proc.returncode}): {' '.join(argv)}\n"
            f"--- stderr ---\n{proc.stderr.strip()}\n"
            f"--- stdout (tail) ---\n{proc.stdout.strip()[-2000:]}")
    return seconds


def short_error(err: Exception, width: int = 400, strip_scene: bool = False) -> str:
    """One line from a ConsphError: the exit status and the first
    ``error`` line of stderr (else its first line); with *strip_scene*
    without the ``SCENE.toml:LINE:`` prefix of the binary's messages."""
    text = str(err)
    head = text.splitlines()[0] if text else type(err).__name__
    status = head.split(":")[0] if head.startswith("command failed") else head
    stderr = text.split("--- stderr ---", 1)[1].split("--- stdout", 1)[0] \
        if "--- stderr ---" in text else ""
    lines = [ln.strip() for ln in stderr.splitlines() if ln.strip()]
    errors = [ln for ln in lines if "error" in ln.lower()] or lines
    line = f"{status}: {errors[0]}" if errors else status
    if strip_scene:
        line = re.sub(r"\S+\.toml:\d+: ", "", line)
    return line if len(line) <= width else line[: width - 3] + "..."


def tag(kernel: str, correction: str, n) -> str:
    """A directory / file name part for one case."""
    return f"{kernel}_{correction}_n{n}"


# -- the measurements ------------------------------------------------------

def glass_sets(glass: Path, n_particles: int) -> dict:
    """Overrides that read the glass as a file IC."""
    return {"initial_conditions.generator": "file",
            "initial_conditions.file": str(Path(glass).resolve()),
            "initial_conditions.n_particles": int(n_particles)}


def make_glass(out: Path, n_particles: int, threads=THREADS, binary=None,
               log=print, timeout: float | None = 3600) -> Path:
    """The glass of *n_particles* in *out* (``glass_N{N}.hdf5``), relaxed by
    ``consph ic`` unless it is there already."""
    path = Path(out) / f"glass_N{n_particles}.hdf5"
    if path.is_file():
        log(f"glass N={n_particles}: reusing {path}")
        return path
    tmp = path.with_name(f".tmp_{path.name}")
    tmp.unlink(missing_ok=True)
    argv = ct.command("ic", POU_SCENE, tmp,
                      {"initial_conditions.generator": "glass",
                       "initial_conditions.n_particles": int(n_particles),
                       "sph.neighbours.n": GLASS_NEIGHBOURS},
                      threads=threads, binary=binary)
    seconds = call(argv, timeout)
    os.replace(tmp, path)
    log(f"glass N={n_particles} relaxed in {seconds:.1f} s: {path}")
    return path


def interpolate(glass: Path, n_particles: int, kernel: str, correction: str, n,
                work: Path, threads=THREADS, binary=None,
                timeout: float | None = 3600) -> list[dict]:
    """``consph interpolate`` of one case on the glass: its CSV rows (dicts
    of strings keyed by the binary's header), one per function."""
    tmp = Path(work) / f"interpolate_{tag(kernel, correction, n)}.csv"
    tmp.unlink(missing_ok=True)
    sets = {**glass_sets(glass, n_particles), "sph.kernel": kernel,
            "sph.neighbours.n": as_n(n), "sph.correction": correction}
    try:
        call(ct.command("interpolate", POU_SCENE, tmp, sets, threads=threads,
                        binary=binary), timeout)
        rows = read_csv(tmp)
    finally:
        tmp.unlink(missing_ok=True)
    if not rows:
        raise ct.ConsphError(f"consph interpolate wrote no rows for {tag(kernel, correction, n)}")
    return rows


def cost_from_rows(rows: list[dict], first_step: int = FIRST_TIMED_STEP) -> tuple[float, float]:
    """(seconds_per_step, pair_interactions): the means of wall_step and
    pair_interactions over the diagnostics rows with step >= *first_step*."""
    timed = [r for r in rows if r["step"] >= first_step]
    if not timed:
        raise ValueError(f"no diagnostics rows with step >= {first_step}")
    return (float(np.mean([r["wall_step"] for r in timed])),
            float(np.mean([r["pair_interactions"] for r in timed])))


def step_cost(run_dir: Path, kernel: str, correction: str, n, n_particles: int,
              threads=THREADS, binary=None, keep_snapshots: bool = False,
              timeout: float | None = 3600) -> tuple[float, float, float]:
    """Run ``uniform_box`` for one case into *run_dir*; return
    :func:`cost_from_rows` of its diagnostics and the mean neighbours_mean
    of the same rows (the actual neighbour count, below n on the random box)."""
    run_dir = Path(run_dir)
    shutil.rmtree(run_dir, ignore_errors=True)
    sets = {"initial_conditions.n_particles": int(n_particles),
            "sph.neighbours.n": as_n(n), "sph.kernel": kernel,
            "sph.correction": correction}
    call(ct.command("run", BOX_SCENE, run_dir, sets, threads=threads, binary=binary,
                    extra=["--quiet"]), timeout)
    rows = ct.read_diagnostics(run_dir)
    seconds, pairs = cost_from_rows(rows)
    neighbours = float(np.mean([r["neighbours_mean"] for r in rows
                                if r["step"] >= FIRST_TIMED_STEP]))
    if not keep_snapshots:
        for path in run_dir.glob("snapshot_*.hdf5"):
            path.unlink()
    return seconds, pairs, neighbours


def sod_l1(run_dir: Path, kernel: str, correction: str, n, n_particles: int,
           threads=THREADS, binary=None, timeout: float | None = 3600) -> float:
    """Run the Sod tube for one case into *run_dir*; return the L1 density
    error of its final snapshot (t = time.end) against the exact solution.
    Raises ct.ConsphError when the run fails or stops short of t_end."""
    run_dir = Path(run_dir)
    shutil.rmtree(run_dir, ignore_errors=True)
    sets = {"initial_conditions.n_particles": int(n_particles),
            "sph.neighbours.n": as_n(n), "sph.kernel": kernel,
            "sph.correction": correction}
    call(ct.command("run", SOD_SCENE, run_dir, sets, threads=threads, binary=binary,
                    extra=["--quiet"]), timeout)
    snaps = ct.snapshot_paths(run_dir)
    t_end = sod_end_time()
    if not snaps or abs(ct.snapshot_time(snaps[-1]) - t_end) > 1e-6 * max(t_end, 1.0):
        got = f"{ct.snapshot_time(snaps[-1]):g}" if snaps else "none"
        raise ct.ConsphError(f"no final snapshot at t = {t_end:g} (last: {got})")
    l1 = number(validate_sod.analyse(snaps[-1])["L1"])
    if l1 is None:
        raise ct.ConsphError("L1 is not finite")
    return l1


# -- fits and the Pareto front ---------------------------------------------

def fit_power_law(x, y) -> tuple[float, float]:
    """Least-squares fit of log y = p log x + log A: (p, A); NaNs when
    fewer than two positive finite points."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    keep = np.isfinite(x) & np.isfinite(y) & (x > 0) & (y > 0)
    if keep.sum() < 2:
        return float("nan"), float("nan")
    p, log_a = np.polyfit(np.log(x[keep]), np.log(y[keep]), 1)
    return float(p), float(np.exp(log_a))


def fit_exponent(x, y) -> float:
    """The exponent p of y ~ A x^p (log-log least squares)."""
    return fit_power_law(x, y)[0]


def pareto_front(times, errors) -> list[int]:
    """Indices of the points that no other point beats: point i is dropped
    when some j has t_j <= t_i and e_j <= e_i with one of them strict.
    Points with a missing (None/NaN) time or error are ignored. Sorted by
    time (then error)."""
    t = np.array([np.nan if v is None else v for v in times], float)
    e = np.array([np.nan if v is None else v for v in errors], float)
    if t.shape != e.shape:
        raise ValueError("times and errors differ in length")
    valid = [i for i in range(len(t)) if np.isfinite(t[i]) and np.isfinite(e[i])]
    front = []
    for i in valid:
        beaten = any(t[j] <= t[i] and e[j] <= e[i] and (t[j] < t[i] or e[j] < e[i])
                     for j in valid)
        if not beaten:
            front.append(i)
    return sorted(front, key=lambda i: (t[i], e[i]))


# -- the study -------------------------------------------------------------

def accuracy_rows(cases: list[dict], n_particles: int) -> list[dict]:
    """The rows of accuracy_cost.csv from the measured cases."""
    rows = []
    for case in cases:
        by_function = {r.get("function"): r for r in case["interpolation"]}
        for function in FUNCTIONS:
            raw = by_function.get(function, {})
            rows.append({"kernel": case["kernel"], "correction": case["correction"],
                         "n": as_n(case["n"]), "n_particles": int(n_particles),
                         "distribution": "glass", "function": function,
                         "err_f": number(raw.get("err_f")),
                         "err_grad": number(raw.get("err_grad")),
                         "sigma_m0": number(raw.get("sigma_m0")),
                         "sod_l1": case["sod_l1"],
                         "seconds_per_step": case["seconds_per_step"],
                         "pair_interactions": case["pair_interactions"]})
    return rows


def resolution_n(n_particles: int, n_min_particles: int, n_ref=RESOLUTION_N) -> float:
    """Zhu scaling n = n_ref (N / N_min)^(1/2), rounded to 2 decimals."""
    return as_n(round(n_ref * (n_particles / n_min_particles) ** 0.5, 2))


def resolution_sweep(out: Path, particles, threads=THREADS, binary=None,
                     n_ref=RESOLUTION_N, keep_snapshots=False, log=print,
                     notes=None) -> list[dict]:
    """``uniform_box`` with correction none at Zhu scaling for each N."""
    rows = []
    n_min = min(particles)
    for n_particles in sorted(particles):
        n = resolution_n(n_particles, n_min, n_ref)
        run_dir = Path(out) / "runs" / f"resolution_N{n_particles}"
        try:
            sps, pairs, neighbours = step_cost(run_dir, RESOLUTION_KERNEL, "none", n,
                                               n_particles, threads, binary,
                                               keep_snapshots)
        except (ct.ConsphError, ValueError, OSError) as err:
            note = f"resolution N={n_particles} n={n}: {short_error(err)}"
            log("  FAILED " + note)
            if notes is not None:
                notes.append(note)
            continue
        rows.append({"n_particles": int(n_particles), "n": n,
                     "seconds_per_step": sps, "pair_interactions": pairs,
                     "neighbours_mean": neighbours})
        log(f"resolution N={n_particles:<7} n={n:<7} {sps * 1e3:9.2f} ms/step "
            f"{pairs:.4g} pairs/step, {neighbours:.1f} neighbours")
    return rows


def resolution_exponents(rows: list[dict]) -> dict:
    """Log-log exponents against N of seconds_per_step, pair_interactions,
    neighbours_mean and pair_interactions / (N neighbours_mean)."""
    x = [r["n_particles"] for r in rows]
    return {
        "seconds_per_step": fit_exponent(x, [r["seconds_per_step"] for r in rows]),
        "pair_interactions": fit_exponent(x, [r["pair_interactions"] for r in rows]),
        "neighbours_mean": fit_exponent(x, [r["neighbours_mean"] for r in rows]),
        "pairs_per_neighbour": fit_exponent(
            x, [r["pair_interactions"] / (r["n_particles"] * r["neighbours_mean"])
                for r in rows])}


def _case_notes(case: dict) -> list[str]:
    """Notes on one case's interpolation: fallbacks and Shepard iterations."""
    notes = []
    name = f"{case['kernel']} {case['correction']} n={case['n']}"
    rows = case["interpolation"]
    if rows:
        fallbacks = number(rows[0].get("correction_fallbacks"))
        if fallbacks:
            notes.append(f"{name}: {int(fallbacks)} correction fallbacks (to the "
                         "plain kernel gradient) on the glass")
        iterations = number(rows[0].get("shepard_iterations"))
        if iterations is not None and iterations >= SHEPARD_ITERATION_CAP:
            notes.append(f"{name}: consistent Shepard used {int(iterations)} power "
                         f"steps (the default cap is {SHEPARD_ITERATION_CAP}): "
                         "possibly not converged to sph.shepard_tolerance")
    return notes


def run_case(out: Path, glass: Path, kernel: str, correction: str, n, glass_particles: int,
             sod_particles, box_particles: int, threads=THREADS, binary=None,
             sod_timeout: float | None = 3600, keep_snapshots=False) -> dict:
    """Measure one kernel x correction x n: interpolation, Sod, step cost.
    Failures become None figures and entries of the case's ``notes``."""
    case = {"kernel": kernel, "correction": correction, "n": as_n(n),
            "interpolation": [], "sod_l1": None, "seconds_per_step": None,
            "pair_interactions": None, "box_neighbours": None, "notes": []}
    name = f"{kernel} {correction} n={as_n(n)}"
    work = Path(out) / "runs"
    work.mkdir(parents=True, exist_ok=True)
    failures = []  # (what failed, its error) for the notes
    try:
        case["interpolation"] = interpolate(glass, glass_particles, kernel, correction,
                                            n, work, threads, binary)
    except (ct.ConsphError, OSError) as err:
        failures.append(("interpolate", err))
    if sod_particles:
        try:
            case["sod_l1"] = sod_l1(work / f"sod_{tag(kernel, correction, n)}", kernel,
                                    correction, n, sod_particles, threads, binary,
                                    sod_timeout)
        except (ct.ConsphError, OSError, ValueError, KeyError) as err:
            failures.append(("Sod run (sod_l1 left empty)", err))
    try:
        (case["seconds_per_step"], case["pair_interactions"],
         case["box_neighbours"]) = step_cost(
            work / f"box_{tag(kernel, correction, n)}", kernel, correction, n,
            box_particles, threads, binary, keep_snapshots)
    except (ct.ConsphError, OSError, ValueError, KeyError) as err:
        failures.append(("uniform_box run", err))
    # The same rejection by every run (e.g. n below the kernel's minimum) is
    # one note; the scene's file:line prefix differs between the scenes.
    messages = {short_error(err, strip_scene=True) for _, err in failures}
    expected = 3 if sod_particles else 2
    if len(failures) == expected and len(messages) == 1:
        case["notes"].append(f"{name}: every run failed: {messages.pop()}")
    else:
        case["notes"] += [f"{name}: {what} failed: {short_error(err)}"
                          for what, err in failures]
    case["notes"] += _case_notes(case)
    return case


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
        cells = []
        for n in ns:
            base = lookup.get((kernel, "none", n))
            cells.append(f"{base['seconds_per_step'] * 1e3:.2f} ms" if base and
                         base["seconds_per_step"] else "-")
        lines.append(f"{'(none: s/step)':<20}" + "".join(f"{c:>{width}}" for c in cells))
        cells = []
        for n in ns:
            base = lookup.get((kernel, "none", n))
            cells.append(f"{base['pair_interactions']:.4g}" if base and
                         base["pair_interactions"] else "-")
        lines.append(f"{'(none: pairs/step)':<20}" + "".join(f"{c:>{width}}" for c in cells))
        cells = []
        for n in ns:
            base = lookup.get((kernel, "none", n))
            cells.append(f"{base['box_neighbours']:.1f}" if base and
                         base.get("box_neighbours") else "-")
        lines.append(f"{'(none: neighbours)':<20}" + "".join(f"{c:>{width}}" for c in cells))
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


# -- plots -----------------------------------------------------------------

MARKERS = "osD^vP*Xph"


def _savefig(fig, path: Path) -> None:
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    fig.savefig(tmp, dpi=120, format="png")
    os.replace(tmp, path)


def plot_accuracy_cost(cases: list[dict], path: Path, config: dict) -> None:
    """Error against seconds per step, one panel per error measure, with
    the Pareto front (see the module doc)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker
    from matplotlib.lines import Line2D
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
    _savefig(fig, path)
    plt.close(fig)


def plot_resolution(rows: list[dict], path: Path) -> None:
    """Seconds per step against N (log-log) with the power-law fit."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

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
    _savefig(fig, path)
    plt.close(fig)


# -- command line ----------------------------------------------------------

def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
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


if __name__ == "__main__":
    sys.exit(main())
