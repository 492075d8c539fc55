"""Output-feedback H2 synthesis by LMIs (Scherer, Gahinet & Chilali, IEEE TAC 42(7), 1997).

The first two block rows of the H∞ change-of-variables LMI with ``-I`` for ``-γI``, plus
``[[X, I, (C1X + D12Ĉ)ᵀ], [I, Y, (C1 + D12D̂C2)ᵀ], [*, *, Q]] > 0``, ``tr Q < ν`` and
``D11 + D12D̂D21 = 0``; the controller is reconstructed as for H∞ and the closed loop is
re-checked (eigenvalues, Gramian H2 norm, solver-free H2 certificate).
"""

from __future__ import annotations

import math
import time
import types
from typing import Mapping

import control
import cvxpy as cp
import numpy as np

from ._solver import solve as _solve
from ._synthesis_common import (CLOSED_LOOP_RTOL, SDP_STRICTNESS, XY_BOUND, H2SynthesisResult,
                                _apply_scaling, _balance_controller, _check_backoff,
                                _check_solver_options, _choose_scaling, _d22_controller,
                                _reconstruct, _ss, _unpack_plant, _unscale_controller)
from .certificate import DEFAULT_MARGIN, LmiConstraint, make_certificate
from .norms import h2_certificate, h2_norm, is_hurwitz
from .plant import GeneralizedPlant, lft_lower

__all__ = ["h2_synthesis", "H2_CONSTRAINTS"]

def _h2_lmi1(data, var, xp):
    A, B1, B2, C2, D21 = data["A"], data["B1"], data["B2"], data["C2"], data["D21"]
    X, Y, Ah, Bh, Ch, Dh = (var[k] for k in ("X", "Y", "Ah", "Bh", "Ch", "Dh"))
    nw = B1.shape[1]
    AD = A + B2 @ Dh @ C2
    r11 = xp.sym(A @ X + B2 @ Ch)
    r21 = Ah + AD.T
    r22 = xp.sym(Y @ A + Bh @ C2)
    r31 = (B1 + B2 @ Dh @ D21).T
    r32 = (Y @ B1 + Bh @ D21).T
    return -xp.block([[r11, r21.T, r31.T], [r21, r22, r32.T], [r31, r32, -xp.eye(nw)]])


def _h2_lmi2(data, var, xp):
    C1, C2, D12 = data["C1"], data["C2"], data["D12"]
    X, Y, Ch, Dh, Q = (var[k] for k in ("X", "Y", "Ch", "Dh", "Q"))
    n = X.shape[0]
    r31 = C1 @ X + D12 @ Ch
    r32 = C1 + D12 @ Dh @ C2
    return xp.block([[X, xp.eye(n), r31.T], [xp.eye(n), Y, r32.T], [r31, r32, Q]])


def _h2_trace(data, var, xp):
    Q = var["Q"]
    tr = Q[0, 0] * 0
    for i in range(Q.shape[0]):
        tr = tr + Q[i, i]
    out = xp.zeros(1, 1)
    out[0, 0] = var["nu"] - tr
    return out


def _h2_d11(data, var, xp):
    """Equality D11 + D12 D̂ D21 = 0 checked exactly as 'residual == 0'."""
    R = data["D11"] + data["D12"] @ var["Dh"] @ data["D21"]
    bad = any(v != 0 for v in np.asarray(R).ravel())
    out = xp.zeros(1, 1)
    out[0, 0] = out[0, 0] + (-1 if bad else 1)
    return out


H2_CONSTRAINTS = (
    LmiConstraint("h2_dynamics", _h2_lmi1, "-[[AX+XA'+..., *, *], [..., -I]] > 0"),
    LmiConstraint("h2_output", _h2_lmi2, "[[X, I, *], [I, Y, *], [C1X+D12Ĉ, C1+D12D̂C2, Q]] > 0"),
    LmiConstraint("h2_trace", _h2_trace, "nu - tr Q > 0"),
    LmiConstraint("h2_d11_zero", _h2_d11, "D11 + D12 D̂ D21 = 0 (exactly)"),
)


# --------------------------------------------------------------------------------------
# H2 synthesis
# --------------------------------------------------------------------------------------


def h2_synthesis(P, nmeas: int | None = None, ncon: int | None = None, *,
                 backoff: float = 0.01, drop_d11: bool = False,
                 solver_options: Mapping | None = None, margin: float = DEFAULT_MARGIN,
                 omega: float | None = None) -> H2SynthesisResult:
    """Output-feedback H2 synthesis by LMIs, with reconstruction and re-checks.

    Parameters
    ----------
    P : control.StateSpace or GeneralizedPlant
        Generalized plant with ``D22 = 0`` handled by loop transformation.
    nmeas, ncon : int
        As in :func:`hinf_synthesis`.
    backoff : float
        The final LMI is solved with ``ν = (1 + backoff)² ν*`` (in ``[0, 1]``).
    drop_d11 : bool
        Replace ``D11`` by zero explicitly (e.g. a biproper sensitivity weight whose H2 cost
        is infinite); otherwise ``D11 != 0`` raises.
    solver_options, margin, omega
        As in :func:`hinf_synthesis`.

    Returns
    -------
    H2SynthesisResult

    Raises
    ------
    ValueError
        If ``D11 != 0`` and ``drop_d11`` is False.
    """
    t0 = time.perf_counter()
    backoff = _check_backoff(backoff)
    _check_solver_options(solver_options)
    blk, nmeas, ncon, omega_p = _unpack_plant(P, nmeas, ncon)
    Pss = P.P if isinstance(P, GeneralizedPlant) else P
    if np.any(blk.D11 != 0):
        if not drop_d11:
            raise ValueError("H2 synthesis needs D11 = 0 (the H2 cost is infinite otherwise, "
                             f"max|D11| = {np.max(np.abs(blk.D11)):.3g}); pass drop_d11=True "
                             "to design for the plant with D11 removed")
        blk = blk._replace(D11=np.zeros_like(blk.D11))
        Pd = np.array(Pss.D, dtype=float)
        Pd[:blk.D11.shape[0], :blk.D11.shape[1]] = 0.0
        Pss = control.ss(Pss.A, Pss.B, Pss.C, Pd)
    sc = _choose_scaling(blk, omega if omega is not None else omega_p)
    blk_s = _apply_scaling(blk, sc)
    D22_s = blk_s.D22
    b = blk_s._replace(D22=np.zeros_like(D22_s))
    A, B1, B2, C1, C2, D11, D12, D21, _ = b
    n, nw, nz = A.shape[0], B1.shape[1], C1.shape[0]
    X = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((n, n), symmetric=True)
    Ah = cp.Variable((n, n))
    Bh = cp.Variable((n, nmeas))
    Ch = cp.Variable((ncon, n))
    Dh = cp.Variable((ncon, nmeas))
    Q = cp.Variable((nz, nz), symmetric=True)
    r11 = A @ X + B2 @ Ch
    r11 = r11 + r11.T
    r21 = Ah + (A + B2 @ Dh @ C2).T
    r22 = Y @ A + Bh @ C2
    r22 = r22 + r22.T
    r31 = (B1 + B2 @ Dh @ D21).T
    r32 = (Y @ B1 + Bh @ D21).T
    L1 = cp.bmat([[r11, r21.T, r31.T], [r21, r22, r32.T], [r31, r32, -np.eye(nw)]])
    L1 = 0.5 * (L1 + L1.T)
    q31 = C1 @ X + D12 @ Ch
    q32 = C1 + D12 @ Dh @ C2
    L2 = cp.bmat([[X, np.eye(n), q31.T], [np.eye(n), Y, q32.T], [q31, q32, Q]])
    L2 = 0.5 * (L2 + L2.T)
    s = SDP_STRICTNESS
    cons = [L1 << -s * np.eye(2 * n + nw), L2 >> s * np.eye(2 * n + nz)]
    # D11 + D12 D̂ D21 = 0: with D11 = 0, D12 of full column rank and D21 of full row rank the
    # only solution is D̂ = 0 — impose it exactly so that the certificate holds exactly.
    dh_zero = (not np.any(D11) and np.linalg.matrix_rank(D12) == ncon
               and np.linalg.matrix_rank(D21) == nmeas)
    cons.append(Dh == 0 if dh_zero else D11 + D12 @ Dh @ D21 == 0)
    info = {"scale_omega": sc.omega, "scale_state_log2": sc.e.tolist(), "drop_d11": drop_d11}
    prob1 = cp.Problem(cp.Minimize(cp.trace(Q)),
                       cons + [X << XY_BOUND * np.eye(n), Y << XY_BOUND * np.eye(n)])
    st1, t1, solver = _solve(prob1, solver_options)
    info.update(stage1_status=st1, stage1_s=t1)
    if prob1.value is None or st1 not in ("optimal", "optimal_inaccurate"):
        stt = "infeasible" if st1 in ("infeasible", "infeasible_inaccurate") else "solver_failed"
        return H2SynthesisResult(controller=None, status=stt,
                                 message=f"H2 minimisation: solver status {st1!r}",
                                 info=types.MappingProxyType(info))
    # The H2 norm is invariant to the frequency scaling only up to sqrt(ω): with
    # A_s = A/ω, B1_s = B1/ω the scaled cost is ν/ω.
    nu_opt_s = float(np.trace(Q.value))
    names = ("X", "Y", "Ah", "Bh", "Ch", "Dh", "Q")
    vars_cp = (X, Y, Ah, Bh, Ch, Dh, Q)
    vals1 = {k: np.array(v.value, dtype=float) for k, v in zip(names, vars_cp)}
    # stage 2: below ν_b keep I - XY away from singular (as for H∞); back-off doubled on
    # failure
    kap = cp.Variable()
    nu_par = cp.Parameter(nonneg=True)
    Ck = cp.bmat([[X, kap * np.eye(n)], [kap * np.eye(n), Y]])
    prob2 = cp.Problem(cp.Maximize(kap), cons + [cp.trace(Q) <= nu_par,
                                                 0.5 * (Ck + Ck.T) >> 0, kap >= 1 + 1e-3,
                                                 X << XY_BOUND * np.eye(n),
                                                 Y << XY_BOUND * np.eye(n)])
    data = {k: np.asarray(getattr(b, k)) for k in
            ("A", "B1", "B2", "C1", "C2", "D11", "D12", "D21")}
    h2_opt = math.sqrt(nu_opt_s * sc.omega)
    result = None
    for k in range(4):
        bo = backoff * 2 ** k
        nu_b = (1 + bo) ** 2 * nu_opt_s
        nu_par.value = (1 + 0.5 * bo) ** 2 * nu_opt_s
        st2, t2, _ = _solve(prob2, solver_options)
        if st2 in ("optimal", "optimal_inaccurate") and all(v.value is not None
                                                            for v in vars_cp):
            vals = {kk: np.array(v.value, dtype=float) for kk, v in zip(names, vars_cp)}
            st_used = st2
        else:  # fall back on the stage-1 solution at the backed-off ν
            vals, st_used = {kk: v.copy() for kk, v in vals1.items()}, st1
        info.update(stage2_status=st2, stage2_s=t2, backoff_used=bo)
        result = _finish_h2(b, vals, st_used, nu_b, h2_opt, dh_zero, data, solver, margin,
                            sc, D22_s, Pss, nmeas, ncon, info, t0)
        if result.status == "certified":
            break
    return result


def _finish_h2(b, vals, st_used, nu_b, h2_opt, dh_zero, data, solver, margin, sc, D22_s, Pss,
               nmeas, ncon, info, t0):
    info = dict(info)
    for k in ("X", "Y", "Q"):
        vals[k] = 0.5 * (vals[k] + vals[k].T)
    if dh_zero:
        vals["Dh"] = np.zeros_like(vals["Dh"])
    vals["nu"] = nu_b
    lmi_cert = make_certificate(kind="h2_synthesis", solver_status=st_used, solver=solver,
                                data=data, variables=vals, constraints=H2_CONSTRAINTS,
                                value=nu_b, margin=margin,
                                message=f"H2 synthesis LMIs, ν = {nu_b:.9g} (scaled data)")
    h2_b = math.sqrt(nu_b * sc.omega)
    (Ak, Bk, Ck, Dk), M, N, cond_xy = _reconstruct(b, vals)
    Ab, Bb, Cb, Db = _balance_controller(Ak, Bk, Ck, Dk)
    cl_cert = None
    try:
        Pb = control.ss(b.A, np.hstack([b.B1, b.B2]), np.vstack([b.C1, b.C2]),
                        np.block([[b.D11, b.D12], [b.D21, b.D22]]))
        CLs = lft_lower(Pb, control.ss(Ab, Bb, Cb, Db), nmeas, ncon)
        if is_hurwitz(CLs.A) and not np.any(np.asarray(CLs.D)):
            cl_cert = h2_certificate(CLs, nu_b, margin=margin)
    except (np.linalg.LinAlgError, ValueError):
        cl_cert = None
    Ak, Bk, Ck, Dk = _d22_controller(Ak, Bk, Ck, Dk, D22_s)
    Ak, Bk, Ck, Dk = _unscale_controller(Ak, Bk, Ck, Dk, sc)
    Ak, Bk, Ck, Dk = _balance_controller(Ak, Bk, Ck, Dk)
    K = _ss(Ak, Bk, Ck, Dk)
    h2cl, stable = None, False
    try:
        CL = lft_lower(Pss, K, nmeas, ncon)
        stable = is_hurwitz(CL.A)
        Dcl = np.array(CL.D)
        if stable:
            CL0 = control.ss(CL.A, CL.B, CL.C, np.where(np.abs(Dcl) < 1e-12 * max(
                1.0, np.abs(Dcl).max(initial=0)), 0.0, Dcl))
            h2cl = h2_norm(CL0).value if not np.any(CL0.D) else float("inf")
    except (np.linalg.LinAlgError, ValueError):
        stable = False
    reasons = []
    if not stable:
        reasons.append("closed loop not stable")
    elif h2cl is None or h2cl > h2_b * (1 + CLOSED_LOOP_RTOL):
        reasons.append(f"closed-loop H2 norm {h2cl} exceeds {h2_b:.6g}")
    elif cl_cert is None or not cl_cert.certified:
        reasons.append("closed-loop H2 certificate: " +
                       (cl_cert.message if cl_cert is not None else "not obtained"))
    if not reasons:
        status = "certified"
        msg = (f"closed loop stable, ||T_zw||₂ = {h2cl:.6g} <= {h2_b:.6g} (H2 certificate "
               f"verified); synthesis LMIs: {lmi_cert.status}")
    else:
        status = "not_certified"
        msg = "; ".join(reasons) + f"; synthesis LMIs: {lmi_cert.status}"
    info["lmi_certificate"] = lmi_cert
    info["wall_s"] = time.perf_counter() - t0
    return H2SynthesisResult(controller=K, h2_lmi=h2_b, h2_opt=h2_opt, h2_closed_loop=h2cl,
                             status=status, certificate=cl_cert, lmi_certificate=lmi_cert,
                             closed_loop_stable=bool(stable), cond_XY=cond_xy,
                             cond_M=float(np.linalg.cond(M)), cond_N=float(np.linalg.cond(N)),
                             message=msg, info=types.MappingProxyType(info))
