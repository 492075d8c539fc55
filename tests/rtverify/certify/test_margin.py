"""Analytic lag margins: closed form vs exact crossings vs eigenvalues; exact certification."""

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from rtverify.certify import (lag_margin, normal_axis_matrix, pd_lag_margin_closed_form,
                              pd_omega0_limit_closed_form, routh_unstable_count)
from rtverify.certify._margin import _exact_check
from rtverify.controller import ForceController, pd_controller

KAPPA = 4.0e4


@pytest.mark.parametrize("w0", [300.0, 400.0, 800.0, 900.0])
@pytest.mark.parametrize("delta", [1e3, 1e4, 1e6, math.inf])
@pytest.mark.parametrize("lag", [True, False])
def test_pd_closed_form_matches_crossings_and_eigenvalues(w0, delta, lag):
    c = pd_controller(w0, delta)
    m = lag_margin(c, KAPPA, lag_on_force_compensation=lag)
    tau_cf, w_cf = pd_lag_margin_closed_form(w0, delta, KAPPA, lag_on_force_compensation=lag)
    assert m.tau_max_s == pytest.approx(tau_cf, rel=1e-9)
    assert m.crossing_rad_s == pytest.approx(w_cf, rel=1e-7)
    assert m.status == "certified"
    for f, sign in ((1 - 1e-4, -1), (1 + 1e-4, 1)):
        A = normal_axis_matrix(c, m.tau_max_s * f, KAPPA, lag_on_force_compensation=lag)
        assert sign * np.max(np.linalg.eigvals(A).real) > 0
    # the crossing eigenvalue sits at ±jω_c
    A = normal_axis_matrix(c, m.tau_max_s, KAPPA, lag_on_force_compensation=lag)
    ev = np.linalg.eigvals(A)
    assert np.min(np.abs(ev - 1j * m.crossing_rad_s)) < 1e-5 * m.crossing_rad_s


def test_ideal_pd_without_lagged_compensation_is_two_over_tau():
    assert pd_omega0_limit_closed_form(1 / 400, KAPPA, lag_on_force_compensation=False) == 800.0
    m = lag_margin(pd_controller(800.0, math.inf), KAPPA, lag_on_force_compensation=False)
    assert m.tau_max_s == pytest.approx(1 / 400, rel=1e-12)
    # with the lagged compensation: 1/τ + √(1/τ² + κ)
    w = pd_omega0_limit_closed_form(1 / 400, KAPPA)
    assert w == pytest.approx(400 + math.sqrt(400**2 + KAPPA))
    assert lag_margin(pd_controller(w, math.inf), KAPPA).tau_max_s == pytest.approx(1 / 400)


@settings(max_examples=40, deadline=None)
@given(w0=st.floats(50, 2000), logd=st.floats(2.5, 7), kap=st.floats(0, 2e5))
def test_property_closed_form_equals_general_route(w0, logd, kap):
    d = 10.0**logd
    m = lag_margin(pd_controller(w0, d), kap, certify=False)
    tau_cf, _ = pd_lag_margin_closed_form(w0, d, kap)
    if math.isinf(tau_cf):
        assert math.isinf(m.tau_max_s)
    else:
        assert m.tau_max_s == pytest.approx(tau_cf, rel=1e-7)


def test_general_lti_controller_margin_is_certified():
    # a second-order lead/roll-off controller, checked against eigenvalues
    import control

    w0, p = 400.0, 5000.0
    K = control.tf([2 * w0 * p * p, w0 * w0 * p * p], [1.0, 2 * p, p * p])   # PD · p²/(s+p)²
    c = ForceController.from_statespace(control.tf2ss(K), name="pd-rolloff")
    m = lag_margin(c, KAPPA)
    assert m.certified and 0 < m.tau_max_s < 0.05
    for f, sign in ((1 - 1e-4, -1), (1 + 1e-4, 1)):
        A = normal_axis_matrix(c, m.tau_max_s * f, KAPPA)
        assert sign * np.max(np.linalg.eigvals(A).real) > 0


def test_exact_check_refuses_a_wrong_margin():
    c = pd_controller(400.0, 1e3)
    m = lag_margin(c, KAPPA)
    bad = _exact_check(c, KAPPA, True, 1.5 * m.tau_max_s)
    assert not bad["stable_below"] and bad["crossings_below"] >= 1
    low = _exact_check(c, KAPPA, True, 0.5 * m.tau_max_s)
    assert low["stable_below"] and not low["unstable_above"]


def test_unstable_nominal_loop_is_reported():
    c = ForceController(A=np.zeros((0, 0)), B=[], C=[], D=-1.0)   # negative stiffness
    m = lag_margin(c, KAPPA)
    assert m.status == "unstable_nominal" and m.tau_max_s == 0.0 and not m.certified


def test_routh_counts():
    # (s+1)(s+2)(s+3): 0 RHP roots; (s−1)(s+2)(s+3): 1; s³+s²+2s+8 = (s+2)(s²−s+4): 2
    assert routh_unstable_count([1, 6, 11, 6]) == 0
    assert routh_unstable_count([1, 4, 1, -6]) == 1
    assert routh_unstable_count([1, 1, 2, 8]) == 2
    assert routh_unstable_count([1, 0, 1]) is None          # roots on the imaginary axis
    assert routh_unstable_count([Fraction(1, 3), 1, 1]) == 0
