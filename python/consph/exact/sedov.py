"""Sedov-Taylor point-blast similarity solution in 3D (spherical symmetry).

A point energy E released at t = 0 in a cold uniform gas of density rho0 and
adiabatic index gamma drives a strong spherical shock of radius

    R(t) = xi * (E t^2 / rho0)^(1/5)

(Sedov 1959, *Similarity and Dimensional Methods in Mechanics*, ch. IV;
Landau & Lifshitz, *Fluid Mechanics*, section 106; Kamm & Timmes 2007,
"On efficient generation of numerically robust Sedov solutions", LA-UR-07-2849).

With lambda = r/R, delta = 2/5 (R ~ t^delta) and the similarity variables

    v = delta (r/t) V(lambda),  rho = rho0 G(lambda),
    c^2 = gamma p/rho = delta^2 (r/t)^2 Z(lambda),

the Euler equations become three ODEs in ln(lambda) (continuity, momentum,
entropy; see `_derivatives`). Energy conservation gives the first integral
(Sedov 1959; Landau & Lifshitz section 106)

    Z = gamma (gamma - 1) (1 - V) V^2 / (2 (gamma V - 1)),

so the remaining two ODEs (for ln lambda and ln G) reduce to quadratures,
done numerically (Simpson's rule) from the strong-shock (Rankine-Hugoniot)
values at lambda = 1,

    V = 2/(gamma+1),  G = (gamma+1)/(gamma-1),  Z = 2 gamma (gamma-1)/(gamma+1)^2,

towards the centre, where V -> 1/gamma. The independent variable is
s = ln(gamma V - 1), which maps the centre to s -> -inf smoothly; below
gamma V - 1 = 1e-10 the leading-order central behaviour (G ~ lambda^(3/(gamma-1)),
constant pressure, V -> 1/gamma) is used. The energy constant follows from

    E = 4 pi rho0 delta^2 xi^5 E * int_0^1 G (V^2/2 + Z/(gamma (gamma-1))) lambda^4 d lambda,

i.e. xi = (4 pi delta^2 I)^(-1/5); this gives xi = 1.15167 for gamma = 5/3 and
1.03278 for gamma = 1.4, i.e. the classic alpha = xi^-5 = 0.4936 and 0.851
(Sedov 1959; Kamm & Timmes 2007). Numerical integration (rather than the closed
parametric form) keeps every 1 < gamma < 7 regular, including gamma = 2 where
the closed-form exponents are singular (Kamm & Timmes 2007, section 2). The
profiles agree with the closed form of Landau & Lifshitz to ~1e-9 at gamma = 5/3;
xi is converged to ~1e-8 for gamma <= 4, degrading towards gamma = 7 (1e-5 at 6),
where the solution steepens at the shock. gamma >= 7 is rejected.

    scripts/validation/sedov_exact.py [--gamma 1.6666666666666667] [--energy 1] [--time 0.05]
"""

from __future__ import annotations

import argparse
import math
from functools import lru_cache

import numpy as np
from scipy.interpolate import PchipInterpolator

DIM = 3  # spherical
DELTA = 2.0 / (DIM + 2)  # R ~ t^delta for a uniform medium
W_MIN = 1e-10  # stop the integration at gamma V - 1 = W_MIN (then asymptotics)
N_TABLE = 4000  # table points (the quadrature uses twice as many intervals)


def _check_gamma(gamma: float) -> None:
    if not 1.0 < gamma < 7.0:
        raise ValueError(f"gamma must satisfy 1 < gamma < 7 (got {gamma})")


def _z_of_v(v, gamma):
    """Energy first integral Z(V) (Sedov 1959; Landau & Lifshitz section 106)."""
    return gamma * (gamma - 1.0) * (1.0 - v) * v * v / (2.0 * (gamma * v - 1.0))


def _derivatives(v: float, z: float, gamma: float) -> tuple[float, float]:
    """(dV/dln lambda, dln G/dln lambda) from the similarity ODEs.

    Continuity:  (V - 1) G'/G + V' + j V = 0
    Momentum:    (V - 1) V' + (Z G'/G + Z')/gamma = V/delta - V^2 - 2 Z/gamma
    Entropy:     (V - 1) (Z'/Z + (1 - gamma) G'/G) = 2/delta - 2 V
    (' = d/d ln lambda, j = 3). Eliminating V' and Z' gives G'/G.
    """
    num = (v / DELTA - v * v - 2.0 * z / gamma + DIM * v * (v - 1.0)
           - (z / gamma) * (2.0 / DELTA - 2.0 * v) / (v - 1.0))
    g = num / (z - (v - 1.0) ** 2)
    return -DIM * v - (v - 1.0) * g, g


def _cumulative_simpson(f: np.ndarray, h: float) -> np.ndarray:
    """Cumulative integral of samples f (odd length, spacing h) by Simpson's
    rule, at the even-indexed points (the first value is 0)."""
    pairs = h / 3.0 * (f[0:-2:2] + 4.0 * f[1:-1:2] + f[2::2])
    return np.concatenate(([0.0], np.cumsum(pairs)))


@lru_cache(maxsize=16)
def _table(gamma: float):
    """Tabulate the similarity solution once per gamma.

    With Z = Z(V) known, d ln lambda/ds and d ln G/ds depend on s alone, so
    they are plain quadratures (Simpson's rule on a uniform grid in s, from
    the shock at s = ln((gamma-1)/(gamma+1)) inwards).

    Returns (interpolators of ln G, V and ln P~ against ln lambda, the
    innermost table point, and the dimensionless energy integral I), where
    P~ = G Z lambda^2 so that p = rho0 delta^2 (R/t)^2 P~ / gamma.
    """
    _check_gamma(gamma)
    s = np.linspace(math.log((gamma - 1.0) / (gamma + 1.0)),
                    math.log(W_MIN * (gamma - 1.0) / (gamma + 1.0)), 2 * N_TABLE + 1)
    w = np.exp(s)  # gamma V - 1
    v_all = (1.0 + w) / gamma
    v_dot, g_dot = _derivatives(v_all, _z_of_v(v_all, gamma), gamma)
    dlnlam = (w / gamma) / v_dot  # dV/ds = w/gamma
    h = s[1] - s[0]
    ln_lam = _cumulative_simpson(dlnlam, h)
    ln_g = math.log((gamma + 1.0) / (gamma - 1.0)) + _cumulative_simpson(g_dot * dlnlam, h)
    v = v_all[::2]
    z = _z_of_v(v, gamma)
    ln_p = ln_g + np.log(z) + 2.0 * ln_lam

    # I = int G (V^2/2 + Z/(gamma (gamma-1))) lambda^4 d lambda over the table
    # (Simpson in s on the table points, from lambda = 1 inwards, hence the sign) ...
    lam, g = np.exp(ln_lam), np.exp(ln_g)
    integrand = g * (0.5 * v * v + z / (gamma * (gamma - 1.0))) * lam ** (DIM + 2) * dlnlam[::2]
    integral = -_cumulative_simpson(integrand, 2.0 * h)[-1]
    # ... plus the part inside lambda_min from the central asymptotics:
    # constant P~, G ~ lambda^(3/(gamma-1)), V = 1/gamma.
    lam_min, g_min, p_min = lam[-1], g[-1], math.exp(ln_p[-1])
    power = DIM / (gamma - 1.0)
    integral += (p_min / (gamma * (gamma - 1.0)) * lam_min ** DIM / DIM
                 + 0.5 * g_min * v[-1] ** 2 * lam_min ** (DIM + 2) / (DIM + 2 + power))

    x = ln_lam[::-1]  # increasing
    interp = (PchipInterpolator(x, ln_g[::-1]), PchipInterpolator(x, v[::-1]),
              PchipInterpolator(x, ln_p[::-1]))
    inner = (ln_lam[-1], ln_g[-1], v[-1], ln_p[-1])
    return interp, inner, integral


def energy_integral(gamma: float = 5.0 / 3.0) -> float:
    """I = int_0^1 G (V^2/2 + Z/(gamma (gamma-1))) lambda^4 d lambda."""
    return _table(float(gamma))[2]


def xi(gamma: float = 5.0 / 3.0) -> float:
    """Energy constant xi of R = xi (E t^2/rho0)^(1/5): xi = (4 pi delta^2 I)^(-1/5)."""
    return (4.0 * math.pi * DELTA ** 2 * energy_integral(gamma)) ** (-1.0 / (DIM + 2))


def shock_radius(E: float, t: float, rho0: float = 1.0, gamma: float = 5.0 / 3.0) -> float:
    """R(t) = xi(gamma) (E t^2 / rho0)^(1/5)."""
    return xi(gamma) * (E * t * t / rho0) ** (1.0 / (DIM + 2))


def similarity(lam, gamma: float = 5.0 / 3.0):
    """Dimensionless profiles (G, V, P~) at lambda = r/R in [0, 1] (array).

    rho = rho0 G, v = delta (r/t) V, p = rho0 delta^2 (R/t)^2 P~ / gamma.
    """
    (f_g, f_v, f_p), (ln_lam0, ln_g0, v0, ln_p0), _ = _table(float(gamma))
    lam = np.asarray(lam, dtype=float)
    g, v, p = np.zeros_like(lam), np.full_like(lam, 1.0 / gamma), np.zeros_like(lam)
    pos = lam > 0.0
    ln_lam = np.log(lam[pos])
    core = ln_lam < ln_lam0
    ln_g = np.where(core, ln_g0 + DIM / (gamma - 1.0) * (ln_lam - ln_lam0), f_g(ln_lam))
    # gamma V - 1 ~ lambda^((2 gamma + 1)/(gamma - 1)) near the centre
    v_core = 1.0 / gamma + (v0 - 1.0 / gamma) * np.exp(
        (2.0 * gamma + 1.0) / (gamma - 1.0) * (ln_lam - ln_lam0))
    g[pos] = np.exp(ln_g)
    v[pos] = np.where(core, v_core, f_v(ln_lam))
    p[pos] = np.exp(np.where(core, ln_p0, f_p(ln_lam)))
    p[~pos] = math.exp(ln_p0)
    return g, v, p


def profile(r, E: float, t: float, rho0: float = 1.0, gamma: float = 5.0 / 3.0):
    """Exact (rho, u, p) at radii r (array) and time t > 0.

    u is the radial velocity. Outside the shock (r > R) the cold ambient
    medium is returned: rho0, 0, 0 (strong-shock limit).
    """
    if t <= 0.0:
        raise ValueError("t must be positive")
    r = np.asarray(r, dtype=float)
    big_r = shock_radius(E, t, rho0, gamma)
    lam = np.atleast_1d(np.abs(r) / big_r)
    rho = np.full_like(lam, rho0)
    u = np.zeros_like(lam)
    p = np.zeros_like(lam)
    inside = lam <= 1.0
    g, v, pt = similarity(lam[inside], gamma)
    rho[inside] = rho0 * g
    u[inside] = DELTA * lam[inside] * big_r / t * v
    p[inside] = rho0 * (DELTA * big_r / t) ** 2 * pt / gamma
    shape = np.shape(r)
    return rho.reshape(shape), u.reshape(shape), p.reshape(shape)


def main() -> None:
    ap = argparse.ArgumentParser(description="Sedov-Taylor blast: xi and shock radius.")
    ap.add_argument("--gamma", type=float, default=5.0 / 3.0)
    ap.add_argument("--energy", type=float, default=1.0)
    ap.add_argument("--density", type=float, default=1.0)
    ap.add_argument("--time", type=float, default=0.05)
    args = ap.parse_args()
    big_r = shock_radius(args.energy, args.time, args.density, args.gamma)
    rho, u, p = profile(np.array([0.0, 0.5, 0.9, 1.0]) * big_r, args.energy, args.time,
                        args.density, args.gamma)
    print(f"gamma = {args.gamma:.6g}: xi = {xi(args.gamma):.6f}, "
          f"R(t = {args.time:g}) = {big_r:.6f}")
    for lam, a, b, c in zip((0.0, 0.5, 0.9, 1.0), rho, u, p):
        print(f"  r/R = {lam:4.2f}: rho = {a:.6g}, u = {b:.6g}, p = {c:.6g}")
