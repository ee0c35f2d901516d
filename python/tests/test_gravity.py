"""Self-gravity with the binary, at reduced sizes (a few minutes on 2 cores):
the tree against direct summation on a 20k Plummer sphere at time.end = 0,
one rank against two, a Plummer sphere over one dynamical time, the Evrard
collapse past its thermal-energy peak, the refusal of periodic boxes, and
hard cases (a near-coincident pair, a particle far outside the cloud).
scripts/validation/gravity_accuracy.py and scripts/validation/validate_gravity.py run the
full-size versions (100k particles, to 5 dynamical times, Evrard to t = 3).
The scene snippets of the hard cases are written to tmp_path here."""

from __future__ import annotations

import tomllib

import h5py
import numpy as np
import pytest

from consph import tools as ct
from consph.validation import gravity_accuracy as ga
import gravity_reference as gr
from consph.validation import gravity as vg
from snapshot_util import number

ROOT = ct.REPO
PLUMMER = ROOT / "problems" / "plummer.toml"
EVRARD = ROOT / "problems" / "evrard.toml"
POLYTROPE = ROOT / "problems" / "polytrope.toml"
N_ACCURACY = 20000
AT_START = {"initial_conditions.n_particles": N_ACCURACY, "time.end": 0.0}
DIRECT = {"gravity.solver": "direct"}
#: name -> (overrides, bound on p99 of |a_tree - a_direct| / |a_direct|, bounds on p99 of
#: the relative difference between one and two ranks in Acceleration and in Potential).
#: Each bound is about 3x the p99 measured at N = 20k (in the comment beside it): the strict
#: settings' bounds lie below the default's measured errors, so a strict opening parameter
#: that never reached the walk fails (checked once by running "strict" and
#: "strict_geometric" with the default's overrides: every strict bound failed).
TREES = {
    "default": (ga.setting_overrides("relative", 0.0025),
                2e-3,      # measured 6.6e-4
                2.5e-3,    # measured 8.7e-4
                3e-4),     # measured 9.6e-5
    "strict": (ga.setting_overrides("relative", 0.0005),
               5e-4,       # measured 1.7e-4 (< the default's 6.6e-4)
               7e-4,       # measured 2.3e-4 (< the default's 8.7e-4)
               1.3e-4),    # measured 4.2e-5
    "strict_geometric": (ga.setting_overrides("geometric", 0.2),
                         7e-5,     # measured 2.4e-5
                         1.2e-4,   # measured 3.9e-5
                         1.2e-5),  # measured 4.1e-6
}
TIMEOUT = 300  # seconds per run: guards against hangs


def neighbours(scene, n: int) -> dict:
    """``{"sph.neighbours.n": n}`` for a reduced run of *scene*, unless the
    scene scales n with N itself (scaling = "zhu", where a fixed n is refused)."""
    with open(scene, "rb") as fh:
        nb = tomllib.load(fh).get("sph", {}).get("neighbours", {})
    return {} if nb.get("scaling") == "zhu" else {"sph.neighbours.n": n}


def run_all(out, ranks: int) -> dict:
    """Direct summation and the TREES settings at time.end = 0."""
    mpirun = ct.mpirun_prefix(ranks)
    threads = 1 if ranks > 1 else 2
    runs = {"direct": out / "direct"}
    ct.run(PLUMMER, runs["direct"], {**AT_START, **DIRECT}, threads=threads, mpirun=mpirun,
           timeout=TIMEOUT)
    for name, (sets, *_) in TREES.items():
        runs[name] = out / name
        ct.run(PLUMMER, runs[name], {**AT_START, **sets}, threads=threads, mpirun=mpirun,
               timeout=TIMEOUT)
    return runs


@pytest.fixture(scope="module")
def one_rank(tmp_path_factory):
    return run_all(tmp_path_factory.mktemp("gravity_one_rank"), 1)


@pytest.fixture(scope="module")
def two_ranks(tmp_path_factory):
    return run_all(tmp_path_factory.mktemp("gravity_two_ranks"), 2)


def snapshot(run):
    return run / "snapshot_0000.hdf5"


def momentum_ratio(run) -> float:
    """max_k |sum m a_k| / sum m |a| of the snapshot at t = 0."""
    s = ct.read_by_id(snapshot(run), ["Masses", "Acceleration"])
    m, a = s["Masses"], s["Acceleration"]
    return float(np.abs(m @ a).max() / np.sum(m * np.linalg.norm(a, axis=1)))


# -- the tree against direct summation ---------------------------------------------------

@pytest.mark.parametrize("name", list(TREES))
def test_tree_matches_direct_summation(one_rank, name):
    err = ga.summary(ga.matched_errors(snapshot(one_rank[name]), snapshot(one_rank["direct"])))
    bound = TREES[name][1]
    assert err["p99"] <= bound, f"{name}: {err} (p99 <= {bound})"
    assert len(ct.read_by_id(snapshot(one_rank[name]), [])["ParticleIDs"]) == N_ACCURACY


@pytest.mark.slow
def test_direct_summation_conserves_momentum(one_rank, two_ranks):
    for runs in (one_rank, two_ranks):
        ratio = momentum_ratio(runs["direct"])
        assert ratio <= 1e-12, f"|sum m a| / sum m |a| = {ratio:.2e} in {runs['direct']}"


def test_direct_summation_matches_a_numpy_sum(one_rank):
    """256 particles against an independent O(N) sum with the Wendland C4
    softening of the scene's gravity.softening_length (its support radius)
    and G = 1: the snapshot's Acceleration (gravity only in this scene) and
    Potential (self term excluded)."""
    path = snapshot(one_rank["direct"])
    s = ct.read_by_id(path, ["Coordinates", "Masses", "Acceleration", "Potential"])
    with h5py.File(path) as f:
        eps = number(f["Parameters"].attrs["gravity.softening_length"])
    targets = np.random.default_rng(1).choice(N_ACCURACY, 256, replace=False)
    acc, phi = gr.direct_sum(targets, s["Coordinates"], s["Masses"], eps)
    rel_a = ga.vector_errors(s["Acceleration"][targets], acc)
    rel_p = np.abs(s["Potential"][targets] / phi - 1)
    assert rel_a.max() <= 1e-9, rel_a.max()
    assert rel_p.max() <= 1e-9, rel_p.max()


@pytest.mark.parametrize("name", ["direct", "default"])
def test_potential_energy_is_half_sum_m_phi(one_rank, name):
    s = ct.read_by_id(snapshot(one_rank[name]), ["Masses", "Potential"])
    e_pot = ct.step_row(one_rank[name], 0)["e_pot"]
    assert e_pot == pytest.approx(0.5 * np.sum(s["Masses"] * s["Potential"]), rel=1e-10)
    assert e_pot < 0
    assert ct.step_row(one_rank[name], 0)["wall_gravity"] > 0


# -- one rank against two -------------------------------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("name", list(TREES))
def test_two_ranks_match_one_within_the_tree_tolerance(one_rank, two_ranks, name):
    for field, bound in zip(("Acceleration", "Potential"), TREES[name][2:]):
        err = ga.summary(ga.matched_errors(snapshot(two_ranks[name]), snapshot(one_rank[name]),
                                           field))
        assert err["p99"] <= bound, f"{name} {field}: {err} (p99 <= {bound})"


@pytest.mark.slow
def test_direct_summation_on_two_ranks_matches_one(one_rank, two_ranks):
    for field in ("Acceleration", "Potential"):
        err = ga.matched_errors(snapshot(two_ranks["direct"]), snapshot(one_rank["direct"]),
                                field)
        assert err.max() <= 1e-12, f"{field}: largest relative difference {err.max():.2e}"


# -- dynamics ---------------------------------------------------------------------------

@pytest.mark.slow
def test_plummer_sphere_stays_in_equilibrium(tmp_path):
    """20k particles for one dynamical time (t = 1.5, t_dyn = 1.49).

    Bounds: the 50 and 90 % radii within the issue's 3 %, the 10 % radius
    within 5 %. A sampled sphere relaxes towards its own realisation: the
    mass fraction inside a radius fluctuates by sqrt(f (1 - f) / N), i.e.
    r_f by that over f dlnM/dlnr = 2.35 f at the 10 % radius, 0.9 % at N = 20k
    (twice that for a difference of two such estimates, near 3 % at 2.5
    sigma). A spherical (shell-force) integration of 10 realisations of the
    generator's sphere at N = 20k to t = 1.5 gave largest changes of the 10 %
    radius between 0.6 % and 3.0 % (mean 1.4 %), of the 50 and 90 % radii
    below 1.3 %; softening the centre adds a little more. Energy: 1e-3."""
    out = tmp_path / "plummer"
    ct.run(PLUMMER, out, {"initial_conditions.n_particles": 20000, "time.end": 1.5},
           timeout=TIMEOUT)
    r = vg.analyse_plummer(out)
    assert r["times"][-1] == pytest.approx(1.5, rel=1e-12)
    assert len(r["times"]) >= 3, r["times"]  # snapshots every 0.75
    bounds = dict(zip(vg.FRACTIONS, (0.05, 0.03, 0.03)))
    for f, worst in zip(r["fractions"], r["max_change"]):
        assert worst <= bounds[f], f"{f:.0%} radius changed by {worst:.2%}\n" + \
            vg.report_plummer(r)
    assert r["energy"]["max"] <= 1e-3, vg.report_plummer(r)


@pytest.mark.slow
def test_evrard_collapse_conserves_energy_and_peaks_in_time(tmp_path):
    """5000 particles to t = 3 with individual time steps (the default),
    through the collapse, the bounce and the settling.

    Energy within the full-size run's 1 % at the block ends, where every
    particle is synchronised (1.4e-3 measured with the first build of
    individual steps, 1.3e-3 at 10k; the global step gave 1.2e-4 at 10k).
    The peak window is the full-size one. About 70 s on 2 cores."""
    out = tmp_path / "evrard"
    sets = {"initial_conditions.n_particles": 5000, **neighbours(EVRARD, 100)}
    ct.run(EVRARD, out, sets, timeout=TIMEOUT)
    r = vg.analyse_evrard(out)
    assert r["t_end"] == pytest.approx(3.0, rel=1e-12)
    assert r["energy"]["max"] <= 0.01, vg.report_evrard(r)
    lo, hi = vg.EVRARD_PEAK_WINDOW
    assert lo <= r["t_peak_int"] <= hi, vg.report_evrard(r)
    p = r["profile"]  # the t = 0.8 snapshot exists and has gas falling in
    assert p["time"] == pytest.approx(0.8) and np.nanmin(p["v_r"]) < 0
    rows = ct.read_diagnostics(out)
    assert min(r["n_active"] for r in rows) < 5000 / 4  # the bins were used


# -- refusals and hard cases ---------------------------------------------------------------

PERIODIC_SCENE = """
[initial_conditions]
generator = "halton"
n_particles = 4096
boundary = "periodic"
[sph.neighbours]
n = 100
[gravity]
softening = "fixed"
softening_length = 0.05
"""


@pytest.mark.slow
def test_relaxed_polytrope_keeps_its_central_density(tmp_path):
    """The n = 1 polytrope at 4000 particles, relaxed (100 damped steps),
    then one sound-crossing time as an ideal gas with gravity: the central
    density stays within 3 % (the issue's bound over five t_sc at full
    size; scripts/validation/validate_gravity.py polytrope runs that), the relaxed
    star starts near rest, and energy is conserved."""
    out = tmp_path / "polytrope"
    t_sc = 1.875927515344704
    ct.run(POLYTROPE, out, {"initial_conditions.n_particles": 4000,
                            "initial_conditions.relax_steps": 100,
                            "time.end": t_sc, "output.snapshot_every": t_sc / 2},
           timeout=TIMEOUT)
    r = vg.analyse_polytrope(out)
    assert r["times"][-1] == pytest.approx(t_sc, rel=1e-9)
    assert r["max_change"] <= 0.03, r["change"]
    rows = ct.synchronised_rows(ct.read_diagnostics(out))
    e0 = rows[0]["e_tot"]
    assert rows[0]["e_kin"] <= 1e-3 * abs(rows[0]["e_pot"]), rows[0]
    assert max(abs(x["e_tot"] - e0) for x in rows) <= 2e-3 * abs(e0)


def test_periodic_box_with_gravity_is_refused(tmp_path):
    scene = tmp_path / "periodic_gravity.toml"
    scene.write_text(PERIODIC_SCENE)
    out = tmp_path / "out"
    proc = ct.call(ct.command("run", scene, out), timeout=60)
    assert proc.returncode != 0, proc.stdout
    err = proc.stderr.lower()
    assert "periodic" in err and "ewald" in err, proc.stderr
    assert not out.exists() or not list(out.glob("*.hdf5")), list(out.iterdir())


IC_SCENE = """
[initial_conditions]
generator = "plummer"
n_particles = 2000
internal_energy = 0.05
[sph.neighbours]
n = 100
"""

GRAVITY_ONLY = """
[sph.neighbours]
n = 100
[gravity]
softening = "fixed"
softening_length = 0.1
[time]
end = 0.05
max_dt = 0.01
"""

GAS_AND_GRAVITY = """
[sph.neighbours]
n = 100
[hydro]
[eos]
kind = "ideal"
gamma = 1.6666666666666667
[viscosity]
alpha = 1.0
[gravity]
softening = "adaptive"
[time]
end = 0.05
max_dt = 0.01
"""

FAR = 1e4  # the far particle's distance in cloud radii
NEAR = 1e-10  # separation of the near-coincident pair


@pytest.fixture(scope="module")
def awkward_ic(tmp_path_factory):
    """A 2000-particle Plummer cloud (u = 0.05) in which particle 2 sits 1e-10
    from particle 1 with its velocity, and particle 3 at rest 1e4 cloud radii
    from the centre of mass. (Exactly coincident particles are refused by the
    decomposition, src/particles/validate.rs check_coincident.)"""
    d = tmp_path_factory.mktemp("awkward")
    scene = d / "ic.toml"
    scene.write_text(IC_SCENE)
    path = d / "ic.hdf5"
    ct.ic(scene, path, timeout=TIMEOUT)
    with h5py.File(path, "r+") as f:
        g = f["PartType0"]
        ids = g["ParticleIDs"][...]
        x, v, m = g["Coordinates"][...], g["Velocities"][...], g["Masses"][...]
        row = {i: int(np.flatnonzero(ids == i)[0]) for i in (1, 2, 3)}
        x[row[2]] = x[row[1]] + [NEAR, 0.0, 0.0]
        v[row[2]] = v[row[1]]
        rest = ids != 3
        com = m[rest] @ x[rest] / m[rest].sum()
        radius = np.linalg.norm(x[rest] - com, axis=1).max()
        x[row[3]] = com + [FAR * radius, 0.0, 0.0]
        v[row[3]] = 0.0
        g["Coordinates"][...] = x
        g["Velocities"][...] = v
    return path


def awkward_scene(tmp_path, ic, physics: str):
    scene = tmp_path / "awkward.toml"
    scene.write_text(f"""
[initial_conditions]
generator = "file"
file = "{ic}"
n_particles = 2000
boundary = "open"
{physics}""")
    return scene


def finite_fields(path):
    s = ct.read_by_id(path, ["Coordinates", "Masses", "Acceleration", "Potential"])
    for name in ("Coordinates", "Acceleration", "Potential"):
        assert np.all(np.isfinite(s[name])), f"non-finite {name} in {path}"
    return s


@pytest.mark.parametrize("ranks", [1, 2])
def test_near_pair_and_far_particle_gravity_only(tmp_path, awkward_ic, ranks):
    """Fixed softening: the run finishes; the pair feels the same force; the
    far particle feels the Newtonian pull and potential of the cloud
    (its quadrupole correction is (R/d)^2 ~ 1e-8)."""
    out = tmp_path / "run"
    ct.run(awkward_scene(tmp_path, awkward_ic, GRAVITY_ONLY), out,
           threads=1 if ranks > 1 else 2, mpirun=ct.mpirun_prefix(ranks), timeout=120)
    paths = ct.snapshot_paths(out)
    assert ct.snapshot_time(paths[-1]) == pytest.approx(0.05, rel=1e-12)
    for path in (paths[0], paths[-1]):
        s = finite_fields(path)
        x, m, a, phi = s["Coordinates"], s["Masses"], s["Acceleration"], s["Potential"]
        one, two, far = 0, 1, 2  # rows of IDs 1, 2, 3 (sorted by ID)
        assert np.linalg.norm(x[two] - x[one]) < 1e-6
        assert np.linalg.norm(a[two] - a[one]) <= 1e-6 * np.linalg.norm(a[one])
        rest = np.arange(len(m)) != far
        com = m[rest] @ x[rest] / m[rest].sum()
        d = x[far] - com
        dist = np.linalg.norm(d)
        newton = -m[rest].sum() * d / dist ** 3
        assert np.linalg.norm(a[far] - newton) <= 1e-4 * np.linalg.norm(newton), (a[far], newton)
        assert phi[far] == pytest.approx(-m[rest].sum() / dist, rel=1e-4)


def test_near_pair_and_far_particle_with_gas(tmp_path, awkward_ic):
    """Adaptive softening (eps = H) with hydrodynamics: the far particle's
    H spans the whole cloud; the run finishes with finite forces."""
    out = tmp_path / "run"
    ct.run(awkward_scene(tmp_path, awkward_ic, GAS_AND_GRAVITY), out, timeout=120)
    paths = ct.snapshot_paths(out)
    assert ct.snapshot_time(paths[-1]) == pytest.approx(0.05, rel=1e-12)
    for path in (paths[0], paths[-1]):
        s = finite_fields(path)
        assert np.linalg.norm(s["Coordinates"][1] - s["Coordinates"][0]) < 1e-3
    rows = ct.synchronised_rows(ct.read_diagnostics(out))
    assert rows and all(np.isfinite(r["e_tot"]) for r in rows)
