"""The RT-robot model against equation (2) of the paper, energy conservation, validation."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rtverify.model import (DriveParams, EnvironmentParams, RobotParams, StudyParams, TaskParams,
                            contact_force, coriolis, desired_motion, drive_force_rate,
                            forward_kinematics, inertia, inverse_kinematics, jacobian,
                            jacobian_dot, joint_acceleration, kinetic_energy, penetration)

RNG = np.random.default_rng(2345)


def _random_states(n=50):
    q = np.column_stack([RNG.uniform(0.2, 0.9, n), RNG.uniform(-math.pi, math.pi, n)])
    qd = RNG.normal(size=(n, 2))
    qdd = RNG.normal(size=(n, 2))
    Fe = RNG.normal(scale=100.0, size=(n, 2))
    return q, qd, qdd, Fe


@pytest.mark.parametrize("robot", [RobotParams(), RobotParams.from_physical(),
                                   RobotParams(20.0, -3.0, 2.0)])
def test_equation_2_term_by_term(robot):
    """H q̈ + C q̇ − Jᵀ F_e equals the left/right sides of (2) written out by hand."""
    q, qd, qdd, Fe = _random_states()
    r, phi = q.T
    rd, phid = qd.T
    th1, th2, th3 = robot.theta1_kg, robot.theta2_kg_m, robot.theta3_kg_m2
    F_paper = th1 * qdd[:, 0] - (th1 * r - th2) * phid**2 - Fe[:, 0] * np.cos(phi) - Fe[:, 1] * np.sin(phi)
    M_paper = ((th1 * r**2 - 2 * th2 * r + th3) * qdd[:, 1] + 2 * (th1 * r - th2) * rd * phid
               + Fe[:, 0] * r * np.sin(phi) - Fe[:, 1] * r * np.cos(phi))
    f = (np.einsum("nij,nj->ni", inertia(q, robot), qdd)
         + np.einsum("nij,nj->ni", coriolis(q, qd, robot), qd)
         - np.einsum("nji,nj->ni", jacobian(q), Fe))
    np.testing.assert_allclose(f[:, 0], F_paper, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(f[:, 1], M_paper, rtol=1e-12, atol=1e-9)
    # and the forward dynamics inverts it
    np.testing.assert_allclose(joint_acceleration(q, qd, f, Fe, robot), qdd, rtol=1e-10, atol=1e-10)


def test_jacobians_by_finite_differences():
    q, qd, _, _ = _random_states(20)
    eps = 1e-6
    for k in range(2):
        dq = np.zeros(2); dq[k] = eps
        fd = (forward_kinematics(q + dq) - forward_kinematics(q - dq)) / (2 * eps)
        np.testing.assert_allclose(jacobian(q)[..., k], fd, atol=1e-8)
    fd = (jacobian(q + eps * qd) - jacobian(q - eps * qd)) / (2 * eps)
    np.testing.assert_allclose(jacobian_dot(q, qd), fd, atol=1e-7)


def test_christoffel_skew_symmetry():
    """Ḣ − 2C is skew-symmetric, the property behind energy conservation."""
    robot = RobotParams()
    q, qd, _, _ = _random_states(20)
    eps = 1e-6
    Hdot = (inertia(q + eps * qd, robot) - inertia(q - eps * qd, robot)) / (2 * eps)
    S = Hdot - 2 * coriolis(q, qd, robot)
    np.testing.assert_allclose(S + np.swapaxes(S, -1, -2), 0.0, atol=1e-7)


def test_kinetic_energy_conserved_without_forces():
    robot = RobotParams()

    def rhs(t, y):
        q, qd = y[:2][None], y[2:][None]
        return np.concatenate([y[2:], joint_acceleration(q, qd, np.zeros((1, 2)),
                                                         np.zeros((1, 2)), robot)[0]])

    y0 = np.array([0.5, 0.3, 0.7, 2.0])
    sol = solve_ivp(rhs, (0, 3), y0, method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
    t = np.linspace(0, 3, 200)
    Y = sol.sol(t).T
    E = kinetic_energy(Y[:, :2], Y[:, 2:], robot)
    assert np.ptp(E) / E[0] < 1e-9
    # the motion is not trivial: r and phi both change substantially
    assert np.ptp(Y[:, 0]) > 0.3 and np.ptp(Y[:, 1]) > 1.0


def test_inverse_kinematics_round_trip():
    q, *_ = _random_states(20)
    np.testing.assert_allclose(inverse_kinematics(forward_kinematics(q)), q, atol=1e-12)


def test_contact_force_penalty_and_loss():
    env = EnvironmentParams()
    c = np.asarray(env.center_m)
    inside = c + (env.radius_m - 1e-4) * np.array([0.6, 0.8])
    outside = c + (env.radius_m + 1e-4) * np.array([0.6, 0.8])
    F = contact_force(np.stack([inside, outside]), env)
    np.testing.assert_allclose(F[0], 100.0 * np.array([0.6, 0.8]), rtol=1e-9)
    np.testing.assert_array_equal(F[1], 0.0)
    d, n = penetration(inside, env)
    assert d == pytest.approx(1e-4) and np.linalg.norm(n) == pytest.approx(1.0)


def test_desired_motion_derivatives():
    p = StudyParams()
    t = np.linspace(0, 1, 7)
    eps = 1e-6
    m, mp, mm = desired_motion(t, p), desired_motion(t + eps, p), desired_motion(t - eps, p)
    np.testing.assert_allclose((mp.x_m - mm.x_m) / (2 * eps), m.xd_m_s, atol=1e-7)
    np.testing.assert_allclose((mp.xd_m_s - mm.xd_m_s) / (2 * eps), m.xdd_m_s2, atol=1e-5)
    np.testing.assert_allclose((mp.Fd_N_s - mm.Fd_N_s) / (2 * eps), m.Fdd_N_s2, rtol=1e-6)
    # on the disk surface, desired force = 100 N along the outward normal
    np.testing.assert_allclose(np.linalg.norm(m.x_m - np.asarray(p.environment.center_m), axis=-1), 0.25)
    np.testing.assert_allclose(np.linalg.norm(m.F_N, axis=-1), 100.0)


def test_drive_lag():
    f = np.array([[1.0, 2.0]])
    np.testing.assert_allclose(drive_force_rate(f, np.array([[3.0, 2.0]]), 0.5), [[4.0, 0.0]])
    with pytest.raises(ValueError, match="tau_m_s"):
        drive_force_rate(f, f, 0.0)


@pytest.mark.parametrize("factory, match", [
    (lambda: DriveParams(tau_m_s=0.0), "tau_m_s"),
    (lambda: DriveParams(tau_m_s=-1e-3), "tau_m_s"),
    (lambda: DriveParams(tau_m_s=float("nan")), "tau_m_s"),
    (lambda: EnvironmentParams(stiffness_N_per_m=0.0), "stiffness_N_per_m"),
    (lambda: EnvironmentParams(stiffness_N_per_m=float("inf")), "stiffness_N_per_m"),
    (lambda: EnvironmentParams(center_m=(0.0, 0.5, 1.0)), "center_m"),
    (lambda: EnvironmentParams(center_m=(0.0, 0.1)), "base"),
    (lambda: RobotParams(theta1_kg=-1.0), "theta1_kg"),
    (lambda: RobotParams(theta2_kg_m=12.0), "theta2_kg_m"),
    (lambda: TaskParams(force_N=0.0), "force_N"),
    (lambda: StudyParams(omega_x_rad_s=float("nan")), "omega_x_rad_s"),
])
def test_bad_parameters_raise_value_error(factory, match):
    with pytest.raises(ValueError, match=match):
        factory()


def test_bad_types_raise_type_error():
    with pytest.raises(TypeError, match="tau_m_s"):
        DriveParams(tau_m_s="fast")
    with pytest.raises(TypeError, match="robot"):
        StudyParams(robot=5)
    with pytest.raises(ValueError, match="q"):
        inertia(np.zeros((3, 3)), RobotParams())


def test_parameters_are_frozen():
    with pytest.raises(AttributeError):
        RobotParams().theta2_kg_m = 5.0
