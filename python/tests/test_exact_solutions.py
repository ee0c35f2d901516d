"""Tests of the analytic reference solutions (no binary needed).

- scripts/validation/riemann_exact.py: star states against Toro (2009) table 4.3, the
  wave speeds of Toro's test 1, the
  gamma = 5/3 Sod tube, far-field states, the rarefaction fan, and the
  Rankine-Hugoniot conditions across the shock;
- scripts/validation/sedov_exact.py: xi(gamma), the strong-shock jump at r = R, energy
  conservation of the profile, and the closed-form solution of Landau &
  Lifshitz (section 106);
- scripts/validation/validate_sod.py and validate_sedov.py on synthetic snapshots whose
  particles sit exactly on the exact solutions.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import h5py
import numpy as np
import pytest

from consph import tools as ct
from consph.exact import riemann as rx
from consph.exact import sedov as sx
from consph.validation import sedov as validate_sedov
from consph.validation import sod as validate_sod

SOD_LEFT, SOD_RIGHT = (1.0, 0.0, 1.0), (0.125, 0.0, 0.1)
GAMMA = 5.0 / 3.0
#: The command line of the Sod validation (a thin entry point of consph.validation.sod).
VALIDATE_SOD = ct.REPO / "scripts" / "validation" / "validate_sod.py"


# ----------------------------------------------------------------- Riemann --

def test_sod_star_state_gamma_5_3():
    p_star, u_star = rx.star_state(*SOD_LEFT, *SOD_RIGHT, GAMMA)
    assert p_star == pytest.approx(0.2930, abs=2e-3)
    assert u_star == pytest.approx(0.8412, abs=2e-3)
    # the Newton root: both sides agree on u* (Toro eqs. 4.5-4.9)
    f_l, _ = rx._f_k(p_star, SOD_LEFT[0], SOD_LEFT[2], GAMMA)
    f_r, _ = rx._f_k(p_star, SOD_RIGHT[0], SOD_RIGHT[2], GAMMA)
    assert SOD_LEFT[1] - f_l == pytest.approx(SOD_RIGHT[1] + f_r, abs=1e-12)


#: Toro (2009) table 4.1 (data, gamma = 1.4) and table 4.3 (the exact star
#: region: p*, u*, rho*_L, rho*_R), tests 1-5.
TORO = [
    ((1.0, 0.0, 1.0), (0.125, 0.0, 0.1), 0.30313, 0.92745, 0.42632, 0.26557),  # 1 (Sod)
    ((1.0, -2.0, 0.4), (1.0, 2.0, 0.4), 0.00189, 0.0, 0.02185, 0.02185),  # 2 (123)
    ((1.0, 0.0, 1000.0), (1.0, 0.0, 0.01), 460.894, 19.5975, 0.57506, 5.99924),  # 3
    ((1.0, 0.0, 0.01), (1.0, 0.0, 100.0), 46.0950, -6.19633, 5.99242, 0.57511),  # 4
    ((5.99924, 19.5975, 460.894), (5.99242, -6.19633, 46.0950),
     1691.64, 8.68975, 14.2823, 31.0426),  # 5
]


@pytest.mark.parametrize("left, right, p_ref, u_ref, rho_l_ref, rho_r_ref", TORO)
def test_toro_table_4_3(left, right, p_ref, u_ref, rho_l_ref, rho_r_ref):
    """The table's values carry five or six significant digits."""
    p_star, u_star = rx.star_state(*left, *right, 1.4)
    rho_sl, rho_sr = rx.star_densities(left, right, 1.4)
    assert p_star == pytest.approx(p_ref, rel=1e-4, abs=1e-5)
    assert u_star == pytest.approx(u_ref, rel=1e-4, abs=1e-5)
    assert rho_sl == pytest.approx(rho_l_ref, rel=1e-4)
    assert rho_sr == pytest.approx(rho_r_ref, rel=1e-4)


def test_toro_test_1_wave_speeds():
    """Toro test 1's waves from the table's star state alone: the shock
    speed from mass conservation across it, S = rho*_R u* / (rho*_R - rho_R)
    (Toro eq. 3.59 with u_R = 0), the head u_L - a_L and the tail
    u* - sqrt(gamma p* / rho*_L) of the rarefaction (Toro eq. 4.55)."""
    left, right, p_ref, u_ref, rho_l_ref, rho_r_ref = TORO[0]
    w = rx.wave_positions(1.0, 0.0, left, right, 1.4)
    assert w["shock"] == pytest.approx(rho_r_ref * u_ref / (rho_r_ref - right[0]), rel=2e-4)
    assert w["shock"] == pytest.approx(1.75216, rel=1e-5)
    assert w["rarefaction_head"] == pytest.approx(-math.sqrt(1.4), rel=1e-12)
    assert w["rarefaction_tail"] == pytest.approx(u_ref - math.sqrt(1.4 * p_ref / rho_l_ref),
                                                  rel=1e-3)
    assert w["contact"] == pytest.approx(u_ref, rel=1e-5)


def test_vacuum_and_non_sod_configurations_are_rejected():
    with pytest.raises(ValueError):
        rx.star_state(1.0, -20.0, 0.4, 1.0, 20.0, 0.4, 1.4)
    with pytest.raises(ValueError):  # mirrored Sod: shock to the left
        rx.wave_positions(0.2, 1.0, SOD_RIGHT, SOD_LEFT, GAMMA)


def test_far_field_states():
    rho, u, p = rx.sample(np.array([0.0, 0.5, 1.5, 2.0]), 0.2, 1.0, SOD_LEFT, SOD_RIGHT, GAMMA)
    np.testing.assert_array_equal(rho, [1.0, 1.0, 0.125, 0.125])
    np.testing.assert_array_equal(u, [0.0, 0.0, 0.0, 0.0])
    np.testing.assert_array_equal(p, [1.0, 1.0, 0.1, 0.1])


def test_rarefaction_fan_is_monotone_and_continuous():
    t, x0 = 0.2, 1.0
    w = rx.wave_positions(t, x0, SOD_LEFT, SOD_RIGHT, GAMMA)
    x = np.linspace(w["rarefaction_head"], w["rarefaction_tail"], 501)[1:-1]
    rho, u, p = rx.sample(x, t, x0, SOD_LEFT, SOD_RIGHT, GAMMA)
    assert np.all(np.diff(rho) < 0) and np.all(np.diff(p) < 0) and np.all(np.diff(u) > 0)
    p_star, u_star = rx.star_state(*SOD_LEFT, *SOD_RIGHT, GAMMA)
    rho_sl, _ = rx.star_densities(SOD_LEFT, SOD_RIGHT, GAMMA)
    eps = 1e-9
    edges = np.array([w["rarefaction_head"] + eps, w["rarefaction_tail"] - eps])
    rho_e, u_e, p_e = rx.sample(edges, t, x0, SOD_LEFT, SOD_RIGHT, GAMMA)
    np.testing.assert_allclose(rho_e, [1.0, rho_sl], atol=1e-6)
    np.testing.assert_allclose(u_e, [0.0, u_star], atol=1e-6)
    np.testing.assert_allclose(p_e, [1.0, p_star], atol=1e-6)
    # the fan is isentropic: p / rho^gamma = p_L / rho_L^gamma
    np.testing.assert_allclose(p / rho ** GAMMA, 1.0, rtol=1e-12)


@pytest.mark.parametrize("gamma", [1.4, GAMMA])
def test_rankine_hugoniot_across_the_shock(gamma):
    t, x0 = 0.2, 1.0
    w = rx.wave_positions(t, x0, SOD_LEFT, SOD_RIGHT, gamma)
    s = (w["shock"] - x0) / t
    eps = 1e-9
    (rho1, rho2), (u1, u2), (p1, p2) = rx.sample(
        np.array([w["shock"] - eps, w["shock"] + eps]), t, x0, SOD_LEFT, SOD_RIGHT, gamma)
    assert (rho1, u1, p1) == pytest.approx((rx.star_densities(SOD_LEFT, SOD_RIGHT, gamma)[1],
                                            *rx.star_state(*SOD_LEFT, *SOD_RIGHT, gamma)[::-1]))
    assert (rho2, u2, p2) == SOD_RIGHT
    # mass, momentum and energy fluxes in the shock frame
    m1, m2 = rho1 * (u1 - s), rho2 * (u2 - s)
    assert m1 == pytest.approx(m2, rel=1e-10)
    assert m1 * (u1 - s) + p1 == pytest.approx(m2 * (u2 - s) + p2, rel=1e-10)

    def enthalpy_flux(rho, u, p):
        return (0.5 * (u - s) ** 2 + gamma / (gamma - 1.0) * p / rho)

    assert enthalpy_flux(rho1, u1, p1) == pytest.approx(enthalpy_flux(rho2, u2, p2), rel=1e-10)


# ------------------------------------------------------------------- Sedov --

def test_sedov_xi():
    """R = xi (E t^2/rho0)^(1/5) = (E t^2/(alpha rho0))^(1/5): Kamm & Timmes
    (2007) give alpha = 0.851072 for gamma = 1.4 in 3D (their standard
    case: E = 0.851072 puts the shock at r = 1 at t = 1); Sedov (1959) and
    Landau & Lifshitz (section 106) xi = 1.033 (gamma = 1.4) and 1.152
    (gamma = 5/3)."""
    assert sx.xi(1.4) == pytest.approx(0.851072 ** -0.2, rel=2e-6)
    assert sx.xi(1.4) == pytest.approx(1.033, abs=5e-4)
    assert sx.xi(GAMMA) == pytest.approx(1.152, abs=5e-4)
    assert sx.energy_integral(1.4) == pytest.approx(0.851072 / (4.0 * math.pi * 0.16),
                                                    rel=1e-5)
    assert sx.shock_radius(2.0, 0.1, 3.0, 1.4) == pytest.approx(
        sx.xi(1.4) * (2.0 * 0.01 / 3.0) ** 0.2)


@pytest.mark.parametrize("gamma", [1.4, GAMMA, 2.0])
def test_sedov_strong_shock_jump(gamma):
    energy, t, rho0 = 2.0, 0.05, 0.7
    big_r = sx.shock_radius(energy, t, rho0, gamma)
    speed = 0.4 * big_r / t  # dR/dt
    rho, u, p = sx.profile(np.array([big_r, big_r * (1 + 1e-9)]), energy, t, rho0, gamma)
    assert rho[0] == pytest.approx(rho0 * (gamma + 1.0) / (gamma - 1.0), rel=1e-9)
    assert u[0] == pytest.approx(2.0 / (gamma + 1.0) * speed, rel=1e-9)
    assert p[0] == pytest.approx(2.0 / (gamma + 1.0) * rho0 * speed ** 2, rel=1e-9)
    assert (rho[1], u[1], p[1]) == (rho0, 0.0, 0.0)


@pytest.mark.parametrize("gamma", [1.4, GAMMA])
def test_sedov_profile_holds_the_blast_energy(gamma):
    energy, t, rho0 = 1.5, 0.02, 1.3
    r = np.linspace(0.0, sx.shock_radius(energy, t, rho0, gamma), 200001)
    rho, u, p = sx.profile(r, energy, t, rho0, gamma)
    density = 0.5 * rho * u * u + p / (gamma - 1.0)
    assert np.trapezoid(4.0 * np.pi * r * r * density, r) == pytest.approx(energy, rel=1e-2)


@pytest.mark.parametrize("gamma", [1.4, GAMMA])
def test_sedov_matches_closed_form(gamma):
    """Landau & Lifshitz (section 106) parametric solution in V."""
    g = gamma
    v = np.linspace(1.0 / g + 1e-4, 2.0 / (g + 1.0), 200)
    n1 = -(13 * g * g - 7 * g + 12) / ((3 * g - 1) * (2 * g + 1))
    n2 = 5 * (g - 1) / (2 * g + 1)
    n3 = 3 / (2 * g + 1)
    n4 = -n1 / (2 - g)
    n5 = -2 / (2 - g)
    a = (g + 1) / (7 - g) * (5 - (3 * g - 1) * v)
    b = (g + 1) / (g - 1) * (g * v - 1)
    lam = (((g + 1) / 2 * v) ** -2 * a ** n1 * b ** n2) ** 0.2
    big_g = (g + 1) / (g - 1) * b ** n3 * a ** n4 * ((g + 1) / (g - 1) * (1 - v)) ** n5
    g_num, v_num, _ = sx.similarity(lam, gamma)
    np.testing.assert_allclose(g_num, big_g, rtol=1e-7)
    np.testing.assert_allclose(v_num, v, rtol=1e-7)


# ------------------------------------------------------ synthetic snapshots --

def _write_snapshot(path, time, box, params, fields):
    with h5py.File(path, "w") as f:
        f.create_group("Header").attrs.update({"Time": time, "BoxSize": box})
        f.create_group("Parameters").attrs.update(params)
        g = f.create_group("PartType0")
        n = len(fields["Density"])
        for name, value in fields.items():
            g[name] = value
        g["Masses"] = np.ones(n)
        g["ParticleIDs"] = np.arange(n, dtype=np.uint64)


def _sod_snapshot(path, n=20000, t=0.2, h=0.01):
    """Equal-mass particles along x at the exact solution of the main tube."""
    rng = np.random.default_rng(1)
    xg = np.linspace(0.0, 2.0, 200001)
    rho_g, _, _ = rx.sample(xg, t, 1.0, SOD_LEFT, SOD_RIGHT, GAMMA)
    mass = np.concatenate(([0.0], np.cumsum(0.5 * (rho_g[1:] + rho_g[:-1]) * np.diff(xg))))
    x = np.interp((np.arange(n) + 0.5) / n * mass[-1], mass, xg)
    rho, u, p = rx.sample(x, t, 1.0, SOD_LEFT, SOD_RIGHT, GAMMA)
    zeros = np.zeros(n)
    _write_snapshot(path, t, np.array([2.0, 0.5, 0.5]), {"eos.gamma": repr(GAMMA)}, {
        "Coordinates": np.column_stack([x, rng.uniform(0, 0.5, n), rng.uniform(0, 0.5, n)]),
        "Velocities": np.column_stack([u, zeros, zeros]),
        "Density": rho, "Pressure": p, "InternalEnergy": p / ((GAMMA - 1.0) * rho),
        "SmoothingLength": np.full(n, h)})


def test_validate_sod_on_the_exact_solution(tmp_path):
    path = tmp_path / "sod.hdf5"
    _sod_snapshot(path)
    result = validate_sod.analyse(path)
    assert result["time"] == 0.2 and result["gamma"] == pytest.approx(GAMMA)
    assert result["L1"] < 0.01
    for name, feat in result["features"].items():
        assert abs(feat["offset_in_h"]) <= 1.0, (name, feat)
    plateau = result["plateau"]
    assert plateau["u_rel"] == pytest.approx(0.0, abs=1e-12)
    assert plateau["p_rel"] == pytest.approx(0.0, abs=1e-12)


def test_validate_sod_cli_prints_json_last(tmp_path):
    path = tmp_path / "sod.hdf5"
    _sod_snapshot(path, n=4000, h=0.02)
    out = subprocess.run([sys.executable, str(VALIDATE_SOD), str(path), "--json"],
                         capture_output=True, text=True, check=True, timeout=120).stdout
    assert "within one smoothing length: yes" in out
    result = json.loads(out.strip().splitlines()[-1])
    assert set(result) >= {"L1", "time", "features", "plateau"}
    assert set(result["features"]) == {"shock", "contact", "rarefaction_head"}
    for feat in result["features"].values():
        assert set(feat) >= {"measured", "exact", "h", "offset_in_h"}
    assert set(result["plateau"]) == {"u_median", "u_exact", "p_median", "p_exact",
                                      "u_rel", "p_rel"}


def test_validate_sedov_on_the_exact_solution(tmp_path):
    """Shells of 100 directions (Fibonacci sphere) every 0.001 in r."""
    energy, t, rho0 = 1.0, 0.035, 1.0
    k = np.arange(100) + 0.5
    theta, phi = np.arccos(1.0 - 2.0 * k / len(k)), math.pi * (1.0 + math.sqrt(5.0)) * k
    dirs = np.column_stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi),
                            np.cos(theta)])
    radii = (np.arange(500) + 0.5) * 1e-3
    r = np.repeat(radii, len(dirs))
    offsets = r[:, None] * np.tile(dirs, (len(radii), 1))
    rho, u, p = sx.profile(r, energy, t, rho0, GAMMA)
    _write_snapshot(path := tmp_path / "sedov.hdf5", t, 1.0,
                    {"eos.gamma": GAMMA, "initial_conditions.blast_energy": np.bytes_(b"1.0"),
                     "initial_conditions.density": "1.0"}, {
                        "Coordinates": 0.5 + offsets,
                        "Velocities": offsets / r[:, None] * u[:, None],
                        "Density": rho, "Pressure": p,
                        "InternalEnergy": p / ((GAMMA - 1.0) * rho),
                        "SmoothingLength": np.full(len(r), 0.004)})
    result = validate_sedov.analyse(path)
    assert result["R_exact"] == pytest.approx(sx.shock_radius(energy, t, rho0, GAMMA))
    assert abs(result["R_rel_error"]) < 0.02
    assert result["peak_radius"] == pytest.approx(result["R_exact"], abs=0.005)
    assert 3.5 < result["peak_compression"] <= 4.0 + 1e-9
    assert result["peak_particle_compression"] == pytest.approx(4.0, abs=0.2)


def test_validate_sod_wave_speeds_on_the_exact_solution(tmp_path):
    """Two snapshots on the exact solution: the four waves' speeds from
    their measured positions, and the plateau densities."""
    early, late = tmp_path / "a.hdf5", tmp_path / "b.hdf5"
    _sod_snapshot(early, t=0.1)
    _sod_snapshot(late, t=0.2)
    a, b = validate_sod.analyse(early), validate_sod.analyse(late)
    speeds = validate_sod.wave_speeds(a, b)
    p_star, u_star = rx.star_state(*SOD_LEFT, *SOD_RIGHT, GAMMA)
    rho_sl, _ = rx.star_densities(SOD_LEFT, SOD_RIGHT, GAMMA)
    a_l = math.sqrt(GAMMA)
    exact = {"rarefaction_head": -a_l, "contact": u_star}
    for name, value in exact.items():
        assert speeds[name]["exact"] == pytest.approx(value, rel=1e-9)
    # the tail's level in the fan: at rho*_L exactly, fan_speed is the tail u* - a*_L
    assert validate_sod.fan_speed(rho_sl, SOD_LEFT, GAMMA) == pytest.approx(
        u_star - math.sqrt(GAMMA * p_star / rho_sl), rel=1e-12)
    assert validate_sod.fan_speed(1.0, SOD_LEFT, GAMMA) == pytest.approx(-a_l, rel=1e-12)
    # bins of 0.005 (h/2): a position to about 0.003 in 0.1 of time
    for name, s in speeds.items():
        assert abs(s["measured"] - s["exact"]) <= 0.06, (name, s)
    for name, rel in b["densities"]["rel"].items():
        assert abs(rel) <= 1e-9, (name, rel)
