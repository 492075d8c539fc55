"""H∞ and H2 norms of stable continuous-time systems, with LMI certificates.

* :func:`hinf_norm_hamiltonian` — Bruinsma–Steinbuch iteration on the Hamiltonian
  (imaginary-axis eigenvalues mark frequencies where γ is a singular value), quadratically
  convergent; an independent cross-check of the LMI value.
* :func:`hinf_norm` with ``method="lmi"`` — bounded real lemma (BRL): A Hurwitz and
  ``||G||∞ < γ`` iff there is ``P > 0`` with
  ``[[A'P + PA, PB, C'], [B'P, -γI, D'], [C, D, -γI]] < 0``; γ is minimised directly.
* :func:`h2_norm` — ``||G||₂² = tr(C W Cᵀ)``, ``A W + W Aᵀ + B Bᵀ = 0`` (``"gramian"``), or
  the LMI ``[[AX + XAᵀ, B], [Bᵀ, -I]] < 0``, ``[[Z, CX], [XCᵀ, X]] > 0``, ``tr Z < ν``
  (``"lmi"``).

The LMI routines scale the data exactly (power-of-two state balancing, frequency scaling
and output scaling) before the SDP, then map the solution back and re-check it on the
original data (see :mod:`lmi.certificate`).
"""

from __future__ import annotations

import time
import types
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any, Mapping

import control
import cvxpy as cp
import numpy as np
import scipy.linalg

from . import _scaling
from .bisection import bisect_boundary
from .certificate import DEFAULT_MARGIN, Certificate, LmiConstraint, make_certificate
from .plant import as_statespace
from ._solver import solve as _solve

__all__ = ["NormResult", "hinf_norm", "hinf_norm_hamiltonian", "h2_norm", "is_hurwitz",
           "brl_certificate", "h2_certificate"]

#: Strictness used inside the SDP (scaled data are O(1)).
SDP_STRICTNESS = 1e-9


@dataclass(frozen=True, eq=False)
class NormResult:
    """A computed system norm.

    Attributes
    ----------
    value : float or None
        The norm.  For the LMI methods: the certified upper bound, and ``None`` whenever the
        status is not ``"certified"`` (an uncertified number is never reported as a value;
        see ``estimate``).  For the direct methods: the computed norm.
    status : str
        ``"computed"`` for the direct methods (Hamiltonian, Gramian); for LMI methods the
        certificate status (``"certified"``, ``"not_certified"``, ``"solver_failed"``,
        ``"infeasible"``).
    method : str
        ``"hamiltonian"``, ``"gramian"`` or ``"lmi"``.
    certificate : Certificate or None
        LMI certificate (``None`` for direct methods).
    bounds : tuple of float
        ``(lower, upper)``.  Hamiltonian: ``lower`` is ``σ̄(G(jω))`` at the peak frequency
        found (a lower bound up to float64 evaluation error), ``upper`` the level at which
        the last Hamiltonian had no imaginary eigenvalue (a float estimate).  H∞ LMI:
        ``(Hamiltonian lower bound, certified bound)``.  H2: ``(Gramian value, certified
        bound)``.  ``nan`` where unknown.
    peak_frequency : float or None
        Frequency (rad/s) where the peak gain was found (Hamiltonian method).
    info : Mapping[str, Any]
        Timing and scaling details; ``info["reason"]`` says why a result is not certified.
    estimate : float or None
        Best float64 estimate of the norm, *not verified* (LMI methods: the Hamiltonian or
        Gramian value; direct methods: the value itself).
    rel_gap : float
        Achieved tightness of a certified bound: ``value / estimate - 1`` (``nan`` when not
        certified).  The requested ``rtol`` is a target; this field is what was reached.
    """

    value: float | None
    status: str
    method: str
    certificate: Certificate | None = None
    bounds: tuple = (float("nan"), float("nan"))
    peak_frequency: float | None = None
    info: Mapping[str, Any] = field(default_factory=dict)
    estimate: float | None = None
    rel_gap: float = float("nan")

    @property
    def certified(self) -> bool:
        """True iff an LMI certificate was verified."""
        return self.status == "certified"


#: Largest magnitude accepted for a state-space entry (products of two entries stay finite).
MAX_ABS_ENTRY = 1e100

#: Numerical failures of float64 linear algebra, reported as a status, never raised.
_NUMERIC_ERRORS = (np.linalg.LinAlgError, scipy.linalg.LinAlgError, ArithmeticError,
                   FloatingPointError)


def _ss_data(sys, name="sys"):
    """``(A, B, C, D)`` as float arrays, after checking that every entry is finite."""
    if isinstance(sys, control.TransferFunction):
        for i in range(sys.noutputs):
            for j in range(sys.ninputs):
                for what, poly in (("numerator", sys.num[i][j]), ("denominator", sys.den[i][j])):
                    if not np.all(np.isfinite(np.asarray(poly, dtype=float))):
                        raise ValueError(f"`{name}` has a non-finite {what} coefficient "
                                         f"(NaN or inf) in entry ({i}, {j}); coefficients "
                                         "must be finite")
    S = as_statespace(sys, name)
    mats = tuple(np.array(m, dtype=float) for m in (S.A, S.B, S.C, S.D))
    for label, M in zip("ABCD", mats):
        if not np.all(np.isfinite(M)):
            raise ValueError(f"`{name}` has non-finite entries (NaN or inf) in {label}; "
                             "state-space entries must be finite")
        big = float(np.max(np.abs(M))) if M.size else 0.0
        if big > MAX_ABS_ENTRY:
            raise ValueError(f"`{name}`: entries of {label} must have magnitude <= "
                             f"{MAX_ABS_ENTRY:g}, got {big:.3g}")
    return mats


def _constant_gain(A, B, C):
    """Whether the transfer function is the constant ``D`` (no state, or ``B = 0`` or ``C = 0``)."""
    return A.shape[0] == 0 or not np.any(B) or not np.any(C)


def is_hurwitz(A, *, rtol: float = 64 * np.finfo(float).eps) -> bool:
    """Whether all eigenvalues of ``A`` have real part ``< -rtol * ||A_bal||₁``.

    ``A_bal`` is ``A`` after exact power-of-two balancing.

    The default threshold is the size of float64 eigenvalue errors of a normal matrix; a
    real part closer to zero than that is treated as not stable.
    """
    A = np.asarray(A, dtype=float)
    if A.size == 0:
        return True
    if not np.all(np.isfinite(A)):
        return False
    A = scipy.linalg.matrix_balance(A, permute=False)[0]  # exact power-of-two similarity
    lam = np.linalg.eigvals(A)
    return bool(np.max(lam.real) < -rtol * np.linalg.norm(A, 1))


def _stability_margin(A):
    """``(max Re λ, max (Re λ + error bound))`` of ``A`` after exact balancing.

    The error bound of each eigenvalue is ``κ_i · 8 n ε ||A_bal||_F`` with ``κ_i`` its
    condition number (``‖x‖‖y‖ / |yᴴx|`` from right and left eigenvectors), the first-order
    perturbation bound for a backward-stable eigensolver (Wilkinson).  A defective or
    nearly defective eigenvalue has a huge ``κ_i`` and so never counts as proven stable.
    """
    with np.errstate(invalid="ignore"):
        Ab = scipy.linalg.matrix_balance(A, permute=False)[0]
    w, vl, vr = scipy.linalg.eig(Ab, left=True, right=True)
    num = np.linalg.norm(vl, axis=0) * np.linalg.norm(vr, axis=0)
    den = np.abs(np.sum(np.conj(vl) * vr, axis=0))
    with np.errstate(divide="ignore", invalid="ignore"):
        kappa = np.where(den > 0, num / den, np.inf)
    err = kappa * 8 * Ab.shape[0] * np.finfo(float).eps * np.linalg.norm(Ab, "fro")
    return float(np.max(w.real)), float(np.max(w.real + err))


def _charpoly_integer(M):
    """Coefficients (highest first) of ``det(xI - M)`` for an integer matrix (Berkowitz's
    division-free algorithm, exact in Python integers)."""
    n = len(M)
    if n == 0:
        return [1]
    C = [1, -M[0][0]]
    for r in range(1, n):
        R = M[r][:r]
        v = [M[i][r] for i in range(r)]
        T = [1, -M[r][r]]
        for k in range(r):
            T.append(-sum(R[i] * v[i] for i in range(r)))
            if k < r - 1:
                v = [sum(M[i][j] * v[j] for j in range(r)) for i in range(r)]
        C = [sum(T[i - j] * C[j] for j in range(min(i, r) + 1)) for i in range(r + 2)]
    return C


def _exact_hurwitz(A, *, max_order=30):
    """Exact stability test of the float matrix ``A``: ``True`` (Hurwitz), ``False``
    (an eigenvalue with Re ≥ 0) or ``None`` (order above ``max_order``).

    ``2^s A`` is an integer matrix for a suitable ``s`` (floats are dyadic), its
    characteristic polynomial is computed exactly (Berkowitz) and its roots, ``2^s`` times
    the eigenvalues of ``A``, are counted by the Routh array (:mod:`lmi.exact`): ``A`` is
    Hurwitz iff the array has no zero and no sign change in its first column.
    """
    from .exact import routh_unstable_count
    n = A.shape[0]
    if n > max_order:
        return None
    fr = [[Fraction(float(x)) for x in row] for row in A]
    den = 1
    for row in fr:
        for x in row:
            den = max(den, x.denominator)  # denominators are powers of two
    M = [[int(x * den) for x in row] for row in fr]
    count = routh_unstable_count(_charpoly_integer(M))
    return count == 0


def _require_stable(A, what="sys"):
    """Raise ``ValueError`` unless ``A`` is Hurwitz beyond doubt.

    Accepted when every eigenvalue lies left of the imaginary axis by more than its float64
    error bound (:func:`_stability_margin`), or, failing that, when the exact Routh test of
    the characteristic polynomial proves it (:func:`_exact_hurwitz`, orders up to 30).
    Anything else is refused: an unstable system never gets a finite norm.
    """
    if A.shape[0] == 0:
        return
    try:
        worst, worst_bound = _stability_margin(A)
    except _NUMERIC_ERRORS as err:
        raise ValueError(f"`{what}`: the eigenvalues of A could not be computed ({err}); "
                         "stability cannot be established") from None
    if worst_bound < 0:
        return
    exact = _exact_hurwitz(A)
    if exact:
        return
    if worst >= 0:
        raise ValueError(f"`{what}` must be asymptotically stable (A Hurwitz); max Re(eig) = "
                         f"{worst:.3g}: its H∞/H2 norm is not finite")
    if exact is False:
        raise ValueError(f"`{what}` must be asymptotically stable (A Hurwitz): the exact Routh "
                         "test of its characteristic polynomial finds an eigenvalue with "
                         f"Re >= 0 (float64 max Re(eig) = {worst:.3g} is wrong)")
    raise ValueError(f"`{what}` must be asymptotically stable (A Hurwitz); max Re(eig) = "
                     f"{worst:.3g} is within its float64 error bound ({worst_bound - worst:.3g})"
                     f" of the imaginary axis, and the order {A.shape[0]} is above 30 for the "
                     "exact Routh test, so stability cannot be established")


def _sigma_max(A, B, C, D, w):
    n = A.shape[0]
    if n == 0:
        G = D.astype(complex)
    else:
        G = C @ np.linalg.solve(1j * w * np.eye(n) - A, B) + D
    return float(np.linalg.svd(G, compute_uv=False)[0]) if G.size else 0.0


def _check_rtol(rtol, name="rtol"):
    if isinstance(rtol, bool) or not isinstance(rtol, (int, float, np.floating)):
        raise TypeError(f"`{name}` must be a float, got {type(rtol).__name__}")
    if not (1e-15 <= rtol < 1):
        raise ValueError(f"`{name}` must be in [1e-15, 1), got {rtol}")


def _sigma_max_mp(A, B, C, D, w, *, dps=34, max_order=30):
    """``σ̄(G(jω))`` evaluated in ``dps``-digit arithmetic (mpmath) from the exact float
    data, rounded to float; ``None`` for orders above ``max_order`` or on failure."""
    n = A.shape[0]
    if n > max_order:
        return None
    import mpmath
    try:
        with mpmath.workdps(dps):
            M = mpmath.matrix(n, n)
            for i in range(n):
                for j in range(n):
                    M[i, j] = -mpmath.mpf(float(A[i, j]))
                M[i, i] += mpmath.mpc(0, float(w))
            G = mpmath.matrix(C.tolist()) * mpmath.inverse(M) * mpmath.matrix(B.tolist())
            G = G + mpmath.matrix(D.tolist())
            p, m = G.rows, G.cols
            H = G * G.H if p <= m else G.H * G
            ev = mpmath.eighe(H, eigvals_only=True) if H.rows > 1 else [H[0, 0]]
            top = max(mpmath.re(v) for v in ev)
            return float(mpmath.sqrt(top)) if top > 0 else 0.0
    except (ZeroDivisionError, ValueError, ArithmeticError, IndexError):
        return None


def _evaluation_condition(A, B, C, w, s):
    """``cond(jωI - A) ‖C‖ ‖(jωI - A)⁻¹‖ ‖B‖ / σ̄``: error amplification of the float64
    gain at ``ω`` (the solve's forward error times the cancellation in ``C x``)."""
    try:
        n = A.shape[0]
        M = 1j * w * np.eye(n) - A
        R = np.linalg.inv(M)
        nR = np.linalg.norm(R, 2)
        return float(np.linalg.norm(M, 2) * nR * np.linalg.norm(C, 2) * nR
                     * np.linalg.norm(B, 2) / max(s, np.finfo(float).tiny))
    except _NUMERIC_ERRORS:
        return float("inf")


def _golden_mp(A, B, C, D, w, s, *, kappa, iters=110):
    """Golden-section maximisation of the 34-digit ``σ̄(G(jω))`` on ``[w(1-δ), w(1+δ)]``
    (``[0, δ]`` if ``w = 0``), ``δ = min(1/2, 30 sqrt(κ ε))``: a float64 gain with relative
    error ``κ ε`` misplaces a peak by about ``sqrt(κ ε)`` of its width.  Returns ``(ω, σ̄)``
    of the best point evaluated."""
    d = float(min(0.5, max(1e-9, 30 * np.sqrt(kappa * np.finfo(float).eps))))
    a, b = (w * (1 - d), w * (1 + d)) if w > 0 else (0.0, d)
    g = (np.sqrt(5) - 1) / 2
    best = (w, s)
    x1, x2 = b - g * (b - a), a + g * (b - a)
    f1, f2 = _sigma_max_mp(A, B, C, D, x1), _sigma_max_mp(A, B, C, D, x2)
    if f1 is None or f2 is None:
        return best
    for _ in range(iters):
        if f1 > f2:
            b, x2, f2 = x2, x1, f1
            x1 = b - g * (b - a)
            f1 = _sigma_max_mp(A, B, C, D, x1)
        else:
            a, x1, f1 = x1, x2, f2
            x2 = a + g * (b - a)
            f2 = _sigma_max_mp(A, B, C, D, x2)
        if f1 is None or f2 is None:
            break
        for x, f in ((x1, f1), (x2, f2)):
            if f > best[1]:
                best = (x, f)
        if b - a <= 1e-15 * max(abs(b), 1e-300):
            break
    return best


def _sigma_grid(A, B, C, D, ws):
    """``σ̄(G(jω))`` for each ω (``-inf`` where ``jωI - A`` is numerically singular)."""
    out = np.full(len(ws), -np.inf)
    for k, w in enumerate(ws):
        try:
            out[k] = _sigma_max(A, B, C, D, float(w))
        except _NUMERIC_ERRORS:
            pass
    out[~np.isfinite(out)] = -np.inf
    return out


def _sweep_frequencies(A):
    """Frequencies at which a missed peak is looked for: the eigenvalue moduli and imaginary
    parts and a logarithmic grid (12 points per decade) spanning them by a factor 100."""
    lam = np.linalg.eigvals(A)
    mags = np.abs(lam)
    mags = mags[mags > 0]
    lo = (mags.min() if mags.size else 1.0) / 100
    hi = (mags.max() if mags.size else 1.0) * 100
    k = int(min(600, max(24, 12 * np.log10(hi / lo))))
    return np.unique(np.concatenate([[0.0], np.logspace(np.log10(lo), np.log10(hi), k),
                                     mags, np.abs(lam.imag)]))


def _slycot_peak(A, B, C, D):
    """Peak frequency reported by slycot ``ab13dd`` (a second algorithm), or ``None``."""
    try:
        import slycot
        n, m, p = A.shape[0], B.shape[1], C.shape[0]
        _, fpeak = slycot.ab13dd("C", "I", "N", "D", n, m, p, A, np.eye(n), B, C, D)
        f = float(fpeak[0]) / float(fpeak[1]) if float(fpeak[1]) != 0 else float("inf")
        return f if np.isfinite(f) and f >= 0 else None
    except Exception:  # noqa: BLE001 - any failure of the cross-check only loses a candidate
        return None


def _bruinsma_steinbuch(A, B, C, D, lb, wpk, rtol, max_iter):
    """The Bruinsma–Steinbuch iteration from the lower bound ``lb`` (at ``wpk``).

    Returns ``(lb, wpk, upper, iterations)``; ``upper`` is the last level tried (a float
    estimate of an upper bound; ``nan`` if ``max_iter`` was reached).
    """
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    Z = np.block([[A, np.zeros((n, n))], [np.zeros((n, n)), -A.T]])
    L = np.block([[np.zeros((n, p)), B], [-C.T, np.zeros((n, m))]])
    Rt = np.block([[C, np.zeros((p, n))], [np.zeros((m, n)), B.T]])
    upper = float("nan")
    it = 0
    for it in range(1, max_iter + 1):
        g = (1 + 2 * rtol) * lb
        K = np.block([[g * np.eye(p), -D], [-D.T, g * np.eye(m)]])
        H = Z + L @ np.linalg.solve(K, Rt)
        ev = np.linalg.eigvals(H)
        scale = max(1.0, np.max(np.abs(ev)))
        ws = np.sort(np.abs(ev[(np.abs(ev.real) <= 1e-8 * scale) & (ev.imag >= 0)].imag))
        if ws.size == 0:
            upper = g
            break
        # midpoints of consecutive crossings (the Bruinsma–Steinbuch step), the crossings
        # themselves and geometric midpoints: a spurious near-imaginary eigenvalue shifts
        # the pairing, so every candidate is tried
        mids = [0.5 * (ws[i] + ws[i + 1]) for i in range(len(ws) - 1)]
        mids += [float(np.sqrt(ws[i] * ws[i + 1])) for i in range(len(ws) - 1)
                 if ws[i] > 0]
        cand = np.array(mids + list(ws))
        s = _sigma_grid(A, B, C, D, cand)
        k = int(np.argmax(s))
        if s[k] <= lb * (1 + rtol):
            upper = g  # no candidate improves: lb is the peak to within rtol
            break
        lb, wpk = float(s[k]), float(cand[k])
    return lb, wpk, upper, it


def hinf_norm_hamiltonian(sys, *, rtol: float = 1e-10, max_iter: int = 200) -> NormResult:
    """H∞ norm by the Hamiltonian (Bruinsma–Steinbuch) iteration, checked by a sweep.

    For ``γ > σ̄(D)``, γ is a singular value of ``G(jω)`` iff ``jω`` is an eigenvalue of
    ``H(γ) = [[A, 0], [0, -Aᵀ]] + [[0, B], [-Cᵀ, 0]] [[γI, -D], [-Dᵀ, γI]]⁻¹ [[C, 0], [0, Bᵀ]]``.
    Starting from a lower bound, each step evaluates σ̄ at the midpoints of the imaginary
    eigenvalue intervals of ``H((1 + 2 rtol) γ_lb)``; it stops when no imaginary eigenvalue
    is left (Bruinsma & Steinbuch, Systems & Control Letters 14, 1990).  The result is then
    compared with ``σ̄(G(jω))`` on a logarithmic frequency sweep and at the peak frequency of
    slycot's ``ab13dd``; a larger value restarts the iteration from there, so the returned
    value is never below a gain that was sampled.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Stable continuous-time system with finite entries.
    rtol : float
        Relative accuracy, in ``[1e-15, 1)``.
    max_iter : int
        Iteration limit.

    Returns
    -------
    NormResult
        ``method="hamiltonian"``, ``status="computed"``, ``value`` = ``σ̄(G(jω_peak))``
        (a lower bound on the norm up to float64 evaluation error), ``bounds=(lower, upper)``,
        ``peak_frequency`` in rad/s.  A system whose transfer function is the constant ``D``
        (no states, ``B = 0`` or ``C = 0``; e.g. the zero system) has norm ``σ̄(D)``, which is
        0 for the zero system.  ``status="solver_failed"`` (``value=None``, reason in
        ``info``) if float64 linear algebra fails.

    Raises
    ------
    ValueError
        If an entry is not finite or exceeds ``MAX_ABS_ENTRY`` in magnitude, or the system
        is not provably asymptotically stable (unstable systems have no finite norm).
    """
    _check_rtol(rtol)
    if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) or max_iter < 1:
        raise ValueError(f"`max_iter` must be a positive integer, got {max_iter!r}")
    t0 = time.perf_counter()
    A, B, C, D = _ss_data(sys)
    sD = float(np.linalg.svd(D, compute_uv=False)[0]) if D.size else 0.0
    if _constant_gain(A, B, C):
        return NormResult(sD, "computed", "hamiltonian", None, (sD, sD), float("inf"),
                          types.MappingProxyType({"iterations": 0, "constant_gain": True}),
                          estimate=sD)
    _require_stable(A)
    try:
        return _hamiltonian(A, B, C, D, sD, rtol, max_iter, t0)
    except _NUMERIC_ERRORS as err:
        info = {"reason": f"float64 linear algebra failed: {err}",
                "wall_s": time.perf_counter() - t0}
        return NormResult(None, "solver_failed", "hamiltonian", None,
                          info=types.MappingProxyType(info))


def _hamiltonian(A, B, C, D, sD, rtol, max_iter, t0):
    e = _scaling.balance_states(A, B, C)
    A, B, C = _scaling.apply_state_scaling(e, A, B, C)
    # exact frequency scaling s -> w s (a power of two): the norm is unchanged
    w0 = _scaling.pow2(_scaling.characteristic_frequency(A))
    A, B = A / w0, B / w0
    lb, wpk = sD, float("inf")
    lam = np.linalg.eigvals(A)
    cands = np.array([0.0] + [abs(v) for v in lam] + [abs(v.imag) for v in lam if v.imag != 0])
    s = _sigma_grid(A, B, C, D, cands)
    if s.size and s.max() > lb:
        lb, wpk = float(s.max()), float(cands[int(np.argmax(s))])
    if lb == 0.0:
        return NormResult(0.0, "computed", "hamiltonian", None, (0.0, 0.0), None,
                          types.MappingProxyType({"iterations": 0}), estimate=0.0)
    iters, restarts = 0, 0
    sweep = _sweep_frequencies(A)
    ws_peak = _slycot_peak(A, B, C, D)
    if ws_peak is not None:
        sweep = np.append(sweep, ws_peak)
    ss = _sigma_grid(A, B, C, D, sweep)
    while True:
        lb, wpk, upper, it = _bruinsma_steinbuch(A, B, C, D, lb, wpk, rtol, max_iter)
        iters += it
        k = int(np.argmax(ss))
        if ss[k] > lb * (1 + rtol) and restarts < 5:
            restarts += 1
            lb, wpk = float(ss[k]), float(sweep[k])
            continue
        break
    # the float64 gain near the peak can be off by ~ eps·κ (non-normal or near-singular
    # jωI - A, κ = _evaluation_condition); where that is not far below rtol, re-evaluate it
    # at the peak frequency in 34-digit arithmetic from the exact float data, so that the
    # value is σ̄(G(jω_peak)) itself
    polished = None
    kappa = _evaluation_condition(A, B, C, wpk, lb) if np.isfinite(wpk) else 1.0
    if kappa * np.finfo(float).eps > 1e-3 * rtol:
        polished = _sigma_max_mp(A, B, C, D, wpk)
    golden = False
    if polished is not None:
        if abs(polished - lb) > rtol * lb or kappa * np.finfo(float).eps > rtol:
            # the float64 gain is (or may be) wrong by more than rtol, so its curve cannot be
            # trusted to locate the peak: golden-section search of the 34-digit gain
            golden = True
            w_mp, s_mp = _golden_mp(A, B, C, D, wpk, polished, kappa=kappa)
            polished, wpk = (s_mp, w_mp) if s_mp > polished else (polished, wpk)
        lb = polished
    info = {"iterations": iters, "restarts": restarts, "scale_frequency": w0,
            "evaluation_condition": kappa, "polished": polished is not None, "golden": golden,
            "wall_s": time.perf_counter() - t0}
    upper = float(upper) if np.isfinite(upper) else float("nan")
    wpk = float(wpk) * w0 if np.isfinite(wpk) else float("inf")
    return NormResult(float(lb), "computed", "hamiltonian", None, (float(lb), upper), wpk,
                      types.MappingProxyType(info), estimate=float(lb))


def _brl_builder(data, var, xp):
    """``-[[A'P + PA + C'C, PB + C'D], [B'P + D'C, D'D - tI]]`` (t = γ², Schur form of the BRL)."""
    A, B, C, D = data["A"], data["B"], data["C"], data["D"]
    P, t = var["P"], var["t"]
    m = B.shape[1]
    top = xp.sym(A.T @ P) + C.T @ C
    off = P @ B + C.T @ D
    return -xp.block([[top, off], [off.T, D.T @ D - t * xp.eye(m)]])


def _pos_builder(name):
    def build(data, var, xp):
        return var[name]
    build.__name__ = f"pos_{name}"
    return build


BRL_CONSTRAINTS = (
    LmiConstraint("P_pos", _pos_builder("P"), "P > 0"),
    LmiConstraint("bounded_real", _brl_builder,
                  "-[[A'P+PA+C'C, PB+C'D], [B'P+D'C, D'D-tI]] > 0  (t = γ²)"),
)




def _norm_estimate(A, B, C, D):
    lam = np.linalg.eigvals(A) if A.size else np.array([])
    s = float(np.linalg.svd(D, compute_uv=False)[0]) if D.size else 0.0
    for w in [0.0] + [abs(v) for v in lam]:
        s = max(s, _sigma_max(A, B, C, D, w))
    return s


def _coordinates(A, B, C, D, kind):
    """``(T, Tinv, info)`` for the state coordinates used in the SDP (``x = T x_s``).

    ``"pow2"``: power-of-two balancing of the frequency- and output-scaled data (the SDP
    sees ``(T⁻¹AT/w, T⁻¹B/w, CT/c, D/c)``, so the balancing is done on those); ``"balanced"``:
    the balanced realisation.
    """
    n = A.shape[0]
    if kind == "balanced":
        out = _scaling.balanced_transform(A, B, C)
        if out is not None:
            return out[0], out[1], {"coordinates": "balanced"}
        return None
    w = _scaling.pow2(_scaling.characteristic_frequency(A)) if n else 1.0
    c = _scaling.pow2(max(_norm_estimate(A / w, B / w, C, D), 1e-300))
    e = _scaling.balance_states(A / w, B / w, C / c)
    T = np.diag(2.0 ** e) if n else np.zeros((0, 0))
    Tinv = np.diag(2.0 ** -e) if n else np.zeros((0, 0))
    return T, Tinv, {"coordinates": "pow2", "scale_state_log2": e.tolist()}


def _hinf_norm_lmi(sys, rtol, solver_options, margin):
    t0 = time.perf_counter()
    A, B, C, D = _ss_data(sys)
    if _constant_gain(A, B, C):
        r = hinf_norm_hamiltonian(sys)
        info = dict(r.info, reason="the transfer function is the constant D: its norm is "
                    "sigma_max(D), computed directly (a strict LMI cannot certify 0)")
        return NormResult(r.value, "computed", "lmi", None, r.bounds, None,
                          types.MappingProxyType(info), estimate=r.value)
    _require_stable(A)
    ham = hinf_norm_hamiltonian(control.ss(A, B, C, D))
    est = ham.value if ham.status == "computed" and ham.value else None
    notes = [] if est is not None else [f"Hamiltonian estimate failed: {ham.info.get('reason')}"]
    res = None

    def better(r, res):
        return res is None or (r.status == "certified" and (res.status != "certified"
                                                           or r.value < res.value))

    def tight(res):
        return res is not None and res.status == "certified" and (
            est is None or res.value <= est * (1 + 4 * rtol))

    # 1. the SDP in power-of-two coordinates; 2. if its bound is missing or looser than the
    # target: the P of the perturbed Riccati equation at levels just above the Hamiltonian
    # estimate (same LMI, same re-check); 3. the SDP in balanced coordinates.
    for step in ("pow2", "riccati", "balanced"):
        if tight(res):
            break
        try:
            if step == "riccati":
                if est is None:
                    continue
                limit = res.value if res is not None and res.status == "certified" else None
                r = _riccati_bound(A, B, C, D, est, rtol, margin, limit)
                if r is None:
                    notes.append("Riccati-built certificate: none passed the re-check")
                    continue
            else:
                coords = _coordinates(A, B, C, D, step)
                if coords is None:
                    continue
                r = _hinf_norm_lmi_attempt(A, B, C, D, coords, rtol, solver_options, margin)
        except _NUMERIC_ERRORS as err:
            notes.append(f"{step}: {type(err).__name__}: {err}")
            continue
        if better(r, res):
            res = r
    info = dict(res.info) if res is not None else {}
    info["wall_s"] = time.perf_counter() - t0
    status = res.status if res is not None else "solver_failed"
    cert = res.certificate if res is not None else None
    if status == "certified":
        value = res.value
        gap = value / est - 1 if est else float("nan")
    else:
        value, gap = None, float("nan")
        notes.insert(0, cert.message if cert is not None else "no solution")
        info["reason"] = "; ".join(notes)
    if notes and status == "certified":
        info["notes"] = "; ".join(notes)
    lower = ham.bounds[0] if est is not None else float("nan")
    return NormResult(value, status, "lmi", cert,
                      (lower, value if value is not None else float("nan")),
                      ham.peak_frequency if est is not None else None,
                      types.MappingProxyType(info), estimate=est, rel_gap=gap)


def _riccati_bound(A, B, C, D, est, rtol, margin, limit):
    """Certified H∞ bound from a Riccati-built ``P`` (:func:`brl_certificate`) at
    ``γ = est (1 + r)``, ``r = rtol, 8 rtol, 64 rtol, …`` below ``limit``; or ``None``."""
    sys = control.ss(A, B, C, D)
    data = {"A": A, "B": B, "C": C, "D": D}
    r = max(rtol, 1e-13)
    while r <= 0.25:
        g = est * (1 + r)
        if limit is not None and g >= limit:
            return None
        cert = brl_certificate(sys, g, margin=margin, deltas=(1e-8, 1e-6),
                               gamma_riccati=[est + 0.5 * (g - est)])
        if cert.certified:
            P = np.array(cert.variables["P"])
            t = _tightest_t(data, P, g * g, margin, rtol, lower=est * est)
            if t < g * g:
                c2 = make_certificate(kind="hinf_norm", solver_status="optimal",
                                      solver=cert.solver, data=data,
                                      variables={"P": P, "t": t}, constraints=BRL_CONSTRAINTS,
                                      value=t, margin=margin, info=cert.info,
                                      message=f"||G||∞² < {t:.12g} (Riccati-built P)")
                if c2.certified:
                    cert = c2
            gamma = float(np.nextafter(np.sqrt(cert.value), np.inf))
            if limit is not None and gamma >= limit:
                return None
            info = {"P_source": "riccati", "riccati_rel_level": r}
            return NormResult(gamma, "certified", "lmi", cert, (gamma, gamma), None,
                              types.MappingProxyType(info))
        r *= 8
    return None


def _hinf_norm_lmi_attempt(A, B, C, D, coords, rtol, solver_options, margin):
    n, m = A.shape[0], B.shape[1]
    T, Tinv, cinfo = coords
    As, Bs, Cs = Tinv @ A @ T, Tinv @ B, C @ T
    w = _scaling.pow2(_scaling.characteristic_frequency(As)) if n else 1.0
    As, Bs = As / w, Bs / w
    c = _scaling.pow2(max(_norm_estimate(As, Bs, Cs, D), 1e-300))
    Cs, Ds = Cs / c, D / c
    Pv = cp.Variable((n, n), symmetric=True)
    tv = cp.Variable()
    M = cp.bmat([[As.T @ Pv + Pv @ As + Cs.T @ Cs, Pv @ Bs + Cs.T @ Ds],
                 [Bs.T @ Pv + Ds.T @ Cs, Ds.T @ Ds - tv * np.eye(m)]])
    M = 0.5 * (M + M.T)
    prob = cp.Problem(cp.Minimize(tv), [Pv >> SDP_STRICTNESS * np.eye(n), M << 0])
    status, t_solve, solver = _solve(prob, solver_options)
    info = dict(cinfo, scale_frequency=w, scale_output=c, solve_s=t_solve)
    data = {"A": A, "B": B, "C": C, "D": D}
    if Pv.value is None or tv.value is None:
        cert = make_certificate(kind="hinf_norm", solver_status=status, solver=solver, data=data,
                                variables={"P": None, "t": None}, constraints=BRL_CONSTRAINTS,
                                value=None, margin=margin, info=info)
        return NormResult(None, cert.status, "lmi", cert, info=types.MappingProxyType(info))
    # Stage 2: the minimiser sits on the boundary of the LMI; re-centre P at a slightly
    # larger t so that the strict inequality holds with a usable margin.
    t_star = max(float(tv.value), 0.0)
    P1 = np.array(Pv.value)
    lam = cp.Variable()
    tc_par = cp.Parameter(nonneg=True)
    M2 = cp.bmat([[As.T @ Pv + Pv @ As + Cs.T @ Cs, Pv @ Bs + Cs.T @ Ds],
                  [Bs.T @ Pv + Ds.T @ Cs, Ds.T @ Ds - tc_par * np.eye(m)]])
    M2 = 0.5 * (M2 + M2.T)
    prob2 = cp.Problem(cp.Maximize(lam), [Pv >> lam * np.eye(n), M2 << -lam * np.eye(n + m),
                                          lam <= 1.0])
    best = None  # (t, P) with the smallest certified t
    for k in (4, 40, 400):
        t_c = t_star * (1 + k * rtol) + 1e-300
        tc_par.value = t_c
        status2, t_solve2, _ = _solve(prob2, solver_options)
        info["solve_s"] += t_solve2
        info["stage2_status"] = status2
        Pval = Pv.value
        if not (status2 == "optimal" and Pval is not None and lam.value is not None
                and lam.value > 0):
            continue
        Ps = 0.5 * (Pval + Pval.T)
        # back to original coordinates: P = c^2/w T^-T Ps T^-1, t = c^2 ts
        P = (Tinv.T @ Ps @ Tinv) * (c * c / w)
        P = 0.5 * (P + P.T)
        tk = _tightest_t(data, P, t_c * c * c, margin, rtol, lower=t_star * c * c)
        if _brl_ok(data, P, tk, margin) and (best is None or tk < best[0]):
            best = (tk, P)
        if best is not None and best[0] <= t_c * c * c:
            break
    if best is None:  # fall back on the stage-1 minimiser
        P = (Tinv.T @ (0.5 * (P1 + P1.T)) @ Tinv) * (c * c / w)
        P = 0.5 * (P + P.T)
        t = _tightest_t(data, P, t_star * c * c, margin, rtol)
    else:
        status = "optimal"
        t, P = best
    cert = make_certificate(kind="hinf_norm", solver_status=status, solver=solver, data=data,
                            variables={"P": P, "t": t}, constraints=BRL_CONSTRAINTS,
                            value=t, margin=margin, info=info,
                            message=f"||G||∞² < {t:.12g}")
    gamma = float(np.nextafter(np.sqrt(t), np.inf))
    return NormResult(gamma, cert.status, "lmi", cert, (gamma, gamma), None,
                      types.MappingProxyType(info))


def _brl_ok(data, P, t, margin):
    from .certificate import _apply_pow2, _pow2_scaling, float_xp
    F = _brl_builder(data, {"P": P, "t": t}, float_xp)
    Fs = _apply_pow2(F, _pow2_scaling(F), False)
    return bool(np.linalg.eigvalsh(0.5 * (Fs + Fs.T))[0] >= margin)


def _tightest_t(data, P, t0, margin, rtol, lower=None):
    """Smallest ``t = γ²`` (to about ``rtol``) for which the fixed ``P`` passes the re-check.

    The BRL matrix is monotone in ``t`` (its t-derivative is ``diag(0, I)``), so a
    bracketing search on ``t`` alone finds the tightest bound this ``P`` certifies.
    """
    if not np.all(np.isfinite(P)):
        return t0
    tol = max(rtol, 1e-14)
    base = max(t0, 1e-300)
    if _brl_ok(data, P, base, margin):
        lo, hi = (lower if lower is not None and lower < base else base), base
        if _brl_ok(data, P, lo, margin):
            return lo
        return _bisect_t(data, P, margin, lo, hi, tol)
    lo, hi, step = base, None, tol
    for _ in range(60):
        cand = base * (1 + step)
        if _brl_ok(data, P, cand, margin):
            hi = cand
            break
        lo, step = cand, step * 4
    if hi is None:
        return base  # not certifiable with this P; the re-check will say so
    return _bisect_t(data, P, margin, lo, hi, tol)


def _bisect_t(data, P, margin, lo, hi, tol):
    """The passing end of the bracket [lo (fails), hi (passes)] bisected to 0.25·tol."""
    return bisect_boundary(lambda t: not _brl_ok(data, P, t, margin), lo, hi,
                           rtol=0.25 * tol).hi


def hinf_norm(sys, *, method: str = "lmi", rtol: float = 1e-7, solver_options=None,
              margin: float = DEFAULT_MARGIN) -> NormResult:
    """H∞ norm of a stable continuous-time system.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Stable system with finite entries of magnitude at most ``MAX_ABS_ENTRY``.
    method : {"lmi", "hamiltonian"}
        ``"lmi"``: bounded real lemma, γ minimised in an SDP, result certified.  If the SDP
        gives no certificate, or one looser than ``4 rtol`` above the Hamiltonian value,
        the ``P`` of the perturbed Riccati equation (:func:`brl_certificate`) at
        ``γ = (1 + r)`` times the Hamiltonian value, ``r = rtol, 8 rtol, …, 0.25``, is tried
        in the same LMI (``info["P_source"] = "riccati"``).
        ``"hamiltonian"``: :func:`hinf_norm_hamiltonian` (no certificate).
    rtol : float
        Target relative tightness of the certified bound, in ``[1e-15, 1)``.  The tightness
        reached is reported as ``rel_gap`` (certified value / Hamiltonian value - 1).
    solver_options : dict, optional
        Keyword arguments for ``cvxpy.Problem.solve`` (``solver`` defaults to CLARABEL).
    margin : float
        Verification margin (see :meth:`lmi.certificate.Certificate.verify`).

    Returns
    -------
    NormResult
        ``value`` is the certified bound when ``status == "certified"`` and ``None``
        otherwise (``estimate`` then holds the unverified Hamiltonian value and
        ``info["reason"]`` the cause).  Numerical failures (e.g. ``LinAlgError`` in the
        solver or the re-check) give ``"solver_failed"``/``"not_certified"``, never an
        exception.  Constant transfer functions (no states, ``B = 0`` or ``C = 0``; the
        zero system has norm 0) return ``σ̄(D)`` with status ``"computed"``.

    Raises
    ------
    ValueError
        If an entry is not finite or too large, the system is not provably stable, or
        ``method`` is unknown.
    """
    _check_rtol(rtol)
    if method == "hamiltonian":
        return hinf_norm_hamiltonian(sys, rtol=min(rtol, 1e-10))
    if method == "lmi":
        return _hinf_norm_lmi(sys, rtol, solver_options, margin)
    raise ValueError(f"`method` must be 'lmi' or 'hamiltonian', got {method!r}")


def _h2_lyap_builder(data, var, xp):
    A, B, X = data["A"], data["B"], var["X"]
    m = B.shape[1]
    return -xp.block([[xp.sym(A @ X), B], [B.T, -xp.eye(m)]])


def _h2_out_builder(data, var, xp):
    C, X, Zm = data["C"], var["X"], var["Z"]
    return xp.block([[Zm, C @ X], [X @ C.T, X]])


def _h2_trace_builder(data, var, xp):
    Zm = var["Z"]
    tr = Zm[0, 0] * 0
    for i in range(Zm.shape[0]):
        tr = tr + Zm[i, i]
    out = xp.zeros(1, 1)
    out[0, 0] = var["nu"] - tr
    return out


H2_CONSTRAINTS = (
    LmiConstraint("gramian", _h2_lyap_builder, "-[[AX + XA', B], [B', -I]] > 0"),
    LmiConstraint("output", _h2_out_builder, "[[Z, CX], [XC', X]] > 0"),
    LmiConstraint("trace", _h2_trace_builder, "nu - tr Z > 0"),
)


def h2_norm(sys, *, method: str = "gramian", rtol: float = 1e-7, solver_options=None,
            margin: float = DEFAULT_MARGIN) -> NormResult:
    """H2 norm of a stable, strictly proper continuous-time system.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Stable system with ``D = 0`` and finite entries.
    method : {"gramian", "lmi"}
        ``"gramian"``: ``sqrt(tr(C W Cᵀ))`` with the controllability Gramian ``W``;
        ``"lmi"``: the H2 LMI with ``tr Z`` minimised, certified.  When the SDP's bound is
        not within ``4 rtol`` of the Gramian value, ``X = W + δY`` (``Y`` the Gramian of
        ``(A, I)``) with ``δ`` chosen for a bound ``(1 + r)`` times the Gramian value,
        ``r = rtol, 4 rtol, …``, is tried in the same LMIs.
    rtol : float
        Target relative tightness of the certified bound (``"lmi"``), in ``[1e-15, 1)``;
        the tightness reached is ``rel_gap``.
    solver_options : dict, optional
        Keyword arguments for ``cvxpy.Problem.solve``.
    margin : float
        Verification margin.

    Returns
    -------
    NormResult
        For ``"lmi"`` the certificate's ``value`` is ``nu`` (the squared bound); the result's
        ``value`` is ``sqrt(nu)`` when certified and ``None`` otherwise.  A system with no
        states, ``B = 0`` or ``C = 0`` (e.g. the zero system) has H2 norm 0, returned as
        ``"computed"`` (a strict LMI cannot certify 0).

    Raises
    ------
    ValueError
        If an entry is not finite or too large, the system is not provably stable,
        ``D != 0`` (infinite H2 norm) or ``method`` is unknown.
    """
    _check_rtol(rtol)
    if method not in ("gramian", "lmi"):
        raise ValueError(f"`method` must be 'gramian' or 'lmi', got {method!r}")
    t0 = time.perf_counter()
    A, B, C, D = _ss_data(sys)
    if np.any(D != 0):
        raise ValueError("`sys` must be strictly proper (D = 0) for a finite H2 norm; got "
                         f"max|D| = {np.max(np.abs(D)):.3g}")
    if _constant_gain(A, B, C):
        info = {"constant_gain": True, "reason": "the transfer function is 0: its H2 norm is 0 "
                "(a strict LMI cannot certify 0)"}
        return NormResult(0.0, "computed", method, None, (0.0, 0.0),
                          info=types.MappingProxyType(info), estimate=0.0)
    _require_stable(A)
    e = _scaling.balance_states(A, B, C)
    As, Bs, Cs = _scaling.apply_state_scaling(e, A, B, C)
    try:
        W = scipy.linalg.solve_continuous_lyapunov(As, -Bs @ Bs.T)
        est = float(np.sqrt(max(np.trace(Cs @ W @ Cs.T), 0.0)))
        if not np.isfinite(est):
            raise FloatingPointError("non-finite Gramian")
    except _NUMERIC_ERRORS as err:
        info = {"reason": f"Lyapunov equation failed: {err}"}
        return NormResult(None, "solver_failed", method, None, info=types.MappingProxyType(info))
    if method == "gramian":
        return NormResult(est, "computed", "gramian", None, (est, est), None,
                          types.MappingProxyType({"wall_s": time.perf_counter() - t0}),
                          estimate=est)
    notes = []
    try:
        cert, info = _h2_sdp(A, B, C, e, As, Bs, Cs, rtol, solver_options, margin)
    except _NUMERIC_ERRORS as err:
        cert, info = None, {}
        notes.append(f"SDP: {type(err).__name__}: {err}")
    val = float(np.sqrt(cert.value)) if cert is not None and cert.certified else None
    if est > 0 and (val is None or val > est * (1 + 4 * rtol)):
        try:
            c2 = _h2_lyapunov_bound(A, B, C, e, est, rtol, margin, val)
        except _NUMERIC_ERRORS as err:
            c2 = None
            notes.append(f"Lyapunov-built certificate: {type(err).__name__}: {err}")
        if c2 is not None:
            cert, val = c2, float(np.sqrt(c2.value))
            info["X_source"] = "lyapunov"
    info["wall_s"] = time.perf_counter() - t0
    if val is not None:
        status, gap = "certified", val / est - 1 if est > 0 else float("nan")
    else:
        status = cert.status if cert is not None else "solver_failed"
        gap = float("nan")
        notes.insert(0, cert.message if cert is not None else "no solution")
        info["reason"] = "; ".join(notes)
    return NormResult(val, status, "lmi", cert, (est, val if val is not None else float("nan")),
                      None, types.MappingProxyType(info), estimate=est, rel_gap=gap)


def _h2_sdp(A, B, C, e, As, Bs, Cs, rtol, solver_options, margin):
    """The H2 SDP (minimise tr Z, then re-centre); ``(certificate or None, info)``."""
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    w = _scaling.pow4(_scaling.characteristic_frequency(As))
    sw = np.sqrt(w)
    As, Bs = As / w, Bs / sw
    Ws = scipy.linalg.solve_continuous_lyapunov(As, -Bs @ Bs.T)
    c = _scaling.pow2(max(np.sqrt(max(np.trace(Cs @ Ws @ Cs.T), 0.0)), 1e-300))
    Cs = Cs / c
    X = cp.Variable((n, n), symmetric=True)
    Zv = cp.Variable((p, p), symmetric=True)
    s = SDP_STRICTNESS
    F1 = cp.bmat([[As @ X + X @ As.T, Bs], [Bs.T, -np.eye(m)]])
    F2 = cp.bmat([[Zv, Cs @ X], [X @ Cs.T, X]])
    prob = cp.Problem(cp.Minimize(cp.trace(Zv)),
                      [0.5 * (F1 + F1.T) << -s * np.eye(n + m),
                       0.5 * (F2 + F2.T) >> s * np.eye(n + p)])
    status, t_solve, solver = _solve(prob, solver_options)
    info = {"scale_state_log2": e.tolist(), "scale_frequency": w, "scale_output": c,
            "solve_s": t_solve}
    data = {"A": A, "B": B, "C": C}
    if X.value is None or Zv.value is None:
        cert = make_certificate(kind="h2_norm", solver_status=status, solver=solver, data=data,
                                variables={"X": None, "Z": None, "nu": None},
                                constraints=H2_CONSTRAINTS, value=None, margin=margin, info=info)
        return cert, info
    Tm = 2.0 ** e
    nu_star = float(np.trace(Zv.value))  # scaled units

    def back(Xs, Zs):
        Xo = (Tm[:, None] * (0.5 * (Xs + Xs.T))) * Tm[None, :]
        return Xo, (c * c) * 0.5 * (Zs + Zs.T)

    candidates = [back(X.value, Zv.value) + (nu_star * (1 + max(rtol, 1e-12)), status)]
    # stage 2: the minimiser sits on the boundary; re-centre at a slightly larger ν
    lam = cp.Variable()
    nu_par = cp.Parameter(nonneg=True)
    prob2 = cp.Problem(cp.Maximize(lam), [0.5 * (F1 + F1.T) << -lam * np.eye(n + m),
                                          0.5 * (F2 + F2.T) >> lam * np.eye(n + p),
                                          cp.trace(Zv) <= nu_par - lam, lam <= 1.0])
    for k in (4, 40, 400):
        nu_par.value = nu_star * (1 + k * max(rtol, 1e-12))
        st2, t2, _ = _solve(prob2, solver_options)
        info["solve_s"] += t2
        if st2 == "optimal" and X.value is not None and lam.value is not None and lam.value > 0:
            candidates.insert(0, back(X.value, Zv.value) + (float(nu_par.value), st2))
            break
    cert = None
    for Xo, Zo, nu_s, st_c in candidates:
        nu = nu_s * c * c
        cert = make_certificate(kind="h2_norm", solver_status=st_c, solver=solver, data=data,
                                variables={"X": Xo, "Z": Zo, "nu": nu},
                                constraints=H2_CONSTRAINTS, value=nu, margin=margin, info=info,
                                message=f"||G||₂² < {nu:.12g}")
        if cert.certified:
            break
    return cert, info


def _h2_lyapunov_bound(A, B, C, e, est, rtol, margin, limit):
    """Certified H2 bound ``est·sqrt(1 + r)``, ``r = rtol, 4 rtol, …`` (below ``limit``), from
    ``X = W + δY``, ``Z = C X Cᵀ + ε I``; or ``None``.

    ``W``, ``Y`` solve ``A W + W Aᵀ + B Bᵀ = 0`` and ``A Y + Y Aᵀ + I = 0`` on the exactly
    scaled data; then ``-(A X + X Aᵀ) - B Bᵀ = δ I`` and ``Z - C X Cᵀ = ε I``, and ``δ``, ``ε``
    each take a quarter of the slack ``r est²``.
    """
    As, Bs, Cs = _scaling.apply_state_scaling(e, A, B, C)
    n, p = A.shape[0], C.shape[0]
    Ws = scipy.linalg.solve_continuous_lyapunov(As, -Bs @ Bs.T)
    Ys = scipy.linalg.solve_continuous_lyapunov(As, -np.eye(n))
    Ws, Ys = 0.5 * (Ws + Ws.T), 0.5 * (Ys + Ys.T)
    cy = float(np.trace(Cs @ Ys @ Cs.T))
    Tm = 2.0 ** e
    data = {"A": A, "B": B, "C": C}
    nu0 = est * est
    r = max(rtol, 1e-13)
    while r <= 0.25:
        nu = nu0 * (1 + r)
        if limit is not None and nu >= limit * limit:
            return None
        d = 0.25 * r * nu0 / max(cy, np.finfo(float).tiny)
        Xs = Ws + d * Ys
        X = (Tm[:, None] * Xs) * Tm[None, :]
        Zm = C @ X @ C.T
        Zm = 0.5 * (Zm + Zm.T) + (0.25 * r * nu0 / p) * np.eye(p)
        cert = make_certificate(kind="h2_norm", solver_status="optimal",
                                solver="lyapunov equation (no SDP)", data=data,
                                variables={"X": X, "Z": Zm, "nu": float(nu)},
                                constraints=H2_CONSTRAINTS, value=float(nu), margin=margin,
                                info={"delta": d, "rel_level": r},
                                message=f"||G||₂² < {nu:.12g} (Lyapunov-built X)")
        if cert.certified:
            return cert
        r *= 4
    return None


def brl_certificate(sys, gamma: float, *, margin: float = DEFAULT_MARGIN,
                    deltas=(1e-6, 1e-8, 1e-10, 1e-4), gamma_riccati=None) -> Certificate:
    """Bounded-real certificate for ``||G||∞ < gamma`` built without an SDP solver.

    ``P`` is the stabilising solution of the perturbed Riccati equation
    ``A'P + PA + C'C + δI + (PB + C'D)(γ²I - D'D)⁻¹(B'P + D'C) = 0``, which makes the
    Schur form of the bounded real lemma equal to ``-δI`` (strict), computed on exactly
    scaled data (powers of two) and mapped back; then :meth:`Certificate.verify` re-checks
    it on the original data.  Several ``δ`` (relative to the scaled data) are tried.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Stable system.
    gamma : float
        The bound to certify (> 0).
    margin : float
        Verification margin.
    deltas : sequence of float
        Perturbations tried, in order.
    gamma_riccati : sequence of float, optional
        Levels (< gamma, above the norm) at which the Riccati equation is solved; the
        certificate is always checked at ``gamma``, so solving at a smaller level leaves
        slack for rounding.  Default: ``gamma`` and, if known, levels between the
        Hamiltonian norm and ``gamma``.

    Returns
    -------
    Certificate
        ``kind="hinf_norm"``, variables ``P`` and ``t = gamma**2``; ``solver_status`` is
        ``"optimal"`` when a Riccati solution was found (there is no SDP solver involved).
    """
    if not (np.isfinite(gamma) and gamma > 0):
        raise ValueError(f"`gamma` must be a positive finite float, got {gamma}")
    A, B, C, D = _ss_data(sys)
    _require_stable(A)
    n, m = A.shape[0], B.shape[1]
    data = {"A": A, "B": B, "C": C, "D": D}
    t = float(gamma) ** 2
    # frequency and output scaling first, then balancing of what the Riccati solver sees
    w = _scaling.pow2(_scaling.characteristic_frequency(A)) if n else 1.0
    c = _scaling.pow2(gamma)
    e = _scaling.balance_states(A / w, B / w, C / c)
    As, Bs, Cs = _scaling.apply_state_scaling(e, A / w, B / w, C / c)
    Ds = D / c
    if gamma_riccati is None:
        try:
            gn = hinf_norm_hamiltonian(control.ss(As, Bs, Cs, Ds)).value * c
        except ValueError:
            gn = None
        gamma_riccati = [gamma]
        if gn is not None and gn < gamma:
            gamma_riccati += [0.5 * (gn + gamma), gn + 0.1 * (gamma - gn)]
    cert = None
    trials = [(d, gr) for gr in gamma_riccati for d in deltas]
    for d, gr in trials:
        R = Ds.T @ Ds - (gr / c) ** 2 * np.eye(m)
        try:
            Ps = scipy.linalg.solve_continuous_are(As, Bs, Cs.T @ Cs + d * np.eye(n), R,
                                                   s=Cs.T @ Ds)
        except (np.linalg.LinAlgError, ValueError):
            continue
        if not np.all(np.isfinite(Ps)):
            continue
        Ps = 0.5 * (Ps + Ps.T)
        P = np.ldexp(Ps, -(e[:, None] + e[None, :])) * (c * c / w)
        cert = make_certificate(kind="hinf_norm", solver_status="optimal",
                                solver="riccati (no SDP)", data=data,
                                variables={"P": P, "t": t}, constraints=BRL_CONSTRAINTS,
                                value=t, margin=margin,
                                info={"delta": d, "gamma_riccati": gr},
                                message=f"||G||∞² < {t:.12g} (Riccati-built P)")
        if cert.certified:
            return cert
    if cert is None:
        cert = make_certificate(kind="hinf_norm", solver_status="riccati_failed",
                                solver="riccati (no SDP)", data=data,
                                variables={"P": None, "t": None}, constraints=BRL_CONSTRAINTS,
                                value=None, margin=margin)
    return cert


def h2_certificate(sys, nu: float, *, margin: float = DEFAULT_MARGIN,
                   deltas=(1e-6, 1e-8, 1e-4)) -> Certificate:
    """H2 certificate for ``||G||₂² < nu`` built without an SDP solver.

    ``X`` solves ``A X + X Aᵀ + B Bᵀ + δ I = 0`` and ``Z = C X Cᵀ + δ I`` (both on exactly
    scaled data, mapped back), which satisfy the H2 LMIs of :func:`h2_norm` strictly when
    ``tr Z < nu``; :meth:`Certificate.verify` re-checks them on the original data.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Stable, strictly proper system.
    nu : float
        The bound on the squared H2 norm (> 0).
    margin : float
        Verification margin.
    deltas : sequence of float
        Perturbations tried (relative to the scaled data).

    Returns
    -------
    Certificate
    """
    if not (np.isfinite(nu) and nu > 0):
        raise ValueError(f"`nu` must be a positive finite float, got {nu}")
    A, B, C, D = _ss_data(sys)
    if np.any(D != 0):
        raise ValueError("`sys` must be strictly proper (D = 0) for a finite H2 norm")
    _require_stable(A)
    n, p = A.shape[0], C.shape[0]
    data = {"A": A, "B": B, "C": C}
    e = _scaling.balance_states(A, B, C)
    As, Bs, Cs = _scaling.apply_state_scaling(e, A, B, C)
    Tm = 2.0 ** e
    cert = None
    for d in deltas:
        sc = max(1.0, np.linalg.norm(Bs) ** 2)
        try:
            Xs = scipy.linalg.solve_continuous_lyapunov(As, -(Bs @ Bs.T + d * sc * np.eye(n)))
        except (np.linalg.LinAlgError, ValueError):
            continue
        Xs = 0.5 * (Xs + Xs.T)
        X = (Tm[:, None] * Xs) * Tm[None, :]
        Zm = C @ X @ C.T
        Zm = 0.5 * (Zm + Zm.T) + d * max(1.0, np.trace(Zm)) / max(p, 1) * np.eye(p)
        cert = make_certificate(kind="h2_norm", solver_status="optimal",
                                solver="lyapunov equation (no SDP)", data=data,
                                variables={"X": X, "Z": Zm, "nu": float(nu)},
                                constraints=H2_CONSTRAINTS, value=float(nu), margin=margin,
                                info={"delta": d},
                                message=f"||G||₂² < {nu:.12g} (Lyapunov-built X)")
        if cert.certified:
            return cert
    if cert is None:
        cert = make_certificate(kind="h2_norm", solver_status="lyapunov_failed",
                                solver="lyapunov equation (no SDP)", data=data,
                                variables={"X": None, "Z": None, "nu": None},
                                constraints=H2_CONSTRAINTS, value=None, margin=margin)
    return cert
