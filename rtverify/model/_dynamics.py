"""RT-robot dynamics, equation (1)–(2) of the paper, vectorized over leading batch axes.

Joint coordinates q = (r, φ): prismatic radius r (m) and rotation φ (rad). The end effector
is at x = (r cos φ, r sin φ). Every function accepts arrays whose last axis is the joint (or
Cartesian) axis of length 2 and any number of leading batch axes.
"""

from __future__ import annotations

import numpy as np

from rtverify.model._params import RobotParams

__all__ = [
    "inertia", "coriolis", "jacobian", "jacobian_dot", "forward_kinematics",
    "inverse_kinematics", "joint_acceleration", "kinetic_energy",
]


def _split(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    q = np.asarray(q, dtype=float)
    if q.shape[-1:] != (2,):
        raise ValueError(f"`q` must have a last axis of length 2, got shape {q.shape}")
    return q[..., 0], q[..., 1]


def inertia(q, robot: RobotParams) -> np.ndarray:
    """Inertia matrix H(q) = diag(θ1, θ1 r² − 2 θ2 r + θ3).

    Parameters
    ----------
    q : array_like, shape (..., 2)
        Joint positions (r in m, φ in rad).
    robot : RobotParams

    Returns
    -------
    ndarray, shape (..., 2, 2)
        H in (kg, kg·m²).
    """
    r, _ = _split(q)
    H = np.zeros(r.shape + (2, 2))
    H[..., 0, 0] = robot.theta1_kg
    H[..., 1, 1] = robot.theta1_kg * r**2 - 2.0 * robot.theta2_kg_m * r + robot.theta3_kg_m2
    return H


def coriolis(q, qd, robot: RobotParams) -> np.ndarray:
    """Coriolis/centrifugal matrix C(q, q̇) with Ḣ − 2C skew-symmetric.

    C q̇ = (−(θ1 r − θ2) φ̇², 2 (θ1 r − θ2) ṙ φ̇), the velocity terms of equation (2).

    Parameters
    ----------
    q, qd : array_like, shape (..., 2)
        Joint positions and velocities (m, rad, m/s, rad/s).
    robot : RobotParams

    Returns
    -------
    ndarray, shape (..., 2, 2)
    """
    r, _ = _split(q)
    rd, phid = _split(qd)
    h = robot.theta1_kg * r - robot.theta2_kg_m
    C = np.zeros(np.broadcast(r, rd).shape + (2, 2))
    C[..., 0, 1] = -h * phid
    C[..., 1, 0] = h * phid
    C[..., 1, 1] = h * rd
    return C


def jacobian(q) -> np.ndarray:
    """Jacobian J(q) = ∂x/∂q of the end-effector position.

    Parameters
    ----------
    q : array_like, shape (..., 2)

    Returns
    -------
    ndarray, shape (..., 2, 2)
        [[cos φ, −r sin φ], [sin φ, r cos φ]].
    """
    r, phi = _split(q)
    c, s = np.cos(phi), np.sin(phi)
    J = np.empty(r.shape + (2, 2))
    J[..., 0, 0] = c
    J[..., 0, 1] = -r * s
    J[..., 1, 0] = s
    J[..., 1, 1] = r * c
    return J


def jacobian_dot(q, qd) -> np.ndarray:
    """Time derivative J̇(q, q̇) of the Jacobian.

    Parameters
    ----------
    q, qd : array_like, shape (..., 2)

    Returns
    -------
    ndarray, shape (..., 2, 2)
    """
    r, phi = _split(q)
    rd, phid = _split(qd)
    c, s = np.cos(phi), np.sin(phi)
    Jd = np.empty(np.broadcast(r, rd).shape + (2, 2))
    Jd[..., 0, 0] = -s * phid
    Jd[..., 0, 1] = -rd * s - r * c * phid
    Jd[..., 1, 0] = c * phid
    Jd[..., 1, 1] = rd * c - r * s * phid
    return Jd


def forward_kinematics(q) -> np.ndarray:
    """End-effector position x = (r cos φ, r sin φ) in m, shape (..., 2)."""
    r, phi = _split(q)
    return np.stack([r * np.cos(phi), r * np.sin(phi)], axis=-1)


def inverse_kinematics(x) -> np.ndarray:
    """Joint position q = (|x|, atan2(x2, x1)) of a Cartesian point x (m), shape (..., 2).

    Raises
    ------
    ValueError
        If a point lies at the base (r = 0), where J is singular.
    """
    x = np.asarray(x, dtype=float)
    if x.shape[-1:] != (2,):
        raise ValueError(f"`x` must have a last axis of length 2, got shape {x.shape}")
    r = np.hypot(x[..., 0], x[..., 1])
    if np.any(r <= 0):
        raise ValueError("`x` must not be at the base (r = 0), where the Jacobian is singular")
    return np.stack([r, np.arctan2(x[..., 1], x[..., 0])], axis=-1)


def joint_acceleration(q, qd, f, F_e, robot: RobotParams) -> np.ndarray:
    """Forward dynamics q̈ = H⁻¹ (f + Jᵀ F_e − C q̇) of equation (1) (no gravity).

    Parameters
    ----------
    q, qd : array_like, shape (..., 2)
        Joint positions / velocities.
    f : array_like, shape (..., 2)
        Drive force F (N) and torque M (N·m).
    F_e : array_like, shape (..., 2)
        Cartesian force of the environment on the end effector (N).
    robot : RobotParams

    Returns
    -------
    ndarray, shape (..., 2)
        (r̈ in m/s², φ̈ in rad/s²).
    """
    H = inertia(q, robot)
    rhs = (np.asarray(f, float) + np.einsum("...ji,...j->...i", jacobian(q), F_e)
           - np.einsum("...ij,...j->...i", coriolis(q, qd, robot), qd))
    return rhs / np.stack([H[..., 0, 0], H[..., 1, 1]], axis=-1)


def kinetic_energy(q, qd, robot: RobotParams) -> np.ndarray:
    """Kinetic energy ½ q̇ᵀ H(q) q̇ (J), shape (...)."""
    return 0.5 * np.einsum("...i,...ij,...j->...", qd, inertia(q, robot), qd)
