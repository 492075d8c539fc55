"""Analytic lag margins from exact imaginary-axis crossings (SPEC §6, LMI_NOTES "Uncertain drive lag").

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

from rtverify.closedloop import ForceController

__all__ = [
    "LagMargin", "controller_polynomials", "loop_polynomials", "lag_margin",
    "pd_lag_margin_closed_form", "pd_omega0_limit_closed_form", "routh_unstable_count",
    "margin_over_kappa",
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
        ``"certified"`` (exact checks passed), ``"not_certified"`` (float result only, or an
        exact check failed / was degenerate), ``"unstable_nominal"`` (p0 not Hurwitz).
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


# ----------------------------------------------------------------------------- polynomials
def controller_polynomials(controller: ForceController) -> tuple[np.ndarray, np.ndarray]:
    """Numerator and denominator of K(s) = n_K/d_K (descending powers, float).

    Uses the SISO identity C adj(sI − A) B = det(sI − A + B C) − det(sI − A).
    """
    if not isinstance(controller, ForceController):
        raise TypeError(f"`controller` must be a ForceController, got {type(controller).__name__}")
    A, B, C = controller.A, controller.B, controller.C
    if controller.order:
        den = np.real(np.poly(A))
        num = np.real(np.poly(A - np.outer(B, C))) - den
    else:
        den = np.array([1.0])
        num = np.array([0.0])
    num = np.polyadd(num, controller.D * den)
    if controller.D_dot:
        num = np.polyadd(num, controller.D_dot * np.polymul([1.0, 0.0], den))
    return np.trim_zeros(num, "f") if np.any(num) else np.array([0.0]), den


def loop_polynomials(controller: ForceController, kappa_1_s2: float, *,
                     lag_on_force_compensation: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """p0, p1 (descending, equal length) with p(s, τ) = p0(s) + τ p1(s).

    p0 = s² d_K + n_K,  p1 = (s³ + κ' s) d_K  (κ' → 0 without lag on the compensation).
    """
    num, den = controller_polynomials(controller)
    p0 = np.polyadd(np.polymul([1.0, 0.0, 0.0], den), num)
    kap = float(kappa_1_s2) if lag_on_force_compensation else 0.0
    p1 = np.polymul([1.0, 0.0, kap, 0.0], den)
    m = max(p0.size, p1.size)
    return np.pad(p0, (m - p0.size, 0)), np.pad(p1, (m - p1.size, 0))


def _even_odd(c_asc):
    """E(u), O(u) (ascending in u) of p(jω) = E(ω²) + jω O(ω²) for ascending coefficients."""
    E = [c_asc[k] * (-1) ** (k // 2) for k in range(0, len(c_asc), 2)]
    O = [c_asc[k] * (-1) ** ((k - 1) // 2) for k in range(1, len(c_asc), 2)]
    return E, O


def _crossings_float(p0: np.ndarray, p1: np.ndarray) -> list[tuple[float, float]]:
    """All (τ > 0, ω > 0) imaginary-axis crossings of p0 + τ p1, in floating point."""
    roots0 = np.roots(p0)
    mags = np.abs(roots0[np.abs(roots0) > 0])
    ws = float(np.exp(np.mean(np.log(mags)))) if mags.size else 1.0
    k = np.arange(p0.size)[::-1]
    a0 = p0 * ws**k
    a1 = p1 * ws**k
    sc = np.max(np.abs(a0))
    a0, a1 = a0 / sc, a1 / sc
    E0, O0 = (np.array(v, float) for v in _even_odd(a0[::-1]))
    E1, O1 = (np.array(v, float) for v in _even_odd(a1[::-1]))
    P = np.polynomial.polynomial
    Q = P.polysub(P.polymul(O0, E1), P.polymul(E0, O1))
    Q = np.trim_zeros(Q, "b")
    out = []
    if Q.size < 2:
        return out
    dQ = P.polyder(Q)
    for r in P.polyroots(Q):
        if abs(r.imag) > 1e-7 * max(1.0, abs(r.real)) or r.real <= 0:
            continue
        u = r.real
        for _ in range(3):                      # Newton polish
            d = P.polyval(u, dQ)
            if d == 0:
                break
            u = u - P.polyval(u, Q) / d
        if u <= 0:
            continue
        e0, o0 = P.polyval(u, E0), P.polyval(u, O0)
        e1, o1 = P.polyval(u, E1), P.polyval(u, O1)
        den = e1 * e1 + u * o1 * o1
        if den == 0:
            continue
        tau_scaled = -(e0 * e1 + u * o0 * o1) / den
        if tau_scaled > 0:
            # residual check: |p0 + τ p1| small at s = jω
            s = 1j * math.sqrt(u)
            res = abs(np.polyval(a0, s) + tau_scaled * np.polyval(a1, s))
            ref = np.sum(np.abs(a0) * abs(s) ** np.arange(a0.size)[::-1]) + 1e-300
            if res <= 1e-6 * ref:
                out.append((float(tau_scaled), float(math.sqrt(u) * ws)))
    return sorted(out)


# ----------------------------------------------------------------------------- exact checks
def routh_unstable_count(coeffs_desc) -> int | None:
    """Number of right-half-plane roots by the Routh array in exact arithmetic.

    Parameters
    ----------
    coeffs_desc : sequence of numbers (converted to Fraction exactly)
        Polynomial coefficients, highest power first; the leading one must be non-zero.

    Returns
    -------
    int or None
        Sign changes of the first column; None when a zero appears in the first column
        (degenerate case: roots on or symmetric about the imaginary axis).
    """
    c = [Fraction(x) for x in coeffs_desc]
    while c and c[0] == 0:
        c.pop(0)
    if not c:
        return None
    n = len(c) - 1
    if n == 0:
        return 0
    r0 = c[0::2]
    r1 = c[1::2]
    width = len(r0)
    r1 = r1 + [Fraction(0)] * (width - len(r1))
    first = [r0[0], r1[0]]
    rows = [r0, r1]
    for _ in range(n - 1):
        a, b = rows[-2], rows[-1]
        if b[0] == 0:
            return None
        new = [(b[0] * a[j + 1] - a[0] * b[j + 1]) / b[0] for j in range(width - 1)] + [Fraction(0)]
        rows.append(new)
        first.append(new[0])
    if any(x == 0 for x in first):
        return None
    return sum(1 for x, y in zip(first, first[1:]) if (x > 0) != (y > 0))


def _exact_polys(controller: ForceController, kappa: float, lag: bool):
    import sympy as sp

    s = sp.Symbol("s")
    n = controller.order
    R = sp.Rational
    if n:
        A = sp.Matrix(n, n, [R(float(x)) for x in controller.A.ravel()])
        B = sp.Matrix(n, 1, [R(float(x)) for x in controller.B])
        C = sp.Matrix(1, n, [R(float(x)) for x in controller.C])
        den = A.charpoly(s).as_expr()
        num = (A - B * C).charpoly(s).as_expr() - den
    else:
        den = sp.Integer(1)
        num = sp.Integer(0)
    num = num + R(controller.D) * den + R(controller.D_dot) * s * den
    kap = R(float(kappa)) if lag else sp.Integer(0)
    p0 = sp.Poly(sp.expand(s**2 * den + num), s)
    p1 = sp.Poly(sp.expand((s**3 + kap * s) * den), s)
    return p0, p1


def _exact_check(controller, kappa, lag, tau_max, rel_gap=1e-6) -> dict:
    import sympy as sp

    p0, p1 = _exact_polys(controller, kappa, lag)
    deg = max(p0.degree(), p1.degree())

    def coeffs(tau):
        c0 = [Fraction(int(x.p), int(x.q)) for x in p0.all_coeffs()]
        c1 = [Fraction(int(x.p), int(x.q)) for x in p1.all_coeffs()]
        c0 = [Fraction(0)] * (deg + 1 - len(c0)) + c0
        c1 = [Fraction(0)] * (deg + 1 - len(c1)) + c1
        return [a + tau * b for a, b in zip(c0, c1)]

    checks = {"nominal_stable": routh_unstable_count(coeffs(Fraction(0))) == 0}
    u, t = sp.symbols("u t")
    ca = [p0.coeff_monomial(p0.gen**k) + t * p1.coeff_monomial(p1.gen**k) for k in range(deg + 1)]
    E = sp.Poly(sum(ca[k] * (-1) ** (k // 2) * u ** (k // 2) for k in range(0, deg + 1, 2)), u)
    O = sp.Poly(sum(ca[k] * (-1) ** ((k - 1) // 2) * u ** ((k - 1) // 2)
                    for k in range(1, deg + 1, 2)), u)
    res = sp.Poly(sp.resultant(E, O, u), t)
    const = ca[0]
    checks["constant_term_nonzero"] = bool(sp.Poly(const, t).eval(0) != 0) and \
        sp.Poly(const, t).degree() <= 0
    if math.isinf(tau_max):
        tau_lo = Fraction(1)
        checks["stable_below"] = routh_unstable_count(coeffs(tau_lo)) == 0
        checks["unstable_above"] = True
        if res.is_zero:
            checks["crossings_below"] = None
        else:
            checks["crossings_below"] = int(res.count_roots(0, None)) - (1 if res.eval(0) == 0 else 0)
        checks["tau_lo_s"] = math.inf
        checks["tau_hi_s"] = math.inf
    else:
        tau_lo = Fraction(tau_max) * (1 - Fraction(rel_gap))
        tau_hi = Fraction(tau_max) * (1 + Fraction(rel_gap))
        checks["stable_below"] = routh_unstable_count(coeffs(tau_lo)) == 0
        n_hi = routh_unstable_count(coeffs(tau_hi))
        checks["unstable_above"] = n_hi is not None and n_hi > 0
        if res.is_zero:
            checks["crossings_below"] = None
        else:
            lo = sp.Rational(tau_lo.numerator, tau_lo.denominator)
            cnt = int(res.count_roots(0, lo))
            if res.eval(0) == 0:
                cnt -= 1            # τ = 0 itself is not in (0, τ_lo]
            checks["crossings_below"] = cnt
        checks["tau_lo_s"] = float(tau_lo)
        checks["tau_hi_s"] = float(tau_hi)
    checks["resultant_degree"] = int(res.degree()) if not res.is_zero else -1
    return checks


# ----------------------------------------------------------------------------- public
def lag_margin(controller: ForceController, kappa_1_s2: float, *,
               lag_on_force_compensation: bool = True, certify: bool = True,
               rel_gap: float = 1e-6) -> LagMargin:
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
        Run the exact rational checks (tens of ms); False gives the float result only.
    rel_gap : float
        Relative distance of τ_lo, τ_hi from τ_max for the exact Routh checks.

    Returns
    -------
    LagMargin
    """
    if not (kappa_1_s2 >= 0 and math.isfinite(kappa_1_s2)):
        raise ValueError(f"`kappa_1_s2` must be finite and >= 0, got {kappa_1_s2!r}")
    if not 0 < rel_gap < 0.1:
        raise ValueError(f"`rel_gap` must be in (0, 0.1), got {rel_gap!r}")
    t0 = time.perf_counter()
    p0, p1 = loop_polynomials(controller, kappa_1_s2,
                              lag_on_force_compensation=lag_on_force_compensation)
    nominal_ok = bool(np.all(np.real(np.roots(np.trim_zeros(p0, "f"))) < 0))
    if not nominal_ok:
        return LagMargin(0.0, math.nan, "unstable_nominal", "crossing", float(kappa_1_s2),
                         {"nominal_stable": False}, time.perf_counter() - t0)
    cr = _crossings_float(p0, p1)
    tau_max, w_c = (cr[0] if cr else (math.inf, math.nan))
    method = "crossing"
    status = "not_certified"
    checks: dict = {}
    if certify:
        method = "crossing+exact"
        checks = _exact_check(controller, kappa_1_s2, lag_on_force_compensation, tau_max, rel_gap)
        ok = (checks["nominal_stable"] and checks["stable_below"] and checks["unstable_above"]
              and checks["crossings_below"] == 0 and checks["constant_term_nonzero"])
        status = "certified" if ok else "not_certified"
    return LagMargin(float(tau_max), float(w_c), status, method, float(kappa_1_s2), checks,
                     time.perf_counter() - t0)


def pd_lag_margin_closed_form(omega0_rad_s: float, delta_rad_s: float, kappa_1_s2: float, *,
                              lag_on_force_compensation: bool = True) -> tuple[float, float]:
    """Closed-form lag margin of the PD loop, k_p = ω0², k_d = 2 ω0.

    Ideal PD (δ = ∞): p = τ s³ + s² + (k_d + τκ) s + k_p, Hurwitz iff τ (k_p − κ) < k_d, so
    τ_max = 2 ω0 / (ω0² − κ) (∞ if ω0² ≤ κ), crossing at ω = ω0. Without lag on the
    compensation κ = 0 and τ_max = 2/ω0.

    Tame PD (finite δ): p = τ s⁴ + (1 + τδ) s³ + (δ + τκ) s² + (k_p + k_d δ + τκδ) s + k_p δ;
    with all coefficients positive, Hurwitz iff h(τ) = a3 a2 a1 − a4 a1² − a3² a0 > 0, a
    cubic in τ; τ_max is its smallest positive root, crossing at ω² = a1/a3.

    Returns
    -------
    tau_max_s, crossing_rad_s : float
    """
    w0 = float(omega0_rad_s)
    kp, kd = w0 * w0, 2.0 * w0
    kap = float(kappa_1_s2) if lag_on_force_compensation else 0.0
    d = float(delta_rad_s)
    if math.isinf(d):
        if kp <= kap:
            return math.inf, math.nan
        return kd / (kp - kap), w0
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
                      certify: bool = True) -> tuple[LagMargin, np.ndarray, np.ndarray]:
    """Smallest lag margin over every configuration, κ' ∈ [κ_min, κ_max].

    κ' is a continuous function of the contact angle, so its range along the circle is the
    whole interval; the normal-axis loop depends on the configuration only through κ'.
    A grid of ``n_grid`` points is refined by a bounded scalar minimisation around the grid
    minimum, and the margin at the minimiser is (optionally) certified.

    Returns
    -------
    worst : LagMargin
    kappas, taus : ndarray
        The grid and its float margins (s).
    """
    from scipy.optimize import minimize_scalar

    k0, k1 = float(kappa_interval[0]), float(kappa_interval[1])
    if not 0 <= k0 <= k1:
        raise ValueError(f"`kappa_interval` must satisfy 0 <= lo <= hi, got {kappa_interval!r}")
    kap = np.linspace(k0, k1, n_grid) if k1 > k0 else np.array([k0])

    def tm(k):
        return lag_margin(controller, float(k), lag_on_force_compensation=lag_on_force_compensation,
                          certify=False).tau_max_s

    taus = np.array([tm(k) for k in kap])
    i = int(np.argmin(taus))
    k_best = float(kap[i])
    if 0 < i < kap.size - 1 and np.isfinite(taus[i]):
        res = minimize_scalar(tm, bounds=(kap[i - 1], kap[i + 1]), method="bounded",
                              options={"xatol": 1e-6 * max(1.0, k1)})
        if res.fun < taus[i]:
            k_best = float(res.x)
    worst = lag_margin(controller, k_best, lag_on_force_compensation=lag_on_force_compensation,
                       certify=certify)
    return worst, kap, taus
