"""Exact checks of a claimed lag margin, in rational arithmetic on the rationalised loop data.

p0 Hurwitz (Routh), p(·, τ_lo) Hurwitz and p(·, τ_hi) not (Routh), and no real root of the
τ-resultant Res_u(E, O)(τ) in (0, τ_lo] (Sturm count): together, stable for every
τ ∈ [0, τ_lo] and unstable just above τ_max. The generic exact tools are :mod:`lmi.exact`.
"""

from __future__ import annotations

import math
from fractions import Fraction

from lmi.exact import count_real_roots as _count_in
from lmi.exact import routh_unstable_count
from rtverify.controller import ForceController

__all__: list[str] = []


# ----------------------------------------------------------------------------- exact checks
def _exact_polys(controller: ForceController, kappa: float, lag: bool, gain=1):
    """Exact p0 = s² d_K + g n_K and p1 = (s³ + κ s) d_K (sympy Poly in s).

    ``gain`` g (a rational, default 1) is the stiffness ratio K_e/K_e,nom: the true contact
    stiffness scales the force error the controller sees, while the law divides by the
    nominal, so the loop is that of g·K(s) (see ``_stiffness``).
    """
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
    g = sp.Rational(Fraction(gain).numerator, Fraction(gain).denominator)
    p0 = sp.Poly(sp.expand(s**2 * den + g * num), s)
    p1 = sp.Poly(sp.expand((s**3 + kap * s) * den), s)
    return p0, p1


def _exact_data(controller, kappa, lag, gain=1):
    """Exact p0, p1 (sympy Poly in s), the τ-resultant Res_u(E, O)(t) and helpers."""
    import sympy as sp

    p0, p1 = _exact_polys(controller, kappa, lag, gain)
    deg = max(p0.degree(), p1.degree())
    c0 = [Fraction(0)] * (deg + 1 - len(p0.all_coeffs())) + \
        [Fraction(int(x.p), int(x.q)) for x in p0.all_coeffs()]
    c1 = [Fraction(0)] * (deg + 1 - len(p1.all_coeffs())) + \
        [Fraction(int(x.p), int(x.q)) for x in p1.all_coeffs()]

    def coeffs(tau):
        return [a + tau * b for a, b in zip(c0, c1)]

    u, t = sp.symbols("u t")
    ca = [p0.coeff_monomial(p0.gen**k) + t * p1.coeff_monomial(p1.gen**k) for k in range(deg + 1)]
    E = sp.Poly(sum(ca[k] * (-1) ** (k // 2) * u ** (k // 2) for k in range(0, deg + 1, 2)), u)
    O = sp.Poly(sum(ca[k] * (-1) ** ((k - 1) // 2) * u ** ((k - 1) // 2)
                    for k in range(1, deg + 1, 2)), u)
    res = sp.Poly(sp.resultant(E, O, u), t)
    const = sp.Poly(ca[0], t)
    const_ok = bool(const.eval(0) != 0) and const.degree() <= 0
    return coeffs, res, const_ok


def _exact_check(controller, kappa, lag, tau_max, rel_gap=1e-6, data=None, gain=1) -> dict:
    """Exact checks of a claimed margin τ_max (see the module docstring)."""
    coeffs, res, const_ok = _exact_data(controller, kappa, lag, gain) if data is None else data
    checks = {"nominal_stable": routh_unstable_count(coeffs(Fraction(0))) == 0,
              "constant_term_nonzero": const_ok}
    if math.isinf(tau_max):
        tau_lo = Fraction(1)
        checks["stable_below"] = routh_unstable_count(coeffs(tau_lo)) == 0
        checks["unstable_above"] = True
        if res.is_zero:
            checks["crossings_below"] = None
        else:
            checks["crossings_below"] = _count_in(res, 0, None) - (1 if res.eval(0) == 0 else 0)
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
            cnt = _count_in(res, 0, tau_lo)
            if res.eval(0) == 0:
                cnt -= 1            # τ = 0 itself is not in (0, τ_lo]
            checks["crossings_below"] = cnt
        checks["tau_lo_s"] = float(tau_lo)
        checks["tau_hi_s"] = float(tau_hi)
    checks["resultant_degree"] = int(res.degree()) if not res.is_zero else -1
    return checks


def _checks_ok(checks) -> bool:
    return bool(checks["nominal_stable"] and checks["stable_below"] and checks["unstable_above"]
                and checks["crossings_below"] == 0 and checks["constant_term_nonzero"])
