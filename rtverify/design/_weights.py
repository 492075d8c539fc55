"""The paper's mixed-sensitivity weights (§4, eq. 11) and the generalized plant built from them.

Convention (python-control ``augw``): y = e = w − G u, u = K y, closed loop
[W1 S; W2 K S; W3 T] with S = 1/(1 + G K), T = G K S, G(s) = 1/s² (here e is the normal force
error e_F and u the controller output v, since ë_F = −v for the design model).

    W1⁻¹(s) = (1/ρ) (ω1/ω0)^m1 (s/ω1 + 1)^m1 / (s/(2ω0) + 1)^m1,  ω1 = ω0 / (10^(3+m1))^(1/m1)
    W2      = w2_rel / ω0²       (a small constant; units s², the inverse of K's units)
    W3⁻¹(s) = α3 / (s/ω0 + 1)^m3,  α3 such that |W3⁻¹(jω_b)| = α_b  (the PD loop's bandwidth point)

Under s → ω0 s̃ every weight is a function of s/ω0 only, and G(s) = G̃(s̃)/ω0², so a design at
ω0 = 1 with controller K̃ gives the design at ω0 as K(s) = ω0² K̃(s/ω0) exactly — provided W2
scales as 1/ω0² and the pole shift ε as ω0, which is why both are given *relative* to ω0.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, replace
from functools import lru_cache

import control
import numpy as np

from rtverify._validate import check_finite, check_positive

__all__ = ["MixedSensitivityWeights", "alpha3_for", "DEFAULT_W2_REL", "DEFAULT_EPS_REL"]

#: W2 · ω0² (dimensionless). Small against |K S| in the band; it fixes the H∞ controller's
#: roll-off pole at ≈ ω0 / (α3 · w2_rel) ≈ 5.4·10³ ω0 (docs/design.md).
DEFAULT_W2_REL = 1e-4
#: ε / ω0: right shift of the double integrator, 1/(s − ε)², needed by the Riccati/LMI synthesis
#: (the integrator poles are otherwise invariant zeros of P21 on the imaginary axis). Smaller values
#: make the double-precision Riccati solution lose the slow (≈ ε) closed-loop poles; see docs/design.md.
DEFAULT_EPS_REL = 1e-4


def _check_int_choice(name: str, value, allowed: tuple[int, ...]) -> int:
    if isinstance(value, bool) or not isinstance(value, (numbers.Integral, float, np.floating)):
        raise TypeError(f"`{name}` must be an integer in {set(allowed)}, got {type(value).__name__}")
    if isinstance(value, (float, np.floating)) and not (math.isfinite(value) and value == int(value)):
        raise ValueError(f"`{name}` must be an integer in {set(allowed)}, got {value!r}")
    if int(value) not in allowed:
        raise ValueError(f"`{name}` must be one of {sorted(allowed)}, got {value!r}")
    return int(value)


@lru_cache(maxsize=None)
def _pd_bandwidth_point() -> tuple[float, float]:
    from rtverify.design._bandwidth import pd_bandwidth

    r = pd_bandwidth(1.0)
    return r.omega_b_rad_s, r.alpha_b


def alpha3_for(m3: int) -> float:
    """α3 of W3⁻¹ = α3/(s/ω0 + 1)^m3 such that |W3⁻¹(jω_b)| = α_b (paper §4).

    (ω_b, α_b) is the bandwidth point of the PD loop (10), computed numerically, so
    α3 = α_b (1 + (ω_b/ω0)²)^(m3/2) is independent of ω0 (≈ 1.848 for m3 = 1, ≈ 4.182 for m3 = 2).

    Parameters
    ----------
    m3 : int
        Slope of W3⁻¹, 1 or 2.

    Returns
    -------
    float
        α3 (dimensionless).
    """
    m3 = _check_int_choice("m3", m3, (1, 2))
    wb, ab = _pd_bandwidth_point()
    return ab * (1.0 + wb * wb) ** (m3 / 2.0)


@dataclass(frozen=True)
class MixedSensitivityWeights:
    """Weights of the paper's H∞/H2 mixed-sensitivity problem (11) for one design frequency.

    Parameters
    ----------
    omega0_rad_s : float
        Design frequency ω0 (rad/s), finite and > 0.
    rho : float
        Performance level ρ of W1 (dimensionless, > 0); the H∞ design maximises it.
    m1 : int
        Order/slope of W1, one of 1, 2, 3 (default 2).
    m3 : int
        Order/slope of W3⁻¹, one of 1, 2 (default 1).
    alpha3 : float, optional
        Gain α3 of W3⁻¹ (dimensionless, > 0). Default: ``alpha3_for(m3)``.
    w2_rel : float
        W2 · ω0² (dimensionless, > 0). Default ``DEFAULT_W2_REL``.
    eps_rel : float
        Right shift ε/ω0 ≥ 0 of the plant poles, G = 1/(s − ε)², used in synthesis only
        (dimensionless). Default ``DEFAULT_EPS_REL``.
    """

    omega0_rad_s: float
    rho: float = 1.0
    m1: int = 2
    m3: int = 1
    alpha3: float | None = None
    w2_rel: float = DEFAULT_W2_REL
    eps_rel: float = DEFAULT_EPS_REL

    def __post_init__(self) -> None:
        object.__setattr__(self, "omega0_rad_s", check_positive("omega0_rad_s", self.omega0_rad_s))
        object.__setattr__(self, "rho", check_positive("rho", self.rho))
        object.__setattr__(self, "m1", _check_int_choice("m1", self.m1, (1, 2, 3)))
        object.__setattr__(self, "m3", _check_int_choice("m3", self.m3, (1, 2)))
        a3 = alpha3_for(self.m3) if self.alpha3 is None else check_positive("alpha3", self.alpha3)
        object.__setattr__(self, "alpha3", a3)
        object.__setattr__(self, "w2_rel", check_positive("w2_rel", self.w2_rel))
        eps = check_finite("eps_rel", self.eps_rel)
        if eps < 0:
            raise ValueError(f"`eps_rel` must be >= 0, got {self.eps_rel!r}")
        object.__setattr__(self, "eps_rel", eps)

    # --- derived quantities -------------------------------------------------------------
    @property
    def omega1_rad_s(self) -> float:
        """ω1 = ω0 / (10^(3+m1))^(1/m1) (rad/s), the low corner of W1⁻¹."""
        return self.omega0_rad_s / 10.0 ** ((3 + self.m1) / self.m1)

    @property
    def w2(self) -> float:
        """W2 (s²) = w2_rel / ω0²."""
        return self.w2_rel / self.omega0_rad_s**2

    @property
    def eps_rad_s(self) -> float:
        """ε (rad/s) = eps_rel · ω0."""
        return self.eps_rel * self.omega0_rad_s

    @property
    def order(self) -> int:
        """States of the generalized plant: 2 (G, W3·G shares them) + m1 (W1)."""
        return 2 + self.m1

    def with_(self, **changes) -> "MixedSensitivityWeights":
        """Copy with fields replaced (validated again)."""
        return replace(self, **changes)

    def scaled(self) -> "MixedSensitivityWeights":
        """The same weights at ω0 = 1 rad/s (exact frequency scaling s → s/ω0)."""
        return replace(self, omega0_rad_s=1.0)

    def as_dict(self) -> dict:
        """Plain-number summary (SI units) for result tables and JSON."""
        return {"omega0_rad_s": self.omega0_rad_s, "rho": self.rho, "m1": self.m1, "m3": self.m3,
                "alpha3": self.alpha3, "omega1_rad_s": self.omega1_rad_s, "W2_s2": self.w2,
                "w2_rel": self.w2_rel, "eps_rad_s": self.eps_rad_s, "eps_rel": self.eps_rel}

    # --- transfer functions ------------------------------------------------------------
    def W1inv(self) -> control.TransferFunction:
        """W1⁻¹(s) (dimensionless): the bound on |S|."""
        w0, w1, m1 = self.omega0_rad_s, self.omega1_rad_s, self.m1
        num = np.poly1d([1.0 / w1, 1.0]) ** m1
        den = np.poly1d([1.0 / (2.0 * w0), 1.0]) ** m1
        return control.tf((w1 / w0) ** m1 / self.rho * num.coeffs, den.coeffs)

    def W1(self) -> control.TransferFunction:
        """W1(s) (dimensionless), biproper: W1(∞) = ρ / 2^m1."""
        w0, w1, m1 = self.omega0_rad_s, self.omega1_rad_s, self.m1
        num = np.poly1d([1.0 / (2.0 * w0), 1.0]) ** m1
        den = np.poly1d([1.0 / w1, 1.0]) ** m1
        return control.tf(self.rho * (w0 / w1) ** m1 * num.coeffs, den.coeffs)

    def W3inv(self) -> control.TransferFunction:
        """W3⁻¹(s) (dimensionless): the bound on |T|."""
        den = np.poly1d([1.0 / self.omega0_rad_s, 1.0]) ** self.m3
        return control.tf([self.alpha3], den.coeffs)

    def W3(self) -> control.TransferFunction:
        """W3(s), improper (degree m3 numerator); only W3·G is realised."""
        num = np.poly1d([1.0 / self.omega0_rad_s, 1.0]) ** self.m3
        return control.tf(num.coeffs / self.alpha3, [1.0])

    def G(self, *, shifted: bool = False) -> control.TransferFunction:
        """Design plant 1/s², or 1/(s − ε)² if ``shifted``."""
        eps = self.eps_rad_s if shifted else 0.0
        return control.tf([1.0], [1.0, -2.0 * eps, eps * eps])

    # --- generalized plant -------------------------------------------------------------
    def plant(self, *, shifted: bool = True, strictly_proper_w1: bool = False) -> control.StateSpace:
        """Generalized plant P, inputs [w; u], outputs [z1; z2; z3; y] (augw convention).

        States: x1 = G u (position-like), x2 = ẋ1, then one state per first-order section of
        W1 (a cascade of m1 identical sections g (s/(2ω0) + 1)/(s/ω1 + 1), g = ω0/ω1, which is
        far better conditioned than a companion form). z3 = W3·G u uses the states of G, so
        W3's improperness never appears.

        Parameters
        ----------
        shifted : bool
            Use 1/(s − ε)² (synthesis) instead of 1/s² (analysis). Default True.
        strictly_proper_w1 : bool
            Replace W1 by W1 − W1(∞) so that D11 = 0 (a genuine H2 synthesis needs a
            strictly proper closed loop, else the H2 norm is infinite). Default False.

        Returns
        -------
        control.StateSpace
            2 + m1 states, 2 inputs, 4 outputs; nmeas = ncon = 1.
        """
        return _plant_matrices(self, shifted, strictly_proper_w1)

    def closed_loop(self, K, *, shifted: bool = False, strictly_proper_w1: bool = False
                    ) -> control.StateSpace:
        """Closed loop [W1 S; W2 K S; W3 T] (3 outputs, input w) with u = K y.

        Parameters
        ----------
        K : control.StateSpace
            SISO controller (units 1/s², input e, output u).
        shifted : bool
            Close around the shifted plant (default False: the true 1/s²).
        strictly_proper_w1 : bool
            Use W1 − W1(∞) instead of W1.

        Returns
        -------
        control.StateSpace
        """
        P = self.plant(shifted=shifted, strictly_proper_w1=strictly_proper_w1)
        return lft_lower_ss(P, control.ss(K), 1, 1)


def _plant_matrices(w: MixedSensitivityWeights, shifted: bool, sp_w1: bool) -> control.StateSpace:
    w0, w1, m1, m3 = w.omega0_rad_s, w.omega1_rad_s, w.m1, w.m3
    eps = w.eps_rad_s if shifted else 0.0
    n = 2 + m1
    A = np.zeros((n, n))
    B = np.zeros((n, 2))
    # G = 1/(s - eps)^2: x1' = x2, x2' = -eps^2 x1 + 2 eps x2 + u
    A[0, 1] = 1.0
    A[1, 0], A[1, 1] = -eps * eps, 2.0 * eps
    B[1, 1] = 1.0
    # signal e = w - x1 as (state row, w coefficient)
    row = np.zeros(n)
    row[0] = -1.0
    dw = 1.0
    a, b, g = 2.0 * w0, w1, w0 / w1
    for k in range(m1):
        i = 2 + k
        A[i, :] += b * row
        A[i, i] += -b
        B[i, 0] += b * dw
        new = g * (b / a) * row
        new[i] += g * (1.0 - b / a)
        row, dw = new, g * (b / a) * dw
    C = np.zeros((4, n))
    D = np.zeros((4, 2))
    C[0], D[0, 0] = w.rho * row, w.rho * dw
    if sp_w1:          # W1 e − W1(∞) e,  e = w − x1
        C[0, 0] += w.rho * dw
        D[0, 0] = 0.0
    D[1, 1] = w.w2
    # z3 = W3 G u: (s/w0 + 1)^m3 / alpha3 applied to x1, with s x1 = x2, s^2 x1 = x2'
    if m3 == 1:
        C[2, 0], C[2, 1] = 1.0, 1.0 / w0
    else:
        C[2, 0], C[2, 1] = 1.0, 2.0 / w0
        C[2] += np.array([-eps * eps, 2.0 * eps] + [0.0] * m1) / w0**2
        D[2, 1] = 1.0 / w0**2
    C[2] /= w.alpha3
    D[2] /= w.alpha3
    C[3, 0], D[3, 0] = -1.0, 1.0
    return control.ss(A, B, C, D)


def lft_lower_ss(P: control.StateSpace, K: control.StateSpace, nmeas: int, ncon: int
                 ) -> control.StateSpace:
    """Lower LFT F_l(P, K) for D22 = 0 (u = K y), state order [x_P; x_K]."""
    A, B, C, D = (np.asarray(M, float) for M in (P.A, P.B, P.C, P.D))
    nw = B.shape[1] - ncon
    nz = C.shape[0] - nmeas
    B1, B2 = B[:, :nw], B[:, nw:]
    C1, C2 = C[:nz], C[nz:]
    D11, D12, D21, D22 = D[:nz, :nw], D[:nz, nw:], D[nz:, :nw], D[nz:, nw:]
    if np.any(D22 != 0):
        raise ValueError("lft_lower_ss requires D22 = 0")
    Ak, Bk, Ck, Dk = (np.atleast_2d(np.asarray(M, float)) for M in (K.A, K.B, K.C, K.D))
    nk = Ak.shape[0] if np.size(K.A) else 0
    if nk == 0:
        Ak, Bk, Ck = np.zeros((0, 0)), np.zeros((0, nmeas)), np.zeros((ncon, 0))
    Acl = np.block([[A + B2 @ Dk @ C2, B2 @ Ck], [Bk @ C2, Ak]])
    Bcl = np.vstack([B1 + B2 @ Dk @ D21, Bk @ D21])
    Ccl = np.hstack([C1 + D12 @ Dk @ C2, D12 @ Ck])
    Dcl = D11 + D12 @ Dk @ D21
    return control.ss(Acl, Bcl, Ccl, Dcl)
