"""Exact (power-of-two) scalings used to condition the SDP data.

Every scaling here multiplies by powers of two only, so the scaled data are exactly
equivalent to the original in floating point (barring overflow/underflow) and certificates
carry over without rounding.
"""

from __future__ import annotations

import numpy as np


def pow2(x: float) -> float:
    """The power of two nearest to ``x > 0`` (in the log sense)."""
    if not (np.isfinite(x) and x > 0):
        return 1.0
    return float(2.0 ** int(np.round(np.log2(x))))


def pow4(x: float) -> float:
    """The power of four nearest to ``x > 0`` (so that its square root is a power of two)."""
    if not (np.isfinite(x) and x > 0):
        return 1.0
    return float(4.0 ** int(np.round(np.log2(x) / 2)))


def balance_states(A, B, C, *, iters: int = 60) -> np.ndarray:
    """Exponents ``e`` of a state scaling ``T = diag(2**e)`` balancing ``[[A, B], [C, 0]]``.

    With ``x = T x_s``: ``A_s = T^-1 A T``, ``B_s = T^-1 B``, ``C_s = C T``.  Osborne-type
    iteration equalising, for every state, the 2-norm of its row (in ``[A, B]``, off the
    diagonal) and of its column (in ``[A; C]``, off the diagonal).
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    C = np.asarray(C, dtype=float)
    n = A.shape[0]
    e = np.zeros(n, dtype=int)
    if n == 0:
        return e
    As, Bs, Cs = A.copy(), B.copy(), C.copy()
    for _ in range(iters):
        changed = False
        for i in range(n):
            row = np.concatenate([np.delete(As[i, :], i), Bs[i, :]])
            col = np.concatenate([np.delete(As[:, i], i), Cs[:, i]])
            r = np.linalg.norm(row)
            c = np.linalg.norm(col)
            if r == 0 or c == 0:
                continue
            k = int(np.round(0.5 * np.log2(r / c)))
            if k != 0:
                changed = True
                e[i] += k
                f = 2.0 ** k
                As[i, :] /= f
                As[:, i] *= f
                Bs[i, :] /= f
                Cs[:, i] *= f
        if not changed:
            break
    return e


def apply_state_scaling(e, A, B, C):
    """``(T^-1 A T, T^-1 B, C T)`` for ``T = diag(2**e)`` (exact)."""
    e = np.asarray(e, dtype=int)
    A = np.ldexp(np.asarray(A, dtype=float), e[None, :] - e[:, None])
    B = np.ldexp(np.asarray(B, dtype=float), -e[:, None] + np.zeros((1, np.shape(B)[1]), int))
    C = np.ldexp(np.asarray(C, dtype=float), e[None, :] + np.zeros((np.shape(C)[0], 1), int))
    return A, B, C


def characteristic_frequency(A) -> float:
    """A frequency scale for ``A``: geometric mean of the extreme non-negligible |eigenvalues|.

    Falls back on the norm of ``A`` when all eigenvalues are (near) zero.
    """
    A = np.asarray(A, dtype=float)
    if A.size == 0:
        return 1.0
    lam = np.abs(np.linalg.eigvals(A))
    nrm = max(np.linalg.norm(A, 2), np.finfo(float).tiny)
    big = lam[lam > 1e-6 * nrm]
    if big.size == 0:
        return float(nrm)
    return float(np.sqrt(big.min() * big.max()))


def balanced_transform(A, B, C):
    """Balanced-realisation transform ``(T, T^-1)`` of a stable system, or ``None``.

    With ``x = T x_b`` the controllability and observability Gramians of
    ``(T^-1 A T, T^-1 B, C T)`` are equal and diagonal (square-root algorithm).  Used as a
    second attempt when strongly non-normal coordinates make the SDP fail; unlike the
    power-of-two scalings it is not exact, which is harmless because certificates are
    always re-checked on the original data.
    """
    import scipy.linalg as sl
    A = np.asarray(A, dtype=float)
    try:
        Wc = sl.solve_continuous_lyapunov(A, -np.asarray(B) @ np.asarray(B).T)
        Wo = sl.solve_continuous_lyapunov(A.T, -np.asarray(C).T @ np.asarray(C))
        Lc = sl.cholesky(0.5 * (Wc + Wc.T), lower=True)
        Lo = sl.cholesky(0.5 * (Wo + Wo.T), lower=True)
        U, sv, Vt = np.linalg.svd(Lo.T @ Lc)
    except (np.linalg.LinAlgError, ValueError, sl.LinAlgError):
        return None
    if sv.size == 0 or sv[-1] <= 1e-12 * sv[0]:
        return None
    r = 1.0 / np.sqrt(sv)
    T = (Lc @ Vt.T) * r[None, :]
    Tinv = (r[:, None] * U.T) @ Lo.T
    if not (np.all(np.isfinite(T)) and np.all(np.isfinite(Tinv))):
        return None
    return T, Tinv
