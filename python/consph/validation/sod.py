"""Compare a 3D Sod shock-tube snapshot with the exact Riemann solution.

The tube is the periodic box [0,2) x [0,0.5) x [0,0.5) with rho = 1, P = 1 on
0 <= x < 1 and rho = 0.125, P = 0.1 on 1 <= x < 2, all at rest (Sod 1978).
gamma (`eos.gamma`, default 5/3) and the two states
(`initial_conditions.left.density`, `...left.pressure`, `...right.*`) are
read from the snapshot's `/Parameters` when present; the interface is at
Lx/2 for the box edge Lx of `/Header` `BoxSize`. Periodicity puts a mirrored
tube at x = 0 = Lx, so only Lx/4 <= x <= 3 Lx/4 (0.5 <= x <= 1.5: the tube
around x0 = 1) is analysed; a warning is printed once the waves of the
mirrored tube can have reached that region. The exact solution comes from
consph.exact.riemann (Toro 2009, ch. 4). Printed (and returned by `analyse`):

- L1 = mean |rho - rho_exact(x)| over the analysed particles;
- measured and exact positions of the shock, the contact and the rarefaction
  head, and their offsets in units of the median SmoothingLength (kernel
  support H) of the particles within one median H of the exact position.
  Positions come from a median-binned density profile (bins of H/2, or wider
  so that a bin holds >= 10 particles on average; a resolved jump is thus
  located to about half a bin), as the linearly interpolated crossing of a
  level set by the measured plateau densities rho_L, rho*_L, rho*_R, rho_R
  (particle medians over the middle half of each exact star plateau, and
  over the undisturbed states further than one H from the waves):
  shock = (rho*_R + rho_R)/2, walking left from the right end of the range;
  contact = (rho*_L + rho*_R)/2, walking right from the middle of the rho*_L plateau;
  rarefaction head = rho_L - 0.01 (rho_L - rho*_L), walking left from the middle of the fan;
  (result["positions"] also holds the rarefaction tail, rho*_L + 0.2 (rho_L - rho*_L)
  walking right from the middle of the fan, and the exact places of all four waves,
  the tail's being that of its density level in the exact fan;
  `wave_speeds` turns two snapshots' positions into wave speeds);
- the four plateau densities against the exact rho_L, rho*_L, rho*_R, rho_R
  (result["densities"], with relative errors);
- median x-velocity and pressure in the middle half of the exact post-shock
  plateau (between contact and shock) against the exact u* and P*.

    scripts/validation/validate_sod.py SNAPSHOT [--plot OUT.png] [--json]
"""

from __future__ import annotations

import argparse
import json
import math

import h5py
import numpy as np

from ..exact import riemann as rx
from ..plotting import pyplot, save_figure
from ..snapshot import attr_float, parameter

LEFT = (1.0, 0.0, 1.0)  # rho, u, p on 0 <= x < Lx/2
RIGHT = (0.125, 0.0, 0.1)  # rho, u, p on Lx/2 <= x < Lx
LENGTH = 2.0  # Lx when the snapshot has no BoxSize
GAMMA = 5.0 / 3.0
PARAMETERS = {"eos.gamma": GAMMA,
              "initial_conditions.left.density": LEFT[0],
              "initial_conditions.left.pressure": LEFT[2],
              "initial_conditions.right.density": RIGHT[0],
              "initial_conditions.right.pressure": RIGHT[2]}
HEAD_FRACTION = 0.01  # rarefaction head: density below rho_L by 1% of (rho_L - rho*_L)
# rarefaction tail: density above rho*_L by 20% of (rho_L - rho*_L). Lower levels fall
# into the dip the smoothed tail leaves at the start of the rho*_L plateau (at 31k
# particles the 1% and 5% levels move at +0.70 and +0.21 against the exact -0.169).
TAIL_FRACTION = 0.2
MIN_PER_BIN = 10
FEATURES = ("rarefaction_head", "contact", "shock")


def read_snapshot(path, defaults: dict) -> dict:
    """The particle arrays and header values that the validations need, and
    the `/Parameters` values of the keys in *defaults* (else the defaults)."""
    with h5py.File(path, "r") as f:
        g = f["PartType0"]
        out = {name: g[name][...] for name in
               ("Coordinates", "Velocities", "Density", "SmoothingLength")}
        out["Pressure"] = g["Pressure"][...] if "Pressure" in g else None
        out["InternalEnergy"] = g["InternalEnergy"][...] if "InternalEnergy" in g else None
        header = f["Header"].attrs
        out["time"] = attr_float(header["Time"])
        out["box"] = None
        if "BoxSize" in header:
            box = np.atleast_1d(np.asarray(header["BoxSize"], dtype=float))
            out["box"] = np.broadcast_to(box, 3).copy()
        out["params"] = {key: parameter(f, key, value) for key, value in defaults.items()}
    out["gamma"] = out["params"].get("eos.gamma", GAMMA)
    if out["Pressure"] is None:
        if out["InternalEnergy"] is None:
            raise KeyError("snapshot has neither Pressure nor InternalEnergy")
        out["Pressure"] = (out["gamma"] - 1.0) * out["Density"] * out["InternalEnergy"]
    return out


def binned_median(x: np.ndarray, y: np.ndarray, lo: float, hi: float, width: float):
    """Median of y in bins of about *width* on [lo, hi]: (centres, medians) of
    the bins holding at least 3 particles, and the actual bin width."""
    n_bins = max(1, int(math.ceil((hi - lo) / width)))
    edges = np.linspace(lo, hi, n_bins + 1)
    index = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, n_bins - 1)
    order = np.argsort(index, kind="stable")
    groups = np.split(y[order], np.searchsorted(index[order], np.arange(1, n_bins)))
    centres = 0.5 * (edges[1:] + edges[:-1])
    keep = np.array([len(g) >= 3 for g in groups])
    medians = np.array([np.median(g) if len(g) >= 3 else np.nan for g in groups])
    return centres[keep], medians[keep], (hi - lo) / n_bins


def crossing(xc: np.ndarray, yc: np.ndarray, level: float, start: float, step: int) -> float:
    """Where the binned profile first crosses *level* walking from the bin
    nearest *start* in direction *step* (+1 right, -1 left); linear
    interpolation between the two bins either side. NaN if it never does."""
    if len(xc) == 0 or not np.isfinite(level):
        return math.nan
    i = int(np.argmin(np.abs(xc - start)))
    above = yc[i] > level
    while 0 <= i + step < len(xc):
        j = i + step
        if (yc[j] > level) != above:
            return float(xc[i] + (level - yc[i]) * (xc[j] - xc[i]) / (yc[j] - yc[i]))
        i = j
    return math.nan


def _median_in(x: np.ndarray, values: np.ndarray, lo: float, hi: float, fallback: float) -> float:
    inside = (x >= lo) & (x <= hi)
    return float(np.median(values[inside])) if inside.any() else fallback


def load(path) -> dict:
    """read_snapshot with the tube parameters (gamma and the two states,
    defaulting to Sod's)."""
    return read_snapshot(path, PARAMETERS)


def tube(snap: dict):
    """(left, right, x0, (lo, hi), Lx): the states, the interface x0 = Lx/2
    and the analysed range [Lx/4, 3 Lx/4] (0.5 <= x <= 1.5 for Lx = 2)."""
    par = snap["params"]
    left = (par["initial_conditions.left.density"], 0.0, par["initial_conditions.left.pressure"])
    right = (par["initial_conditions.right.density"], 0.0,
             par["initial_conditions.right.pressure"])
    length = LENGTH if snap["box"] is None else float(snap["box"][0])
    return left, right, 0.5 * length, (0.25 * length, 0.75 * length), length


def analyse(path) -> dict:
    """Compare the snapshot at *path* with the exact solution (see module doc)."""
    return analyse_snapshot(load(path))


def _tube_x(snap: dict) -> np.ndarray:
    x = snap["Coordinates"][:, 0]
    return x if snap["box"] is None else np.mod(x, snap["box"][0])


def analyse_snapshot(snap: dict) -> dict:
    """`analyse` for a snapshot already read by `load`."""
    t, gamma = snap["time"], snap["gamma"]
    if t <= 0.0:
        raise ValueError(f"snapshot time is {t}: the Sod comparison needs t > 0")
    left, right, x0, (lo_x, hi_x), length = tube(snap)
    x = _tube_x(snap)
    sel = (x >= lo_x) & (x <= hi_x)
    if sel.sum() < 2 * MIN_PER_BIN:
        raise ValueError(f"only {sel.sum()} particles in {lo_x} <= x <= {hi_x}")
    x = x[sel]
    rho = snap["Density"][sel]
    vx = snap["Velocities"][sel, 0]
    pressure = snap["Pressure"][sel]
    h = snap["SmoothingLength"][sel]

    rho_exact, _, _ = rx.sample(x, t, x0, left, right, gamma)
    p_star, u_star = rx.star_state(*left, *right, gamma)
    rho_sl, rho_sr = rx.star_densities(left, right, gamma)
    waves = rx.wave_positions(t, x0, left, right, gamma)
    head, tail = waves["rarefaction_head"], waves["rarefaction_tail"]
    contact, shock = waves["contact"], waves["shock"]
    h_med = float(np.median(h))

    # Plateau densities, measured in the middle half of each exact plateau
    # (undisturbed states: away from the waves by one H).
    def middle(a, b):
        return a + 0.25 * (b - a), a + 0.75 * (b - a)

    dens = {
        "left": _median_in(x, rho, lo_x, head - h_med, left[0]),
        "star_left": _median_in(x, rho, *middle(tail, contact), rho_sl),
        "star_right": _median_in(x, rho, *middle(contact, shock), rho_sr),
        "right": _median_in(x, rho, shock + h_med, hi_x, right[0]),
    }
    dens_exact = {"left": left[0], "star_left": rho_sl, "star_right": rho_sr, "right": right[0]}

    width = max(0.5 * h_med, MIN_PER_BIN * (hi_x - lo_x) / len(x))
    xc, yc, width = binned_median(x, rho, lo_x, hi_x, width)
    measured = {
        "shock": crossing(xc, yc, 0.5 * (dens["star_right"] + dens["right"]), hi_x, -1),
        "contact": crossing(xc, yc, 0.5 * (dens["star_left"] + dens["star_right"]),
                            0.5 * (tail + contact), +1),
        "rarefaction_head": crossing(
            xc, yc, dens["left"] - HEAD_FRACTION * (dens["left"] - dens["star_left"]),
            0.5 * (head + tail), -1),
        "rarefaction_tail": crossing(
            xc, yc, dens["star_left"] + TAIL_FRACTION * (dens["left"] - dens["star_left"]),
            0.5 * (head + tail), +1),
    }
    features = {}
    for name in FEATURES:
        near = np.abs(x - waves[name]) <= h_med
        h_near = float(np.median(h[near])) if near.any() else h_med
        offset = (measured[name] - waves[name]) / h_near
        features[name] = {"measured": measured[name], "exact": waves[name],
                          "h": h_near, "offset_in_h": offset,
                          "within_h": bool(abs(offset) <= 1.0)}

    lo, hi = middle(contact, shock)
    u_med = _median_in(x, vx, lo, hi, math.nan)
    p_med = _median_in(x, pressure, lo, hi, math.nan)
    # when the mirrored tube's rarefaction head (from x = 0) reaches lo_x or
    # its shock (from x = Lx) reaches hi_x:
    a_l = rx.sound_speed(left[0], left[2], gamma)
    t_clean = min(lo_x / a_l, (length - hi_x) / ((shock - x0) / t))
    return {
        "L1": float(np.mean(np.abs(rho - rho_exact))),
        "time": t,
        "gamma": gamma,
        "left": left,
        "right": right,
        "x0": x0,
        "x_range": (lo_x, hi_x),
        "n_analysed": int(len(x)),
        "bin_width": width,
        "features": features,
        "plateau": {"u_median": u_med, "u_exact": u_star,
                    "p_median": p_med, "p_exact": p_star,
                    "u_rel": (u_med - u_star) / u_star, "p_rel": (p_med - p_star) / p_star},
        "densities": {"measured": dens, "exact": dens_exact,
                      "rel": {k: (dens[k] - dens_exact[k]) / dens_exact[k] for k in dens}},
        "positions": {"measured": measured,
                      "exact": {**waves, "rarefaction_tail": x0 + t * fan_speed(
                          rho_sl + TAIL_FRACTION * (left[0] - rho_sl), left, gamma)}},
        "mirror_clean_until": t_clean,
    }


def fan_speed(rho: float, left, gamma: float) -> float:
    """The speed x/t at which density *rho* travels in the left rarefaction
    fan: Toro (2009) eq. 4.56 solved for x/t,
    x/t = u_L - a_L (gamma+1)/(gamma-1) [(rho/rho_L)^((gamma-1)/2) - 2/(gamma+1)]."""
    rho_l, u_l, p_l = left
    a_l = rx.sound_speed(rho_l, p_l, gamma)
    c = (rho / rho_l) ** (0.5 * (gamma - 1.0))
    return u_l - a_l * (gamma + 1.0) / (gamma - 1.0) * (c - 2.0 / (gamma + 1.0))


def wave_speeds(early: dict, late: dict) -> dict:
    """Speeds of the four waves between two analysed snapshots of one tube
    (results of `analyse`): (x_late - x_early) / (t_late - t_early) of the
    measured positions, against the exact speeds (Toro 2009, ch. 4: head
    u_L - a_L, contact u*, shock S_R; for the tail, the speed of its density
    level rho*_L + 0.2 (rho_L - rho*_L) in the fan, `fan_speed`). A smoothed wave
    keeps about the same offset from its exact place at both times, so the
    difference measures the speed without it. Returns {wave: {"measured",
    "exact", "rel"}}."""
    dt = late["time"] - early["time"]
    if dt <= 0.0:
        raise ValueError("wave_speeds needs the later snapshot second")
    out = {}
    for name in ("rarefaction_head", "rarefaction_tail", "contact", "shock"):
        pe, pl = early["positions"], late["positions"]
        measured = (pl["measured"][name] - pe["measured"][name]) / dt
        exact = (pl["exact"][name] - pe["exact"][name]) / dt
        out[name] = {"measured": measured, "exact": exact, "rel": (measured - exact) / abs(exact)}
    return out


def plot(snap: dict, result: dict, out) -> None:
    """Density, velocity and pressure against x: particles and exact solution."""
    plt = pyplot()

    x = _tube_x(snap)
    lo_x, hi_x = result["x_range"]
    sel = (x >= lo_x) & (x <= hi_x)
    t, gamma = result["time"], result["gamma"]
    xs = np.linspace(lo_x, hi_x, 2001)
    exact = rx.sample(xs, t, result["x0"], result["left"], result["right"], gamma)
    data = (snap["Density"][sel], snap["Velocities"][sel, 0], snap["Pressure"][sel])
    fig, axes = plt.subplots(3, 1, figsize=(7, 9), sharex=True)
    for ax, label, y, ye in zip(axes, ("density", "velocity $v_x$", "pressure"), data, exact):
        ax.scatter(x[sel], y, s=1, c="C0", alpha=0.3, lw=0, rasterized=True, label="particles")
        ax.plot(xs, ye, "C3-", lw=0.8, label="exact")
        for name in FEATURES:
            ax.axvline(result["features"][name]["exact"], color="0.7", lw=0.5, ls=":")
        ax.set_ylabel(label)
    axes[0].legend(loc="upper right", markerscale=8)
    axes[0].set_title(f"Sod tube, t = {t:.4g}, gamma = {gamma:.4g}, L1 = {result['L1']:.4g}")
    axes[-1].set_xlabel("x")
    fig.tight_layout()
    save_figure(fig, out, dpi=150)


def report(result: dict) -> str:
    lines = [f"Sod tube at t = {result['time']:.6g} (gamma = {result['gamma']:.6g}), "
             f"{result['n_analysed']} particles in {result['x_range'][0]:g} <= x <= "
             f"{result['x_range'][1]:g}",
             f"left state (rho, u, P) = {result['left']}, right state {result['right']}, "
             f"interface x0 = {result['x0']:g}",
             f"L1 density error: {result['L1']:.6g}"]
    if result["time"] > result["mirror_clean_until"]:
        lines.append(f"WARNING: waves of the mirrored tube reach the analysed region after "
                     f"t = {result['mirror_clean_until']:.4g}")
    lines.append(f"{'feature':<17} {'measured':>10} {'exact':>10} {'h':>9} {'offset/h':>9}")
    for name, feat in result["features"].items():
        lines.append(f"{name:<17} {feat['measured']:>10.5f} {feat['exact']:>10.5f} "
                     f"{feat['h']:>9.5f} {feat['offset_in_h']:>+9.3f}  within one smoothing "
                     f"length: {'yes' if feat['within_h'] else 'no'}")
    pl = result["plateau"]
    lines.append(f"post-shock plateau: median u = {pl['u_median']:.5f} (exact {pl['u_exact']:.5f}, "
                 f"rel {pl['u_rel']:+.3e}), median P = {pl['p_median']:.5f} "
                 f"(exact {pl['p_exact']:.5f}, rel {pl['p_rel']:+.3e})")
    return "\n".join(lines)


def to_json(result: dict) -> str:
    """One-line JSON, with NaN written as null."""
    def clean(v):
        if isinstance(v, dict):
            return {k: clean(w) for k, w in v.items()}
        if isinstance(v, float) and not math.isfinite(v):
            return None
        return v
    return json.dumps(clean(result))


def cli(doc, load, analyse_snapshot, report, plot, for_json=lambda r: r) -> int:
    """The command line both validators share: SNAPSHOT [--plot OUT.png]
    [--json] (*for_json* picks what the JSON line holds)."""
    ap = argparse.ArgumentParser(description=doc,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("snapshot")
    ap.add_argument("--plot", metavar="OUT.png")
    ap.add_argument("--json", action="store_true", help="print a JSON object as the last line")
    args = ap.parse_args()
    snap = load(args.snapshot)
    result = analyse_snapshot(snap)
    print(report(result))
    if args.plot:
        plot(snap, result, args.plot)
        print(f"plot written to {args.plot}")
    if args.json:
        print(to_json(for_json(result)))
    return 0


def main() -> int:
    return cli(__doc__, load, analyse_snapshot, report, plot)
