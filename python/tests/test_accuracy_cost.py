"""The accuracy-cost study (scripts/studies/accuracy_cost.py) in --quick mode.

One module-scoped run of ``accuracy_cost.study`` with the QUICK settings
(wendland_c4; none, shepard, consistent_shepard, cspm, fpm, iad0, msph;
n = 64, 100; a glass of 2048 particles; uniform_box of 4096; resolution
N = 2048, 4096, 8192; no Sod): about 30 s on 2 cores. Checked: the CSV
layout, the linear exactness of the gradient corrections, consistent
Shepard's partition of unity, positive costs, the scaling of the pair
count, the plots. ``pareto_front`` is also unit-tested without the binary.
"""

from __future__ import annotations

import csv
import itertools
import math

import pytest

from consph.studies import accuracy_cost as ac


@pytest.fixture(scope="module")
def quick(binary, tmp_path_factory):
    """The quick study: (out dir, result of study(), rows of
    accuracy_cost.csv, rows of interpolation.csv)."""
    out = tmp_path_factory.mktemp("accuracy_cost")
    lines: list[str] = []
    result = ac.study(out, **ac.QUICK, binary=binary, log=lines.append)
    print("\n".join(lines))
    with open(out / "accuracy_cost.csv", newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader)
        rows = [dict(zip(header, r)) for r in reader if r]
    with open(out / "interpolation.csv", newline="") as fh:
        interpolation = list(csv.DictReader(fh))
    return out, result, header, rows, interpolation


def _value(row, key) -> float:
    text = row[key].strip()
    assert text, f"empty {key} in {row}"
    return float(text)


def _select(rows, **match):
    out = [r for r in rows if all(r[k] == str(v) for k, v in match.items())]
    assert out, f"no row with {match}"
    return out


@pytest.mark.slow
def test_csv_layout(quick):
    _, _, header, rows, _ = quick
    assert header == list(ac.COLUMNS)
    assert len(header) == 12
    q = ac.QUICK
    expected = {(k, c, str(n), f) for k, c, n, f in itertools.product(
        q["kernels"], q["corrections"], q["neighbours"], ac.FUNCTIONS)}
    keys = [(r["kernel"], r["correction"], r["n"], r["function"]) for r in rows]
    assert len(keys) == len(expected) == len(set(keys))
    assert set(keys) == expected
    assert all(r["distribution"] == "glass" for r in rows)
    assert all(r["n_particles"] == str(q["glass_particles"]) for r in rows)
    assert all(r["sod_l1"] == "" for r in rows), "quick mode runs no Sod"


@pytest.mark.slow
def test_linear_gradients(quick):
    """cspm, fpm and msph reproduce the gradient of a linear function to
    rounding on the glass, with no fallback (MSPH measured: 0 fallbacks and
    max error 1.2e-14 at n = 64, 1.5e-14 at n = 100); the plain kernel does
    not (3.3e-2 and 1.1e-2)."""
    _, _, _, rows, interpolation = quick
    for n in ac.QUICK["neighbours"]:
        for correction in ("cspm", "fpm", "msph"):
            raw = _select(interpolation, correction=correction, n=n, function="linear")[0]
            assert float(raw["correction_fallbacks"] or 0) == 0, raw
            row = _select(rows, correction=correction, n=n, function="linear")[0]
            assert _value(row, "err_grad") < 1e-10, row
        none = _select(rows, correction="none", n=n, function="linear")[0]
        assert _value(none, "err_grad") > 1e-3, none


@pytest.mark.slow
def test_consistent_shepard_partition_of_unity(quick):
    _, _, _, rows, _ = quick
    plain = _value(_select(rows, correction="none", n=64, function="linear")[0], "sigma_m0")
    cs = _value(_select(rows, correction="consistent_shepard", n=64,
                        function="linear")[0], "sigma_m0")
    assert cs * 100 <= plain, f"sigma_m0: consistent_shepard {cs:.3e}, none {plain:.3e}"


@pytest.mark.slow
def test_costs_positive(quick):
    _, _, _, rows, _ = quick
    for row in rows:
        assert _value(row, "seconds_per_step") > 0, row
        assert _value(row, "pair_interactions") > 0, row


@pytest.mark.slow
def test_resolution_pair_exponent(quick):
    """At Zhu scaling (n ~ N^1/2) the pair count goes as N^1.5 when the
    neighbour count is proportional to n. On the random uniform_box it is
    about n - 16 (the Poisson bias of the h solve), so the pair count is
    exactly proportional to N x neighbours_mean (checked tightly) and its
    exponent against N is 1.5 plus a bias of about +0.1 at quick sizes
    (1.60 measured): checked within 0.1 below and 0.2 above 1.5."""
    out, result, _, _, _ = quick
    with open(out / "resolution_cost.csv", newline="") as fh:
        reader = csv.reader(fh)
        assert next(reader) == list(ac.RESOLUTION_COLUMNS)
        assert len([r for r in reader if r]) == len(ac.QUICK["resolution_particles"])
    exps = result["exponents"]
    assert abs(exps["pairs_per_neighbour"]) < 0.05, exps
    assert 1.4 < exps["pair_interactions"] < 1.7, exps
    assert math.isfinite(exps["seconds_per_step"]) and exps["seconds_per_step"] > 0
    summary = (out / "summary.txt").read_text()
    assert "exponent of pair_interactions" in summary


@pytest.mark.slow
def test_plots_written(quick):
    out = quick[0]
    for name in ("accuracy_cost.png", "resolution_cost.png", "summary.txt"):
        path = out / name
        assert path.is_file() and path.stat().st_size > 0, path


def test_pareto_front():
    #            0    1    2    3    4     5    6
    times = [1.0, 2.0, 3.0, 2.5, 4.0, None, 1.0]
    errors = [5.0, 3.0, 1.0, 3.5, 1.0, 0.1, 6.0]
    # 3 is beaten by 1 (faster and more accurate), 4 by 2 (same error,
    # slower), 6 by 0 (same time, larger error); 5 has no time.
    assert ac.pareto_front(times, errors) == [0, 1, 2]
    assert ac.pareto_front([3.0, 1.0, 2.0], [1.0, 3.0, 2.0]) == [1, 2, 0]
    assert ac.pareto_front([1.0, 1.0], [2.0, 2.0]) == [0, 1]  # ties both stay
    assert ac.pareto_front([], []) == []


def test_fit_exponent():
    x = [1e3, 1e4, 1e5]
    assert ac.fit_exponent(x, [3.0 * v ** 1.5 for v in x]) == pytest.approx(1.5)
    p, a = ac.fit_power_law(x, [3.0 * v ** 1.5 for v in x])
    assert a == pytest.approx(3.0)
    assert math.isnan(ac.fit_exponent([1.0], [1.0]))
