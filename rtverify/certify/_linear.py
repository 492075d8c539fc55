"""Linear models of the hybrid closed loop around the *evaluation* model (beyond the paper; see docs/certify.md).

Derivation (frozen configuration, reference held)
-------------------------------------------------
Plant H q̈ + C q̇ = f + Jᵀ F_e, drive lag τ_m ḟ + f = τ, computed torque
τ = H J⁻¹ (u − J̇ q̇) + C q̇ − Jᵀ F_e with the *measured* F_e. Write a = ẍ = J q̈ + J̇ q̇ for
the Cartesian acceleration. Eliminating f gives, exactly,

    τ_m ȧ + a = u + τ_m · (d/dt of the terms the lag acts on),

and at a configuration at rest (q̇ = 0, reference held, e_F = 0) the linearization is

    τ_m δa' + δa = δu + τ_m Λ⁻¹ G_x δẋ,      Λ⁻¹ = J H⁻¹ Jᵀ,
    G_x = J⁻ᵀ ∂(Jᵀ F_e)/∂q J⁻¹ = −K_e n nᵀ + (|F_e|/ρ) t tᵀ + J⁻ᵀ [(∂J/∂q_k)ᵀ F_e]_k J⁻¹.

The last term is the *lagged measured-force compensation*: the robot feels (1 − L) F_e
with L = 1/(τ_m s + 1). In the normal direction it adds the damping-like term
τ_m s κ with κ = K_e nᵀΛ⁻¹n = K_e / m_n (m_n the effective mass along the contact normal,
6.2–25 kg along the circle for the paper's robot). With ``lag_on_force_compensation=False``
the term −Jᵀ F_e is applied behind the lag (f = L[τ + Jᵀ F_e] − Jᵀ F_e), the counterfactual
model in which the ideal-PD limit is exactly ω0 < 2/τ_m.

In task coordinates (normal component 0, tangential 1) the state of the full frozen model is
``[x_n, x_t, ẋ_n, ẋ_t, a_n, a_t, z...]`` and

    δu_n = −v / K_e,  v = C_K z + D_K K_e x_n + D_dot K_e ẋ_n,  ż = A_K z + B_K K_e x_n,
    δu_t = −(k_d^x ẋ_t + k_p^x (R_d/ρ) x_t)   (the projection turns with the actual angle).

The normal axis alone (``[x_n, ẋ_n, a_n, z]``) has the characteristic polynomial

    p(s, τ_m) = p0(s) + τ_m p1(s),  p0 = s² d_K + n_K,  p1 = (s³ + κ' s) d_K,

for K(s) = n_K/d_K, κ' = −(Λ⁻¹G_x)_nn ≈ κ (κ' = 0 without lag on the compensation).

Which comparison the tests make: the structured matrix equals T J_fd T⁻¹, where J_fd is the
finite-difference Jacobian of the nonlinear closed-loop vector field in (q, q̇, f, z) at the
equilibrium of a *held* reference (``TaskParams(angular_rate_rad_s=0, phase0_rad=ψ)``) and
T the change of coordinates δx = J δq, δẋ = J δq̇, δa = J H⁻¹ (δf + G δq) into the task frame.
Along the moving orbit the velocity terms (Coriolis, J̇ q̇) add corrections of order ψ̇_d /
(loop bandwidth); those are covered by the Floquet analysis, not by these frozen models.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from rtverify.controller import ForceController, as_force_controller
from rtverify.model import (StudyParams, inertia, inverse_kinematics, jacobian,
                            joint_acceleration)

__all__ = [
    "FrozenConfiguration", "frozen_configuration", "trajectory_configurations",
    "frozen_loop_matrix", "normal_axis_matrix", "normal_axis_affine",
    "closed_loop_rhs", "ControllerBatch", "held_reference_params", "held_equilibrium",
    "fd_jacobian", "task_coordinates_transform", "kappa_range", "kappa_rate_bound",
    "static_response_transform",
]


# ----------------------------------------------------------------------------- configurations
@dataclass(frozen=True)
class FrozenConfiguration:
    """A configuration on the contact circle, with the quantities the lag acts through.

    Attributes
    ----------
    psi_rad : float
        Angle ψ of the contact point around the disk centre (rad).
    q : ndarray, shape (2,)
        Joint position (m, rad) at the equilibrium penetration F_n / K_e.
    normal, tangent : ndarray, shape (2,)
        Task-frame unit vectors n, t (Cartesian).
    lambda_inv_task : ndarray, shape (2, 2)
        Inverse operational-space inertia R⁻¹ J H⁻¹ Jᵀ R in the task frame (1/kg).
    stiffness_task : ndarray, shape (2, 2)
        G_x = ∂F_e/∂x plus the geometric term of ∂(Jᵀ F_e)/∂q, in the task frame (N/m).
    m_n_kg : float
        Effective mass along the normal, 1 / (nᵀ J H⁻¹ Jᵀ n) (kg).
    kappa_1_s2 : float
        κ' = −(Λ⁻¹ G_x)_nn (1/s²), ≈ K_e / m_n.
    """

    psi_rad: float
    q: np.ndarray
    normal: np.ndarray
    tangent: np.ndarray
    lambda_inv_task: np.ndarray
    stiffness_task: np.ndarray
    m_n_kg: float
    kappa_1_s2: float

    @property
    def coupling_task(self) -> np.ndarray:
        """Λ⁻¹ G_x in the task frame (1/s²): the matrix the lagged compensation multiplies."""
        return self.lambda_inv_task @ self.stiffness_task


def frozen_configuration(psi_rad: float, params: StudyParams | None = None) -> FrozenConfiguration:
    """The contact configuration at angle ψ with the desired penetration F_n / K_e.

    Parameters
    ----------
    psi_rad : float
        Contact angle ψ around the disk centre (rad).
    params : StudyParams, optional

    Returns
    -------
    FrozenConfiguration
    """
    params = StudyParams() if params is None else params
    env, rob = params.environment, params.robot
    Ke = env.stiffness_N_per_m
    Fn = params.task.force_N
    n = np.array([math.cos(psi_rad), math.sin(psi_rad)])
    t = np.array([-n[1], n[0]])
    rho = env.radius_m - Fn / Ke
    x = np.asarray(env.center_m) + rho * n
    q = inverse_kinematics(x)
    J = jacobian(q)
    H = inertia(q, rob)
    Rinv = np.vstack([n, t])
    Linv = J @ np.linalg.solve(H, J.T)
    Fe = Ke * (env.radius_m - rho) * n
    r, phi = q
    dJ_dr = np.array([[0.0, -math.sin(phi)], [0.0, math.cos(phi)]])
    dJ_dphi = np.array([[-math.sin(phi), -r * math.cos(phi)], [math.cos(phi), -r * math.sin(phi)]])
    geo = np.column_stack([dJ_dr.T @ Fe, dJ_dphi.T @ Fe])     # (∂J/∂q_k)ᵀ F_e, joint space
    Jinv = np.linalg.inv(J)
    dFe_dx = -Ke * np.outer(n, n) + (Ke * (env.radius_m - rho) / rho) * np.outer(t, t)
    Gx = dFe_dx + Jinv.T @ geo @ Jinv
    L_task = Rinv @ Linv @ Rinv.T
    G_task = Rinv @ Gx @ Rinv.T
    kappa = -float((L_task @ G_task)[0, 0])
    return FrozenConfiguration(psi_rad=float(psi_rad), q=q, normal=n, tangent=t,
                               lambda_inv_task=L_task, stiffness_task=G_task,
                               m_n_kg=1.0 / float(n @ Linv @ n), kappa_1_s2=kappa)


def trajectory_configurations(n_points: int = 72,
                              params: StudyParams | None = None) -> list[FrozenConfiguration]:
    """Frozen configurations at ``n_points`` equally spaced angles of the task circle."""
    if not isinstance(n_points, int) or n_points < 1:
        raise ValueError(f"`n_points` must be a positive int, got {n_points!r}")
    return [frozen_configuration(2.0 * math.pi * k / n_points, params) for k in range(n_points)]


def kappa_range(params: StudyParams | None = None, n_grid: int = 720) -> tuple[float, float]:
    """Range [κ_min, κ_max] of κ' = K_e / m_n over the whole circle (1/s²).

    A dense grid followed by a bounded scalar refinement around the grid extremes.

    Returns
    -------
    (kappa_min, kappa_max) : tuple of float
    """
    from scipy.optimize import minimize_scalar

    params = StudyParams() if params is None else params
    psis = np.linspace(0.0, 2.0 * math.pi, n_grid, endpoint=False)
    vals = np.array([frozen_configuration(p, params).kappa_1_s2 for p in psis])
    h = psis[1] - psis[0]

    def kap(p):
        return frozen_configuration(float(p), params).kappa_1_s2

    i_min, i_max = int(np.argmin(vals)), int(np.argmax(vals))
    lo = minimize_scalar(kap, bounds=(psis[i_min] - h, psis[i_min] + h), method="bounded",
                         options={"xatol": 1e-10})
    hi = minimize_scalar(lambda p: -kap(p), bounds=(psis[i_max] - h, psis[i_max] + h),
                         method="bounded", options={"xatol": 1e-10})
    return float(min(lo.fun, vals[i_min])), float(max(-hi.fun, vals[i_max]))


# ----------------------------------------------------------------------------- frozen models
def _check_controller(controller) -> ForceController:
    """Coerce at the edge: ForceController, control.StateSpace/TransferFunction or (A, B, C, D)."""
    return as_force_controller(controller)


def normal_axis_matrix(controller: ForceController, tau_m_s: float, kappa_1_s2: float,
                       *, stiffness_N_per_m: float = 1.0e6,
                       lag_on_force_compensation: bool = True) -> np.ndarray:
    """State matrix of the normal axis, states ``[x_n, ẋ_n, a_n, z...]``.

    Parameters
    ----------
    controller : ForceController
    tau_m_s : float
        Drive time constant τ_m (s), > 0.
    kappa_1_s2 : float
        κ' = K_e / m_n (1/s²) of the configuration.
    stiffness_N_per_m : float
        K_e (N/m); it cancels in the loop except through κ', kept for the realisation.
    lag_on_force_compensation : bool
        True (the evaluation model): the measured-force compensation passes the drive lag.

    Returns
    -------
    ndarray, shape (3 + n, 3 + n)
    """
    A0, A1 = normal_axis_affine(controller, kappa_1_s2, stiffness_N_per_m=stiffness_N_per_m,
                                lag_on_force_compensation=lag_on_force_compensation)
    if not tau_m_s > 0:
        raise ValueError(f"`tau_m_s` must be > 0, got {tau_m_s!r}")
    return A0 + A1 / tau_m_s


def normal_axis_affine(controller: ForceController, kappa_1_s2: float, *,
                       stiffness_N_per_m: float = 1.0e6,
                       lag_on_force_compensation: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Normal-axis state matrix as A(θ) = A0 + θ A1, θ = 1/τ_m (1/s), states ``[x_n, ẋ_n, a_n, z]``.

    Also affine in κ' (it appears only in A0[2, 1] = −κ'), which the LMI routes use.

    Returns
    -------
    A0, A1 : ndarray, shape (3 + n, 3 + n)
    """
    c = _check_controller(controller)
    Ke = float(stiffness_N_per_m)
    n = c.order
    N = 3 + n
    A0 = np.zeros((N, N))
    A1 = np.zeros((N, N))
    A0[0, 1] = 1.0
    A0[1, 2] = 1.0
    if lag_on_force_compensation:
        A0[2, 1] = -float(kappa_1_s2)
    # a' = θ (u_n − a),  u_n = −v/K_e = −(C z + D K_e x + D_dot K_e ẋ)/K_e
    A1[2, 2] = -1.0
    A1[2, 0] = -c.D
    A1[2, 1] = -c.D_dot
    A1[2, 3:] = -c.C / Ke
    A0[3:, 3:] = c.A
    A0[3:, 0] = c.B * Ke
    return A0, A1


def static_response_transform(controller: ForceController,
                              stiffness_N_per_m: float = 1.0e6) -> np.ndarray | None:
    """Similarity T of ``normal_axis_affine``'s states that removes the controller's static response.

    The new controller state z' = z − z_ss = z + A_K⁻¹ B_K K_e x_n (T[3:, 0] = A_K⁻¹ B_K K_e,
    identity elsewhere; z_ss the static response of the controller state to the force error
    that x_n causes) carries only the dynamic part of the response, which removes the
    cancellation between a large feedthrough D_K e and C_K z of a tame differentiator
    (δ = 10⁶ rad/s would otherwise put 10¹² next to 1 in the Lyapunov LMIs). Stability and
    any Lyapunov certificate are unaffected (T A T⁻¹ is similar to A).

    Parameters
    ----------
    controller : ForceController
    stiffness_N_per_m : float
        K_e (N/m).

    Returns
    -------
    ndarray, shape (3 + n, 3 + n), or None
        None for a static controller or a near-singular A_K (cond ≥ 10¹²).
    """
    c = _check_controller(controller)
    n = c.order
    if not (n and np.linalg.cond(c.A) < 1e12):
        return None
    T = np.eye(3 + n)
    T[3:, 0] = np.linalg.solve(c.A, c.B) * float(stiffness_N_per_m)
    return T


def frozen_loop_matrix(controller: ForceController, tau_m_s: float,
                       config: FrozenConfiguration, params: StudyParams | None = None, *,
                       lag_on_force_compensation: bool = True) -> np.ndarray:
    """Full (normal + tangential) frozen linear loop, states ``[x_n, x_t, ẋ_n, ẋ_t, a_n, a_t, z]``.

    Parameters
    ----------
    controller : ForceController
    tau_m_s : float
        τ_m (s), > 0.
    config : FrozenConfiguration
    params : StudyParams, optional
        For K_e and the trajectory gains k_p^x, k_d^x.
    lag_on_force_compensation : bool
        See the module docstring.

    Returns
    -------
    ndarray, shape (6 + n, 6 + n)
    """
    c = _check_controller(controller)
    params = StudyParams() if params is None else params
    if not tau_m_s > 0:
        raise ValueError(f"`tau_m_s` must be > 0, got {tau_m_s!r}")
    Ke = params.environment.stiffness_N_per_m
    th = 1.0 / tau_m_s
    n = c.order
    N = 6 + n
    A = np.zeros((N, N))
    A[0:2, 2:4] = np.eye(2)
    A[2:4, 4:6] = np.eye(2)
    # a' = θ (u − a) + Λ⁻¹ G_x ẋ
    A[4:6, 4:6] = -th * np.eye(2)
    if lag_on_force_compensation:
        A[4:6, 2:4] = config.coupling_task
    A[4, 0] += -th * c.D
    A[4, 2] += -th * c.D_dot
    A[4, 6:] = -th * c.C / Ke
    # t·(x_d − x) is projected at the actual angle: a tangential displacement δx_t turns the
    # frame, which scales the stiffness by R_d/ρ (x_d on R_d, x on ρ = r_e − F_n/K_e)
    rho = params.environment.radius_m - params.task.force_N / Ke
    A[5, 1] += -th * params.kp_x * params.desired_radius_m / rho
    A[5, 3] += -th * params.kd_x
    A[6:, 6:] = c.A
    A[6:, 0] = c.B * Ke
    return A


# ----------------------------------------------------------------------------- nonlinear loop
@dataclass(frozen=True)
class ControllerBatch:
    """Controllers padded to a common order, with drive lags, for batched vector fields.

    Attributes
    ----------
    A : ndarray (N, n, n)
    B, C : ndarray (N, n)
    D, D_dot : ndarray (N,)
    tau_m_s : ndarray (N,)
    orders : tuple of int
    B_dot : ndarray (N, n)
        Input matrix on ė_F: ż = A z + B e + B_dot ė (non-zero only for the residualised
        realisation, see ``build``).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    D_dot: np.ndarray
    tau_m_s: np.ndarray
    orders: tuple
    B_dot: np.ndarray | None = None

    @classmethod
    def build(cls, controllers, tau_m_s, *, residualize: bool = False) -> "ControllerBatch":
        """Pad ``controllers`` (sequence of ForceController) and broadcast ``tau_m_s`` (s).

        With ``residualize`` each controller with an invertible A_K is realised in the state
        z' = z + A_K⁻¹ B_K e (its static response removed): ż' = A_K z' + A_K⁻¹ B_K ė,
        v = C_K z' + K(0) e + D_dot ė — the same input/output map, but a far pole (a tame
        differentiator at 10⁶ rad/s, the runaway pole of a near-optimal H∞ controller) no
        longer sits between two huge cancelling terms D e and C z.
        """
        ctrls = [_check_controller(c) for c in controllers]
        N = len(ctrls)
        tau = np.broadcast_to(np.asarray(tau_m_s, float), (N,)).copy()
        if np.any(~(tau > 0)):
            raise ValueError("`tau_m_s` must be > 0 for every scenario")
        n = max([c.order for c in ctrls] + [0])
        A = np.zeros((N, n, n)); B = np.zeros((N, n)); C = np.zeros((N, n))
        Bd = np.zeros((N, n))
        D = np.array([c.D for c in ctrls], float)
        for i, c in enumerate(ctrls):
            k = c.order
            A[i, :k, :k] = c.A; B[i, :k] = c.B; C[i, :k] = c.C
            if residualize and k and np.linalg.cond(c.A) < 1e12:
                g = np.linalg.solve(c.A, c.B)
                B[i, :k] = 0.0
                Bd[i, :k] = g
                D[i] = c.D - c.C @ g
            # padding states: decoupled (B = C = 0) and decaying, so that they neither act
            # on the loop nor add a unit Floquet multiplier that makes I − M singular
            A[i, np.arange(k, n), np.arange(k, n)] = -1.0
        return cls(A=A, B=B, C=C, D=D, D_dot=np.array([c.D_dot for c in ctrls]), tau_m_s=tau,
                   orders=tuple(c.order for c in ctrls), B_dot=Bd)

    def take(self, idx) -> "ControllerBatch":
        """Rows ``idx`` (integer index array) of the batch."""
        idx = np.asarray(idx)
        return ControllerBatch(A=self.A[idx], B=self.B[idx], C=self.C[idx], D=self.D[idx],
                               D_dot=self.D_dot[idx], tau_m_s=self.tau_m_s[idx],
                               orders=tuple(np.asarray(self.orders)[idx].tolist()),
                               B_dot=None if self.B_dot is None else self.B_dot[idx])

    @property
    def n_states(self) -> int:
        """Length of the closed-loop state (q, q̇, f, z)."""
        return 6 + self.A.shape[1]


def closed_loop_rhs(t, y: np.ndarray, batch: ControllerBatch, params: StudyParams, *,
                    lag_on_force_compensation: bool = True) -> np.ndarray:
    """Vector field of the nonlinear evaluation-model closed loop, batched.

    State y = (q (2), q̇ (2), f (2), z (n)) per row; f is the actual drive force/torque.

    Parameters
    ----------
    t : float or ndarray, shape (N,)
        Time (s); rows may be at different times.
    y : ndarray, shape (N, 6 + n)
    batch : ControllerBatch
        N rows (controller, τ_m).
    params : StudyParams
    lag_on_force_compensation : bool
        False: the −Jᵀ F_e term of the computed torque bypasses the drive lag
        (counterfactual model; the drive state then holds τ + Jᵀ F_e).

    Returns
    -------
    ndarray, shape (N, 6 + n)
    """
    q, qd, f, z = y[:, 0:2], y[:, 2:4], y[:, 4:6], y[:, 6:]
    sig = _signals(t, q, qd, params)
    v = (np.einsum("bi,bi->b", batch.C, z) + batch.D * sig.e_force_N
         + batch.D_dot * sig.e_force_rate_N_s)
    tau = sig.tau0 + sig.b * v[:, None]
    if lag_on_force_compensation:
        f_plant, target = f, tau
    else:
        JtF = np.einsum("bji,bj->bi", jacobian(q), sig.F_e_N)
        f_plant, target = f - JtF, tau + JtF
    qdd = joint_acceleration(q, qd, f_plant, sig.F_e_N, params.robot)
    fdot = (target - f) / batch.tau_m_s[:, None]
    zdot = np.einsum("bij,bj->bi", batch.A, z) + batch.B * sig.e_force_N[:, None]
    if batch.B_dot is not None:
        zdot = zdot + batch.B_dot * sig.e_force_rate_N_s[:, None]
    return np.concatenate([qd, qdd, fdot, zdot], axis=1)


def loop_signals(*args, **kwargs):
    """:func:`rtverify.closedloop.loop_signals`, imported on first use (numba is only needed
    by the routes that evaluate the nonlinear loop, not by the frozen margins)."""
    from rtverify.closedloop import loop_signals as signals
    return signals(*args, **kwargs)


class _Sig:
    __slots__ = ("e_force_N", "e_force_rate_N_s", "tau0", "b", "F_e_N")


def _signals(t, q, qd, params):
    """``loop_signals`` for rows at (possibly) different times, grouped by unique time."""
    t = np.asarray(t, float)
    if t.ndim == 0 or t.size == 1:
        return loop_signals(float(t.reshape(-1)[0]), q, qd, params)
    ts, inv = np.unique(t, return_inverse=True)
    if ts.size == 1:
        return loop_signals(float(ts[0]), q, qd, params)
    N = q.shape[0]
    out = _Sig()
    out.e_force_N = np.empty(N); out.e_force_rate_N_s = np.empty(N)
    out.tau0 = np.empty((N, 2)); out.b = np.empty((N, 2)); out.F_e_N = np.empty((N, 2))
    order = np.argsort(inv, kind="stable")
    bounds = np.searchsorted(inv[order], np.arange(ts.size + 1))
    for k, tk in enumerate(ts):
        rows = order[bounds[k]:bounds[k + 1]]
        sg = loop_signals(float(tk), q[rows], qd[rows], params)
        out.e_force_N[rows] = sg.e_force_N; out.e_force_rate_N_s[rows] = sg.e_force_rate_N_s
        out.tau0[rows] = sg.tau0; out.b[rows] = sg.b; out.F_e_N[rows] = sg.F_e_N
    return out


def held_reference_params(psi_rad: float, params: StudyParams | None = None) -> StudyParams:
    """Study parameters whose reference is held at angle ψ (ψ̇_d = 0, F_d constant)."""
    params = StudyParams() if params is None else params
    return replace(params, task=replace(params.task, angular_rate_rad_s=0.0,
                                        phase0_rad=float(psi_rad)))


def held_equilibrium(controller: ForceController, psi_rad: float,
                     params: StudyParams | None = None, *,
                     lag_on_force_compensation: bool = True) -> tuple[np.ndarray, StudyParams]:
    """Equilibrium of the closed loop with the reference held at ψ.

    Returns
    -------
    y_eq : ndarray, shape (6 + n,)
        q at the desired penetration, q̇ = 0, f = commanded τ, z = 0.
    held : StudyParams
        The held-reference parameters to evaluate ``closed_loop_rhs`` with.
    """
    held = held_reference_params(psi_rad, params)
    cfg = frozen_configuration(psi_rad, held)
    y = np.zeros(6 + controller.order)
    y[0:2] = cfg.q
    sig = loop_signals(0.0, y[None, 0:2], y[None, 2:4], held)
    f = sig.tau0[0]
    if not lag_on_force_compensation:
        f = f + jacobian(cfg.q).T @ sig.F_e_N[0]
    y[4:6] = f
    return y, held


def fd_jacobian(fun, y0: np.ndarray, scales: np.ndarray, rel_step: float = 1e-6) -> np.ndarray:
    """Central finite-difference Jacobian of a batched vector field.

    Parameters
    ----------
    fun : callable
        ``fun(Y)`` with Y of shape (M, n) returns (M, n).
    y0 : ndarray, shape (n,)
    scales : ndarray, shape (n,)
        Typical magnitude of each state; the step of component i is rel_step·scales[i].
    rel_step : float

    Returns
    -------
    ndarray, shape (n, n)
    """
    n = y0.size
    h = rel_step * np.asarray(scales, float)
    Y = np.repeat(y0[None, :], 2 * n, axis=0)
    Y[np.arange(n), np.arange(n)] += h
    Y[n + np.arange(n), np.arange(n)] -= h
    F = fun(Y)
    return ((F[:n] - F[n:]) / (2.0 * h[:, None])).T


def task_coordinates_transform(config: FrozenConfiguration, n_ctrl: int,
                               params: StudyParams | None = None, *,
                               lag_on_force_compensation: bool = True) -> np.ndarray:
    """Matrix T with δ[x_n, x_t, ẋ_n, ẋ_t, a_n, a_t, z] = T δ[q, q̇, f, z] at a held equilibrium."""
    params = StudyParams() if params is None else params
    q = config.q
    J = jacobian(q)
    H = inertia(q, params.robot)
    Rinv = np.vstack([config.normal, config.tangent])
    # G = ∂(Jᵀ F_e)/∂q = Jᵀ G_x J  (G_x in Cartesian)
    Gx = Rinv.T @ config.stiffness_task @ Rinv
    G = J.T @ Gx @ J
    N = 6 + n_ctrl
    T = np.zeros((N, N))
    T[0:2, 0:2] = Rinv @ J
    T[2:4, 2:4] = Rinv @ J
    HinvJ = J @ np.linalg.inv(H)
    if lag_on_force_compensation:
        T[4:6, 0:2] = Rinv @ HinvJ @ G
    T[4:6, 4:6] = Rinv @ HinvJ
    T[6:, 6:] = np.eye(n_ctrl)
    return T


def kappa_rate_bound(params: StudyParams | None = None, n_grid: int = 1440) -> float:
    """Bound on |dκ'/dt| along the task (1/s³): max |dκ'/dψ| · |ψ̇_d| with a 5 % allowance.

    dκ'/dψ is evaluated by central differences on a dense grid; the allowance covers the
    grid and the difference between the actual and the desired angular rate.
    """
    params = StudyParams() if params is None else params
    psis = np.linspace(0.0, 2.0 * math.pi, n_grid, endpoint=False)
    h = 1e-5
    d = [(frozen_configuration(p + h, params).kappa_1_s2
          - frozen_configuration(p - h, params).kappa_1_s2) / (2 * h) for p in psis]
    return 1.05 * float(np.max(np.abs(d))) * abs(params.task.angular_rate_rad_s)
