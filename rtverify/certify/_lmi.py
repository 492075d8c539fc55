"""LMI robust stability of the normal-axis loop over a τ_m interval and every configuration.

Model: A(θ, κ) = A00 + θ A1 + κ Aκ (``normal_axis_affine``), θ = 1/τ_m ∈ [θ_a, θ_b] and
κ' = K_e/m_n ∈ [κ_min, κ_max] (the whole range along the circle). Certificate: a Lyapunov
matrix P(θ, κ) = P0 + θ P1 + κ P2 with

    P ≻ 0,  A(θ_i, κ_k)ᵀ P + P A(θ_i, κ_k) ± r P2 ≺ 0  at every vertex (θ_i, κ_k, ±r),
    A1ᵀ P1 + P1 A1 ⪰ 0,  Aκᵀ P2 + P2 Aκ ⪰ 0  (multiconvexity),

(Gahinet, Apkarian & Chilali 1996), where r bounds |κ̇| along the trajectory (the term
±r P2 is Ṗ). With P2 = 0 (``kappa_rate_1_s3=None``) P is common in κ and certifies the
loop for *any* time variation of the configuration; with P1 = 0 also for time-varying τ_m.
Every constant τ_m in the interval is covered.

Numerics (LMI_NOTES pitfalls 1–3, 9): time is scaled by ω_s (A/ω_s) and the states by a
diagonal balancing of the central vertex, strictness is a margin ε on normalised data
(P ⪰ I), and the result is re-checked after the solver returns — eigenvalues of every LMI
block with a relative margin — independently of the solver status. The status is one of
``certified``, ``not_certified`` (solver returned a point that fails the re-check),
``infeasible`` (solver: infeasible), ``solver_failed``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np
import scipy.linalg as sla

from lmi.exact import rational_inverse, rational_matmul
from rtverify.certify._linear import normal_axis_affine
from rtverify.controller import ForceController

__all__ = ["LmiStability", "robust_stability_lmi", "lmi_library_crosscheck"]


@dataclass(frozen=True)
class LmiStability:
    """Result of the robust-stability LMI.

    Attributes
    ----------
    status : str
        ``certified`` / ``not_certified`` / ``infeasible`` / ``solver_failed``.
    tau_interval_s : tuple of float
        τ_m interval (s).
    kappa_interval_1_s2 : tuple of float
        Configuration range κ' (1/s²).
    kappa_rate_1_s3 : float or None
        Bound on |κ̇| used (None: arbitrary variation, P common in κ).
    parameter_dependent : bool
        P affine in θ = 1/τ_m.
    min_margin : float
        Smallest slack −λ_max(AᵀP + PA) − eps/2 of the re-check (≥ 0 when certified).
    solver_status : str
    P0, P1, P2 : ndarray
        Lyapunov matrices in the scaled coordinates, P = P0 + θ̃ P1 + κ̃ P2 with
        θ̃ = θ/ω_s, κ̃ = κ/ω_s², states x̃ = D⁻¹ x.
    scaling : ndarray
        (D, ω_s) concatenated.
    wall_s : float
    """

    status: str
    tau_interval_s: tuple
    kappa_interval_1_s2: tuple
    kappa_rate_1_s3: float | None
    parameter_dependent: bool
    min_margin: float
    solver_status: str
    P0: np.ndarray = field(repr=False, default=None)
    P1: np.ndarray = field(repr=False, default=None)
    P2: np.ndarray = field(repr=False, default=None)
    scaling: np.ndarray = field(repr=False, default=None)
    wall_s: float = 0.0
    transform: np.ndarray = field(repr=False, default=None)
    eps: float | None = None
    formulation: str = "balanced"

    @property
    def certified(self) -> bool:
        """True iff the re-check passed."""
        return self.status == "certified"

    def verify(self, controller: ForceController, *, stiffness_N_per_m: float = 1.0e6,
               eps: float = 1e-5) -> bool:
        """Re-check the stored matrices against the model, without the solver.

        Returns True iff every vertex LMI holds with half the strictness ``eps`` it was posed
        with and the multiconvexity conditions hold (see ``_recheck``).
        """
        if self.P0 is None:
            return False
        eps = eps if self.eps is None else self.eps
        if self.transform is not None:
            verts, A1s, Aks = _exact_vertices(controller, self.tau_interval_s,
                                              self.kappa_interval_1_s2, stiffness_N_per_m,
                                              self.transform, self.scaling[-1])
        else:
            verts, A1s, Aks = _scaled_vertices(controller, self.tau_interval_s,
                                               self.kappa_interval_1_s2, stiffness_N_per_m,
                                               self.scaling)
        ws = self.scaling[-1]
        rate = 0.0 if self.kappa_rate_1_s3 is None else self.kappa_rate_1_s3 / ws**3
        return _recheck(verts, A1s, Aks, self.P0, self.P1, self.P2, rate, eps)[0]


def _transformed(controller, k0, k1, Ke):
    """A0(κ0), A1, A0(κ1) after the change of controller state z' = z − z_ss(e).

    z_ss = −A_K⁻¹ B_K e is the static response of the controller; the new state carries only
    the dynamic part, which removes the cancellation between the large feedthrough D_K e and
    C_K z of a tame differentiator (δ = 10⁶ rad/s would otherwise put 10¹² next to 1 and make
    the SDP fail). A similarity transform: stability and the certificate are unaffected.
    """
    A0a, A1 = normal_axis_affine(controller, k0, stiffness_N_per_m=Ke)
    A0b, _ = normal_axis_affine(controller, k1, stiffness_N_per_m=Ke)
    T = static_response_transform(controller, Ke)
    if T is not None:
        Ti = np.linalg.inv(T)
        A0a, A1, A0b = T @ A0a @ Ti, T @ A1 @ Ti, T @ A0b @ Ti
    return A0a, A1, A0b


def static_response_transform(controller, Ke):
    """T with T[3:, 0] = A_K⁻¹ B_K K_e (z' = z − z_ss(e)), or None (static or near-singular A_K).

    The similarity of ``_transformed``; states ``[x_n, ẋ_n, a_n, z]`` of ``normal_axis_affine``.
    """
    n = controller.order
    if not (n and np.linalg.cond(controller.A) < 1e12):
        return None
    T = np.eye(3 + n)
    T[3:, 0] = np.linalg.solve(controller.A, controller.B) * Ke
    return T


# ------------------------------------------------------------------ exact-similarity coordinates
def _exact_similarity(mats, T, scale):
    """fl(T M T⁻¹ / scale) for each M, with T⁻¹ and the products exact (one rounding)."""
    Tf = np.asarray(T, float)
    Ti = rational_inverse(Tf)
    if Ti is None:
        raise np.linalg.LinAlgError("singular transform")
    sc = Fraction(float(scale))
    out = []
    for M in mats:
        R = rational_matmul(rational_matmul(Tf, np.asarray(M, float)), Ti)
        out.append(np.array([[float(x / sc) for x in row] for row in R]))
    return out


def _raw_affine(controller, k0, k1, Ke):
    A0a, A1 = normal_axis_affine(controller, k0, stiffness_N_per_m=Ke)
    A0b, _ = normal_axis_affine(controller, k1, stiffness_N_per_m=Ke)
    Ak = np.zeros_like(A1)
    Ak[2, 1] = -1.0
    return A0a, A1, A0b, Ak


def _exact_vertices(controller, tau_interval, kappa_interval, Ke, T, ws):
    """Vertices of T A T⁻¹ / ω_s computed exactly and rounded once (see ``_exact_similarity``)."""
    k0, k1 = kappa_interval
    t_lo, t_hi = tau_interval
    A0a, A1, A0b, Ak = _raw_affine(controller, k0, k1, Ke)
    B0a, B1, Bk = _exact_similarity([A0a, A1, Ak], T, ws)
    verts = []
    for t_ in sorted({1.0 / t_hi, 1.0 / t_lo}):
        for kap in (k0, k1):
            verts.append((t_ / ws, kap / ws**2, B0a + (kap - k0) * Bk + t_ * B1))
    # A/ω_s = … + (θ/ω_s) A1s + (κ/ω_s²) Aks with A1s = ω_s B1, Aks = ω_s² Bk
    return verts, B1 * ws, Bk * ws**2


def _lyapunov_transform(controller, tau_interval, kappa_interval, Ke):
    """A float T (used with its exact inverse) that makes the certificate well centred.

    T = R D⁻¹ S T_z: T_z removes the controller's static response (z' = z + A_K⁻¹B_K e),
    S = Qᵀ D_c⁻¹ puts the controller block in balanced real Schur form, D balances the
    loop, and R = chol(X) with (A_c + σI)ᵀX + X(A_c + σI) = −I at the centre (σ = half the
    smallest decay rate over the vertices), so that P ≈ I is a near-solution with slack ≈ 2σ.
    Returns (T, ω_s, σ) or None when a vertex is not Hurwitz in floats.
    """
    k0, k1 = kappa_interval
    t_lo, t_hi = tau_interval
    th = sorted({1.0 / t_hi, 1.0 / t_lo})
    ws = max(th)
    A0a, A1, A0b, Ak = _raw_affine(controller, k0, k1, Ke)
    n = controller.order
    N = A1.shape[0]
    T = np.eye(N)
    if n:
        if np.linalg.cond(controller.A) < 1e14:
            T[3:, 0] = np.linalg.solve(controller.A, controller.B) * Ke
        _, (dc, _) = sla.matrix_balance(controller.A, permute=False, separate=True)
        Ab = controller.A / dc[None, :] * dc[:, None]
        _, Q = sla.schur(Ab, output="real")
        S = np.eye(N)
        S[3:, 3:] = Q.T / dc[None, :]
        T = S @ T
    Ti = np.linalg.inv(T)
    Ac = T @ (0.5 * (A0a + A0b) + 0.5 * (th[0] + th[-1]) * A1) @ Ti / ws
    _, (d, _) = sla.matrix_balance(Ac, permute=False, separate=True)
    T = (T / d[:, None])
    Ti = np.linalg.inv(T)
    decay = math.inf
    for t_ in th:
        for A0 in (A0a, A0b):
            ev = np.linalg.eigvals(T @ (A0 + t_ * A1) @ Ti / ws)
            decay = min(decay, -float(np.max(ev.real)))
    if not decay > 0:
        return None
    sigma = 0.5 * decay
    Acb = T @ (0.5 * (A0a + A0b) + 0.5 * (th[0] + th[-1]) * A1) @ Ti / ws
    X = sla.solve_continuous_lyapunov((Acb + sigma * np.eye(N)).T, -np.eye(N))
    X = 0.5 * (X + X.T)
    try:
        R = np.linalg.cholesky(X).T
    except np.linalg.LinAlgError:
        return None
    return R @ T, ws, sigma


def _scaled_vertices(controller, tau_interval, kappa_interval, Ke, scaling):
    """Vertices (θ/ω_s, D⁻¹ A D / ω_s) and the scaled θ-coefficient D⁻¹ A1 D."""
    k0, k1 = kappa_interval
    t_lo, t_hi = tau_interval
    A0a, A1, A0b = _transformed(controller, k0, k1, Ke)
    d, ws = scaling[:-1], scaling[-1]
    Dm, Di = np.diag(d), np.diag(1.0 / d)
    verts = []
    for t_ in sorted({1.0 / t_hi, 1.0 / t_lo}):
        for kap, A0 in ((k0, A0a), (k1, A0b)):
            verts.append((t_ / ws, kap / ws**2, Di @ (A0 + t_ * A1) @ Dm / ws))
    Ak = np.zeros_like(A1)
    Ak[2, 1] = -1.0          # unchanged by the transform (it only mixes x_n into z)
    # A/ω_s = … + (θ/ω_s) A1s + (κ/ω_s²) Aks
    return verts, Di @ A1 @ Dm, Di @ Ak @ Dm * ws


def _scaling_for(controller, tau_interval, kappa_interval, Ke):
    k0, k1 = kappa_interval
    t_lo, t_hi = tau_interval
    th = [1.0 / t_hi, 1.0 / t_lo]
    A0a, A1, A0b = _transformed(controller, k0, k1, Ke)
    ws = max(th)
    Amid = (0.5 * (A0a + A0b) + 0.5 * (th[0] + th[1]) * A1) / ws
    _, (d, _) = sla.matrix_balance(Amid, permute=False, separate=True)
    return np.r_[d, ws]


def _recheck(verts, A1s, Aks, P0, P1, P2, rate, eps):
    """Float re-check of every LMI block, independent of the solver's report.

    The Lyapunov expression L(θ, κ) is quadratic in θ and in κ separately, so on the box it
    equals the multi-affine interpolation of its vertex values plus
    (θ−θa)(θ−θb) Q_θ + (κ−κa)(κ−κb) Q_κ, Q_θ = A1ᵀP1 + P1A1, Q_κ = AκᵀP2 + P2Aκ. Hence
    L ≺ 0 on the whole box if every vertex has slack −λ_max(L) ≥ eps/2 + Σ (Δ²/4) q with
    q = max(0, −λ_min(Q)) — which tolerates the solver's tiny violations of Q ⪰ 0 soundly.
    Also λ_min(P) ≥ 1/2 at the vertices, and the slack must exceed 10 n u ‖A‖‖P‖ (u the unit
    roundoff) so that rounding in the check itself cannot fake it.
    Returns (ok, smallest vertex slack minus the required amount).
    """
    u = np.finfo(float).eps
    ths = sorted({v[0] for v in verts})
    kas = sorted({v[1] for v in verts})
    need = 0.5 * eps
    for Pk, Ak, vals in ((P1, A1s, ths), (P2, Aks, kas)):
        if np.any(Pk):
            Q = Ak.T @ Pk + Pk @ Ak
            Q = 0.5 * (Q + Q.T)
            need += (vals[-1] - vals[0]) ** 2 / 4.0 * max(0.0, -np.linalg.eigvalsh(Q)[0])
    worst = math.inf
    ok = True
    for th, kap, A in verts:
        P = P0 + th * P1 + kap * P2
        P = 0.5 * (P + P.T)
        nP = np.linalg.norm(P, 2)
        tol = 10 * A.shape[0] * u * max(np.linalg.norm(A, 2), 1.0) * nP
        ok &= bool(np.linalg.eigvalsh(P)[0] >= 0.5)
        for r in ((-rate, rate) if rate else (0.0,)):
            L = A.T @ P + P @ A + r * P2
            L = 0.5 * (L + L.T)
            slack = -np.linalg.eigvalsh(L)[-1] - need - tol
            worst = min(worst, slack)
            ok &= bool(slack >= 0)
    return ok, worst


def _vertex_lmis(verts, P0, P1, P2, A1s, Aks, rate, eps, p_bound):
    """The LMIs of the parameter-dependent Lyapunov function P(θ, κ) = P0 + θP1 + κP2.

    At every vertex (θ, κ, A): P ⪰ I and AᵀP + PA ± κ̇_max P2 ⪯ −ε I; multiconvexity
    A1ᵀP1 + P1A1 ⪰ 0, AκᵀP2 + P2Aκ ⪰ 0. Returns (constraints, the bounds P ⪯ p_bound I at
    the vertices, the sum of the vertex traces).
    """
    import cvxpy as cp

    I = np.eye(P0.shape[0])

    def Pat(th, kap):
        return P0 + (th * P1 if P1 is not None else 0) + (kap * P2 if P2 is not None else 0)
    cons = []
    for th, kap, A in verts:
        P = Pat(th, kap)
        cons.append(P >> I)
        for r in ((-rate, rate) if P2 is not None else (0.0,)):
            L = A.T @ P + P @ A + (r * P2 if P2 is not None else 0)
            cons.append(0.5 * (L + L.T) << -eps * I)
    for Pk, Ak in ((P1, A1s), (P2, Aks)):
        if Pk is not None:
            Q = Ak.T @ Pk + Pk @ Ak
            cons.append(0.5 * (Q + Q.T) >> 0)
    bound = [Pat(th, kap) << p_bound * I for th, kap, _ in verts]
    trace = sum(cp.trace(Pat(th, kap)) for th, kap, _ in verts)
    return cons, bound, trace


def _solve_sdp(verts, A1s, Aks, rate, eps, p_bound, with_P1, with_P2, opts):
    """The SDP (feasibility with P ⪯ p_bound I, then minimum trace) and the float re-check.

    Returns (status, worst slack, solver status, P0, P1, P2).
    """
    import warnings

    import cvxpy as cp

    n = A1s.shape[0]
    Z = np.zeros((n, n))
    P0 = cp.Variable((n, n), symmetric=True)
    P1 = cp.Variable((n, n), symmetric=True) if with_P1 else None
    P2 = cp.Variable((n, n), symmetric=True) if with_P2 else None

    cons, bound, trace = _vertex_lmis(verts, P0, P1, P2, A1s, Aks, rate, eps, p_bound)
    best = ("solver_failed", -math.inf, "not run", None, None, None)
    rank = {"certified": 3, "not_certified": 2, "infeasible": 1, "solver_failed": 0}
    for prob in (cp.Problem(cp.Minimize(0), cons + bound), cp.Problem(cp.Minimize(trace), cons)):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                prob.solve(solver=cp.CLARABEL, **opts)
            sstat = str(prob.status)
        except Exception as exc:  # noqa: BLE001 - reported, never silent
            res = ("solver_failed", -math.inf, f"error: {exc}", None, None, None)
        else:
            if sstat in ("infeasible", "infeasible_inaccurate"):
                res = ("infeasible", -math.inf, sstat, None, None, None)
            elif P0.value is None:
                res = ("solver_failed", -math.inf, sstat, None, None, None)
            else:
                vals = [Z if V is None else 0.5 * (V.value + V.value.T) for V in (P0, P1, P2)]
                ok, worst = _recheck(verts, A1s, Aks, *vals, rate, eps)
                res = ("certified" if ok else "not_certified", float(worst), sstat, *vals)
        if rank[res[0]] > rank[best[0]]:
            best = res
        if best[0] == "certified":
            break
    return best


def _lyapunov_formulation(controller, tau_interval, kappa_interval, kappa_rate, Ke,
                          parameter_dependent, p_bound, opts, common):
    """Second rung of the ladder: exact-similarity Lyapunov coordinates, adaptive ε."""
    (t_lo, t_hi), (k0, k1) = tau_interval, kappa_interval
    try:
        lt = _lyapunov_transform(controller, tau_interval, kappa_interval, Ke)
    except (np.linalg.LinAlgError, ValueError):
        lt = None
    if lt is None:
        return None
    T, ws, sigma = lt
    verts, A1s, Aks = _exact_vertices(controller, tau_interval, kappa_interval, Ke, T, ws)
    rate = 0.0 if kappa_rate is None else float(kappa_rate) / ws**3
    eps = float(min(1e-5, sigma))
    st, worst, sstat, P0, P1, P2 = _solve_sdp(
        verts, A1s, Aks, rate, eps, p_bound, parameter_dependent and t_lo < t_hi,
        kappa_rate is not None and k0 < k1, opts)
    c2 = dict(common, scaling=np.r_[np.ones(A1s.shape[0]), ws])
    return LmiStability(st, min_margin=worst, solver_status=sstat, P0=P0, P1=P1, P2=P2,
                        transform=T, eps=eps, formulation="lyapunov_exact", **c2)


def robust_stability_lmi(controller: ForceController, tau_interval_s: tuple[float, float],
                         kappa_interval_1_s2: tuple[float, float], *,
                         kappa_rate_1_s3: float | None = None,
                         stiffness_N_per_m: float = 1.0e6, parameter_dependent: bool = True,
                         eps: float = 1e-5, p_bound: float = 1e8, solver_options: dict | None = None) -> LmiStability:
    """Certify the normal-axis loop for all τ_m in an interval and all configurations.

    Parameters
    ----------
    controller : ForceController
    tau_interval_s : (float, float)
        [τ_lo, τ_hi] (s), 0 < τ_lo ≤ τ_hi.
    kappa_interval_1_s2 : (float, float)
        [κ_min, κ_max] (1/s²), e.g. ``kappa_range()``.
    kappa_rate_1_s3 : float or None
        None: P common in κ — valid for *arbitrarily fast* variation of the configuration.
        A number r ≥ 0: P(θ, κ) = P0 + θ P1 + κ P2 with |κ̇| ≤ r (1/s³) — valid for the
        actual, rate-bounded motion along the trajectory (``kappa_rate_bound()``).
    stiffness_N_per_m : float
        K_e (N/m).
    parameter_dependent : bool
        P affine in θ with multiconvexity (True), or independent of θ (False: also valid
        for time-varying τ_m).
    eps : float
        Strictness margin of the LMIs on the normalised data (I ⪯ P ⪯ p_bound I).
    p_bound : float
        Upper bound on P (keeps the SDP bounded and its solution well centred).
    solver_options : dict, optional
        Passed to Clarabel through cvxpy (per call, never global).

    Returns
    -------
    LmiStability
    """
    import cvxpy as cp

    t0 = time.perf_counter()
    t_lo, t_hi = float(tau_interval_s[0]), float(tau_interval_s[1])
    if not 0 < t_lo <= t_hi:
        raise ValueError(f"`tau_interval_s` must satisfy 0 < lo <= hi, got {tau_interval_s!r}")
    k0, k1 = float(kappa_interval_1_s2[0]), float(kappa_interval_1_s2[1])
    if not 0 <= k0 <= k1:
        raise ValueError(f"`kappa_interval_1_s2` must satisfy 0 <= lo <= hi, got "
                         f"{kappa_interval_1_s2!r}")
    if kappa_rate_1_s3 is not None and not kappa_rate_1_s3 >= 0:
        raise ValueError(f"`kappa_rate_1_s3` must be None or >= 0, got {kappa_rate_1_s3!r}")
    scaling = _scaling_for(controller, (t_lo, t_hi), (k0, k1), stiffness_N_per_m)
    ws = scaling[-1]
    verts, A1s, Aks = _scaled_vertices(controller, (t_lo, t_hi), (k0, k1), stiffness_N_per_m,
                                       scaling)
    rate = 0.0 if kappa_rate_1_s3 is None else float(kappa_rate_1_s3) / ws**3
    n = A1s.shape[0]
    Z = np.zeros((n, n))
    P0 = cp.Variable((n, n), symmetric=True)
    P1 = cp.Variable((n, n), symmetric=True) if parameter_dependent and t_lo < t_hi else None
    P2 = cp.Variable((n, n), symmetric=True) if kappa_rate_1_s3 is not None and k0 < k1 else None
    # two formulations: feasibility with a bound on P (a well-centred interior point), then
    # minimum trace (bounded without the extra constraint); the first certified one is kept
    cons, bound, trace = _vertex_lmis(verts, P0, P1, P2, A1s, Aks, rate, eps, p_bound)
    problems = [cp.Problem(cp.Minimize(0), cons + bound), cp.Problem(cp.Minimize(trace), cons)]
    common = dict(tau_interval_s=(t_lo, t_hi), kappa_interval_1_s2=(k0, k1),
                  kappa_rate_1_s3=kappa_rate_1_s3, parameter_dependent=P1 is not None,
                  scaling=scaling)
    opts = {"tol_gap_abs": 1e-9, "tol_gap_rel": 1e-9, "tol_feas": 1e-9}
    opts.update(solver_options or {})
    import warnings

    def val(V):
        return Z if V is None else 0.5 * (V.value + V.value.T)

    best = None
    for prob in problems:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                prob.solve(solver=cp.CLARABEL, **opts)
            sstat = str(prob.status)
        except Exception as exc:  # noqa: BLE001 - any solver failure is reported, never silent
            res = LmiStability("solver_failed", min_margin=-math.inf,
                               solver_status=f"error: {exc}", **common)
        else:
            if sstat in ("infeasible", "infeasible_inaccurate"):
                res = LmiStability("infeasible", min_margin=-math.inf, solver_status=sstat,
                                   **common)
            elif P0.value is None:
                res = LmiStability("solver_failed", min_margin=-math.inf, solver_status=sstat,
                                   **common)
            else:
                P0v, P1v, P2v = val(P0), val(P1), val(P2)
                ok, worst = _recheck(verts, A1s, Aks, P0v, P1v, P2v, rate, eps)
                res = LmiStability("certified" if ok else "not_certified",
                                   min_margin=float(worst), solver_status=sstat, P0=P0v,
                                   P1=P1v, P2=P2v, **common)
        rank = {"certified": 3, "not_certified": 2, "infeasible": 1, "solver_failed": 0}
        if best is None or rank[res.status] > rank[best.status]:
            best = res
        if best.status == "certified":
            break
    from dataclasses import replace
    if best.status in ("not_certified", "solver_failed") and eps < 1e-2:
        # a numerically marginal answer: retry once with a 100× larger strictness margin
        # (on normalised data any eps > 0 proves stability; a larger one is better posed)
        again = robust_stability_lmi(controller, (t_lo, t_hi), (k0, k1),
                                     kappa_rate_1_s3=kappa_rate_1_s3,
                                     stiffness_N_per_m=stiffness_N_per_m,
                                     parameter_dependent=parameter_dependent, eps=100 * eps,
                                     p_bound=p_bound, solver_options=solver_options)
        if again.certified:
            best = again
    if best.status != "certified" and eps < 1e-2:
        # third rung: exact-similarity Lyapunov coordinates (controller in balanced real
        # Schur form, static response removed, P ≈ I near-solution), ε adapted to the
        # slowest decay rate; the data are transformed exactly and rounded once
        lya = _lyapunov_formulation(controller, (t_lo, t_hi), (k0, k1), kappa_rate_1_s3,
                                    stiffness_N_per_m, parameter_dependent, p_bound, opts,
                                    common)
        if lya is not None and (lya.certified or best.status in ("solver_failed",)):
            best = lya
    return replace(best, wall_s=time.perf_counter() - t0)


def lmi_library_crosscheck(controller: ForceController, tau_interval_s: tuple[float, float],
                           kappa_interval_1_s2: tuple[float, float], *,
                           stiffness_N_per_m: float = 1.0e6) -> dict:
    """Independent check with the shared ``lmi.stability`` library on the same scaled data.

    Returns a dict of ``lmi.certificate.Certificate`` objects:
    ``quadratic`` — one P for the four (θ, κ) vertices (arbitrary variation of both);
    ``pdl_kappa_min`` / ``pdl_kappa_max`` — P(θ) = P0 + θ P1 over the τ_m interval at the
    two extreme configurations (frozen κ). A missing library gives an empty dict.
    """
    try:
        from lmi.stability import parameter_dependent_stability, quadratic_stability
    except ImportError:  # pragma: no cover - the shared library is optional here
        return {}
    t_lo, t_hi = float(tau_interval_s[0]), float(tau_interval_s[1])
    k0, k1 = float(kappa_interval_1_s2[0]), float(kappa_interval_1_s2[1])
    scaling = _scaling_for(controller, (t_lo, t_hi), (k0, k1), stiffness_N_per_m)
    verts, A1s, Aks = _scaled_vertices(controller, (t_lo, t_hi), (k0, k1), stiffness_N_per_m,
                                       scaling)
    out = {"quadratic": quadratic_stability([A for _, _, A in verts])}
    if t_lo < t_hi:
        th = sorted({v[0] for v in verts})
        for name, kap in (("pdl_kappa_min", verts[0][1]), ("pdl_kappa_max", verts[1][1])):
            A_at_lo = [A for t, k, A in verts if t == th[0] and k == kap][0]
            A0 = A_at_lo - th[0] * A1s
            out[name] = parameter_dependent_stability(A0, A1s, (th[0], th[1]))
    return out
