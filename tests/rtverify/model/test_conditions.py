"""EvaluationConditions: defaults are the paper's model, validation names the parameter."""

import math

import numpy as np
import pytest

from rtverify.model import EvaluationConditions
from rtverify.model._conditions import DEFAULT_NOISE_SAMPLE_PERIOD_S


def test_defaults_are_the_paper_model():
    c = EvaluationConditions()
    assert c.is_default and not c.sampled and not c.noisy
    assert c.limits == (math.inf, math.inf)
    assert c.true_stiffness(1e6) == 1e6
    # unlimited drives given explicitly are still the paper's model
    assert EvaluationConditions(torque_limit=math.inf).is_default


def test_derived_quantities():
    c = EvaluationConditions(stiffness_N_per_m=3e5, sample_period_s=1 / 2000, delay_samples=1,
                             discretisation="tustin", prewarp_rad_s=500.0, noise_std_N=0.5,
                             seed=7, torque_limit=(2000, 500))
    assert not c.is_default and c.sampled and c.noisy
    assert c.true_stiffness(1e6) == 3e5
    assert c.noise_period_s == 1 / 2000          # the sensor is read once per sample
    assert c.noise_bandwidth_rad_s == pytest.approx(math.pi * 2000)
    assert c.noise_psd_N2_s == pytest.approx(0.25 / 2000)
    assert c.limits == (2000.0, 500.0)
    assert EvaluationConditions(noise_std_N=1.0).noise_period_s == DEFAULT_NOISE_SAMPLE_PERIOD_S
    assert EvaluationConditions(torque_limit=300).torque_limit == (300.0, 300.0)
    d = EvaluationConditions(torque_limit=(math.inf, 40.0), noise_std_N=0.1).as_dict()
    assert d["torque_limit"] == [None, 40.0] and d["noise_period_s"] == 1e-4
    assert set(d) >= {"stiffness_N_per_m", "sample_period_s", "delay_samples", "discretisation",
                      "prewarp_rad_s", "sample_whole_law", "noise_std_N",
                      "noise_sample_period_s", "seed", "torque_limit"}


def test_frozen_and_hashable():
    c = EvaluationConditions(noise_std_N=0.1, torque_limit=[10, 20])
    with pytest.raises(Exception):
        c.noise_std_N = 1.0
    assert hash(c) == hash(EvaluationConditions(noise_std_N=0.1, torque_limit=(10.0, 20.0)))


@pytest.mark.parametrize("kwargs, exc, name", [
    ({"stiffness_N_per_m": 0.0}, ValueError, "stiffness_N_per_m"),
    ({"stiffness_N_per_m": math.inf}, ValueError, "stiffness_N_per_m"),
    ({"stiffness_N_per_m": "1e6"}, TypeError, "stiffness_N_per_m"),
    ({"sample_period_s": -1e-3}, ValueError, "sample_period_s"),
    ({"sample_period_s": math.nan}, ValueError, "sample_period_s"),
    ({"delay_samples": -1, "sample_period_s": 1e-3}, ValueError, "delay_samples"),
    ({"delay_samples": 1.0, "sample_period_s": 1e-3}, TypeError, "delay_samples"),
    ({"delay_samples": True, "sample_period_s": 1e-3}, TypeError, "delay_samples"),
    ({"delay_samples": 1}, ValueError, "delay_samples"),
    ({"discretisation": "euler", "sample_period_s": 1e-3}, ValueError, "discretisation"),
    ({"prewarp_rad_s": 100.0}, ValueError, "prewarp_rad_s"),
    ({"prewarp_rad_s": 100.0, "sample_period_s": 1e-3, "discretisation": "zoh"}, ValueError,
     "prewarp_rad_s"),
    ({"prewarp_rad_s": math.pi * 1000, "sample_period_s": 1e-3}, ValueError, "prewarp_rad_s"),
    ({"sample_whole_law": True}, ValueError, "sample_whole_law"),
    ({"sample_whole_law": 1, "sample_period_s": 1e-3}, TypeError, "sample_whole_law"),
    ({"noise_std_N": -0.1}, ValueError, "noise_std_N"),
    ({"noise_std_N": math.inf}, ValueError, "noise_std_N"),
    ({"noise_std_N": None}, TypeError, "noise_std_N"),
    ({"noise_sample_period_s": 0.0}, ValueError, "noise_sample_period_s"),
    ({"noise_sample_period_s": 3e-4, "sample_period_s": 1e-3}, ValueError,
     "noise_sample_period_s"),
    ({"seed": -1}, ValueError, "seed"),
    ({"seed": 1.5}, TypeError, "seed"),
    ({"torque_limit": 0.0}, ValueError, "torque_limit[0]"),
    ({"torque_limit": (10.0, -1.0)}, ValueError, "torque_limit[1]"),
    ({"torque_limit": (1.0, 2.0, 3.0)}, ValueError, "torque_limit"),
    ({"torque_limit": "big"}, TypeError, "torque_limit[0]"),
])
def test_bad_values_name_the_parameter(kwargs, exc, name):
    with pytest.raises(exc, match=f"`{name.replace('[', '.').replace(']', '.')}`"):
        EvaluationConditions(**kwargs)


def test_noise_period_must_divide_the_sample_period():
    c = EvaluationConditions(sample_period_s=1e-3, noise_sample_period_s=2.5e-4,
                             noise_std_N=1.0)
    assert c.noise_period_s == 2.5e-4
    assert np.isclose(c.noise_bandwidth_rad_s, math.pi / 2.5e-4)
