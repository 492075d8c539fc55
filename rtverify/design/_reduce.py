"""Controller order: the state lost at the H∞ optimum, and minimal realisations.

Near the optimal ρ the central H∞ controller has one pole p_v that runs to −∞ like
1/(ρ* − ρ) (the coupling E = I − γ⁻² Y∞ X∞ loses rank).  The optimal
controller is the limit K_opt = lim K(s)·(1 + s/p_v): removing that pole as a *factor* keeps
the zeros and changes the relative degree from 1 to 0 (a feedthrough appears), with a
relative error |s/p_v| in the band.  (Residualising the mode instead — setting its
derivative to zero — is wrong here: it leaves an error of the order p_w/p_v, where p_w is the
W2 roll-off pole, because the two fast modes carry large, nearly cancelling residues.)
"""

from __future__ import annotations

import control
import numpy as np
import scipy.linalg as sla

__all__ = ["remove_pole_factor", "identify_vanishing_pole", "minimal_realization",
           "hankel_singular_values", "balance_controller"]


def _split_mode(A, lam0):
    """Real Schur basis Z with the mode at lam0 last, and the block-diagonalising transform."""
    lam = np.linalg.eigvals(A)
    j = int(np.argmin(np.abs(lam - lam0)))
    target = lam[j]
    if abs(target.imag) > 1e-9 * max(1.0, abs(target)):
        raise ValueError("only a real pole can be removed")
    tol = 1e-9 * max(1.0, abs(target))
    T, Z, sdim = sla.schur(A, output="real", sort=lambda x, y: abs(complex(x, y) - target) > tol)
    n1 = sdim
    if n1 != A.shape[0] - 1:
        raise ValueError("pole to remove is not simple")
    A11, A12, A22 = T[:n1, :n1], T[:n1, n1:], T[n1:, n1:]
    X = sla.solve_sylvester(A11, -A22, -A12)
    Tm = np.block([[np.eye(n1), X], [np.zeros((1, n1)), np.eye(1)]])
    return Z @ Tm, np.linalg.solve(Tm, Z.T), n1


def remove_pole_factor(K: control.StateSpace, pole: float) -> control.StateSpace:
    """K(s)·(1 − s/pole) with the (then cancelled) real pole removed.

    Parameters
    ----------
    K : control.StateSpace
        Strictly proper or proper SISO controller with a simple real pole ``pole`` (rad/s, < 0).
    pole : float
        The pole to remove (rad/s).

    Returns
    -------
    control.StateSpace
        One state fewer; equals K·(1 + s/p_v) exactly (p_v = −pole).
    """
    A, B, C, D = (np.atleast_2d(np.asarray(M, float)) for M in (K.A, K.B, K.C, K.D))
    pv = -float(pole)
    # (1 + s/p) K(s) = K + (C A (sI−A)^-1 B + C B)/p  (the D s/p term requires D = 0)
    if np.any(D != 0):
        raise ValueError("remove_pole_factor needs a strictly proper K (D = 0)")
    C2 = C + C @ A / pv
    D2 = D + C @ B / pv
    T, Ti, n1 = _split_mode(A, pole)
    Ab, Bb, Cb = Ti @ A @ T, Ti @ B, C2 @ T
    return control.ss(Ab[:n1, :n1], Bb[:n1], Cb[:, :n1], D2)


def identify_vanishing_pole(K1: control.StateSpace, K2: control.StateSpace, ratio: float, *,
                            tol: float = 0.35):
    """The pole of K1 that scales like 1/(ρ* − ρ): between K1 (back-off b) and K2 (back-off r·b).

    Parameters
    ----------
    K1, K2 : control.StateSpace
        Central controllers at back-offs b and ``ratio``·b (same order).
    ratio : float
        Ratio of the back-offs (e.g. 2); the vanishing pole of K2 is ≈ p/ratio.
    tol : float
        Accepted relative deviation of the observed ratio.

    Returns
    -------
    float or None
        The vanishing pole of K1 (rad/s), or None if no pole behaves so.
    """
    p1 = np.sort_complex(np.linalg.eigvals(np.asarray(K1.A, float)))
    p2 = np.linalg.eigvals(np.asarray(K2.A, float))
    best, best_err = None, np.inf
    for p in p1:
        if abs(p.imag) > 1e-9 * abs(p) or p.real >= 0:
            continue
        q = p2[np.argmin(np.abs(p2 - p / ratio))]
        err = abs((p / q).real / ratio - 1.0)
        if err < best_err:
            best, best_err = float(p.real), err
    return best if best_err < tol else None


def balance_controller(K: control.StateSpace) -> control.StateSpace:
    """Balanced realisation of a stable, minimal K.

    Two passes of (power-of-two diagonal scaling, square-root balancing): the raw
    controllers have a double pole at −ω1 beside a pole near −5·10³ ω0, and one pass leaves
    Gramians too ill-conditioned to trust.  Falls back on the diagonal scaling when a Gramian
    is numerically singular.
    """
    A, B, C, D = _mats(K)
    if A.shape[0] == 0:
        return K
    for _ in range(2):
        A, B, C = _diag_balance(A, B, C)
        A, B, C = _sqrt_balance(A, B, C)
    return control.ss(A, B, C, D)


def _mats(K):
    D = np.atleast_2d(np.asarray(K.D, float))
    if not np.size(K.A):
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), D
    return (np.atleast_2d(np.asarray(K.A, float)), np.atleast_2d(np.asarray(K.B, float)),
            np.atleast_2d(np.asarray(K.C, float)), D)


def _gramians(A, B, C):
    Wc = sla.solve_continuous_lyapunov(A, -B @ B.T)
    Wo = sla.solve_continuous_lyapunov(A.T, -C.T @ C)
    return 0.5 * (Wc + Wc.T), 0.5 * (Wo + Wo.T)


def _sqrt_balance(A, B, C):
    Wc, Wo = _gramians(A, B, C)
    try:
        Lc = sla.cholesky(Wc, lower=True)
        Lo = sla.cholesky(Wo, lower=True)
    except np.linalg.LinAlgError:
        return A, B, C
    U, s, Vt = np.linalg.svd(Lo.T @ Lc)
    if s[-1] <= 1e-14 * s[0]:
        return A, B, C
    S = np.diag(s ** -0.5)
    T = Lc @ Vt.T @ S
    Ti = S @ U.T @ Lo.T
    return Ti @ A @ T, Ti @ B, C @ T


def _diag_balance(A, B, C):
    """Power-of-two diagonal scaling equalising rows of [A B] and columns of [A; C]."""
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n], M[:n, n], M[n, :n] = A, B[:, 0], C[0]
    _, (sc, _) = sla.matrix_balance(M, permute=False, separate=True)
    t = sc[:n] / sc[n]
    return A * (t[None, :] / t[:, None]), B / t[:, None], C * t[None, :]


def hankel_singular_values(K: control.StateSpace) -> np.ndarray:
    """Hankel singular values of a stable K (descending), from its balanced realisation."""
    A, B, C, _ = _mats(balance_controller(K))
    if A.shape[0] == 0:
        return np.zeros(0)
    Wc, Wo = _gramians(A, B, C)
    ev = np.linalg.eigvals(Wc @ Wo)
    return np.sort(np.sqrt(np.abs(ev.real)))[::-1]


def minimal_realization(K: control.StateSpace, *, rtol: float = 1e-8):
    """Remove states whose Hankel singular value is below ``rtol`` · the largest.

    A state with negligible Hankel singular value is (numerically) uncontrollable or
    unobservable; balanced truncation of exactly those states changes K by at most
    2 Σ(dropped σ_i) in the H∞ norm.

    Parameters
    ----------
    K : control.StateSpace
        Stable SISO controller.
    rtol : float
        Relative threshold on the Hankel singular values.

    Returns
    -------
    (control.StateSpace, numpy.ndarray)
        The minimal (balanced) controller and all Hankel singular values.
    """
    if not np.size(K.A):
        return K, np.zeros(0)
    Kb = balance_controller(K)
    hsv = hankel_singular_values(Kb)
    r = int(np.sum(hsv > rtol * hsv[0]))
    if r == hsv.size:
        return K, hsv
    A, B, C, D = _mats(Kb)
    return control.ss(A[:r, :r], B[:r], C[:, :r], D), hsv
