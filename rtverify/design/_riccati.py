"""Riccati (Glover–Doyle 1988) route: full H∞ existence test, central controllers, H2 (slycot).

The existence test is the general-D theorem (Zhou, Doyle & Glover, *Robust and Optimal
Control*, 1996, Thm 17.1; Glover & Doyle 1988) after normalising D12 → [0; I] and D21 → [0 I]:
an admissible K with ‖F_l(P, K)‖∞ < γ exists iff
  (i)   γ > max(σ̄[D1111 D1112], σ̄[D1111ᵀ D1121ᵀ]),
  (ii)  H∞ has a stabilising solution X∞ ≥ 0,
  (iii) J∞ has a stabilising solution Y∞ ≥ 0,
  (iv)  ρ(X∞ Y∞) < γ².
A synthesis routine that merely *returns* a controller is not such a test (slycot's sb10fd
returns controllers below the optimum without complaint), so every condition is checked
explicitly, with the margins reported; the test itself is :func:`lmi.riccati.hinf_riccati_test`
(one implementation), this module adds the central controllers.
"""

from __future__ import annotations


import control
import numpy as np

from lmi.plant import partition
from lmi.riccati import (NormalizedPlant, RiccatiTest, hinf_riccati_test, normalize_blocks,
                         riccati_solutions)

__all__ = ["ExistenceTest", "hinf_exists", "central_hinf_controller", "central_hinf_descriptor",
           "descriptor_to_ss", "h2_controller_slycot", "normalize_plant"]


#: The outcome of the existence test (one implementation, in :mod:`lmi.riccati`).
ExistenceTest = RiccatiTest


def normalize_plant(P: control.StateSpace, nmeas: int, ncon: int) -> NormalizedPlant:
    """Transform P so that D12 = [0; I] and D21 = [0 I] (orthogonal z, w; scaled u, y).

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant with D22 = 0, inputs [w; u], outputs [z; y].
    nmeas, ncon : int
        Number of measurements y and controls u.

    Returns
    -------
    lmi.riccati.NormalizedPlant
        The normalised blocks and the input/output scalings.
    """
    return normalize_blocks(partition(P, nmeas, ncon))


def hinf_exists(P: control.StateSpace, nmeas: int, ncon: int, gamma: float, *,
                imag_tol: float = 1e-10, psd_tol: float = 1e-9, rho_margin: float = 1e-9
                ) -> ExistenceTest:
    """Full DGKF existence test: does a stabilising K with ‖F_l(P, K)‖∞ < γ exist?

    :func:`lmi.riccati.hinf_riccati_test` on the unscaled plant with the design's tolerances.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant (D22 = 0), inputs [w; u], outputs [z; y].
    nmeas, ncon : int
        Number of measurements and controls.
    gamma : float
        Bound γ > 0 (same units as P's w→z gain).
    imag_tol : float
        Hamiltonian eigenvalues with |Re λ| ≤ imag_tol · max|λ| count as imaginary.
    psd_tol : float
        X∞, Y∞ count as ≥ 0 if λ_min ≥ −psd_tol · max(1, ‖·‖).
    rho_margin : float
        Condition (iv) is ρ(XY) < γ² (1 − rho_margin).

    Returns
    -------
    ExistenceTest
    """
    return hinf_riccati_test(P, nmeas, ncon, gamma, imag_tol=imag_tol, psd_tol=psd_tol,
                             rho_margin=rho_margin, scale=False)


def _dgkf(P, nmeas, ncon, gamma, *, imag_tol=1e-10, psd_tol=1e-9, rho_margin=1e-9):
    """Existence test plus the data of the central controller (None if infeasible)."""
    return riccati_solutions(partition(P, nmeas, ncon), gamma, imag_tol=imag_tol,
                             psd_tol=psd_tol, rho_margin=rho_margin)


def central_hinf_descriptor(P: control.StateSpace, nmeas: int, ncon: int, gamma: float, *,
                            allow_boundary: bool = False):
    """Central H∞ controller in descriptor form E ẋ = A_K x + B_K y, u = C_K x + D_K y.

    Zhou, Doyle & Glover (1996) Thm 17.1 with Q = 0, multiplied through by
    E = I − γ⁻² Y∞ X∞ so that every matrix stays finite as γ approaches the optimum
    (where E loses rank and the state-space controller Z∞ = E⁻¹ blows up).

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant (D22 = 0).
    nmeas, ncon : int
        Number of measurements and controls.
    gamma : float
        Performance level γ.
    allow_boundary : bool
        Accept γ where condition (iv) holds only with equality (the optimum).

    Returns
    -------
    (E, A_K, B_K, C_K, D_K) : tuple of ndarray
        In the *original* (un-normalised) u and y.

    Raises
    ------
    ValueError
        If the existence test fails (other than condition (iv) when ``allow_boundary``).
    """
    test, d = _dgkf(P, nmeas, ncon, gamma, rho_margin=-1e-6 if allow_boundary else 1e-9)
    if d is None or not test.feasible:
        raise ValueError(f"no H-infinity controller at gamma={gamma!r}: {test.reason}")
    N, X, Y, g = d["N"], d["X"], d["Y"], d["gamma"]
    A, B1, B2, C1, C2, D11 = N.A, N.B1, N.B2, N.C1, N.C2, N.D11
    nw, nz = B1.shape[1], C1.shape[0]
    m1a, p1a = nw - nmeas, nz - ncon          # sizes of w1', z1'
    F = -d["Ri"] @ (d["D1d"].T @ C1 + d["B"].T @ X)        # rows: w (w1', w2'), u
    L = -(B1 @ d["Dd1"].T + Y @ d["C"].T) @ d["Rti"]       # cols: z (z1', z2'), y
    F12, F2 = F[m1a:nw], F[nw:]
    L12, L2 = L[:, p1a:nz], L[:, nz:]
    D1111, D1112 = D11[:p1a, :m1a], D11[:p1a, m1a:]
    D1121, D1122 = D11[p1a:, :m1a], D11[p1a:, m1a:]
    if m1a and p1a:
        Gi = np.linalg.inv(g * g * np.eye(p1a) - D1111 @ D1111.T)
        D11h = -D1121 @ D1111.T @ Gi @ D1112 - D1122
        M21 = np.eye(nmeas) - D1112.T @ Gi @ D1112
        M12 = np.eye(ncon) - D1121 @ np.linalg.inv(g * g * np.eye(m1a) - D1111.T @ D1111) @ D1121.T
    else:
        D11h = -D1122
        M21 = np.eye(nmeas) - (D1112.T @ D1112 / g**2 if p1a else 0.0)
        M12 = np.eye(ncon) - (D1121 @ D1121.T / g**2 if m1a else 0.0)
    D21h = np.linalg.cholesky(M21).T          # D21h^T D21h = M21
    D12h = np.linalg.cholesky(M12)            # D12h D12h^T = M12
    E = np.eye(A.shape[0]) - Y @ X / g**2
    # state-space (ZDG):  B2h = Z (B2 + L12) D12h,  C2h = -D21h (C2 + F12),
    #   B1h = -Z L2 + B2h D12h^-1 D11h,  C1h = F2 + D11h D21h^-1 C2h,
    #   Ah = A + B F + B1h D21h^-1 C2h.   Multiply the state equation by E = Z^-1:
    Bt = (B2 + L12) @ D12h                    # = E B2h
    C2h = -D21h @ (C2 + F12)
    EB1h = -L2 + Bt @ np.linalg.solve(D12h, D11h)
    EAh = E @ (A + d["B"] @ F) + EB1h @ np.linalg.solve(D21h, C2h)
    C1h = F2 + D11h @ np.linalg.solve(D21h, C2h)
    # undo the normalisation: u = R12inv ũ, ỹ = R21inv y
    BK = EB1h @ N.R21inv
    CK = N.R12inv @ C1h
    DK = N.R12inv @ D11h @ N.R21inv
    return E, EAh, BK, CK, DK


def descriptor_to_ss(E, A, B, C, D, *, rank_tol: float = 1e-6):
    """Proper descriptor system → state space, eliminating the (near-)singular part of E.

    E = U Σ Vᵀ; the directions with σ_i ≤ rank_tol · σ_max are treated as algebraic
    (σ_i := 0) and eliminated, which is exact at the H∞ optimum and a singular
    perturbation of size σ_i/σ_max just above it.

    Parameters
    ----------
    E, A, B, C, D : ndarray
        Descriptor matrices.
    rank_tol : float
        Relative singular-value threshold.

    Returns
    -------
    control.StateSpace
        Order = numerical rank of E.
    """
    U, s, Vt = np.linalg.svd(E)
    r = int(np.sum(s > rank_tol * s[0]))
    At = U.T @ A @ Vt.T
    Bt = U.T @ B
    Ct = C @ Vt.T
    A11, A12, A21, A22 = At[:r, :r], At[:r, r:], At[r:, :r], At[r:, r:]
    B1, B2 = Bt[:r], Bt[r:]
    C1, C2 = Ct[:, :r], Ct[:, r:]
    if A22.size:
        A22i = np.linalg.inv(A22)
        Ar = A11 - A12 @ A22i @ A21
        Br = B1 - A12 @ A22i @ B2
        Cr = C1 - C2 @ A22i @ A21
        Dr = D - C2 @ A22i @ B2
    else:
        Ar, Br, Cr, Dr = A11, B1, C1, D
    Si = 1.0 / s[:r]
    return control.ss(Si[:, None] * Ar, Si[:, None] * Br, Cr, Dr)


def central_hinf_controller(P: control.StateSpace, nmeas: int, ncon: int, gamma: float
                            ) -> control.StateSpace:
    """Central (sub)optimal H∞ controller at γ by slycot's sb10fd (Glover–Doyle formulas).

    sb10fd does *not* test existence; call :func:`hinf_exists` first and verify the closed
    loop afterwards.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant (D22 = 0).
    nmeas, ncon : int
        Number of measurements and controls.
    gamma : float
        γ of the central controller.

    Returns
    -------
    control.StateSpace
        Controller u = K y of the plant's order.
    """
    from slycot import sb10fd

    n, m, p = P.nstates, P.ninputs, P.noutputs
    Ak, Bk, Ck, Dk, _ = sb10fd(n, m, p, ncon, nmeas, float(gamma), np.asarray(P.A), np.asarray(P.B),
                               np.asarray(P.C), np.asarray(P.D))
    return control.ss(Ak, Bk, Ck, Dk)


def h2_controller_slycot(P: control.StateSpace, nmeas: int, ncon: int) -> control.StateSpace:
    """H2-optimal controller by slycot's sb10hd (requires D11 = 0).

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant with D11 = 0 and D22 = 0.
    nmeas, ncon : int
        Number of measurements and controls.

    Returns
    -------
    control.StateSpace
    """
    from slycot import sb10hd

    n, m, p = P.nstates, P.ninputs, P.noutputs
    D = np.asarray(P.D)
    if np.any(D[: p - nmeas, : m - ncon] != 0):
        raise ValueError("H2 synthesis needs D11 = 0 (strictly proper w -> z)")
    Ak, Bk, Ck, Dk, _ = sb10hd(n, m, p, ncon, nmeas, np.asarray(P.A), np.asarray(P.B),
                               np.asarray(P.C), D)
    return control.ss(Ak, Bk, Ck, Dk)
