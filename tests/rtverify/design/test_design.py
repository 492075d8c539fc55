"""Tests of rtverify.design: bandwidth, weights, PD/H∞/H2 designs, orders, insensitivity."""

from __future__ import annotations

import dataclasses
import math

import control
import numpy as np
import pytest

from rtverify.design import (DEFAULT_DELTA_FACTOR, DEFAULT_EPS_REL, DEFAULT_W2_REL, NORM_TOL,
                             MixedSensitivityWeights, alpha3_for, bandwidth, closed_loop_max_real,
                             design_controller, design_h2, design_hinf, hinf_exists, max_rho,
                             pd_bandwidth, pd_closed_loop, remove_pole_factor, scale_controller)
from rtverify.design._riccati import central_hinf_controller
from rtverify.design._verify import freqresp_siso

OMEGA0_TABLE = [100.0 * k for k in range(1, 11)]


# ---------------------------------------------------------------- bandwidth, α3
def test_pd_bandwidth_matches_paper_closed_form():
    r = pd_bandwidth(1.0)
    assert r.omega_b_rad_s == pytest.approx(math.sqrt(2 + 1.5 * math.sqrt(2)), rel=1e-10)
    assert r.omega_b_rad_s == pytest.approx(2.0301, abs=1e-4)
    assert r.alpha_b == pytest.approx(math.sqrt(2 / 3), rel=1e-10)
    assert r.peak == pytest.approx(2 / math.sqrt(3), rel=1e-10)


def test_first_bandwidth_definition_matches_paper():
    # α_b = 1/√2 (absolute): ω_b = √(3 + √10) ω0 ≈ 2.4824 ω0
    T = pd_closed_loop(1.0)
    r = bandwidth(T, level=(1 / math.sqrt(2)) / (2 / math.sqrt(3)))
    assert r.omega_b_rad_s == pytest.approx(math.sqrt(3 + math.sqrt(10)), rel=1e-9)


@pytest.mark.parametrize("w0", [1.0, 400.0, 1000.0])
def test_bandwidth_scales_with_omega0(w0):
    assert pd_bandwidth(w0).omega_b_rad_s / w0 == pytest.approx(pd_bandwidth(1.0).omega_b_rad_s,
                                                                rel=1e-7)


def test_alpha3_passes_through_bandwidth_point():
    for m3 in (1, 2):
        W = MixedSensitivityWeights(400.0, m3=m3)
        wb = pd_bandwidth(400.0)
        assert abs(W.W3inv()(1j * wb.omega_b_rad_s)) == pytest.approx(wb.alpha_b, rel=1e-10)
    assert alpha3_for(1) == pytest.approx(math.sqrt(2 + math.sqrt(2)), rel=1e-10)  # ≈ 1.848 ("≈ 2")


# ---------------------------------------------------------------- weights and plant
@pytest.mark.parametrize("m1,m3", [(1, 1), (2, 1), (3, 1), (1, 2), (2, 2), (3, 2)])
def test_generalized_plant_frequency_response(m1, m3):
    W = MixedSensitivityWeights(400.0, rho=0.7, m1=m1, m3=m3)
    P = W.plant(shifted=True)
    G = W.G(shifted=True)
    for w in [3.0, 400.0, 5e4]:
        s = 1j * w
        g, w1 = G(s), W.W1()(s)
        w3g = (s / 400.0 + 1) ** m3 / W.alpha3 * g
        expected = np.array([[w1, -w1 * g], [0, W.w2], [0, w3g], [1, -g]])
        np.testing.assert_allclose(P(s), expected, rtol=1e-8, atol=1e-10 * abs(expected).max())


def test_W1_corner_and_asymptotes():
    W = MixedSensitivityWeights(400.0, rho=0.5, m1=2)
    assert W.omega1_rad_s == pytest.approx(400.0 / 10**2.5)
    assert abs(W.W1()(0)) == pytest.approx(0.5 * 10**5)
    assert abs(W.W1()(1e12j)) == pytest.approx(0.5 / 4, rel=1e-6)


@pytest.mark.parametrize("kw,name", [
    ({"m1": 0}, "m1"), ({"m1": 4}, "m1"), ({"m1": 2.5}, "m1"), ({"m3": 3}, "m3"),
    ({"m3": 0}, "m3"), ({"omega0_rad_s": 0.0}, "omega0_rad_s"),
    ({"omega0_rad_s": -1.0}, "omega0_rad_s"), ({"omega0_rad_s": math.inf}, "omega0_rad_s"),
    ({"omega0_rad_s": math.nan}, "omega0_rad_s"), ({"rho": math.nan}, "rho"),
    ({"rho": -1.0}, "rho"), ({"w2_rel": 0.0}, "w2_rel"), ({"eps_rel": -1e-3}, "eps_rel"),
    ({"eps_rel": math.inf}, "eps_rel"), ({"alpha3": math.inf}, "alpha3"),
])
def test_bad_weight_parameters_raise_naming_the_parameter(kw, name):
    args = {"omega0_rad_s": 400.0, **kw}
    with pytest.raises(ValueError, match=name):
        MixedSensitivityWeights(**args)


@pytest.mark.parametrize("kind", ["pd", "hinf", "h2"])
def test_design_controller_rejects_bad_parameters(kind):
    with pytest.raises(ValueError, match="omega0_rad_s"):
        design_controller(kind, 0.0)
    with pytest.raises(ValueError, match="omega0_rad_s"):
        design_controller(kind, math.inf)
    with pytest.raises(TypeError, match="bogus"):
        design_controller(kind, 400.0, bogus=1)
    if kind != "pd":
        with pytest.raises(ValueError, match="m1"):
            design_controller(kind, 400.0, m1=4)
        with pytest.raises(ValueError, match="m3"):
            design_controller(kind, 400.0, m3=3)


def test_unknown_kind():
    with pytest.raises(ValueError, match="kind"):
        design_controller("lqg", 400.0)


# ---------------------------------------------------------------- existence test
def test_existence_test_brackets_a_verified_controller():
    W = MixedSensitivityWeights(1.0)
    rs = max_rho(W)
    assert rs.rho_upper - rs.rho <= 1e-9 * rs.rho_upper
    assert hinf_exists(W.with_(rho=rs.rho).plant(), 1, 1, 1.0).feasible
    assert not hinf_exists(W.with_(rho=rs.rho * 1.001).plant(), 1, 1, 1.0).feasible
    # at a feasible rho the central controller achieves the bound on the true 1/s²
    # (independent evaluation; on the shifted plant the evaluation below ω ≈ ε is limited by
    # the controller's double-precision accuracy, see docs/design.md)
    Wd = W.with_(rho=0.99 * rs.rho)
    K = central_hinf_controller(Wd.plant(), 1, 1, 1.0)
    from rtverify.design import weighted_hinf_norm
    assert weighted_hinf_norm(Wd, K)[0] < 1.0 + 1e-4
    assert closed_loop_max_real(Wd, K) < 0
    # and 1 % above ρ* the central formula no longer gives a stabilising controller
    # (independent closed-loop eigenvalues), as the existence test says
    Wu = W.with_(rho=1.01 * rs.rho)
    assert closed_loop_max_real(Wu, central_hinf_controller(Wu.plant(), 1, 1, 1.0)) > 0


def test_rho_independent_of_omega0_unscaled_riccati_at_200():
    # the unscaled problem at 200 rad/s is still solvable in double precision
    a = max_rho(MixedSensitivityWeights(200.0), scaled=False).rho
    b = max_rho(MixedSensitivityWeights(200.0)).rho
    assert a == pytest.approx(b, rel=1e-3)


# ---------------------------------------------------------------- designs
@pytest.fixture(scope="module")
def designs400():
    return {k: design_controller(k, 400.0) for k in ("pd", "hinf", "h2")}


def test_paper_dimensions_2_6_8(designs400):
    assert [designs400[k].dimension for k in ("pd", "hinf", "h2")] == [2, 6, 8]
    assert designs400["hinf"].details["full_order"] == 4


def test_results_are_frozen_and_consistent(designs400):
    r = designs400["hinf"]
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.rho = 1.0
    assert isinstance(r.controller, control.StateSpace)
    assert r.force_controller.order == r.order
    w = np.array([40.0, 400.0, 4000.0])
    np.testing.assert_allclose(r.force_controller.frequency_response(w),
                               freqresp_siso(r.controller, w), rtol=1e-9)
    d = r.as_dict()
    assert d["dimension"] == 6 and len(d["A"]) == 3


def test_pd_design(designs400):
    r = designs400["pd"]
    assert r.details["delta_rad_s"] == pytest.approx(DEFAULT_DELTA_FACTOR * 400.0)
    K = r.controller
    kd, kp, delta = 800.0, 160000.0, 4e5
    s = 1j * np.array([10.0, 400.0, 4e4])
    np.testing.assert_allclose(freqresp_siso(K, s.imag), kp + kd * delta * s / (s + delta),
                               rtol=1e-10)
    # PD's |T| exceeds |W3^-1| by 2/α3 at high frequency: no ρ exists
    assert math.isnan(r.rho)
    assert r.details["norm_without_W1"] > 1.0


@pytest.mark.parametrize("kind", ["pd", "hinf", "h2"])
def test_nominal_closed_loop_stable_with_expected_bandwidth(designs400, kind):
    r = designs400[kind]
    assert r.stable and r.verified
    # stability re-checked here from the true 1/s² loop, unscaled
    cl = control.feedback(control.series(r.controller, control.tf([1], [1, 0, 0])), 1)
    assert np.max(control.poles(control.ss(cl)).real) < 0
    ratio = r.bandwidth_rad_s / 400.0
    expected = {"pd": (2.02, 2.05), "hinf": (1.8, 1.92), "h2": (1.38, 1.5)}[kind]
    assert expected[0] < ratio < expected[1]


def test_pd_bandwidth_tends_to_ideal_for_large_delta():
    r = design_controller("pd", 400.0, delta_rad_s=1e9)
    assert r.bandwidth_rad_s / 400.0 == pytest.approx(pd_bandwidth(1.0).omega_b_rad_s, rel=1e-5)


def test_hinf_achieves_the_bound(designs400):
    r = designs400["hinf"]
    assert r.achieved_norm <= 1.0 + 1e-3
    assert r.achieved_norm > 0.99        # near-optimal: the bound is active
    assert r.details["norm_at_rho_star"] == pytest.approx(1.0, abs=2e-3)


def test_reduced_controller_is_the_limit_of_the_full_order_one():
    # K(s)(1 + s/p_v) with the vanishing pole removed approaches the full controller in the band
    W = MixedSensitivityWeights(1.0)
    rs = max_rho(W).rho
    wb = np.geomspace(0.1, 10, 20)
    errs = []
    for bo in (4e-3, 1e-3):
        K = central_hinf_controller(W.with_(rho=rs * (1 - bo)).plant(), 1, 1, 1.0)
        p = np.linalg.eigvals(np.asarray(K.A))
        pv = float(p.real[np.argmax(np.abs(p)) if bo < 5e-4 else 0])
        from rtverify.design._reduce import identify_vanishing_pole
        K2 = central_hinf_controller(W.with_(rho=rs * (1 - 2 * bo)).plant(), 1, 1, 1.0)
        pv = identify_vanishing_pole(K, K2, 2.0)
        assert pv is not None and pv < -100
        Kr = remove_pole_factor(K, pv)
        assert Kr.nstates == 3
        errs.append(np.max(np.abs(freqresp_siso(Kr, wb) / freqresp_siso(K, wb) - 1)))
    assert errs[1] < errs[0] and errs[1] < 0.01


def test_scale_controller_is_exact():
    K = control.ss([[-2.0, 1.0], [0.0, -3.0]], [[1.0], [2.0]], [[1.0, -1.0]], [[0.5]])
    Ks = scale_controller(K, 400.0)
    w = np.array([1.0, 40.0, 4000.0])
    np.testing.assert_allclose(freqresp_siso(Ks, w), 400.0**2 * freqresp_siso(K, w / 400.0),
                               rtol=1e-12)


# ---------------------------------------------------------------- H2: paper vs genuine
def test_h2_gamma_1e3_equals_genuine_h2_of_strictly_proper_part():
    a = design_h2(400.0)                               # paper: central H∞ at γ = 10³
    b = design_h2(400.0, method="h2_d11_dropped")      # genuine H2, D11 := 0
    c = design_h2(400.0, method="h2_w1_strictly_proper")
    w = np.geomspace(40.0, 4e4, 30)
    ka, kb, kc = (freqresp_siso(r.controller, w) for r in (a, b, c))
    assert np.max(np.abs(ka / kb - 1)) < 1e-4         # O(γ⁻²)
    assert np.max(np.abs(kc / kb - 1)) > 0.01         # a different problem
    # each genuine design is optimal for its own cost
    assert b.achieved_norm <= a.achieved_norm * (1 + 1e-6)
    assert c.details["h2_w1_strictly_proper"] <= b.details["h2_w1_strictly_proper"]
    assert all(r.order == 4 for r in (a, b, c))


# ---------------------------------------------------------------- ε and W2 insensitivity
def _band(w0):
    return np.geomspace(0.1 * w0, 100 * w0, 60)


@pytest.mark.parametrize("w0", OMEGA0_TABLE)
def test_eps_has_no_perceptible_influence(w0):
    lo = design_hinf(w0, eps_rel=DEFAULT_EPS_REL / math.sqrt(10))
    hi = design_hinf(w0, eps_rel=DEFAULT_EPS_REL * math.sqrt(10))
    assert lo.rho == pytest.approx(hi.rho, rel=0.01)
    k1, k2 = freqresp_siso(lo.controller, _band(w0)), freqresp_siso(hi.controller, _band(w0))
    assert np.max(np.abs(k1 / k2 - 1)) < 0.01
    assert lo.order == hi.order == 3


@pytest.mark.parametrize("w0", OMEGA0_TABLE)
def test_w2_has_no_perceptible_influence(w0):
    lo = design_hinf(w0, w2_rel=DEFAULT_W2_REL / math.sqrt(10))
    hi = design_hinf(w0, w2_rel=DEFAULT_W2_REL * math.sqrt(10))
    assert lo.rho == pytest.approx(hi.rho, rel=0.01)
    band = _band(w0)
    k1, k2 = freqresp_siso(lo.controller, band), freqresp_siso(hi.controller, band)
    assert np.max(np.abs(np.abs(k1) / np.abs(k2) - 1)) < 0.01       # magnitude, whole band
    inner = band <= 10 * w0                                            # complex, to 10 ω0
    assert np.max(np.abs(k1[inner] / k2[inner] - 1)) < 0.01
    # above, W2 sets the roll-off pole ≈ ω0/(α3 W2_rel): the phase at 100 ω0 moves by ≈ 100 α3 W2_rel
    for r, w2 in ((lo, DEFAULT_W2_REL / math.sqrt(10)), (hi, DEFAULT_W2_REL * math.sqrt(10))):
        fast = np.min(np.linalg.eigvals(np.asarray(r.controller.A)).real) / w0
        assert fast == pytest.approx(-1.0 / (alpha3_for(1) * w2), rel=0.05)


# ---------------------------------------------------------------- LMI route vs Riccati
@pytest.mark.slow
@pytest.mark.parametrize("w0", [200.0, 400.0, 800.0])
def test_lmi_rho_matches_riccati(w0):
    # eps_rel = w2_rel = 1e-2: bisection and certified controller (max_rho raises otherwise)
    W = MixedSensitivityWeights(w0, eps_rel=1e-2, w2_rel=1e-2)
    assert max_rho(W, route="lmi").rho == pytest.approx(max_rho(W).rho, rel=5e-3)


@pytest.mark.slow
@pytest.mark.parametrize("w0", [200.0, 400.0, 800.0])
def test_lmi_rho_matches_riccati_defaults(w0):
    # design defaults eps_rel = w2_rel = 1e-4: max_rho(route="lmi") raises unless the LMI
    # synthesis delivers a certified controller just below the bisection value
    W = MixedSensitivityWeights(w0)
    rho_lmi, rho_ric = max_rho(W, route="lmi").rho, max_rho(W).rho
    assert rho_lmi == pytest.approx(rho_ric, rel=5e-4)
    assert rho_lmi <= rho_ric * (1 + 1e-6)     # the LMI bisection cannot beat the existence test


@pytest.fixture(scope="module")
def hinf_both_routes():
    return {w0: (design_hinf(w0, route="lmi"), design_hinf(w0)) for w0 in (200.0, 400.0, 800.0)}


@pytest.mark.slow
@pytest.mark.parametrize("w0", [200.0, 400.0, 800.0])
def test_hinf_design_lmi_route_matches_riccati_route(hinf_both_routes, w0):
    lmi_d, ric_d = hinf_both_routes[w0]
    assert lmi_d.details["lmi_status"] == "certified", lmi_d.details["lmi_message"]
    assert lmi_d.method.startswith("lmi_hinf_synthesis")
    assert ric_d.method.startswith("riccati_central")
    # ρ from the two bisections, closed-loop norms recomputed on the shifted design plant
    assert lmi_d.rho == pytest.approx(ric_d.rho, rel=5e-4)
    for d in (lmi_d, ric_d):
        assert d.verified and d.stable
        assert d.achieved_norm <= 1.0 + NORM_TOL
    assert lmi_d.details["lmi_gamma_closed_loop"] <= 1.0
    # the two controllers are different suboptimal solutions (the LMI one is not the central
    # controller and keeps full order), but near the optimum both approach the optimal one:
    # compare K(jω) where both are accurate — around the crossover, not at the slow W1 poles
    # (ω < 0.01 ω0) or beyond the roll-off poles (> 100 ω0), which the back-off moves
    mid = np.geomspace(0.1 * w0, 10 * w0, 41)
    outer = np.concatenate([np.geomspace(0.01 * w0, 0.1 * w0, 11),
                            np.geomspace(10 * w0, 100 * w0, 11)])
    for band, tol in ((mid, 3e-3), (outer, 3e-2)):
        kl, kr = freqresp_siso(lmi_d.controller, band), freqresp_siso(ric_d.controller, band)
        assert np.max(np.abs(kl / kr - 1)) < tol
    assert lmi_d.bandwidth_rad_s == pytest.approx(ric_d.bandwidth_rad_s, rel=1e-3)


def _riccati_gamma(P, lo=0.5, hi=1.5, rtol=1e-9):
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if hinf_exists(P, 1, 1, mid).feasible else (mid, hi)
    return hi


@pytest.mark.slow
@pytest.mark.parametrize("rel", [1e-4, 1e-3])
@pytest.mark.parametrize("frac", [0.9, 0.99])
def test_lmi_synthesis_certified_within_0p1_percent_of_riccati(rel, frac):
    """lmi synthesis on the design plant (eps_rel = w2_rel = rel, ρ = frac·ρ*): certified, with
    the certified and the recomputed closed-loop γ within 0.1 % of the Riccati optimum."""
    from lmi.plant import GeneralizedPlant, lft_lower
    from lmi.norms import hinf_norm_hamiltonian
    from lmi.synthesis import hinf_synthesis

    W = MixedSensitivityWeights(1.0, eps_rel=rel, w2_rel=rel)
    P = W.with_(rho=frac * max_rho(W).rho).plant()
    g_ric = _riccati_gamma(P)
    res = hinf_synthesis(GeneralizedPlant(P, 1, 1, omega=1.0, known_states=(2, 3)),
                         backoff=5e-4)
    assert res.status == "certified", res.message
    assert res.certificate.verify(exact=True, margin=0.0)
    g_cl = hinf_norm_hamiltonian(lft_lower(P, res.controller, 1, 1)).value
    assert g_ric * (1 - 1e-6) <= g_cl <= res.gamma_lmi <= g_ric * (1 + 1e-3)
