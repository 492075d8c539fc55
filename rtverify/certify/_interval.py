"""Exact certificates that the frozen loop is stable on a whole drive-lag interval [τ_a, τ_b].

Stable at τ_a (exact Routh), p(0, ·) ≠ 0 and no real root of the τ-resultant in [τ_a, τ_b]
(exact Sturm count) imply stable on the whole interval: roots can leave the left half-plane
only through the imaginary axis, at a crossing value of τ.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from lmi.exact import count_real_roots as _count_in
from lmi.exact import routh_unstable_count
from rtverify.certify._crossings import _loop_affine, _max_re
from rtverify.certify._exact_margin import _exact_data
from rtverify.controller import ForceController, as_force_controller

__all__ = ["LagIntervalCertificate", "lag_interval_certificate", "interval_certificate_over_kappa"]


@dataclass(frozen=True)
class LagIntervalCertificate:
    """Stability of the frozen normal-axis loop for every τ_m in a closed interval.

    Attributes
    ----------
    status : str
        ``"certified"`` (exact: p(·, τ_a) Hurwitz by Routh and the τ-resultant has no real
        root in [τ_a, τ_b]), ``"unstable"`` (exact Routh finds an unstable τ in the interval,
        ``checks["unstable_at_s"]``), or ``"not_certified"`` (with ``reason``).
    tau_interval_s : (float, float)
    kappa_1_s2 : float
    max_real_part_1_s : float
        Float diagnostic: largest Re λ of A(τ) on a 33-point τ grid of the interval (1/s).
    reason : str
    checks : dict
    wall_s : float
    """

    status: str
    tau_interval_s: tuple
    kappa_1_s2: float
    max_real_part_1_s: float
    reason: str = ""
    checks: dict = field(default_factory=dict)
    wall_s: float = 0.0

    @property
    def certified(self) -> bool:
        """True when the exact checks proved stability on the whole interval."""
        return self.status == "certified"


def lag_interval_certificate(controller: ForceController, kappa_1_s2: float,
                             tau_interval_s: tuple[float, float], *,
                             lag_on_force_compensation: bool = True) -> LagIntervalCertificate:
    """Prove the frozen loop stable for every τ_m ∈ [τ_a, τ_b] (exact arithmetic).

    A root of p(s, τ) = p0 + τ p1 can reach the imaginary axis only where the τ-resultant
    Res_u(E, O)(τ) vanishes (a pair λ_i + λ_j = 0), where p(0, τ) = 0, or where the leading
    coefficient (∝ τ) vanishes. So: p(·, τ_a) Hurwitz (exact Routh), p(0, ·) ≠ 0 and no real
    root of the resultant in [τ_a, τ_b] (exact Sturm count) ⇒ Hurwitz on the whole interval.
    This needs no stability at τ = 0 (designs that are stable only for τ_m away from 0 are
    judged correctly) and no float margin. Everything is exact for the rationalised
    (dyadic) float data of the realisation that is simulated; no minimal realisation or
    reduction is applied, so a near-cancelling or near-integrator mode is judged as it is.
    """
    controller = as_force_controller(controller)
    t0 = time.perf_counter()
    ta, tb = float(tau_interval_s[0]), float(tau_interval_s[1])
    if not 0 < ta <= tb:
        raise ValueError(f"`tau_interval_s` must satisfy 0 < lo <= hi, got {tau_interval_s!r}")
    if not (kappa_1_s2 >= 0 and math.isfinite(kappa_1_s2)):
        raise ValueError(f"`kappa_1_s2` must be finite and >= 0, got {kappa_1_s2!r}")
    lag = lag_on_force_compensation
    A0, A1 = _loop_affine(controller, kappa_1_s2, lag)
    taus = np.linspace(ta, tb, 33)
    mre = max(_max_re(A0, A1, t) for t in taus)
    coeffs, res, const_ok = _exact_data(controller, kappa_1_s2, lag)
    n_a = routh_unstable_count(coeffs(Fraction(ta)))
    checks = {"routh_unstable_at_lo": n_a, "constant_term_nonzero": const_ok}
    n_roots = _count_in(res, ta, tb)
    checks["resultant_roots_in_interval"] = n_roots
    checks["resultant_degree"] = int(res.degree()) if not res.is_zero else -1

    def done(status, reason=""):
        return LagIntervalCertificate(status, (ta, tb), float(kappa_1_s2), float(mre), reason,
                                      checks, time.perf_counter() - t0)

    if n_a is not None and n_a > 0:
        checks["unstable_at_s"] = ta
        return done("unstable", f"{n_a} right-half-plane root(s) at tau = {ta:.6g} s (exact Routh)")
    for t in taus:                               # an exact witness of instability, if any
        if _max_re(A0, A1, t) > 0:
            n_t = routh_unstable_count(coeffs(Fraction(float(t))))
            if n_t is not None and n_t > 0:
                checks["unstable_at_s"] = float(t)
                return done("unstable", f"{n_t} right-half-plane root(s) at tau = {t:.6g} s "
                                        "(exact Routh)")
    if n_a is None:
        return done("not_certified", "degenerate Routh array at the lower end")
    if not const_ok:
        return done("not_certified", "p(0) vanishes")
    if n_roots is None:
        return done("not_certified", "identically vanishing resultant")
    if n_roots:
        return done("not_certified", f"{n_roots} possible crossing(s) in the interval "
                                     "(real roots of the tau-resultant)")
    return done("certified")


def interval_certificate_over_kappa(controller: ForceController,
                                    kappa_interval: tuple[float, float],
                                    tau_interval_s: tuple[float, float], *, n_grid: int = 5,
                                    lag_on_force_compensation: bool = True) -> dict:
    """``lag_interval_certificate`` at ``n_grid`` configurations κ' plus the float-worst one.

    The worst κ' is located by a float eigenvalue sweep over (τ, κ') (9 × 17 points, then
    a bounded refinement). Each κ' point is an exact certificate; the continuum between the
    points is covered by the LMI route, not here.

    Returns
    -------
    dict
        ``status`` (``certified`` iff every point is; ``unstable`` if any point is),
        ``certificates`` (list of LagIntervalCertificate), ``kappa_worst_1_s2``,
        ``max_real_part_1_s`` (sweep), ``reason``.
    """
    controller = as_force_controller(controller)
    from scipy.optimize import minimize_scalar

    k0, k1 = float(kappa_interval[0]), float(kappa_interval[1])
    if not 0 <= k0 <= k1:
        raise ValueError(f"`kappa_interval` must satisfy 0 <= lo <= hi, got {kappa_interval!r}")
    ta, tb = float(tau_interval_s[0]), float(tau_interval_s[1])
    lag = lag_on_force_compensation
    kg = np.linspace(k0, k1, 17) if k1 > k0 else np.array([k0])
    tg = np.linspace(ta, tb, 9)

    def worst_re(k):
        A0, A1 = _loop_affine(controller, float(k), lag)
        return max(_max_re(A0, A1, t) for t in tg)

    f = np.array([worst_re(k) for k in kg])
    i = int(np.argmax(f))
    kw = float(kg[i])
    if 0 < i < kg.size - 1:
        r = minimize_scalar(lambda k: -worst_re(k), bounds=(kg[i - 1], kg[i + 1]),
                            method="bounded")
        if -r.fun > f[i]:
            kw = float(r.x)
    pts = sorted(set([float(k) for k in (np.linspace(k0, k1, n_grid) if k1 > k0 else [k0])]
                     + [kw]))
    certs = [lag_interval_certificate(controller, k, (ta, tb), lag_on_force_compensation=lag)
             for k in pts]
    if any(c.status == "unstable" for c in certs):
        status = "unstable"
    elif all(c.certified for c in certs):
        status = "certified"
    else:
        status = "not_certified"
    reason = "; ".join(f"kappa={c.kappa_1_s2:.6g}: {c.reason}" for c in certs if c.reason)
    return {"status": status, "certificates": certs, "kappa_worst_1_s2": kw,
            "max_real_part_1_s": float(np.max(f)), "reason": reason}
