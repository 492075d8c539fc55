"""Analytic lag margins from exact imaginary-axis crossings (beyond the paper).

The float crossings are in :mod:`._crossings`, the exact checks in :mod:`._exact_margin`, the
interval certificates in :mod:`._interval`; this module holds the margins themselves.

The normal axis of the evaluation-model loop has the characteristic polynomial
p(s, τ) = p0(s) + τ p1(s) (see ``_linear``), affine in the drive time constant τ. A root
crosses the imaginary axis at s = jω, ω > 0, iff p0(jω) + τ p1(jω) = 0 with τ real, i.e.

    Q(u) = O0(u) E1(u) − E0(u) O1(u) = 0,   τ = −(E0 E1 + u O0 O1) / (E1² + u O1²),

with u = ω² and p(jω) = E(u) + jω O(u). The margin τ_max is the smallest positive crossing
τ. The *fast* route finds the roots of Q in floating point (milliseconds). The *certified*
route redoes the argument in exact rational arithmetic on the rationalised data (every
float is a dyadic rational): p0 Hurwitz (Routh), p(·, τ_lo) Hurwitz and p(·, τ_hi) not
(Routh, τ_lo = (1 − ε) τ_max, τ_hi = (1 + ε) τ_max), and the τ-resultant Res_u(E, O)(τ) —
whose real roots contain every crossing value of τ — has no root in (0, τ_lo] (Sturm
count). Together: stable for every τ ∈ [0, τ_lo], unstable just above τ_max.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from lmi.exact import first_positive_root as _exact_first_root
from lmi.exact import routh_unstable_count
from rtverify.certify._crossings import (_balanced_eigvals, _crossings_float, _crossings_ss,
                                         _loop_affine, _max_re, _max_re_many, _nominal_matrix,
                                         _polish_crossing, _refine_crossing,
                                         controller_polynomials, loop_polynomials)
from rtverify.certify._exact_margin import (_checks_ok, _exact_check, _exact_data,  # noqa: F401
                                            _exact_polys)
from rtverify.certify._interval import (LagIntervalCertificate,  # noqa: F401
                                        interval_certificate_over_kappa,
                                        lag_interval_certificate)
from rtverify.controller import ForceController, as_force_controller
from rtverify.status import Status

__all__ = [
    "LagMargin", "controller_polynomials", "loop_polynomials", "lag_margin",
    "pd_lag_margin_closed_form", "pd_omega0_limit_closed_form", "routh_unstable_count",
    "margin_over_kappa", "LagIntervalCertificate", "lag_interval_certificate",
    "interval_certificate_over_kappa",
]


@dataclass(frozen=True)
class LagMargin:
    """Lag margin of one frozen normal-axis loop.

    Attributes
    ----------
    tau_max_s : float
        Largest τ_max with the loop stable for all τ_m ∈ [0, τ_max) (s); ``inf`` if no
        crossing exists, 0 if the design loop (τ_m = 0) is already unstable.
    crossing_rad_s : float
        Frequency ω of the imaginary-axis crossing at τ_max (rad/s), NaN if none.
    status : str
        A value of :data:`rtverify.status.MARGIN_STATUSES`: ``"certified"`` (exact checks
        passed), ``"not_certified"`` (float result only, or an exact check failed / was
        degenerate), ``"unstable_nominal"`` (p0 not Hurwitz).
    method : str
        ``"crossing"``, ``"crossing+exact"`` or ``"closed_form"``.
    kappa_1_s2 : float
        κ' = K_e / m_n used (1/s²).
    checks : dict
        Exact-check outcomes: ``nominal_stable``, ``stable_below``, ``unstable_above``,
        ``crossings_below`` (Sturm count of the τ-resultant on (0, τ_lo]), ``tau_lo_s``,
        ``tau_hi_s``.
    wall_s : float
        Computation time (s).
    """

    tau_max_s: float
    crossing_rad_s: float
    status: str
    method: str
    kappa_1_s2: float
    checks: dict = field(default_factory=dict)
    wall_s: float = 0.0

    @property
    def certified(self) -> bool:
        """True when the exact checks all passed."""
        return self.status == "certified"


# ----------------------------------------------------------------------------- public
def _check_ratio(stiffness_ratio) -> Fraction:
    """The stiffness ratio K_e/K_e,nom as an exact positive Fraction."""
    try:
        r = Fraction(stiffness_ratio)
    except (TypeError, ValueError):
        raise TypeError(f"`stiffness_ratio` must be a positive real number, got "
                        f"{stiffness_ratio!r}") from None
    if not r > 0:
        raise ValueError(f"`stiffness_ratio` must be > 0, got {stiffness_ratio!r}")
    return r


def scaled_controller(controller: ForceController, gain) -> ForceController:
    """The float controller r·K(s) (C, D, D_dot scaled by r): for float searches only.

    Exact checks never use it; they scale the numerator polynomial by the exact r.
    """
    g = float(gain)
    c = as_force_controller(controller)
    return ForceController(c.A, c.B, g * c.C, g * c.D, g * c.D_dot, name=c.name)


def _fast_float_crossing(controller, kappa, lag, A0, A1, rel=1e-3):
    """Float-only fast path (≈ 0.5 ms): the first polynomial crossing, accepted only if the
    loop's eigenvalues are stable at (1 − rel)·τ and unstable at (1 + rel)·τ; otherwise None
    and the caller uses the state-space pencil (``_crossings_ss``), which is robust for
    high-order, badly scaled controllers but ~50× slower. Certified margins never use this."""
    try:
        p0, p1 = loop_polynomials(controller, kappa, lag_on_force_compensation=lag)
        cr = _crossings_float(p0, p1)
    except (np.linalg.LinAlgError, ValueError, FloatingPointError):
        return None
    if not cr:
        return None
    tau, w = cr[0]
    try:
        if _max_re(A0, A1, tau * (1 - rel)) < 0 < _max_re(A0, A1, tau * (1 + rel)):
            return tau, w
    except (np.linalg.LinAlgError, ValueError, ZeroDivisionError):
        pass
    return None


#: τ grid (s) of the float safety scan: 8 points per decade from 10⁻⁷ s to 10 s.
_SCAN_TAUS_S = np.logspace(-7.0, 1.0, 65)


def _scan_first_instability(A0, A1, tau_claim):
    """Float safety net of the crossing routes: the loop's eigenvalues on ``_SCAN_TAUS_S``
    below ``tau_claim`` (all of it when the claim is ∞). If some grid τ is unstable, the
    first stable→unstable step is bisected (40 halvings) and its upper end returned (a τ at
    which the loop is unstable, so the claim was too large); None when the scan agrees."""
    prev = 0.0
    below = _SCAN_TAUS_S[_SCAN_TAUS_S < tau_claim * (1 - 1e-6)]
    # one batch of eigenvalue problems (the same numbers as one at a time)
    re_max_all, computed = _max_re_many(A0, A1, below)
    for t, re_max, ok in zip(below, re_max_all, computed):
        if not ok:
            continue
        if re_max >= 0:
            lo, hi = prev, float(t)
            for _ in range(40):
                mid = 0.5 * (lo + hi) if lo > 0 else hi / 2
                if _max_re(A0, A1, mid) >= 0:
                    hi = mid
                else:
                    lo = mid
                if lo > 0 and hi - lo <= 1e-12 * hi:
                    break
            return hi
        prev = float(t)
    return None


def lag_margin(controller: ForceController, kappa_1_s2: float, *,
               lag_on_force_compensation: bool = True, certify: bool = True,
               rel_gap: float = 1e-6, stiffness_ratio=1) -> LagMargin:
    """Lag margin τ_max of the frozen normal-axis loop with configuration parameter κ'.

    Parameters
    ----------
    controller : ForceController
        Any LTI SISO force controller (ideal PD included).
    kappa_1_s2 : float
        κ' = K_e/m_n (1/s²), ≥ 0.
    lag_on_force_compensation : bool
        Include the lagged measured-force compensation (evaluation model: True).
    certify : bool
        Run the exact rational checks (tens of ms). False gives the float result only:
        its status is always ``not_certified`` (the flag that it is unproved); the crossing
        routes are cross-checked by an eigenvalue scan of 65 τ from 10⁻⁷ to 10 s, and a
        scan point that is unstable below the crossing result replaces it
        (``checks["float_scan"] == "corrected"``, method ``crossing+scan``). With
        ``certify=True`` the exact checks decide; when the float crossing fails them, the
        first root of the exact τ-resultant is used and the float value is recorded in
        ``checks["float_tau_max_s"]`` (method ``resultant+exact``).
    rel_gap : float
        Relative distance of τ_lo, τ_hi from τ_max for the exact Routh checks.
    stiffness_ratio : float or fractions.Fraction
        r = K_e / K_e,nom > 0, true over nominal contact stiffness (default 1). The law
        divides by the nominal K_e, so the loop is that of r·K(s) (``_stiffness``); the
        exact checks use r exactly (pass a Fraction for a ratio that is not a float), and
        ``kappa_1_s2`` must then be the κ' of the true stiffness.

    Returns
    -------
    LagMargin
    """
    controller = as_force_controller(controller)
    gain = _check_ratio(stiffness_ratio)
    if gain != 1:
        exact_controller, controller = controller, scaled_controller(controller, gain)
    else:
        exact_controller = controller
    if not (kappa_1_s2 >= 0 and math.isfinite(kappa_1_s2)):
        raise ValueError(f"`kappa_1_s2` must be finite and >= 0, got {kappa_1_s2!r}")
    if not 0 < rel_gap < 0.1:
        raise ValueError(f"`rel_gap` must be in (0, 0.1), got {rel_gap!r}")
    t0 = time.perf_counter()
    lag = lag_on_force_compensation
    nominal_ok = bool(np.all(_balanced_eigvals(_nominal_matrix(controller)).real < 0))
    data = None
    if certify:                       # the exact Routh test decides, not the float eigenvalues
        data = _exact_data(exact_controller, kappa_1_s2, lag, gain)
        nominal_ok = routh_unstable_count(data[0](Fraction(0))) == 0
    if not nominal_ok:
        return LagMargin(0.0, math.nan, Status.UNSTABLE_NOMINAL.value,
                         "crossing+exact" if certify else "crossing", float(kappa_1_s2),
                         {"nominal_stable": False}, time.perf_counter() - t0)
    A0, A1 = _loop_affine(controller, kappa_1_s2, lag)
    fast = None if certify else _fast_float_crossing(controller, kappa_1_s2, lag, A0, A1)
    if fast is not None:
        tau_max, w_c = fast
    else:
        cr = _crossings_ss(A0, A1)
        tau_max, w_c = (cr[0] if cr else (math.inf, math.nan))
        if cr:
            tau_max, w_c = _refine_crossing(controller, kappa_1_s2, lag, tau_max, w_c)
    method = "crossing"
    status = Status.NOT_CERTIFIED.value
    checks: dict = {}
    if not certify:
        tau_scan = _scan_first_instability(A0, A1, tau_max)
        if tau_scan is not None:
            checks["crossing_tau_max_s"] = tau_max       # the crossing route missed it
            checks["float_scan"] = "corrected"
            r = _polish_crossing(A0, A1, tau_scan)
            tau_max, w_c = (r if r is not None and r[0] <= tau_scan * (1 + 1e-6)
                            else (tau_scan, math.nan))
            method = "crossing+scan"
        else:
            checks["float_scan"] = "agrees"
    if certify:
        method = "crossing+exact"
        checks = _exact_check(exact_controller, kappa_1_s2, lag, tau_max, rel_gap, data=data)
        if not _checks_ok(checks):
            # the float crossing may be off: take the first positive root of the exact
            # τ-resultant instead (isolated in rational arithmetic) and check again
            t_ex = _exact_first_root(data[1])
            if t_ex is not None and t_ex != tau_max:
                ch2 = _exact_check(exact_controller, kappa_1_s2, lag, t_ex, rel_gap, data=data)
                if _checks_ok(ch2):
                    ch2["float_tau_max_s"] = tau_max
                    checks, tau_max = ch2, t_ex
                    r = _polish_crossing(A0, A1, t_ex) if math.isfinite(t_ex) else None
                    w_c = r[1] if r is not None else math.nan
                    method = "resultant+exact"
        status = (Status.CERTIFIED if _checks_ok(checks) else Status.NOT_CERTIFIED).value
    return LagMargin(float(tau_max), float(w_c), status, method, float(kappa_1_s2), checks,
                     time.perf_counter() - t0)


def pd_lag_margin_closed_form(omega0_rad_s: float, delta_rad_s: float, kappa_1_s2: float, *,
                              lag_on_force_compensation: bool = True,
                              stiffness_ratio: float = 1.0) -> tuple[float, float]:
    """Closed-form lag margin of the PD loop, k_p = ω0², k_d = 2 ω0.

    Ideal PD (δ = ∞): p = τ s³ + s² + (k_d + τκ) s + k_p, Hurwitz iff τ (k_p − κ) < k_d, so
    τ_max = 2 ω0 / (ω0² − κ) (∞ if ω0² ≤ κ), crossing at ω = ω0. Without lag on the
    compensation κ = 0 and τ_max = 2/ω0.

    Tame PD (finite δ): p = τ s⁴ + (1 + τδ) s³ + (δ + τκ) s² + (k_p + k_d δ + τκδ) s + k_p δ;
    with all coefficients positive, Hurwitz iff h(τ) = a3 a2 a1 − a4 a1² − a3² a0 > 0, a
    cubic in τ; τ_max is its smallest positive root, crossing at ω² = a1/a3.

    With a true stiffness K_e = r K_e,nom (``stiffness_ratio`` r) the law still divides by
    the nominal K_e, so the loop gain is r·K(s): k_p → r k_p, k_d → r k_d above, and κ' is
    that of the true stiffness (≈ r κ'_nom). The ideal PD then has
    τ_max = r k_d / (r k_p − κ'), crossing at ω = √r ω0: with κ' = r κ'_nom exactly the
    margin would not depend on K_e at all; it does only through the force-dependent
    geometric part of κ' (``_linear``), which does not scale with K_e.

    Returns
    -------
    tau_max_s, crossing_rad_s : float
    """
    w0 = float(omega0_rad_s)
    r = float(stiffness_ratio)
    if not (math.isfinite(r) and r > 0):
        raise ValueError(f"`stiffness_ratio` must be finite and > 0, got {stiffness_ratio!r}")
    kp, kd = r * w0 * w0, r * 2.0 * w0
    kap = float(kappa_1_s2) if lag_on_force_compensation else 0.0
    d = float(delta_rad_s)
    if math.isinf(d):
        if kp <= kap:
            return math.inf, math.nan
        return kd / (kp - kap), math.sqrt(r) * w0
    P = np.polynomial.polynomial
    a4 = np.array([0.0, 1.0])
    a3 = np.array([1.0, d])
    a2 = np.array([d, kap])
    a1 = np.array([kp + kd * d, kap * d])
    a0 = np.array([kp * d])
    h = P.polysub(P.polysub(P.polymul(P.polymul(a3, a2), a1), P.polymul(a4, P.polymul(a1, a1))),
                  P.polymul(P.polymul(a3, a3), a0))
    roots = [r.real for r in P.polyroots(h) if abs(r.imag) <= 1e-9 * abs(r) and r.real > 0]
    # h(0) = (δ)(k_p + k_d δ) − δ² k_p·… > 0 for the design loop; the first sign change is τ_max
    roots = sorted(r for r in roots if P.polyval(r * (1 + 1e-9), h) < 0 < P.polyval(r * (1 - 1e-9), h))
    if not roots:
        return math.inf, math.nan
    tau = roots[0]
    return tau, math.sqrt(P.polyval(tau, a1) / P.polyval(tau, a3))


def pd_omega0_limit_closed_form(tau_m_s: float, kappa_1_s2: float, *,
                                lag_on_force_compensation: bool = True) -> float:
    """Largest ω0 of the ideal PD stable at τ_m: ω0 < 1/τ + √(1/τ² + κ) (2/τ for κ = 0)."""
    kap = float(kappa_1_s2) if lag_on_force_compensation else 0.0
    it = 1.0 / float(tau_m_s)
    return it + math.sqrt(it * it + kap)


def margin_over_kappa(controller: ForceController, kappa_interval: tuple[float, float], *,
                      lag_on_force_compensation: bool = True, n_grid: int = 17,
                      certify: bool = True,
                      stiffness_ratio=1) -> tuple[LagMargin, np.ndarray, np.ndarray]:
    """Smallest lag margin over every configuration, κ' ∈ [κ_min, κ_max].

    κ' is a continuous function of the contact angle, so its range along the circle is the
    whole interval; the normal-axis loop depends on the configuration only through κ'.
    A grid of ``n_grid`` points is refined by a bounded scalar minimisation around the grid
    minimum, and the margin at the minimiser is (optionally) certified.

    ``stiffness_ratio`` r = K_e/K_e,nom (exact, see :func:`lag_margin`) fixes one true
    stiffness; ``kappa_interval`` is then the κ' range *at that stiffness*. For a range of
    K_e use :func:`rtverify.certify.margin_over_stiffness`.

    Returns
    -------
    worst : LagMargin
    kappas, taus : ndarray
        The grid and its float margins (s).
    """
    controller = as_force_controller(controller)
    from scipy.optimize import minimize_scalar

    k0, k1 = float(kappa_interval[0]), float(kappa_interval[1])
    if not 0 <= k0 <= k1:
        raise ValueError(f"`kappa_interval` must satisfy 0 <= lo <= hi, got {kappa_interval!r}")
    kap = np.linspace(k0, k1, n_grid) if k1 > k0 else np.array([k0])

    gain = _check_ratio(stiffness_ratio)

    def tm(k):
        return lag_margin(controller, float(k), lag_on_force_compensation=lag_on_force_compensation,
                          certify=False, stiffness_ratio=gain).tau_max_s

    taus = np.array([tm(k) for k in kap])
    i = int(np.argmin(taus))
    k_best = float(kap[i])
    if 0 < i < kap.size - 1 and np.isfinite(taus[i]):
        res = minimize_scalar(tm, bounds=(kap[i - 1], kap[i + 1]), method="bounded",
                              options={"xatol": 1e-6 * max(1.0, k1)})
        if res.fun < taus[i]:
            k_best = float(res.x)
    worst = lag_margin(controller, k_best, lag_on_force_compensation=lag_on_force_compensation,
                       certify=certify, stiffness_ratio=gain)
    if certify and worst.status == "certified" and k1 > k0:
        if math.isfinite(worst.tau_max_s):
            worst = _certify_over_interval(controller, worst, (k0, k1),
                                           lag_on_force_compensation, tm, gain)
        elif gain == 1:
            worst = _certify_infinite_over_interval(controller, worst, (k0, k1),
                                                    lag_on_force_compensation)
        else:
            from dataclasses import replace
            worst = replace(worst, status="not_certified", checks=dict(
                worst.checks, reason="an infinite margin with a stiffness ratio is not "
                "proved on the whole kappa interval"))
    return worst, kap, taus


def _certify_infinite_over_interval(controller, worst, kappa_interval, lag):
    """An infinite margin at the float-worst κ is a claim about one κ only; prove it on the
    whole interval (``_edge.infinite_margin_certificate``) or refuse it (``not_certified``)."""
    from dataclasses import replace

    from rtverify.certify._edge import infinite_margin_certificate

    cert = infinite_margin_certificate(controller, kappa_interval, lag_on_force_compensation=lag)
    checks = dict(worst.checks, kappa_interval_certified=cert["certified"],
                  kappa_interval_1_s2=tuple(kappa_interval))
    if cert["certified"]:
        return replace(worst, checks=checks)
    checks["reason"] = ("an infinite margin was found at the sampled configurations but could "
                        "not be proved on the whole kappa interval (resultant sign test)")
    return replace(worst, status="not_certified", checks=checks)


def _certify_over_interval(controller, worst, kappa_interval, lag, tm, gain=1):
    """Prove a per-κ certified margin on the whole κ interval (no sampled κ is trusted).

    The frozen loop is Hurwitz for every (τ, κ) ∈ [0, τ_lo] × [κ_a, κ_b] iff the triangle
    certificate (``_edge.triangle_margin_certificate``: exact, the κ continuum) holds, and
    it is unstable just above τ_max at κ_worst (exact Routh, per-κ checks). If the float
    κ search missed a smaller margin, the triangle check fails; the κ grid is then refined
    (201 points plus a local search) and the check repeated; a margin that still fails is
    ``not_certified`` — never a certificate of what was only sampled.
    """
    from dataclasses import replace

    from rtverify.certify._edge import triangle_margin_certificate

    k0, k1 = kappa_interval
    for attempt in range(2):
        tri = triangle_margin_certificate(controller, worst.checks["tau_lo_s"], (k0, k1),
                                          lag_on_force_compensation=lag, stiffness_ratio=gain)
        checks = dict(worst.checks, kappa_interval_certified=tri["certified"],
                      kappa_interval_1_s2=(k0, k1), refinements=attempt)
        if tri["certified"]:
            return replace(worst, checks=checks)
        # refine: the true worst κ lies elsewhere
        kap = np.linspace(k0, k1, 201)
        taus = np.array([tm(k) for k in kap])
        i = int(np.argmin(taus))
        from scipy.optimize import minimize_scalar
        lo, hi = kap[max(i - 1, 0)], kap[min(i + 1, kap.size - 1)]
        k_best = float(kap[i])
        if hi > lo:
            r = minimize_scalar(tm, bounds=(lo, hi), method="bounded",
                                options={"xatol": 1e-9 * max(1.0, k1)})
            if r.fun < taus[i]:
                k_best = float(r.x)
        # the float margins can be wrong for badly scaled realisations (far too small at
        # some κ, so the float minimum is not the worst κ): the exact per-κ margins at the
        # float minimum and at both ends of the interval decide, the smallest one wins
        new = None
        for k in dict.fromkeys((k_best, float(k0), float(k1))):
            m = lag_margin(controller, k, lag_on_force_compensation=lag, certify=True,
                           stiffness_ratio=gain)
            if m.status == "certified" and math.isfinite(m.tau_max_s) and (
                    new is None or m.tau_max_s < new.tau_max_s):
                new = m
        if new is None or not new.tau_max_s < worst.tau_max_s:
            break
        worst = new
    return replace(worst, status="not_certified",
                   checks=dict(checks, reason="the margin at the float-worst configuration "
                               "does not hold on the whole kappa interval (triangle edge "
                               "check failed after refinement)"))
