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
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rtverify.controller import ForceController

__all__ = ["FamilyMember", "family", "truth_unstable"]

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
