"""The hybrid position/force scheme of SPEC §3 (paper Fig. 3), vectorized over a batch.

Conventions: task frame component 0 = normal (outward), 1 = tangential. F_e is the force of
the environment on the end effector. The computed torque uses the *design* model and the
*measured* force:  τ = H J⁻¹ (u − J̇ q̇) + C q̇ − Jᵀ F_e,  u = u^x + u^f,
    u^x = ẍ_d + t (t · (k_d^x (ẋ_d − ẋ) + k_p^x (x_d − x)))
    u^f = −K_e⁻¹ (F̈_d + n v),   v = K(s) e_F,   e_F = n · (F_d − F_e).
Because τ is affine in the controller output v, ``loop_signals`` returns τ = τ0 + b v.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rtverify.model import StudyParams

__all__ = ["LoopSignals", "loop_signals"]


@dataclass(frozen=True)
class LoopSignals:
    """Signals of the hybrid loop at one time for a batch (arrays of shape (N,) or (N, 2)).

    Attributes
    ----------
    e_force_N, e_force_rate_N_s : ndarray (N,)
        Normal force error e_F = n·(F_d − F_e) and its exact time derivative.
    e_tangential_m : ndarray (N,)
        Tangential position error t·(x_d − x).
    e_position_m : ndarray (N, 2)
        Cartesian position error x_d − x.
    penetration_m : ndarray (N,)
        d = r_e − |x − c| (negative: contact lost).
    tau0, b : ndarray (N, 2)
        Commanded joint force/torque τ = tau0 + b v.
    F_e_N : ndarray (N, 2)
        Measured contact force.
    u0, u_dir : ndarray (N, 2)
        Cartesian acceleration command u = u^x + u^f = u0 + u_dir v (m/s²).
    """

    e_force_N: np.ndarray
    e_force_rate_N_s: np.ndarray
    e_tangential_m: np.ndarray
    e_position_m: np.ndarray
    penetration_m: np.ndarray
    tau0: np.ndarray
    b: np.ndarray
    F_e_N: np.ndarray
    u0: np.ndarray
    u_dir: np.ndarray


def loop_signals(t: float, q: np.ndarray, qd: np.ndarray, params: StudyParams) -> LoopSignals:
    """Evaluate the hybrid controller (everything but the force controller's dynamics).

    Parameters
    ----------
    t : float
        Time (s).
    q, qd : ndarray, shape (N, 2)
        Joint positions (m, rad) and velocities (m/s, rad/s).
    params : StudyParams

    Returns
    -------
    LoopSignals
    """
    rob, env, task = params.robot, params.environment, params.task
    r, phi = q[:, 0], q[:, 1]
    rd, phid = qd[:, 0], qd[:, 1]
    cphi, sphi = np.cos(phi), np.sin(phi)
    # kinematics
    x1, x2 = r * cphi, r * sphi
    v1 = cphi * rd - r * sphi * phid
    v2 = sphi * rd + r * cphi * phid
    # contact and task frame
    a, b0 = env.center_m
    p1, p2 = x1 - a, x2 - b0
    rho = np.sqrt(p1 * p1 + p2 * p2)
    n1, n2 = p1 / rho, p2 / rho           # = (cos ψ, sin ψ)
    t1, t2 = -n2, n1
    d = env.radius_m - rho
    Ke = env.stiffness_N_per_m
    in_contact = d > 0
    fmag = np.where(in_contact, Ke * d, 0.0)
    Fe1, Fe2 = fmag * n1, fmag * n2
    rho_dot = n1 * v1 + n2 * v2
    vt = t1 * v1 + t2 * v2                # = ρ ψ̇
    # desired motion
    Rd = params.desired_radius_m
    w = task.angular_rate_rad_s
    psid = w * t + task.phase0_rad
    cd, sd = np.cos(psid), np.sin(psid)
    xd1, xd2 = a + Rd * cd, b0 + Rd * sd
    vd1, vd2 = -Rd * w * sd, Rd * w * cd
    ad1, ad2 = -Rd * w * w * cd, -Rd * w * w * sd
    Fn = task.force_N
    # normal force error and its exact rate
    cos_dpsi = n1 * cd + n2 * sd           # n · n_d
    sin_dpsi = n2 * cd - n1 * sd           # sin(ψ − ψ_d)
    e_F = Fn * cos_dpsi - fmag
    psi_dot = vt / rho
    e_F_dot = -Fn * sin_dpsi * (psi_dot - w) + np.where(in_contact, Ke * rho_dot, 0.0)
    # trajectory loop (tangential projection), force feedforward
    ex1, ex2 = xd1 - x1, xd2 - x2
    w1 = params.kd_x * (vd1 - v1) + params.kp_x * ex1
    w2 = params.kd_x * (vd2 - v2) + params.kp_x * ex2
    wt = t1 * w1 + t2 * w2
    u1 = ad1 + t1 * wt - (ad1 * Fn / Rd) / Ke
    u2 = ad2 + t2 * wt - (ad2 * Fn / Rd) / Ke
    # computed torque  tau = H J^-1 (u - Jdot qd) + C qd - J^T F_e
    Jd_qd1 = -sphi * phid * rd + (-rd * sphi - r * cphi * phid) * phid
    Jd_qd2 = cphi * phid * rd + (rd * cphi - r * sphi * phid) * phid
    h11 = rob.theta1_kg
    h22 = rob.theta1_kg * r * r - 2.0 * rob.theta2_kg_m * r + rob.theta3_kg_m2
    hc = rob.theta1_kg * r - rob.theta2_kg_m

    def HJinv(y1, y2):
        # J^-1 = [[cos, sin], [-sin/r, cos/r]]
        return h11 * (cphi * y1 + sphi * y2), h22 * (-sphi * y1 + cphi * y2) / r

    a1, a2 = HJinv(u1 - Jd_qd1, u2 - Jd_qd2)
    Cqd1 = -hc * phid * phid
    Cqd2 = 2.0 * hc * rd * phid
    JtF1 = cphi * Fe1 + sphi * Fe2
    JtF2 = -r * sphi * Fe1 + r * cphi * Fe2
    tau0 = np.stack([a1 + Cqd1 - JtF1, a2 + Cqd2 - JtF2], axis=-1)
    b1, b2 = HJinv(-n1 / Ke, -n2 / Ke)
    return LoopSignals(
        e_force_N=e_F, e_force_rate_N_s=e_F_dot,
        e_tangential_m=t1 * ex1 + t2 * ex2,
        e_position_m=np.stack([ex1, ex2], axis=-1),
        penetration_m=d, tau0=tau0, b=np.stack([b1, b2], axis=-1),
        F_e_N=np.stack([Fe1, Fe2], axis=-1),
        u0=np.stack([u1, u2], axis=-1), u_dir=np.stack([-n1 / Ke, -n2 / Ke], axis=-1),
    )
