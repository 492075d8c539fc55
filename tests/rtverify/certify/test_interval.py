"""State-space crossings and the exact τ-interval certificate for high-order controllers."""

import math

import numpy as np
import pytest

from rtverify.certify import (interval_certificate_over_kappa, lag_interval_certificate,
                              pd_omega0_limit_closed_form,
                              lag_margin, margin_over_kappa, normal_axis_matrix,
                              pd_lag_margin_closed_form)
from rtverify.controller import ForceController, pd_controller

KAPPA = (40002.509240054715, 161986.2726539072)        # κ' range along the circle (1/s²)
TAU = (1 / 800, 1 / 200)

# hinf_lag_cover[m1=2, ω0=300] of the refutation study (order 4, W1 floor, lag cover): poles
# from −7.8e4 to a near-double pole at −0.95 1/s, feedthrough 2.8e8. The old polynomial route
# (float roots of p0) called it "unstable_nominal".
HINF4 = ForceController(
    A=[[-77576.48659328095, -107476.96652541342, -13917.631459266167, 529591.5212493041],
       [7.915055594253831e-14, -548.7333783264357, -69.49381250572877, 1550.3030511148645],
       [3.364318655113711e-14, 4.661105377275774e-14, -0.9486832978936143, 1352.97434187322],
       [8.38484205942746e-15, 8.749655730254108e-16, -4.339568399616214e-15,
        -0.948683298207377]],
    B=[16653020.611333134, 47230.421634154285, 40123.176144643956, 7890.892279562107],
    C=[-1298965.108509098, -1799216.6389607578, -232989.0263225348, 8866396.303841347],
    D=278836563.229029, D_dot=0.0, name="hinf4")


def _eig_sweep(c, taus, kappas):
    return max(float(np.max(np.linalg.eigvals(normal_axis_matrix(c, t, k)).real))
               for t in taus for k in kappas)


def test_order4_hinf_design_stable_by_eigenvalues_is_certified():
    sweep = _eig_sweep(HINF4, np.linspace(*TAU, 9), np.linspace(*KAPPA, 5))
    assert -0.05 < sweep < 0                     # stable, slow modes ≈ −0.02 1/s
    r = interval_certificate_over_kappa(HINF4, KAPPA, TAU)
    assert r["status"] == "certified", r["reason"]
    m, _, _ = margin_over_kappa(HINF4, KAPPA)
    assert m.certified and m.tau_max_s > TAU[1]
    # the margin is a real crossing: eigenvalues just inside / outside
    for f, sign in ((1 - 1e-4, -1), (1 + 1e-4, 1)):
        A = normal_axis_matrix(HINF4, m.tau_max_s * f, m.kappa_1_s2)
        assert sign * np.max(np.linalg.eigvals(A).real) > 0


def _with_slow_mode(c: ForceController, rate: float, coupling: float) -> ForceController:
    """Append a slow controller mode ż₂ = rate z₂ + coupling e, output weight 1e-3."""
    n = c.order
    A = np.zeros((n + 1, n + 1))
    A[:n, :n] = c.A
    A[n, n] = rate
    return ForceController(A=A, B=np.r_[c.B, coupling], C=np.r_[c.C, 1e-3], D=c.D,
                           D_dot=c.D_dot, name="slow")


@pytest.mark.parametrize("coupling", [0.0, 1e-9])
def test_slowly_unstable_design_is_refused(coupling):
    # +0.09 1/s: invisible in a 2 s simulation and (for coupling 0) in the transfer function
    c = _with_slow_mode(HINF4, 0.09, coupling)
    assert _eig_sweep(c, [TAU[0], TAU[1]], [KAPPA[0]]) == pytest.approx(0.09, abs=1e-3)
    r = lag_interval_certificate(c, KAPPA[0], TAU)
    assert r.status == "unstable" and not r.certified
    assert interval_certificate_over_kappa(c, KAPPA, TAU)["status"] == "unstable"
    m = lag_margin(c, KAPPA[0])
    assert not m.certified and m.status == "unstable_nominal"


def test_slowly_stable_mode_is_certified_exactly():
    # the same construction at −1e-3 1/s is stable: the exact route certifies it
    c = _with_slow_mode(HINF4, -1e-3, 1e-9)
    assert lag_interval_certificate(c, KAPPA[0], TAU).certified


@pytest.mark.parametrize("delta", [1e4, 1e6, math.inf])
def test_interval_certificate_of_pd_against_closed_form(delta):
    w0 = 480.0
    c = pd_controller(w0, delta)
    k = KAPPA[0]
    tau_cf, _ = pd_lag_margin_closed_form(w0, delta, k)
    assert lag_interval_certificate(c, k, (tau_cf / 4, tau_cf * (1 - 1e-6))).certified
    above = lag_interval_certificate(c, k, (tau_cf / 4, tau_cf * (1 + 1e-6)))
    assert above.status == "unstable"
    # an interval wholly beyond the margin: unstable at its lower end
    assert lag_interval_certificate(c, k, (1.1 * tau_cf, 2 * tau_cf)).status == "unstable"
    # and the float margin agrees with the closed form
    assert lag_margin(c, k, certify=False).tau_max_s == pytest.approx(tau_cf, rel=1e-9)


def test_interval_excludes_an_unstable_gap_inside():
    # stable at both ends is not enough: the PD loses stability above τ_max, so an interval
    # from below τ_max to far above it is never certified
    c = pd_controller(480.0, 1e6)
    tau_cf, _ = pd_lag_margin_closed_form(480.0, 1e6, KAPPA[0])
    r = lag_interval_certificate(c, KAPPA[0], (0.5 * tau_cf, 3 * tau_cf))
    assert not r.certified


def test_paper_pd_edge_interval_over_kappa():
    # the edge from the ideal-PD closed form ω0 < 1/τ + √(1/τ² + κ'), tightest at τ_hi and
    # κ_min (δ = 10⁶ rad/s is within a fraction of a percent of the ideal PD)
    edge = min(pd_omega0_limit_closed_form(TAU[1], k) for k in KAPPA)
    assert edge == pytest.approx(200.0 + math.sqrt(200.0**2 + KAPPA[0]))
    ok = interval_certificate_over_kappa(pd_controller(0.99 * edge, 1e6), KAPPA, TAU)
    assert ok["status"] == "certified"
    bad = interval_certificate_over_kappa(pd_controller(1.02 * edge, 1e6), KAPPA, TAU)
    assert bad["status"] == "unstable"
