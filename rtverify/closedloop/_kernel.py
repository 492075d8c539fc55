"""Scalar, JIT-compiled kernel of the hybrid control law (the single source of its formulas).

``hybrid_signals`` evaluates, for one scenario at one time, everything of paper Sec. 3 except the
force controller's own dynamics. ``loop_signals`` (NumPy API) and the batched simulator both
call it, so the law is written once. Compiled with numba (``cache=True``: compiled once per
machine, then loaded from the cache).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from rtverify.model import StudyParams

__all__ = ["pack_params", "hybrid_signals", "measured_signals", "N_PARAMS", "N_SIGNALS"]

N_PARAMS = 14
N_SIGNALS = 16


def pack_params(params: StudyParams, true_stiffness_N_per_m: float | None = None) -> np.ndarray:
    """Flatten ``StudyParams`` into the float64 vector the kernel reads.

    Order: θ1, θ2, θ3, a, b, r_e, K_e, R_d, ψ̇_d, ψ_d(0), F_n, k_p^x, k_d^x, K_e,true.
    K_e (index 6) is the nominal stiffness the control law uses; K_e,true (index 13) is the
    stiffness of the surface (default: the nominal one).
    """
    rob, env, task = params.robot, params.environment, params.task
    ke_true = (env.stiffness_N_per_m if true_stiffness_N_per_m is None
               else float(true_stiffness_N_per_m))
    return np.array([rob.theta1_kg, rob.theta2_kg_m, rob.theta3_kg_m2,
                     env.center_m[0], env.center_m[1], env.radius_m, env.stiffness_N_per_m,
                     params.desired_radius_m, task.angular_rate_rad_s, task.phase0_rad,
                     task.force_N, params.kp_x, params.kd_x, ke_true], dtype=np.float64)


@numba.njit(cache=True, fastmath=False)
def hybrid_signals(t, r, phi, rd, phid, P):
    """Hybrid-loop signals for one scenario.

    Returns the tuple (e_F, ė_F, e_t, e_x1, e_x2, d, τ0_1, τ0_2, b_1, b_2, F_e1, F_e2,
    u0_1, u0_2, udir_1, udir_2, n_1, n_2, ψ̇): force error and its exact rate (N, N/s),
    tangential and Cartesian position errors (m), penetration (m), commanded torque
    τ = τ0 + b v, the contact force (N), the acceleration command u = u0 + udir v (m/s²), the
    outward contact normal and the rate of the actual angle ψ (rad/s). The contact force
    and the force error use the true stiffness P[13]; the law's −K_e⁻¹ scaling uses the
    nominal P[6].
    """
    th1, th2, th3 = P[0], P[1], P[2]
    a, b0, re, Ke = P[3], P[4], P[5], P[6]
    Ke_true = P[13]
    Rd, w, psi0, Fn, kpx, kdx = P[7], P[8], P[9], P[10], P[11], P[12]
    cphi = math.cos(phi)
    sphi = math.sin(phi)
    x1 = r * cphi
    x2 = r * sphi
    v1 = cphi * rd - r * sphi * phid
    v2 = sphi * rd + r * cphi * phid
    p1 = x1 - a
    p2 = x2 - b0
    rho = math.sqrt(p1 * p1 + p2 * p2)
    n1 = p1 / rho
    n2 = p2 / rho
    t1 = -n2
    t2 = n1
    d = re - rho
    fmag = Ke_true * d if d > 0.0 else 0.0
    Fe1 = fmag * n1
    Fe2 = fmag * n2
    rho_dot = n1 * v1 + n2 * v2
    vt = t1 * v1 + t2 * v2
    psid = w * t + psi0
    cd = math.cos(psid)
    sd = math.sin(psid)
    xd1 = a + Rd * cd
    xd2 = b0 + Rd * sd
    vd1 = -Rd * w * sd
    vd2 = Rd * w * cd
    ad1 = -Rd * w * w * cd
    ad2 = -Rd * w * w * sd
    cos_dpsi = n1 * cd + n2 * sd
    sin_dpsi = n2 * cd - n1 * sd
    e_F = Fn * cos_dpsi - fmag
    e_F_dot = -Fn * sin_dpsi * (vt / rho - w)
    if d > 0.0:
        e_F_dot += Ke_true * rho_dot
    ex1 = xd1 - x1
    ex2 = xd2 - x2
    w1 = kdx * (vd1 - v1) + kpx * ex1
    w2 = kdx * (vd2 - v2) + kpx * ex2
    wt = t1 * w1 + t2 * w2
    u1 = ad1 + t1 * wt - (ad1 * Fn / Rd) / Ke
    u2 = ad2 + t2 * wt - (ad2 * Fn / Rd) / Ke
    Jq1 = -sphi * phid * rd + (-rd * sphi - r * cphi * phid) * phid
    Jq2 = cphi * phid * rd + (rd * cphi - r * sphi * phid) * phid
    h22 = th1 * r * r - 2.0 * th2 * r + th3
    hc = th1 * r - th2
    y1 = u1 - Jq1
    y2 = u2 - Jq2
    a1 = th1 * (cphi * y1 + sphi * y2)
    a2 = h22 * (-sphi * y1 + cphi * y2) / r
    Cq1 = -hc * phid * phid
    Cq2 = 2.0 * hc * rd * phid
    JtF1 = cphi * Fe1 + sphi * Fe2
    JtF2 = -r * sphi * Fe1 + r * cphi * Fe2
    ud1 = -n1 / Ke
    ud2 = -n2 / Ke
    bb1 = th1 * (cphi * ud1 + sphi * ud2)
    bb2 = h22 * (-sphi * ud1 + cphi * ud2) / r
    return (e_F, e_F_dot, t1 * ex1 + t2 * ex2, ex1, ex2, d,
            a1 + Cq1 - JtF1, a2 + Cq2 - JtF2, bb1, bb2, Fe1, Fe2, u1, u2, ud1, ud2,
            n1, n2, vt / rho)


@numba.njit(cache=True, fastmath=False)
def measured_signals(s, r, phi, w1, w2):
    """The law's signals when the force sensor reads F_e + w (w = (w1, w2) in N, Cartesian).

    ``s`` is the tuple of ``hybrid_signals`` at (r, φ). With w constant, the measured normal
    force error is e_F − n·w, its rate ė_F − ψ̇ t·w (ṅ = ψ̇ t), and the compensation
    −Jᵀ(F_e + w) changes τ0 by −Jᵀ w. Returns (e_F,meas, ė_F,meas, Δτ0_1, Δτ0_2).
    """
    n1 = s[16]
    n2 = s[17]
    cphi = math.cos(phi)
    sphi = math.sin(phi)
    em = s[0] - (n1 * w1 + n2 * w2)
    dem = s[1] - s[18] * (n1 * w2 - n2 * w1)
    dtau1 = -(cphi * w1 + sphi * w2)
    dtau2 = -(r * cphi * w2 - r * sphi * w1)
    return em, dem, dtau1, dtau2


@numba.njit(cache=True)
def batch_signals(t, q, qd, P, out):
    """Fill ``out`` (N, N_SIGNALS) with ``hybrid_signals`` for each row of q, qd (N, 2)."""
    for i in range(q.shape[0]):
        s = hybrid_signals(t, q[i, 0], q[i, 1], qd[i, 0], qd[i, 1], P)
        for k in range(16):
            out[i, k] = s[k]
