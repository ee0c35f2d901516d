"""diagnostics.csv reports the energies only where they are of one time
(issue 16, item 5). With individual steps a row between block ends holds
the inactive particles' predicted velocities and internal energies, but
their potentials are those of their last force computation: ½ Σ m φ then
mixes times, and on the Evrard collapse e_tot over all rows drifted 1.8 %
while the synchronised rows held the budget. Such rows now have
``synchronised`` = 0 and NaN in e_pot and e_tot."""

from __future__ import annotations

import math

from consph import tools as ct

EVRARD = ct.REPO / "problems" / "evrard.toml"


def test_energies_are_reported_where_every_particle_is_synchronised(tmp_path):
    sets = {"initial_conditions.n_particles": 2000, "sph.neighbours.n": 64, "time.end": 0.5,
            "output.snapshot_times": []}
    ct.run(EVRARD, tmp_path, sets, threads=1, timeout=300)
    rows = ct.read_diagnostics(tmp_path)
    sync = [r for r in rows if r["synchronised"] == 1]
    partial = [r for r in rows if r["synchronised"] == 0]
    assert len(sync) + len(partial) == len(rows)
    assert all(r["n_active"] == r["n_particles"] for r in sync)
    assert all(r["n_active"] < r["n_particles"] for r in partial)
    # Individual steps: most rows are within a block.
    assert len(partial) > len(sync) >= 3, (len(partial), len(sync))
    assert all(math.isnan(r["e_tot"]) and math.isnan(r["e_pot"]) for r in partial)
    assert all(math.isfinite(r["e_kin"]) and math.isfinite(r["e_int"]) for r in partial)
    e0 = sync[0]["e_tot"]
    drift = max(abs(r["e_tot"] - e0) for r in sync) / abs(e0)
    # Measured: 3.0e-4 over the synchronised rows to t = 0.5.
    assert drift <= 1e-3, drift
