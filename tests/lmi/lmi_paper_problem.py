"""The paper's mixed-sensitivity problem on G = 1/s² (the paper's §4), built locally for the tests.

W1⁻¹ = (1/ρ)(ω1/ω0)^m1 (s/ω1 + 1)^m1 / (s/(2ω0) + 1)^m1,  ω1 = ω0 / (10^(3+m1))^(1/m1),
W3⁻¹ = α3 / (s/ω0 + 1)^m3 with |W3⁻¹(jω_b)| = α_b, ω_b from |T(jω_b)| = max|T| / √2 for the
critically damped T = (2ω0 s + ω0²)/(s² + 2ω0 s + ω0²), and W2 = w2 / ω0² (w2 small in the
units where u is scaled by ω0²).
"""

from __future__ import annotations

import control
import numpy as np
import scipy.optimize

from lmi.plant import mixsyn_plant


def bandwidth(omega0: float) -> tuple[float, float]:
    """(ω_b, |T(jω_b)|) for T = (2ω0 s + ω0²)/(s² + 2ω0 s + ω0²), computed numerically."""
    def magT(w):
        s = 1j * w
        return abs((2 * omega0 * s + omega0**2) / (s**2 + 2 * omega0 * s + omega0**2))
    res = scipy.optimize.minimize_scalar(lambda lw: -magT(np.exp(lw)),
                                         bounds=(np.log(omega0) - 3, np.log(omega0) + 3),
                                         method="bounded", options={"xatol": 1e-12})
    wpk = float(np.exp(res.x))
    tmax = magT(wpk)
    wb = scipy.optimize.brentq(lambda w: magT(w) - tmax / np.sqrt(2), wpk, 100 * omega0,
                               xtol=1e-12)
    return float(wb), float(magT(wb))


def weights(omega0: float, rho: float, *, m1: int = 2, m3: int = 1, w2: float = 1e-3):
    s = control.tf("s")
    w1 = omega0 / (10.0 ** (3 + m1)) ** (1.0 / m1)
    W1 = rho * (omega0 / w1) ** m1 * (s / (2 * omega0) + 1) ** m1 / (s / w1 + 1) ** m1
    wb, ab = bandwidth(omega0)
    alpha3 = ab * (1 + (wb / omega0) ** 2) ** (m3 / 2)
    W3 = (s / omega0 + 1) ** m3 / alpha3
    W2 = control.tf([w2 / omega0**2], [1])
    return W1, W2, W3


def plant(omega0: float = 400.0, rho: float = 1.0, *, eps: float = 1e-4, m1: int = 2,
          m3: int = 1, w2: float = 1e-3):
    """GeneralizedPlant for G = 1/(s - eps ω0)²  (eps relative to ω0)."""
    e = eps * omega0
    G = control.tf([1.0], [1.0, -2 * e, e * e])
    W1, W2, W3 = weights(omega0, rho, m1=m1, m3=m3, w2=w2)
    return mixsyn_plant(G, W1, W2, W3, omega=omega0)
