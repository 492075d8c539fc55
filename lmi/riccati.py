"""Riccati-based H∞ existence test: the independent cross-check of the LMI synthesis.

General (D11 ≠ 0) output-feedback conditions of Glover & Doyle (1988), as stated in Zhou,
Doyle & Glover, *Robust and Optimal Control* (1996), §17 (general H∞ solutions).  With
``B = [B1 B2]``, ``D1• = [D11 D12]``, ``C = [C1; C2]``, ``D•1 = [D11; D21]`` and

    R  = D1•ᵀ D1• - diag(γ² I, 0),      R̃ = D•1 D•1ᵀ - diag(γ² I, 0),

an admissible controller with ``||F_l(P, K)||∞ < γ`` exists iff

1. ``γ > max(σ̄(D12⊥ᵀ D11), σ̄(D11 D21⊥ᵀ))``,
2. ``X`` = stabilising solution of ``AᵀX + XA + C1ᵀC1 - (XB + C1ᵀD1•) R⁻¹ (BᵀX + D1•ᵀC1) = 0``
   exists and ``X ≥ 0``,
3. ``Y`` = stabilising solution of the dual equation exists and ``Y ≥ 0``,
4. ``ρ(XY) < γ²``,

under the standing assumptions: (A, B2) stabilisable, (C2, A) detectable, D12 full column
rank, D21 full row rank, and the two jω-axis rank conditions.  A solver such as slycot's
``sb10fd`` does *not* perform all four checks (see LMI_NOTES pitfall 10), which is why the
test is written out here.  Riccati solutions use the ordered real Schur form of the
Hamiltonian.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .plant import GeneralizedPlant, partition

__all__ = ["RiccatiTest", "hinf_riccati_test", "riccati_optimal_gamma"]


@dataclass(frozen=True)
class RiccatiTest:
    """Result of :func:`hinf_riccati_test`; truthy iff a controller achieving γ exists.

    Attributes
    ----------
    feasible : bool
    gamma : float
    reason : str
        The first condition that failed, or ``"ok"``.
    spectral_radius : float
        ``ρ(XY)`` (``nan`` if not reached).
    min_eig_X, min_eig_Y : float
        Smallest eigenvalues of the Riccati solutions (``nan`` if not reached).
    """

    feasible: bool
    gamma: float
    reason: str
    spectral_radius: float = float("nan")
    min_eig_X: float = float("nan")
    min_eig_Y: float = float("nan")

    def __bool__(self):
        return bool(self.feasible)


def _null_complement(M, tol=1e-12):
    """Orthonormal basis (columns) of the orthogonal complement of range(M)."""
    U, s, _ = np.linalg.svd(M, full_matrices=True)
    r = int(np.sum(s > tol * max(1.0, s[0] if s.size else 0.0)))
    return U[:, r:]


def _stabilising_riccati(A, B, Q, S, R, *, imag_tol=1e-9):
    """Stabilising X of AᵀX + XA + Q - (XB + S)R⁻¹(BᵀX + Sᵀ) = 0, or (None, reason)."""
    n = A.shape[0]
    try:
        Rinv = np.linalg.inv(R)
    except np.linalg.LinAlgError:
        return None, "R singular"
    At = A - B @ Rinv @ S.T
    H = np.block([[At, -B @ Rinv @ B.T], [-(Q - S @ Rinv @ S.T), -At.T]])
    ev = np.linalg.eigvals(H)
    scale = max(1.0, np.abs(ev).max())
    if np.min(np.abs(ev.real)) < imag_tol * scale:
        return None, "Hamiltonian has imaginary-axis eigenvalues"
    T, Z, sdim = scipy.linalg.schur(H, output="real", sort="lhp")
    if sdim != n:
        return None, f"stable subspace has dimension {sdim} != {n}"
    U1, U2 = Z[:n, :n], Z[n:, :n]
    if np.linalg.cond(U1) > 1e12:
        return None, "stable subspace not a graph (U1 singular)"
    X = np.linalg.solve(U1.T, U2.T).T
    if np.linalg.norm(X - X.T) > 1e-6 * max(1.0, np.linalg.norm(X)):
        return None, "Riccati solution not symmetric"
    return 0.5 * (X + X.T), "ok"


def hinf_riccati_test(P, nmeas: int | None = None, ncon: int | None = None,
                      gamma: float = 1.0, *, psd_tol: float = 1e-7,
                      scale: bool = True) -> RiccatiTest:
    """Does a stabilising controller with ``||F_l(P, K)||∞ < gamma`` exist? (Riccati test)

    Parameters
    ----------
    P : control.StateSpace or GeneralizedPlant
        Generalized plant, inputs ``[w; u]``, outputs ``[z; y]``.
    nmeas, ncon : int
        Partition sizes (taken from a GeneralizedPlant if omitted).
    gamma : float
        Performance level, > 0.
    psd_tol : float
        Relative tolerance for ``X ≥ 0``, ``Y ≥ 0`` (relative to their largest eigenvalue;
        in this problem class one of them is often singular, so its computed eigenvalues
        scatter around zero).
    scale : bool
        Apply the exact power-of-two scaling of the LMI syntheses (states, signals,
        frequency) first; the four conditions are invariant under it.

    Returns
    -------
    RiccatiTest
    """
    if isinstance(P, GeneralizedPlant):
        nmeas = P.nmeas if nmeas is None else nmeas
        ncon = P.ncon if ncon is None else ncon
        P = P.P
    if not (np.isfinite(gamma) and gamma > 0):
        raise ValueError(f"`gamma` must be a positive finite float, got {gamma}")
    blk = partition(P, nmeas, ncon)
    if scale:
        from ._synthesis_common import _apply_scaling, _choose_scaling
        blk = _apply_scaling(blk, _choose_scaling(blk, None))
    A, B1, B2, C1, C2, D11, D12, D21, D22 = blk
    nw, nz = B1.shape[1], C1.shape[0]
    if np.linalg.matrix_rank(D12) < ncon:
        raise ValueError("D12 must have full column rank for the Riccati test")
    if np.linalg.matrix_rank(D21) < nmeas:
        raise ValueError("D21 must have full row rank for the Riccati test")
    g2 = gamma * gamma
    D12p = _null_complement(D12)
    D21p = _null_complement(D21.T)
    lim = 0.0
    if D12p.size:
        lim = max(lim, np.linalg.norm(D12p.T @ D11, 2))
    if D21p.size:
        lim = max(lim, np.linalg.norm(D11 @ D21p, 2))
    if not gamma > lim:
        return RiccatiTest(False, gamma, f"gamma <= {lim:.6g} (D11 condition)")
    # X
    B = np.hstack([B1, B2])
    D1 = np.hstack([D11, D12])
    R = D1.T @ D1 - np.diag(np.r_[np.full(nw, g2), np.zeros(ncon)])
    X, why = _stabilising_riccati(A, B, C1.T @ C1, C1.T @ D1, R)
    if X is None:
        return RiccatiTest(False, gamma, "X: " + why)
    ex = np.linalg.eigvalsh(X)
    if ex[0] < -psd_tol * max(1.0, abs(ex[-1])):
        return RiccatiTest(False, gamma, "X not positive semidefinite", min_eig_X=float(ex[0]))
    # Y (dual)
    C = np.vstack([C1, C2])
    Dd = np.vstack([D11, D21])
    Rt = Dd @ Dd.T - np.diag(np.r_[np.full(nz, g2), np.zeros(nmeas)])
    Y, why = _stabilising_riccati(A.T, C.T, B1 @ B1.T, B1 @ Dd.T, Rt)
    if Y is None:
        return RiccatiTest(False, gamma, "Y: " + why, min_eig_X=float(ex[0]))
    ey = np.linalg.eigvalsh(Y)
    if ey[0] < -psd_tol * max(1.0, abs(ey[-1])):
        return RiccatiTest(False, gamma, "Y not positive semidefinite", min_eig_X=float(ex[0]),
                           min_eig_Y=float(ey[0]))
    rho = float(np.max(np.abs(np.linalg.eigvals(X @ Y))))
    ok = rho < g2
    return RiccatiTest(ok, gamma, "ok" if ok else "rho(XY) >= gamma^2", rho, float(ex[0]),
                       float(ey[0]))


def riccati_optimal_gamma(P, nmeas: int | None = None, ncon: int | None = None, *,
                          rtol: float = 1e-6, gamma_max: float = 1e8) -> float:
    """Optimal H∞ level by bisection on :func:`hinf_riccati_test` (geometric, to ``rtol``).

    Parameters
    ----------
    P : control.StateSpace or GeneralizedPlant
        Generalized plant.
    nmeas, ncon : int
        Partition sizes (taken from a GeneralizedPlant if omitted).
    rtol : float
        Relative width of the final bracket.
    gamma_max : float
        Give up above this level.

    Returns
    -------
    float
        The upper end of the final bracket (a feasible γ).

    Raises
    ------
    ValueError
        If no γ up to ``gamma_max`` passes the test.
    """
    hi = 1.0
    while not hinf_riccati_test(P, nmeas, ncon, hi):
        hi *= 4
        if hi > gamma_max:
            raise ValueError(f"no feasible gamma up to `gamma_max` = {gamma_max:g}")
    lo = hi / 4
    while hinf_riccati_test(P, nmeas, ncon, lo):
        hi, lo = lo, lo / 4
        if lo < 1e-12:
            return hi
    while hi / lo > 1 + rtol:
        mid = math.sqrt(lo * hi)
        if hinf_riccati_test(P, nmeas, ncon, mid):
            hi = mid
        else:
            lo = mid
    return hi
