"""The thin-slab study, reduced (scripts/studies/thin_slab.py --quick:
N = 16384 at n = 64 in a 1 x 1 x 0.125 slab and in the unit cube, on 1 and
2 ranks; four runs, under 40 s).

Only the shape of the result is asserted (no wall-time bound): every ratio
finite and positive, and the counts that do not depend on the clock -- the
neighbour pairs and the h solve's iterations -- alike in slab and cube.
"""

from __future__ import annotations

import math

import pytest

from consph.studies import thin_slab as ts


@pytest.mark.slow
def test_thin_slab_quick(binary, tmp_path_factory):
    lines = []
    rows = ts.sweep(tmp_path_factory.mktemp("thin_slab"), quick=True, timeout=300,
                    log=lines.append)
    rat = ts.ratios(rows)
    report = "\n".join(["", *lines, ts.table(rows, rat)])
    print(report)
    assert len(rows) == 4 and len(rat) == 2, report
    for r in rows:
        assert r["n_particles"] == ts.QUICK[0], report
        for s in ts.present(rows):
            assert math.isfinite(r[f"{s}_ns_per_pair"]) and r[f"{s}_ns_per_pair"] > 0, report
        assert r["kernel_evaluations"] >= r["pairs"], report
    slab, cube = rows[0], rows[1]
    # The same pairs per particle: measured 55.4 (slab) and 56.0 (cube)
    # neighbours within H at n = 64 (the mass-weighted count is n).
    assert abs(slab["neighbours_mean"] / cube["neighbours_mean"] - 1) < 0.05, report
    # The uniform box has no correction: its moments ride on the loops.
    assert ts.present(rows) == ["density", "force"], report
    for q in rat:
        for k in ("density", "force", "iterations"):
            assert math.isfinite(q[k]) and q[k] > 0, report
        # The h solve does not bisect against its cap in the slab:
        # measured 1.00 times the cube's iterations per particle.
        assert q["iterations"] < 1.3, report
