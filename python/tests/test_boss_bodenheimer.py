"""The Boss & Bodenheimer (1979) rotating cloud, Burkert & Bodenheimer (1993)
variant (problems/boss_bodenheimer.toml): what `consph check` says about
the units chosen from the cloud and the Jeans resolution, and the initial
state of a 4000-particle run (time.end = 0): the count, the point symmetry
of the twins (IDs 2k-1 and 2k), the density in the inner half, the m = 2
perturbation in the masses and the density, and the solid-body rotation.
A few seconds on 2 cores."""

from __future__ import annotations

import re

import h5py
import numpy as np
import pytest

from consph import tools as ct

SCENE = ct.REPO / "problems" / "boss_bodenheimer.toml"
N_SMALL = 4000
G_CGS = 6.67430e-8
#: The scene's cloud and gas, cgs.
M_G, R_CM, OMEGA_CGS, C0_CGS, RHO_CRIT_CGS = 1.989e33, 5e16, 7.2e-13, 1.66e4, 5e-14


def check_output(overrides=None) -> str:
    argv = [str(ct.find_binary()), "check", str(SCENE)] + ct.set_args(overrides)
    proc = ct.call(argv, timeout=60)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


def number_after(text: str, label: str) -> float:
    """The first number after *label* in *text*."""
    m = re.search(re.escape(label) + r"\s*([-+0-9.eE]+)", text)
    assert m, f"no {label!r} in:\n{text}"
    return float(m.group(1))


def jeans_mass_cgs() -> float:
    return np.pi ** 2.5 / 6 * C0_CGS ** 3 / (G_CGS ** 1.5 * RHO_CRIT_CGS ** 0.5)


def test_check_chooses_units_from_the_cloud():
    out = check_output()
    assert "chosen from the cloud: length R, mass M, G = 1" in out
    units = re.search(r"units\s+length (\S+) cm, mass (\S+) g, time (\S+) s", out)
    assert units, out
    length, mass, time = map(float, units.groups())
    assert length == R_CM and mass == M_G
    assert time == pytest.approx(np.sqrt(R_CM ** 3 / (G_CGS * M_G)), rel=1e-6)
    # rho0 = 3/(4 pi) = 3.80e-18 g/cm3, t_ff = pi/sqrt(8) = 1.0778e12 s.
    assert number_after(out, "ρ0 = 3M/(4πR³) =") == pytest.approx(3 / (4 * np.pi), rel=1e-5)
    assert number_after(out, "t_ff = √(3π/(32 G ρ0)) =") == pytest.approx(
        np.pi / np.sqrt(8), rel=1e-5)
    assert number_after(out, "Ω =") == pytest.approx(OMEGA_CGS * time, rel=1e-5)
    # Burkert & Bodenheimer's energy ratios.
    assert number_after(out, "Ω² R³/(3 G M) =") == pytest.approx(0.16, abs=0.005)
    assert number_after(out, "5 c0² R/(2 G M) =") == pytest.approx(0.26, abs=0.005)


def test_check_reports_the_jeans_resolution():
    out = check_output()
    jeans = [line for line in out.splitlines()
             if line.startswith(("jeans", "warning")) or "M_res" in line]
    assert jeans, out
    text = "\n".join(jeans)
    # M_J(rho_crit) = 3.459e30 g, printed in code units, g and M_sun.
    m_j = re.search(r"M_J\(ρ_crit\) = .* = (\S+) = (\S+) g", text)
    assert m_j, text
    assert float(m_j.group(2)) == pytest.approx(jeans_mass_cgs(), rel=1e-3)
    assert float(m_j.group(1)) == pytest.approx(jeans_mass_cgs() / M_G, rel=1e-3)
    # M_res = n m (issue 7's convention), n = 85, m = M/50000: 0.978 M_J,
    # resolved at the scene's N.
    m_res = re.search(r"M_res = (\S+) = (\S+) g", text)
    assert m_res, text
    want = 85 * M_G / 50000
    assert float(m_res.group(2)) == pytest.approx(want, rel=1e-3)
    assert "≤ 1: the Jeans mass at ρ_crit is resolved" in out
    assert not any(line.startswith("warning") for line in out.splitlines())
    # 20000 particles (n = 64, the floor): warned, with the N that resolves
    # it; above the floor n ∝ N^0.5, so N = 50000 (85 m_50k / M_J)^2.
    out = check_output({"initial_conditions.n_particles": 20000})
    ratio = want / jeans_mass_cgs()
    warning = re.search(r"warning\s+M_res / M_J = (\S+) > 1.*N ≥ (\d+) particles", out)
    assert warning, out
    assert float(warning.group(1)) == pytest.approx(64 * M_G / 20000 / jeans_mass_cgs(),
                                                    abs=2e-3)
    n_needed = int(warning.group(2))
    assert n_needed % 2 == 0
    assert n_needed == pytest.approx(50000 * ratio ** 2, rel=1e-3)


def test_odd_particle_numbers_are_refused():
    argv = [str(ct.find_binary()), "check", str(SCENE)] + ct.set_args(
        {"initial_conditions.n_particles": N_SMALL + 1})
    proc = ct.call(argv, timeout=60)
    assert proc.returncode != 0
    assert "initial_conditions.n_particles = 4001" in proc.stderr
    assert "must be even" in proc.stderr


@pytest.fixture(scope="module")
def initial_state(tmp_path_factory):
    out = tmp_path_factory.mktemp("boss_bodenheimer")
    ct.run(SCENE, out, {"initial_conditions.n_particles": N_SMALL, "time.end": 0},
           threads=2, timeout=120)
    path = out / "snapshot_0000.hdf5"
    with h5py.File(path, "r") as f:
        units = {k: float(np.asarray(v)) for k, v in f["Units"].attrs.items()
                 if k.startswith("Unit") and "_in_" in k}
    snap = ct.read_by_id(path, ["Coordinates", "Velocities", "Masses", "Density"])
    return snap, units


def test_initial_state_is_point_symmetric(initial_state):
    snap, _ = initial_state
    ids, x, v, m = (snap[k] for k in ("ParticleIDs", "Coordinates", "Velocities", "Masses"))
    assert len(ids) == N_SMALL
    assert np.array_equal(ids, np.arange(1, N_SMALL + 1))
    # IDs 2k-1 and 2k are twins, bit for bit.
    assert np.array_equal(x[1::2], -x[0::2])
    assert np.array_equal(v[1::2], -v[0::2])
    assert np.array_equal(m[1::2], m[0::2])
    assert np.all(np.linalg.norm(x, axis=1) < 1.0)
    assert m.sum() == pytest.approx(1.0, rel=1e-12)
    assert np.abs((m[:, None] * x).sum(axis=0)).max() < 1e-15
    assert np.abs((m[:, None] * v).sum(axis=0)).max() < 1e-15


def test_density_is_rho0_in_the_inner_half(initial_state):
    snap, units = initial_state
    x, rho = snap["Coordinates"], snap["Density"]
    r = np.linalg.norm(x, axis=1)
    rho0 = 3 / (4 * np.pi)
    assert rho0 * units["UnitMass_in_g"] / units["UnitLength_in_cm"] ** 3 == pytest.approx(
        3.7987e-18, rel=1e-4)
    inner = rho[r < 0.5] / rho0
    assert np.median(inner) == pytest.approx(1.0, abs=0.1), np.median(inner)


def test_m2_perturbation_in_masses_and_density(initial_state):
    snap, _ = initial_state
    x, m, rho = snap["Coordinates"], snap["Masses"], snap["Density"]
    cos2 = np.cos(2 * np.arctan2(x[:, 1], x[:, 0]))
    y = m / m.mean() - 1
    assert np.sum(y * cos2) / np.sum(cos2 ** 2) == pytest.approx(0.1, abs=0.01)
    # The SPH density carries it too, smoothed over a kernel (H ≈ 0.25 R):
    # away from the axis and the surface nearly in full.
    cyl, r = np.hypot(x[:, 0], x[:, 1]), np.linalg.norm(x, axis=1)
    band = (cyl > 0.3) & (cyl < 0.6) & (r < 0.75)
    y = rho[band] / (3 / (4 * np.pi)) - 1
    a = np.sum(y * cos2[band]) / np.sum(cos2[band] ** 2)
    assert a == pytest.approx(0.1, abs=0.02), a


def test_solid_body_rotation(initial_state):
    snap, units = initial_state
    x, v, m = snap["Coordinates"], snap["Velocities"], snap["Masses"]
    omega = OMEGA_CGS * units["UnitTime_in_s"]
    want = np.stack([-omega * x[:, 1], omega * x[:, 0], np.zeros(len(x))], axis=1)
    assert np.abs(v - want).max() <= 1e-14 * omega
    lz = np.sum(m * (x[:, 0] * v[:, 1] - x[:, 1] * v[:, 0]))
    assert lz == pytest.approx(0.4 * omega, rel=0.01)
