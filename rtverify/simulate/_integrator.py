"""Exact stepping of LTI controller states under a cubic-Hermite input (README, Simulation).

Over a step of length T the controller input e(t) is represented by the cubic Hermite
polynomial through (e0, ė0) at the start and (e1, ė1) at the end, where ė is the *exact* rate
of the measured force error (available from the mechanical state). The LTI controller
ż = A z + B e is then integrated exactly:

    z(T) = Φ(T) z0 + Σ_k G_k(T) c_k,   e(s) = Σ_k c_k s^k / k!,

with Φ and G_k read off one matrix exponential of an augmented chain of integrators. Stiff
controller poles (a tame differentiator with δ = 10⁶ rad/s, the far pole of a near-optimal
H∞ controller) therefore cost nothing and do not limit the step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

__all__ = ["HermiteStepper"]


@dataclass(frozen=True)
class HermiteStepper:
    """Batched exact propagators for controllers padded to a common order.

    Attributes
    ----------
    T : float
        Step length (s).
    Phi : ndarray, shape (N, n, n)
    G : ndarray, shape (N, 4, n)
        G[:, k] = ∫_0^T e^{A(T−s)} B s^k/k! ds.
    """

    T: float
    Phi: np.ndarray
    G: np.ndarray

    @classmethod
    def build(cls, A: np.ndarray, B: np.ndarray, T: float) -> "HermiteStepper":
        """Propagators for A (N, n, n), B (N, n) over a step T (s)."""
        N, n = B.shape
        Phi = np.empty((N, n, n))
        G = np.empty((N, 4, n))
        M = np.zeros((n + 4, n + 4))
        for i in range(N):
            M[:] = 0.0
            M[:n, :n] = A[i]
            M[:n, n] = B[i]
            for k in range(3):
                M[n + k, n + k + 1] = 1.0
            E = expm(M * T)
            Phi[i] = E[:n, :n]
            G[i] = E[:n, n:].T
        return cls(T=T, Phi=Phi, G=G)
