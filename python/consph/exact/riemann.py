"""Exact solution of the 1D Riemann problem for an ideal (gamma-law) gas.

Follows Toro, *Riemann Solvers and Numerical Methods for Fluid Dynamics*,
3rd ed. (Springer 2009), chapter 4:

- the star-region pressure p* is the root of the pressure function
  f(p) = f_L(p) + f_R(p) + (u_R - u_L) (eqs. 4.5-4.8), found by Newton-Raphson
  iteration (section 4.3.2, eq. 4.44) from the two-rarefaction guess (eq. 4.46)
  and stopped on the relative change of eq. 4.45;
- the star-region velocity is u* = (u_L + u_R)/2 + (f_R(p*) - f_L(p*))/2
  (eq. 4.9);
- the self-similar solution W(x/t) is sampled as in section 4.5 (eqs. 4.50-4.64).

Used by consph.validation.sod and python/tests/test_exact_solutions.py. Its command
line prints the star state and wave positions of the Sod tube::

    scripts/validation/riemann_exact.py [--gamma 1.6666666666666667] [--time 0.2]
"""

from __future__ import annotations

import argparse
import math

import numpy as np

TOLERANCE = 1e-12
MAX_ITERATIONS = 100


def sound_speed(rho: float, p: float, gamma: float) -> float:
    """a = sqrt(gamma p / rho) (Toro eq. 1.36 / 3.6)."""
    return math.sqrt(gamma * p / rho)


def _f_k(p: float, rho_k: float, p_k: float, gamma: float) -> tuple[float, float]:
    """f_K(p) and its derivative f_K'(p) for one side K (Toro eqs. 4.6, 4.7, 4.37).

    Shock branch (p > p_K): f_K = (p - p_K) sqrt(A_K / (p + B_K)) with
    A_K = 2 / ((gamma+1) rho_K) and B_K = (gamma-1)/(gamma+1) p_K.
    Rarefaction branch (p <= p_K): f_K = 2 a_K/(gamma-1) [(p/p_K)^((gamma-1)/(2 gamma)) - 1].
    """
    a_k = sound_speed(rho_k, p_k, gamma)
    if p > p_k:
        big_a = 2.0 / ((gamma + 1.0) * rho_k)
        big_b = (gamma - 1.0) / (gamma + 1.0) * p_k
        root = math.sqrt(big_a / (p + big_b))
        return (p - p_k) * root, root * (1.0 - 0.5 * (p - p_k) / (p + big_b))
    ratio = p / p_k
    f = 2.0 * a_k / (gamma - 1.0) * (ratio ** ((gamma - 1.0) / (2.0 * gamma)) - 1.0)
    df = ratio ** (-(gamma + 1.0) / (2.0 * gamma)) / (rho_k * a_k)
    return f, df


def star_state(rho_l: float, u_l: float, p_l: float,
               rho_r: float, u_r: float, p_r: float,
               gamma: float) -> tuple[float, float]:
    """Pressure and velocity (p*, u*) in the star region (Toro section 4.3).

    Raises ValueError when the data generate vacuum, i.e. when the
    pressure-positivity condition (Toro eq. 4.40),
    2 (a_L + a_R)/(gamma - 1) > u_R - u_L, fails.
    """
    if min(rho_l, p_l, rho_r, p_r) <= 0.0:
        raise ValueError("densities and pressures must be positive")
    a_l = sound_speed(rho_l, p_l, gamma)
    a_r = sound_speed(rho_r, p_r, gamma)
    du = u_r - u_l
    if 2.0 * (a_l + a_r) / (gamma - 1.0) <= du:
        raise ValueError("initial data generate vacuum (Toro eq. 4.40 fails)")

    # Two-rarefaction approximation as the initial guess (Toro eq. 4.46).
    z = (gamma - 1.0) / (2.0 * gamma)
    p = ((a_l + a_r - 0.5 * (gamma - 1.0) * du)
         / (a_l / p_l ** z + a_r / p_r ** z)) ** (1.0 / z)
    p = max(p, TOLERANCE)

    for _ in range(MAX_ITERATIONS):
        f_l, df_l = _f_k(p, rho_l, p_l, gamma)
        f_r, df_r = _f_k(p, rho_r, p_r, gamma)
        p_new = p - (f_l + f_r + du) / (df_l + df_r)  # Newton step (eq. 4.44)
        if p_new < 0.0:
            p_new = TOLERANCE
        change = 2.0 * abs(p_new - p) / (p_new + p)  # Toro eq. 4.45
        p = p_new
        if change < TOLERANCE:
            break
    else:
        raise RuntimeError("Newton iteration for p* did not converge")

    f_l, _ = _f_k(p, rho_l, p_l, gamma)
    f_r, _ = _f_k(p, rho_r, p_r, gamma)
    return p, 0.5 * (u_l + u_r) + 0.5 * (f_r - f_l)  # Toro eq. 4.9


def _star_density(rho_k: float, p_k: float, p_star: float, gamma: float) -> float:
    """Density next to the contact on side K: shock (Toro eqs. 4.50, 4.57)
    or rarefaction (isentropic, eqs. 4.53, 4.60)."""
    ratio = p_star / p_k
    if p_star > p_k:
        g = (gamma - 1.0) / (gamma + 1.0)
        return rho_k * (ratio + g) / (g * ratio + 1.0)
    return rho_k * ratio ** (1.0 / gamma)


def _shock_speed(u_k: float, a_k: float, p_k: float, p_star: float,
                 gamma: float, sign: float) -> float:
    """Shock speed S_K, sign = -1 on the left (Toro eq. 4.52), +1 on the right (eq. 4.59)."""
    q = math.sqrt((gamma + 1.0) / (2.0 * gamma) * p_star / p_k
                  + (gamma - 1.0) / (2.0 * gamma))
    return u_k + sign * a_k * q


def _sample_side(s: np.ndarray, rho_k: float, u_k: float, p_k: float,
                 p_star: float, u_star: float, gamma: float, sign: float):
    """Solution at speeds s = (x - x0)/t on the side K of the contact.

    sign = -1 for the left side, +1 for the right side (Toro section 4.5,
    figs. 4.14 and 4.15). Returns arrays (rho, u, p).
    """
    a_k = sound_speed(rho_k, p_k, gamma)
    rho_star = _star_density(rho_k, p_k, p_star, gamma)
    rho = np.full_like(s, rho_k)
    u = np.full_like(s, u_k)
    p = np.full_like(s, p_k)
    # "outside" means on the undisturbed side of the K-wave.
    if p_star > p_k:  # shock
        speed = _shock_speed(u_k, a_k, p_k, p_star, gamma, sign)
        inside = sign * (s - speed) < 0.0
        rho[inside], u[inside], p[inside] = rho_star, u_star, p_star
        return rho, u, p
    # rarefaction: head S_HK = u_K -+ a_K, tail S_TK = u* -+ a*_K (eqs. 4.55, 4.62)
    a_star = a_k * (p_star / p_k) ** ((gamma - 1.0) / (2.0 * gamma))  # eqs. 4.54, 4.61
    head = u_k + sign * a_k
    tail = u_star + sign * a_star
    star = sign * (s - tail) < 0.0
    rho[star], u[star], p[star] = rho_star, u_star, p_star
    fan = (sign * (s - head) < 0.0) & ~star
    # inside the fan (Toro eqs. 4.56 for the left, 4.63 for the right)
    c = 2.0 / (gamma + 1.0) - sign * (gamma - 1.0) / ((gamma + 1.0) * a_k) * (u_k - s[fan])
    rho[fan] = rho_k * c ** (2.0 / (gamma - 1.0))
    u[fan] = 2.0 / (gamma + 1.0) * (-sign * a_k + 0.5 * (gamma - 1.0) * u_k + s[fan])
    p[fan] = p_k * c ** (2.0 * gamma / (gamma - 1.0))
    return rho, u, p


def sample(x, t: float, x0: float, left, right, gamma: float):
    """Exact solution (rho, u, p) at positions x (array) and time t > 0.

    left, right: (rho, u, p) of the initial states on x < x0 and x > x0.
    The solution is a function of s = (x - x0)/t only (Toro eq. 4.1 ff.);
    points left of the contact (s <= u*) take the left-wave structure, the
    others the right-wave structure (Toro section 4.5).
    """
    if t <= 0.0:
        raise ValueError("t must be positive")
    x = np.asarray(x, dtype=float)
    rho_l, u_l, p_l = left
    rho_r, u_r, p_r = right
    p_star, u_star = star_state(rho_l, u_l, p_l, rho_r, u_r, p_r, gamma)
    s = np.atleast_1d((x - x0) / t)
    rho, u, p = np.empty_like(s), np.empty_like(s), np.empty_like(s)
    lhs = s <= u_star
    for mask, state, sign in ((lhs, left, -1.0), (~lhs, right, 1.0)):
        rho[mask], u[mask], p[mask] = _sample_side(
            s[mask], *state, p_star, u_star, gamma, sign)
    shape = np.shape(x)
    return rho.reshape(shape), u.reshape(shape), p.reshape(shape)


def wave_positions(t: float, x0: float, left, right, gamma: float) -> dict:
    """Positions at time t of the waves of a rarefaction-contact-shock solution.

    Keys: "rarefaction_head", "rarefaction_tail", "contact", "shock".
    Only the Sod-like configuration (left rarefaction, right shock, i.e.
    p* <= p_L and p* > p_R) is supported; anything else raises ValueError.
    """
    rho_l, u_l, p_l = left
    rho_r, u_r, p_r = right
    p_star, u_star = star_state(rho_l, u_l, p_l, rho_r, u_r, p_r, gamma)
    if not (p_star <= p_l and p_star > p_r):
        raise ValueError("wave_positions needs a left rarefaction and a right shock "
                         f"(got p* = {p_star:g}, p_L = {p_l:g}, p_R = {p_r:g})")
    a_l = sound_speed(rho_l, p_l, gamma)
    a_r = sound_speed(rho_r, p_r, gamma)
    a_star_l = a_l * (p_star / p_l) ** ((gamma - 1.0) / (2.0 * gamma))  # eq. 4.54
    return {
        "rarefaction_head": x0 + (u_l - a_l) * t,  # eq. 4.55
        "rarefaction_tail": x0 + (u_star - a_star_l) * t,  # eq. 4.55
        "contact": x0 + u_star * t,
        "shock": x0 + _shock_speed(u_r, a_r, p_r, p_star, gamma, 1.0) * t,  # eq. 4.59
    }


def star_densities(left, right, gamma: float) -> tuple[float, float]:
    """(rho*_L, rho*_R): densities either side of the contact (eqs. 4.50-4.60)."""
    p_star, _ = star_state(*left, *right, gamma)
    return (_star_density(left[0], left[2], p_star, gamma),
            _star_density(right[0], right[2], p_star, gamma))


def main() -> None:
    ap = argparse.ArgumentParser(description="Star state and waves of the Sod tube.")
    ap.add_argument("--gamma", type=float, default=5.0 / 3.0)
    ap.add_argument("--time", type=float, default=0.2)
    args = ap.parse_args()
    left, right = (1.0, 0.0, 1.0), (0.125, 0.0, 0.1)
    p_star, u_star = star_state(*left, *right, args.gamma)
    rho_sl, rho_sr = star_densities(left, right, args.gamma)
    print(f"gamma = {args.gamma:.6g}: p* = {p_star:.6f}, u* = {u_star:.6f}, "
          f"rho*_L = {rho_sl:.6f}, rho*_R = {rho_sr:.6f}")
    for name, x in wave_positions(args.time, 0.0, left, right, args.gamma).items():
        print(f"  {name:<17} x - x0 = {x:+.6f} at t = {args.time:g}")
