"""Seeded audit of the lag margins against 50-digit truth: certified margins over kappa
intervals are never contradicted (0 false certificates), refusals are counted.

CI runs every 20th member of the seeded 2,000-controller family (seed 2026, 100
controllers: orders 1-6, lead/lag and low-pass sections, random similarity bases, whole /
sub- / single-point kappa intervals). ``experiments/audit.py`` runs all 2,000 and writes
docs/data/audit.json; ``RTVERIFY_FULL_AUDIT=1`` makes this test run all 2,000 too.
"""

import math
import os

import mpmath as mp
import numpy as np
import pytest

from rtverify.certify import _margin, kappa_range, margin_over_kappa
from rtverify.certify.family import (audit_margin, loop_coefficients_mp, random_controllers,
                                     true_lag_margin, true_nominal_stable)
from rtverify.certify._exact_margin import _exact_polys
from rtverify.controller import ForceController

SEED, N = 2026, 2000
STRIDE = 1 if os.environ.get("RTVERIFY_FULL_AUDIT") else 20
K0, K1 = kappa_range()


@pytest.fixture(scope="module")
def records():
    fam = random_controllers(N, seed=SEED)
    return [audit_margin(m, SEED) for m in fam[::STRIDE]]


def test_no_false_certificate_over_kappa_intervals(records):
    false = [r for r in records if r["false_certificate"]]
    assert not false, false[:3]
    counts = {s: sum(r["status"] == s for r in records)
              for s in ("certified", "not_certified", "unstable_nominal")}
    assert sum(counts.values()) == len(records)
    # the audit is not vacuous: most members are decided, and both finite and infinite
    # margins are certified
    assert counts["certified"] >= 0.5 * len(records)
    cert = [r for r in records if r["status"] == "certified"]
    assert any(math.isinf(r["tau_max_s"]) for r in cert)
    assert any(math.isfinite(r["tau_max_s"]) for r in cert)
    assert {r["order"] for r in records} == set(range(1, 7))


def test_certified_finite_margins_equal_the_truth(records):
    """A certified finite margin is the 50-digit true margin (to the exact check's gap)."""
    for r in records:
        if r["status"] == "certified" and math.isfinite(r["tau_max_s"]):
            assert r["true_tau_max_s"] == pytest.approx(r["tau_max_s"], rel=2e-6), r


def test_unstable_nominal_is_true(records):
    for r in records:
        assert (r["status"] == "unstable_nominal") == (not r["nominal_stable"]), r


def test_float_margin_never_infinite_where_finite_and_close_above(records):
    """The float route is flagged (status not_certified, never certified): on this set it
    reports no infinite margin where the truth is finite (the eigenvalue scan replaces a
    missed crossing), and its overestimates (counted) are float rounding, < 1e-3 relative."""
    n = sum(r["float_samples"] for r in records)
    assert n > 0
    assert sum(r["float_inf_missed"] for r in records) == 0
    assert max(r["float_over_rel"] for r in records) < 1e-3


def test_mpmath_coefficients_equal_the_exact_ones():
    """The truth's polynomial coefficients (Faddeev-LeVerrier in mpmath) equal the exact
    rational ones of the certificates (sympy), to 40 digits."""
    for m in random_controllers(6, seed=SEED):
        with mp.workdps(50):
            p0, p1 = loop_coefficients_mp(m.controller, 5e4)
            e0, e1 = _exact_polys(m.controller, 5e4, True)
            for mine, exact in ((p0, e0), (p1, e1)):
                ex = [mp.mpf(int(x.p)) / int(x.q) for x in exact.all_coeffs()]
                mine = mine[len(mine) - len(ex):]
                scale = max(abs(x) for x in ex)
                assert max(abs(a - b) for a, b in zip(mine, ex)) <= mp.mpf(10) ** -40 * scale


def test_truth_of_the_ideal_pd_is_the_closed_form():
    """tau_max = 2 w0 / (w0^2 - kappa) (ideal PD), and inf for w0^2 <= kappa."""
    from rtverify.controller import pd_controller
    for w0, k in ((400.0, 5e4), (893.0, 4e4), (150.0, 4e4)):
        t = true_lag_margin(pd_controller(w0), k)
        want = 2 * w0 / (w0 * w0 - k) if w0 * w0 > k else math.inf
        assert t == pytest.approx(want, rel=1e-12)


def _lead_lag_893():
    """A third-order lead/lag PD at w0 = 893 rad/s like the audit's seed-62 member: the tame
    PD (delta = 1000 w0) times a lag (p/z)(s + z)/(s + p), z = 200, p = 128.5 rad/s, and a
    lead/lag 0.5 (s + 2e4)/(s + 1e4); true margin 1.810 ms at kappa = 4e4, larger above."""
    import control as ct
    w0, d, z, p = 893.0, 893e3, 200.0, 128.5
    tf = ct.tf([2 * w0 * d + w0**2, w0**2 * d], [1, d]) * ct.tf([p / z, p], [1, p]) \
        * ct.tf([0.5, 0.5 * 2e4], [1, 1e4])
    ss = ct.ss(tf)
    return ForceController(ss.A, ss.B.ravel(), ss.C.ravel(), float(ss.D[0, 0]), 0.0, "ll893")


def test_missed_float_crossing_on_a_third_order_lead_lag_is_never_certified(monkeypatch):
    """Regression of the audit's false certificate (third-order lead/lag PD at
    w0 = 893 rad/s, the float kappa search returned tau = inf at kappa = 4e4 and the larger
    margin elsewhere was certified): force that miss on every float call below kappa_max.
    The result must be not_certified or at most the 50-digit true worst margin."""
    K = _lead_lag_893()
    assert K.order == 3 and true_nominal_stable(K)
    true_worst = min(true_lag_margin(K, float(k)) for k in np.linspace(K0, K1, 41))
    assert true_lag_margin(K, 4e4) == pytest.approx(1.810e-3, rel=1e-3)   # the audit's case
    assert true_lag_margin(K, K1) > 1.2 * true_worst
    real = _margin.lag_margin

    def lying(controller, kappa, **kw):
        if not kw.get("certify", True) and kappa < K1:
            return _margin.LagMargin(math.inf, math.nan, "not_certified", "crossing",
                                     float(kappa), {}, 0.0)
        return real(controller, kappa, **kw)

    monkeypatch.setattr(_margin, "lag_margin", lying)
    w, _, _ = _margin.margin_over_kappa(K, (K0, K1))
    assert w.status in ("certified", "not_certified")
    if w.status == "certified":
        assert w.tau_max_s <= true_worst * (1 + 1e-6)
    # and without the forced miss the margin is certified and equals the truth
    monkeypatch.setattr(_margin, "lag_margin", real)
    w, _, _ = margin_over_kappa(K, (K0, K1))
    assert w.status == "certified"
    assert w.tau_max_s == pytest.approx(true_worst, rel=1e-3)
    assert w.tau_max_s <= true_worst * (1 + 2e-6)


def test_infinite_margin_is_proved_on_the_interval_or_refused(monkeypatch):
    """An infinite margin at the float-worst kappa is not extended to the interval unless
    the resultant sign test proves it: a PD at 300 rad/s has tau_max = inf only for
    kappa >= 9e4, and a float search forced to kappa_max must not certify inf on [K0, K1]."""
    from rtverify.controller import pd_controller
    K = pd_controller(300.0)
    real = _margin.lag_margin

    def lying(controller, kappa, **kw):
        if not kw.get("certify", True):
            return _margin.LagMargin(math.inf, math.nan, "not_certified", "crossing",
                                     float(kappa), {}, 0.0)
        return real(controller, kappa, **kw)

    monkeypatch.setattr(_margin, "lag_margin", lying)
    w, _, _ = _margin.margin_over_kappa(K, (K0, K1), n_grid=3)
    assert not (w.status == "certified" and math.isinf(w.tau_max_s))
    # on an interval above 9e4 the infinite margin is proved
    monkeypatch.setattr(_margin, "lag_margin", real)
    w, _, _ = margin_over_kappa(K, (1e5, K1))
    assert w.status == "certified" and math.isinf(w.tau_max_s)
    assert w.checks["kappa_interval_certified"]


def test_ci_subset_agrees_with_the_committed_full_audit(records):
    """docs/data/audit.json (experiments/audit.py, all members) was written by this code:
    the members re-run here have the same status and false-certificate flag there."""
    import json
    from pathlib import Path
    path = Path(__file__).resolve().parents[3] / "docs" / "data" / "audit.json"
    m = json.loads(path.read_text())["margins"]
    assert m["summary"]["seed"] == SEED
    rows = {r[0]: dict(zip(m["row_columns"], r)) for r in m["rows"]}
    common = [r for r in records if r["index"] in rows]
    assert len(common) >= 0.9 * len(records)
    for r in common:
        f = rows[r["index"]]
        assert (f["order"], f["status"], bool(f["false_certificate"])) == \
            (r["order"], r["status"], r["false_certificate"]), r["index"]


def test_wrong_float_margins_do_not_pick_the_worst_configuration():
    """An order-6 H∞ design (lag cover, m1 = 3, ω0 = 400 rad/s) whose float margins are far
    too small at some κ (badly scaled realisation): the float search lands on a wrong κ and
    the triangle check fails there; the exact per-κ margins at the interval's ends then find
    the true worst configuration (κ_min) and its margin is certified on the whole interval."""
    from rtverify.certify import kappa_range, lag_margin, margin_over_kappa
    from rtverify.refute.candidates import get_candidate

    c = get_candidate("hinf_lag_cover").design(m1=3, omega0_rad_s=400.0)
    k0, k1 = kappa_range()
    exact_lo = lag_margin(c, k0, certify=True)
    exact_hi = lag_margin(c, k1, certify=True)
    assert exact_lo.status == exact_hi.status == "certified"
    assert exact_lo.tau_max_s < exact_hi.tau_max_s
    assert lag_margin(c, k1, certify=False).tau_max_s < 1e-2 * exact_lo.tau_max_s  # float wrong
    m, _, _ = margin_over_kappa(c, (k0, k1), certify=True)
    assert m.status == "certified" and m.checks["kappa_interval_certified"]
    assert m.tau_max_s == pytest.approx(exact_lo.tau_max_s, rel=1e-9)
