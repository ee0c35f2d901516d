"""The Poisson-summation error bound (consph.studies.convergence.poisson_bound).

The terms against values written by hand from the formulas (Sigalotti et al.
2019, the abstract's (ln 𝒩)^d/𝒩 with the harmonic number ln n + γ; the kernel
approximation's (1/6) ∇²f ∫ r² W), their monotonic dependence, and one quick
end-to-end run of the module's CLI on tiny sets (glasses of 1024 and 2048, a
lattice of 1000, a random set of 1024; about 10 s) through the binary (the
``binary`` fixture: $CONSPH_BINARY or target/release/consph; every call of
the binary goes through consph.tools.invoke with a timeout).
"""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

from consph.studies.convergence import poisson_bound as pb

GAMMA = 0.5772156649015329  # Euler-Mascheroni


def test_peak_is_the_kernels_self_contribution():
    # Wendland C4: W(0, H) = 495/(32π) / H^3, times (4π/3) H^3 = 495/24. The
    # binary prints the same figure, "(4π/3) H³ W(0) = 20.62", when it
    # refuses n < 62.
    assert pb.peak("wendland_c4") == pytest.approx(495.0 / 24.0, rel=1e-14)
    # Wendland C2: 21/(2π) (4π/3) = 14.
    assert pb.peak("wendland_c2") == pytest.approx(14.0, rel=1e-14)


def test_second_moment_by_beta_integrals_and_dehnen_aly():
    # κ2 = 4π σ ∫ q^4 (1-q)^6 (1 + 6q + 35q²/3) dq with ∫ q^a (1-q)^6 dq =
    # a! 6! / (a+7)!: 495/8 (4!6!/11! + 6·5!6!/12! + 35/3·6!6!/13!) = 2/13.
    b = lambda a: math.factorial(a) * math.factorial(6) / math.factorial(a + 7)  # noqa: E731
    by_hand = 495.0 / 8.0 * (b(4) + 6.0 * b(5) + 35.0 / 3.0 * b(6))
    assert by_hand == pytest.approx(2.0 / 13.0, rel=1e-12)
    assert pb.second_moment("wendland_c4") == pytest.approx(2.0 / 13.0, rel=1e-12)
    # Dehnen & Aly 2012, Table 1: H/h = 2.207940 with h = 2σ, ∫ r²W = 3σ².
    assert pb.second_moment("wendland_c4") == pytest.approx(3.0 / (2.0 * 2.207940) ** 2,
                                                             rel=1e-5)


def test_bound_terms_at_hand_computed_points():
    # P(n) = â0 (ln n + γ)^3 / n, S(H) = (κ2/6) H², â0 = 20.625, κ2 = 2/13.
    # n = 64: ln 64 + γ = 4.7360988; cubed 106.2337; / 64 x 20.625 = 34.2356.
    # n = 512, H = 0.1: (6.2383246 + 0.5772157)^3 = 316.59; / 512 x 20.625 = 12.7534;
    # S = (2/13)/6 x 0.01 = 2.5641e-4.
    p, s = pb.bound_terms([64, 512], [0.2, 0.1])
    assert p[0] == pytest.approx(20.625 * (math.log(64) + GAMMA) ** 3 / 64, rel=1e-12)
    assert p[0] == pytest.approx(34.2356, rel=1e-5)
    assert p[1] == pytest.approx(12.7534, rel=1e-5)
    assert s[0] == pytest.approx(2.0 / 13.0 / 6.0 * 0.04, rel=1e-12)
    assert s[1] == pytest.approx(2.5641e-4, rel=1e-4)
    # The one-dimensional form (ln n + γ)/n.
    p1, _ = pb.bound_terms(100, 0.1, dim=1)
    assert p1 == pytest.approx(20.625 * (math.log(100) + GAMMA) / 100, rel=1e-12)


def test_monotonic_dependence():
    n = np.array([64, 91, 128, 181, 256, 362, 512, 4096])
    h = np.array([0.05, 0.1, 0.2, 0.4])
    p, _ = pb.bound_terms(n, 0.1)
    assert np.all(np.diff(p) < 0)            # P falls with n (n > e^(3-γ) ≈ 11)
    _, s = pb.bound_terms(64, h)
    assert np.all(np.diff(s) > 0)            # S grows with H at fixed n
    p_h, _ = pb.bound_terms(64, h)
    assert np.all(p_h == p_h[0])             # P does not depend on H


def test_laplacian_factors():
    # sine: f = 2 + sin(2π(x+y+z)), ∇²f = -12π² sin: RMS ratio
    # (12π²/√2) / √(4 + 1/2) = 4π²; linear: 0; quadratic: ∇²f = 2 tr Q = 0.7.
    assert pb.laplacian_factor("sine") == pytest.approx(4.0 * math.pi ** 2, rel=1e-3)
    assert pb.laplacian_factor("linear") == 0.0
    q = pb.laplacian_factor("quadratic")
    assert 0.5 < q < 0.8


def test_support_radius_is_eq80():
    # n = (4π/3) H^3 N on the unit box: N = 4096, n = 64 -> H = (3.7302e-3)^(1/3) = 0.15509.
    assert pb.support_radius(64, 4096) == pytest.approx((3 * 64 / (4 * math.pi * 4096)) ** (1 / 3))
    assert pb.support_radius(64, 4096) == pytest.approx(0.15509, rel=1e-4)


@pytest.fixture(scope="module")
def quick(binary, tmp_path_factory):
    out = tmp_path_factory.mktemp("poisson_bound")
    assert pb.main(["--out", str(out), "--quick", "--binary", str(binary),
                    "--threads", "1"]) == 0
    with open(out / "poisson_bound.csv", newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader)
        rows = [dict(zip(header, r)) for r in reader if r]
    return out, header, rows


def test_quick_csv_and_figure(quick):
    out, header, rows = quick
    assert tuple(header) == pb.COLUMNS
    # glass 1024 (n = 64, 91), glass 2048 (64, 91), lattice 1000 (64, 91),
    # random 1024 (64, 91): 8 sets x n, 3 functions each.
    assert len(rows) == 24
    assert {r["distribution"] for r in rows} == {"glass", "lattice", "random"}
    assert (out / "poisson_bound.png").stat().st_size > 10_000


def test_quick_sigma_falls_with_n(quick):
    _, _, rows = quick
    for dist, n_particles in (("glass", "1024"), ("glass", "2048"), ("random", "1024")):
        sig = {int(r["n"]): float(r["sigma_m0"]) for r in rows
               if r["distribution"] == dist and r["n_particles"] == n_particles}
        # measured (glass 2048): 3.09e-3 at n = 64, 1.63e-3 at n = 91.
        assert sig[91] < sig[64], (dist, n_particles, sig)


def test_quick_lattice_sine_is_the_smoothing_term(quick):
    # On the lattice σ(M0) is round-off (measured 2.2e-16) and the error of
    # the sine is the kernel approximation's: (κ2/6) 4π² H² = 1.0122 H².
    # Measured at N = 1000, n = 64 (H = 0.2481): 5.536e-2 against 6.23e-2,
    # ratio 0.89 (the H² term is the first of W̃(k)'s expansion).
    _, _, rows = quick
    lat = [r for r in rows if r["distribution"] == "lattice" and r["function"] == "sine"]
    assert lat
    for r in lat:
        assert float(r["sigma_m0"]) < 1e-13
        ratio = float(r["err_f"]) / (2.0 / 13.0 / 6.0 * 4 * math.pi ** 2 * float(r["H"]) ** 2)
        assert 0.6 < ratio < 1.1, r


def _synthetic(sigma_of, err_of):
    """Rows of three sets (N = 4096, 8192, 16384) x n = 64, 128, 256, the
    sine only, with σ(M0) = sigma_of(n, H) and err_f = err_of(n, H)."""
    rows = []
    for n_particles in (4096, 8192, 16384):
        for n in (64, 128, 256):
            h = (3 * n / (4 * math.pi * n_particles)) ** (1 / 3)
            for function in ("linear", "sine"):
                rows.append({"distribution": "glass", "n_particles": n_particles, "n": n,
                             "H": h, "neighbours_mean": n, "function": function,
                             "sigma_m0": sigma_of(n, h), "err_f": err_of(n, h, function),
                             "err_grad": None})
    return rows


def test_fit_recovers_constants_of_data_made_from_the_bound():
    # σ = 1e-4 P(n); err_f = 1e-4 P(n) + 0.5 c_f S(H) with P, S written out.
    P = lambda n: 20.625 * (math.log(n) + GAMMA) ** 3 / n  # noqa: E731
    S = lambda h: 2.0 / 13.0 / 6.0 * h * h  # noqa: E731
    cf = {"linear": 0.0, "sine": 4.0 * math.pi ** 2}
    rows = _synthetic(lambda n, h: 1e-4 * P(n),
                      lambda n, h, f: 1e-4 * P(n) + 0.5 * cf[f] * S(h))
    fit = pb.fit_bound(rows)
    c = fit["constants"]["glass"]
    assert c["c0"] == pytest.approx(1e-4, rel=1e-9)
    assert c["c0_spread"] == pytest.approx(1.0, rel=1e-9)
    assert c["cp"] == pytest.approx(1e-4, rel=1e-3)
    assert c["cs"] == pytest.approx(0.5, rel=2e-3)   # c_f of the sine: 4π² to 1e-3
    v = pb.verdict(fit)["glass"]
    assert v["holds"] and v["holds_sigma"] and v["holds_err_f"]
    assert v["derived_sigma"] == 1.0


def test_verdict_rejects_a_steeper_n_dependence():
    # σ ∝ n^-1 (slope -1) against P's ≈ -0.47 over n = 64..256: refused;
    # σ independent of H at fixed n, as P is: accepted.
    rows = _synthetic(lambda n, h: 0.2 / n, lambda n, h, f: 0.2 / n)
    v = pb.verdict(pb.fit_bound(rows))["glass"]
    assert all(e["sigma_measured"] == pytest.approx(-1.0) for e in v["n_slopes"])
    assert all(not e["sigma_agrees"] for e in v["n_slopes"])
    assert all(e["sigma_agrees"] for e in v["h_slopes"])
    assert v["holds_sigma"] is False and v["holds"] is False


def test_gresho_points_read_the_convergence_csv(tmp_path):
    from consph.studies.convergence.measure import COLUMNS
    from consph.studies.accuracy_cost.measure import write_csv
    rows = [{"problem": "gresho", "series": "zhu64", "correction": "none", "n_particles": 1024,
             "n": 64.0, "err_l1": 0.29, "sigma_m0": 0.011, "h_mean": 0.31},
            {"problem": "sound_wave", "series": "zhu64", "n_particles": 2048, "n": 64.0,
             "err_l1": 0.05, "sigma_m0": 4e-7, "h_mean": 0.08}]
    write_csv(tmp_path / "convergence.csv", COLUMNS, rows)
    points = pb.gresho_points(tmp_path / "convergence.csv")
    assert points == [{"n_particles": 1024.0, "n": 64.0, "sigma_m0": 0.011, "err_l1": 0.29,
                       "h": 0.31, "series": "zhu64", "correction": "none"}]


def test_gresho_verdict_compares_slopes_with_the_particle_term():
    ns = np.array([64.0, 103.0, 164.0, 253.0, 375.0])
    hs = 0.3 * (ns / 64.0) ** -0.5
    zhu = [{"series": "zhu64", "n_particles": 1024 * (k + 1), "n": n, "h": h,
            "sigma_m0": 2e-4 * float(pb.particle_term(n)), "err_l1": 0.1}
           for k, (n, h) in enumerate(zip(ns, hs))]
    # Fixed n: σ(M0) independent of H agrees; one falling as H (slope 1) does not.
    flat = [{"series": "fixed64", "n_particles": 1024 * (k + 1), "n": 64.0, "h": h,
             "sigma_m0": 1e-2, "err_l1": 0.2} for k, h in enumerate(hs)]
    steep = [{**p, "series": "fixed200", "n": 200.0, "sigma_m0": 1e-2 * p["h"]} for p in flat]
    # Consistent Shepard corrects M0 itself: left out.
    cs = [{**p, "series": "zhu64_cs", "correction": "consistent_shepard", "sigma_m0": 1e-5}
          for p in zhu]
    rows = {r["series"]: r for r in pb.gresho_verdict(zhu + flat + steep + cs)}
    assert set(rows) == {"zhu64", "fixed64", "fixed200"}
    z = rows["zhu64"]
    assert z["against"] == "n" and z["agrees"]
    assert z["measured"] == pytest.approx(z["predicted"], abs=1e-12)
    assert z["c0"] == pytest.approx(2e-4, rel=1e-12)
    assert rows["fixed64"]["against"] == "H" and rows["fixed64"]["agrees"]
    assert rows["fixed64"]["measured"] == pytest.approx(0.0, abs=1e-12)
    assert rows["fixed200"]["measured"] == pytest.approx(1.0, abs=1e-12)
    assert not rows["fixed200"]["agrees"]
    assert "fixed200" in pb.gresho_summary(list(rows.values()))
