"""The hybrid scheme: computed torque linearizes the design model exactly; controllers."""

import math

import control
import numpy as np
import pytest

from rtverify.closedloop import loop_signals
from rtverify.controller import ForceController, pd_controller
from rtverify.model import StudyParams, jacobian, jacobian_dot, joint_acceleration

RNG = np.random.default_rng(7)


def test_computed_torque_gives_xdd_equal_u_on_design_model():
    """With f = τ (no drive lag) the closed loop is ẍ = u to machine precision."""
    p = StudyParams()
    n = 64
    # states near the disk, in and out of contact, arbitrary velocities
    psi = RNG.uniform(-math.pi, math.pi, n)
    rad = p.environment.radius_m + RNG.uniform(-3e-4, 3e-4, n)
    x = np.asarray(p.environment.center_m) + rad[:, None] * np.column_stack([np.cos(psi), np.sin(psi)])
    q = np.column_stack([np.hypot(x[:, 0], x[:, 1]), np.arctan2(x[:, 1], x[:, 0])])
    qd = RNG.normal(size=(n, 2))
    v = RNG.normal(scale=1e5, size=n)
    for t in (0.0, 0.37, 1.5):
        sig = loop_signals(t, q, qd, p)
        tau = sig.tau0 + sig.b * v[:, None]
        qdd = joint_acceleration(q, qd, tau, sig.F_e_N, p.robot)
        xdd = np.einsum("nij,nj->ni", jacobian(q), qdd) + np.einsum("nij,nj->ni", jacobian_dot(q, qd), qd)
        u = sig.u0 + sig.u_dir * v[:, None]
        scale = np.abs(u).max()
        np.testing.assert_allclose(xdd, u, atol=1e-12 * scale, rtol=0)


def test_force_error_rate_is_the_time_derivative():
    """ė_F returned by loop_signals is d/dt e_F along a motion (finite differences)."""
    p = StudyParams()
    q = np.array([[0.55, 1.4], [0.7, 1.6]])
    qd = np.array([[0.3, -2.0], [-0.1, 1.0]])
    qdd = np.array([[1.0, 0.5], [-2.0, 0.3]])
    eps = 1e-7
    t = 0.2
    sp = loop_signals(t + eps, q + eps * qd + 0.5 * eps**2 * qdd, qd + eps * qdd, p)
    sm = loop_signals(t - eps, q - eps * qd + 0.5 * eps**2 * qdd, qd - eps * qdd, p)
    s0 = loop_signals(t, q, qd, p)
    fd = (sp.e_force_N - sm.e_force_N) / (2 * eps)
    np.testing.assert_allclose(s0.e_force_rate_N_s, fd, rtol=1e-5)


@pytest.mark.parametrize("delta", [1e3, 1e5])
def test_pd_controller_transfer_function(delta):
    w0 = 400.0
    K = pd_controller(w0, delta)
    w = np.logspace(0, 6, 13)
    s = 1j * w
    expected = w0**2 + 2 * w0 * delta * s / (s + delta)
    np.testing.assert_allclose(K.frequency_response(w), expected, rtol=1e-12)
    ideal = pd_controller(w0, math.inf)
    np.testing.assert_allclose(ideal.frequency_response(w), w0**2 + 2 * w0 * s, rtol=1e-14)
    assert K.order == 1 and ideal.order == 0


def test_from_statespace_round_trip():
    sys = control.ss(control.tf([2.0, 3.0], [1.0, 4.0, 5.0]))
    K = ForceController.from_statespace(sys)
    w = np.logspace(-1, 2, 7)
    np.testing.assert_allclose(K.frequency_response(w), sys(1j * w), rtol=1e-12)
    with pytest.raises(ValueError, match="SISO"):
        ForceController.from_statespace(control.ss(np.eye(2) * -1, np.eye(2), np.eye(2), np.zeros((2, 2))))
    with pytest.raises(TypeError, match="sys"):
        ForceController.from_statespace("not a system")


@pytest.mark.parametrize("kwargs, match", [
    (dict(A=[[1.0, 0.0]], B=[1.0], C=[1.0]), "A"),
    (dict(A=[[-1.0]], B=[1.0, 2.0], C=[1.0]), "B"),
    (dict(A=[[-1.0]], B=[1.0], C=[1.0, 1.0]), "C"),
    (dict(A=[[-1.0]], B=[np.nan], C=[1.0]), "B"),
    (dict(A=[[-1.0]], B=[1.0], C=[1.0], D=[1.0, 2.0]), "D"),
])
def test_bad_controllers(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ForceController(**kwargs)


@pytest.mark.parametrize("w0, delta, match", [(0.0, 1e3, "omega0"), (-5.0, 1e3, "omega0"),
                                              (400.0, 0.0, "delta"), (400.0, np.nan, "delta"),
                                              (np.inf, 1e3, "omega0")])
def test_bad_pd_parameters(w0, delta, match):
    with pytest.raises(ValueError, match=match):
        pd_controller(w0, delta)
