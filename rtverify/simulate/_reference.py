"""Reference simulation of one scenario with scipy's adaptive ``solve_ivp``.

This is the baseline the fast batched integrator is checked and benchmarked against. It is
written independently of ``rtverify.closedloop._hybrid``: the hybrid control law is composed
from the matrix-valued model functions (H, C, J, J̇, contact force, task frame), and the
controller states are ordinary ODE states, so the adaptive solver (LSODA by default) has to
resolve the stiff controller poles itself.

``simulate_sampled_reference`` does the same for the evaluation conditions of a scenario
(true stiffness, sampled-data control with delay, drive limits; no sensor noise): one
``solve_ivp`` call per sampling interval, the discrete controller from python-control's
``sample_system``.
"""

from __future__ import annotations

import time
from collections import deque
from dataclasses import replace

import numpy as np
from scipy.integrate import solve_ivp

from rtverify.model import (StudyParams, contact_force, coriolis, desired_motion, inertia,
                            jacobian, jacobian_dot, penetration, task_frame)
from rtverify.simulate._simulate import Scenario, initial_state

__all__ = ["reference_rhs", "simulate_reference", "simulate_sampled_reference"]


def _true_env(params: StudyParams, scenario: Scenario):
    """The surface the robot touches: the environment with the scenario's true stiffness."""
    ke = scenario.conditions.stiffness_N_per_m
    env = params.environment
    return env if ke is None else replace(env, stiffness_N_per_m=ke)


def _control(t, q, qd, z, ctrl, params, env_true=None, v_held=None):
    """Hybrid control law (4)–(6) from the matrix model functions; returns τ, e_F, errors.

    ``env_true`` is the surface (default: the nominal environment); ``v_held`` replaces the
    continuous controller output by a held value (sampled controller)."""
    env = params.environment
    env_true = env if env_true is None else env_true
    J = jacobian(q)
    x = np.array([q[0] * np.cos(q[1]), q[0] * np.sin(q[1])])
    xdot = J @ qd
    des = desired_motion(t, params)
    Fe = contact_force(x, env_true)
    d, _ = penetration(x, env)
    _, n, tt = task_frame(x, env)
    e_F = n @ (des.F_N - Fe)
    # exact rate of e_F: d/dt [F_d · n − K_e max(d, 0)]
    rel = x - np.asarray(env.center_m)
    rho = np.linalg.norm(rel)
    n_dot = (xdot - n * (n @ xdot)) / rho
    e_F_dot = des.Fd_N_s @ n + des.F_N @ n_dot + (env_true.stiffness_N_per_m * (n @ xdot)
                                                  if d > 0 else 0.0)
    if v_held is None:
        v = ctrl.C @ z + ctrl.D * e_F + ctrl.D_dot * e_F_dot
    else:
        v = v_held
    e_x = des.x_m - x
    u_x = des.xdd_m_s2 + tt * (tt @ (params.kd_x * (des.xd_m_s - xdot) + params.kp_x * e_x))
    u_f = -(des.Fdd_N_s2 + n * v) / env.stiffness_N_per_m
    H = inertia(q, params.robot)
    tau = (H @ np.linalg.solve(J, u_x + u_f - jacobian_dot(q, qd) @ qd)
           + coriolis(q, qd, params.robot) @ qd - J.T @ Fe)
    return tau, e_F, tt @ e_x, e_x, Fe, J, d, e_F_dot


def reference_rhs(t, y, scenario: Scenario, params: StudyParams):
    """Right-hand side of the closed loop, state y = (q, q̇, f, z) (f omitted without lag).

    The scenario's true stiffness and drive limits apply; sampling and noise do not (see
    ``simulate_sampled_reference``)."""
    ctrl = scenario.controller
    q, qd = y[0:2], y[2:4]
    lag = scenario.tau_m_s is not None
    f = y[4:6] if lag else None
    z = y[6:] if lag else y[4:]
    tau, e_F, _, _, Fe, J, _, _ = _control(t, q, qd, z, ctrl, params, _true_env(params, scenario))
    L = scenario.conditions.limits
    tau = np.clip(tau, -np.asarray(L), np.asarray(L))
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
    env_true = _true_env(params, scenario)
    q0, qd0 = initial_state(params, env_true.stiffness_N_per_m)
    z0 = np.zeros(ctrl.order)
    tau0, *_ = _control(0.0, q0, qd0, z0, ctrl, params, env_true)
    tau0 = np.clip(tau0, -np.asarray(scenario.conditions.limits),
                   np.asarray(scenario.conditions.limits))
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
        _, eF[k], et[k], ex, *_ = _control(t, y[0:2], y[2:4], z, ctrl, params, env_true)
        ep[k] = ex @ ex

    def rms(sq):
        return float(np.sqrt(np.trapezoid(sq, sol.t) / (t_end_s - t_metric_start_s)))

    return {"success": True, "rms_position_m": rms(et**2), "rms_force_N": rms(eF**2),
            "rms_position_euclid_m": rms(ep), "nfev": int(sol.nfev), "wall_s": wall}


def simulate_sampled_reference(scenario: Scenario, params: StudyParams | None = None, *,
                               t_end_s: float = 0.3, method: str = "DOP853",
                               rtol: float = 1e-10, atol: float = 1e-12) -> dict:
    """Sampled-data reference run of one scenario: ``solve_ivp`` between sample instants.

    The conditions of ``scenario`` are applied independently of the batched kernel: the
    surface has the true stiffness, the controller is discretised by python-control's
    ``sample_system`` ('bilinear' with the prewarp frequency, or 'zoh'), its output (or, with
    ``sample_whole_law``, the whole τ) is held and applied ``delay_samples`` later, and τ is
    clipped to the drive limits. An ideal derivative is the backward difference.

    Parameters
    ----------
    scenario : Scenario
        With ``conditions.sample_period_s`` set and no sensor noise.
    params : StudyParams, optional
    t_end_s : float
        Horizon (s); the run covers the whole sampling intervals up to it.
    method, rtol, atol
        ``solve_ivp`` settings per interval.

    Returns
    -------
    dict
        ``t_s`` (sample instants), ``e_force_N`` (e_F at the sample instants, after the
        update), ``drive_command`` (held or instantaneous τ at the instants, (n, 2)),
        ``final_state`` (q, q̇ at the end), ``wall_s``.
    """
    import control

    params = StudyParams() if params is None else params
    cond = scenario.conditions
    if not cond.sampled or cond.noisy:
        raise ValueError("`scenario.conditions` must set sample_period_s and no sensor noise")
    ctrl = scenario.controller
    Ts = cond.sample_period_s
    env_true = _true_env(params, scenario)
    lag = scenario.tau_m_s is not None
    L = np.asarray(cond.limits, float)
    n = ctrl.order
    if n:
        sysc = control.ss(ctrl.A, ctrl.B.reshape(n, 1), ctrl.C.reshape(1, n), ctrl.D)
        kw = {"prewarp_frequency": cond.prewarp_rad_s} if cond.prewarp_rad_s else {}
        sysd = control.sample_system(sysc, Ts, method="bilinear" if cond.discretisation ==
                                     "tustin" else "zoh", **kw)
        Ad, Bd, Cd, Dd = (np.asarray(m, float) for m in (sysd.A, sysd.B, sysd.C, sysd.D))
    else:
        Ad = np.zeros((0, 0)); Bd = np.zeros((0, 1)); Cd = np.zeros((1, 0))
        Dd = np.array([[ctrl.D]])
    q, qd = initial_state(params, env_true.stiffness_N_per_m)
    x = np.zeros(n)
    n_samples = int(np.ceil(t_end_s / Ts - 1e-9))
    ring: deque = deque()
    e_prev = None
    f = None
    t_out, e_out, tau_out = [], [], []
    wall0 = time.perf_counter()

    def tau_at(t, q, qd, v_hold, tau_hold):
        if cond.sample_whole_law:
            tau = tau_hold
        else:
            tau = _control(t, q, qd, None, ctrl, params, env_true, v_held=v_hold)[0]
        return np.clip(tau, -L, L)

    def rhs(t, y, v_hold, tau_hold):
        q, qd = y[0:2], y[2:4]
        tau = tau_at(t, q, qd, v_hold, tau_hold)
        f_act = y[4:6] if lag else tau
        J = jacobian(q)
        x_ee = np.array([q[0] * np.cos(q[1]), q[0] * np.sin(q[1])])
        Fe = contact_force(x_ee, env_true)
        qdd = np.linalg.solve(inertia(q, params.robot),
                              f_act + J.T @ Fe - coriolis(q, qd, params.robot) @ qd)
        return np.concatenate([qd, qdd] + ([(tau - y[4:6]) / scenario.tau_m_s] if lag else []))

    for j in range(n_samples):
        t = j * Ts
        _, e, *_, edot = _control(t, q, qd, None, ctrl, params, env_true, v_held=0.0)
        if e_prev is None:
            e_prev = e - Ts * edot
        v = float((Cd @ x)[0] if n else 0.0) + float(Dd[0, 0]) * e \
            + ctrl.D_dot * (e - e_prev) / Ts
        x = Ad @ x + Bd[:, 0] * e if n else x
        e_prev = e
        tau_j = _control(t, q, qd, None, ctrl, params, env_true, v_held=v)[0]
        if j == 0:   # the loop has been running at the initial state
            ring.extend([(v, tau_j)] * cond.delay_samples)
        ring.append((v, tau_j))
        v_hold, tau_hold = ring.popleft()
        tau_now = tau_at(t, q, qd, v_hold, tau_hold)
        if f is None:
            f = tau_now
        t_out.append(t); e_out.append(e); tau_out.append(tau_now)
        y0 = np.concatenate([q, qd] + ([f] if lag else []))
        sol = solve_ivp(rhs, (t, (j + 1) * Ts), y0, method=method, rtol=rtol, atol=atol,
                        args=(v_hold, tau_hold))
        if not sol.success:
            return {"success": False, "message": sol.message}
        y = sol.y[:, -1]
        q, qd = y[0:2], y[2:4]
        if lag:
            f = y[4:6]
    return {"success": True, "t_s": np.array(t_out), "e_force_N": np.array(e_out),
            "drive_command": np.array(tau_out), "final_state": np.concatenate([q, qd]),
            "wall_s": time.perf_counter() - wall0}
