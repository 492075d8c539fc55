"""Batched simulation: consistency, order of accuracy, reference integrator, divergence."""

import math

import numpy as np
import pytest

from rtverify.controller import ForceController, pd_controller
from rtverify.model import StudyParams, penetration, forward_kinematics
from rtverify.simulate import Scenario, SimulationOptions, initial_state, simulate
from rtverify.simulate._reference import simulate_reference


def test_initial_state_is_on_trajectory_with_desired_force():
    p = StudyParams()
    q0, qd0 = initial_state(p)
    d, n = penetration(forward_kinematics(q0), p.environment)
    assert d * p.environment.stiffness_N_per_m == pytest.approx(p.task.force_N, rel=1e-9)


def test_design_model_tracks_exactly():
    """Without drive lag the force loop is ë = −K e with e(0) = ė(0) = 0, so e_F stays at
    the integration-error level (K_e = 10⁶ N/m turns 1e-9 m into 1e-3 N)."""
    res = simulate([Scenario(pd_controller(400.0, 1e4), None)],
                   options=SimulationOptions(t_end_s=1.2, t_metric_start_s=0.2, dt_s=1e-4))
    assert res.stable[0]
    assert res.rms_force_N[0] < 1e-2          # vs ~2.5 N with the drive lag
    assert not res.contact_lost[0]


def test_batch_equals_one_by_one_bitwise():
    """Mixed controller orders (0, 1, 2) and a fast drive lag (own step) in one batch: every
    scenario gives the same bits as alone (padding is an exact no-op)."""
    scenarios = [Scenario(pd_controller(400.0, 1e5), 1 / 400, "a"),
                 Scenario(pd_controller(250.0, 1e3), 1 / 200, "b"),
                 Scenario(pd_controller(600.0, math.inf), 1 / 800, "c"),
                 Scenario(ForceController(A=[[-50.0, 0.0], [1.0, -3000.0]], B=[50.0, 0.0],
                                          C=[1e5, 2e5], D=1e5), 1 / 300, "d"),
                 Scenario(pd_controller(400.0, math.inf), 5e-5, "e")]
    opt = SimulationOptions(t_end_s=1.5, t_metric_start_s=0.5)
    batch = simulate(scenarios, options=opt)
    for order in (scenarios, scenarios[::-1]):
        other = simulate(order, options=opt)
        j = {s.label: i for i, s in enumerate(order)}
        for i, s in enumerate(scenarios):
            single = simulate([s], options=opt)
            for res, k in ((single, 0), (other, j[s.label])):
                for key in ("rms_position_m", "rms_force_N", "rms_position_euclid_m",
                            "max_force_N", "deviation_N", "dt_used_s"):
                    np.testing.assert_array_equal(getattr(batch, key)[i], getattr(res, key)[k],
                                                  err_msg=f"{key} of {s.label}")
                np.testing.assert_array_equal(batch.final_state[i, :6 + s.controller.order],
                                              res.final_state[k, :6 + s.controller.order])
                assert batch.status[i] == res.status[k]


def _final_error(ctrl, dts, t_end=0.3):
    sc = [Scenario(ctrl, 1 / 400)]
    # the steps themselves are under test: no step-doubling check
    ref = simulate(sc, options=SimulationOptions(t_end_s=t_end, t_metric_start_s=0.1,
                                                 dt_s=dts[-1] / 8,
                                                 step_check="never")).final_state[0, :4]
    errs = []
    for dt in dts:
        fs = simulate(sc, options=SimulationOptions(t_end_s=t_end, t_metric_start_s=0.1,
                                                    dt_s=dt, step_check="never")
                      ).final_state[0, :4]
        errs.append(np.abs(fs - ref).max() / np.abs(ref).max())
    return np.array(errs)


@pytest.mark.parametrize("ctrl", [pd_controller(400.0, 1e3), pd_controller(600.0, math.inf)])
def test_order_of_accuracy_is_four(ctrl):
    """RK4 with exact, cubic-Hermite controller stepping: observed order 4 (non-stiff)."""
    errs = _final_error(ctrl, [8e-4, 4e-4, 2e-4])
    orders = np.log2(errs[:-1] / errs[1:])
    assert np.all((orders > 3.6) & (orders < 4.7)), orders


def test_stiff_controller_does_not_limit_the_step():
    """δ = 10⁶ rad/s (δ·dt = 200): stable and accurate at the default step (order reduction
    to about 2 in this stiff limit, but errors below 1e-6)."""
    errs = _final_error(pd_controller(400.0, 1e6), [4e-4, 2e-4])
    assert errs[-1] < 1e-6
    assert errs[-1] < errs[0]


@pytest.mark.parametrize("scenario", [Scenario(pd_controller(300.0, 1e3), 1 / 400),
                                      Scenario(pd_controller(400.0, math.inf), 1 / 600)])
def test_rms_agrees_with_solve_ivp(scenario):
    """RMS errors agree with an adaptive DOP853 reference (rtol 1e-9) to 10⁻⁵ relative (README)."""
    ref = simulate_reference(scenario, method="DOP853", rtol=1e-9, atol=1e-12)
    assert ref["success"]
    res = simulate([scenario])
    assert res.stable[0]
    for key in ("rms_position_m", "rms_force_N", "rms_position_euclid_m"):
        assert getattr(res, key)[0] == pytest.approx(ref[key], rel=1e-5), key


def test_fast_drive_lag_is_stable_and_accurate_at_the_default_step():
    """τ_m = 5·10⁻⁵ s: RK4 on the drive lag alone would need dt/τ_m < 2.8; the step is
    refined to dt/2 for this scenario only, and agrees with dt = 10⁻⁵ s."""
    sc = [Scenario(pd_controller(400.0, math.inf), 5e-5)]
    res = simulate(sc)
    fine = simulate(sc, options=SimulationOptions(dt_s=1e-5))
    assert list(res.status) == ["stable"] and list(fine.status) == ["stable"]
    assert res.dt_s == 2e-4 and res.dt_used_s[0] == pytest.approx(1e-4, rel=1e-12)
    for key in ("rms_position_m", "rms_force_N", "rms_position_euclid_m"):
        assert getattr(res, key)[0] == pytest.approx(getattr(fine, key)[0], rel=1e-4), key


def test_hopeless_step_counts_are_refused():
    with pytest.raises(ValueError, match="tau_m_s"):
        simulate([Scenario(pd_controller(400.0, math.inf), 1e-12)])
    with pytest.raises(ValueError, match="dt_s"):
        simulate([Scenario(pd_controller(400.0, math.inf), 1 / 400)],
                 options=SimulationOptions(t_end_s=2.0, dt_s=1e-8))


@pytest.mark.parametrize("delta", [1e6, 1e9, 1e12, 1e15])
def test_large_delta_tends_to_the_ideal_pd(delta):
    """The tame PD k_p + k_d δ s/(s+δ) tends to k_p + k_d s as δ → ∞ (relative O(ω0/δ));
    the realisation (k_p + k_d δ) e − k_d δ z cancels catastrophically for large δ and is
    simulated in its rate-input form, so the RMS errors converge to the ideal PD's."""
    ideal = simulate([Scenario(pd_controller(400.0, math.inf), 1 / 400)])
    tame = simulate([Scenario(pd_controller(400.0, delta), 1 / 400)])
    assert list(tame.status) == ["stable"]
    for key in ("rms_position_m", "rms_force_N", "rms_position_euclid_m"):
        assert getattr(tame, key)[0] == pytest.approx(getattr(ideal, key)[0],
                                                      rel=1e-3 + 10 * 400.0 / delta), key


def test_overflowing_controller_is_refused():
    with pytest.raises(ValueError, match="coefficient"):
        simulate([Scenario(pd_controller(400.0, 1e300), 1 / 400)])


def test_integrator_failure_is_not_reported_as_divergence():
    """Design model (no lag) with ideal PD at ω0 = 2·10⁴ rad/s: the loop ë = −k_p e − k_d ė
    is stable for every ω0, but its double pole −ω0 is outside RK4's region at dt = 2·10⁻⁴
    (ω0 dt = 4 > 2.785). The coarse run diverges; the reported run is the refined one, stable
    and equal to a run asked for at dt/4."""
    sc = [Scenario(pd_controller(2e4, math.inf), None)]
    opt = dict(t_end_s=0.2, t_metric_start_s=0.1)
    res = simulate(sc, options=SimulationOptions(**opt))
    assert list(res.status) == ["stable"] and res.refined[0]
    assert res.dt_used_s[0] == pytest.approx(5e-5, rel=1e-12)
    fine = simulate(sc, options=SimulationOptions(dt_s=5e-5, **opt))
    assert list(fine.status) == ["stable"] and not fine.refined[0]
    np.testing.assert_array_equal(res.rms_force_N, fine.rms_force_N)
    raw = simulate(sc, options=SimulationOptions(refine_divergence=False, **opt))
    assert list(raw.status) == ["diverged"]


def test_divergence_is_reported_and_does_not_poison_the_batch():
    stable = Scenario(pd_controller(400.0, 1e5), 1 / 400)
    unstable = Scenario(pd_controller(3000.0, 1e6), 1 / 200)
    opt = SimulationOptions(t_end_s=1.5, t_metric_start_s=0.5)
    both = simulate([unstable, stable], options=opt)
    alone = simulate([stable], options=opt)
    assert list(both.status) == ["diverged", "stable"]
    assert 0 < both.diverged_at_s[0] < 1.5 and np.isnan(both.diverged_at_s[1])
    assert np.isnan(both.rms_force_N[0]) and np.isnan(both.rms_position_m[0])
    assert both.row(0)["rms_force_N"] is None
    np.testing.assert_array_equal(both.rms_force_N[1], alone.rms_force_N[0])
    assert both.refined[0] and not both.refined[1]


def test_contact_loss_is_detected():
    """The literal δ = 10³ rad/s at ω0 = 400 rad/s loses contact (it does not with δ = 10⁵)."""
    res = simulate([Scenario(pd_controller(400.0, 1e3), 1 / 400),
                    Scenario(pd_controller(400.0, 1e5), 1 / 400)])
    assert list(res.contact_lost) == [True, False]
    # one status vocabulary: a bounded run that lost contact is not called stable
    assert list(res.status) == ["contact_lost", "stable"]
    assert list(res.stable) == [False, True] and list(res.bounded) == [True, True]
    assert np.isfinite(res.rms_force_N).all()     # bounded runs keep their RMS values


def test_recording():
    res = simulate([Scenario(pd_controller(400.0, 1e5), 1 / 400)],
                   options=SimulationOptions(t_end_s=0.2, t_metric_start_s=0.1, record_stride=10))
    tr = res.trajectories
    assert tr["t_s"].shape == (101,) and tr["e_force_N"].shape == (101, 1)
    assert tr["x_m"].shape == (101, 1, 2)
    np.testing.assert_allclose(tr["t_s"][-1], 0.2)


@pytest.mark.parametrize("kwargs, match", [
    (dict(t_end_s=0.0), "t_end_s"), (dict(dt_s=-1e-4), "dt_s"), (dict(dt_s=float("nan")), "dt_s"),
    (dict(t_metric_start_s=3.0), "t_metric_start_s"), (dict(record_stride=0), "record_stride"),
    (dict(dt_s=5.0), "dt_s"),
])
def test_bad_options(kwargs, match):
    with pytest.raises(ValueError, match=match):
        SimulationOptions(**kwargs)


def test_bad_scenarios():
    with pytest.raises(ValueError, match="tau_m_s"):
        Scenario(pd_controller(400.0), 0.0)
    with pytest.raises(ValueError, match="tau_m_s"):
        Scenario(pd_controller(400.0), -1.0)
    with pytest.raises(ValueError, match="tau_m_s"):
        Scenario(pd_controller(400.0), float("inf"))
    with pytest.raises(TypeError, match="controller"):
        Scenario("pd", 1 / 400)
    with pytest.raises(ValueError, match="scenarios"):
        simulate([])
    with pytest.raises(TypeError, match="scenarios"):
        simulate([1.0])
    with pytest.raises(TypeError, match="params"):
        simulate([Scenario(pd_controller(400.0), 1 / 400)], params="paper")
