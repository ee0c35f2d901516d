"""Driving the consph binary from Python.

Used by the entry points under scripts/ and by the pytest files in python/tests:

- :func:`find_binary` -- locate ``target/release/consph`` (or ``$CONSPH_BINARY``)
  and fail with a clear message when it is missing;
- :func:`run` / :func:`ic` -- run ``consph run`` / ``consph ic`` with ``--set``
  overrides and a finite timeout, return the wall-clock seconds, raise
  :class:`ConsphError` (with the command, exit code, stderr and stdout as
  attributes) on a non-zero exit or a timeout;
- :func:`call` -- ``subprocess.run`` with captured output and a required
  timeout that kills the whole process group (mpirun and its ranks);
- :func:`fit_slope` -- slope of log(y) against log(x) over a range of x;
- :func:`conservation`, :func:`differing_fields`, :func:`hdf5_differences`
  -- comparing runs and snapshots;
- re-exported for the drivers: the diagnostics readers of :mod:`consph.diag`
  (:func:`read_diagnostics`, :func:`step_row`, :func:`synchronised_rows`,
  :func:`particle_updates`, :func:`energy_error` ...) and the run-directory
  readers of :mod:`consph.snapshot` (:func:`snapshot_paths`,
  :func:`snapshot_at`, :func:`read_by_id` ...).

``REPO`` is the checkout this package lives in (python/consph/ -> ../..): the
editable install (``pip install -e python``, done by scripts/setup) keeps it.
"""

from __future__ import annotations

import json
import os
import shlex
import subprocess
import time
from pathlib import Path

import numpy as np

from .diag import (columns, energy_error, particle_updates, read_diagnostics,  # noqa: F401
                   step_row, synchronised_rows)
from .snapshot import read_by_id, snapshot_at, snapshot_paths, snapshot_time  # noqa: F401

REPO = Path(__file__).resolve().parents[2]
DEFAULT_BINARY = REPO / "target" / "release" / "consph"
POU_SCENE = REPO / "problems" / "partition_of_unity.toml"
# The timeout of a full-size run started by a validation script or benchmark
# (tests give their own, much shorter ones): a day, so a hang still ends.
SCRIPT_TIMEOUT = 86400.0


class ConsphError(RuntimeError):
    """A consph invocation exited non-zero or timed out.

    The message has the command, stderr and the tail of stdout; the same are
    attributes, so that tests can check the process's own output rather than
    the message (which holds the argv): *argv* (list), *returncode* (int, or
    None after a timeout), *stderr* and *stdout* (str), *timed_out* (bool).
    """

    def __init__(self, message: str, argv=(), returncode=None, stderr: str = "",
                 stdout: str = "", timed_out: bool = False):
        super().__init__(message)
        self.argv = list(argv)
        self.returncode = returncode
        self.stderr = stderr
        self.stdout = stdout
        self.timed_out = timed_out


def find_binary(binary: str | os.PathLike | None = None) -> Path:
    """Return the consph binary: *binary*, else ``$CONSPH_BINARY``, else the
    release build. Raises FileNotFoundError saying how to build it."""
    path = Path(binary or os.environ.get("CONSPH_BINARY") or DEFAULT_BINARY)
    if not (path.is_file() and os.access(path, os.X_OK)):
        raise FileNotFoundError(
            f"consph binary not found at {path}: build it with "
            "`cargo build --release` (or scripts/setup), or set CONSPH_BINARY")
    return path


def toml_value(value) -> str:
    """Format a Python value as a TOML value for ``--set key=value``."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float, np.integer, np.floating)):
        return repr(value.item() if hasattr(value, "item") else value)
    if isinstance(value, os.PathLike):
        value = os.fspath(value)
    if isinstance(value, str):
        return json.dumps(value)  # a TOML basic string for plain text
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot format {value!r} as a TOML value")


def set_args(overrides: dict | None) -> list[str]:
    """``{"sph.neighbours.n": 128}`` -> ``["--set", "sph.neighbours.n=128"]``."""
    args: list[str] = []
    for key, value in (overrides or {}).items():
        args += ["--set", f"{key}={toml_value(value)}"]
    return args


def call(argv: list[str], timeout: float, env=None, cwd=None) -> subprocess.CompletedProcess:
    """Run *argv* with its output captured (text), like ``subprocess.run(argv,
    capture_output=True, text=True, timeout=timeout)``, but in a session of its
    own, so that on a timeout the whole process group is killed -- mpirun *and*
    its ranks, which a plain ``subprocess.run`` leaves running -- before
    :class:`subprocess.TimeoutExpired` (with the output so far) is raised.
    *timeout* (seconds) is required and must be finite."""
    if timeout is None or not np.isfinite(timeout) or timeout <= 0:
        raise ValueError(f"call() needs a finite positive timeout, got {timeout!r}")
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env, cwd=cwd, start_new_session=True)
    try:
        stdout, stderr = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        kill_group(proc)
        stdout, stderr = proc.communicate(timeout=60)
        raise subprocess.TimeoutExpired(argv, timeout, output=stdout, stderr=stderr) from None
    except BaseException:  # e.g. KeyboardInterrupt: leave no ranks behind
        kill_group(proc)
        proc.wait(timeout=60)
        raise
    return subprocess.CompletedProcess(argv, proc.returncode, stdout, stderr)


def kill_group(proc: subprocess.Popen) -> None:
    """SIGKILL the process group of *proc* (started with start_new_session)."""
    import signal
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass


def invoke(argv: list[str], timeout: float) -> float:
    """Run *argv* (through :func:`call`); return its wall-clock seconds.
    Raises :class:`ConsphError` on a non-zero exit or after *timeout* seconds."""
    start = time.perf_counter()
    try:
        proc = call(argv, timeout)
    except subprocess.TimeoutExpired as err:
        stderr, stdout = err.stderr or "", err.output or ""
        raise ConsphError(
            f"command timed out after {timeout:g} s: {shlex.join(argv)}\n"
            f"--- stderr ---\n{stderr.strip()}\n"
            f"--- stdout (tail) ---\n{stdout.strip()[-2000:]}",
            argv=argv, stderr=stderr, stdout=stdout, timed_out=True) from None
    seconds = time.perf_counter() - start
    if proc.returncode != 0:
        raise ConsphError(
            f"command failed (exit {proc.returncode}): {shlex.join(argv)}\n"
            f"--- stderr ---\n{proc.stderr.strip()}\n"
            f"--- stdout (tail) ---\n{proc.stdout.strip()[-2000:]}",
            argv=argv, returncode=proc.returncode, stderr=proc.stderr, stdout=proc.stdout)
    return seconds


def command(sub: str, scene, out, overrides=None, threads=None, mpirun=None,
            binary=None, extra=()) -> list[str]:
    """Build the argv of ``[mpirun ...] consph SUB SCENE --out OUT --set ...``."""
    argv = shlex.split(mpirun) if mpirun else []
    argv += [str(find_binary(binary)), sub, str(scene), "--out", str(out)]
    argv += set_args(overrides)
    if threads:
        argv += ["--threads", str(threads)]
    return argv + list(extra)


def run(scene, out, overrides=None, threads=None, mpirun=None, binary=None,
        timeout: float = 3600) -> float:
    """Run ``consph run`` into directory *out*; return wall-clock seconds.
    *timeout* (seconds, finite) kills the run and its ranks and raises
    :class:`ConsphError` with ``timed_out`` set."""
    return invoke(command("run", scene, out, overrides, threads, mpirun, binary),
                   timeout)


def ic(scene, out_file, overrides=None, binary=None,
       timeout: float = 600) -> float:
    """Run ``consph ic`` writing initial conditions to *out_file*; return seconds."""
    return invoke(command("ic", scene, out_file, overrides, binary=binary), timeout)








def fit_slope(x, y, x_min=None, x_max=None) -> float:
    """Least-squares slope of log(y) against log(x) for x_min <= x <= x_max."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    keep = np.ones_like(x, dtype=bool)
    if x_min is not None:
        keep &= x >= x_min
    if x_max is not None:
        keep &= x <= x_max
    if keep.sum() < 2:
        raise ValueError(f"need >= 2 points in [{x_min}, {x_max}], got {keep.sum()}")
    slope, _ = np.polyfit(np.log(x[keep]), np.log(y[keep]), 1)
    return float(slope)








def conservation(out) -> tuple[float, float]:
    """Momentum and energy drift of the run in *out*, from its diagnostics:
    max |p(end) - p(0)| over components relative to the scale sum m |v| of
    the last snapshot, and |e_tot(end) - e_tot(0)| / |e_tot(0)|."""
    import h5py
    out = Path(out)
    rows = read_diagnostics(out)
    e0, e1 = rows[0]["e_tot"], rows[-1]["e_tot"]
    dp = max(abs(rows[-1][k] - rows[0][k]) for k in ("px", "py", "pz"))
    last = sorted(out.glob("snapshot_0*.hdf5"))[-1]
    with h5py.File(last) as f:
        g = f["PartType0"]
        scale = float(np.sum(g["Masses"][...] * np.linalg.norm(g["Velocities"][...], axis=1)))
    return dp / scale, abs(e1 - e0) / abs(e0)


def differing_fields(snapshot_a, snapshot_b, fields) -> list[str]:
    """The datasets of /PartType0 that differ (bit for bit) between two
    snapshots: "row order" when the ParticleIDs rows differ, else each of
    *fields* that is not identical."""
    import h5py
    with h5py.File(snapshot_a) as a, h5py.File(snapshot_b) as b:
        ga, gb = a["PartType0"], b["PartType0"]
        if not np.array_equal(ga["ParticleIDs"][...], gb["ParticleIDs"][...]):
            return ["row order"]
        return [k for k in fields if not np.array_equal(ga[k][...], gb[k][...])]



def hdf5_differences(path_a, path_b) -> list[str]:
    """Every dataset and attribute (of the root, groups and datasets) that
    is not identical, bit for bit, between two HDF5 files, or present in
    one only; empty when the files hold the same data."""
    import h5py

    def contents(f) -> dict:
        found = {("attr", "/", k): v for k, v in f.attrs.items()}

        def visit(name, obj):
            for k, v in obj.attrs.items():
                found[("attr", name, k)] = v
            if isinstance(obj, h5py.Dataset):
                found[("data", name, "")] = obj[()]
        f.visititems(visit)
        return found

    with h5py.File(path_a, "r") as a, h5py.File(path_b, "r") as b:
        ca, cb = contents(a), contents(b)
    out = []
    for key in sorted(set(ca) | set(cb)):
        what = f"{key[0]} {key[1]}" + (f" {key[2]}" if key[2] else "")
        if key not in ca or key not in cb:
            out.append(f"{what}: only in {'b' if key not in ca else 'a'}")
        elif not _same_bits(ca[key], cb[key]):
            out.append(f"{what}: differs")
    return out


def _same_bits(x, y) -> bool:
    """Same type, shape and bytes (NaNs compare by their bits)."""
    x, y = np.asarray(x), np.asarray(y)
    return x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes()


# -- Helpers for the gravity studies (consph.validation.gravity_accuracy,
# consph.validation.gravity) and their tests.

def mpirun_prefix(ranks: int) -> str | None:
    """``"<mpirun> -n RANKS"`` for :func:`run`'s *mpirun* argument, or None
    for one rank. Raises FileNotFoundError when mpirun is not on PATH."""
    import shutil
    if ranks <= 1:
        return None
    mpirun = shutil.which("mpirun")
    if not mpirun:
        raise FileNotFoundError("mpirun not found on PATH (scripts/setup installs mpich)")
    return f"{mpirun} -n {ranks}"
