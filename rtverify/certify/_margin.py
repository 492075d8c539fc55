"""Analytic lag margins from exact imaginary-axis crossings (beyond the paper).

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
import scipy.linalg as sla

from lmi.exact import count_real_roots as _count_in
from lmi.exact import first_positive_root as _exact_first_root
from lmi.exact import routh_unstable_count
from rtverify.controller import ForceController, as_force_controller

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
    controller = as_force_controller(controller)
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
    controller = as_force_controller(controller)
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


# ----------------------------------------------------------------------------- state space
def _loop_affine(controller: ForceController, kappa: float, lag: bool):
    """A0, A1 of A(θ) = A0 + θ A1 (normal axis, K_e = 1 so no 10⁶ factors appear)."""
    from rtverify.certify._linear import normal_axis_affine

    return normal_axis_affine(controller, kappa, stiffness_N_per_m=1.0,
                              lag_on_force_compensation=lag)


def _nominal_matrix(controller: ForceController) -> np.ndarray:
    """State matrix of the design loop (τ_m = 0), states ``[x_n, ẋ_n, z]``; char. poly = p0."""
    c = controller
    n = c.order
    A = np.zeros((2 + n, 2 + n))
    A[0, 1] = 1.0
    A[1, 0] = -c.D
    A[1, 1] = -c.D_dot
    if n:
        A[1, 2:] = -c.C
        A[2:, 2:] = c.A
        A[2:, 0] = c.B
    return A


def _balanced_eigvals(A: np.ndarray) -> np.ndarray:
    """Eigenvalues after a diagonal (power-of-2, exact) balancing."""
    if A.size == 0:
        return np.zeros(0, complex)
    Ab = sla.matrix_balance(A, permute=False)[0]
    return np.linalg.eigvals(Ab)


def _max_re(A0, A1, tau):
    return float(np.max(_balanced_eigvals(A0 + A1 / tau).real))


def _polish_crossing(A0, A1, tau0, iters=8):
    """Newton on Re λ(θ) for the eigenvalue nearest the positive imaginary axis.

    Returns (τ, ω) when it converges to |Re λ| ≤ 1e-10 |λ| with θ > 0, else None.
    """
    th = 1.0 / tau0
    for _ in range(iters):
        A = A0 + th * A1
        Ab, (sc, _) = sla.matrix_balance(A, permute=False, separate=True)
        w, vl, vr = sla.eig(Ab, left=True, right=True)
        mask = w.imag > 1e-12 * np.max(np.abs(w))
        if not np.any(mask):
            return None
        idx = np.flatnonzero(mask)
        k = idx[np.argmin(np.abs(w[idx].real) / np.abs(w[idx]))]
        lam = w[k]
        x, y = vr[:, k], vl[:, k]
        A1b = (A1 / sc[None, :]) * sc[:, None]          # D⁻¹ A1 D, as Ab = D⁻¹ A D
        dl = (y.conj() @ A1b @ x) / (y.conj() @ x)
        if abs(lam.real) <= 1e-13 * abs(lam):
            break
        if dl.real == 0:
            return None
        step = lam.real / dl.real
        th_new = th - step
        if not (th_new > 0 and math.isfinite(th_new)) or not 0.1 * th <= th_new <= 10 * th:
            return None
        th = th_new
        if abs(step) <= 1e-15 * th:
            break
    A = A0 + th * A1
    w = _balanced_eigvals(A)
    up = w[w.imag > 0]
    if up.size == 0:
        return None
    k = int(np.argmin(np.abs(up.real) / np.abs(up)))
    if abs(up[k].real) > 1e-9 * abs(up[k]):
        return None
    return 1.0 / th, float(up[k].imag)


def _loop_tau_of_s(controller: ForceController, kappa: float, lag: bool):
    """τ(s) = −(s² + K(s)) / (s³ + κ' s): p(s, τ) = 0 ⇔ τ = τ(s) (K from the state space)."""
    c = controller
    n = c.order
    if n:
        Ab, (sc, _) = sla.matrix_balance(c.A, permute=False, separate=True)
        Bb, Cb = c.B / sc, c.C * sc
    kap = float(kappa) if lag else 0.0

    def tau_of(s):
        K = c.D + c.D_dot * s
        if n:
            K = K + Cb @ np.linalg.solve(s * np.eye(n) - Ab, Bb)
        return -(s * s + K) / (s**3 + kap * s)
    return tau_of


def _refine_crossing(controller, kappa, lag, tau0, w0):
    """Polish a crossing (τ, ω) on Im τ(jω) = 0, a scalar root in ω (well conditioned)."""
    from scipy.optimize import brentq

    tau_of = _loop_tau_of_s(controller, kappa, lag)

    def h(w):
        t = tau_of(1j * w)
        return t.imag / abs(t)
    try:
        h0 = h(w0)
        if h0 == 0:
            return tau0, w0
        for d in (1e-9, 1e-7, 1e-5, 1e-3):
            lo, hi = w0 * (1 - d), w0 * (1 + d)
            hl, hh = h(lo), h(hi)
            if (hl < 0) != (hh < 0):
                w = brentq(h, lo, hi, xtol=1e-16 * w0, rtol=4 * np.finfo(float).eps)
                t = tau_of(1j * w).real
                if t > 0 and abs(t - tau0) <= 1e-3 * tau0:
                    return float(t), float(w)
                break
    except (np.linalg.LinAlgError, ZeroDivisionError, ValueError, FloatingPointError):
        pass
    return tau0, w0


def _crossings_ss(A0: np.ndarray, A1: np.ndarray, tau_max_search: float = 10.0,
                  _scan: bool = False):
    """Imaginary-axis crossings (τ > 0, ω > 0) of A(τ) = A0 + A1/τ from the state space.

    A root pair λ_i + λ_j = 0 of A(τ) makes the Kronecker sum τ(A0⊕A0) + (A1⊕A1) singular,
    a generalised eigenvalue problem in τ (after diagonal balancing); its real positive
    eigenvalues are the candidates (they include real pairs ±σ, which are discarded). Only if
    none survives, a scan of max Re λ on a logarithmic τ grid adds a bracket for every sign
    change (safety net for a singular pencil). Each candidate is polished by Newton's method on Re λ(θ)
    and kept only if an eigenvalue of A(τ) then lies on the imaginary axis to 1e-9.
    """
    N = A0.shape[0]
    th_ref = 400.0
    _, (sc, _) = sla.matrix_balance(np.abs(A0) + th_ref * np.abs(A1), permute=False,
                                    separate=True)
    B0 = (A0 / sc[None, :]) * sc[:, None]
    B1 = (A1 / sc[None, :]) * sc[:, None]
    I = np.eye(N)
    K0 = np.kron(B0, I) + np.kron(I, B0)
    K1 = np.kron(B1, I) + np.kron(I, B1)
    cands = []
    scanned = _scan
    if _scan:
        grid = np.logspace(-6, math.log10(tau_max_search), 80)
        f = np.array([_max_re(A0, A1, t) for t in grid])
        for i in range(grid.size - 1):
            if (f[i] < 0) != (f[i + 1] < 0):
                from scipy.optimize import brentq
                try:
                    cands.append(float(brentq(lambda t: _max_re(A0, A1, t), grid[i], grid[i + 1],
                                              xtol=1e-14, rtol=1e-12)))
                except ValueError:
                    cands.append(float(math.sqrt(grid[i] * grid[i + 1])))
    try:
        ab = sla.eig(K1, -K0, right=False, homogeneous_eigvals=True)
        al, be = ab[0], ab[1]
        ok = np.abs(be) > 1e-14 * np.abs(al)
        tau = al[ok] / be[ok]
        for t in tau:
            if t.real > 0 and abs(t.imag) <= 1e-6 * abs(t) and t.real < tau_max_search:
                cands.append(float(t.real))
    except (np.linalg.LinAlgError, ValueError):
        pass
    out = []
    for t in sorted(set(cands)):
        try:
            r = _polish_crossing(A0, A1, t)
        except (np.linalg.LinAlgError, ValueError):
            r = None
        if r is not None and not any(abs(r[0] - o[0]) <= 1e-9 * o[0] and
                                     abs(r[1] - o[1]) <= 1e-7 * max(o[1], 1.0) for o in out):
            out.append(r)
    if not out and not scanned:
        return _crossings_ss(A0, A1, tau_max_search, _scan=True)
    return sorted(out)


# ----------------------------------------------------------------------------- exact checks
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


def _exact_data(controller, kappa, lag):
    """Exact p0, p1 (sympy Poly in s), the τ-resultant Res_u(E, O)(t) and helpers."""
    import sympy as sp

    p0, p1 = _exact_polys(controller, kappa, lag)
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


def _exact_check(controller, kappa, lag, tau_max, rel_gap=1e-6, data=None) -> dict:
    """Exact checks of a claimed margin τ_max (see the module docstring)."""
    coeffs, res, const_ok = _exact_data(controller, kappa, lag) if data is None else data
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


# ----------------------------------------------------------------------------- public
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
    controller = as_force_controller(controller)
    if not (kappa_1_s2 >= 0 and math.isfinite(kappa_1_s2)):
        raise ValueError(f"`kappa_1_s2` must be finite and >= 0, got {kappa_1_s2!r}")
    if not 0 < rel_gap < 0.1:
        raise ValueError(f"`rel_gap` must be in (0, 0.1), got {rel_gap!r}")
    t0 = time.perf_counter()
    lag = lag_on_force_compensation
    nominal_ok = bool(np.all(_balanced_eigvals(_nominal_matrix(controller)).real < 0))
    data = None
    if certify:                       # the exact Routh test decides, not the float eigenvalues
        data = _exact_data(controller, kappa_1_s2, lag)
        nominal_ok = routh_unstable_count(data[0](Fraction(0))) == 0
    if not nominal_ok:
        return LagMargin(0.0, math.nan, "unstable_nominal",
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
    status = "not_certified"
    checks: dict = {}
    if certify:
        method = "crossing+exact"
        checks = _exact_check(controller, kappa_1_s2, lag, tau_max, rel_gap, data=data)
        if not _checks_ok(checks):
            # the float crossing may be off: take the first positive root of the exact
            # τ-resultant instead (isolated in rational arithmetic) and check again
            t_ex = _exact_first_root(data[1])
            if t_ex is not None and t_ex != tau_max:
                ch2 = _exact_check(controller, kappa_1_s2, lag, t_ex, rel_gap, data=data)
                if _checks_ok(ch2):
                    ch2["float_tau_max_s"] = tau_max
                    checks, tau_max = ch2, t_ex
                    r = _polish_crossing(A0, A1, t_ex) if math.isfinite(t_ex) else None
                    w_c = r[1] if r is not None else math.nan
                    method = "resultant+exact"
        status = "certified" if _checks_ok(checks) else "not_certified"
    return LagMargin(float(tau_max), float(w_c), status, method, float(kappa_1_s2), checks,
                     time.perf_counter() - t0)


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
    controller = as_force_controller(controller)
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
    if certify and worst.status == "certified" and math.isfinite(worst.tau_max_s) and k1 > k0:
        worst = _certify_over_interval(controller, worst, (k0, k1), lag_on_force_compensation,
                                       tm)
    return worst, kap, taus


def _certify_over_interval(controller, worst, kappa_interval, lag, tm):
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
                                          lag_on_force_compensation=lag)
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
        new = lag_margin(controller, k_best, lag_on_force_compensation=lag, certify=True)
        if new.status != "certified" or not new.tau_max_s < worst.tau_max_s:
            break
        worst = new
    return replace(worst, status="not_certified",
                   checks=dict(checks, reason="the margin at the float-worst configuration "
                               "does not hold on the whole kappa interval (triangle edge "
                               "check failed after refinement)"))
