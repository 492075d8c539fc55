"""Change-of-variables H∞ LMIs in balanced coordinates of the elimination solution.

Why: on plants whose modes span many decades (slow unstable poles ε, cheap control through a
tiny W2) the elimination solution ``(R, S)`` of Gahinet & Apkarian (IJRNC 1994, Thm 4.3)
spans about 10⁻⁴…10¹⁰, and the change-of-variables LMIs of Scherer, Gahinet & Chilali
(IEEE TAC 1997) with ``X, Y ⪯ 10⁶ I`` are infeasible near the optimum, or Clarabel fails on
them.  ``X = R`` and ``Y = S`` are a feasible pair of the change-of-variables LMIs (the
elimination lemma), so coordinates in which that pair is well conditioned exist:

1. centre: at ``γ_c`` slightly above γ*, maximise the common margin of the elimination LMIs
   in the normalised variables ``R = T1 R̃ T1ᵀ``, ``S_uu = T2 S̃ T2ᵀ``;
2. complete ``S`` on the known (measured) states by ``β I`` with β ten times the least value
   that keeps ``[[R, I], [I, S]] ≻ 0`` (those states drop out of the second elimination LMI);
3. balance: the state similarity ``x = T x̃`` with ``T⁻¹ R T⁻ᵀ = Tᵀ S T = Σ`` (``R = L Lᵀ``,
   ``Lᵀ S L = U Σ² Uᵀ``, ``T = L U Σ^-½``), so the coupling becomes ``σ_i > 1``;
4. solve the change-of-variables LMIs for the plant in these coordinates, at
   ``γ_d > γ_c``, in the normalised variables ``X = Σ^½ X̃ Σ^½``, ``Y = Σ^½ Ỹ Σ^½`` with
   the congruence ``diag(Σ^-½, Σ^-½, I, I)`` (``X̃ = Ỹ = I`` is the balanced elimination
   point), maximising the LMI margin with ``X̃, Ỹ ⪯ 10 I``;
5. reconstruct the controller there; it is an input-output object, so it serves the plant in
   its original coordinates unchanged.

On badly scaled realisations the elimination γ* itself can be high; :func:`refine_gamma`
minimises γ with the change-of-variables LMIs in balanced coordinates of its centred solution.

The closed loop with the delivered controller is then certified on the original (exactly
scaled) data: in the coordinates ``x̂ = W x``, ``W = Lᵀ diag(T⁻¹, I)`` with ``P_cl = L Lᵀ`` the
LMIs' closed-loop Lyapunov matrix (:func:`closed_loop_lyapunov`), ``P̂`` comes from the perturbed
bounded-real Riccati equation or the bounded-real SDP, and ``P = Wᵀ P̂ W`` is formed and proved
in exact rational arithmetic (:func:`exact_brl_certificate`), so rounding in ``W`` cannot make
the certificate wrong, only fail.
"""

from __future__ import annotations

import types
from fractions import Fraction

import control
import cvxpy as cp
import numpy as np

from ._solver import solve as _solve
from ._synthesis_common import SDP_STRICTNESS
from .certificate import (Certificate, Verification, exact_xp, _apply_pow2, _pow2_scaling,
                          _readonly)
from .exact import is_positive_definite_exact
from .norms import BRL_CONSTRAINTS, brl_certificate

__all__ = ["balanced_change_of_variables", "closed_loop_lyapunov", "exact_brl_certificate",
           "refine_gamma"]

#: S on the known states: this multiple of the least value keeping the coupling positive.
BETA_FACTOR = 10.0
#: Bound on the normalised X̃, Ỹ.
NORMALISED_BOUND = 10.0
_OK = ("optimal", "optimal_inaccurate")


def _complete_S(R, S_uu, Eu, Ek):
    """Full S = Eu S_uu Euᵀ + β Ek Ekᵀ with [[R, I], [I, S]] ≻ 0 (β = BETA_FACTOR × least)."""
    Q = np.linalg.inv(R)
    Quu, Qku, Qkk = Eu.T @ Q @ Eu, Ek.T @ Q @ Eu, Ek.T @ Q @ Ek
    if Ek.shape[1] == 0:
        return Eu @ S_uu @ Eu.T, 0.0
    G = S_uu - Quu
    G = 0.5 * (G + G.T)
    if np.linalg.eigvalsh(G)[0] <= 0:
        raise np.linalg.LinAlgError("coupling [[R, I], [I, S]] not positive on the unknown states")
    H = Qkk + Qku @ np.linalg.solve(G, Qku.T)
    beta = BETA_FACTOR * max(float(np.linalg.eigvalsh(0.5 * (H + H.T))[-1]), 1e-300)
    return Eu @ S_uu @ Eu.T + beta * (Ek @ Ek.T), beta


def _balancing(R, S):
    """T, σ with T⁻¹ R T⁻ᵀ = Tᵀ S T = diag(σ)."""
    L = np.linalg.cholesky(R)
    M = L.T @ S @ L
    lam, U = np.linalg.eigh(0.5 * (M + M.T))
    if lam[0] <= 0:
        raise np.linalg.LinAlgError("S is not positive definite")
    sig = np.sqrt(lam)
    return (L @ U) / np.sqrt(sig)[None, :], sig


def _cov_normalised(bt, sig, gamma, solver_options, minimise=False):
    """Change-of-variables LMIs for the balanced plant ``bt`` in normalised variables.

    Maximises the LMI margin at ``gamma``, or (``minimise``) minimises γ; returns
    ``(status, variables, margin or γ, wall_s)``.
    """
    A, B1, B2, C1, C2, D11, D12, D21 = (bt.A, bt.B1, bt.B2, bt.C1, bt.C2, bt.D11, bt.D12,
                                         bt.D21)
    n, nw, nz, ny, nu = A.shape[0], B1.shape[1], C1.shape[0], C2.shape[0], B2.shape[1]
    sh, shi = np.sqrt(sig), 1.0 / np.sqrt(sig)
    Xt = cp.Variable((n, n), symmetric=True)
    Yt = cp.Variable((n, n), symmetric=True)
    Ah = cp.Variable((n, n))
    Bh = cp.Variable((n, ny))
    Ch = cp.Variable((nu, n))
    Dh = cp.Variable((nu, ny))
    tm = cp.Variable()
    g = cp.Variable()
    if minimise:
        gamma = g
    A_r = shi[:, None] * A * sh[None, :]          # Σ^-½ A Σ^½  (X-side coordinates)
    A_l = sh[:, None] * A * shi[None, :]          # Σ^½ A Σ^-½  (Y-side coordinates)
    W = shi[:, None] * shi[None, :]

    def sym(M):
        return M + M.T

    r11 = sym(A_r @ Xt + (shi[:, None] * B2) @ Ch)
    r21 = Ah + shi[:, None] * A.T * shi[None, :] + cp.multiply(W, (B2 @ Dh @ C2).T)
    r22 = sym(Yt @ A_l + Bh @ (C2 * shi[None, :]))
    r31 = ((B1 + B2 @ Dh @ D21).T) @ np.diag(shi)
    r32 = (Yt @ (sh[:, None] * B1) + Bh @ D21).T
    r41 = (C1 * sh[None, :]) @ Xt + D12 @ Ch
    r42 = (C1 + D12 @ Dh @ C2) @ np.diag(shi)
    r43 = D11 + D12 @ Dh @ D21
    L = cp.bmat([[r11, r21.T, r31.T, r41.T], [r21, r22, r32.T, r42.T],
                 [r31, r32, -gamma * np.eye(nw), r43.T], [r41, r42, r43, -gamma * np.eye(nz)]])
    Cpl = cp.bmat([[Xt, np.diag(1.0 / sig)], [np.diag(1.0 / sig), Yt]])
    N = 2 * n + nw + nz
    bounds = [Xt << NORMALISED_BOUND * np.eye(n), Yt << NORMALISED_BOUND * np.eye(n)]
    if minimise:
        s = SDP_STRICTNESS
        prob = cp.Problem(cp.Minimize(g), [0.5 * (L + L.T) << -s * np.eye(N),
                                           0.5 * (Cpl + Cpl.T) >> s * np.eye(2 * n)] + bounds)
    else:
        prob = cp.Problem(cp.Maximize(tm), [0.5 * (L + L.T) << -tm * np.eye(N),
                                            0.5 * (Cpl + Cpl.T) >> tm * np.eye(2 * n),
                                            tm <= 1] + bounds)
    status, t, _ = _solve(prob, solver_options)
    if minimise:
        tm = g
    if status not in _OK or any(v.value is None for v in (Xt, Yt, Ah, Bh, Ch, Dh, tm)):
        return status, None, None, t
    S = np.diag(sh)
    X = S @ (0.5 * (Xt.value + Xt.value.T)) @ S
    Y = S @ (0.5 * (Yt.value + Yt.value.T)) @ S
    v = {"X": 0.5 * (X + X.T), "Y": 0.5 * (Y + Y.T), "Ah": S @ Ah.value @ S,
         "Bh": S @ Bh.value, "Ch": Ch.value @ S, "Dh": np.array(Dh.value, dtype=float)}
    return status, v, float(tm.value), t


def balanced_change_of_variables(pp, ws, gamma_c, gamma_d, cz, solver_options, normalisers,
                                 RS=None, gamma_low=None):
    """Controller variables of the change-of-variables LMIs in balanced coordinates.

    Parameters
    ----------
    pp : lmi.hinf._Prepared
        Scaled, augmented plant (``D22 = 0``).
    ws : lmi.hinf.HinfWorkspace
        Compiled elimination problems.
    gamma_c, gamma_d : float
        Levels of the centring (elimination) and of the change-of-variables LMIs,
        ``γ* < gamma_c < gamma_d`` (unscaled z).
    cz : float
        Power-of-two scaling of z (the SDPs see ``γ / cz``).
    solver_options : dict or None
        For ``cvxpy.Problem.solve``.
    normalisers : tuple or None
        ``(T1, T2)`` from the γ minimisation (see :class:`lmi.hinf.EliminationProblem`).
    RS : tuple, optional
        ``(R, S)`` to balance instead of the centred elimination solution (from
        :func:`refine_gamma`); the elimination centring is the fallback.
    gamma_low : float, optional
        A second, lower centring level (just above γ*), tried last.

    Returns
    -------
    status : str
        Solver status of the change-of-variables SDP (or of the failed earlier stage).
    v : dict or None
        ``X, Y, Ah, Bh, Ch, Dh`` in the balanced coordinates, for the plant ``bt``.
    bt : PlantBlocks or None
        The plant (z scaled by ``1/cz``) in the balanced coordinates.
    info : dict
        ``T``, ``sigma``, ``beta``, margins, timings.
    """
    from .hinf import EliminationProblem

    b = pp.blk_a0
    bz = b._replace(C1=b.C1 / cz, D11=b.D11 / cz, D12=b.D12 / cz)
    N12, N21 = EliminationProblem.kernels(bz)
    prob = ws.elimination(b.A.shape[0], b.B1.shape[1], b.C1.shape[0], N12.shape[1],
                          N21.shape[1], pp.known)
    info = {"route": "balanced"}
    n = b.A.shape[0]
    Ek = np.eye(n)[:, list(pp.known)]

    def from_elimination(level):
        st, margin, R, S_uu, t1 = None, None, None, None, 0.0
        for Tn in ([normalisers, None] if normalisers is not None else [None]):
            try:
                prob.set_data(bz, N12, N21, *(Tn if Tn is not None else (None, None)))
            except np.linalg.LinAlgError:
                continue
            st, margin, R, S_uu, dt = prob.centre(level / cz, solver_options)
            t1 += dt
            if margin is not None and margin > 0:
                break
        info.update(centre_status=st, centre_margin=margin, centre_s=t1, centre_gamma=level)
        if R is None or margin is None or margin <= 0:
            raise np.linalg.LinAlgError(f"centring: {st}")
        S, beta = _complete_S(R, S_uu, prob.Eu, Ek)
        info["beta"] = beta
        return R, S

    sources = ([("refine_gamma", lambda: RS)] if RS is not None else []) + [
        ("elimination", lambda: from_elimination(gamma_c))]
    if gamma_low is not None and gamma_low < gamma_c:
        # coordinates from a centre closer to γ*: there the change-of-variables SDP is
        # better conditioned in the direction that becomes singular at the optimum
        sources.append(("elimination near optimum", lambda: from_elimination(gamma_low)))
    status = "no balancing"
    for name, get in sources:
        try:
            T, sig = _balancing(*get())
        except np.linalg.LinAlgError as err:
            status = f"balancing ({name}): {err}"
            continue
        Ti = np.linalg.inv(T)
        bt = bz._replace(A=Ti @ bz.A @ T, B1=Ti @ bz.B1, B2=Ti @ bz.B2, C1=bz.C1 @ T,
                         C2=bz.C2 @ T)
        st2, v, m2, t2 = _cov_normalised(bt, sig, gamma_d / cz, solver_options)
        info.update(source=name, sigma=sig.tolist(), cond_T=float(np.linalg.cond(T)), T=T,
                    cov_status=st2, cov_margin=m2, cov_s=t2)
        if v is not None and m2 is not None and m2 > 0:
            return st2, v, bt, info
        status = st2 if v is None else f"{st2} with margin {m2}"
    return status, None, None, info


def closed_loop_lyapunov(v, M, N):
    """Closed-loop Lyapunov matrix ``P = [[Y, N], [Nᵀ, Nᵀ(Y - X⁻¹)⁻¹N]]`` of the change of variables.

    ``P⁻¹ = [[X, M], [Mᵀ, *]]`` with ``M Nᵀ = I - XY``; for the controller reconstructed
    from the same variables, the bounded real lemma of the closed loop (3×3 block form, level
    γ of the LMIs) holds with this ``P`` (Scherer, Gahinet & Chilali 1997).
    """
    X, Y = v["X"], v["Y"]
    # -Nᵀ X M⁻ᵀ = Nᵀ (Y - X⁻¹)⁻¹ N (Schur complement of P⁻¹'s (1,1) block); the second form
    # is positive by construction and does not cancel
    G = Y - np.linalg.inv(X)
    Z = N.T @ np.linalg.solve(0.5 * (G + G.T), N)
    P = np.block([[Y, N], [N.T, 0.5 * (Z + Z.T)]])
    return 0.5 * (P + P.T)


def _exact_check(data, Pt, W, t, margin):
    """Prove P = Wᵀ P̃ W ≻ 0 and the Schur-form BRL at t exactly on ``data``."""
    Pt = np.asarray(Pt, dtype=float)
    Pt = 0.5 * (Pt + Pt.T)                  # exactly symmetric in float
    We = exact_xp.asarray(W)
    Pe = We.T @ exact_xp.asarray(Pt) @ We   # exactly symmetric: P̃ is
    var_e = {"P": Pe, "t": Fraction(t)}
    data_e = {k: exact_xp.asarray(v) for k, v in data.items()}
    failed, mins = [], {}
    m = Fraction(margin)
    for c in BRL_CONSTRAINTS:
        F = np.asarray(c.builder(data_e, var_e, exact_xp), dtype=object)
        Ff = np.asarray(F, dtype=float)
        e = _pow2_scaling(Ff)
        mins[c.name] = float(np.linalg.eigvalsh(_apply_pow2(0.5 * (Ff + Ff.T), e, False))[0])
        try:
            ok, _ = is_positive_definite_exact(_apply_pow2(F, e, True)
                                               - m * exact_xp.eye(F.shape[0]))
        except ValueError:
            ok = False
        if not ok:
            failed.append(c.name)
    return var_e, failed, mins


def refine_gamma(pp, ws, gamma0, cz, solver_options, normalisers, *, steps=2,
                 step_up=1e-4):
    """Improve an estimate of γ* by minimising γ in balanced coordinates.

    Each step centres at ``γ (1 + step_up)`` (the elimination LMIs the first time, then the
    change-of-variables LMIs, whose ``X, Y`` are a feasible ``R, S``), balances, and
    minimises γ of the change-of-variables LMIs with ``X̃, Ỹ ⪯ 10 I`` in the new
    coordinates.  A feasible point there proves that a controller with that level exists
    (the closed loop is certified separately).

    Returns
    -------
    gamma : float
        The smallest level found (``gamma0`` if no step succeeded).
    log : list of dict
    RS : tuple or None
        ``(R, S)`` (full ``S``) of the last centred change-of-variables point, a good
        starting point for :func:`balanced_change_of_variables`.
    """
    from .hinf import EliminationProblem

    b = pp.blk_a0
    bz = b._replace(C1=b.C1 / cz, D11=b.D11 / cz, D12=b.D12 / cz)
    n = b.A.shape[0]
    Ek = np.eye(n)[:, list(pp.known)]
    N12, N21 = EliminationProblem.kernels(bz)
    prob = ws.elimination(n, b.B1.shape[1], b.C1.shape[0], N12.shape[1], N21.shape[1],
                          pp.known)
    best, log = float(gamma0), []
    RS, RS_out = None, None
    for k in range(steps):
        gc = best * (1 + step_up)
        try:
            if RS is None:
                prob.set_data(bz, N12, N21, *(normalisers if normalisers is not None
                                              else (None, None)))
                st, m, R, S_uu, _ = prob.centre(gc / cz, solver_options)
                if m is None or m <= 0:
                    log.append({"step": k, "stage": "centre", "status": st})
                    break
                S, _ = _complete_S(R, S_uu, prob.Eu, Ek)
            else:
                R, S = RS
            T, sig = _balancing(R, S)
        except np.linalg.LinAlgError as err:
            log.append({"step": k, "stage": "balance", "status": str(err)})
            break
        Ti = np.linalg.inv(T)
        bt = bz._replace(A=Ti @ bz.A @ T, B1=Ti @ bz.B1, B2=Ti @ bz.B2, C1=bz.C1 @ T,
                         C2=bz.C2 @ T)
        st, v, g, _ = _cov_normalised(bt, sig, None, solver_options, minimise=True)
        log.append({"step": k, "stage": "minimise", "status": st,
                    "gamma": None if g is None else g * cz})
        if v is None or st != "optimal":
            break
        best = min(best, g * cz)
        # the centred change-of-variables point just above the new level: its X, Y are a
        # feasible (R, S) for the next balancing
        st, v, m, _ = _cov_normalised(bt, sig, best * (1 + step_up) / cz, solver_options)
        if v is None or m is None or m <= 0:
            break
        RS = (T @ v["X"] @ T.T, Ti.T @ v["Y"] @ Ti)
        RS_out = RS
    return best, log, RS_out


def exact_brl_certificate(sys, gamma, W, *, margin: float = 0.0) -> Certificate:
    """Bounded-real certificate ``||G||∞ < gamma`` with ``P = Wᵀ P̃ W`` proved exactly.

    ``P̃`` is computed for the system in the coordinates ``x̃ = W x`` (in float64), first from
    the perturbed Riccati equation (:func:`lmi.norms.brl_certificate`, no solver), else from
    the bounded-real SDP (:func:`lmi.norms.hinf_norm`, ``method="lmi"``).  ``P`` is then formed
    from the float entries of ``W`` and ``P̃`` in exact rational arithmetic, and both LMIs
    (``P ≻ 0`` and the Schur form of the bounded real lemma with ``t = γ²``) are proved on
    the *original* data by fraction-free elimination after the exact power-of-two
    equilibration of :meth:`lmi.certificate.Certificate.verify`.  Rounding in ``W`` or in
    the transformed data can make the proof fail, never make it wrong.

    Parameters
    ----------
    sys : control.StateSpace
        Stable system.
    gamma : float
        Bound to certify (> 0).
    W : numpy.ndarray
        Nonsingular state transformation (``x̃ = W x``), ideally one in which the closed
        loop's Lyapunov matrix is well conditioned.
    margin : float
        Margin of the exact test on the equilibrated matrices; 0 (default) proves the strict
        inequalities themselves.

    Returns
    -------
    Certificate
        ``kind="hinf_norm"``; status ``certified`` iff the exact test passed; the variable
        ``P`` is an exact (``Fraction``) array and ``verify(exact=True, margin=0)`` repeats the
        proof (the float64 ``verify()`` may fail on it: ``P`` is badly conditioned).
    """
    from .norms import hinf_norm

    if not (np.isfinite(gamma) and gamma > 0):
        raise ValueError(f"`gamma` must be a positive finite float, got {gamma}")
    A, B, C, D = (np.asarray(getattr(sys, k), dtype=float) for k in "ABCD")
    data = {"A": A, "B": B, "C": C, "D": D}
    t = float(gamma) ** 2
    Wi = np.linalg.inv(W)
    sys_t = control.ss(W @ A @ Wi, W @ B, C @ Wi, D)
    tried = []
    candidates = []
    try:
        ct = brl_certificate(sys_t, gamma)
        if ct.variables and ct.variables.get("P") is not None:
            candidates.append(("Riccati equation", ct.variables["P"]))
        else:
            tried.append(f"Riccati: {ct.message}")
    except (np.linalg.LinAlgError, ValueError) as err:
        tried.append(f"Riccati: {err}")

    def sdp_candidate():
        try:
            nr = hinf_norm(sys_t, method="lmi")
        except (np.linalg.LinAlgError, ValueError) as err:
            tried.append(f"SDP: {err}")
            return None
        c = nr.certificate
        if c is None or not c.variables or c.variables.get("P") is None:
            tried.append(f"SDP: {nr.status}")
            return None
        # certified at its own t <= γ²; the Schur-form BRL is monotone in t
        return np.asarray(c.variables["P"], dtype=float)

    for k in range(2):
        if k == 1:
            Ps = sdp_candidate()
            if Ps is None:
                break
            candidates.append(("bounded-real SDP", Ps))
        if k >= len(candidates):
            continue
        source, Pt = candidates[k]
        var_e, failed, mins = _exact_check(data, Pt, W, t, margin)
        msg = (f"||G||∞ < {gamma:.9g}: P = WᵀP̃W, P̃ from the {source} in coordinates "
               f"x̃ = W x (cond W = {np.linalg.cond(W):.3g}), "
               + ("proved exactly" if not failed else f"failed exactly: {', '.join(failed)}")
               + f" (margin {margin:g})")
        ver = Verification(not failed, True, margin, types.MappingProxyType(mins),
                           tuple(failed), msg)
        if not failed:
            return Certificate("hinf_norm", "certified", t, margin, "optimal", "exact",
                               _readonly(data), _readonly({"P": var_e["P"], "t": t}), BRL_CONSTRAINTS, ver, msg,
                               types.MappingProxyType({"W": W, "source": source}))
        tried.append(msg)
    return Certificate("hinf_norm", "not_certified", t, margin, None, "exact", _readonly(data),
                       _readonly({"P": None, "t": t}), BRL_CONSTRAINTS, None,
                       "; ".join(tried) or "no candidate P̃")
