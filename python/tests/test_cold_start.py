"""Gas with u = 0 (a cold start) runs: the sound speed is zero, and where
the velocity field is also at rest the Balsara factor |∇·v| / (|∇·v| +
|∇×v| + ε c/H) was 0/0, whose NaN reached the forces (issue 16, item 3).
Two starts: a static periodic lattice, which must stay exactly at rest,
and the cold Evrard sphere, which falls under its own gravity. The sphere
is the case that failed: its first step computes every particle's factor
at rest (0/0 for all), and the particles whose step goes on keep it while
their active neighbours start to approach them."""

from __future__ import annotations

import h5py
import numpy as np

from consph import tools as ct

UNIFORM_BOX = ct.REPO / "problems" / "uniform_box.toml"
EVRARD = ct.REPO / "problems" / "evrard.toml"


def fields(path) -> dict:
    with h5py.File(path, "r") as f:
        return {k: f["PartType0"][k][...] for k in f["PartType0"]}


def test_a_cold_static_lattice_stays_at_rest(tmp_path):
    sets = {"initial_conditions.generator": "lattice", "initial_conditions.n_particles": 4096,
            "initial_conditions.internal_energy": 0.0, "time.end": 1e-3}
    ct.run(UNIFORM_BOX, tmp_path, sets, threads=1, timeout=120)
    last = fields(ct.snapshot_paths(tmp_path)[-1])
    for name, values in last.items():
        assert np.all(np.isfinite(values)), name
    assert np.all(last["Velocities"] == 0.0)
    assert np.all(last["InternalEnergy"] == 0.0)


def test_the_cold_evrard_sphere_falls(tmp_path):
    sets = {"initial_conditions.n_particles": 2000, "initial_conditions.internal_energy": 0.0,
            "sph.neighbours.n": 64, "time.end": 0.2, "output.snapshot_times": []}
    ct.run(EVRARD, tmp_path, sets, threads=1, timeout=300)
    rows = ct.synchronised_rows(ct.read_diagnostics(tmp_path))
    assert rows[-1]["time"] == 0.2
    assert all(np.isfinite(r["e_tot"]) for r in rows)
    # At rest and cold at the start; falling, and heated by the viscosity
    # of the infall, at the end.
    assert rows[0]["e_kin"] == 0.0 and rows[0]["e_int"] == 0.0
    assert rows[-1]["e_kin"] > 0.0
    last = fields(ct.snapshot_paths(tmp_path)[-1])
    for name, values in last.items():
        assert np.all(np.isfinite(values)), name
