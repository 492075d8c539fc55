"""Exact frozen certificates on the (tau_m, kappa) box: checked against the PD closed form,
exact witnesses, and the kappa-continuum margin (no sampled kappa is trusted)."""

import math

import numpy as np
import pytest

from rtverify.certify import (frozen_box_certificate, kappa_range, make_controller,
                              margin_over_kappa, pd_lag_margin_closed_form,
                              triangle_margin_certificate)
from rtverify.certify import _margin

K0, K1 = kappa_range()


def _pd_frozen_limit(omega0, delta):
    """Closed form: the smallest PD lag margin over a fine kappa grid (necessary condition)."""
    return min(pd_lag_margin_closed_form(omega0, delta, k)[0] for k in np.linspace(K0, K1, 401))


@pytest.mark.parametrize("omega0", [400.0, 470.0, 490.0, 520.0])
def test_box_certificate_agrees_with_pd_closed_form(omega0):
    delta = 1e6
    K = make_controller("pd", omega0, delta)
    tau_max = _pd_frozen_limit(omega0, delta)
    box = (1 / 800, 1 / 200)
    c = frozen_box_certificate(K, box, (K0, K1))
    if tau_max > box[1] * 1.001:
        assert c.status == "certified", c.reason
    elif tau_max < box[1] * 0.999:
        assert c.status == "unstable"
        # the witness is a genuinely unstable frozen loop (closed form says tau > tau_max there)
        w = c.witness
        assert w["rhp_roots"] > 0
        assert w["tau_m_s"] > pd_lag_margin_closed_form(omega0, delta, w["kappa_1_s2"])[0]


def test_box_certificate_witness_inside_the_box():
    # unstable only at the upper tau end
    K = make_controller("pd", 500.0, 1e6)
    c = frozen_box_certificate(K, (1 / 800, 1 / 200), (K0, K1))
    assert c.status == "unstable"
    assert 1 / 800 <= c.witness["tau_m_s"] <= 1 / 200
    assert K0 <= c.witness["kappa_1_s2"] <= K1


def test_box_certificate_bad_input():
    K = make_controller("pd", 400.0)
    with pytest.raises(ValueError, match="tau_interval_s"):
        frozen_box_certificate(K, (0.0, 1e-3), (K0, K1))
    with pytest.raises(ValueError, match="kappa_interval"):
        frozen_box_certificate(K, (1e-3, 2e-3), (K1, K0))
    with pytest.raises(TypeError, match="tau_interval_s"):
        frozen_box_certificate(K, 1e-3, (K0, K1))


def test_triangle_certificate_brackets_the_margin():
    K = make_controller("pd", 400.0)
    w, _, _ = margin_over_kappa(K, (K0, K1))
    assert w.status == "certified" and w.checks["kappa_interval_certified"]
    assert triangle_margin_certificate(K, 0.999 * w.tau_max_s, (K0, K1))["certified"]
    assert not triangle_margin_certificate(K, 1.001 * w.tau_max_s, (K0, K1))["certified"]


def test_missed_kappa_crossing_is_never_certified(monkeypatch):
    """Regression of a false certificate over configurations: the float kappa search
    returned tau = inf at the true worst kappa and missed the crossing. Simulate that miss:
    the float margin is made to ignore everything below the top of the kappa range, so the
    search settles on kappa_max, whose margin is larger than the true worst one. The
    continuum check must refuse it or refine to the true margin, never certify the larger."""
    K = make_controller("pd", 893.0)
    true_worst = min(pd_lag_margin_closed_form(893.0, 893e3, k)[0]
                     for k in np.linspace(K0, K1, 2001))
    real = _margin.lag_margin
    calls = {"n": 0}

    def lying(controller, kappa, **kw):
        if not kw.get("certify", True) and kappa < K1 and calls["n"] < 17:
            calls["n"] += 1
            return _margin.LagMargin(math.inf, math.nan, "not_certified", "crossing",
                                     float(kappa), {}, 0.0)
        return real(controller, kappa, **kw)

    monkeypatch.setattr(_margin, "lag_margin", lying)
    w, _, _ = _margin.margin_over_kappa(K, (K0, K1), n_grid=17)
    if w.status == "certified":
        assert w.tau_max_s <= true_worst * (1 + 1e-5)
    else:
        assert w.status == "not_certified"


@pytest.mark.parametrize("seed", range(12))
def test_random_lead_lag_margins_hold_on_the_continuum(seed):
    """Seeded lead/lag PDs: a certified margin over kappa is never larger than the true
    frozen margin at any of 400 kappa points (exact Routh arrays)."""
    from rtverify.certify._edge import loop_parameter_polynomials
    from rtverify.closedloop import ForceController

    rng = np.random.default_rng(seed)
    w0 = rng.uniform(300, 900)
    z, p = rng.uniform(0.05, 0.5) * w0, rng.uniform(2, 20) * w0
    # K(s) = (kp + kd s)(s + z)/(s + p) * p/z realised with one state (plus the PD filter)
    import control as ct
    tf = ct.tf([2 * w0, w0**2], [1]) * ct.tf([1, z], [1, p]) * ct.tf([1e6], [1, 1e6])
    ss = ct.ss(tf)
    K = ForceController(ss.A, ss.B.ravel(), ss.C.ravel(), float(ss.D[0, 0]), 0.0, "leadlag")
    w, _, _ = margin_over_kappa(K, (K0, K1))
    if w.status != "certified":
        return
    from fractions import Fraction

    from rtverify.certify import routh_unstable_count
    tau = Fraction(min(w.tau_max_s, 1.0) * (1 - 1e-5))
    c0, c1, c2 = loop_parameter_polynomials(K)
    # independent exact test at 400 configurations: the Routh array of p(s; tau, kappa)
    for k in np.linspace(K0, K1, 400):
        kk = Fraction(float(k))
        coeffs = [a + tau * (b + kk * c) for a, b, c in zip(c0, c1, c2)]
        assert routh_unstable_count(coeffs) == 0, (seed, float(k))
