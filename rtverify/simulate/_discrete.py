"""Discrete equivalents of a continuous force controller for the sampled-data simulation.

Tustin (bilinear) with optional prewarping and the exact zero-order-hold equivalent
(Franklin, Powell & Workman, *Digital Control of Dynamic Systems*, 3rd ed., §6.3 and §4.3.3).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rtverify._validate import check_positive
from rtverify.controller import ForceController

__all__ = ["DiscreteController", "discretise", "tustin_constant"]


@dataclass(frozen=True)
class DiscreteController:
    """x_{j+1} = Ad x_j + Bd e_j,  v_j = Cd x_j + Dd e_j + D_back (e_j − e_{j−1}).

    ``D_back`` = D_dot / T_s is the backward difference that stands in for an ideal
    derivative (PD with δ = ∞); zero for every proper controller.
    """

    Ad: np.ndarray
    Bd: np.ndarray
    Cd: np.ndarray
    Dd: float
    D_back: float
    T_s: float
    method: str


def tustin_constant(T_s: float, prewarp_rad_s: float | None = None) -> float:
    """c of the Tustin map s → c (z − 1)/(z + 1): 2/T_s, or ω_p / tan(ω_p T_s / 2) (1/s)."""
    if prewarp_rad_s is None:
        return 2.0 / T_s
    return prewarp_rad_s / math.tan(0.5 * prewarp_rad_s * T_s)


def discretise(ctrl: ForceController, T_s: float, method: str = "tustin",
               prewarp_rad_s: float | None = None) -> DiscreteController:
    """Discrete equivalent of ``ctrl`` at the sampling period T_s.

    Parameters
    ----------
    ctrl : ForceController
    T_s : float
        Sampling period (s), > 0.
    method : {'tustin', 'zoh'}
        Bilinear transform (with ``prewarp_rad_s``: exact at that frequency) or exact
        zero-order-hold equivalent (step invariant: Ad = e^{A T_s},
        Bd = ∫₀^{T_s} e^{A s} ds B).
    prewarp_rad_s : float, optional
        Prewarping frequency ω_p in (0, π/T_s) rad/s (Tustin only).

    Returns
    -------
    DiscreteController
    """
    T_s = check_positive("T_s", T_s)
    if method not in ("tustin", "zoh"):
        raise ValueError(f"`method` must be 'tustin' or 'zoh', got {method!r}")
    n = ctrl.order
    A = np.asarray(ctrl.A, float).reshape(n, n)
    B = np.asarray(ctrl.B, float).reshape(n, 1)
    C = np.asarray(ctrl.C, float).reshape(1, n)
    D = float(ctrl.D)
    D_back = float(ctrl.D_dot) / T_s
    if n == 0:
        return DiscreteController(np.zeros((0, 0)), np.zeros(0), np.zeros(0), D, D_back, T_s,
                                  method)
    if method == "zoh":
        M = np.zeros((n + 1, n + 1))
        M[:n, :n] = A
        M[:n, n] = B[:, 0]
        from scipy.linalg import expm      # here: scipy is slow to import for a one-run CLI

        E = expm(M * T_s)
        return DiscreteController(E[:n, :n], E[:n, n].copy(), C[0].copy(), D, D_back, T_s,
                                  method)
    if prewarp_rad_s is not None and not 0 < prewarp_rad_s < math.pi / T_s:
        raise ValueError(f"`prewarp_rad_s` must be in (0, pi/T_s = {math.pi / T_s:.6g}) rad/s, "
                         f"got {prewarp_rad_s!r}")
    # the bilinear transform at T' = 2/c is s → c (z − 1)/(z + 1)
    T_eff = 2.0 / tustin_constant(T_s, prewarp_rad_s)
    from scipy.signal import cont2discrete  # here: scipy.signal takes ≈ 1 s to import

    Ad, Bd, Cd, Dd, _ = cont2discrete((A, B, C, np.array([[D]])), T_eff, method="bilinear")
    return DiscreteController(np.asarray(Ad), np.asarray(Bd)[:, 0].copy(),
                              np.asarray(Cd)[0].copy(), float(np.asarray(Dd).item()), D_back,
                              T_s, method)
