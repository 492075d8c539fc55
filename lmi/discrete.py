"""Rigorous sampled-data tools in ball arithmetic: exact discretisation and Schur certificates.

The tools take matrices whose entries are *balls* (midpoint ± radius, python-flint's ``arb``)
and make statements about every point matrix inside:

* :func:`zoh_enclosure` — Φ = e^{A T}, Γ = ∫₀^T e^{A s} ds B for every (A, B) in the ball,
  from one exponential of the augmented matrix [[A, B], [0, 0]] T, whose exponential is
  [[Φ, Γ], [0, I]] (Van Loan, IEEE Trans. Autom. Control 23, 1978). Arb's matrix exponential
  (Taylor series with a rigorous remainder bound, scaling and squaring; Johansson, IEEE
  Trans. Computers 66, 2017) is inclusion-isotone, so the output balls contain the
  exponential of every member.
* :func:`schur_certificate` — a discrete Lyapunov (Stein) certificate: a float candidate
  P = Pᵀ from the midpoint, then P ≻ 0 and P − MᵀPM ≻ 0 proved for every M in the ball by a
  Cholesky factorisation in ball arithmetic whose pivots are all certainly positive. Every
  member is then Schur stable (spectral radius < 1), with the common quadratic Lyapunov
  function xᵀPx: the certificate also covers x_{k+1} = M_k x_k with M_k switching
  arbitrarily inside the ball.
* :func:`unstable_eigenvalue` — an eigenvalue enclosure of a (point) matrix lying wholly
  outside the closed unit disk: a rigorous proof of instability.

Everything here is generic (no control model); the caller builds the balls.
"""

from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

__all__ = ["interval_ball", "ball_matrix", "zoh_enclosure", "schur_certificate",
           "SchurCertificate", "unstable_eigenvalue", "ball_cholesky_positive",
           "working_precision", "spectral_radius_float", "real_modal_basis",
           "zoh_enclosure_with_derivatives", "schur_certificate_taylor"]


def _flint():
    try:
        import flint
    except ImportError as exc:  # pragma: no cover - python-flint is a core dependency
        raise ImportError("lmi.discrete needs python-flint (pip install python-flint)") from exc
    return flint


@contextmanager
def working_precision(bits: int):
    """Run a block with arb's working precision set to ``bits`` (restored afterwards)."""
    flint = _flint()
    if not isinstance(bits, int) or bits < 53:
        raise ValueError(f"`bits` must be an int >= 53, got {bits!r}")
    old = flint.ctx.prec
    flint.ctx.prec = bits
    try:
        yield
    finally:
        flint.ctx.prec = old


def interval_ball(lo, hi=None):
    """An arb ball containing the real interval [lo, hi] (a point if ``hi`` is None).

    Floats are exact binary numbers, so a point ball has radius 0.
    """
    flint = _flint()
    if hi is None:
        hi = lo
    a, b = float(lo), float(hi)
    if not (math.isfinite(a) and math.isfinite(b) and a <= b):
        raise ValueError(f"need finite lo <= hi, got lo={lo!r}, hi={hi!r}")
    if a == b:
        return flint.arb(a)
    m = 0.5 * (a + b)
    r = max(m - a, b - m)
    r = r * (1 + 2.0**-40) + 5e-324
    ball = flint.arb(m, r)
    while not (ball.contains(flint.arb(a)) and ball.contains(flint.arb(b))):
        r *= 2
        ball = flint.arb(m, r)
    return ball


def ball_matrix(entries):
    """An ``arb_mat`` from a 2-D array of floats and/or arb balls (floats are exact)."""
    flint = _flint()
    rows = [[e if isinstance(e, flint.arb) else flint.arb(float(e)) for e in row]
            for row in entries]
    return flint.arb_mat(rows)


def _arr(M):
    return np.array([[float(M[i, j].mid()) for j in range(M.ncols())]
                     for i in range(M.nrows())])


def zoh_enclosure(A, B, T: float):
    """Ball enclosures of Φ = e^{AT} and Γ = ∫₀^T e^{As} ds B for every (A, B) in the balls.

    Parameters
    ----------
    A : arb_mat (n × n) or array_like
    B : arb_mat (n × m) or array_like
    T : float
        Sample period (s), > 0 (exact as a binary float).

    Returns
    -------
    Phi : arb_mat (n × n)
    Gamma : arb_mat (n × m)
    """
    flint = _flint()
    if not (isinstance(T, (int, float)) and math.isfinite(T) and T > 0):
        raise ValueError(f"`T` must be a finite float > 0, got {T!r}")
    A = A if isinstance(A, flint.arb_mat) else ball_matrix(np.atleast_2d(A))
    B = B if isinstance(B, flint.arb_mat) else ball_matrix(np.atleast_2d(B))
    n, m = A.nrows(), B.ncols()
    if A.ncols() != n or B.nrows() != n:
        raise ValueError(f"`A` must be square and `B` have {n} rows, got A {A.nrows()}x"
                         f"{A.ncols()}, B {B.nrows()}x{B.ncols()}")
    Tb = flint.arb(float(T))
    aug = flint.arb_mat(n + m, n + m)
    for i in range(n):
        for j in range(n):
            aug[i, j] = A[i, j] * Tb
        for j in range(m):
            aug[i, n + j] = B[i, j] * Tb
    # exact power-of-two balancing D⁻¹ (aug) D of the midpoint: e^{D⁻¹XD} = D⁻¹ e^X D, and a
    # balanced matrix has a far smaller norm, so the series and squarings widen the balls less
    mid = _arr(aug)
    if np.all(np.isfinite(mid)) and n + m > 1:
        _, (dsc, _) = sla.matrix_balance(mid, permute=False, separate=True)
    else:
        dsc = np.ones(n + m)
    dd = [flint.arb(float(x)) for x in dsc]
    for i in range(n + m):
        for j in range(n + m):
            aug[i, j] = aug[i, j] * dd[j] / dd[i]
    E = aug.exp()
    for i in range(n + m):
        for j in range(n + m):
            E[i, j] = E[i, j] * dd[i] / dd[j]
    Phi = flint.arb_mat(n, n)
    Gam = flint.arb_mat(n, m)
    for i in range(n):
        for j in range(n):
            Phi[i, j] = E[i, j]
        for j in range(m):
            Gam[i, j] = E[i, n + j]
    return Phi, Gam


def _float_down(x) -> float:
    """A float ≤ every point of the arb ball x (its lower end rounded down)."""
    flint = _flint()
    lo = x.lower()
    v = float(lo.mid())
    while flint.arb(v) > lo or not flint.arb(v) <= lo:
        v = math.nextafter(v, -math.inf)
    return v


def ball_cholesky_positive(S) -> tuple[bool, float]:
    """True when every symmetric matrix within the lower triangle of the ball S is ≻ 0.

    A Cholesky factorisation in ball arithmetic on the lower triangle: each pivot ball of a
    member lies in the computed pivot ball, so all pivots certainly > 0 proves every member
    positive definite.

    Returns
    -------
    ok : bool
    min_pivot_lower : float
        Smallest lower bound of the pivots (−inf if a pivot could not be proved positive).
    """
    flint = _flint()
    n = S.nrows()
    L = [[None] * n for _ in range(n)]
    low = math.inf
    for j in range(n):
        acc = S[j, j]
        for k in range(j):
            acc = acc - L[j][k] * L[j][k]
        if not acc > 0:
            return False, -math.inf
        low = min(low, _float_down(acc.lower()))
        d = acc.sqrt()
        L[j][j] = d
        for i in range(j + 1, n):
            acc = S[i, j]
            for k in range(j):
                acc = acc - L[i][k] * L[j][k]
            L[i][j] = acc / d
    del flint
    return True, low


def spectral_radius_float(M: np.ndarray) -> float:
    """Float spectral radius (a diagnostic, not a proof)."""
    M = np.asarray(M, float)
    return float(np.max(np.abs(np.linalg.eigvals(M)))) if M.size else 0.0


@dataclass(frozen=True)
class SchurCertificate:
    """Result of :func:`schur_certificate`.

    Attributes
    ----------
    certified : bool
        True: P ≻ 0 and P − MᵀPM ≻ 0 for every M in the ball (proved in ball arithmetic).
    P : ndarray or None
        The Lyapunov matrix in the balanced coordinates (float, exact as binary numbers).
    scaling : ndarray or None
        The power-of-two diagonal D of the balanced coordinates (M' = D⁻¹ S⁻¹ M S D).
    transform : ndarray or None
        The similarity S used (None: identity).
    first_order_sizes : tuple of float
        :func:`schur_certificate_taylor` only: ‖w_k D_k‖_F per parameter in the
        certificate's coordinates (which parameter to split first).
    min_pivot : float
        Smallest certified pivot lower bound of P − M'ᵀPM' (−inf if not proved).
    reason : str
    """

    certified: bool
    P: np.ndarray | None
    scaling: np.ndarray | None
    min_pivot: float
    reason: str = ""
    transform: np.ndarray | None = None
    first_order_sizes: tuple = ()


def real_modal_basis(M_mid: np.ndarray, max_condition: float = 1e8) -> np.ndarray | None:
    """Real basis of (generalised) eigenvectors of a float matrix, or None if ill-conditioned.

    Columns: v for a real eigenvalue, (Re v, Im v) for a complex pair (v of unit norm); in
    these coordinates the matrix is nearly block-diagonal with normal blocks, which makes a ball Lyapunov test
    far less sensitive to correlated entries (a large feedback gain times a small ball).
    """
    w, V = np.linalg.eig(M_mid)
    cols = []
    used = np.zeros(w.size, bool)
    for i in np.argsort(-np.abs(w)):
        if used[i]:
            continue
        used[i] = True
        if abs(w[i].imag) <= 1e-12 * max(1.0, abs(w[i])):
            v = np.real(V[:, i])
            cols.append(v / np.linalg.norm(v))
        else:
            j = int(np.argmin(np.where(used, np.inf, np.abs(w - np.conj(w[i])))))
            used[j] = True
            # M Re v = a Re v − b Im v, M Im v = b Re v + a Im v: the block [[a, b], [−b, a]]
            # is normal when both columns get the same scale
            v = V[:, i] / np.linalg.norm(V[:, i])
            cols.extend([np.real(v), np.imag(v)])
    if len(cols) != M_mid.shape[0]:
        return None
    S = np.column_stack(cols)
    if not np.all(np.isfinite(S)) or np.linalg.cond(S) > max_condition:
        return None
    return S


def _balance(M_mid):
    if M_mid.shape[0] == 0:
        return np.ones(0)
    _, (d, _) = sla.matrix_balance(M_mid, permute=False, separate=True)
    return np.asarray(d, float)                      # powers of two


def schur_certificate(M, P=None, *, scaling=None, transform=None,
                      prec: int = 128) -> SchurCertificate:
    """Prove every matrix in the ball M Schur stable with one quadratic Lyapunov function.

    Parameters
    ----------
    M : arb_mat (n × n) or array_like
        The ball of matrices (e.g. a discretised loop over a parameter box).
    P : array_like, optional
        Candidate in the balanced coordinates; default: the solution of the Stein equation
        P − M₀ᵀ P M₀ = I at the balanced midpoint M₀ (float).
    scaling : array_like, optional
        Powers of two D (balanced coordinates M' = D⁻¹ M D, applied exactly); default from
        the midpoint (``scipy.linalg.matrix_balance``).
    transform : array_like or "modal" or None
        A float similarity S applied first, M ↦ S⁻¹ M S with S⁻¹ enclosed in ball
        arithmetic (a similarity keeps every member's eigenvalues, so the certificate
        still proves the members Schur stable); "modal": :func:`real_modal_basis` of the
        midpoint (identity if ill-conditioned).
    prec : int
        Working precision (bits) of the ball arithmetic.

    Returns
    -------
    SchurCertificate
    """
    flint = _flint()
    with working_precision(prec):
        M = M if isinstance(M, flint.arb_mat) else ball_matrix(np.atleast_2d(M))
        n = M.nrows()
        if M.ncols() != n:
            raise ValueError(f"`M` must be square, got {n}x{M.ncols()}")
        M_mid = _arr(M)
        if not np.all(np.isfinite(M_mid)):
            return SchurCertificate(False, None, None, -math.inf, "non-finite enclosure")
        if isinstance(transform, str):
            if transform != "modal":
                raise ValueError(f"`transform` must be an array, 'modal' or None, got "
                                 f"{transform!r}")
            transform = real_modal_basis(M_mid)
        if transform is not None:
            S = np.asarray(transform, float)
            if S.shape != (n, n):
                raise ValueError(f"`transform` must be {n}x{n}")
            Sb = ball_matrix(S)
            try:
                Sinv = Sb.inv()
            except (ZeroDivisionError, ValueError):
                return SchurCertificate(False, None, None, -math.inf,
                                        "transform not provably invertible")
            M = Sinv * M * Sb
            M_mid = _arr(M)
        d = _balance(M_mid) if scaling is None else np.asarray(scaling, float)
        if d.shape != (n,) or np.any(~(d > 0)):
            raise ValueError(f"`scaling` must be {n} positive numbers")
        Mb = flint.arb_mat(n, n)
        for i in range(n):
            for j in range(n):
                Mb[i, j] = M[i, j] * flint.arb(float(d[j])) / flint.arb(float(d[i]))
        Mb_mid = M_mid * d[None, :] / d[:, None]
        if P is None:
            if spectral_radius_float(Mb_mid) >= 1.0:
                return SchurCertificate(False, None, d, -math.inf,
                                        "midpoint not Schur stable (float)")
            try:
                P = sla.solve_discrete_lyapunov(Mb_mid.T, np.eye(n))
            except (np.linalg.LinAlgError, ValueError) as exc:
                return SchurCertificate(False, None, d, -math.inf, f"Stein solve failed: {exc}")
        P = np.asarray(P, float)
        P = 0.5 * (P + P.T)
        if not np.all(np.isfinite(P)):
            return SchurCertificate(False, None, d, -math.inf, "non-finite Lyapunov candidate")
        Pb = ball_matrix(P)
        ok_p, _ = ball_cholesky_positive(Pb)
        if not ok_p:
            return SchurCertificate(False, P, d, -math.inf, "P not proved positive definite")
        S = Pb - Mb.transpose() * Pb * Mb
        ok, low = ball_cholesky_positive(S)
        if not ok:
            return SchurCertificate(False, P, d, -math.inf,
                                    "P - M'PM not proved positive definite on the whole ball",
                                    transform)
        return SchurCertificate(True, P, d, low, "", transform)


def unstable_eigenvalue(M, *, prec: int = 128):
    """An eigenvalue of the (point or narrow-ball) matrix M proved to lie outside the unit disk.

    Parameters
    ----------
    M : arb_mat or array_like
    prec : int

    Returns
    -------
    dict or None
        ``{"eigenvalue": complex (midpoint), "radius": float (enclosure radius),
        "modulus_lower": float}`` with ``modulus_lower`` > 1 a certified lower bound of |λ|,
        or None when no eigenvalue could be proved outside (a stable matrix, or enclosures
        too wide).
    """
    flint = _flint()
    with working_precision(prec):
        M = M if isinstance(M, flint.arb_mat) else ball_matrix(np.atleast_2d(M))
        A = flint.acb_mat(M)
        try:
            eig = A.eig()
        except (ValueError, ArithmeticError):
            try:
                eig = A.eig(multiple=True)
            except (ValueError, ArithmeticError):
                return None
        best = None
        for lam in eig:
            lo = abs(lam)
            low = lo.lower()
            if low > 1:
                v = _float_down(low)
                if best is None or v > best["modulus_lower"]:
                    best = {"eigenvalue": complex(float(lam.real.mid()), float(lam.imag.mid())),
                            "radius": float(max(lam.real.rad(), lam.imag.rad())),
                            "modulus_lower": v}
        return best


def zoh_enclosure_with_derivatives(A, B, T: float, dA: list, dB: list):
    """Enclosures of Φ, Γ and of their derivatives along directions (dA_k, dB_k).

    For X = [[A, B], [0, 0]] T and X_k = [[dA_k, dB_k], [0, 0]] T the block matrix
    [[X, X_1, …, X_K], [0, X, 0, …], …, [0, …, X]] has the exponential
    [[e^X, L(X, X_1), …, L(X, X_K)], …] with L the Fréchet derivative of the exponential
    (Van Loan 1978; Najfeld & Havel, Adv. Appl. Math. 16, 1995). With A, B balls over a
    parameter box and A, B affine in the parameters (dA_k, dB_k exact), the k-th block
    encloses ∂[Φ, Γ]/∂p_k at every point of the box.

    Returns
    -------
    Phi, Gamma : arb_mat
    dPhi, dGamma : list of arb_mat
    """
    flint = _flint()
    A = A if isinstance(A, flint.arb_mat) else ball_matrix(np.atleast_2d(A))
    B = B if isinstance(B, flint.arb_mat) else ball_matrix(np.atleast_2d(B))
    n, m = A.nrows(), B.ncols()
    K = len(dA)
    q = n + m
    N = q * (K + 1)
    Tb = flint.arb(float(T))
    big = flint.arb_mat(N, N)

    def put(r0, c0, MA, MB):
        for i in range(n):
            for j in range(n):
                big[r0 + i, c0 + j] = (MA[i, j] if isinstance(MA, flint.arb_mat)
                                       else flint.arb(float(MA[i][j]))) * Tb
            for j in range(m):
                big[r0 + i, c0 + n + j] = (MB[i, j] if isinstance(MB, flint.arb_mat)
                                           else flint.arb(float(MB[i][j]))) * Tb

    for b in range(K + 1):
        put(b * q, b * q, A, B)
    for k in range(K):
        put(0, (k + 1) * q, dA[k], dB[k])
    mid = _arr(big)
    if np.all(np.isfinite(mid)):
        _, (dsc, _) = sla.matrix_balance(mid, permute=False, separate=True)
    else:
        dsc = np.ones(N)
    dd = [flint.arb(float(x)) for x in dsc]
    for i in range(N):
        for j in range(N):
            if not big[i, j].is_zero():
                big[i, j] = big[i, j] * dd[j] / dd[i]
    E = big.exp()
    for i in range(N):
        for j in range(N):
            E[i, j] = E[i, j] * dd[i] / dd[j]

    def block(c0):
        P_ = flint.arb_mat(n, n)
        G_ = flint.arb_mat(n, m)
        for i in range(n):
            for j in range(n):
                P_[i, j] = E[i, c0 + j]
            for j in range(m):
                G_[i, j] = E[i, c0 + n + j]
        return P_, G_

    Phi, Gam = block(0)
    ders = [block((k + 1) * q) for k in range(K)]
    return Phi, Gam, [d_[0] for d_ in ders], [d_[1] for d_ in ders]


def _robust_candidate(V_list):
    """P with I ⪯ P ⪯ tI, P − VᵀPV ⪰ I at every V (float SDP, Clarabel), t minimal; or None."""
    import cvxpy as cp

    from lmi._solver import solve

    n = V_list[0].shape[0]
    P = cp.Variable((n, n), symmetric=True)
    t = cp.Variable()
    I = np.eye(n)
    cons = [P >> I, P << t * I]
    for V in V_list:
        Z = P - V.T @ P @ V
        cons.append(0.5 * (Z + Z.T) >> I)
    prob = cp.Problem(cp.Minimize(t), cons)
    status, _, _ = solve(prob, None)
    if status not in ("optimal", "optimal_inaccurate") or P.value is None:
        return None
    return np.asarray(P.value, float)


def schur_certificate_taylor(M0, derivatives, half_widths, *, P=None, transform="modal",
                             scaling=None, prec: int = 128,
                             robust_fallback: bool = True) -> SchurCertificate:
    """Schur certificate for a parameter box from a first-order Taylor model of M(p).

    By the mean value theorem, entry by entry, every member is
    M(p) = M0 + Σ_k δ_k D_k with |δ_k| ≤ w_k and D_k inside the enclosure of ∂M/∂p_k over
    the box. Then

        P − MᵀPM = (P − M0ᵀPM0) − Σ_k δ_k (M0ᵀ P D_k + D_kᵀ P M0) − EᵀPE,  E = Σ_k δ_k D_k,

    and each term is enclosed in ball arithmetic with the correlations *inside* D_k kept
    (a large feedback row times a small uncertain column stays one small matrix), which an
    entrywise ball of M loses. The part affine in δ with the midpoints of D_k is checked at
    the 2^K vertices of the δ-box (an affine matrix function is ≻ 0 on a box iff at its
    vertices), the rest (D_k minus its midpoint, and EᵀPE) enters as a ball; a Cholesky
    with certainly positive pivots at every vertex proves P − MᵀPM ≻ 0 on the whole box.

    Parameters
    ----------
    M0 : arb_mat
        Enclosure of M at the box centre.
    derivatives : list of arb_mat or (arb_mat, list of (arb_mat, arb_mat))
        Enclosures of ∂M/∂p_k over the box, either as one matrix or as F + Σ u vᵀ
        (u: n × 1, v: 1 × n balls): a structured form whose rank-one products are formed
        after the similarity, so their correlations survive.
    half_widths : list of float
        w_k ≥ 0: the box is p0 ± w.
    P : array_like, optional
        Candidate (in the transformed, balanced coordinates); default: Stein at the centre,
        then (``robust_fallback``) a float SDP over the 2^K first-order vertices.
    transform : "modal", array or None
        Similarity applied first (see :func:`schur_certificate`).
    scaling : array_like, optional
        Powers of two of the balancing after the similarity (default: from the centre).
    prec : int
    robust_fallback : bool
        Try the vertex SDP candidate when the Stein candidate fails.

    Returns
    -------
    SchurCertificate
    """
    flint = _flint()
    if len(derivatives) != len(half_widths):
        raise ValueError("`derivatives` and `half_widths` must have the same length")
    with working_precision(prec):
        n = M0.nrows()
        M0_mid = _arr(M0)
        if not np.all(np.isfinite(M0_mid)):
            return SchurCertificate(False, None, None, -math.inf, "non-finite enclosure")
        S = real_modal_basis(M0_mid) if isinstance(transform, str) else transform
        Sd = np.eye(n) if S is None else np.asarray(S, float)
        Sb = ball_matrix(Sd)
        try:
            Sinv = Sb.inv()
        except (ZeroDivisionError, ValueError):
            return SchurCertificate(False, None, None, -math.inf,
                                    "transform not provably invertible")
        M0t = Sinv * M0 * Sb

        def tr(term):
            # F + Σ u vᵀ: the rank-one products are formed *after* the similarity, so the
            # cancellation inside v S (a large feedback row against the modal basis) is kept
            if isinstance(term, flint.arb_mat):
                return Sinv * term * Sb
            F, pairs = term
            out = Sinv * F * Sb
            for u, v in pairs:
                out = out + (Sinv * u) * (v * Sb)
            return out

        Dt = [tr(D) for D in derivatives]
        m_mid = _arr(M0t)
        d = _balance(m_mid) if scaling is None else np.asarray(scaling, float)
        db = [flint.arb(float(x)) for x in d]

        def bal(X):
            Y = flint.arb_mat(n, n)
            for i in range(n):
                for j in range(n):
                    Y[i, j] = X[i, j] * db[j] / db[i]
            return Y

        M0t = bal(M0t)
        Dt = [bal(D) for D in Dt]
        sizes = tuple(float(w) * float(np.linalg.norm(_arr(D))) for w, D in
                      zip(half_widths, Dt))
        m_mid = _arr(M0t)
        if spectral_radius_float(m_mid) >= 1.0:
            return SchurCertificate(False, None, d, -math.inf, "midpoint not Schur stable (float)",
                                    Sd, sizes)
        deltas = [flint.arb(0, float(w)) if w > 0 else flint.arb(0) for w in half_widths]
        E = flint.arb_mat(n, n)
        for dl, D in zip(deltas, Dt):
            E = E + D * dl

        def check(Pc):
            Pc = 0.5 * (Pc + Pc.T)
            if not np.all(np.isfinite(Pc)):
                return None
            Pb = ball_matrix(Pc)
            if not ball_cholesky_positive(Pb)[0]:
                return None
            # P − MᵀPM = A(δ) + X with A(δ) = S0 − Σ δ_k Sym_k(mid D_k) affine in δ and
            # X = −Σ δ_k Sym_k(D_k − mid D_k) − EᵀPE in a ball independent of δ: for each X
            # the affine A(δ) + X is ≻ 0 on the box iff at its 2^K vertices
            MtP = M0t.transpose() * Pb
            X = -(E.transpose() * Pb * E)
            sym_mid = []
            for dl, D in zip(deltas, Dt):
                Dm = ball_matrix(_arr(D))
                Y = MtP * (D - Dm)
                X = X - (Y + Y.transpose()) * dl
                Ym = MtP * Dm
                sym_mid.append(Ym + Ym.transpose())
            S0 = Pb - MtP * M0t + X
            low = math.inf
            import itertools
            for signs in itertools.product((-1, 1), repeat=len(sym_mid)):
                Z = S0
                for sg, Sm, w in zip(signs, sym_mid, half_widths):
                    if w > 0:
                        Z = Z - Sm * flint.arb(sg * float(w))
                ok, lo_ = ball_cholesky_positive(Z)
                if not ok:
                    return None
                low = min(low, lo_)
            return Pc, low

        cands = []
        if P is not None:
            cands.append(np.asarray(P, float))
        else:
            try:
                cands.append(sla.solve_discrete_lyapunov(m_mid.T, np.eye(n)))
            except (np.linalg.LinAlgError, ValueError):
                pass
        for i, Pc in enumerate(cands):
            res = check(Pc)
            if res is not None:
                return SchurCertificate(True, res[0], d, res[1], "", Sd, sizes)
        if P is None and robust_fallback and any(w > 0 for w in half_widths):
            D_mid = [_arr(D) for D in Dt]
            verts = []
            import itertools
            for signs in itertools.product((-1.0, 1.0), repeat=len(D_mid)):
                V = m_mid.copy()
                for sg, Dm, w in zip(signs, D_mid, half_widths):
                    V = V + sg * w * Dm
                verts.append(V)
            Pc = _robust_candidate(verts)
            if Pc is not None:
                res = check(Pc)
                if res is not None:
                    return SchurCertificate(True, res[0], d, res[1], "", Sd, sizes)
        return SchurCertificate(False, cands[0] if cands else None, d, -math.inf,
                                "P - MᵀPM not proved positive definite on the whole box", Sd,
                                sizes)
