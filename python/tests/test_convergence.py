"""The convergence study (scripts/studies/convergence.py) in --quick mode.

One module-scoped run of ``convergence.study(quick=True)``: the Gresho vortex
(1 x 1 x 2 slabs of 1024, 1458, 2000 to t = 0.25) and the sound wave (2048,
2916, 4000 to t = 0.3), each with the fixed n = 64, the Zhu n_ref = 64 and the Zhu + CSPM
series (18 runs, under two minutes on 2 cores). Checked: the CSV layout, the
shape the issue asks of the quick study (at the largest N the Zhu error
below the fixed-n error; exponents finite and negative), positive costs,
the summary and the plots, and ``--resume``.
"""

from __future__ import annotations

import csv
import math

import pytest

from consph.studies import convergence
from consph.studies.convergence import cases, fits, measure

#: Seconds before a quick-study run counts as hung.
RUN_TIMEOUT = 300

# About a minute of runs: the full tier's (scripts/test), not --fast.
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def quick(binary, tmp_path_factory):
    out = tmp_path_factory.mktemp("convergence")
    lines: list[str] = []
    result = convergence.study(out, quick=True, binary=binary, timeout=RUN_TIMEOUT,
                               log=lines.append)
    print("\n".join(lines))
    with open(out / "convergence.csv", newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader)
        rows = [dict(zip(header, r)) for r in reader if r]
    return out, result, header, rows


def _rows(rows, problem, series):
    return sorted((r for r in rows if r["problem"] == problem and r["series"] == series),
                  key=lambda r: int(r["n_particles"]))


def test_every_case_ran_and_the_csv_has_the_issue_columns(quick):
    out, result, header, rows = quick
    assert result["notes"] == []
    assert tuple(header) == measure.COLUMNS
    expected = {(p, s, n) for p, problem in cases.QUICK.items() for s in cases.QUICK_SERIES
                for n in problem.particles}
    assert {(r["problem"], r["series"], int(r["n_particles"])) for r in rows} == expected
    for r in rows:
        for key in ("err_l1", "err_secondary", "sigma_m0", "seconds", "updates",
                    "pair_interactions", "h_mean"):
            assert math.isfinite(float(r[key])) and float(r[key]) > 0, (key, r)
        assert int(r["updates"]) >= int(r["n_particles"])


def test_zhu_scaling_sets_n(quick):
    _, _, _, rows = quick
    for problem, p in cases.QUICK.items():
        for r in _rows(rows, problem, "zhu64"):
            want = 64 * math.sqrt(int(r["n_particles"]) / p.particles[0])
            assert float(r["n"]) == pytest.approx(want, abs=0.005)
        assert {float(r["n"]) for r in _rows(rows, problem, "fixed64")} == {64.0}


@pytest.mark.parametrize("problem", sorted(cases.QUICK))
def test_the_zhu_error_is_below_the_fixed_n_error_at_the_largest_n(quick, problem):
    _, _, _, rows = quick
    zhu, fixed = _rows(rows, problem, "zhu64")[-1], _rows(rows, problem, "fixed64")[-1]
    assert float(zhu["err_l1"]) < float(fixed["err_l1"]), (zhu, fixed)


@pytest.mark.parametrize("problem", sorted(cases.QUICK))
def test_the_exponents_are_finite_and_negative(quick, problem):
    _, _, _, rows = quick
    exps = fits.exponents(rows)
    for series in cases.QUICK_SERIES:
        p = exps[(problem, series)]["N"]
        if (problem, series) == ("sound_wave", "fixed64"):
            # At fixed n = 64 the wave's error does not fall at all (the
            # zeroth-order floor, the study's point): measured p = +0.010,
            # L1 = 0.0585 of A at every N.
            assert math.isfinite(p) and abs(p) < 0.05, p
            continue
        # Measured: Gresho -0.33, -1.03, -0.98; the wave's Zhu -2.9, CSPM -1.7.
        assert math.isfinite(p) and p < 0, (problem, series, p)


def test_the_sound_wave_damping_rate_is_measured(quick):
    _, _, _, rows = quick
    for r in _rows(rows, "sound_wave", "fixed64"):
        assert math.isfinite(float(r["damping_rate"]))


def test_summary_and_plots(quick):
    out, result, _, _ = quick
    text = (out / "summary.txt").read_text()
    assert "Exponents p" in text and "gresho" in text and "sound_wave" in text
    assert "Gresho L1 = 0.02" in text
    for name in ("convergence_n.png", "convergence_cost.png"):
        assert (out / name).stat().st_size > 10_000


def test_resume_keeps_the_cases_already_run(quick, binary):
    out, _, _, rows = quick
    lines: list[str] = []
    again = convergence.study(out, quick=True, binary=binary, resume=True, plot=False,
                              timeout=RUN_TIMEOUT, log=lines.append)
    assert len(again["rows"]) == len(rows)
    assert [float(r["seconds"]) for r in again["rows"]] == [float(r["seconds"]) for r in rows]
