"""The hybrid position/force scheme of paper Sec. 3 (Fig. 3), vectorized over a batch.

Conventions: task frame component 0 = normal (outward), 1 = tangential. F_e is the force of
the environment on the end effector. The computed torque uses the *design* model and the
*measured* force:  τ = H J⁻¹ (u − J̇ q̇) + C q̇ − Jᵀ F_e,  u = u^x + u^f,
    u^x = ẍ_d + t (t · (k_d^x (ẋ_d − ẋ) + k_p^x (x_d − x)))
    u^f = −K_e⁻¹ (F̈_d + n v),   v = K(s) e_F,   e_F = n · (F_d − F_e).
Because τ is affine in the controller output v, ``loop_signals`` returns τ = τ0 + b v.
The formulas live once, in the compiled scalar kernel ``_kernel.hybrid_signals``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rtverify.closedloop._kernel import N_SIGNALS, batch_signals, pack_params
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
    q = np.ascontiguousarray(q, dtype=float)
    qd = np.ascontiguousarray(qd, dtype=float)
    if q.ndim != 2 or q.shape[1] != 2 or qd.shape != q.shape:
        raise ValueError(f"`q` and `qd` must have the same shape (N, 2), got {q.shape}, {qd.shape}")
    out = np.empty((q.shape[0], N_SIGNALS))
    batch_signals(float(t), q, qd, pack_params(params), out)
    return LoopSignals(
        e_force_N=out[:, 0], e_force_rate_N_s=out[:, 1], e_tangential_m=out[:, 2],
        e_position_m=out[:, 3:5], penetration_m=out[:, 5], tau0=out[:, 6:8], b=out[:, 8:10],
        F_e_N=out[:, 10:12], u0=out[:, 12:14], u_dir=out[:, 14:16],
    )
