"""Floquet multipliers of the nonlinear periodic orbit; simulated instability criterion."""

import math

import numpy as np

from rtverify.certify import floquet_multipliers, reference_orbit, simulated_instability
from rtverify.controller import pd_controller
from rtverify.model import (StudyParams, contact_force, desired_motion, forward_kinematics,
                            joint_acceleration)
from rtverify.simulate import Scenario, SimulationOptions, simulate

PARAMS = StudyParams()


def test_stable_and_unstable_orbits():
    ctrls = [pd_controller(400.0, math.inf), pd_controller(800.0, math.inf),
             pd_controller(950.0, math.inf), pd_controller(400.0, 1e3)]
    r = floquet_multipliers(ctrls, 1 / 400, PARAMS, n_steps=300)
    assert r.spectral_radius[0] < 1e-20 and r.spectral_radius[1] < 1e-3
    assert r.spectral_radius[2] > 10 and r.spectral_radius[3] > 10
    assert list(r.stable) == [True, True, False, False]
    assert r.converged[:2].all()
    # the orbit's force error is a few N at ω0 = 400 (RMS ≈ 2.45 N in simulation)
    assert 2.0 < r.max_force_error_N[0] < 10.0


def test_discretisation_converged():
    ctrls = [pd_controller(900.0, math.inf), pd_controller(910.0, 1e6)]
    a = floquet_multipliers(ctrls, 1 / 400, PARAMS, n_steps=250)
    b = floquet_multipliers(ctrls, 1 / 400, PARAMS, n_steps=500)
    # log ρ changes by < 0.05 (growth rate < 0.05 1/s); the ω0 limit by < 0.3 rad/s
    assert np.all(np.abs(np.log(a.spectral_radius) - np.log(b.spectral_radius)) < 0.05)


def test_reference_orbit_solves_design_model():
    t = np.linspace(0.0, 1.0, 7)
    y, yd = reference_orbit(t, PARAMS, 0)
    q, qd, f = y[:, 0:2], y[:, 2:4], y[:, 4:6]
    # periodic
    y1, _ = reference_orbit(t + 1.0, PARAMS, 0)
    assert np.allclose(y, y1, atol=1e-12)
    # on the desired circle at the desired contact force, against the model's own functions
    x = forward_kinematics(q)
    Fe = contact_force(x, PARAMS.environment)
    assert np.allclose(np.linalg.norm(Fe, axis=1), PARAMS.task.force_N, rtol=1e-9)
    env = PARAMS.environment
    c = np.asarray(env.center_m)
    dm = desired_motion(t, PARAMS)        # on the surface, radius R, at the desired angle
    rho0 = env.radius_m - PARAMS.task.force_N / env.stiffness_N_per_m
    assert np.allclose(x, c + (dm.x_m - c) * (rho0 / env.radius_m), atol=1e-12)
    # the equations of motion (1) hold along it: ẏ = (q̇, H⁻¹(f + Jᵀ F_e − C q̇), ḟ)
    assert np.allclose(yd[:, 0:2], qd, atol=1e-12)
    qdd = joint_acceleration(q, qd, f, Fe, PARAMS.robot)
    assert np.allclose(yd[:, 2:4], qdd, rtol=1e-7, atol=1e-9)
    # ḟ against a central difference of f (an independent derivative)
    h = 1e-5
    fdot = (reference_orbit(t + h, PARAMS, 0)[0][:, 4:6]
            - reference_orbit(t - h, PARAMS, 0)[0][:, 4:6]) / (2 * h)
    assert np.allclose(yd[:, 4:6], fdot, rtol=1e-5, atol=1e-6 * np.abs(f).max())


def test_simulated_instability_criterion():
    sc = [Scenario(pd_controller(800.0, 1e6), 1 / 400), Scenario(pd_controller(950.0, 1e6), 1 / 400),
          Scenario(pd_controller(400.0, 1e3), 1 / 400)]
    res = simulate(sc, PARAMS, SimulationOptions(t_end_s=2.0))
    assert list(simulated_instability(res)) == [False, True, True]


def test_counterfactual_without_lagged_compensation_limit_is_two_over_tau():
    # nonlinear periodic orbit of the model whose −Jᵀ F_e bypasses the drive lag:
    # the ideal-PD limit is 2/τ_m = 800 rad/s (the paper's number), not ≈ 905
    ctrls = [pd_controller(795.0, math.inf), pd_controller(806.0, math.inf),
             pd_controller(850.0, math.inf)]
    cf = floquet_multipliers(ctrls, 1 / 400, PARAMS, n_steps=250, lag_on_force_compensation=False)
    ev = floquet_multipliers(ctrls, 1 / 400, PARAMS, n_steps=250)
    assert list(cf.stable) == [True, False, False]
    assert list(ev.stable) == [True, True, True]


def test_batched_floquet_limit():
    from rtverify.certify._table import floquet_limits_batched
    (w,) = floquet_limits_batched([{"kind": "pd", "tau_m_s": 1 / 400, "delta_rad_s": math.inf,
                                    "bracket": (880.0, 930.0)}], n_grid=6, n_rounds=2)
    assert 900.0 < w < 910.0
