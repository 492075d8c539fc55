"""A seeded family of multi-time-scale force controllers with known truth (for validation).

Every member is the paper's PD, C(s) = k_p + k_d δ s/(s + δ) with k_p = ω0², k_d = 2ω0, times
slow pole/zero pairs Π (s + z_i)/(s + p_i) with p_i, z_i ∈ [10⁻⁶, 10⁻²] rad/s, and with δ
between 10⁴ and 10⁷ rad/s — loops whose modes span 10⁻⁶ … 10⁷ rad/s, like the refutation's
H∞/H2 designs. Kinds:

``stable``
    ω0 well inside the PD limit, slow pairs with z_i/p_i ∈ [0.5, 2] (left half plane).
``trap_slow_rhp_zero``
    One slow zero in the right half plane, (s − z)/(s + p): the closed loop has a real
    right-half-plane root near +z (10⁻⁶ … 10⁻²) and is unstable for every τ_m.
``trap_tau_end``
    ω0 chosen so that the frozen lag margin at the heaviest configuration lies inside the
    τ_m interval: stable at τ_lo, unstable at τ_hi.

The truth is computed independently of the certificates: roots of the characteristic
polynomial p(s; τ, κ) (``_edge.loop_parameter_polynomials``, exact coefficients) by mpmath
at 50 digits on a grid of (τ_m, κ') points.

A second, broader family (:func:`random_controllers`) audits the lag margins: controllers
of order 1–6 — the paper's tame PD times lead/lag sections and second-order low-pass
filters — in a random similarity basis, with the true margin computed by
:func:`true_lag_margin` from 50-digit roots (coefficients by the Faddeev–LeVerrier
recursion in mpmath, independent of the sympy route of the certificates).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rtverify.controller import ForceController

__all__ = ["FamilyMember", "family", "truth_unstable", "RandomController",
           "random_controllers", "random_controller", "true_lag_margin", "true_nominal_stable", "loop_coefficients_mp",
           "audit_interval", "audit_margin"]

KINDS = ("stable", "trap_slow_rhp_zero", "trap_tau_end")


@dataclass(frozen=True)
class FamilyMember:
    """One member: the controller, its kind and the construction parameters."""

    controller: ForceController
    kind: str
    omega0_rad_s: float
    delta_rad_s: float
    slow_zeros_rad_s: tuple
    slow_poles_rad_s: tuple


def _realise(omega0, delta, zeros, poles, name):
    """A real state-space realisation of C_pd(s)·Π (s − zeros_i)/(s − poles_i) (roots given)."""
    import control as ct

    kp, kd = omega0**2, 2.0 * omega0
    num = np.polyadd(np.polymul([kp], [1.0, delta]), [kd * delta, 0.0])
    den = np.array([1.0, delta])
    for z, p in zip(zeros, poles):
        num = np.polymul(num, [1.0, -z])
        den = np.polymul(den, [1.0, -p])
    ss = ct.ss(ct.tf(num, den))
    return ForceController(ss.A, ss.B.ravel(), ss.C.ravel(), float(ss.D[0, 0]), 0.0, name)


def family(n: int, seed: int = 0, kinds=KINDS) -> list[FamilyMember]:
    """``n`` members, kinds in turn, reproducible from ``seed``.

    Parameters
    ----------
    n : int
        Number of members, ≥ 1.
    seed : int
    kinds : sequence of str
        Subset of ``stable``, ``trap_slow_rhp_zero``, ``trap_tau_end``.
    """
    if not (isinstance(n, int) and n >= 1):
        raise ValueError(f"`n` must be an int >= 1, got {n!r}")
    bad = [k for k in kinds if k not in KINDS]
    if bad or not kinds:
        raise ValueError(f"`kinds` must be a non-empty subset of {KINDS}, got {kinds!r}")
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        kind = kinds[i % len(kinds)]
        delta = float(10 ** rng.uniform(4.5, 7.0))
        m = int(rng.integers(1, 3))
        poles = [-float(10 ** rng.uniform(-6, -2)) for _ in range(m)]
        zeros = [p * float(10 ** rng.uniform(-0.3, 0.3)) for p in poles]
        if kind == "stable":
            omega0 = float(rng.uniform(250.0, 420.0))
        elif kind == "trap_slow_rhp_zero":
            omega0 = float(rng.uniform(250.0, 420.0))
            zeros[0] = -zeros[0]                      # (s − z): a slow zero in the RHP
        else:
            omega0 = float(rng.uniform(487.0, 520.0))  # margin at κ_min inside [1/800, 1/200]
        name = f"family[{seed}:{i}:{kind}]"
        out.append(FamilyMember(_realise(omega0, delta, zeros, poles, name), kind, omega0, delta,
                                tuple(zeros), tuple(poles)))
    return out


def truth_unstable(controller: ForceController, tau_interval_s, kappa_interval_1_s2, *,
                   n_tau: int = 5, n_kappa: int = 5, dps: int = 50) -> bool:
    """True if some grid point (τ_m, κ') has a root with Re > 0 (mpmath, ``dps`` digits).

    Independent of the certificates (no resultant, no Routh array, no LMI).
    """
    import mpmath as mp

    from rtverify.certify._edge import loop_parameter_polynomials

    c0, c1, c2 = loop_parameter_polynomials(controller)
    with mp.workdps(dps):
        q = [[mp.mpf(x.numerator) / x.denominator for x in c] for c in (c0, c1, c2)]
        for t in np.linspace(*tau_interval_s, n_tau):
            for k in np.linspace(*kappa_interval_1_s2, n_kappa):
                T, K = mp.mpf(float(t)), mp.mpf(float(k))
                coeffs = [a + T * b + T * K * c for a, b, c in zip(*q)]
                lead = coeffs[0]
                roots = mp.polyroots([x / lead for x in coeffs], maxsteps=400, extraprec=4 * dps)
                if max(mp.re(r) for r in roots) > 0:
                    return True
    return False


@dataclass(frozen=True)
class RandomController:
    """One member of :func:`random_controllers` and how it was built."""

    controller: ForceController
    index: int
    omega0_rad_s: float
    delta_rad_s: float
    sections: tuple            # ("leadlag", z, p) or ("lowpass", ω_f, ζ), in rad/s
    condition_number: float    # of the similarity transform T (A -> T A T⁻¹)


def random_controllers(n: int, seed: int = 0) -> list[RandomController]:
    """``n`` seeded random force controllers of order 1–6 for the lag-margin audit.

    Each is the paper's tame PD k_p + k_d δ s/(s + δ) (k_p = ω0², k_d = 2ω0, ω0 log-uniform
    in [50, 1000] rad/s, δ in [10³, 10⁷] rad/s) times unit-DC-gain sections: lead/lag
    (p/z)(s + z)/(s + p) with z, p in [0.03, 20]·ω0, or a low-pass ω_f²/(s² + 2ζω_f s + ω_f²)
    with ω_f in [1, 50]·ω0, ζ in [0.2, 1]. The order (1–6) is drawn uniformly. The
    realisation is put in a random basis T = Q·diag(10^[−2, 2]) (Q orthogonal).

    Parameters
    ----------
    n : int
        Number of controllers, ≥ 1.
    seed : int
        Seed of ``numpy.random.default_rng``; member ``i`` depends only on (seed, i).
    """
    if not (isinstance(n, int) and n >= 1):
        raise ValueError(f"`n` must be an int >= 1, got {n!r}")
    return [random_controller(seed, i) for i in range(n)]


def random_controller(seed: int, index: int) -> RandomController:
    """Member ``index`` of :func:`random_controllers` with this ``seed`` (built alone)."""
    import control as ct

    i = int(index)
    if i < 0:
        raise ValueError(f"`index` must be >= 0, got {index!r}")
    rng = np.random.default_rng([seed, i])
    order = int(rng.integers(1, 7))
    w0 = float(10 ** rng.uniform(np.log10(50.0), 3.0))
    delta = float(10 ** rng.uniform(3.0, 7.0))
    kp, kd = w0 * w0, 2.0 * w0
    num = np.polyadd(np.polymul([kp], [1.0, delta]), [kd * delta, 0.0])
    den = np.array([1.0, delta])
    sections = []
    left = order - 1
    while left > 0:
        if left >= 2 and rng.uniform() < 0.3:
            wf, zeta = w0 * float(10 ** rng.uniform(0.0, np.log10(50.0))), float(rng.uniform(0.2, 1.0))
            num = np.polymul(num, [wf * wf])
            den = np.polymul(den, [1.0, 2 * zeta * wf, wf * wf])
            sections.append(("lowpass", wf, zeta))
            left -= 2
        else:
            z, p = (w0 * float(10 ** rng.uniform(np.log10(0.03), np.log10(20.0)))
                    for _ in range(2))
            num = np.polymul(num, [p / z, p])
            den = np.polymul(den, [1.0, p])
            sections.append(("leadlag", z, p))
            left -= 1
    ss = ct.ss(ct.tf(num, den))
    A, B, C, D = np.asarray(ss.A), np.asarray(ss.B).ravel(), np.asarray(ss.C).ravel(), \
        float(np.asarray(ss.D).reshape(-1)[0])
    Q, _ = np.linalg.qr(rng.normal(size=(order, order)))
    T = Q @ np.diag(10 ** rng.uniform(-2.0, 2.0, order))
    Ti = np.linalg.inv(T)
    K = ForceController(T @ A @ Ti, T @ B, C @ Ti, D, 0.0, f"random[{seed}:{i}]")
    return RandomController(K, i, w0, delta, tuple(sections), float(np.linalg.cond(T)))


def loop_coefficients_mp(controller: ForceController, kappa_1_s2: float, *, dps: int = 50):
    """p0, p1 of p(s, τ) = p0 + τ p1 as mpmath coefficient lists (highest power first).

    p0 = s² d_K + n_K, p1 = (s³ + κ' s) d_K, with d_K = det(sI − A) and
    n_K = C adj(sI − A) B + (D + D_dot s) d_K from the Faddeev–LeVerrier recursion in mpmath
    at ``dps`` digits on the exact float entries (no sympy, no resultant). Call inside
    ``mpmath.workdps(dps)``.
    """
    import mpmath as mp

    c = controller
    n = c.order
    A = mp.matrix([[mp.mpf(float(x)) for x in row] for row in c.A]) if n else None
    den = [mp.mpf(1)]                              # descending powers of s
    adj = []                                       # M_1 .. M_n: adj(sI − A) = Σ M_k s^(n−k)
    if n:
        Mk = mp.zeros(n, n)
        ck = mp.mpf(1)
        for k in range(1, n + 1):
            Mk = A * Mk + ck * mp.eye(n)
            adj.append(Mk)
            AM = A * Mk
            ck = -sum(AM[j, j] for j in range(n)) / k
            den.append(ck)
    Bv = [mp.mpf(float(x)) for x in c.B]
    Cv = [mp.mpf(float(x)) for x in c.C]
    num = [mp.mpf(0)] + [sum(Cv[r] * M[r, q] * Bv[q] for r in range(n) for q in range(n))
                         for M in adj]            # degree n − 1 in s, padded to n + 1 entries
    D, Dd = mp.mpf(float(c.D)), mp.mpf(float(c.D_dot))
    num = [a + D * b for a, b in zip(num, den)]
    num = [mp.mpf(0)] + num                        # degree n + 1 slot for D_dot s d_K
    num = [a + Dd * b for a, b in zip(num, den + [mp.mpf(0)])]
    p0 = den + [mp.mpf(0), mp.mpf(0)]              # s² d_K, degree n + 2
    p0 = [a + b for a, b in zip(p0, [mp.mpf(0)] + num)]
    kap = mp.mpf(float(kappa_1_s2))
    p1 = [mp.mpf(0)] * (n + 4)                     # (s³ + κ s) d_K, degree n + 3
    for j, d in enumerate(den):
        p1[j] += d
        p1[j + 2] += kap * d
    p0 = [mp.mpf(0)] + p0
    return p0, p1


def true_nominal_stable(controller: ForceController, *, dps: int = 50) -> bool:
    """Whether the design loop p0 (τ_m = 0) is Hurwitz, from 50-digit mpmath roots."""
    import mpmath as mp

    with mp.workdps(dps):
        p0, _ = loop_coefficients_mp(controller, 0.0, dps=dps)
        while p0 and p0[0] == 0:
            p0 = p0[1:]
        roots = mp.polyroots(p0, maxsteps=500, extraprec=6 * dps)
        return bool(all(mp.re(r) < 0 for r in roots))


def true_lag_margin(controller: ForceController, kappa_1_s2: float, *, dps: int = 50) -> float:
    """True lag margin τ_max (s) at one κ' from 50-digit roots, independent of ``lag_margin``.

    τ_max is the smallest τ > 0 with p0(jω) + τ p1(jω) = 0 for some ω > 0 (``inf`` if none):
    the positive real roots u = ω² of Q(u) = O0 E1 − E0 O1 (p(jω) = E(ω²) + jω O(ω²)), with
    τ = −(E0 E1 + u O0 O1)/(E1² + u O1²), kept when the residual |p(jω, τ)| vanishes to
    30 digits of |p0(jω)| (near-real roots are Newton-polished on the real axis first). Assumes the design loop is Hurwitz (:func:`true_nominal_stable`).
    """
    import mpmath as mp

    with mp.workdps(dps):
        p0, p1 = loop_coefficients_mp(controller, kappa_1_s2, dps=dps)
        a0, a1 = p0[::-1], p1[::-1]                # ascending powers of s

        def even_odd(c):
            E = [c[k] * (-1) ** (k // 2) for k in range(0, len(c), 2)]
            O = [c[k] * (-1) ** ((k - 1) // 2) for k in range(1, len(c), 2)]
            return E, O

        E0, O0 = even_odd(a0)
        E1, O1 = even_odd(a1)

        def mul(p, q):
            r = [mp.mpf(0)] * (len(p) + len(q) - 1)
            for i, x in enumerate(p):
                for j, y in enumerate(q):
                    r[i + j] += x * y
            return r

        def sub(p, q):
            m = max(len(p), len(q))
            p, q = p + [mp.mpf(0)] * (m - len(p)), q + [mp.mpf(0)] * (m - len(q))
            return [x - y for x, y in zip(p, q)]

        Qa = sub(mul(O0, E1), mul(E0, O1))         # ascending in u
        while Qa and Qa[-1] == 0:
            Qa.pop()
        if len(Qa) < 2:
            return math.inf
        def ev(p, x):
            return sum(c * x**k for k, c in enumerate(p))

        roots = mp.polyroots(Qa[::-1], maxsteps=800, extraprec=8 * dps)

        dQa = [k * c for k, c in enumerate(Qa)][1:]
        best = mp.inf
        for r in roots:
            if abs(mp.im(r)) > mp.mpf(10) ** -8 * abs(r) or mp.re(r) <= 0:
                continue
            uu = mp.re(r)
            for _ in range(60):                    # Newton polish on the real axis
                d = ev(dQa, uu)
                if d == 0:
                    break
                step = ev(Qa, uu) / d
                uu -= step
                if abs(step) <= mp.mpf(10) ** (-dps + 3) * abs(uu):
                    break
            if uu <= 0:
                continue
            e0, o0, e1, o1 = ev(E0, uu), ev(O0, uu), ev(E1, uu), ev(O1, uu)
            dd = e1 * e1 + uu * o1 * o1
            if dd == 0:
                continue
            tau = -(e0 * e1 + uu * o0 * o1) / dd
            if tau <= 0:
                continue
            s = mp.mpc(0, mp.sqrt(uu))
            resid = abs(ev(a0, s) + tau * ev(a1, s))
            # relative to |p0| alone: rejects the spurious roots u = κ' where p1(jω) = 0
            ref = sum(abs(c) * abs(s) ** k for k, c in enumerate(a0))
            if resid <= mp.mpf(10) ** (-30) * ref and tau < best:
                best = tau
        return float(best)


def audit_interval(member: RandomController, seed: int = 0) -> tuple[float, float]:
    """The κ' interval (1/s²) audited for ``member``: the paper's whole range, a random
    sub-interval of it, or a single configuration (one third each, seeded by (seed, index))."""
    from rtverify.certify._linear import kappa_range

    k0, k1 = kappa_range()
    rng = np.random.default_rng([seed, member.index, 1])
    kind = int(rng.integers(0, 3))
    if kind == 0:
        return (k0, k1)
    a, b = sorted(rng.uniform(k0, k1, 2))
    return (float(a), float(b)) if kind == 1 else (float(a), float(a))


def audit_margin(member: RandomController, seed: int = 0, *, n_kappa: int = 7,
                 dps: int = 50) -> dict:
    """Check the certified margin over κ' and the float margin against 50-digit truth.

    ``margin_over_kappa(certify=True)`` on :func:`audit_interval`; the truth is
    :func:`true_lag_margin` at ``n_kappa`` evenly spaced κ' of the interval and at the
    reported worst κ'. A *false certificate* is a ``certified`` claim contradicted by the
    truth: stability claimed up to τ_lo where some sampled κ' has a smaller true margin, an
    infinite margin where one is finite, instability just above τ_max (τ_hi) where the true
    margin at the worst κ' is larger, or ``unstable_nominal`` for a Hurwitz design loop. A
    refusal is ``not_certified``. The float margin (``lag_margin(certify=False)``) is
    compared at the same κ' (``float_over`` counts results above the truth by more than
    10⁻⁶ relative, ``float_inf_missed`` infinite results where the truth is finite).

    Returns
    -------
    dict
        ``index``, ``order``, ``omega0_rad_s``, ``kappa_interval_1_s2``, ``status``,
        ``tau_max_s``, ``true_tau_max_s`` (smallest sampled truth), ``nominal_stable``,
        ``false_certificate`` (bool), ``why`` (reason when false), ``float_over``,
        ``float_inf_missed``, ``float_over_rel`` (largest relative overestimate),
        ``float_samples``, ``wall_s``.
    """
    import time
    import warnings

    from rtverify.certify._margin import lag_margin, margin_over_kappa

    K = member.controller
    ka, kb = audit_interval(member, seed)
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        worst, _, _ = margin_over_kappa(K, (ka, kb), certify=True)
    wall = time.perf_counter() - t0
    nominal = true_nominal_stable(K, dps=dps)
    ks = sorted(set(float(k) for k in np.linspace(ka, kb, n_kappa if kb > ka else 1)))
    truth = {k: (true_lag_margin(K, k, dps=dps) if nominal else 0.0) for k in ks}
    kw = float(worst.kappa_1_s2)
    if kw not in truth:
        truth[kw] = true_lag_margin(K, kw, dps=dps) if nominal else 0.0
    why = ""
    if worst.status == "unstable_nominal" and nominal:
        why = "unstable_nominal for a Hurwitz design loop"
    elif worst.status == "certified":
        tmin = min(truth.values())
        if not nominal:
            why = "certified a margin of a non-Hurwitz design loop"
        elif math.isinf(worst.tau_max_s):
            if math.isfinite(tmin):
                why = f"certified inf, true margin {tmin:.6g} s"
        else:
            tau_lo, tau_hi = worst.checks["tau_lo_s"], worst.checks["tau_hi_s"]
            if tmin < tau_lo * (1 - 1e-12):
                why = f"certified stable up to {tau_lo:.8g} s, true margin {tmin:.8g} s"
            elif truth[kw] > tau_hi * (1 + 1e-12):
                why = (f"certified unstable above {tau_hi:.8g} s at kappa {kw:.6g}, true margin "
                       f"{truth[kw]:.8g} s")
    over = inf_missed = 0
    worst_rel = 0.0
    if nominal:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            for k in ks:
                f = lag_margin(K, k, certify=False).tau_max_s
                t = truth[k]
                if math.isinf(f) and math.isfinite(t):
                    inf_missed += 1
                elif f > t * (1 + 1e-6):
                    over += 1
                    worst_rel = max(worst_rel, f / t - 1)
    return {"index": member.index, "order": K.order, "omega0_rad_s": member.omega0_rad_s,
            "kappa_interval_1_s2": [ka, kb], "status": worst.status,
            "tau_max_s": worst.tau_max_s, "true_tau_max_s": min(truth.values()),
            "nominal_stable": nominal, "false_certificate": bool(why), "why": why,
            "float_over": over, "float_inf_missed": inf_missed, "float_over_rel": worst_rel,
            "float_samples": len(ks) if nominal else 0, "wall_s": wall}
