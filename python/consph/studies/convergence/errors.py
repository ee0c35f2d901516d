"""The error measures of the convergence study, from snapshots, against the
exact solutions (written from the problems' definitions, not from consph):

- Gresho-Chan vortex (Gresho & Chan 1990; Springel 2010, sec. 8.4): the
  stationary v_phi(r) = 5r (r < 0.2), 2 - 5r (0.2 <= r < 0.4), 0 beyond.
  ``err_l1`` is the mass-weighted per-particle L1 of v_phi; ``err_secondary``
  the mass-weighted L1 of the radially binned profile (bins of 0.01 out to
  r = 0.5), where particle noise averages out and the systematic error
  (smoothing, viscosity) stays.
- Linear sound wave along x: delta rho / rho = A sin(k (x - c t)) and
  v_x = c A sin(k (x - c t)). ``err_l1`` is the L1 of the density
  perturbation against it, ``err_secondary`` that of v_x, both relative to
  the amplitude (A and c A). The background is the run's mean density, so a
  uniform density bias of the kernel (Dehnen & Aly 2012, sec. 2.3) is not
  counted as wave error. ``damping_rate`` fits |a_R(t)| = a_0 exp(-Gamma t)
  to the right-moving mode's amplitude a_R = (rho_k + v_k / c) / 2 (the
  Riemann invariant, so that a small left-moving part of the start does not
  beat in it) over the run's snapshots.
- Sod: the L1 of the density against the exact Riemann solution
  (:mod:`consph.validation.sod`) and ``err_secondary`` the L1 of v_x over
  the same range.
"""

from __future__ import annotations

import math

import numpy as np

from ...exact import riemann
from ...snapshot import load, snapshot_paths
from ...validation import sod as validate_sod

#: Bin width and outer radius of the binned Gresho profile.
GRESHO_BIN = 0.01
GRESHO_R_MAX = 0.5


def gresho_velocity(r) -> np.ndarray:
    """The Gresho-Chan v_phi(r) (Gresho & Chan 1990)."""
    r = np.asarray(r, float)
    return np.where(r < 0.2, 5.0 * r, np.where(r < 0.4, 2.0 - 5.0 * r, 0.0))


def _box(snap) -> np.ndarray:
    """/Header BoxSize as three edges (a scalar is a cube)."""
    return np.broadcast_to(np.atleast_1d(np.asarray(snap.header["BoxSize"], float)), 3)


def gresho_errors(path) -> dict:
    """``err_l1`` and ``err_secondary`` of one Gresho snapshot (module doc),
    plus its time and mean support radius ``h``."""
    snap = load(path)
    box = _box(snap)
    x = snap.code("Coordinates")
    v = snap.code("Velocities")
    m = snap.code("Masses")
    # Offsets from the box centre, the vortex's axis.
    dx = np.mod(x[:, 0], box[0]) - 0.5 * box[0]
    dy = np.mod(x[:, 1], box[1]) - 0.5 * box[1]
    r = np.hypot(dx, dy)
    safe = np.where(r > 0, r, 1.0)
    v_phi = np.where(r > 0, (dx * v[:, 1] - dy * v[:, 0]) / safe, 0.0)
    exact = gresho_velocity(r)
    err_l1 = float(np.sum(m * np.abs(v_phi - exact)) / np.sum(m))
    edges = np.arange(0.0, GRESHO_R_MAX + 0.5 * GRESHO_BIN, GRESHO_BIN)
    which = np.digitize(r, edges) - 1
    inside = (which >= 0) & (which < len(edges) - 1)
    nb = len(edges) - 1
    mass = np.bincount(which[inside], m[inside], nb)
    sim = np.bincount(which[inside], (m * v_phi)[inside], nb)
    ref = np.bincount(which[inside], (m * exact)[inside], nb)
    full = mass > 0
    err_binned = float(np.sum(np.abs(sim[full] - ref[full])) / np.sum(mass[full]))
    return {"time": float(snap.header["Time"]), "err_l1": err_l1,
            "err_secondary": err_binned, "h": float(np.mean(snap.code("SmoothingLength")))}


def _wave_parameters(snap) -> tuple[float, float, float, float]:
    """(A, k, c, x-length) of a sound-wave snapshot from its /Parameters."""
    box = _box(snap)
    amplitude = float(snap.parameter("initial_conditions.amplitude", 1e-4))
    wavelength = float(snap.parameter("initial_conditions.wavelength", box[0]) or box[0])
    gamma = float(snap.parameter("eos.gamma", 5.0 / 3.0))
    rho0 = float(snap.parameter("initial_conditions.density", 1.0))
    p0 = float(snap.parameter("initial_conditions.pressure", 0.6))
    return amplitude, 2.0 * math.pi / wavelength, math.sqrt(gamma * p0 / rho0), box[0]


def wave_mode(path) -> dict:
    """One sound-wave snapshot: its time, the L1 errors (module doc), and
    the complex Fourier amplitudes rho_k, v_k of delta rho / rho and v_x at
    the wave number k (a_k = (2/N) sum f_a exp(-i k x_a))."""
    snap = load(path)
    amplitude, k, c, length = _wave_parameters(snap)
    t = float(snap.header["Time"])
    x = np.mod(snap.code("Coordinates")[:, 0], length)
    rho = snap.code("Density")
    vx = snap.code("Velocities")[:, 0]
    delta = rho / np.mean(rho) - 1.0
    phase = np.sin(k * (x - c * t))
    basis = np.exp(-1j * k * x)
    return {"time": t, "c": c, "amplitude": amplitude,
            "err_l1": float(np.mean(np.abs(delta - amplitude * phase)) / amplitude),
            "err_secondary": float(np.mean(np.abs(vx - c * amplitude * phase)) / (c * amplitude)),
            "rho_k": complex(2.0 * np.mean(delta * basis)),
            "v_k": complex(2.0 * np.mean(vx * basis)),
            "h": float(np.mean(snap.code("SmoothingLength")))}


def damping_rate(modes: list[dict]) -> float:
    """Gamma of |a_R(t)| = a_0 exp(-Gamma t) (least squares in log |a_R|)
    over the snapshots' modes; NaN with fewer than three."""
    if len(modes) < 3:
        return float("nan")
    t = np.array([m["time"] for m in modes])
    a = np.array([abs(0.5 * (m["rho_k"] + m["v_k"] / m["c"])) for m in modes])
    if np.any(a <= 0):
        return float("nan")
    slope, _ = np.polyfit(t, np.log(a), 1)
    return float(-slope)


def sound_wave_errors(run_dir) -> dict:
    """The final snapshot's L1 errors, the damping rate over every snapshot
    and the final mean H of a sound-wave run."""
    modes = [wave_mode(p) for p in snapshot_paths(run_dir)]
    if not modes:
        raise ValueError(f"{run_dir}: no snapshots")
    last = modes[-1]
    return {"time": last["time"], "err_l1": last["err_l1"],
            "err_secondary": last["err_secondary"], "damping_rate": damping_rate(modes),
            "h": last["h"]}


def sod_errors(path) -> dict:
    """The density L1 of :func:`consph.validation.sod.analyse` and the L1 of
    v_x over the same range against the exact Riemann solution."""
    snap = validate_sod.load(path)
    result = validate_sod.analyse_snapshot(snap)
    left, right, x0, (lo, hi), _ = validate_sod.tube(snap)
    x = np.mod(snap["Coordinates"][:, 0], snap["box"][0]) if snap["box"] is not None \
        else snap["Coordinates"][:, 0]
    keep = (x >= lo) & (x <= hi)
    _, u_exact, _ = riemann.sample(x[keep], snap["time"], x0, left, right, snap["gamma"])
    vx = snap["Velocities"][keep, 0]
    h = float(np.mean(load(path).code("SmoothingLength")))
    return {"time": float(snap["time"]), "err_l1": float(result["L1"]),
            "err_secondary": float(np.mean(np.abs(vx - u_exact))), "h": h}


def final_errors(problem: str, run_dir, final) -> dict:
    """The errors of *problem* for the run in *run_dir* whose final
    snapshot is *final*."""
    if problem == "gresho":
        return gresho_errors(final)
    if problem == "sound_wave":
        return sound_wave_errors(run_dir)
    if problem == "sod":
        return sod_errors(final)
    raise ValueError(f"unknown problem {problem!r}")
