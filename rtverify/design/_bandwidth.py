"""Bandwidth of a closed loop by the paper's second definition (§4).

ω_b is the frequency above the resonance peak at which |T(jω_b)| = max_ω |T(jω)| / √2;
α_b = |T(jω_b)| is the magnitude there.  For the critically damped PD loop
T = (2ω0 s + ω0²)/(s + ω0)² the closed forms are ω_b = √(2 + (3/2)√2)·ω0 ≈ 2.0301 ω0 and
α_b = √(2/3); both are *computed* here numerically, the closed forms are only test oracles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq, minimize_scalar

__all__ = ["BandwidthResult", "bandwidth", "pd_closed_loop", "pd_bandwidth"]


@dataclass(frozen=True)
class BandwidthResult:
    """Bandwidth of a SISO closed loop T.

    Attributes
    ----------
    omega_b_rad_s : float
        Bandwidth ω_b (rad/s): the largest frequency with |T(jω)| = ``level`` · peak.
    alpha_b : float
        |T(jω_b)| (dimensionless) = ``level`` · ``peak``.
    peak : float
        max_ω |T(jω)| (dimensionless).
    omega_peak_rad_s : float
        Frequency of the peak (rad/s); 0 if the peak is the DC gain.
    level : float
        Fraction of the peak that defines ω_b (1/√2 for the paper's second definition).
    """

    omega_b_rad_s: float
    alpha_b: float
    peak: float
    omega_peak_rad_s: float
    level: float


def _mag_fn(sys):
    """|T(jω)| as a vectorised function of ω (rad/s) for a SISO LTI system."""
    A = np.asarray(sys.A, float)
    B = np.asarray(sys.B, float).reshape(-1)
    C = np.asarray(sys.C, float).reshape(-1)
    D = float(np.asarray(sys.D, float).reshape(-1)[0])
    n = A.shape[0]
    if n:
        lam, V = np.linalg.eig(A)
        cond = np.linalg.cond(V)
    else:
        cond = 1.0
    if n and cond < 1e8:
        Bm = np.linalg.solve(V, B.astype(complex))
        Cm = C @ V

        def mag(w):
            w = np.atleast_1d(np.asarray(w, float))
            return np.abs(D + (Cm[None, :] * Bm[None, :] / (1j * w[:, None] - lam[None, :])).sum(1))
    else:
        eye = np.eye(n)

        def mag(w):
            w = np.atleast_1d(np.asarray(w, float))
            return np.abs(np.array([D + (C @ np.linalg.solve(1j * wi * eye - A, B) if n else 0.0)
                                    for wi in w]))
    return mag


def bandwidth(T, *, level: float = 1.0 / math.sqrt(2.0), omega_range_rad_s=None) -> BandwidthResult:
    """Bandwidth ω_b of a stable SISO closed loop T by the paper's second definition.

    Parameters
    ----------
    T : control.StateSpace or control.TransferFunction
        Stable SISO complementary sensitivity (dimensionless).
    level : float
        ω_b is where |T| falls to ``level`` times its peak; default 1/√2 (paper §4).
    omega_range_rad_s : (float, float), optional
        Frequency range (rad/s) searched for the peak and the crossing; default spans six
        decades either side of the system's characteristic frequency.

    Returns
    -------
    BandwidthResult

    Raises
    ------
    ValueError
        If ``level`` is not in (0, 1), T is not SISO, or |T| never falls below the level.
    """
    import control

    if not (0.0 < float(level) < 1.0):
        raise ValueError(f"`level` must be in (0, 1), got {level!r}")
    sys = control.ss(T)
    if sys.ninputs != 1 or sys.noutputs != 1:
        raise ValueError("`T` must be SISO")
    mag = _mag_fn(sys)
    if omega_range_rad_s is None:
        p = np.abs(np.linalg.eigvals(np.asarray(sys.A, float))) if sys.nstates else np.array([1.0])
        p = p[p > 0]
        wc = float(np.exp(np.mean(np.log(p)))) if p.size else 1.0
        lo, hi = wc * 1e-6, wc * 1e6
    else:
        lo, hi = map(float, omega_range_rad_s)
    w = np.geomspace(lo, hi, 4001)
    m = mag(w)
    k = int(np.argmax(m))
    if 0 < k < w.size - 1:
        res = minimize_scalar(lambda lw: -mag(np.exp(lw))[0],
                              bracket=(math.log(w[k - 1]), math.log(w[k]), math.log(w[k + 1])),
                              tol=1e-14)
        w_pk, peak = float(np.exp(res.x)), float(-res.fun)
    else:
        w_pk, peak = (0.0 if k == 0 else float(w[k])), float(m[k])
    target = level * peak
    above = np.nonzero(m >= target)[0]
    j = int(above[-1])
    if j == w.size - 1:
        raise ValueError("|T| does not fall below level·peak in the searched range")
    f = lambda lw: mag(np.exp(lw))[0] - target  # noqa: E731
    wb = float(np.exp(brentq(f, math.log(w[j]), math.log(w[j + 1]), xtol=1e-15, rtol=1e-15)))
    return BandwidthResult(omega_b_rad_s=wb, alpha_b=float(target), peak=peak,
                           omega_peak_rad_s=w_pk, level=float(level))


def pd_closed_loop(omega0_rad_s: float):
    """Nominal PD closed loop (10): T(s) = (k_d s + k_p)/(s² + k_d s + k_p), k_p = ω0², k_d = 2ω0.

    Parameters
    ----------
    omega0_rad_s : float
        Design frequency ω0 (rad/s), > 0.

    Returns
    -------
    control.TransferFunction
    """
    import control

    from rtverify._validate import check_positive

    w0 = check_positive("omega0_rad_s", omega0_rad_s)
    return control.tf([2.0 * w0, w0 * w0], [1.0, 2.0 * w0, w0 * w0])


def pd_bandwidth(omega0_rad_s: float = 1.0) -> BandwidthResult:
    """Bandwidth of the ideal PD closed loop (10), computed numerically.

    Parameters
    ----------
    omega0_rad_s : float
        Design frequency ω0 (rad/s), > 0.

    Returns
    -------
    BandwidthResult
        ω_b ≈ 2.0301 ω0 and α_b ≈ √(2/3) (the paper's values; computed, not assumed).
    """
    return bandwidth(pd_closed_loop(omega0_rad_s))
