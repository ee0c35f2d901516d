"""Compare a 3D Sedov-Taylor blast snapshot with the similarity solution.

The blast sits at the centre of the periodic box (0.5, 0.5, 0.5 for the unit
box) in a uniform medium; E, rho0 and gamma come from the snapshot's
`/Parameters` (`initial_conditions.blast_energy`, `initial_conditions.density`,
`eos.gamma`; defaults 1, 1 and 5/3). The exact solution is consph.exact.sedov
(Sedov 1959; Kamm & Timmes 2007). Printed (and returned by `analyse`):

- the radially binned density profile (median density per spherical shell
  out to half the box; shells of H/4 for the median kernel support H,
  clipped to [r_max/400, r_max/50]; shells with < 3 particles are dropped);
- the peak of the binned density and its radius; the measured shock radius
  is where the binned profile, walking outwards from the peak, falls halfway
  from the peak value to rho0 (linear interpolation between shell centres);
- the exact shock radius R = xi (E t^2/rho0)^(1/5) and (R_measured - R)/R;
- the peak compression max(binned rho)/rho0 and max(particle rho)/rho0
  (the strong-shock limit is (gamma+1)/(gamma-1) = 4 for gamma = 5/3);
- the cold fraction: of the particles inside 0.8 R (where the exact solution
  has shocked all gas), those whose pressure is still below 100 times the
  ambient one -- gas that never felt the shock, as when individual time steps
  run without a limiter (Saitoh & Makino 2009);
- a warning when `initial_conditions.ambient_pressure` exceeds 1% of the
  post-shock pressure (the similarity solution assumes a cold medium).

`deposited_energy` checks the blast energy of the first snapshot, and
`shock_speed` the shock's speed between two snapshots.

    scripts/validation/validate_sedov.py SNAPSHOT [--plot OUT.png] [--json]
"""

from __future__ import annotations


import numpy as np

from ..exact import sedov as sx
from ..plotting import pyplot, save_figure
from .sod import binned_median, cli, crossing, read_snapshot

DEFAULTS = {"eos.gamma": 5.0 / 3.0,
            "initial_conditions.blast_energy": 1.0,
            "initial_conditions.density": 1.0,
            "initial_conditions.ambient_pressure": 0.0}


def load(path) -> dict:
    """The snapshot with the Sedov parameters, radii and radial velocities
    about the box centre (minimum image)."""
    snap = read_snapshot(path, DEFAULTS)
    box = snap["box"] if snap["box"] is not None else np.ones(3)
    d = snap["Coordinates"] - 0.5 * box
    d -= box * np.round(d / box)
    r = np.sqrt(np.einsum("ij,ij->i", d, d))
    safe = np.where(r > 0.0, r, 1.0)
    snap["r"] = r
    snap["v_r"] = np.einsum("ij,ij->i", snap["Velocities"], d) / safe
    snap["r_max"] = 0.5 * float(np.min(box))
    return snap


def analyse(path) -> dict:
    """Compare the snapshot at *path* with the exact solution (see module doc)."""
    return analyse_snapshot(load(path))


def analyse_snapshot(snap: dict) -> dict:
    """`analyse` for a snapshot already read by `load`."""
    t = snap["time"]
    if t <= 0.0:
        raise ValueError(f"snapshot time is {t}: the Sedov comparison needs t > 0")
    gamma = snap["params"]["eos.gamma"]
    energy = snap["params"]["initial_conditions.blast_energy"]
    rho0 = snap["params"]["initial_conditions.density"]
    r, rho, r_max = snap["r"], snap["Density"], snap["r_max"]
    h_med = float(np.median(snap["SmoothingLength"]))

    width = min(max(0.25 * h_med, r_max / 400.0), r_max / 50.0)
    inside = r <= r_max
    rc, yc, width = binned_median(r[inside], rho[inside], 0.0, r_max, width)
    if len(rc) == 0:
        raise ValueError("no radial bin holds 3 particles")
    i_peak = int(np.argmax(yc))
    peak, r_peak = float(yc[i_peak]), float(rc[i_peak])
    r_measured = crossing(rc, yc, 0.5 * (peak + rho0), r_peak, +1)
    r_exact = sx.shock_radius(energy, t, rho0, gamma)
    # the exact solution assumes a cold medium: compare the ambient pressure
    # with the strong-shock post-shock pressure 2/(gamma+1) rho0 (dR/dt)^2
    p_shock = 2.0 / (gamma + 1.0) * rho0 * (0.4 * r_exact / t) ** 2
    p_ambient = snap["params"]["initial_conditions.ambient_pressure"]
    behind = r < 0.8 * r_exact
    cold = behind & (snap["Pressure"] < 100.0 * p_ambient)
    return {
        "time": t,
        "gamma": gamma,
        "E": energy,
        "rho0": rho0,
        "bin_width": width,
        "R_measured": r_measured,
        "R_exact": r_exact,
        "R_rel_error": (r_measured - r_exact) / r_exact,
        "peak_compression": peak / rho0,
        "peak_particle_compression": float(np.max(rho)) / rho0,
        "peak_radius": r_peak,
        "strong_shock_compression": (gamma + 1.0) / (gamma - 1.0),
        "ambient_to_shock_pressure": p_ambient / p_shock,
        "cold_fraction": float(np.count_nonzero(cold)) / max(int(np.count_nonzero(behind)), 1),
        "profile": {"r": rc.tolist(), "density": yc.tolist()},
    }


def deposited_energy(path) -> dict:
    """The blast energy a snapshot (normally the first, t = 0) holds:
    sum m (u + v^2/2) less the ambient gas's p0 V / (gamma - 1), against
    the scene's `initial_conditions.blast_energy`."""
    import h5py
    snap = read_snapshot(path, DEFAULTS)
    with h5py.File(path, "r") as f:
        m = f["PartType0/Masses"][...]
    gamma = snap["params"]["eos.gamma"]
    box = snap["box"] if snap["box"] is not None else np.ones(3)
    ambient = snap["params"]["initial_conditions.ambient_pressure"] * float(np.prod(box)) \
        / (gamma - 1.0)
    v2 = np.einsum("ij,ij->i", snap["Velocities"], snap["Velocities"])
    total = float(np.sum(m * (snap["InternalEnergy"] + 0.5 * v2)))
    energy = snap["params"]["initial_conditions.blast_energy"]
    return {"deposited": total - ambient, "E": energy,
            "rel_error": (total - ambient - energy) / energy}


def shock_speed(early: dict, late: dict) -> dict:
    """The mean shock speed between two analysed snapshots of one blast:
    (R_late - R_early) / (t_late - t_early) of the measured radii against
    that of R = xi (E t^2 / rho0)^(1/5). The half-maximum radius sits
    outside the shock by about the same smoothing at both times, so the
    difference measures the speed (and E, as speed^5) without it."""
    dt = late["time"] - early["time"]
    measured = (late["R_measured"] - early["R_measured"]) / dt
    exact = (late["R_exact"] - early["R_exact"]) / dt
    return {"measured": measured, "exact": exact, "rel": measured / exact - 1.0}


def plot(snap: dict, result: dict, out) -> None:
    """Density, radial velocity and pressure against r: particles and exact profile."""
    plt = pyplot()

    t, gamma, energy, rho0 = (result[k] for k in ("time", "gamma", "E", "rho0"))
    rs = np.linspace(0.0, snap["r_max"], 2001)
    exact = sx.profile(rs, energy, t, rho0, gamma)
    sel = snap["r"] <= snap["r_max"]
    data = (snap["Density"][sel], snap["v_r"][sel], snap["Pressure"][sel])
    fig, axes = plt.subplots(3, 1, figsize=(7, 9), sharex=True)
    for ax, label, y, ye in zip(axes, ("density", "radial velocity", "pressure"), data, exact):
        ax.scatter(snap["r"][sel], y, s=1, c="C0", alpha=0.3, lw=0, rasterized=True,
                   label="particles")
        ax.plot(rs, ye, "C3-", lw=0.8, label="exact")
        ax.axvline(result["R_exact"], color="0.7", lw=0.5, ls=":")
        ax.set_ylabel(label)
    axes[0].plot(result["profile"]["r"], result["profile"]["density"], "k-", lw=0.6,
                 label="binned median")
    axes[0].legend(loc="upper left", markerscale=8)
    axes[0].set_title(f"Sedov blast, t = {t:.4g}, R = {result['R_measured']:.4g} "
                      f"(exact {result['R_exact']:.4g})")
    axes[-1].set_xlabel("r")
    fig.tight_layout()
    save_figure(fig, out, dpi=150)


def report(result: dict) -> str:
    lines = [
        f"Sedov blast at t = {result['time']:.6g} (gamma = {result['gamma']:.6g}, "
        f"E = {result['E']:.6g}, rho0 = {result['rho0']:.6g}), bins of {result['bin_width']:.4g}",
        f"shock radius: measured {result['R_measured']:.6f}, exact {result['R_exact']:.6f} "
        f"(xi = {sx.xi(result['gamma']):.5f}), relative error {result['R_rel_error']:+.4e}",
        f"peak of binned density at r = {result['peak_radius']:.5f}: compression "
        f"{result['peak_compression']:.4f} (particles: {result['peak_particle_compression']:.4f}; "
        f"strong-shock limit {result['strong_shock_compression']:.4g})",
        f"cold fraction inside 0.8 R: {result['cold_fraction']:.4f} "
        "(gas still below 100x the ambient pressure)",
    ]
    if result["ambient_to_shock_pressure"] > 0.01:
        lines.append(f"WARNING: ambient pressure is {result['ambient_to_shock_pressure']:.3g} "
                     "of the post-shock pressure; the exact solution assumes a cold medium")
    return "\n".join(lines)


def main() -> int:
    return cli(__doc__, load, analyse_snapshot, report, plot,
               lambda r: {k: v for k, v in r.items() if k != "profile"})
