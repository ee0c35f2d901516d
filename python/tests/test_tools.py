"""Unit tests of the Python helpers (no binary needed)."""

from __future__ import annotations

import numpy as np
import pytest

import consph_tools as ct
import pou_scaling


def test_toml_values():
    assert ct.toml_value(128) == "128"
    assert ct.toml_value(3.086e18) == "3.086e+18"
    assert ct.toml_value(True) == "true"
    assert ct.toml_value("halton") == '"halton"'
    assert ct.set_args({"a.b": 1, "c": "x"}) == ["--set", "a.b=1", "--set", 'c="x"']


def test_fit_slope_recovers_power_law():
    n = np.array([32, 64, 128, 256, 512, 1024, 2048])
    assert ct.fit_slope(n, 3.0 * n ** -0.5, 256, 2048) == pytest.approx(-0.5)
    y = np.where(n >= 256, n ** -1.0, 1.0)  # points outside the range are ignored
    assert ct.fit_slope(n, y, 256, 2048) == pytest.approx(-1.0)
    with pytest.raises(ValueError):
        ct.fit_slope(n, y, 4096, None)


def test_read_diagnostics(tmp_path):
    (tmp_path / "diagnostics.csv").write_text(
        "step, time, m0_mean, m0_std\n0, 0.0, 1.001, 0.01\n1, 0.1, 1.002, 0.02\n")
    assert ct.columns(tmp_path) == ["step", "time", "m0_mean", "m0_std"]
    assert ct.step_row(tmp_path, 1)["m0_std"] == 0.02
    with pytest.raises(KeyError):
        ct.step_row(tmp_path, 5)


def test_missing_binary_message(tmp_path):
    with pytest.raises(FileNotFoundError, match="cargo build --release"):
        ct.find_binary(tmp_path / "nope")


def synthetic(slope_random=-0.5, slope_halton=-1.0, mean=1.0):
    return [{"distribution": d, "n": n, "sigma_m0": n ** s, "mean_m0": mean, "seconds": 0}
            for d, s in (("random", slope_random), ("halton", slope_halton))
            for n in pou_scaling.powers_of_two(32, 2048)]


def test_pou_checks_pass_and_fail():
    assert pou_scaling.powers_of_two(32, 2048) == [32, 64, 128, 256, 512, 1024, 2048]
    assert all(ok for _, ok, _ in pou_scaling.checks(synthetic()))
    bad = {name for name, ok, _ in pou_scaling.checks(synthetic(-0.5, -0.5)) if not ok}
    assert bad == {"slope halton"}
    bad = {name for name, ok, _ in pou_scaling.checks(synthetic(mean=1.005)) if not ok}
    assert bad == {f"mean M0 halton n={n}" for n in (256, 512, 1024, 2048)}


def test_pou_plot_and_csv(tmp_path):
    rows = synthetic()
    pou_scaling.write_csv(rows, tmp_path / "p.csv")
    assert (tmp_path / "p.csv").read_text().splitlines()[0] == \
        "distribution,n,sigma_m0,mean_m0,seconds"
    pou_scaling.plot(rows, tmp_path / "p.png", 32768)
    assert (tmp_path / "p.png").stat().st_size > 1000
