"""Certificates under an uncertain environment stiffness K_e (the law keeps the nominal 1e6 N/m).

Checked against the K_e-scaled PD closed forms, float eigenvalues of sampled members (an
independent computation from the controller polynomials), Kharitonov's theorem for the
generic vertex-hull test, and both sides of a certified margin."""

import math
from fractions import Fraction

import numpy as np
import pytest

from rtverify.certify import (frozen_stiffness_certificate, hull_hurwitz,
                              kappa_range_at_stiffness, lag_margin, make_controller,
                              margin_over_stiffness, pd_lag_margin_closed_form)
from rtverify.certify._crossings import controller_polynomials
from rtverify.controller import pd_controller

K_NOM = 1.0e6
K_RANGE = (3.0e5, 3.0e6)
TAU_BOX = (1 / 800, 1 / 200)


def _max_re(controller, r, tau, kappa):
    """Largest real part of the roots of s² d + r n + τ (s³ + κ s) d (float, independent)."""
    num, den = controller_polynomials(controller)
    p = np.polyadd(np.polyadd(np.polymul([1, 0, 0], den), r * num),
                   tau * np.polymul([1, 0, kappa, 0], den))
    return float(np.max(np.roots(p).real))


@pytest.mark.parametrize("K", [3.0e5, 1.0e6, 3.0e6])
def test_ideal_pd_margin_scaled_closed_form(K):
    # ideal PD: tau s^3 + s^2 + (r kd + tau kappa) s + r kp is Hurwitz iff
    # tau (r kp - kappa) < r kd  ->  tau_max = r kd / (r kp - kappa), crossing at sqrt(r) w0
    w0, r = 400.0, K / K_NOM
    kappa = kappa_range_at_stiffness(K)[0]
    m = lag_margin(pd_controller(w0), kappa, stiffness_ratio=Fraction(K) / Fraction(K_NOM))
    assert m.certified
    assert m.tau_max_s == pytest.approx(r * 2 * w0 / (r * w0**2 - kappa), rel=1e-9)
    assert m.crossing_rad_s == pytest.approx(math.sqrt(r) * w0, rel=1e-6)


@pytest.mark.parametrize("r", [0.3, 3.0])
def test_tame_pd_margin_scaled_closed_form(r):
    # kappa' = r kappa_nom: the tame pole makes the margin depend on K_e (3 -> about half)
    w0, delta, kappa = 400.0, 4.0e3, 4.0e4 * r
    m = lag_margin(pd_controller(w0, delta), kappa, stiffness_ratio=r)
    tau_cf, w_cf = pd_lag_margin_closed_form(w0, delta, kappa, stiffness_ratio=r)
    assert math.isfinite(tau_cf)
    assert m.certified
    assert m.tau_max_s == pytest.approx(tau_cf, rel=1e-8)
    assert m.crossing_rad_s == pytest.approx(w_cf, rel=1e-6)
    nominal = pd_lag_margin_closed_form(w0, delta, kappa / r)[0]
    assert (tau_cf > 1.1 * nominal) if r < 1 else (tau_cf < 0.6 * nominal)


def test_margin_over_stiffness_matches_closed_form_minimum():
    # ideal PD: kappa larger -> margin larger, so the worst configuration is kappa_min(K_e)
    w0 = 400.0
    Ks = np.geomspace(*K_RANGE, 31)
    cf = min((K / K_NOM) * 2 * w0 / ((K / K_NOM) * w0**2 - kappa_range_at_stiffness(K)[0])
             for K in Ks)
    worst, _, _ = margin_over_stiffness(pd_controller(w0), K_RANGE, n_stiffness=5)
    assert worst.status == "certified"
    assert worst.checks["stiffness_range_certified"]
    assert worst.tau_max_s == pytest.approx(cf, rel=1e-6)


def test_stable_at_nominal_unstable_at_high_stiffness():
    # the H2 design at 400 rad/s loses lag margin as K_e grows (its gain scales with K_e)
    K = make_controller("h2", 400.0)
    box = (1 / 800, 1 / 400)
    nominal = frozen_stiffness_certificate(K, box, (K_NOM, K_NOM))
    assert nominal.status == "certified", nominal.reason
    c = frozen_stiffness_certificate(K, box, K_RANGE)
    assert c.status == "unstable"
    w = c.witness
    assert w["rhp_roots"] > 0
    assert K_RANGE[0] <= w["stiffness_N_per_m"] <= K_RANGE[1]
    assert box[0] <= w["tau_m_s"] <= box[1]
    # the witness is a genuinely unstable member (float roots, independent of the Routh count)
    assert _max_re(K, w["stiffness_N_per_m"] / K_NOM, w["tau_m_s"], w["kappa_1_s2"]) > 0


@pytest.mark.parametrize("kind", ["pd", "hinf"])
def test_certified_box_has_no_unstable_sampled_member(kind):
    K = make_controller(kind, 400.0)
    c = frozen_stiffness_certificate(K, TAU_BOX, K_RANGE)
    assert c.status == "certified", c.reason
    rng = np.random.default_rng(3)
    for _ in range(15):
        Ke = float(np.exp(rng.uniform(*np.log(K_RANGE))))
        k0, k1 = kappa_range_at_stiffness(Ke)
        tau = rng.uniform(*TAU_BOX)
        for kap in (k0, k1, rng.uniform(k0, k1)):
            assert _max_re(K, Ke / K_NOM, tau, kap) < 0


def test_certified_margin_is_tight_on_both_sides():
    K = make_controller("hinf", 400.0)
    worst, _, _ = margin_over_stiffness(K, K_RANGE, n_stiffness=5)
    assert worst.status == "certified"
    t = worst.tau_max_s
    below = frozen_stiffness_certificate(K, (1 / 800, 0.999 * t), K_RANGE)
    above = frozen_stiffness_certificate(K, (1 / 800, 1.001 * t), K_RANGE)
    assert below.status == "certified", below.reason
    assert above.status == "unstable"


def _hurwitz_float(c):
    return bool(np.all(np.roots([float(x) for x in c]).real < 0))


def test_hull_hurwitz_agrees_with_kharitonov():
    # interval cubics s^3 + a2 s^2 + a1 s + a0: the coefficient box is a polytope; it is
    # Hurwitz iff Kharitonov's four polynomials are (Kharitonov 1978)
    rng = np.random.default_rng(0)
    agree = {True: 0, False: 0}
    for _ in range(25):
        lo = rng.uniform(0.5, 3.0, 3)
        hi = lo * rng.uniform(1.0, 2.0, 3)
        (l0, l1, l2), (h0, h1, h2) = lo, hi
        kh = [[1, l2, h1, h0], [1, h2, l1, l0], [1, l2, l1, h0], [1, h2, h1, l0]]
        truth = all(_hurwitz_float(k) for k in kh)
        verts = [[Fraction(1), Fraction(a2), Fraction(a1), Fraction(a0)]
                 for a2 in (l2, h2) for a1 in (l1, h1) for a0 in (l0, h0)]
        res = hull_hurwitz(verts)
        if truth:
            assert res["hurwitz"] is True
        else:
            assert res["hurwitz"] is not True
        agree[truth] += 1
    assert agree[True] > 0 and agree[False] > 0


@pytest.mark.parametrize("bad, exc", [((0.0, 1e6), ValueError), ((2e6, 1e6), ValueError),
                                      ("x", TypeError), ((1e6, math.inf), ValueError)])
def test_bad_stiffness_range(bad, exc):
    with pytest.raises(exc, match="stiffness_range_N_per_m"):
        frozen_stiffness_certificate(pd_controller(400.0), TAU_BOX, bad)


def test_bad_stiffness_ratio():
    with pytest.raises(ValueError, match="stiffness_ratio"):
        lag_margin(pd_controller(400.0), 1e5, stiffness_ratio=-1.0)


def test_certify_loop_with_stiffness_range():
    from rtverify.certify import certify_loop

    res = certify_loop(make_controller("h2", 400.0), (1 / 800, 1 / 400),
                       stiffness_range_N_per_m=K_RANGE)
    assert res.status == "unstable"
    w = res.witness
    assert _max_re(make_controller("h2", 400.0), w["stiffness_N_per_m"] / K_NOM, w["tau_m_s"],
                   w["kappa_1_s2"]) > 0
    assert res.as_dict()["stiffness_range_N_per_m"] == list(K_RANGE) or \
        tuple(res.as_dict()["stiffness_range_N_per_m"]) == K_RANGE
    with pytest.raises(ValueError, match="kappa_interval_1_s2"):
        certify_loop(pd_controller(400.0), TAU_BOX, kappa_interval_1_s2=(1e4, 2e4),
                     stiffness_range_N_per_m=K_RANGE)
