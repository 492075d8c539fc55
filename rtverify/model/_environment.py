"""Penalty contact with the disk and the desired trajectory / force of the task (paper Sec. 2.1–2.3)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rtverify.model._params import EnvironmentParams, StudyParams

__all__ = ["contact_force", "penetration", "DesiredMotion", "desired_motion", "task_frame"]


def penetration(x, env: EnvironmentParams) -> tuple[np.ndarray, np.ndarray]:
    """Penetration depth d = r_e − |x − c| (m) and outward unit normal n = (x − c)/|x − c|.

    Parameters
    ----------
    x : array_like, shape (..., 2)
        End-effector position (m).
    env : EnvironmentParams

    Returns
    -------
    d : ndarray, shape (...)
        Positive inside the disk.
    n : ndarray, shape (..., 2)
    """
    rel = np.asarray(x, float) - np.asarray(env.center_m)
    rho = np.hypot(rel[..., 0], rel[..., 1])
    if np.any(rho == 0):
        raise ValueError("`x` is at the disk centre, where the contact normal is undefined")
    return env.radius_m - rho, rel / rho[..., None]


def contact_force(x, env: EnvironmentParams) -> np.ndarray:
    """Force of the environment on the end effector, F_e = K_e max(d, 0) n (N).

    Contact is lost (F_e = 0) when d ≤ 0 and regained when d > 0.

    Parameters
    ----------
    x : array_like, shape (..., 2)
        End-effector position (m).
    env : EnvironmentParams

    Returns
    -------
    ndarray, shape (..., 2)
    """
    d, n = penetration(x, env)
    return (env.stiffness_N_per_m * np.maximum(d, 0.0))[..., None] * n


def task_frame(x, env: EnvironmentParams) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Task frame at the actual angle ψ = atan2(x2 − b, x1 − a).

    Returns
    -------
    psi : ndarray, shape (...)
        ψ (rad).
    n : ndarray, shape (..., 2)
        Normal (first row of R⁻¹), outward.
    t : ndarray, shape (..., 2)
        Tangent (second row of R⁻¹), direction of increasing ψ.
    """
    rel = np.asarray(x, float) - np.asarray(env.center_m)
    psi = np.arctan2(rel[..., 1], rel[..., 0])
    n = np.stack([np.cos(psi), np.sin(psi)], axis=-1)
    t = np.stack([-np.sin(psi), np.cos(psi)], axis=-1)
    return psi, n, t


@dataclass(frozen=True)
class DesiredMotion:
    """Desired trajectory and force at given times (arrays with shape (..., 2) unless noted).

    Attributes
    ----------
    psi_rad : ndarray, shape (...)
        ψ_d.
    x_m, xd_m_s, xdd_m_s2 : ndarray
        x_d, ẋ_d, ẍ_d.
    F_N, Fdd_N_s2 : ndarray
        F_d = F_n n_d and F̈_d = ẍ_d F_n / R_d (Ḟ_d = ẋ_d F_n / R_d is ``Fd_N_s``).
    Fd_N_s : ndarray
    """

    psi_rad: np.ndarray
    x_m: np.ndarray
    xd_m_s: np.ndarray
    xdd_m_s2: np.ndarray
    F_N: np.ndarray
    Fd_N_s: np.ndarray
    Fdd_N_s2: np.ndarray


def desired_motion(t, params: StudyParams) -> DesiredMotion:
    """Desired trajectory x_d(t) = c + R_d (cos ψ_d, sin ψ_d), ψ_d = ω t + ψ_0, and F_d.

    Parameters
    ----------
    t : array_like
        Time (s), any shape.
    params : StudyParams

    Returns
    -------
    DesiredMotion
    """
    t = np.asarray(t, float)
    R = params.desired_radius_m
    w = params.task.angular_rate_rad_s
    psi = w * t + params.task.phase0_rad
    c, s = np.cos(psi), np.sin(psi)
    nd = np.stack([c, s], axis=-1)
    td = np.stack([-s, c], axis=-1)
    center = np.asarray(params.environment.center_m)
    x = center + R * nd
    xd = R * w * td
    xdd = -R * w**2 * nd
    Fn = params.task.force_N
    return DesiredMotion(psi_rad=psi, x_m=x, xd_m_s=xd, xdd_m_s2=xdd,
                         F_N=Fn * nd, Fd_N_s=xd * Fn / R, Fdd_N_s2=xdd * Fn / R)
