"""The instability rule of ``SimulationResult.classify``: whole-period growth, checked
against the Floquet multipliers of the periodic orbit (an independent computation)."""

import math

import numpy as np
import pytest

from rtverify.certify import floquet_multipliers, omega0_limit_floquet, omega0_limit_simulated
from rtverify.certify._api import make_controller
from rtverify.model import StudyParams
from rtverify.simulate import Scenario, SimulationOptions, simulate

PARAMS = StudyParams()
TAU = 1 / 400


def test_growth_per_period_is_the_floquet_multiplier():
    """ω0 = 908 rad/s, τ_m = 1/400 s, PD with the default δ = 10³ ω0: the orbit is
    unstable (largest multiplier ≈ 2.3–2.6) and the run is flagged ``growing``; the measured
    per-period growth of the deviation from periodicity is that multiplier."""
    ctrl = make_controller("pd", 908.0, None)
    rho = floquet_multipliers([ctrl], TAU, PARAMS, n_steps=300).spectral_radius[0]
    assert rho > 2.0
    res = simulate([Scenario(ctrl, TAU)], PARAMS)
    assert list(res.status) == ["growing"]
    d = res.deviation_N[0]
    assert d[2] / d[1] == pytest.approx(rho, rel=0.1)


def test_one_period_extension_equals_a_longer_run():
    """With t_end = 2 s the third period is simulated only for the growth test; a 3 s run
    computes the same deviations bit for bit and reaches the same verdicts."""
    sc = [Scenario(make_controller("pd", w, None), TAU) for w in (400.0, 900.0, 908.0)]
    short = simulate(sc, PARAMS)
    long = simulate(sc, PARAMS, SimulationOptions(t_end_s=3.0))
    np.testing.assert_array_equal(short.deviation_N[1:, 1:3], long.deviation_N[1:, 1:3])
    assert list(short.status) == list(long.status) == ["stable", "stable", "growing"]
    # 900 rad/s (multiplier just below 1) decays slowly: extended and found decaying
    assert short.deviation_N[1, 2] < short.deviation_N[1, 1]
    # the settled run (deviation ≤ settle_N over the last half period) is not extended
    assert short.late_deviation_N[0] <= short.settle_N and np.isnan(short.deviation_N[0, 2])


def test_short_runs_make_no_growth_test():
    res = simulate([Scenario(make_controller("pd", 908.0, None), TAU)], PARAMS,
                   SimulationOptions(t_end_s=1.5, t_metric_start_s=0.5))
    assert list(res.status) == ["stable"]   # bounded and in contact; growth not testable


def test_simulated_limit_agrees_with_floquet():
    """PD, default δ, τ_m = 1/400 s: the simulated ω0 limit (1 rad/s grid) is within 0.2 %
    of the Floquet limit."""
    fl, _ = omega0_limit_floquet("pd", TAU, None, params=PARAMS)
    (sim,), info = omega0_limit_simulated([{"kind": "pd", "tau_m_s": TAU,
                                            "bracket": (fl - 10.0, fl + 10.0)}],
                                          params=PARAMS, n_grid=21)
    assert math.isfinite(sim) and info["unstable"][0][-1]
    assert abs(sim - fl) / fl < 2e-3, (sim, fl)


def test_growth_argument_is_validated():
    res = simulate([Scenario(make_controller("pd", 400.0, None), TAU)], PARAMS,
                   SimulationOptions(t_end_s=0.3, t_metric_start_s=0.1))
    with pytest.raises(ValueError, match="growth"):
        res.classify(growth=0.0)
