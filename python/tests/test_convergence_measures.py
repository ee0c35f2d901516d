"""The convergence study's measures without the binary: the error measures
on synthetic snapshots whose exact answer is known by construction (the
exact fields written from the problems' definitions: Gresho & Chan 1990's
v_phi, the linear sound wave), the damping-rate fit, the exponent fits, the
cost to a target, the series' neighbour numbers and the slab condition.
"""

from __future__ import annotations

import math

import h5py
import numpy as np
import pytest
from synthetic import write_snapshot

from consph.studies.convergence import cases, errors, fits


def _with_header(path, box, parameters=None):
    with h5py.File(path, "a") as f:
        f["Header"].attrs["BoxSize"] = np.asarray(box, float)
        g = f.create_group("Parameters")
        for key, value in (parameters or {}).items():
            g.attrs[key] = value
    return path


def _vortex(tmp_path, shift=0.0, n=4000, seed=1):
    rng = np.random.default_rng(seed)
    pos = rng.random((n, 3))
    dx, dy = pos[:, 0] - 0.5, pos[:, 1] - 0.5
    r = np.hypot(dx, dy)
    # Written from Gresho & Chan's profile, not from errors.gresho_velocity.
    v_phi = np.where(r < 0.2, 5 * r, np.where(r < 0.4, 2 - 5 * r, 0.0)) + shift
    vel = np.stack([-v_phi * dy / r, v_phi * dx / r, np.zeros(n)], axis=1)
    path = write_snapshot(tmp_path / f"vortex_{shift}.hdf5", 1.0, pos, 1.0 / n,
                          Velocities=vel, SmoothingLength=np.full(n, 0.1))
    return _with_header(path, [1.0, 1.0, 1.0])


def test_gresho_errors_vanish_for_the_exact_vortex(tmp_path):
    e = errors.gresho_errors(_vortex(tmp_path))
    assert e["err_l1"] < 1e-16 and e["err_secondary"] < 1e-16  # measured 2.4e-17, 2.1e-17
    assert e["h"] == pytest.approx(0.1)


def test_gresho_errors_of_a_uniform_offset_are_the_offset(tmp_path):
    # v_phi + 0.01 everywhere: both L1 measures are 0.01 exactly (the binned
    # one over r < 0.5, which every bin's mass weights).
    e = errors.gresho_errors(_vortex(tmp_path, shift=0.01))
    assert e["err_l1"] == pytest.approx(0.01, rel=1e-12)
    assert e["err_secondary"] == pytest.approx(0.01, rel=1e-12)


def _wave(path, t, amplitude=1e-4, c=1.0, decay=0.0, left=0.0, n=4096, seed=2):
    """A wave snapshot: delta rho / rho = a(t) sin(k (x - c t)) plus a
    left-moving part of relative size *left*, v_x their eigenvectors; x
    evenly spaced (so that the discrete Fourier projection is exact), y and
    z random."""
    rng = np.random.default_rng(seed)
    pos = rng.random((n, 3)) * [1.0, 0.25, 0.25]
    pos[:, 0] = (np.arange(n) + 0.5) / n
    k = 2 * math.pi
    a = amplitude * math.exp(-decay * t)
    right_phase = np.sin(k * (pos[:, 0] - c * t))
    left_phase = np.sin(k * (pos[:, 0] + c * t))
    rho = 1.0 + a * right_phase + left * a * left_phase
    vx = c * a * right_phase - c * left * a * left_phase
    vel = np.stack([vx, np.zeros(n), np.zeros(n)], axis=1)
    write_snapshot(path, t, pos, 1.0 / n, Density=rho, Velocities=vel,
                   SmoothingLength=np.full(n, 0.05))
    # gamma 5/3, P0 0.6, rho0 1: c = 1.
    return _with_header(path, [1.0, 0.25, 0.25],
                        {"initial_conditions.amplitude": amplitude,
                         "initial_conditions.pressure": 0.6 * c * c,
                         "initial_conditions.density": 1.0,
                         "eos.gamma": 5.0 / 3.0})


def test_wave_errors_vanish_for_the_exact_wave(tmp_path):
    m = errors.wave_mode(_wave(tmp_path / "w.hdf5", 0.37))
    assert m["err_l1"] < 2e-12  # measured 4.2e-13 (rounding of 1 + 1e-4 sin, over A)
    assert m["err_secondary"] < 1e-15  # measured 0
    assert m["c"] == pytest.approx(1.0, rel=1e-15)


def test_damping_rate_of_a_decaying_wave(tmp_path):
    run = tmp_path / "run"
    for i, t in enumerate(np.linspace(0.0, 1.0, 11)):
        _wave(run / f"snapshot_{i:04d}.hdf5", t, decay=0.3, left=0.05)
    e = errors.sound_wave_errors(run)
    # The right-moving invariant ignores the 5 % left-moving part (whose beat
    # would otherwise modulate |rho_k| by 10 %).
    assert e["damping_rate"] == pytest.approx(0.3, abs=3e-15)  # measured 0.3 - 7.2e-16
    assert e["time"] == pytest.approx(1.0)


def test_fits_recover_a_power_law():
    n = [1000, 2000, 4000, 8000, 16000, 32000]
    rows = [{"problem": "p", "series": "s", "n_particles": x, "err_l1": 3.0 * x ** -0.75,
             "err_secondary": 1.0, "h_mean": x ** (-1 / 3), "seconds": 1e-3 * x, "n": 64}
            for x in n]
    e = fits.exponents(rows)[("p", "s")]
    assert e["N"] == pytest.approx(-0.75, abs=1e-12)
    assert e["N_last_decade"] == pytest.approx(-0.75, abs=1e-12)
    assert e["H"] == pytest.approx(2.25, abs=1e-12)
    assert e["seconds"] == pytest.approx(-0.75, abs=1e-12)
    reach = fits.cost_to_reach(rows, "p", "s", 3.0 * 5000 ** -0.75)
    assert reach["measured_n_particles"] == 8000
    assert reach["n_particles"] == pytest.approx(5000, rel=1e-12)
    assert reach["seconds"] == pytest.approx(5.0, rel=1e-12)
    assert fits.cost_to_reach(rows, "p", "s", 1e-9) is None


def test_flattening_compares_the_last_decades():
    rows = []
    for x in (1000, 3000, 10000, 30000):
        rows.append({"problem": "g", "series": "fixed64", "n_particles": x,
                     "err_l1": 0.01 + x ** -1.0, "h_mean": 1, "seconds": 1})
        rows.append({"problem": "g", "series": "zhu64", "n_particles": x,
                     "err_l1": x ** -0.5, "h_mean": 1, "seconds": 1})
    f = fits.flattening(fits.exponents(rows), "g")
    assert f["zhu"] == pytest.approx(-0.5, abs=1e-12)
    assert f["flattens"] and f["ratio"] < 0.5


def test_series_neighbour_numbers_and_lattices():
    zhu = cases.SERIES_BY_NAME["zhu128"]
    assert zhu.n(4 * 1024, 1024) == 256.0
    assert cases.SERIES_BY_NAME["fixed200"].n(35152, 1024) == 200.0
    assert cases.slab_particles((8, 26), 2) == (1024, 35152)
    assert cases.wave_particles((8, 26)) == (2048, 70304)  # 32 x 8 x 8, 104 x 26 x 26
    assert cases.tube_particles((8, 18)) == (9216, 104976)  # the Sod scene's 72x36x36 + 36x18x18
    gresho = cases.FULL["gresho"]
    assert math.log10(gresho.particles[-1] / gresho.particles[0]) >= 1.5
    wave = cases.FULL["sound_wave"]
    assert math.log10(wave.particles[-1] / wave.particles[0]) >= 1.5


def test_the_slab_condition_refuses_a_thin_slab():
    cases.check_slab(cases.FULL["gresho"], cases.SERIES)
    thin = cases.Problem("gresho", (1.0, 1.0, 1.0), cases.slab_particles((8,), 1))
    with pytest.raises(ValueError, match="H cap would bind"):
        cases.check_slab(thin, cases.SERIES)


def test_extrapolation_to_a_target_follows_the_last_decade():
    rows = [{"problem": "g", "series": "s", "n_particles": x, "err_l1": 3.0 * x ** -0.75,
             "seconds": 1e-3 * x ** 1.5, "h_mean": 1.0, "n": 64}
            for x in (1000, 4000, 16000)]
    g = fits.extrapolate_to(rows, "g", "s", 3.0 * 1e6 ** -0.75)
    assert g["n_particles"] == pytest.approx(1e6, rel=1e-9)
    assert g["seconds"] == pytest.approx(1e-3 * 1e9, rel=1e-9)
    assert g["p"] == pytest.approx(-0.75, abs=1e-12) and g["q"] == pytest.approx(1.5, abs=1e-12)
    flat = [{**r, "err_l1": 0.1} for r in rows]
    assert fits.extrapolate_to(flat, "g", "s", 0.01) is None


def _gresho_zhu64_rows() -> list[dict]:
    """Synthetic convergence.csv rows: Gresho, zhu64, every full-study N."""
    return [{"problem": "gresho", "series": "zhu64", "n_particles": n, "n": 64.0,
             "err_l1": 0.3 * (n / 1024) ** -0.3, "err_secondary": 0.3, "sigma_m0": 0.01,
             "seconds": n / 1000, "updates": 10 * n, "pair_interactions": 100 * n,
             "h_mean": 0.3 * (n / 1024) ** (-1 / 6), "steps": 10}
            for n in cases.FULL["gresho"].particles]


def test_report_only_keeps_the_cases_outside_its_selection(tmp_path):
    from consph.studies.accuracy_cost.measure import read_csv, write_csv
    from consph.studies.convergence import measure, study  # study: the function
    rows = _gresho_zhu64_rows()
    other = {**rows[0], "problem": "sound_wave", "n_particles": 2048}
    write_csv(tmp_path / "convergence.csv", measure.COLUMNS, rows + [other])
    result = study(tmp_path, problems=["gresho"], series=["zhu64", "fixed64"],
                         report_only=True, plot=False, log=lambda *_: None)
    assert len(result["rows"]) == len(rows)
    assert len(result["notes"]) == len(rows)  # fixed64: not run yet, each N
    kept = read_csv(tmp_path / "convergence.csv")
    assert {(r["problem"], int(r["n_particles"])) for r in kept} >= {("sound_wave", 2048)}
    assert len(kept) == len(rows) + 1
    assert "zhu64" in (tmp_path / "summary.txt").read_text()


def test_max_particles_runs_no_case_above_it(tmp_path):
    import sys
    from consph.studies.accuracy_cost.measure import write_csv
    from consph.studies.convergence import measure, study  # study: the function
    done = _gresho_zhu64_rows()
    write_csv(tmp_path / "convergence.csv", measure.COLUMNS, done)
    # Every fixed64 case is above the cap, so none runs: a binary that would
    # fail any run (the python interpreter) is never called.
    result = study(tmp_path, problems=["gresho"], series=["zhu64", "fixed64"], resume=True,
                   binary=sys.executable, plot=False, max_particles=1000,
                   log=lambda *_: None)
    assert len(result["rows"]) == len(done)
    assert result["notes"] == [f"gresho fixed64 N={n}: not run (above --max-particles 1000)"
                               for n in cases.FULL["gresho"].particles]
