"""Plant models of the study: parameters, RT-robot dynamics, drive lag, contact and task.

Public API
----------
RobotParams, DriveParams, EnvironmentParams, TaskParams, StudyParams
    Frozen, validated parameter objects (SI units, paper defaults).
EvaluationConditions
    Departures from the paper's ideal evaluation (true stiffness, sampled-data control,
    force-sensor noise, drive limits), all off by default.
inertia, coriolis, jacobian, jacobian_dot, forward_kinematics, inverse_kinematics
    Vectorized kinematics and dynamics of equation (2).
joint_acceleration, kinetic_energy
    Forward dynamics and energy.
drive_force_rate
    First-order drive lag τ_m ḟ + f = τ.
contact_force, penetration, task_frame, desired_motion, DesiredMotion
    Penalty contact with the disk, task frame, desired trajectory and force.
"""

import numpy as np

from rtverify.model._params import (DriveParams, EnvironmentParams, RobotParams,
                                    StudyParams, TaskParams)
from rtverify.model._conditions import EvaluationConditions
from rtverify.model._dynamics import (coriolis, forward_kinematics, inertia,
                                      inverse_kinematics, jacobian, jacobian_dot,
                                      joint_acceleration, kinetic_energy)
from rtverify.model._environment import (DesiredMotion, contact_force, desired_motion,
                                         penetration, task_frame)


def drive_force_rate(f, tau, tau_m_s):
    """Drive lag of the evaluation model: ḟ = (τ − f) / τ_m.

    Parameters
    ----------
    f : array_like, shape (..., 2)
        Actual drive force / torque (N, N·m).
    tau : array_like, shape (..., 2)
        Commanded force / torque from the controller.
    tau_m_s : float or array_like, shape (...)
        Motor time constant τ_m (s), > 0.

    Returns
    -------
    ndarray, shape (..., 2)
    """
    tau_m = np.asarray(tau_m_s, float)
    if np.any(~np.isfinite(tau_m)) or np.any(tau_m <= 0):
        raise ValueError(f"`tau_m_s` must be finite and > 0, got {tau_m_s!r}")
    return (np.asarray(tau, float) - np.asarray(f, float)) / tau_m[..., None]


__all__ = [
    "RobotParams", "DriveParams", "EnvironmentParams", "TaskParams", "StudyParams",
    "EvaluationConditions",
    "inertia", "coriolis", "jacobian", "jacobian_dot", "forward_kinematics",
    "inverse_kinematics", "joint_acceleration", "kinetic_energy", "drive_force_rate",
    "contact_force", "penetration", "task_frame", "desired_motion", "DesiredMotion",
]
