"""Full-size validation of self-gravity: an N-body Plummer sphere, a gas
polytrope in equilibrium, and the Evrard collapse (G = M = 1 code units).

plummer    problems/plummer.toml (a = 1, gravity only, fixed softening), to
           t = 7.5 = 5 dynamical times (t_dyn = sqrt(r_h^3 / G M), r_h =
           1.305). In every snapshot the radii holding 10, 50 and 90 % of the
           mass about the centre of mass (Lagrangian radii); their largest
           relative change from t = 0 must be <= 3 %. Energy drift
           max |E(t) - E0| / |E0| over diagnostics.csv: <= 1e-3.
           PNG: RUN/plummer_lagrangian.png.
polytrope  problems/polytrope.toml (n = 1, gamma = 2, M = R = 1, hydro and
           gravity). Central density: the mass-weighted mean Density of the
           particles within 0.1 R of the centre of mass (see central_density:
           a mean over a few hundred particles, insensitive to the one
           particle nearest the centre, and 0.990 rho_c for the exact
           profile); its largest change relative to t = 0 must be <= 3 %.
           The radial density profile of the last snapshot is printed against
           rho_c sin(pi r)/(pi r), rho_c = pi/4. PNG: RUN/polytrope.png.
evrard     problems/evrard.toml (Evrard 1988: rho ~ 1/r, M = R = 1, u = 0.05,
           gamma = 5/3), to t = 3. Energy conservation max |E(t) - E0| / |E0|
           <= 1 %; the thermal energy peaks at 0.9 <= t <= 1.4. Radial
           profiles (density, radial velocity, pressure in log-spaced bins)
           of the snapshot at t = 0.8, printed at a few radii.
           PNGs: RUN/evrard_energy.png, RUN/evrard_profiles.png
           (--reference FILE overlays a reference solution; see
           EVRARD_REFERENCE_NOTE).
all        the three in turn.

Each runs its scene into OUT/<name> (default OUT = output/validate_gravity)
at the scene's size, unless --from DIR names a finished run (for `all`, DIR
holds plummer/, polytrope/, evrard/). --n-particles reduces the size; --ranks 2
runs under `mpirun -n 2`. --check exits non-zero when a bound fails. The
analyses are importable (analyse_plummer(dir) etc. return dicts); the test
suite runs reduced versions (python/tests/test_gravity.py).

    .venv/bin/python scripts/validation/validate_gravity.py plummer|polytrope|evrard|all
        [--out DIR | --from DIR] [--n-particles N] [--ranks 1|2] [--threads T]
        [--check] [--reference FILE]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from .. import tools as ct
from ..plotting import pyplot, save_figure

ROOT = Path(__file__).resolve().parents[1]
SCENES = {name: ROOT / "problems" / f"{name}.toml" for name in ("plummer", "polytrope", "evrard")}

# -- bounds (--check) -------------------------------------------------------
PLUMMER_RADIUS_BOUND = 0.03  # largest |r_f(t) / r_f(0) - 1|
PLUMMER_ENERGY_BOUND = 1e-3  # largest |E(t) - E0| / |E0|
POLYTROPE_CENTRAL_BOUND = 0.03  # largest |rho_c(t) / rho_c(0) - 1|
EVRARD_ENERGY_BOUND = 0.01  # largest |E(t) - E0| / |E0| for t <= 3
EVRARD_PEAK_WINDOW = (0.9, 1.4)  # time of the thermal-energy maximum
EVRARD_T_END = 3.0

# -- models -------------------------------------------------------------------
FRACTIONS = (0.1, 0.5, 0.9)
PLUMMER_R_HALF = 1.305  # a / sqrt(2^(2/3) - 1), a = 1
PLUMMER_T_DYN = math.sqrt(PLUMMER_R_HALF ** 3)  # G = M = 1: 1.491
POLYTROPE_RADIUS = 1.0
POLYTROPE_RHO_C = math.pi / 4  # n = 1, M = R = 1
POLYTROPE_CORE = 0.1  # central density: particles within 0.1 R
EVRARD_T_PROFILE = 0.8
EVRARD_E0 = 0.05 - 2.0 / 3.0  # U + W of the continuous initial cloud
MIN_PER_BIN = 5

#: What the t = 0.8 profiles are compared with in the literature (printed by
#: `evrard` when no --reference is given).
EVRARD_REFERENCE_NOTE = """\
SWIFT's example examples/HydroTests/EvrardCollapse_3D (plotSolution.py)
overlays, at t = 0.8, a high-resolution 1D PPM solution
(evrardCollapse3D_exact.txt, fetched by its getReference.sh; columns r, rho,
v_r, P), the kind of reference Steinmetz & Mueller (1993) and Springel (2005,
GADGET-2) compare with. Its plot ranges (1e-3 <= r <= 2; rho 1e-2..1e4,
v_r -1.7..0.1, P 1e-4..1e3) bracket that solution. Qualitatively: by
t = 0.8 the centre has bounced and an outward-moving shock separates hot,
nearly static gas inside from cold gas still falling in outside, whose
infall is fastest just outside the shock. The shock radius at t = 0.8 is
not checked (a value near r = 0.2 was suggested but is unverified here, and
no number is asserted without a source); pass the PPM file with
--reference to compare by eye."""


# -- common pieces -------------------------------------------------------------

def centre_of_mass(pos, mass) -> np.ndarray:
    return np.einsum("i,ij->j", mass, pos) / mass.sum()


def load(snapshot, fields=("Coordinates", "Masses")) -> dict:
    """The fields of a snapshot (rows by ParticleIDs) and its Time."""
    return ct.read_by_id(snapshot, fields)


def energy_drift(rows, t_max: float | None = None) -> dict:
    """|E(t) - E0| / |E0| of diagnostics rows (e_tot), for t <= t_max."""
    t = np.array([r["time"] for r in rows])
    e = np.array([r["e_tot"] for r in rows])
    keep = t <= t_max * (1 + 1e-9) if t_max is not None else np.ones_like(t, dtype=bool)
    drift = np.abs(e - e[0]) / abs(e[0])
    i = int(np.argmax(np.where(keep, drift, -1.0)))
    return {"time": t, "e_tot": e, "drift": drift, "max": float(drift[i]),
            "t_of_max": float(t[i]), "e0": float(e[0]), "t_end": float(t[-1])}


def binned_profile(r, values: dict, mass, edges) -> dict:
    """Mass-weighted means of each array in *values* in the radial bins
    *edges*, for the bins holding >= MIN_PER_BIN particles; also the bins'
    mass-weighted mean radius ("r") and particle count ("count")."""
    index = np.searchsorted(edges, r, side="right") - 1
    inside = (index >= 0) & (index < len(edges) - 1)
    n_bins = len(edges) - 1
    idx = index[inside]
    w = mass[inside]
    count = np.bincount(idx, minlength=n_bins)
    wsum = np.bincount(idx, weights=w, minlength=n_bins)
    keep = count >= MIN_PER_BIN
    norm = np.where(wsum > 0, wsum, 1.0)

    def mean(v):
        return (np.bincount(idx, weights=w * v[inside], minlength=n_bins) / norm)[keep]

    out = {"count": count[keep], "r": mean(r), "lo": edges[:-1][keep], "hi": edges[1:][keep]}
    for name, v in values.items():
        out[name] = mean(v)
    return out


def check_line(ok: bool, text: str) -> tuple[bool, str]:
    return bool(ok), text


def print_checks(items) -> bool:
    ok = True
    for passed, text in items:
        print(("  pass  " if passed else "  FAIL  ") + text)
        ok &= passed
    return ok


# -- Plummer -------------------------------------------------------------------

def lagrangian_radii(pos, mass, fractions=FRACTIONS) -> np.ndarray:
    """Radii about the centre of mass within which the fractions of the total
    mass lie (linear interpolation of the cumulative mass between particles)."""
    r = np.linalg.norm(pos - centre_of_mass(pos, mass), axis=1)
    order = np.argsort(r)
    cumulative = np.cumsum(mass[order]) / mass.sum()
    return np.interp(fractions, cumulative, r[order])


def analyse_plummer(out, fractions=FRACTIONS) -> dict:
    """Lagrangian radii in every snapshot of run *out*, their relative
    change from the first snapshot, and the energy drift of diagnostics.csv."""
    out = Path(out)
    paths = ct.snapshot_paths(out)
    if not paths:
        raise FileNotFoundError(f"no snapshot_NNNN.hdf5 in {out}")
    times, radii = [], []
    for path in paths:
        s = load(path)
        times.append(s["Time"])
        radii.append(lagrangian_radii(s["Coordinates"], s["Masses"], fractions))
    radii = np.array(radii)
    change = radii / radii[0] - 1.0
    worst = np.abs(change).max(axis=0)
    return {"fractions": tuple(fractions), "times": np.array(times), "radii": radii,
            "change": change, "max_change": worst, "max_change_all": float(worst.max()),
            "n_particles": len(s["Masses"]), "t_dyn": PLUMMER_T_DYN,
            "energy": energy_drift(ct.synchronised_rows(ct.read_diagnostics(out))), "dir": str(out)}


def check_plummer(r: dict, radius_bound=PLUMMER_RADIUS_BOUND,
                  energy_bound=PLUMMER_ENERGY_BOUND) -> list:
    items = []
    for f, worst in zip(r["fractions"], r["max_change"]):
        items.append(check_line(worst <= radius_bound,
                                f"{f:.0%} Lagrangian radius: largest change {worst:.2%} "
                                f"(<= {radius_bound:.0%})"))
    e = r["energy"]
    items.append(check_line(e["max"] <= energy_bound,
                            f"energy drift {e['max']:.2e} at t = {e['t_of_max']:.3g} "
                            f"(<= {energy_bound:g})"))
    return items


def report_plummer(r: dict) -> str:
    fr = r["fractions"]
    lines = [f"Plummer sphere, N = {r['n_particles']}, t_dyn = {r['t_dyn']:.3f}, "
             f"to t = {r['times'][-1]:.4g} ({r['times'][-1] / r['t_dyn']:.2f} t_dyn)",
             f"{'t':>8} " + " ".join(f"{'r_' + format(f, '.0%'):>9}" for f in fr)
             + "  " + " ".join(f"{'d' + format(f, '.0%'):>8}" for f in fr)]
    for t, rad, ch in zip(r["times"], r["radii"], r["change"]):
        lines.append(f"{t:>8.4g} " + " ".join(f"{x:>9.4f}" for x in rad) + "  "
                     + " ".join(f"{x:>+8.2%}" for x in ch))
    e = r["energy"]
    lines.append(f"energy: E0 = {e['e0']:.6g}, largest drift {e['max']:.2e} at "
                 f"t = {e['t_of_max']:.4g}, at the end {e['drift'][-1]:.2e}")
    return "\n".join(lines)


def plot_plummer(r: dict, path) -> None:
    plt = pyplot()
    fig, (ax0, ax1, ax2) = plt.subplots(3, 1, figsize=(7, 9), sharex=True)
    t = r["times"] / r["t_dyn"]
    for k, f in enumerate(r["fractions"]):
        ax0.plot(t, r["radii"][:, k], "o-", ms=3, label=f"{f:.0%} of the mass")
        ax1.plot(t, 100 * r["change"][:, k], "o-", ms=3, label=f"{f:.0%}")
    ax0.set_yscale("log")
    ax0.set_ylabel("Lagrangian radius")
    ax0.legend()
    ax0.set_title(f"Plummer sphere, N = {r['n_particles']}")
    for y in (-100 * PLUMMER_RADIUS_BOUND, 100 * PLUMMER_RADIUS_BOUND):
        ax1.axhline(y, color="0.6", ls=":", lw=0.8)
    ax1.set_ylabel("change from t = 0 (%)")
    e = r["energy"]
    ax2.semilogy(e["time"][1:] / r["t_dyn"], np.maximum(e["drift"][1:], 1e-16), lw=0.8)
    ax2.axhline(PLUMMER_ENERGY_BOUND, color="0.6", ls=":", lw=0.8)
    ax2.set_ylabel("|E - E0| / |E0|")
    ax2.set_xlabel("t / t_dyn")
    fig.tight_layout()
    save_figure(fig, path, dpi=130)


# -- polytrope -----------------------------------------------------------------

def polytrope_density(r, rho_c=POLYTROPE_RHO_C, radius=POLYTROPE_RADIUS):
    """n = 1 polytrope: rho_c sin(pi x)/(pi x), x = r/R, zero beyond R."""
    x = np.asarray(r, dtype=float) / radius
    return np.where(x < 1.0, rho_c * np.sinc(x), 0.0)


def polytrope_sound_crossing(radius=POLYTROPE_RADIUS) -> float:
    """int_0^R dr / c_s for the n = 1, gamma = 2 polytrope with G = M = R = 1,
    where c_s^2 = 2 K rho = sin(pi x)/(pi x) (c_s = 1 at the centre): 1.876."""
    from scipy.integrate import quad
    return radius * quad(lambda x: 1.0 / math.sqrt(np.sinc(x)), 0.0, 1.0)[0]


def central_density(pos, mass, rho, core=POLYTROPE_CORE * POLYTROPE_RADIUS):
    """(estimate, count): the mass-weighted mean Density of the particles
    within *core* of the centre of mass. Averaging SPH densities over the
    0.33 % of the mass inside 0.1 R (about 330 particles at N = 1e5) gives a
    smooth, sampling-robust measure; for the exact profile it is
    int rho^2 dV / int rho dV = 0.990 rho_c, and only its change with time is
    checked."""
    r = np.linalg.norm(pos - centre_of_mass(pos, mass), axis=1)
    inside = r < core
    n = int(inside.sum())
    if n == 0:
        raise ValueError(f"no particle within {core:g} of the centre of mass")
    return float(np.sum(mass[inside] * rho[inside]) / mass[inside].sum()), n


def analyse_polytrope(out, n_bins=20) -> dict:
    """Central density against time, and the last snapshot's radial profile
    against the analytic one."""
    out = Path(out)
    paths = ct.snapshot_paths(out)
    if not paths:
        raise FileNotFoundError(f"no snapshot_NNNN.hdf5 in {out}")
    times, rho_c, counts = [], [], []
    for path in paths:
        s = load(path, ("Coordinates", "Masses", "Density"))
        est, n = central_density(s["Coordinates"], s["Masses"], s["Density"])
        times.append(s["Time"])
        rho_c.append(est)
        counts.append(n)
    rho_c = np.array(rho_c)
    change = rho_c / rho_c[0] - 1.0
    pos, mass = s["Coordinates"], s["Masses"]
    r = np.linalg.norm(pos - centre_of_mass(pos, mass), axis=1)
    edges = np.linspace(0.0, POLYTROPE_RADIUS, n_bins + 1)
    prof = binned_profile(r, {"rho": s["Density"]}, mass, edges)
    prof["exact"] = polytrope_density(prof["r"])
    prof["rel"] = prof["rho"] / prof["exact"] - 1.0
    inner = prof["r"] <= 0.7 * POLYTROPE_RADIUS
    t_sc = polytrope_sound_crossing()
    core_exact = 0.9901836550104653 * POLYTROPE_RHO_C  # int rho^2 dV / int rho dV, r < 0.1
    rows = ct.synchronised_rows(ct.read_diagnostics(out))
    return {"times": np.array(times), "rho_c": rho_c, "core_counts": np.array(counts),
            "change": change, "max_change": float(np.abs(change).max()),
            "initial_vs_exact": float(rho_c[0] / core_exact - 1.0),
            "profile": prof, "profile_inner_max_rel": float(np.abs(prof["rel"][inner]).max())
            if inner.any() else math.nan,
            "t_sound_crossing": t_sc, "n_particles": len(mass),
            "energy": energy_drift(rows), "dir": str(out),
            "profile_snapshot": {"time": s["Time"], "r": r, "rho": s["Density"]}}


def check_polytrope(r: dict, bound=POLYTROPE_CENTRAL_BOUND) -> list:
    return [check_line(r["max_change"] <= bound,
                       f"central density: largest change {r['max_change']:.2%} over "
                       f"t <= {r['times'][-1]:.4g} ({r['times'][-1] / r['t_sound_crossing']:.2f} "
                       f"sound-crossing times) (<= {bound:.0%})")]


def report_polytrope(r: dict) -> str:
    t_sc = r["t_sound_crossing"]
    lines = [f"n = 1 polytrope, N = {r['n_particles']}, sound-crossing time "
             f"int dr/c_s = {t_sc:.4f} (R / c_s(0) = 1)",
             f"central density (mass-weighted mean Density within {POLYTROPE_CORE:g} R): "
             f"t = 0 value {r['rho_c'][0]:.5f}, {r['initial_vs_exact']:+.2%} from the exact "
             f"profile's 0.990 rho_c",
             f"{'t':>8} {'t/t_sc':>7} {'rho_c':>9} {'change':>8} {'n_core':>7}"]
    for t, rc, ch, n in zip(r["times"], r["rho_c"], r["change"], r["core_counts"]):
        lines.append(f"{t:>8.4g} {t / t_sc:>7.3f} {rc:>9.5f} {ch:>+8.2%} {n:>7d}")
    p = r["profile"]
    lines.append(f"density profile at t = {r['times'][-1]:.4g} "
                 f"(rho_c sin(pi r)/(pi r), rho_c = pi/4):")
    lines.append(f"{'r':>7} {'rho':>9} {'exact':>9} {'rel':>8} {'n':>6}")
    for x, y, z, d, n in zip(p["r"], p["rho"], p["exact"], p["rel"], p["count"]):
        lines.append(f"{x:>7.3f} {y:>9.5f} {z:>9.5f} {d:>+8.2%} {n:>6d}")
    lines.append(f"largest |rel| for r <= 0.7 R: {r['profile_inner_max_rel']:.2%}; "
                 f"energy drift {r['energy']['max']:.2e}")
    return "\n".join(lines)


def plot_polytrope(r: dict, path) -> None:
    plt = pyplot()
    fig, (ax0, ax1) = plt.subplots(2, 1, figsize=(7, 8))
    t_sc = r["t_sound_crossing"]
    ax0.plot(r["times"] / t_sc, r["rho_c"] / r["rho_c"][0], "o-", ms=3)
    for y in (1 - POLYTROPE_CENTRAL_BOUND, 1 + POLYTROPE_CENTRAL_BOUND):
        ax0.axhline(y, color="0.6", ls=":", lw=0.8)
    ax0.set_xlabel("t / t_sound-crossing")
    ax0.set_ylabel("rho_c(t) / rho_c(0)")
    ax0.set_title(f"n = 1 polytrope, N = {r['n_particles']}")
    snap = r["profile_snapshot"]
    keep = np.random.default_rng(0).permutation(len(snap["r"]))[:20000]
    ax1.scatter(snap["r"][keep], snap["rho"][keep], s=1, c="C0", alpha=0.3, lw=0,
                rasterized=True, label="particles")
    p = r["profile"]
    ax1.plot(p["r"], p["rho"], "C1o", ms=4, label="binned")
    x = np.linspace(0, POLYTROPE_RADIUS, 400)
    ax1.plot(x, polytrope_density(x), "C3-", lw=1, label="rho_c sin(pi r)/(pi r)")
    ax1.set_xlim(0, 1.2 * POLYTROPE_RADIUS)
    ax1.set_xlabel("r")
    ax1.set_ylabel("density")
    ax1.legend(markerscale=4)
    ax1.set_title(f"t = {snap['time']:.4g}")
    fig.tight_layout()
    save_figure(fig, path, dpi=130)


# -- Evrard --------------------------------------------------------------------

def peak_time(t, y) -> float:
    """Time of the maximum of y(t): the largest sample, refined by the
    parabola through it and its two neighbours. NaN when the maximum is the
    first or last sample (no peak inside the run)."""
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    i = int(np.argmax(y))
    if i == 0 or i == len(y) - 1:
        return math.nan
    c2, c1, _ = np.polyfit(t[i - 1:i + 2] - t[i], y[i - 1:i + 2], 2)
    if c2 >= 0:
        return float(t[i])
    return float(t[i] - c1 / (2 * c2))


def evrard_profile(snapshot, edges=None) -> dict:
    """Density, radial velocity and pressure of a snapshot, mass-weighted in
    log-spaced radial bins about the centre of mass (velocities relative to
    the centre-of-mass velocity)."""
    s = load(snapshot, ("Coordinates", "Velocities", "Masses", "Density", "Pressure"))
    pos, vel, mass = s["Coordinates"], s["Velocities"], s["Masses"]
    d = pos - centre_of_mass(pos, mass)
    r = np.linalg.norm(d, axis=1)
    v_r = np.einsum("ij,ij->i", vel - centre_of_mass(vel, mass), d) / np.where(r > 0, r, 1.0)
    if edges is None:
        edges = np.logspace(np.log10(5e-3), np.log10(2.0), 31)
    prof = binned_profile(r, {"rho": s["Density"], "v_r": v_r, "P": s["Pressure"]},
                          mass, edges)
    prof["time"] = s["Time"]
    prof["particles"] = {"r": r, "rho": s["Density"], "v_r": v_r, "P": s["Pressure"]}
    return prof


def analyse_evrard(out, t_profile=EVRARD_T_PROFILE, t_max=EVRARD_T_END) -> dict:
    """Energies against time, energy conservation to t_max, the time of the
    thermal-energy peak and the radial profiles at t_profile."""
    out = Path(out)
    # With individual time steps only the block ends hold every particle's
    # energies of one time.
    rows = ct.synchronised_rows(ct.read_diagnostics(out))
    t = np.array([r["time"] for r in rows])
    energies = {k: np.array([r[k] for r in rows]) for k in ("e_kin", "e_int", "e_pot", "e_tot")}
    prof = evrard_profile(ct.snapshot_at(out, t_profile))
    # The infall is fastest just outside the accretion shock: a rough marker.
    r_fastest = float(prof["r"][np.argmin(prof["v_r"])]) if len(prof["r"]) else math.nan
    return {"time": t, **energies, "energy": energy_drift(rows, t_max), "t_max": t_max,
            "t_end": float(t[-1]), "t_peak_int": peak_time(t, energies["e_int"]),
            "e_int_max": float(energies["e_int"].max()), "profile": prof,
            "r_fastest_infall": r_fastest, "n_particles": int(rows[0].get("n_particles", 0)),
            "dir": str(out)}


def check_evrard(r: dict, energy_bound=EVRARD_ENERGY_BOUND, window=EVRARD_PEAK_WINDOW,
                 t_required=EVRARD_T_END) -> list:
    e = r["energy"]
    lo, hi = window
    tp = r["t_peak_int"]
    items = []
    if t_required is not None:
        items.append(check_line(r["t_end"] >= t_required * (1 - 1e-9),
                                f"run reaches t = {r['t_end']:.4g} (>= {t_required:g})"))
    items.append(check_line(e["max"] <= energy_bound,
                            f"energy: largest |E - E0| / |E0| = {e['max']:.2e} at "
                            f"t = {e['t_of_max']:.3g}, t <= {r['t_max']:g} (<= {energy_bound:g})"))
    items.append(check_line(lo <= tp <= hi,
                            f"thermal energy peaks at t = {tp:.3f} ({lo:g} <= t <= {hi:g})"))
    return items


def report_evrard(r: dict, at=(0.02, 0.05, 0.1, 0.2, 0.5, 1.0)) -> str:
    e = r["energy"]
    lines = [f"Evrard collapse to t = {r['t_end']:.4g}: E0 = {e['e0']:.5f} "
             f"(continuous cloud: {EVRARD_E0:.5f}), largest |E - E0|/|E0| = {e['max']:.2e} "
             f"at t = {e['t_of_max']:.3g}",
             f"thermal energy peaks at t = {r['t_peak_int']:.3f} (U = {r['e_int_max']:.4f})"]
    p = r["profile"]
    lines.append(f"profiles at t = {p['time']:.4g} (mass-weighted bin means; infall fastest at "
                 f"r = {r['r_fastest_infall']:.3g}):")
    lines.append(f"{'r':>8} {'rho':>10} {'v_r':>9} {'P':>10} {'n':>6}")
    for x in at:
        if not len(p["r"]):
            break
        k = int(np.argmin(np.abs(np.log(p["r"]) - math.log(x))))
        lines.append(f"{p['r'][k]:>8.4f} {p['rho'][k]:>10.4g} {p['v_r'][k]:>+9.4f} "
                     f"{p['P'][k]:>10.4g} {p['count'][k]:>6d}")
    return "\n".join(lines)


def read_reference(path) -> dict:
    """A reference profile as text columns r, rho, v_r, P (the layout of
    SWIFT's evrardCollapse3D_exact.txt)."""
    ref = np.loadtxt(path)
    return {"r": ref[:, 0], "rho": ref[:, 1], "v_r": ref[:, 2], "P": ref[:, 3]}


def plot_evrard(r: dict, energy_png, profile_png, reference=None) -> None:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 5))
    for key, label in (("e_kin", "kinetic"), ("e_int", "thermal"), ("e_pot", "potential"),
                       ("e_tot", "total")):
        ax.plot(r["time"], r[key], label=label)
    ax.axvline(r["t_peak_int"], color="0.6", ls=":", lw=0.8)
    ax.set_xlabel("t")
    ax.set_ylabel("energy")
    ax.set_title(f"Evrard collapse: largest |E - E0|/|E0| = {r['energy']['max']:.2e}")
    ax.legend()
    fig.tight_layout()
    save_figure(fig, energy_png, dpi=130)

    p = r["profile"]
    parts = p["particles"]
    keep = np.random.default_rng(0).permutation(len(parts["r"]))[:20000]
    ref = read_reference(reference) if reference else None
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.5))
    for ax, key, label, logy in zip(axes, ("rho", "v_r", "P"),
                                    ("density", "radial velocity", "pressure"),
                                    (True, False, True)):
        ax.scatter(parts["r"][keep], parts[key][keep], s=1, c="C0", alpha=0.2, lw=0,
                   rasterized=True)
        ax.plot(p["r"], p[key], "C1o-", ms=3, lw=1, label="binned")
        if ref is not None:
            ax.plot(ref["r"], ref[key], "k--", lw=1, label="reference")
        ax.set_xscale("log")
        if logy:
            ax.set_yscale("log")
        ax.set_xlabel("r")
        ax.set_ylabel(label)
        ax.set_xlim(5e-3, 2.0)
    axes[0].legend()
    axes[1].set_title(f"Evrard collapse, t = {p['time']:.3g}")
    fig.tight_layout()
    save_figure(fig, profile_png, dpi=130)


# -- command line --------------------------------------------------------------

def run_scene(name: str, out: Path, n_particles=None, ranks=1, threads=None,
              overrides=None) -> Path:
    """Run problems/NAME.toml into *out* (full size unless *n_particles*)."""
    sets = dict(overrides or {})
    if n_particles:
        sets["initial_conditions.n_particles"] = int(n_particles)
    if ranks > 1 and threads is None:
        threads = 1
    print(f"== running {SCENES[name].name} -> {out}", flush=True)
    secs = ct.run(SCENES[name], out, sets, threads=threads, mpirun=ct.mpirun_prefix(ranks),
                  timeout=ct.SCRIPT_TIMEOUT)
    print(f"   {secs:.1f} s", flush=True)
    return out


def validate(name: str, run: Path, reference=None) -> list:
    """Analyse, print, plot; returns the checks."""
    one_plot = {"plummer": (analyse_plummer, report_plummer, plot_plummer, check_plummer,
                            "plummer_lagrangian.png"),
                "polytrope": (analyse_polytrope, report_polytrope, plot_polytrope,
                              check_polytrope, "polytrope.png")}
    if name in one_plot:
        analyse, report, plot, check, png = one_plot[name]
        r = analyse(run)
        print(report(r))
        plot(r, run / png)
        print(f"plot written to {run / png}")
        return check(r)
    r = analyse_evrard(run)
    print(report_evrard(r))
    plot_evrard(r, run / "evrard_energy.png", run / "evrard_profiles.png", reference)
    if reference is None:
        print(EVRARD_REFERENCE_NOTE)
    print(f"plots written to {run / 'evrard_energy.png'} and {run / 'evrard_profiles.png'}")
    return check_evrard(r)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("problem", choices=("plummer", "polytrope", "evrard", "all"))
    ap.add_argument("--out", type=Path, default=ROOT / "output" / "validate_gravity",
                    help="runs go to OUT/<problem>")
    ap.add_argument("--from", dest="from_dir", type=Path, metavar="DIR",
                    help="analyse the finished run in DIR (for all: DIR/<problem>)")
    ap.add_argument("--n-particles", type=int, help="reduce the scene's particle number")
    ap.add_argument("--ranks", type=int, choices=(1, 2), default=1)
    ap.add_argument("--threads", type=int, help="threads per rank")
    ap.add_argument("--check", action="store_true", help="exit non-zero when a bound fails")
    ap.add_argument("--reference", type=Path, metavar="FILE",
                    help="evrard: reference profile at t = 0.8 (columns r, rho, v_r, P)")
    args = ap.parse_args(argv)

    names = ["plummer", "polytrope", "evrard"] if args.problem == "all" else [args.problem]
    ok = True
    for name in names:
        try:
            if args.from_dir is not None:
                run = args.from_dir / name if args.problem == "all" else args.from_dir
            else:
                run = run_scene(name, args.out / name, args.n_particles, args.ranks,
                                args.threads)
            print(f"== {name} ({run})")
            items = validate(name, run, args.reference)
        except (ct.ConsphError, OSError, KeyError, ValueError) as err:
            # one problem failing to run or to read does not stop `all`
            items = [(False, f"{name}: {err}")]
        ok &= print_checks(items)
    if args.check:
        print("\nall checks passed" if ok else "\nSOME CHECKS FAILED")
        return 0 if ok else 1
    return 0
