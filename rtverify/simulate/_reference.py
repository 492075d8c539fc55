"""Reference simulation of one scenario with scipy's adaptive ``solve_ivp``.

This is the baseline the fast batched integrator is checked and benchmarked against. It is
written independently of ``rtverify.closedloop._hybrid``: the hybrid control law is composed
from the matrix-valued model functions (H, C, J, J̇, contact force, task frame), and the
controller states are ordinary ODE states, so the adaptive solver (LSODA by default) has to
resolve the stiff controller poles itself.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.integrate import solve_ivp

from rtverify.model import (StudyParams, contact_force, coriolis, desired_motion, inertia,
                            jacobian, jacobian_dot, penetration, task_frame)
from rtverify.simulate._simulate import Scenario, initial_state

__all__ = ["reference_rhs", "simulate_reference"]


def _control(t, q, qd, z, ctrl, params):
    """Hybrid control law (4)–(6) from the matrix model functions; returns τ, e_F, errors."""
    env = params.environment
    J = jacobian(q)
    x = np.array([q[0] * np.cos(q[1]), q[0] * np.sin(q[1])])
    xdot = J @ qd
    des = desired_motion(t, params)
    Fe = contact_force(x, env)
    d, _ = penetration(x, env)
    _, n, tt = task_frame(x, env)
    e_F = n @ (des.F_N - Fe)
    # exact rate of e_F: d/dt [F_d · n − K_e max(d, 0)]
    rel = x - np.asarray(env.center_m)
    rho = np.linalg.norm(rel)
    n_dot = (xdot - n * (n @ xdot)) / rho
    e_F_dot = des.Fd_N_s @ n + des.F_N @ n_dot + (env.stiffness_N_per_m * (n @ xdot) if d > 0 else 0.0)
    v = ctrl.C @ z + ctrl.D * e_F + ctrl.D_dot * e_F_dot
    e_x = des.x_m - x
    u_x = des.xdd_m_s2 + tt * (tt @ (params.kd_x * (des.xd_m_s - xdot) + params.kp_x * e_x))
    u_f = -(des.Fdd_N_s2 + n * v) / env.stiffness_N_per_m
    H = inertia(q, params.robot)
    tau = (H @ np.linalg.solve(J, u_x + u_f - jacobian_dot(q, qd) @ qd)
           + coriolis(q, qd, params.robot) @ qd - J.T @ Fe)
    return tau, e_F, tt @ e_x, e_x, Fe, J, d


def reference_rhs(t, y, scenario: Scenario, params: StudyParams):
    """Right-hand side of the closed loop, state y = (q, q̇, f, z) (f omitted without lag)."""
    ctrl = scenario.controller
    q, qd = y[0:2], y[2:4]
    lag = scenario.tau_m_s is not None
    f = y[4:6] if lag else None
    z = y[6:] if lag else y[4:]
    tau, e_F, _, _, Fe, J, _ = _control(t, q, qd, z, ctrl, params)
    f_act = f if lag else tau
    H = inertia(q, params.robot)
    qdd = np.linalg.solve(H, f_act + J.T @ Fe - coriolis(q, qd, params.robot) @ qd)
    zdot = ctrl.A @ z + ctrl.B * e_F
    parts = [qd, qdd] + ([(tau - f) / scenario.tau_m_s] if lag else []) + [zdot]
    return np.concatenate(parts)


def simulate_reference(scenario: Scenario, params: StudyParams | None = None, *,
                       t_end_s: float = 2.0, t_metric_start_s: float = 1.0,
                       n_samples: int = 10001, method: str = "LSODA",
                       rtol: float = 1e-8, atol: float = 1e-12) -> dict:
    """Simulate one scenario with ``solve_ivp`` and return the paper's Sec. 5 metrics.

    Parameters
    ----------
    scenario : Scenario
    params : StudyParams, optional
    t_end_s, t_metric_start_s : float
        Horizon and start of the RMS window (s).
    n_samples : int
        Number of equally spaced samples in the RMS window (trapezoidal rule, as the
        batched simulator uses).
    method : str
        ``solve_ivp`` method (default LSODA).
    rtol, atol : float
        Tolerances of the adaptive solver.

    Returns
    -------
    dict
        ``rms_position_m``, ``rms_force_N``, ``rms_position_euclid_m``, ``success``,
        ``nfev``, ``wall_s``.
    """
    params = StudyParams() if params is None else params
    ctrl = scenario.controller
    q0, qd0 = initial_state(params)
    z0 = np.zeros(ctrl.order)
    tau0, *_ = _control(0.0, q0, qd0, z0, ctrl, params)
    y0 = np.concatenate([q0, qd0] + ([tau0] if scenario.tau_m_s is not None else []) + [z0])
    t_eval = np.linspace(t_metric_start_s, t_end_s, n_samples)
    wall0 = time.perf_counter()
    sol = solve_ivp(reference_rhs, (0.0, t_end_s), y0, method=method, rtol=rtol, atol=atol,
                    t_eval=t_eval, args=(scenario, params))
    wall = time.perf_counter() - wall0
    if not sol.success:
        return {"success": False, "message": sol.message, "nfev": sol.nfev, "wall_s": wall}
    et = np.empty(n_samples); eF = np.empty(n_samples); ep = np.empty(n_samples)
    for k, t in enumerate(sol.t):
        y = sol.y[:, k]
        lag = scenario.tau_m_s is not None
        z = y[6:] if lag else y[4:]
        _, eF[k], et[k], ex, *_ = _control(t, y[0:2], y[2:4], z, ctrl, params)
        ep[k] = ex @ ex

    def rms(sq):
        return float(np.sqrt(np.trapezoid(sq, sol.t) / (t_end_s - t_metric_start_s)))

    return {"success": True, "rms_position_m": rms(et**2), "rms_force_N": rms(eF**2),
            "rms_position_euclid_m": rms(ep), "nfev": int(sol.nfev), "wall_s": wall}
