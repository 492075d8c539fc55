"""Exact frozen-configuration certificates over the whole (τ_m, κ') box: the edge theorem.

The normal-axis characteristic polynomial of the evaluation-model loop is

    p(s; τ, κ) = p0(s) + τ p1(s) + (τ κ) p2(s),   p1 = s³ d_K,  p2 = s d_K,

(``_linear``; K = n_K/d_K the force controller), affine in the two parameters (τ, μ = τκ).
The box τ ∈ [τ_a, τ_b], κ ∈ [κ_a, κ_b] maps to the quadrilateral with vertices
(τ_a, τ_a κ_a), (τ_a, τ_a κ_b), (τ_b, τ_b κ_a), (τ_b, τ_b κ_b) in the (τ, μ) plane, so the
frozen loops form a polytope of polynomials whose edges are the images of the four sides:
two sides at constant κ (τ varies) and two at constant τ (κ varies). The degree is
invariant on the box (leading coefficient τ·lead(d_K) ≠ 0 for τ > 0). By the edge theorem
(Bartlett, Hollot & Lin, Math. Control Signals Systems 1, 1988) — equivalently the zero
exclusion principle — every member is Hurwitz iff one member is and no edge has a root on
the imaginary axis.

Each edge is a one-parameter affine family q(s; λ) = q_a(s) + λ q_b(s), λ ∈ [0, 1]. A root
can reach the imaginary axis at s = jω, ω > 0, only where E(u; λ) = O(u; λ) = 0 (u = ω²,
q(jω) = E + jωO), i.e. where the resultant Res_u(E, O)(λ) vanishes, or at s = 0 where
q(0; λ) = 0. Both are decided exactly: a Sturm count of the resultant on [0, 1] and the sign
of the affine q(0; λ) at both ends. Everything is exact for the rationalised (dyadic) float
data of the controller realisation that is simulated.

This proves *frozen* stability on the κ continuum (every constant configuration), which
the earlier per-κ grid certificate could not; the time variation of κ along the
trajectory is the Lyapunov route's job (``certify_loop``, ``lmi.box_parameter_stability``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from lmi.exact import routh_unstable_count
from lmi.exact import to_sympy_rational as _rat
from rtverify.certify._crossings import _loop_affine, _max_re
from rtverify.certify._exact_margin import _exact_polys
from rtverify.controller import ForceController

__all__ = ["FrozenBoxCertificate", "frozen_box_certificate", "infinite_margin_certificate",
           "segment_crossing_free",
           "triangle_margin_certificate"]


def _coeffs_desc(poly, deg):
    """Fraction coefficients of a sympy Poly, highest power first, padded to ``deg``."""
    c = [Fraction(int(x.p), int(x.q)) for x in poly.all_coeffs()]
    return [Fraction(0)] * (deg + 1 - len(c)) + c


def loop_parameter_polynomials(controller: ForceController, *, lag_on_force_compensation: bool = True,
                               stiffness_ratio=1):
    """Exact coefficient lists (highest power first, common degree) of p0, p1, p2.

    p(s; τ, κ) = p0 + τ p1 + τκ p2 (``p2 = 0`` without the lagged force compensation);
    with ``stiffness_ratio`` r (exact rational) p0 = s² d_K + r n_K (``_stiffness``).
    """
    p0, p1 = _exact_polys(controller, 0.0, lag=True, gain=stiffness_ratio)
    _, p1k = _exact_polys(controller, 1.0, lag=True, gain=stiffness_ratio)
    deg = max(p0.degree(), p1.degree(), p1k.degree())
    c0, c1, c1k = (_coeffs_desc(p, deg) for p in (p0, p1, p1k))
    c2 = [b - a for a, b in zip(c1, c1k)]
    if not lag_on_force_compensation:
        c2 = [Fraction(0)] * len(c2)
    return c0, c1, c2


def _combine(cs, ws):
    return [sum((w * c[k] for c, w in zip(cs, ws)), Fraction(0)) for k in range(len(cs[0]))]


def _segment_resultant(ca, cb):
    """Res_u(E, O)(λ) of q_a + λ q_b (sympy Poly in λ), or None when E or O vanishes."""
    import sympy as sp

    deg = len(ca) - 1
    lam, u = sp.symbols("lam u")
    cc = [_rat(a) + lam * _rat(b) for a, b in zip(ca[::-1], cb[::-1])]
    E = sp.Poly(sum(cc[k] * (-1) ** (k // 2) * u ** (k // 2) for k in range(0, deg + 1, 2)), u)
    O = sp.Poly(sum(cc[k] * (-1) ** ((k - 1) // 2) * u ** ((k - 1) // 2)
                    for k in range(1, deg + 1, 2)), u)
    if O.is_zero or E.is_zero:
        return None
    return sp.Poly(sp.resultant(E, O, u), lam)


def segment_crossing_free(ca, cb) -> dict:
    """Exact test that q_a + λ q_b has no root on the imaginary axis for any λ ∈ [0, 1].

    Parameters
    ----------
    ca, cb : list of Fraction
        Coefficients (highest power first, same length) of q_a and q_b.

    Returns
    -------
    dict
        ``free`` (True: proved free of imaginary-axis roots; False: a possible crossing or
        s = 0 root; None: degenerate, undecided), ``resultant_roots`` (real roots of
        Res_u(E, O)(λ) in [0, 1]), ``resultant_degree``, ``constant_term_ok``,
        ``crossing_lambdas`` (float midpoints of the isolating intervals of those roots).
    """
    import sympy as sp

    asc_a, asc_b = ca[::-1], cb[::-1]
    c0a, c0b = asc_a[0], asc_a[0] + asc_b[0]
    const_ok = (c0a != 0 and c0b != 0 and (c0a > 0) == (c0b > 0))
    out = {"constant_term_ok": bool(const_ok)}
    res = _segment_resultant(ca, cb)
    if res is None or res.is_zero:
        out.update(free=None, resultant_roots=None, resultant_degree=-1, crossing_lambdas=[])
        return out
    n_roots = int(res.count_roots(0, 1))
    lams = []
    if n_roots:
        for (a, b), _ in res.intervals(inf=0, sup=1):
            lams.append(float((sp.Rational(a) + sp.Rational(b)) / 2))
    out.update(free=bool(const_ok and n_roots == 0), resultant_roots=n_roots,
               resultant_degree=int(res.degree()), crossing_lambdas=lams)
    return out


@dataclass(frozen=True)
class FrozenBoxCertificate:
    """Exact frozen stability of the normal-axis loop on a (τ_m, κ') box.

    Attributes
    ----------
    status : str
        ``certified`` (every frozen (τ_m, κ') in the box is Hurwitz, proved exactly),
        ``unstable`` (an exact Routh count > 0 at ``witness``), ``not_certified`` (``reason``).
    tau_interval_s, kappa_interval_1_s2 : (float, float)
    witness : dict or None
        ``{"tau_m_s", "kappa_1_s2", "rhp_roots"}`` when unstable.
    edges : dict
        Per edge (``kappa_lo``, ``kappa_hi``, ``tau_lo``, ``tau_hi``) the result of
        :func:`segment_crossing_free`.
    max_real_part_1_s : float
        Float diagnostic: largest Re λ on a 9 × 9 grid of the box (1/s).
    reason : str
    wall_s : float
    """

    status: str
    tau_interval_s: tuple
    kappa_interval_1_s2: tuple
    witness: dict | None = None
    edges: dict = field(default_factory=dict)
    max_real_part_1_s: float = math.nan
    reason: str = ""
    wall_s: float = 0.0

    @property
    def certified(self) -> bool:
        """True when stability on the whole box is proved."""
        return self.status == "certified"


def _check_box(tau_interval_s, kappa_interval):
    try:
        ta, tb = (float(x) for x in tau_interval_s)
    except (TypeError, ValueError):
        raise TypeError("`tau_interval_s` must be a pair (lo, hi) of floats (s)") from None
    try:
        ka, kb = (float(x) for x in kappa_interval)
    except (TypeError, ValueError):
        raise TypeError("`kappa_interval_1_s2` must be a pair (lo, hi) of floats (1/s^2)") from None
    if not (math.isfinite(ta) and math.isfinite(tb) and 0 < ta <= tb):
        raise ValueError(f"`tau_interval_s` must satisfy 0 < lo <= hi < inf, got {tau_interval_s!r}")
    if not (math.isfinite(ka) and math.isfinite(kb) and 0 <= ka <= kb):
        raise ValueError(f"`kappa_interval_1_s2` must satisfy 0 <= lo <= hi < inf, "
                         f"got {kappa_interval!r}")
    return ta, tb, ka, kb


def _witness_search(controller, lag, box, witness_at, n=9):
    """Float sweep of max Re λ over an n × n grid; exact Routh at the worst points."""
    ta, tb, ka, kb = box
    best = []
    for k in np.linspace(ka, kb, n):
        A0, A1 = _loop_affine(controller, float(k), lag)
        for t in np.linspace(ta, tb, n):
            best.append((_max_re(A0, A1, float(t)), float(t), float(k)))
    best.sort(reverse=True)
    mre = best[0][0]
    for re_, t, k in best[:3]:
        if re_ <= 0:
            break
        w = witness_at(Fraction(t), Fraction(k))
        if w is not None:
            return w, mre
    return None, mre


def frozen_box_certificate(controller: ForceController, tau_interval_s: tuple[float, float],
                           kappa_interval_1_s2: tuple[float, float], *,
                           lag_on_force_compensation: bool = True) -> FrozenBoxCertificate:
    """Prove every frozen loop on the (τ_m, κ') box Hurwitz, or find an exact witness.

    Parameters
    ----------
    controller : ForceController
        Any SISO LTI force controller (e_F in N → v).
    tau_interval_s : (float, float)
        [τ_a, τ_b] (s), 0 < τ_a ≤ τ_b.
    kappa_interval_1_s2 : (float, float)
        [κ_a, κ_b] (1/s²), 0 ≤ κ_a ≤ κ_b, e.g. ``kappa_range()``.
    lag_on_force_compensation : bool
        Evaluation model (True) or the counterfactual without the lagged compensation.

    Returns
    -------
    FrozenBoxCertificate
    """
    t0 = time.perf_counter()
    box = _check_box(tau_interval_s, kappa_interval_1_s2)
    ta, tb, ka, kb = box
    lag = lag_on_force_compensation
    c0, c1, c2 = loop_parameter_polynomials(controller, lag_on_force_compensation=lag)

    def at(t, k):
        return _combine([c0, c1, c2], [Fraction(1), t, t * k])

    def done(status, reason="", witness=None, edges=None, mre=math.nan):
        return FrozenBoxCertificate(status, (ta, tb), (ka, kb), witness, edges or {}, mre,
                                    reason, time.perf_counter() - t0)

    def witness_at(t, k):
        """The exact witness {tau_m_s, kappa_1_s2, rhp_roots} if p(·; t, k) is unstable."""
        cnt = routh_unstable_count(at(t, k))
        if cnt is not None and cnt > 0:
            return {"tau_m_s": float(t), "kappa_1_s2": float(k), "rhp_roots": int(cnt)}
        return None

    def unstable(w, edges=None, mre=math.nan):
        return done("unstable", f"{w['rhp_roots']} right-half-plane root(s) at tau_m = "
                                f"{w['tau_m_s']:.6g} s, kappa = {w['kappa_1_s2']:.6g} 1/s^2 "
                                "(exact Routh)", w, edges, mre)

    Ta, Tb, Ka, Kb = (Fraction(x) for x in (ta, tb, ka, kb))
    for t, k in [(Ta, Ka), (Ta, Kb), (Tb, Ka), (Tb, Kb)]:
        w = witness_at(t, k)
        if w is not None:
            return unstable(w)
    n_a = routh_unstable_count(at(Ta, Ka))       # 0, or None for a degenerate Routh array
    # sides: constant κ (τ from τ_a to τ_b), constant τ (κ from κ_a to κ_b)
    sides = {"kappa_lo": ((Ta, Ka), (Tb, Ka)), "kappa_hi": ((Ta, Kb), (Tb, Kb)),
             "tau_lo": ((Ta, Ka), (Ta, Kb)), "tau_hi": ((Tb, Ka), (Tb, Kb))}
    edges = {}
    for name, (pa, pb) in sides.items():
        qa = at(*pa)
        qb = [y - x for x, y in zip(qa, at(*pb))]
        if not any(qb):
            edges[name] = {"free": True, "resultant_roots": 0, "resultant_degree": 0,
                           "constant_term_ok": qa[-1] != 0, "crossing_lambdas": [],
                           "degenerate_point": True}
            continue
        edges[name] = segment_crossing_free(qa, qb)
    if all(e["free"] for e in edges.values()) and n_a == 0:
        return done("certified", edges=edges)
    witness, mre = _witness_search(controller, lag, box, witness_at)
    if witness is not None:
        return unstable(witness, edges, mre)
    # possible crossings on an edge: test exactly just beyond each isolated root
    for name, e in edges.items():
        (t_a, k_a), (t_b, k_b) = sides[name]
        for lam in e.get("crossing_lambdas", []):
            for dl in (Fraction(1, 10**6), -Fraction(1, 10**6)):
                L = min(max(Fraction(lam) + dl, Fraction(0)), Fraction(1))
                w = witness_at(t_a + L * (t_b - t_a), k_a + L * (k_b - k_a))
                if w is not None:
                    return unstable(w, edges, mre)
    bad = [f"{n}: {e['resultant_roots']} resultant root(s)" if e["free"] is False and
           e["constant_term_ok"] else f"{n}: undecided" for n, e in edges.items() if not e["free"]]
    if n_a is None:
        bad.append("degenerate Routh array at (tau_lo, kappa_lo)")
    return done("not_certified", "; ".join(bad) + " (no unstable member found)", None, edges, mre)


def triangle_margin_certificate(controller: ForceController, tau_lo_s: float,
                                kappa_interval_1_s2: tuple[float, float], *,
                                lag_on_force_compensation: bool = True,
                                stiffness_ratio=1) -> dict:
    """Exact proof that the frozen loop is Hurwitz for every τ ∈ [0, τ_lo] and κ' in the interval.

    The set {(τ, τκ)} is a triangle with apex τ = 0 (where p = p0 and the degree drops).
    Its sides are the two constant-κ segments from the apex and the constant-τ segment at
    τ_lo. Proof: p0 Hurwitz (Routh), p(·; τ_lo, κ_a) Hurwitz, no imaginary-axis root on the
    side τ = τ_lo (:func:`segment_crossing_free`) nor on the two κ sides for τ ∈ (0, τ_lo]
    (Sturm count of the τ-resultant); for τ > 0 the degree is constant, so by zero exclusion
    no root crosses anywhere inside.

    ``stiffness_ratio`` r = K_e/K_e,nom (exact rational): the loop of r·K(s), κ' that of
    the true stiffness.

    Returns
    -------
    dict
        ``certified`` (bool) and the individual checks.
    """
    ka, kb = (float(x) for x in kappa_interval_1_s2)
    if not (math.isfinite(tau_lo_s) and tau_lo_s > 0):
        raise ValueError(f"`tau_lo_s` must be finite and > 0, got {tau_lo_s!r}")
    lag = lag_on_force_compensation
    c0, c1, c2 = loop_parameter_polynomials(controller, lag_on_force_compensation=lag,
                                            stiffness_ratio=stiffness_ratio)
    T, Ka, Kb = Fraction(tau_lo_s), Fraction(ka), Fraction(kb)
    checks = {"nominal_stable": routh_unstable_count(c0) == 0,
              "stable_at_corner": routh_unstable_count(
                  _combine([c0, c1, c2], [Fraction(1), T, T * Ka])) == 0}
    for name, k in (("kappa_lo", Ka), ("kappa_hi", Kb)):
        qb = _combine([c1, c2], [Fraction(1), k])          # p = p0 + τ (p1 + κ p2)
        cb = [T * x for x in qb]
        # λ = τ/τ_lo ∈ (0, 1]; a resultant root at λ = 0 is τ = 0 itself (degree drop)
        n = _count_open_left(c0, cb)
        c0_ok = c0[-1] != 0 and (c0[-1] > 0) == (c0[-1] + cb[-1] > 0) and c0[-1] + cb[-1] != 0
        seg = {"resultant_roots": n, "constant_term_ok": bool(c0_ok)}
        checks[name] = seg
        checks[name + "_free"] = bool(seg["constant_term_ok"] and n == 0)
    top = segment_crossing_free(_combine([c0, c1, c2], [Fraction(1), T, T * Ka]),
                                [T * (Kb - Ka) * x for x in c2]) if kb > ka else \
        {"free": True, "resultant_roots": 0}
    checks["tau_lo_edge"] = top
    checks["certified"] = bool(checks["nominal_stable"] and checks["stable_at_corner"]
                               and checks["kappa_lo_free"] and checks["kappa_hi_free"]
                               and top["free"])
    return checks


def _count_open_left(ca, cb) -> int | None:
    """Real roots in (0, 1] of the λ-resultant of q_a + λ q_b (λ = 0 excluded)."""
    res = _segment_resultant(ca, cb)
    if res is None or res.is_zero:
        return None
    cnt = int(res.count_roots(0, 1))
    if res.eval(0) == 0:
        cnt -= 1
    return cnt


def infinite_margin_certificate(controller: ForceController,
                                kappa_interval_1_s2: tuple[float, float], *,
                                lag_on_force_compensation: bool = True) -> dict:
    """Exact proof that the frozen loop is Hurwitz for every τ ≥ 0 and κ' in the interval.

    With p(s; τ, κ) = p0 + τ (p1 + κ p2) and p(jω) = E(u) + jω O(u), u = ω², a root on the
    imaginary axis at ω > 0 needs R(τ, κ) = Res_u(E, O) = 0 (the leading coefficient
    τ·lead(d_K) of p is non-zero for τ > 0, so the resultant characterises a common root),
    and a root at s = 0 needs p0(0) = 0 (p(0) does not depend on τ or κ). Write
    R = Σ_j c_j(κ) τ^j. If every c_j is either identically zero or of one strict sign on the
    whole κ interval (exact Sturm count and one sign evaluation), and all these signs agree,
    R has no root with τ > 0 for any κ there (Descartes). With p0 Hurwitz (Routh), one loop
    p(·; 1, κ_a) Hurwitz, and the degree constant for τ > 0, no root reaches the closed right
    half plane anywhere on (0, ∞) × [κ_a, κ_b] (zero exclusion on a connected set).

    The sign test is sufficient, not necessary: ``certified`` False means *not proved*
    (the margin may still be infinite), never that the loop is unstable.

    Returns
    -------
    dict
        ``certified`` (bool) and the individual checks.
    """
    import sympy as sp

    ka, kb = (float(x) for x in kappa_interval_1_s2)
    if not (math.isfinite(ka) and math.isfinite(kb) and 0 <= ka <= kb):
        raise ValueError(f"`kappa_interval_1_s2` must satisfy 0 <= lo <= hi < inf, "
                         f"got {kappa_interval_1_s2!r}")
    lag = lag_on_force_compensation
    c0, c1, c2 = loop_parameter_polynomials(controller, lag_on_force_compensation=lag)
    checks = {"nominal_stable": routh_unstable_count(c0) == 0,
              "stable_at_tau_1": routh_unstable_count(
                  _combine([c0, c1, c2], [Fraction(1), Fraction(1), Fraction(ka)])) == 0,
              "constant_term_nonzero": c0[-1] != 0}
    if not all(checks.values()):
        checks["certified"] = False
        return checks
    deg = len(c0) - 1
    t, k, u = sp.symbols("t k u")
    asc = [_rat(a) + t * (_rat(b) + k * _rat(c)) for a, b, c in zip(c0[::-1], c1[::-1], c2[::-1])]
    E = sp.Poly(sum(asc[j] * (-1) ** (j // 2) * u ** (j // 2) for j in range(0, deg + 1, 2)), u)
    O = sp.Poly(sum(asc[j] * (-1) ** ((j - 1) // 2) * u ** ((j - 1) // 2)
                    for j in range(1, deg + 1, 2)), u)
    R = sp.Poly(sp.resultant(E, O, u), t)
    if R.is_zero:
        checks.update(certified=False, reason="the resultant vanishes identically")
        return checks
    Ka, Kb = sp.Rational(Fraction(ka).numerator, Fraction(ka).denominator), \
        sp.Rational(Fraction(kb).numerator, Fraction(kb).denominator)
    signs = set()
    for cj in R.all_coeffs():
        q = sp.Poly(cj, k)
        if q.is_zero:
            continue
        if q.degree() > 0 and q.count_roots(Ka, Kb) > 0:
            signs.add(0)
            break
        v = q.eval(Ka)
        signs.add(1 if v > 0 else -1)
    checks["resultant_degree_tau"] = int(R.degree())
    checks["coefficient_signs"] = sorted(signs)
    checks["certified"] = bool(len(signs) == 1 and 0 not in signs)
    return checks
