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
from typing import Any, Mapping

import control
import cvxpy as cp
import numpy as np
import scipy.linalg

from . import _scaling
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
        The norm (for LMI methods: the certified upper bound); ``None`` if not obtained.
    status : str
        ``"computed"`` for the direct methods (Hamiltonian, Gramian); for LMI methods the
        certificate status (``"certified"``, ``"not_certified"``, ``"solver_failed"``,
        ``"infeasible"``).
    method : str
        ``"hamiltonian"``, ``"gramian"`` or ``"lmi"``.
    certificate : Certificate or None
        LMI certificate (``None`` for direct methods).
    bounds : tuple of float
        ``(lower, upper)`` bracket when known (Hamiltonian), else ``(value, value)``.
    peak_frequency : float or None
        Frequency (rad/s) where the peak gain was found (Hamiltonian method).
    info : Mapping[str, Any]
        Timing and scaling details.
    """

    value: float | None
    status: str
    method: str
    certificate: Certificate | None = None
    bounds: tuple = (float("nan"), float("nan"))
    peak_frequency: float | None = None
    info: Mapping[str, Any] = field(default_factory=dict)

    @property
    def certified(self) -> bool:
        """True iff an LMI certificate was verified."""
        return self.status == "certified"


def _ss_data(sys, name="sys"):
    S = as_statespace(sys, name)
    return tuple(np.array(m, dtype=float) for m in (S.A, S.B, S.C, S.D))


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


def _require_stable(A, what="sys"):
    if not is_hurwitz(A):
        lam = np.linalg.eigvals(A)
        raise ValueError(f"`{what}` must be asymptotically stable (A Hurwitz); max Re(eig) = "
                         f"{np.max(lam.real):.3g}: its H∞/H2 norm is not finite")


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


def hinf_norm_hamiltonian(sys, *, rtol: float = 1e-10, max_iter: int = 200) -> NormResult:
    """H∞ norm by the Hamiltonian (Bruinsma–Steinbuch) iteration.

    For ``γ > σ̄(D)``, γ is a singular value of ``G(jω)`` iff ``jω`` is an eigenvalue of
    ``H(γ) = [[A, 0], [0, -Aᵀ]] + [[0, B], [-Cᵀ, 0]] [[γI, -D], [-Dᵀ, γI]]⁻¹ [[C, 0], [0, Bᵀ]]``.
    Starting from a lower bound, each step evaluates σ̄ at the midpoints of the imaginary
    eigenvalue intervals of ``H((1 + 2 rtol) γ_lb)``; it stops when no imaginary eigenvalue
    is left (Bruinsma & Steinbuch, Systems & Control Letters 14, 1990).

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Stable continuous-time system.
    rtol : float
        Relative accuracy, in ``[1e-15, 1)``.
    max_iter : int
        Iteration limit.

    Returns
    -------
    NormResult
        ``method="hamiltonian"``, ``status="computed"``, ``bounds=(lower, upper)``.

    Raises
    ------
    ValueError
        If the system is not asymptotically stable.
    """
    _check_rtol(rtol)
    t0 = time.perf_counter()
    A, B, C, D = _ss_data(sys)
    _require_stable(A)
    n = A.shape[0]
    if n:
        e = _scaling.balance_states(A, B, C)
        A, B, C = _scaling.apply_state_scaling(e, A, B, C)
    sD = float(np.linalg.svd(D, compute_uv=False)[0]) if D.size else 0.0
    if n == 0:
        return NormResult(sD, "computed", "hamiltonian", None, (sD, sD), float("inf"),
                          types.MappingProxyType({"iterations": 0}))
    lam = np.linalg.eigvals(A)
    cands = [0.0] + [abs(v) for v in lam] + [abs(v.imag) for v in lam if v.imag != 0]
    lb, wpk = sD, float("inf")
    for w in cands:
        s = _sigma_max(A, B, C, D, w)
        if s > lb:
            lb, wpk = s, w
    if lb == 0.0:
        return NormResult(0.0, "computed", "hamiltonian", None, (0.0, 0.0), None,
                          types.MappingProxyType({"iterations": 0}))
    m, p = B.shape[1], C.shape[0]
    Z = np.block([[A, np.zeros((n, n))], [np.zeros((n, n)), -A.T]])
    L = np.block([[np.zeros((n, p)), B], [-C.T, np.zeros((n, m))]])
    Rt = np.block([[C, np.zeros((p, n))], [np.zeros((m, n)), B.T]])
    it = 0
    upper = float("inf")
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
        mids = [0.5 * (ws[i] + ws[i + 1]) for i in range(len(ws) - 1)] or [ws[0]]
        mids = mids + list(ws)
        new_lb, new_w = lb, wpk
        for w in mids:
            s = _sigma_max(A, B, C, D, w)
            if s > new_lb:
                new_lb, new_w = s, w
        if new_lb <= lb * (1 + rtol):
            upper = g  # cannot improve: spurious near-imaginary eigenvalues at the peak
            lb, wpk = max(lb, new_lb), new_w
            break
        lb, wpk = new_lb, new_w
    info = {"iterations": it, "wall_s": time.perf_counter() - t0}
    return NormResult(float(lb), "computed", "hamiltonian", None, (float(lb), float(upper)),
                      float(wpk), types.MappingProxyType(info))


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


def _coordinates(A, B, C, kind):
    """``(T, Tinv, info)`` for the state coordinates used in the SDP (``x = T x_s``)."""
    n = A.shape[0]
    if kind == "balanced":
        out = _scaling.balanced_transform(A, B, C)
        if out is not None:
            return out[0], out[1], {"coordinates": "balanced"}
        return None
    e = _scaling.balance_states(A, B, C)
    T = np.diag(2.0 ** e) if n else np.zeros((0, 0))
    Tinv = np.diag(2.0 ** -e) if n else np.zeros((0, 0))
    return T, Tinv, {"coordinates": "pow2", "scale_state_log2": e.tolist()}


def _hinf_norm_lmi(sys, rtol, solver_options, margin):
    t0 = time.perf_counter()
    A, B, C, D = _ss_data(sys)
    _require_stable(A)
    if A.shape[0] == 0:
        r = hinf_norm_hamiltonian(sys)
        return NormResult(r.value, "computed", "lmi", None, r.bounds, None, r.info)
    res = None
    for kind in ("pow2", "balanced"):
        coords = _coordinates(A, B, C, kind)
        if coords is None:
            continue
        r = _hinf_norm_lmi_attempt(A, B, C, D, coords, rtol, solver_options, margin)
        if res is None or (r.status == "certified" and (res.status != "certified"
                                                       or r.value < res.value)):
            res = r
        if res.status == "certified":
            break
    info = dict(res.info)
    info["wall_s"] = time.perf_counter() - t0
    return NormResult(res.value, res.status, res.method, res.certificate, res.bounds, None,
                      types.MappingProxyType(info))


def _hinf_norm_lmi_attempt(A, B, C, D, coords, rtol, solver_options, margin):
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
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
        while hi - lo > 0.25 * tol * hi:
            mid = 0.5 * (lo + hi)
            if _brl_ok(data, P, mid, margin):
                hi = mid
            else:
                lo = mid
        return hi
    lo, hi, step = base, None, tol
    for _ in range(60):
        cand = base * (1 + step)
        if _brl_ok(data, P, cand, margin):
            hi = cand
            break
        lo, step = cand, step * 4
    if hi is None:
        return base  # not certifiable with this P; the re-check will say so
    while hi - lo > 0.25 * tol * hi:
        mid = 0.5 * (lo + hi)
        if _brl_ok(data, P, mid, margin):
            hi = mid
        else:
            lo = mid
    return hi


def hinf_norm(sys, *, method: str = "lmi", rtol: float = 1e-7, solver_options=None,
              margin: float = DEFAULT_MARGIN) -> NormResult:
    """H∞ norm of a stable continuous-time system.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Stable system.
    method : {"lmi", "hamiltonian"}
        ``"lmi"``: bounded real lemma, γ minimised in one SDP, result certified;
        ``"hamiltonian"``: :func:`hinf_norm_hamiltonian`.
    rtol : float
        Relative accuracy; for ``"lmi"`` the bound is relaxed by at most ``10 rtol`` if the
        solver's γ does not verify.  In ``[1e-15, 1)``.
    solver_options : dict, optional
        Keyword arguments for ``cvxpy.Problem.solve`` (``solver`` defaults to CLARABEL).
    margin : float
        Verification margin (see :meth:`lmi.certificate.Certificate.verify`).

    Returns
    -------
    NormResult

    Raises
    ------
    ValueError
        If the system is unstable or ``method`` is unknown.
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
        Stable system with ``D = 0``.
    method : {"gramian", "lmi"}
        ``"gramian"``: ``sqrt(tr(C W Cᵀ))`` with the controllability Gramian ``W``;
        ``"lmi"``: the H2 LMI with ``tr Z`` minimised, certified.
    rtol : float
        Relative slack added to ``tr Z`` for the certified bound (``"lmi"``).
    solver_options : dict, optional
        Keyword arguments for ``cvxpy.Problem.solve``.
    margin : float
        Verification margin.

    Returns
    -------
    NormResult
        For ``"lmi"`` the certificate's ``value`` is ``nu`` (the squared bound).

    Raises
    ------
    ValueError
        If the system is unstable, ``D != 0`` (infinite H2 norm) or ``method`` is unknown.
    """
    _check_rtol(rtol)
    if method not in ("gramian", "lmi"):
        raise ValueError(f"`method` must be 'gramian' or 'lmi', got {method!r}")
    t0 = time.perf_counter()
    A, B, C, D = _ss_data(sys)
    if np.any(D != 0):
        raise ValueError("`sys` must be strictly proper (D = 0) for a finite H2 norm; got "
                         f"max|D| = {np.max(np.abs(D)):.3g}")
    _require_stable(A)
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    if n == 0:
        return NormResult(0.0, "computed", method, None, (0.0, 0.0))
    e = _scaling.balance_states(A, B, C)
    As, Bs, Cs = _scaling.apply_state_scaling(e, A, B, C)
    if method == "gramian":
        W = scipy.linalg.solve_continuous_lyapunov(As, -Bs @ Bs.T)
        val = float(np.sqrt(max(np.trace(Cs @ W @ Cs.T), 0.0)))
        return NormResult(val, "computed", "gramian", None, (val, val), None,
                          types.MappingProxyType({"wall_s": time.perf_counter() - t0}))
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
        return NormResult(None, cert.status, "lmi", cert, info=types.MappingProxyType(info))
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
    info["wall_s"] = time.perf_counter() - t0
    val = float(np.sqrt(cert.value))
    return NormResult(val, cert.status, "lmi", cert, (val, val), None,
                      types.MappingProxyType(info))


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
    e = _scaling.balance_states(A, B, C)
    As, Bs, Cs = _scaling.apply_state_scaling(e, A, B, C)
    w = _scaling.pow2(_scaling.characteristic_frequency(As)) if n else 1.0
    As, Bs = As / w, Bs / w
    c = _scaling.pow2(gamma)
    Cs, Ds, ts = Cs / c, D / c, t / (c * c)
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
