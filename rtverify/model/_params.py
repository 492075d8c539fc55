"""Frozen, validated parameter objects of the RT-robot study (paper Sec. 2.1–2.3).

All quantities are SI: m, kg, s, N, rad. Defaults are the paper's values (Table 1, §2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from rtverify._validate import check_positive, check_finite

__all__ = ["RobotParams", "DriveParams", "EnvironmentParams", "TaskParams", "StudyParams"]


@dataclass(frozen=True)
class RobotParams:
    """Lumped parameters θ1, θ2, θ3 of the RT robot, equation (2) of the paper.

    Parameters
    ----------
    theta1_kg : float
        θ1 = m + m_l, translating mass of the prismatic joint (kg). Default 15.
    theta2_kg_m : float
        θ2, first mass moment (kg·m). Default 10, the value of the paper's Table 1.
        The paper's formula θ2 = m l / 2 would give 5 kg·m; the table is stated to hold
        the values used in the computations, so 10 is the default (see README).
    theta3_kg_m2 : float
        θ3 = I + m l²/3, rotational inertia about the base (kg·m²). Default 5 + 10/3.

    Notes
    -----
    The inertia H(q) = diag(θ1, θ1 r² − 2 θ2 r + θ3) must stay positive definite on the
    workspace; ``positive_definite_for`` checks it for a range of r.
    """

    theta1_kg: float = 15.0
    theta2_kg_m: float = 10.0
    theta3_kg_m2: float = 5.0 + 10.0 / 3.0

    def __post_init__(self) -> None:
        check_positive("theta1_kg", self.theta1_kg)
        check_finite("theta2_kg_m", self.theta2_kg_m)
        check_positive("theta3_kg_m2", self.theta3_kg_m2)
        # θ1 r² − 2 θ2 r + θ3 > 0 for every r  <=>  θ2² < θ1 θ3
        if self.theta2_kg_m**2 >= self.theta1_kg * self.theta3_kg_m2:
            raise ValueError(
                "`theta2_kg_m` must satisfy theta2^2 < theta1*theta3 "
                f"(|theta2| < {math.sqrt(self.theta1_kg * self.theta3_kg_m2):.4g} kg m) "
                f"so that the inertia matrix is positive definite; got {self.theta2_kg_m!r}"
            )

    @classmethod
    def from_physical(cls, m_kg: float = 10.0, m_load_kg: float = 5.0,
                      inertia_kg_m2: float = 5.0, length_m: float = 1.0) -> "RobotParams":
        """Parameters from the physical data by the paper's formulas (3).

        Parameters
        ----------
        m_kg, m_load_kg : float
            Link mass m and load mass m_l (kg).
        inertia_kg_m2 : float
            Link inertia I (kg·m²).
        length_m : float
            Link length l (m).

        Returns
        -------
        RobotParams
            With θ2 = m l / 2 (= 5 kg·m for the paper's data, not Table 1's 10).
        """
        for name, value in (("m_kg", m_kg), ("m_load_kg", m_load_kg),
                            ("inertia_kg_m2", inertia_kg_m2), ("length_m", length_m)):
            check_positive(name, value)
        return cls(theta1_kg=m_kg + m_load_kg,
                   theta2_kg_m=0.5 * m_kg * length_m,
                   theta3_kg_m2=inertia_kg_m2 + m_kg * length_m**2 / 3.0)


@dataclass(frozen=True)
class DriveParams:
    """First-order drive lag τ_m ḟ + f = τ of the evaluation model (paper Sec. 2.2).

    Parameters
    ----------
    tau_m_s : float
        Motor time constant τ_m (s), equal on both drives; must be > 0. Default 1/400.
    """

    tau_m_s: float = 1.0 / 400.0

    def __post_init__(self) -> None:
        check_positive("tau_m_s", self.tau_m_s)


@dataclass(frozen=True)
class EnvironmentParams:
    """The rigid-ish disk the robot presses on (penalty contact).

    Parameters
    ----------
    center_m : tuple of float
        Disk centre c = (a, b) (m). Default (0, 0.5).
    radius_m : float
        Disk radius r_e (m). Default 0.25.
    stiffness_N_per_m : float
        Contact stiffness K_e (N/m), assumed known exactly. Default 1e6.
    """

    center_m: tuple[float, float] = (0.0, 0.5)
    radius_m: float = 0.25
    stiffness_N_per_m: float = 1.0e6

    def __post_init__(self) -> None:
        if len(self.center_m) != 2:
            raise ValueError(f"`center_m` must have 2 components, got {len(self.center_m)}")
        for k, c in enumerate(self.center_m):
            check_finite(f"center_m[{k}]", c)
        object.__setattr__(self, "center_m", (float(self.center_m[0]), float(self.center_m[1])))
        check_positive("radius_m", self.radius_m)
        check_positive("stiffness_N_per_m", self.stiffness_N_per_m)
        cx, cy = self.center_m
        if math.hypot(cx, cy) <= self.radius_m:
            raise ValueError("the disk (`center_m`, `radius_m`) must not contain the robot base "
                             "at the origin, where the Jacobian is singular")


@dataclass(frozen=True)
class TaskParams:
    """Desired circular trajectory and normal force (paper Sec. 2.3).

    Parameters
    ----------
    radius_m : float or None
        Radius R_d of the desired circle (m); None means "the disk radius r_e".
    angular_rate_rad_s : float
        ψ̇_d (rad/s). Default 2π (one revolution per second).
    phase0_rad : float
        ψ_d(0) (rad). Default −π/4.
    force_N : float
        Desired normal force F_n (N), > 0. Default 100.
    """

    radius_m: float | None = None
    angular_rate_rad_s: float = 2.0 * math.pi
    phase0_rad: float = -math.pi / 4.0
    force_N: float = 100.0

    def __post_init__(self) -> None:
        if self.radius_m is not None:
            check_positive("radius_m", self.radius_m)
        check_finite("angular_rate_rad_s", self.angular_rate_rad_s)
        check_finite("phase0_rad", self.phase0_rad)
        check_positive("force_N", self.force_N)


@dataclass(frozen=True)
class StudyParams:
    """Everything fixed in the study: robot, environment, task and trajectory-loop gains.

    Parameters
    ----------
    robot : RobotParams
    environment : EnvironmentParams
    task : TaskParams
    omega_x_rad_s : float
        Natural frequency of the fixed PD trajectory loop (rad/s): k_p^x = ω_x², k_d^x = 2 ω_x.
        Default 140.
    """

    robot: RobotParams = field(default_factory=RobotParams)
    environment: EnvironmentParams = field(default_factory=EnvironmentParams)
    task: TaskParams = field(default_factory=TaskParams)
    omega_x_rad_s: float = 140.0

    def __post_init__(self) -> None:
        for name, typ in (("robot", RobotParams), ("environment", EnvironmentParams),
                          ("task", TaskParams)):
            if not isinstance(getattr(self, name), typ):
                raise TypeError(f"`{name}` must be a {typ.__name__}, got "
                                f"{type(getattr(self, name)).__name__}")
        check_positive("omega_x_rad_s", self.omega_x_rad_s)

    @property
    def desired_radius_m(self) -> float:
        """R_d (m): the task radius, defaulting to the disk radius."""
        return self.environment.radius_m if self.task.radius_m is None else self.task.radius_m

    @property
    def kp_x(self) -> float:
        """Trajectory-loop stiffness gain k_p^x (1/s²)."""
        return self.omega_x_rad_s**2

    @property
    def kd_x(self) -> float:
        """Trajectory-loop damping gain k_d^x (1/s)."""
        return 2.0 * self.omega_x_rad_s
