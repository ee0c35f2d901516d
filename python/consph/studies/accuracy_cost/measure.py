"""The measurements of the accuracy-cost study (see :mod:`consph.studies.accuracy_cost`):
its constants, the glass, ``consph interpolate``, the Sod L1 error, the cost of
a step, the resolution sweep, the fits and the Pareto front, and one case.
"""

from __future__ import annotations

import csv
import math
import os
import re
import shutil
import tomllib
from pathlib import Path

import numpy as np

from ... import tools as ct
from ...validation import sod as validate_sod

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
#: The product cap of consistent Shepard (`sph.shepard_iterations` default).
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
    seconds = ct.invoke(argv, timeout or ct.SCRIPT_TIMEOUT)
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
        ct.invoke(ct.command("interpolate", POU_SCENE, tmp, sets, threads=threads,
                             binary=binary), timeout or ct.SCRIPT_TIMEOUT)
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


def fresh_run(scene: Path, run_dir: Path, kernel: str, correction: str, n, n_particles: int,
              threads=THREADS, binary=None, timeout: float | None = 3600) -> Path:
    """``consph run`` of *scene* for one case into an emptied *run_dir*
    (``--quiet``); returns *run_dir*. Raises ct.ConsphError when the run fails."""
    run_dir = Path(run_dir)
    shutil.rmtree(run_dir, ignore_errors=True)
    sets = {"initial_conditions.n_particles": int(n_particles),
            "sph.neighbours.n": as_n(n), "sph.kernel": kernel,
            "sph.correction": correction}
    ct.invoke(ct.command("run", scene, run_dir, sets, threads=threads, binary=binary,
                         extra=["--quiet"]), timeout or ct.SCRIPT_TIMEOUT)
    return run_dir


def step_cost(run_dir: Path, kernel: str, correction: str, n, n_particles: int,
              threads=THREADS, binary=None, keep_snapshots: bool = False,
              timeout: float | None = 3600) -> tuple[float, float, float]:
    """Run ``uniform_box`` for one case into *run_dir*; return
    :func:`cost_from_rows` of its diagnostics and the mean neighbours_mean
    of the same rows (the actual neighbour count, below n on the random box)."""
    run_dir = fresh_run(BOX_SCENE, run_dir, kernel, correction, n, n_particles, threads,
                        binary, timeout)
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
    run_dir = fresh_run(SOD_SCENE, run_dir, kernel, correction, n, n_particles, threads,
                        binary, timeout)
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
            notes.append(f"{name}: consistent Shepard used {int(iterations)} "
                         f"products (the default cap is {SHEPARD_ITERATION_CAP}): "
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
