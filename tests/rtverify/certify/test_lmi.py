"""LMI robust stability: certificates, their independent re-check and refusals."""

import math

import numpy as np
import pytest

from rtverify.certify import kappa_range, kappa_rate_bound, robust_stability_lmi
from rtverify.controller import pd_controller

KR = kappa_range()
RATE = kappa_rate_bound()


@pytest.mark.parametrize("delta", [1e6, math.inf])
def test_certified_over_tau_interval_and_configurations(delta):
    c = pd_controller(400.0, delta)
    r = robust_stability_lmi(c, (1 / 800, 1 / 400), KR, kappa_rate_1_s3=RATE)
    assert r.status == "certified" and r.verify(c)
    r2 = robust_stability_lmi(c, (1 / 800, 1 / 400), KR)           # arbitrary variation
    assert r2.status == "certified" and r2.verify(c)


def test_refused_for_unstable_configuration():
    # literal δ = 10³ rad/s is unstable at ω0 = 400, τ_m = 1/400 (τ_max ≈ 1.7 ms)
    c = pd_controller(400.0, 1e3)
    r = robust_stability_lmi(c, (1 / 400, 1 / 400), KR, kappa_rate_1_s3=RATE)
    assert r.status in ("infeasible", "not_certified", "solver_failed")
    assert not r.certified
    # ideal PD beyond the frozen limit 1/τ + √(1/τ² + κ_min) ≈ 847 rad/s
    r = robust_stability_lmi(pd_controller(880.0, math.inf), (1 / 400, 1 / 400), KR,
                             kappa_rate_1_s3=RATE)
    assert not r.certified


def test_tampered_certificate_fails_verify():
    c = pd_controller(400.0, math.inf)
    r = robust_stability_lmi(c, (1 / 800, 1 / 400), KR, kappa_rate_1_s3=RATE)
    assert r.verify(c)
    from dataclasses import replace
    bad = replace(r, P0=-r.P0)
    assert not bad.verify(c)
    # the same matrices do not certify a controller beyond the limit
    assert not r.verify(pd_controller(900.0, math.inf))


def test_arbitrary_variation_is_more_conservative():
    c = pd_controller(800.0, math.inf)
    assert not robust_stability_lmi(c, (1 / 400, 1 / 400), KR).certified
    assert robust_stability_lmi(c, (1 / 400, 1 / 400), KR, kappa_rate_1_s3=RATE).certified


@pytest.mark.parametrize("kind", ["hinf", "h2"])
def test_designed_controllers_certified(kind):
    from rtverify.certify import make_controller
    c = make_controller(kind, 400.0)
    r = robust_stability_lmi(c, (1 / 800, 1 / 400), KR, kappa_rate_1_s3=RATE)
    assert r.certified and r.verify(c)


def test_shared_lmi_library_agrees():
    from rtverify.certify import lag_margin, lmi_library_crosscheck
    ok = lmi_library_crosscheck(pd_controller(400.0, math.inf), (1 / 800, 1 / 400), KR)
    if not ok:
        pytest.skip("lmi.stability not available")
    assert all(c.status == "certified" for c in ok.values())
    assert all(bool(c.verify()) for c in ok.values())
    # literal δ: unstable at the worst configuration, stable at the lightest one — the
    # shared library's frozen-κ certificates agree with the exact margins
    c = pd_controller(400.0, 1e3)
    res = lmi_library_crosscheck(c, (1 / 800, 1 / 400), KR)
    assert res["pdl_kappa_min"].status != "certified"
    assert (lag_margin(c, KR[1]).tau_max_s > 1 / 400) == (res["pdl_kappa_max"].status == "certified")


def test_lyapunov_exact_similarity_rung_certifies_and_verifies():
    from dataclasses import replace

    from rtverify.certify._lmi import _lyapunov_formulation

    kap = tuple(kappa_range())
    rate = kappa_rate_bound()
    common = dict(tau_interval_s=(1 / 800, 1 / 200), kappa_interval_1_s2=kap,
                  kappa_rate_1_s3=rate, parameter_dependent=True)
    opts = {"tol_gap_abs": 1e-9, "tol_gap_rel": 1e-9, "tol_feas": 1e-9}
    c = pd_controller(400.0, 1e6)
    r = _lyapunov_formulation(c, (1 / 800, 1 / 200), kap, rate, 1e6, True, 1e8, opts, common)
    assert r.certified and r.formulation == "lyapunov_exact" and r.verify(c)
    assert not replace(r, P0=-r.P0).verify(c)
    assert not r.verify(pd_controller(900.0, 1e6))
    # an unstable loop gets no transform at all
    assert _lyapunov_formulation(pd_controller(900.0, 1e6), (1 / 800, 1 / 200), kap, rate, 1e6,
                                 True, 1e8, opts, common) is None


def test_paper_hinf_certified_over_full_tau_range():
    # the paper's H∞ design at ω0 = 400 over the whole τ_m ∈ [1/800, 1/200] s, κ-rate bounded
    from dataclasses import replace

    from rtverify.certify import make_controller
    c = make_controller("hinf", 400.0)
    r = robust_stability_lmi(c, (1 / 800, 1 / 200), KR, kappa_rate_1_s3=RATE)
    assert r.certified and r.verify(c)
    bad = replace(r, P0=r.P0 - 2.0 * r.min_margin * np.eye(r.P0.shape[0]) - np.eye(r.P0.shape[0]))
    assert not bad.verify(c)
