"""The partition-of-unity experiment, reduced: N = 32^3, n = 256 ... 2048.

sigma(M0) must fall as n^-1/2 for random (Poisson) particles and about as
n^-1 for a halton (low-discrepancy) set, and mean M0 stay near 1
(ranges in scripts/studies/pou_scaling.py). Eight runs of the binary.
"""

from __future__ import annotations

import pytest

from consph.studies import pou_scaling

N = 32 ** 3
NS = [256, 512, 1024, 2048]


@pytest.mark.slow
def test_pou_scaling_reduced(scene, tmp_path_factory):
    out = tmp_path_factory.mktemp("pou_scaling")
    lines = []
    rows = pou_scaling.sweep(out, N, NS, log=lines.append)
    pou_scaling.write_csv(rows, out / "pou_scaling.csv")
    print("\n".join(lines))
    results = pou_scaling.checks(rows, fit_min=256, fit_max=2048)
    report = "\n".join(f"{'PASS' if ok else 'FAIL'} {name}: {detail}"
                       for name, ok, detail in results)
    print(report)
    assert all(ok for _, ok, _ in results), "\n" + "\n".join(lines) + "\n" + report
