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
``sb10fd`` returns controllers below the optimum without complaint, so it does *not* perform
all four checks; that is why the test is written out here.  Riccati solutions use the ordered
real Schur form of the Hamiltonian.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .bisection import bisect_boundary
from .plant import GeneralizedPlant, PlantBlocks, partition

__all__ = ["RiccatiTest", "NormalizedPlant", "normalize_blocks", "riccati_solutions",
           "hinf_riccati_test", "riccati_optimal_gamma"]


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


@dataclass(frozen=True)
class NormalizedPlant:
    """Generalized plant with ``D12 = [0; I]`` and ``D21 = [0 I]`` after orthogonal z, w and
    scaled u, y coordinates (``u = R12inv ũ``, ``ỹ = R21inv y``)."""

    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray
    C2: np.ndarray
    D11: np.ndarray
    D12: np.ndarray
    D21: np.ndarray
    R12inv: np.ndarray
    R21inv: np.ndarray


def normalize_blocks(blk: PlantBlocks) -> NormalizedPlant:
    """Transform plant blocks so that D12 = [0; I] and D21 = [0 I] (orthogonal z, w; scaled u, y).

    Parameters
    ----------
    blk : PlantBlocks
        ``(A, B1, B2, C1, C2, D11, D12, D21, D22)`` with ``D22 = 0``.

    Returns
    -------
    NormalizedPlant

    Raises
    ------
    ValueError
        If ``D22 != 0``, ``D12`` lacks full column rank or ``D21`` full row rank.
    """
    A, B1, B2, C1, C2, D11, D12, D21, D22 = (np.asarray(M, float) for M in blk)
    ncon, nmeas = D12.shape[1], D21.shape[0]
    if np.any(D22 != 0):
        raise ValueError("D22 must be 0")
    # D12 = Q [R; 0]  ->  Theta = flip(Q^T) so that Theta D12 = [0; R]
    Q, R = np.linalg.qr(D12, mode="complete")
    if np.linalg.matrix_rank(R[:ncon]) < ncon:
        raise ValueError("D12 must have full column rank")
    Theta = np.vstack([Q[:, ncon:].T, Q[:, :ncon].T])
    R12inv = np.linalg.inv(R[:ncon])
    # D21^T = Q2 [R2; 0] -> D21 = [R2^T 0] Q2^T ; Phi = [Q2[:, p2:], Q2[:, :p2]]^T
    Q2, R2 = np.linalg.qr(D21.T, mode="complete")
    if np.linalg.matrix_rank(R2[:nmeas]) < nmeas:
        raise ValueError("D21 must have full row rank")
    Phi = np.vstack([Q2[:, nmeas:].T, Q2[:, :nmeas].T])   # w~ = Phi w, w = Phi^T w~
    R21inv = np.linalg.inv(R2[:nmeas].T)                   # D21 Phi^T = [0 R21]
    return NormalizedPlant(
        A=A, B1=B1 @ Phi.T, B2=B2 @ R12inv, C1=Theta @ C1, C2=R21inv @ C2,
        D11=Theta @ D11 @ Phi.T, D12=Theta @ D12 @ R12inv, D21=R21inv @ D21 @ Phi.T,
        R12inv=R12inv, R21inv=R21inv)


def _stable_ric(H: np.ndarray, *, imag_tol: float):
    """X = Ric(H) from the stable invariant subspace; None and a reason if H ∉ dom(Ric)."""
    n = H.shape[0] // 2
    lam = np.linalg.eigvals(H)
    scale = max(1.0, float(np.max(np.abs(lam))))
    if np.min(np.abs(lam.real)) <= imag_tol * scale:
        return None, "imaginary-axis eigenvalue"
    T, Z, sdim = scipy.linalg.schur(H, output="real", sort="lhp")
    if sdim != n:
        return None, "stable subspace has wrong dimension"
    X1, X2 = Z[:n, :n], Z[n:, :n]
    if np.linalg.cond(X1) > 1e12:
        return None, "X1 singular (no stabilising solution)"
    X = np.linalg.solve(X1.T, X2.T).T
    X = 0.5 * (X + X.T)
    return X, "ok"


def riccati_solutions(blk: PlantBlocks, gamma: float, *, imag_tol: float = 1e-10,
                      psd_tol: float = 1e-9, rho_margin: float = 1e-9):
    """The four conditions at one γ plus the data of the central controller.

    Parameters
    ----------
    blk : PlantBlocks
        Plant blocks (``D22 = 0``).
    gamma : float
        Performance level γ > 0.
    imag_tol : float
        Hamiltonian eigenvalues with ``|Re λ| ≤ imag_tol · max|λ|`` count as imaginary.
    psd_tol : float
        ``X``, ``Y`` count as ``≥ 0`` if ``λ_min ≥ −psd_tol · max(1, λ_max)``.
    rho_margin : float
        Condition 4 is ``ρ(XY) < γ² (1 − rho_margin)`` (negative: accept the boundary).

    Returns
    -------
    (RiccatiTest, dict or None)
        The test and, if ``X`` and ``Y`` exist, a dict with the normalised plant ``N``,
        ``X``, ``Y``, ``Ri``, ``Rti``, ``B``, ``C``, ``D1d``, ``Dd1`` and ``gamma``.
    """
    g = float(gamma)
    N = normalize_blocks(blk)
    ncon, nmeas = N.D12.shape[1], N.D21.shape[0]
    A, B1, B2, C1, C2, D11 = N.A, N.B1, N.B2, N.C1, N.C2, N.D11
    n = A.shape[0]
    nw, nz = B1.shape[1], C1.shape[0]
    # (1) blocks of D11 outside the reach of D12 / D21
    D_top = D11[: nz - ncon, :]          # [D1111 D1112]
    D_left = D11[:, : nw - nmeas]        # [D1111; D1121]
    s1 = np.linalg.norm(D_top, 2) if D_top.size else 0.0
    s2 = np.linalg.norm(D_left, 2) if D_left.size else 0.0
    if not g > max(s1, s2) * (1 + 1e-12):
        return RiccatiTest(False, g, "gamma <= norm of the unreachable part of D11"), None
    B = np.hstack([B1, B2])
    C = np.vstack([C1, C2])
    D1d = np.hstack([D11, N.D12])        # D1.
    Dd1 = np.vstack([D11, N.D21])        # D.1
    R = D1d.T @ D1d
    R[:nw, :nw] -= g * g * np.eye(nw)
    Rt = Dd1 @ Dd1.T
    Rt[:nz, :nz] -= g * g * np.eye(nz)
    Ri, Rti = np.linalg.inv(R), np.linalg.inv(Rt)
    H = (np.block([[A, np.zeros((n, n))], [-C1.T @ C1, -A.T]])
         - np.vstack([B, -C1.T @ D1d]) @ Ri @ np.hstack([D1d.T @ C1, B.T]))
    J = (np.block([[A.T, np.zeros((n, n))], [-B1 @ B1.T, -A]])
         - np.vstack([C.T, -B1 @ Dd1.T]) @ Rti @ np.hstack([Dd1 @ B1.T, C]))
    X, why = _stable_ric(H, imag_tol=imag_tol)
    if X is None:
        return RiccatiTest(False, g, f"X: {why}"), None
    ex = np.linalg.eigvalsh(X)
    if ex[0] < -psd_tol * max(1.0, abs(ex[-1])):
        return RiccatiTest(False, g, "X not >= 0", min_eig_X=float(ex[0])), None
    Y, why = _stable_ric(J, imag_tol=imag_tol)
    if Y is None:
        return RiccatiTest(False, g, f"Y: {why}", min_eig_X=float(ex[0])), None
    ey = np.linalg.eigvalsh(Y)
    if ey[0] < -psd_tol * max(1.0, abs(ey[-1])):
        return (RiccatiTest(False, g, "Y not >= 0", min_eig_X=float(ex[0]),
                            min_eig_Y=float(ey[0])), None)
    rad = float(np.max(np.abs(np.linalg.eigvals(X @ Y))))
    ok = rad < g * g * (1.0 - rho_margin)
    test = RiccatiTest(ok, g, "ok" if ok else "spectral radius of XY >= gamma^2", rad,
                       float(ex[0]), float(ey[0]))
    data = dict(N=N, X=X, Y=Y, Ri=Ri, Rti=Rti, B=B, C=C, D1d=D1d, Dd1=Dd1, gamma=g)
    return test, data


def hinf_riccati_test(P, nmeas: int | None = None, ncon: int | None = None,
                      gamma: float = 1.0, *, psd_tol: float = 1e-7, imag_tol: float = 1e-10,
                      rho_margin: float = 0.0, scale: bool = True) -> RiccatiTest:
    """Does a stabilising controller with ``||F_l(P, K)||∞ < gamma`` exist? (Riccati test)

    The four conditions of the module docstring, evaluated after normalising
    ``D12 → [0; I]`` and ``D21 → [0 I]`` (orthogonal changes of z and w, scalings of u and y,
    under which the conditions are invariant).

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
    imag_tol : float
        Hamiltonian eigenvalues with ``|Re λ| ≤ imag_tol · max|λ|`` count as imaginary.
    rho_margin : float
        Condition 4 is tested as ``ρ(XY) < γ² (1 − rho_margin)``.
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
    # the conditions do not depend on D22: K ↦ K (I − D22 K)⁻¹ maps the controllers of the
    # given plant one-to-one onto those of the D22 = 0 plant, with the same closed loop
    blk = blk._replace(D22=np.zeros_like(blk.D22))
    if np.linalg.matrix_rank(blk.D12) < ncon:
        raise ValueError("D12 must have full column rank for the Riccati test")
    if np.linalg.matrix_rank(blk.D21) < nmeas:
        raise ValueError("D21 must have full row rank for the Riccati test")
    return riccati_solutions(blk, gamma, imag_tol=imag_tol, psd_tol=psd_tol,
                             rho_margin=rho_margin)[0]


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
    return bisect_boundary(lambda g: not hinf_riccati_test(P, nmeas, ncon, g), lo, hi,
                           rtol=rtol, geometric=True, ratio_stop=True).hi
