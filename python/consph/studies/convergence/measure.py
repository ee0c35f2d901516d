"""One case of the convergence study: run the scene, read its cost from
diagnostics.csv and its errors from its snapshots (:mod:`.errors`).

Cost: ``seconds`` is the wall-clock time of the whole ``consph run`` (set-up,
steps and output), ``updates`` the particle updates of the steps after the
initial state (the sum of ``n_active``), ``pair_interactions`` the sum over
every row, the initial state's included. ``sigma_m0`` is the time mean of
the diagnostics' σ(M0) (``m0_std``) over the rows.
"""

from __future__ import annotations

import shutil
import tomllib
from pathlib import Path

import numpy as np

from ... import tools as ct
from .cases import KERNEL, Problem, Series
from .errors import final_errors

#: Columns of convergence.csv, in order (the issue's, then the measured H).
COLUMNS = ("problem", "series", "kernel", "correction", "n_particles", "n", "err_l1",
           "err_secondary", "damping_rate", "sigma_m0", "seconds", "updates",
           "pair_interactions", "h_mean", "steps")


def scene_end(problem: Problem) -> float:
    """``time.end`` of the case: an override of the problem, else the scene's."""
    sets = dict(problem.sets)
    if "time.end" in sets:
        return float(sets["time.end"])
    with open(problem.scene, "rb") as fh:
        return float(tomllib.load(fh)["time"]["end"])


def run_dir_of(out: Path, problem: Problem, series: Series, n_particles: int) -> Path:
    return Path(out) / "runs" / problem.name / f"{series.name}_N{n_particles}"


def run_case(out: Path, problem: Problem, series: Series, n_particles: int,
             threads: int | None = None, binary=None, timeout: float = ct.SCRIPT_TIMEOUT,
             keep_snapshots: bool = False) -> dict:
    """Run one case into ``OUT/runs/PROBLEM/SERIES_N{N}`` and return its row of
    convergence.csv. Raises ct.ConsphError when the run fails or ends
    before the scene's end."""
    n = series.n(n_particles, problem.particles[0])
    run_dir = run_dir_of(out, problem, series, n_particles)
    shutil.rmtree(run_dir, ignore_errors=True)
    sets = problem.overrides(n_particles, n, series.correction)
    argv = ct.command("run", problem.scene, run_dir, sets, threads=threads, binary=binary,
                      extra=["--quiet"])
    seconds = ct.invoke(argv, timeout)
    rows = ct.read_diagnostics(run_dir)
    snaps = ct.snapshot_paths(run_dir)
    t_end = scene_end(problem)
    if not snaps or abs(ct.snapshot_time(snaps[-1]) - t_end) > 1e-9 * max(t_end, 1.0):
        got = f"{ct.snapshot_time(snaps[-1]):g}" if snaps else "none"
        raise ct.ConsphError(f"{run_dir}: no snapshot at t = {t_end:g} (last: {got})")
    errors = final_errors(problem.name, run_dir, snaps[-1])
    if not keep_snapshots:
        for path in snaps:
            path.unlink()
    return {"problem": problem.name, "series": series.name, "kernel": KERNEL,
            "correction": series.correction, "n_particles": int(n_particles), "n": n,
            "err_l1": errors["err_l1"], "err_secondary": errors["err_secondary"],
            "damping_rate": errors.get("damping_rate"),
            "sigma_m0": float(np.mean([r["m0_std"] for r in rows])),
            "seconds": seconds, "updates": int(ct.particle_updates(rows)),
            "pair_interactions": int(sum(r["pair_interactions"] for r in rows)),
            "h_mean": errors["h"], "steps": int(rows[-1]["step"])}
