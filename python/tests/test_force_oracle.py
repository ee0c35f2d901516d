"""The SPH force loop against an independent numpy oracle (force_reference.py).

~1000 particles: half uniform in the unit box, half in a Gaussian clump
(sigma = 0.05), so that H varies by a factor of 14 (periodic) to 23 (open;
the Balsara factor spans 2e-4 to 0.97); random masses
(factor 3), velocities (a compression plus noise) and internal energies
(ideal gas, u > 0). The binary computes the initial state once
(no [time]) with `output.force_fields = true` and writes H, rho, Omega,
zeta, the Balsara factor, c, P, dv/dt (hydrodynamic) and du/dt; the oracle
takes H, rho, Omega, zeta and the Balsara factor from the snapshot and
recomputes everything else. Every particle must satisfy
|dv/dt - oracle| <= 1e-10 sum_b |a_ab| and the same for du/dt, where the
sum runs over the magnitudes of its pair terms (force_reference.py).

Largest relative difference measured per term (max over particles, kernels
and boxes of |Delta| / sum_b |pair term|; printed by every test, and as a
table at the end of the module):

    term                                      dv/dt     du/dt
    pressure + grad-h (all four kernels)      5.6e-16   1.2e-15
    + viscosity (no Balsara)                  6.1e-16   1.1e-15
    + Balsara factor                          5.6e-16   1.0e-15
    + conduction                              5.6e-16   1.2e-15
    + zeta (adaptive softening, open box)     1.4e-15   1.8e-15
    shepard / consistent_shepard              5.8e-16   8.1e-16
    cspm                                      1.2e-15   2.0e-15
    iad                                       1.4e-15   1.8e-15
    iad0                                      1.2e-15   1.8e-15
    fpm  (the b = a term included, issue 16)  2.4e-15   3.5e-15
    kgf                                       1.9e-15   1.7e-15
    msph                                      4.8e-14   2.1e-14
    fpm / kgf / msph before the loop had b = a: 0.34 / 0.30 / 0.37
    each scheme with half the particles
    falling back (lowered bound)              <= 2.1e-15  <= 2.3e-15
    the matrix schemes with adaptive softening, zeta with the plain
    gradient: as without it; before that fix of src/hydro/force/mod.rs,
    cspm 1.9, iad 1.2, iad0 1.6, fpm 1.4, kgf 1.1, msph 5.9 (dv/dt).
    inputs: Omega 1.1e-15, div v 3.7e-15, Balsara factor 3.2e-15.

The bound, 1e-10, is the one issue 16 sets: 2000 times the worst rounding
measured (MSPH, 4.8e-14, its kappa_1 up to 1e5) and far below the two
defects the oracle found (>= 0.2).
"""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest

from consph import tools as ct
import force_reference as fr
from snapshot_util import CONV, text

N = 1000
N_NEIGH = 100
GAMMA = 5.0 / 3.0
BOUND = 1e-10
KERNEL_NAMES = ["wendland_c2", "wendland_c4", "wendland_c6", "cubic_spline"]
BOXES = ["open", "periodic"]
#: The schemes that change only the densities (the plain loop with the
#: code's corrected rho), and those with a per-particle operator.
SHEPARD_SCHEMES = ["shepard", "consistent_shepard"]
MATRIX_SCHEMES = list(fr.MATRIX_SCHEMES)
#: A fallback decision closer than this (relative) to the bound is not
#: the oracle's to reproduce: the code's kappa and numpy's differ by rounding.
KAPPA_MARGIN = 1e-6

#: The physics switched on step by step; each adds one term to the last.
PHYSICS = {
    "pressure": {"viscosity.alpha": 0.0, "viscosity.alpha_min": 0.0,
                 "viscosity.balsara": False},
    "viscosity": {"viscosity.alpha": 1.0, "viscosity.balsara": False},
    "balsara": {"viscosity.alpha": 1.0, "viscosity.balsara": True},
    "conduction": {"viscosity.alpha": 1.0, "viscosity.balsara": True,
                   "viscosity.conductivity": 1.0},
}
GRAVITY = {"gravity.solver": "direct", "gravity.softening": "adaptive"}

#: name -> (max relative difference in dv/dt, in du/dt), for the table.
FIGURES: dict[str, tuple[float, float]] = {}


def write_ic(path: Path, seed: int, periodic: bool, u_range=(0.5, 1.5)) -> Path:
    """The clustered set described in the module doc, as an IC file."""
    rng = np.random.default_rng(seed)
    half = N // 2
    x = np.concatenate([rng.random((N - half, 3)),
                        0.5 + 0.05 * rng.standard_normal((half, 3))])
    if periodic:
        x %= 1.0
    v = -0.3 * (x - 0.5) + 0.3 * rng.standard_normal((N, 3))
    m = rng.uniform(0.5, 1.5, N) / N
    u = rng.uniform(*u_range, N)
    with h5py.File(path, "w") as f:
        h = f.create_group("Header")
        h.attrs["BoxSize"] = 1.0
        h.attrs["Periodic"] = int(periodic)
        g = f.create_group("PartType0")
        g["Coordinates"], g["Velocities"], g["Masses"] = x, v, m
        g["InternalEnergy"] = u
        g["ParticleIDs"] = np.arange(1, N + 1, dtype=np.uint64)
    return path


SCENE = """[scene]
name = "force_oracle"

[initial_conditions]
generator = "file"
file = "{ic}"
n_particles = {n}
boundary = "{boundary}"
{box}
[sph]
kernel = "wendland_c4"

[sph.neighbours]
n = {n_neigh}

[hydro]

[eos]
kind = "ideal"
gamma = {gamma!r}

[viscosity]
alpha = 1.0
beta = 3.0
balsara = true
conductivity = 0.0

[output]
force_fields = true
"""


@pytest.fixture(scope="module")
def ics(tmp_path_factory):
    """IC file per set: "open", "periodic", and "cold" (open, u ~ 0.01, so
    that the zeta term dominates the pressure)."""
    d = tmp_path_factory.mktemp("force_oracle_ic")
    return {"open": write_ic(d / "open.hdf5", 1, False),
            "periodic": write_ic(d / "periodic.hdf5", 2, True),
            "cold": write_ic(d / "cold.hdf5", 3, False, u_range=(0.005, 0.015))}


@pytest.fixture(scope="module", autouse=True)
def figure_table(request):
    """Prints the measured figures of the module's tests at its end."""
    yield
    reporter = request.config.pluginmanager.get_plugin("terminalreporter")
    if reporter is None or not FIGURES:
        return
    reporter.write_line("")
    reporter.write_line("force oracle: max |Δ| / Σ_b |pair term| per case (dv/dt, du/dt)")
    for name, (da, du) in sorted(FIGURES.items()):
        reporter.write_line(f"  {name:<48} {da:9.2e} {du:9.2e}")


@pytest.fixture(scope="module")
def run(ics, tmp_path_factory):
    """``run(ic, boundary, sets)``: the snapshot of `run_case`, each case run
    once per module (tests that compare the same run with different
    oracles share it)."""
    done: dict = {}

    def get(ic: str, boundary: str, sets: dict) -> dict:
        key = (ic, boundary, tuple(sorted(sets.items())))
        if key not in done:
            done[key] = run_case(tmp_path_factory.mktemp("case"), ics[ic], boundary, sets)
        return done[key]
    return get


def run_case(tmp_path: Path, ic: Path, boundary: str, sets: dict) -> dict:
    """Runs the initial state of *ic* with *sets*; returns the snapshot's
    datasets sorted by ID, the box side (periodic), the parameters and G."""
    scene = tmp_path / "scene.toml"
    box = "box_size = 1.0\n" if boundary == "periodic" else ""
    scene.write_text(SCENE.format(ic=ic, n=N, boundary=boundary, box=box,
                                  n_neigh=N_NEIGH, gamma=GAMMA))
    out = tmp_path / "out"
    ct.run(scene, out, sets, threads=1, timeout=300)
    path = out / "snapshot_0000.hdf5"
    fields = ["Coordinates", "Velocities", "Masses", "InternalEnergy", "SmoothingLength",
              "Density", "Pressure", "ViscosityAlpha", "GradHTerm", "SoundSpeed",
              "VelocityDivergence", "BalsaraFactor", "SofteningCorrection",
              "HydroAcceleration", "InternalEnergyRate"]
    with h5py.File(path, "r") as f:
        if "CorrectionMatrixUsed" in f["PartType0"]:
            fields.append("CorrectionMatrixUsed")
        periodic = bool(np.asarray(f["Header"].attrs["Periodic"]).reshape(-1)[0])
        side = float(np.asarray(f["Header"].attrs["BoxSize"]).reshape(-1)[0])
        params = {k: f["Parameters"].attrs[k] for k in f["Parameters"].attrs}
        g_const = float(np.asarray(f["Units"].attrs["GravitationalConstant"]).reshape(-1)[0])
    s = ct.read_by_id(path, fields)
    s["box"] = side if periodic else None
    s["params"] = params
    s["G"] = g_const
    return s


def oracle(s: dict, kernel_name: str, sets: dict, correction="none", uses_matrix=None):
    """The reference of force_reference.forces for snapshot *s*."""
    grav = sets.get("gravity.softening") == "adaptive"
    return fr.forces(
        s["Coordinates"], s["Velocities"], s["Masses"], s["InternalEnergy"],
        s["SmoothingLength"], s["Density"], s["GradHTerm"], s["ViscosityAlpha"],
        s["BalsaraFactor"], kernel_name=kernel_name, gamma=GAMMA,
        beta=sets.get("viscosity.beta", 3.0),
        conductivity=sets.get("viscosity.conductivity", 0.0),
        zeta=s["SofteningCorrection"] if grav else None, g_const=s["G"] if grav else 0.0,
        correction=correction, uses_matrix=uses_matrix, box=s["box"])


def relative_differences(s: dict, ref: dict) -> tuple[np.ndarray, np.ndarray]:
    """|Δa_i| / Σ_b |a_ab| and |Δ(du/dt)_i| / Σ_b |e_ab| per particle."""
    da = np.linalg.norm(s["HydroAcceleration"] - ref["acc"], axis=1) / ref["acc_scale"]
    du = np.abs(s["InternalEnergyRate"] - ref["du"]) / ref["du_scale"]
    return da, du


def check(name: str, s: dict, ref: dict) -> None:
    """Asserts the bound for every particle, records and prints the figure."""
    da, du = relative_differences(s, ref)
    assert np.all(ref["acc_scale"] > 0) and np.all(ref["du_scale"] > 0), \
        "a particle without pair terms: the set has an isolated particle"
    FIGURES[name] = (float(da.max()), float(du.max()))
    print(f"{name}: max |Δa|/Σ|a_ab| = {da.max():.2e}, max |Δdu|/Σ|du_ab| = {du.max():.2e}")
    worst = int(np.argmax(da))
    assert da.max() <= BOUND, (
        f"{name}: dv/dt of particle index {worst} differs by {da[worst]:.3e} of Σ|a_ab| "
        f"(code {s['HydroAcceleration'][worst]}, oracle {ref['acc'][worst]}); "
        f"{int((da > BOUND).sum())} particles above {BOUND}")
    worst = int(np.argmax(du))
    assert du.max() <= BOUND, (
        f"{name}: du/dt of particle index {worst} differs by {du[worst]:.3e} of Σ|du_ab| "
        f"(code {s['InternalEnergyRate'][worst]}, oracle {ref['du'][worst]}); "
        f"{int((du > BOUND).sum())} particles above {BOUND}")


def check_inputs(s: dict) -> None:
    """What the oracle does not take from the code is the code's too: P and c
    of the ideal gas, and H varies by at least 4 (the point of the set)."""
    rho, u = s["Density"], s["InternalEnergy"]
    p = (GAMMA - 1) * rho * u
    assert np.allclose(s["Pressure"], p, rtol=1e-14, atol=0)
    assert np.allclose(s["SoundSpeed"], np.sqrt(GAMMA * p / rho), rtol=1e-14, atol=0)
    h = s["SmoothingLength"]
    assert h.max() / h.min() >= 4.0, f"H varies by only {h.max() / h.min():.2f}"


def matrix_decision(s: dict, kernel_name: str, scheme: str):
    """The oracle's own fallback decision from its condition estimate,
    checked against the code's flag. Particles within KAPPA_MARGIN of the
    bound take the code's flag (counted and printed)."""
    max_cond = float(np.asarray(s["params"]["sph.correction_max_condition"]).reshape(-1)[0]) \
        if "sph.correction_max_condition" in s["params"] else (1e5 if scheme == "msph" else 1e3)
    kappa = fr.condition_numbers(scheme, s["Coordinates"], s["SmoothingLength"], s["Masses"],
                                 s["Density"], kernel_name, box=s["box"])
    mine = fr.fallback_decision(kappa, max_cond)
    code = s["CorrectionMatrixUsed"].astype(bool)
    near = np.isfinite(kappa) & (np.abs(kappa / max_cond - 1) < KAPPA_MARGIN)
    wrong = (mine != code) & ~near
    assert not wrong.any(), (
        f"{scheme}: the oracle's fallback decision differs from the code's for "
        f"{int(wrong.sum())} particles (kappa {kappa[wrong][:5]}, bound {max_cond:g}, "
        f"code uses its matrix: {code[wrong][:5]})")
    print(f"{scheme}: {int((~mine).sum())} of {len(mine)} particles fall back "
          f"(kappa > {max_cond:g}); {int(near.sum())} within {KAPPA_MARGIN:g} of the bound "
          "take the code's decision")
    return np.where(near, code, mine)


# ---------------------------------------------------------------------------
# The plain loop, term by term.

FAST_PLAIN = ([("pressure", k, b) for k in KERNEL_NAMES for b in BOXES]
              + [(p, "wendland_c4", b) for p in ("viscosity", "balsara", "conduction")
                 for b in BOXES])
SLOW_PLAIN = [(p, k, b) for p in ("viscosity", "balsara", "conduction")
              for k in KERNEL_NAMES if k != "wendland_c4" for b in BOXES]


def plain_case(run, physics, kernel_name, boundary):
    sets = {**PHYSICS[physics], "sph.kernel": kernel_name}
    s = run(boundary, boundary, sets)
    check_inputs(s)
    check(f"{physics} {kernel_name} {boundary}", s, oracle(s, kernel_name, sets))


@pytest.mark.parametrize("physics,kernel_name,boundary", FAST_PLAIN)
def test_plain_loop(run, physics, kernel_name, boundary):
    """Pressure with grad-h terms for every kernel; viscosity, the Balsara
    factor and conduction added one at a time (Wendland C4), both boxes."""
    plain_case(run, physics, kernel_name, boundary)


@pytest.mark.slow
@pytest.mark.parametrize("physics,kernel_name,boundary", SLOW_PLAIN)
def test_plain_loop_every_kernel(run, physics, kernel_name, boundary):
    """Viscosity, Balsara and conduction with the other three kernels."""
    plain_case(run, physics, kernel_name, boundary)


@pytest.mark.parametrize("kernel_name", ["wendland_c4", "cubic_spline"])
@pytest.mark.parametrize("ic", ["open", "cold"])
def test_adaptive_softening_term(run, ic, kernel_name):
    """The zeta term of Price & Monaghan (2007, eq. 26) with viscosity,
    Balsara and conduction; "cold" (u ~ 0.01) makes it the largest term.
    Open box only: gravity in a periodic box is refused."""
    sets = {**PHYSICS["conduction"], **GRAVITY, "sph.kernel": kernel_name}
    s = run(ic, "open", sets)
    check_inputs(s)
    ref = oracle(s, kernel_name, sets)
    share = np.linalg.norm(ref["acc_zeta"], axis=1) / np.linalg.norm(ref["acc_pressure"], axis=1)
    print(f"zeta {ic}: median |a_zeta|/|a_pressure| = {np.median(share):.2e}")
    assert np.median(share) > (1.0 if ic == "cold" else 0.01), "the zeta term is not exercised"
    check(f"zeta {ic} {kernel_name}", s, ref)


@pytest.mark.slow
@pytest.mark.parametrize("kernel_name", ["wendland_c2", "wendland_c6"])
def test_adaptive_softening_term_other_kernels(run, kernel_name):
    sets = {**PHYSICS["conduction"], **GRAVITY, "sph.kernel": kernel_name}
    s = run("cold", "open", sets)
    check(f"zeta cold {kernel_name}", s, oracle(s, kernel_name, sets))


# ---------------------------------------------------------------------------
# Derived inputs: the oracle takes Omega and the Balsara factor from the
# code; they are checked here from the papers too.

@pytest.mark.parametrize("boundary", BOXES)
def test_grad_h_factor_and_balsara_inputs(run, boundary):
    """Omega (Springel & Hernquist 2002, eq. 8) from the code's H and rho, and
    div v, |curl v| (Price 2012, eqs. 116-117) and the Balsara factor from
    the code's H, rho and Omega. Measured (open, periodic): Omega 8.9e-16,
    1.1e-15 relative; div v 1.6e-15, 3.7e-15 of |div v| + |curl v|; the
    factor 1.4e-15, 3.2e-15 absolute."""
    kernel_name = "wendland_c4"
    sets = {**PHYSICS["balsara"], "sph.kernel": kernel_name}
    s = run(boundary, boundary, sets)
    x, v, m, h, rho = (s[k] for k in ("Coordinates", "Velocities", "Masses",
                                      "SmoothingLength", "Density"))
    omega = fr.grad_h_factor(x, m, h, rho, kernel_name, box=s["box"])
    d_om = np.abs(omega / s["GradHTerm"] - 1).max()
    div, curl = fr.velocity_gradients(x, v, m, h, rho, s["GradHTerm"], kernel_name, box=s["box"])
    scale = np.abs(div) + curl
    d_div = (np.abs(div - s["VelocityDivergence"]) / scale).max()
    bal = fr.balsara_factor(div, curl, s["SoundSpeed"], h)
    d_bal = np.abs(bal - s["BalsaraFactor"]).max()
    print(f"{boundary}: Omega {d_om:.1e}, div v {d_div:.1e}, Balsara {d_bal:.1e}")
    assert d_om <= 3e-15
    assert d_div <= 1e-14
    assert d_bal <= 1e-14


# ---------------------------------------------------------------------------
# The corrections.

#: The schemes whose corrected gradient of the pair b = a is not zero: their
#: test functions include W itself (FPM, KGF) or its second derivatives
#: (MSPH), so G_aa = sum_k (A^-1)_{1+i,k} psi_k(a) != 0, and the operator's
#: identity sum_b V_b G_ab = 0 (the gradient of a constant) holds only with
#: b = a in the sum (test_reference_operators_are_consistent). The force
#: loop left the pair out until this oracle found it (issue 16): it dropped
#: -2 m_a P_a/(Omega_a rho_a^2) G_aa from dv_a/dt (du/dt has no such term:
#: v_aa = 0), a median 2-7 % of sum_b |a_ab| (29-51 % of the pressure
#: force) and up to 37 % of sum_b |a_ab| on these sets.
SELF_TERM_SCHEMES = ["fpm", "kgf", "msph"]


def correction_case(run, scheme, ic, boundary, extra):
    kernel_name = "wendland_c4"
    sets = {**PHYSICS["conduction"], **extra, "sph.kernel": kernel_name,
            "sph.correction": scheme}
    s = run(ic, boundary, sets)
    check_inputs(s)
    if scheme in SHEPARD_SCHEMES:
        assert "CorrectionMatrixUsed" not in s
        check(f"{scheme} {ic}", s, oracle(s, kernel_name, sets))
        return
    use = matrix_decision(s, kernel_name, scheme)
    check(f"{scheme} {ic}", s,
          oracle(s, kernel_name, sets, scheme, use))


@pytest.mark.parametrize("boundary", ["periodic", pytest.param("open", marks=pytest.mark.slow)])
@pytest.mark.parametrize("scheme", SHEPARD_SCHEMES + MATRIX_SCHEMES)
def test_corrections(run, scheme, boundary):
    """Each correction with viscosity, Balsara and conduction. The Shepard
    schemes change only rho (an input): the plain loop. The matrix schemes'
    operators are rebuilt by the oracle from their papers, and its own
    fallback decision must be the code's (CorrectionMatrixUsed)."""
    correction_case(run, scheme, boundary, boundary, {})


@pytest.mark.parametrize("scheme", MATRIX_SCHEMES[:1] + [pytest.param(s, marks=pytest.mark.slow)
                                                         for s in MATRIX_SCHEMES[1:]])
def test_corrections_with_adaptive_softening(run, scheme):
    """The zeta term keeps the plain kernel gradient whatever corrects the
    pressure's (Price & Monaghan 2007, eq. 26 comes from dE_pot/dx through
    the summation density): issue 16, "Adaptive softening with a matrix
    correction". The "cold" set makes the zeta term dominant."""
    correction_case(run, scheme, "cold", "open", GRAVITY)


@pytest.mark.parametrize("scheme", MATRIX_SCHEMES)
def test_corrections_with_fallbacks(run, scheme):
    """Half the particles fall back: `sph.correction_max_condition` set
    between the two middle kappa_1 of the oracle's own estimates (from the
    run with the default bound). The oracle's decision must be the code's
    particle by particle, and the loop must use the plain gradient for the
    fallen-back ones (for IAD0 also on the b side of their pairs)."""
    kernel_name = "wendland_c4"
    sets = {**PHYSICS["conduction"], "sph.kernel": kernel_name, "sph.correction": scheme}
    first = run("periodic", "periodic", sets)
    kappa = np.sort(fr.condition_numbers(scheme, first["Coordinates"],
                                         first["SmoothingLength"], first["Masses"],
                                         first["Density"], kernel_name, box=first["box"]))
    mid = len(kappa) // 2
    bound = float(np.sqrt(kappa[mid - 1] * kappa[mid]))
    sets = {**sets, "sph.correction_max_condition": bound}
    s = run("periodic", "periodic", sets)
    use = matrix_decision(s, kernel_name, scheme)
    assert 0.4 * N <= (~use).sum() <= 0.6 * N, f"{(~use).sum()} fallbacks"
    check(f"{scheme} periodic, half fall back", s, oracle(s, kernel_name, sets, scheme, use))


@pytest.mark.parametrize("name", KERNEL_NAMES)
def test_reference_kernels(name):
    """The oracle's kernel table: W integrates to 1, and f' and f'' (derived
    by hand for MSPH) are the derivatives of f and f' (central differences,
    step 1e-6, away from the cubic spline's break at q = 1/2). Measured:
    |1 - int W| = 0 to rounding (Simpson, 20001 points, exact for these
    polynomials); the differences within 1.8e-9 (Wendland C6's f'')."""
    c, f, df, d2f = fr.kernel(name)
    q = np.linspace(0.0, 1.0, 20001)
    y = 4 * np.pi * c * f(q) * q * q
    integral = (q[1] - q[0]) / 3 * (y[0] + y[-1] + 4 * y[1:-1:2].sum() + 2 * y[2:-1:2].sum())
    assert abs(integral - 1) < 1e-14, integral
    q = np.linspace(0.01, 0.99, 99)
    q = q[np.abs(q - 0.5) > 0.02]
    e = 1e-6
    assert np.abs((f(q + e) - f(q - e)) / (2 * e) - df(q)).max() < 5e-9
    assert np.abs((df(q + e) - df(q - e)) / (2 * e) - d2f(q)).max() < 5e-9


def test_reference_operators_are_consistent():
    """The oracle's operators have their papers' defining property, without
    the binary: on random particles (constant H, arbitrary volumes) the
    corrected gradient of a linear function is exact (MSPH's also of a
    quadratic): sum_b V_b (f_b - f_a) G_ab for CSPM and IAD (whose
    operators correct the first moment only), sum_b V_b f_b G_ab with b = a
    included for FPM, KGF and MSPH (which also normalise: sum_b V_b G_ab =
    0). G_aa vanishes for CSPM and IAD, not for FPM, KGF and MSPH.
    Measured: 1.7e-14 of |grad f| at worst (MSPH)."""
    rng = np.random.default_rng(7)
    n = 600
    x = rng.random((n, 3))
    h = np.full(n, 0.35)
    m = rng.uniform(0.5, 1.5, n) / n
    rho = rng.uniform(0.8, 1.2, n)  # any positive volumes V = m / rho
    vol = m / rho
    inner = np.flatnonzero(np.all((x > 0.35) & (x < 0.65), axis=1))
    assert len(inner) >= 10
    lin = x @ np.array([0.3, -0.7, 1.1]) + 2.0
    quad = lin + x[:, 0] ** 2 - 0.5 * x[:, 1] * x[:, 2]
    kern = fr.kernel("wendland_c4")
    p = fr.Pairs(x, h, kern, None, 0, n, reach="a")
    xi = x[inner]
    for scheme in MATRIX_SCHEMES:
        inv = fr.operators(scheme, x, h, m, rho, "wendland_c4", np.ones(n, dtype=bool))
        w, _, f_r, w2 = p.at("a")
        G = fr.corrected(scheme, inv[p.a], h[p.a], w, f_r, w2, p.d, p.r)  # per pair
        g_aa = fr.self_gradient(scheme, inv, h, kern)
        fields = [(lin, np.tile([0.3, -0.7, 1.1], (len(inner), 1)))]
        if scheme == "msph":
            fields.append((quad, np.stack([0.3 + 2 * xi[:, 0], -0.7 - 0.5 * xi[:, 2],
                                           1.1 - 0.5 * xi[:, 1]], axis=1)))
        for f, exact in fields:
            if scheme in ("cspm", "iad", "iad0"):
                got = p.sum((vol[p.b] * (f[p.b] - f[p.a]))[:, None] * G)
            else:
                got = p.sum((vol[p.b] * f[p.b])[:, None] * G) + (vol * f)[:, None] * g_aa
            err = np.abs(got[inner] - exact).max() / np.abs(exact).max()
            print(f"{scheme}: gradient error {err:.1e}")
            assert err < 5e-14, f"{scheme}: gradient of a test field off by {err:.2e}"
        scale = np.linalg.norm(p.sum(np.abs(G)), axis=1)[inner]
        g_aa = np.linalg.norm(g_aa[inner], axis=1)
        if scheme in SELF_TERM_SCHEMES:
            assert np.all(g_aa > 1e-3 * scale), f"{scheme}: G_aa vanishes"
        else:
            assert np.all(g_aa == 0), f"{scheme}: G_aa = {g_aa.max():.2e}"


# ---------------------------------------------------------------------------
# The output key itself.

def test_force_fields_are_described_and_optional(tmp_path, ics):
    """Without the key no force dataset is written and the others are the
    same bits; with it each new dataset has a Description and a cgs factor."""
    new = ["GradHTerm", "SoundSpeed", "VelocityDivergence", "BalsaraFactor",
           "SofteningCorrection", "HydroAcceleration", "InternalEnergyRate"]
    scene = tmp_path / "scene.toml"
    scene.write_text(SCENE.format(ic=ics["periodic"], n=N, boundary="periodic",
                                  box="box_size = 1.0\n", n_neigh=N_NEIGH, gamma=GAMMA))
    with_key, without = tmp_path / "with", tmp_path / "without"
    ct.run(scene, with_key, {"sph.correction": "cspm"}, threads=1, timeout=300)
    ct.run(scene, without, {"sph.correction": "cspm", "output.force_fields": False},
           threads=1, timeout=300)
    a, b = with_key / "snapshot_0000.hdf5", without / "snapshot_0000.hdf5"
    with h5py.File(a, "r") as fa, h5py.File(b, "r") as fb:
        ga, gb = fa["PartType0"], fb["PartType0"]
        assert sorted(set(ga) - set(gb)) == sorted(new + ["CorrectionMatrixUsed"])
        assert fa["Parameters"].attrs["output.force_fields"] == 1
        assert "output.force_fields" not in fb["Parameters"].attrs
        for name in gb:
            assert np.array_equal(ga[name][...], gb[name][...]), name
        for name in new + ["CorrectionMatrixUsed"]:
            attrs = ga[name].attrs
            assert len(text(attrs["Description"])) > 20, name
            assert CONV in attrs, name
        # Without gravity the hydrodynamic acceleration is the whole one.
        used = ga["CorrectionMatrixUsed"][...]
        assert set(np.unique(used)) <= {0, 1}


def test_force_fields_need_hydro(tmp_path):
    """A scene without [hydro] has no force loop: the key is refused."""
    scene = tmp_path / "scene.toml"
    scene.write_text("""[initial_conditions]
generator = "halton"
n_particles = 512
[sph.neighbours]
n = 32
[output]
force_fields = true
""")
    with pytest.raises(ct.ConsphError, match="force_fields"):
        ct.run(scene, tmp_path / "out", threads=1, timeout=120)
    assert not (tmp_path / "out" / "snapshot_0000.hdf5").exists()


def test_force_fields_on_two_ranks(run, ics, tmp_path):
    """Each rank writes its own rows of the force fields: on 2 ranks they are
    the 1-rank values bit for bit (every per-particle value is, DESIGN of
    the halo), matched by ID; IAD0 reads its neighbours' operators across
    ranks, and the zeta term its neighbours' zeta."""
    sets = {**PHYSICS["conduction"], **GRAVITY, "sph.correction": "iad0"}
    one = run("cold", "open", sets)
    scene = tmp_path / "scene.toml"
    scene.write_text(SCENE.format(ic=ics["cold"], n=N, boundary="open", box="",
                                  n_neigh=N_NEIGH, gamma=GAMMA))
    out = tmp_path / "two"
    ct.run(scene, out, sets, threads=1, mpirun=ct.mpirun_prefix(2), timeout=300)
    names = ["GradHTerm", "SoundSpeed", "VelocityDivergence", "BalsaraFactor",
             "SofteningCorrection", "HydroAcceleration", "InternalEnergyRate",
             "CorrectionMatrixUsed"]
    two = ct.read_by_id(out / "snapshot_0000.hdf5", names)
    assert np.array_equal(two["ParticleIDs"], one["ParticleIDs"])
    for name in names:
        assert np.array_equal(two[name], one[name]), name
