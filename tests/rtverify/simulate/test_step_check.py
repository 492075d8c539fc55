"""The step-doubling check: a step coarser than the default never decides a result."""

import math

import numpy as np
import pytest

import rtverify.simulate._simulate as sim_mod
from rtverify.controller import pd_controller
from rtverify.simulate import Scenario, SimulationOptions, simulate

PD400 = Scenario(pd_controller(400.0, math.inf), 1 / 400)


@pytest.fixture(scope="module")
def reference():
    """The default step (its convergence is documented, ~1e-5 relative) and a quarter of it."""
    return (simulate([PD400]),
            simulate([PD400], options=SimulationOptions(dt_s=5e-5, step_check="never")))


def test_default_step_agrees_with_a_quarter_of_it(reference):
    """The baseline the check relies on: the default step is converged."""
    base, fine = reference
    assert base.rms_force_N[0] == pytest.approx(fine.rms_force_N[0], rel=1e-4)


def test_a_huge_user_step_is_refined_until_it_agrees(reference):
    """dt = 0.5 s (four steps over the horizon) used to report `stable` with an RMS force error
    of 689 N; with the check the reported run is converged and agrees with the default one."""
    res = simulate([PD400], options=SimulationOptions(dt_s=0.5))
    never = simulate([PD400], options=SimulationOptions(dt_s=0.5, step_check="never"))
    assert abs(never.rms_force_N[0] / reference[0].rms_force_N[0] - 1) > 1.0   # the old answer
    assert list(res.status) == ["stable"] and res.refined[0]
    assert res.step_converged[0] and res.step_change[0] <= 1e-3
    assert res.dt_used_s[0] < 0.5 / 64
    for key in ("rms_force_N", "rms_position_m", "max_force_N", "max_position_m"):
        assert getattr(res, key)[0] == pytest.approx(getattr(reference[0], key)[0],
                                                     rel=2e-3), key


def test_the_check_does_not_touch_the_default_step(reference):
    """auto: no check at the default step (the same bits as step_check="never"); always: the
    default step passes its own check, so the reported run is the same."""
    base = reference[0]
    assert np.isnan(base.step_change[0]) and not base.refined[0]
    never = simulate([PD400], options=SimulationOptions(step_check="never"))
    always = simulate([PD400], options=SimulationOptions(step_check="always"))
    np.testing.assert_array_equal(base.rms_force_N, never.rms_force_N)
    np.testing.assert_array_equal(base.rms_force_N, always.rms_force_N)
    assert 0 <= always.step_change[0] <= 1e-3 and not always.refined[0]


def test_a_truly_unstable_loop_is_still_diverged_at_a_coarse_step():
    """Beyond the Floquet limit (PD, τ_m = 1/400 s: ≈ 904 rad/s) the loop diverges at every
    step: a coarse user step ends `diverged`, confirmed at two steps, the coarser no coarser
    than the default; a stable loop in the same batch is refined on its own."""
    bad = Scenario(pd_controller(1500.0, math.inf), 1 / 400)
    res = simulate([bad, PD400], options=SimulationOptions(dt_s=0.05))
    assert list(res.status) == ["diverged", "stable"]
    assert res.dt_used_s[0] <= 2e-4 * (1 + 1e-12)
    alone = simulate([PD400], options=SimulationOptions(dt_s=0.05))
    np.testing.assert_array_equal(res.rms_force_N[1], alone.rms_force_N[0])


def test_no_agreement_before_the_step_limit_is_not_converged(monkeypatch):
    """With a step limit too small to reach agreement the run is reported `not_converged`,
    without values (never as stable)."""
    monkeypatch.setattr(sim_mod, "MAX_STEPS", 2000)
    res = simulate([PD400], options=SimulationOptions(dt_s=0.25, refine_divergence=False))
    assert list(res.status) == ["not_converged"] and not res.step_converged[0]
    assert np.isnan(res.rms_force_N[0]) and res.row(0)["rms_force_N"] is None


@pytest.mark.parametrize("kwargs, match", [
    (dict(step_check="sometimes"), "step_check"), (dict(step_rtol=0.0), "step_rtol"),
    (dict(step_rtol=0.5), "step_rtol"), (dict(step_rtol=float("nan")), "step_rtol"),
])
def test_bad_step_check_options(kwargs, match):
    with pytest.raises(ValueError, match=match):
        SimulationOptions(**kwargs)
