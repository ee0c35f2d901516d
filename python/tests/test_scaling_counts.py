"""The decomposition's counts against ranks and N per rank, reduced
(scripts/studies/scaling_counts.py --quick: the collapse at N = 2000 and
4000, the periodic box at 2048 and 4096, on 2, 4 and 8 ranks; twelve runs,
under a minute).

The counts do not depend on the clock, so the figures in the comments are
those of every run of the same binary.
"""

from __future__ import annotations

import math

import pytest

from consph.studies import scaling_counts as sc


@pytest.mark.slow
def test_scaling_counts_quick(binary, tmp_path_factory):
    out = tmp_path_factory.mktemp("scaling_counts")
    lines = []
    rows = sc.sweep(out, quick=True, timeout=600, log=lines.append)
    laws = sc.fits(rows)
    sc.write_csv(rows, out / "scaling_counts.csv")
    report = "\n" + "\n".join(lines) + "\n" + sc.table(rows, laws)
    print(report)
    assert len(rows) == 12, report
    for r in rows:
        assert all(math.isfinite(v) and v >= 0 for v in r.values()
                   if isinstance(v, float)), report
        assert r["ghosts_per_rank"] > 0 and r["bytes_per_rank"] > 0, report
        assert r["halo_rounds"] >= 1 and r["imbalance"] >= 1.0, report
        # Measured: at most 1.05 (collapse, N = 2000, 8 ranks).
        assert r["imbalance"] < 1.15, report
    for r in (r for r in rows if r["scene"] == "collapse"):
        assert r["exported_nodes_per_rank"] > 0, report
    for n in sc.QUICK_N["box"]:
        box = sorted((r for r in rows if r["scene"] == "box" and r["n"] == n),
                     key=lambda r: r["ranks"])
        total = [r["ghosts_per_rank"] * r["ranks"] for r in box]
        share = [r["ghosts_over_owned"] for r in box]
        # At fixed N more ranks hold more ghosts, and more of them per owned
        # particle (N = 4096: 0.80, 2.02, 3.73 of owned on 2, 4, 8 ranks).
        assert all(a < b for a, b in zip(total, total[1:])), report
        assert all(a < b for a, b in zip(share, share[1:])), report
    for f in laws:
        if f["count"] in ("ghosts_per_rank", "bytes_per_rank") or (
                f["scene"] == "collapse" and f["count"] == "exported_nodes_per_rank"):
            assert all(math.isfinite(f[k]) for k in ("A", "a_ranks", "b_n_per_rank")), report
        if f["count"] == "ghosts_per_rank":
            # The surface law, b = 2/3: measured 0.643 (collapse), 0.645 (box).
            assert 0.57 < f["b_n_per_rank"] < 0.75, report
