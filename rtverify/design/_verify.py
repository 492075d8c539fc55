"""Independent re-checks of a designed controller on the *true* design model G = 1/s².

The mixed-sensitivity norm is evaluated from K(jω) and the exact G(jω) = −1/ω² (no
closed-loop realisation, whose slow ≈ ε poles make a state-space evaluation ill
conditioned), on a dense logarithmic grid refined around every local maximum.  Stability
is checked from the eigenvalues of the closed loop in frequency-scaled coordinates.
"""

from __future__ import annotations

import math

import control
import numpy as np
import scipy.linalg as sla
from scipy.optimize import minimize_scalar

from rtverify.design._weights import MixedSensitivityWeights, lft_lower_ss

__all__ = ["freqresp_siso", "weighted_response", "weighted_hinf_norm", "closed_loop_max_real",
           "h2_norm_strictly_proper", "complementary_sensitivity"]


def freqresp_siso(K, omega_rad_s) -> np.ndarray:
    """K(jω) of a SISO state-space system (complex array), via a Hessenberg-free solve."""
    A, B, C, D = (np.atleast_2d(np.asarray(M, float)) for M in (K.A, K.B, K.C, K.D))
    w = np.atleast_1d(np.asarray(omega_rad_s, float))
    n = A.shape[0] if np.size(K.A) else 0
    if n == 0:
        return np.full(w.shape, complex(D[0, 0]))
    T, Z = sla.schur(A.astype(complex), output="complex")
    Bt = Z.conj().T @ B[:, 0]
    Ct = C[0] @ Z
    I = np.eye(n)
    out = np.empty(w.shape, complex)
    for i, wi in enumerate(w):
        out[i] = Ct @ sla.solve_triangular(1j * wi * I - T, Bt) + D[0, 0]
    return out


def weighted_response(weights: MixedSensitivityWeights, K, omega_rad_s, *, shifted: bool = False,
                      strictly_proper_w1: bool = False) -> np.ndarray:
    """|W1 S|, |W2 K S|, |W3 T| at the given frequencies (array of shape (3, n_ω)).

    Parameters
    ----------
    weights : MixedSensitivityWeights
    K : control.StateSpace
        SISO controller (1/s²).
    omega_rad_s : array_like
        Frequencies (rad/s).
    shifted : bool
        Use G = 1/(s − ε)² instead of 1/s².
    strictly_proper_w1 : bool
        Use W1 − W1(∞).

    Returns
    -------
    numpy.ndarray
    """
    w = np.atleast_1d(np.asarray(omega_rad_s, float))
    s = 1j * w
    eps = weights.eps_rad_s if shifted else 0.0
    k = freqresp_siso(K, w)
    g = 1.0 / (s - eps) ** 2
    S = 1.0 / (1.0 + g * k)
    T = 1.0 - S
    w0, w1, m1 = weights.omega0_rad_s, weights.omega1_rad_s, weights.m1
    W1 = weights.rho * (w0 / w1) ** m1 * ((s / (2 * w0) + 1) / (s / w1 + 1)) ** m1
    if strictly_proper_w1:
        W1 = W1 - weights.rho / 2.0**m1
    W3 = (s / w0 + 1) ** weights.m3 / weights.alpha3
    return np.abs(np.vstack([W1 * S, weights.w2 * k * S, W3 * T]))


def weighted_hinf_norm(weights: MixedSensitivityWeights, K, *, shifted: bool = False,
                       n_grid: int = 1500) -> tuple[float, float]:
    """‖[W1 S; W2 K S; W3 T]‖∞ on the design model (value, frequency in rad/s).

    The grid spans 10⁻⁷ ω0 … 10⁷ ω0 (n_grid points per 14 decades), and each of the five
    largest local maxima is refined by a bounded scalar search.  The closed loop must be
    stable (check :func:`closed_loop_max_real`); this is a norm *evaluation*, not a bound.

    Parameters
    ----------
    weights : MixedSensitivityWeights
    K : control.StateSpace
    shifted : bool
    n_grid : int

    Returns
    -------
    (float, float)
    """
    w0 = weights.omega0_rad_s
    lw = np.linspace(math.log(w0) - 7 * math.log(10), math.log(w0) + 7 * math.log(10), n_grid)

    def f(x):
        z = weighted_response(weights, K, np.exp(np.atleast_1d(x)), shifted=shifted)
        return np.sqrt((z * z).sum(0))

    v = f(lw)
    peaks = [i for i in range(1, n_grid - 1) if v[i] >= v[i - 1] and v[i] >= v[i + 1]]
    peaks = sorted(peaks, key=lambda i: -v[i])[:5] or [int(np.argmax(v))]
    best, wbest = float(np.max(v)), float(np.exp(lw[int(np.argmax(v))]))
    for i in peaks:
        lo, hi = lw[max(i - 1, 0)], lw[min(i + 1, n_grid - 1)]
        r = minimize_scalar(lambda x: -f(x)[0], bounds=(lo, hi), method="bounded",
                            options={"xatol": 1e-10})
        if -r.fun > best:
            best, wbest = float(-r.fun), float(np.exp(r.x))
    return best, wbest


def closed_loop_max_real(weights: MixedSensitivityWeights, K, *, shifted: bool = False) -> float:
    """Largest real part (rad/s) of the closed-loop poles of G = 1/s² (or shifted) with K."""
    cl = lft_lower_ss(weights.plant(shifted=shifted), control.ss(K), 1, 1)
    return float(np.max(np.linalg.eigvals(np.asarray(cl.A, float)).real))


def complementary_sensitivity(K, *, eps_rad_s: float = 0.0) -> control.StateSpace:
    """T = G K / (1 + G K) with G = 1/(s − ε)² (a state-space realisation)."""
    A = np.array([[0.0, 1.0], [-eps_rad_s**2, 2 * eps_rad_s]])
    G = control.ss(A, [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
    return control.feedback(control.series(control.ss(K), G), 1)


def h2_norm_strictly_proper(weights: MixedSensitivityWeights, K, *, strictly_proper_w1: bool = True
                            ) -> float:
    """H2 norm of the closed loop w → z minus its feedthrough (Gramian; stable loop required).

    With W1 − W1(∞) and a strictly proper K this is the genuine H2 cost; otherwise it is the
    H2 norm of the strictly proper part, the quantity the paper's γ → ∞ argument refers to.
    """
    cl = weights.closed_loop(K, strictly_proper_w1=strictly_proper_w1)
    A, B, C = (np.asarray(M, float) for M in (cl.A, cl.B, cl.C))
    if np.max(np.linalg.eigvals(A).real) >= 0:
        return math.inf
    Wc = sla.solve_continuous_lyapunov(A, -B @ B.T)
    return float(math.sqrt(max(np.trace(C @ Wc @ C.T), 0.0)))
