"""Evaluation conditions in the refutation's simulation stage: cache keys and the default path."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd
import pytest

from rtverify.controller import pd_controller
from rtverify.model import EvaluationConditions, StudyParams
from rtverify.refute._run import _Cache, _salt, _simulate_all, sim_key
from rtverify.simulate import Scenario, SimulationOptions, simulate

ROOT = Path(__file__).resolve().parents[3]
SHORT = {"t_end_s": 0.3, "t_metric_start_s": 0.15, "dt_s": 4e-4,
         "max_position_error_m": 0.05, "max_force_error_N": 1e4}


def test_sim_key_separates_conditions_and_keeps_the_default_key():
    c, p = pd_controller(300.0, 3e4), StudyParams()
    base = sim_key(c, 0.0025, SHORT, p, "salt")
    assert sim_key(c, 0.0025, SHORT, p, "salt", EvaluationConditions()) == base
    assert sim_key(c, 0.0025, SHORT, p, "salt", EvaluationConditions().as_dict()) == base
    variants = [EvaluationConditions(stiffness_N_per_m=3e5),
                EvaluationConditions(stiffness_N_per_m=3e6),
                EvaluationConditions(sample_period_s=1 / 2000),
                EvaluationConditions(sample_period_s=1 / 2000, delay_samples=1),
                EvaluationConditions(sample_period_s=1 / 2000, discretisation="zoh"),
                EvaluationConditions(sample_period_s=1 / 2000, prewarp_rad_s=300.0),
                EvaluationConditions(noise_std_N=0.5, seed=1),
                EvaluationConditions(noise_std_N=0.5, seed=2),
                EvaluationConditions(torque_limit=(500.0, math.inf))]
    keys = {sim_key(c, 0.0025, SHORT, p, "salt", v) for v in variants}
    assert len(keys) == len(variants) and base not in keys
    # a dict of the fields gives the same key as the instance
    v = variants[-1]
    assert sim_key(c, 0.0025, SHORT, p, "salt", v.as_dict()) == sim_key(c, 0.0025, SHORT, p,
                                                                         "salt", v)


def test_cached_rows_are_not_reused_across_conditions(tmp_path):
    c, p = pd_controller(300.0, 3e4), StudyParams()
    soft = EvaluationConditions(stiffness_N_per_m=3e5)
    noisy = EvaluationConditions(sample_period_s=1 / 2000, delay_samples=1, noise_std_N=0.5,
                                 seed=3)
    cache = _Cache(tmp_path)
    jobs = [(c, 0.0025), (c, 0.0025, soft), (c, 0.0025, noisy)]
    rows = _simulate_all(jobs, p, SHORT, cache, "s", 1, False, "t")
    assert cache.misses == 3 and cache.hits == 0
    # each row is the direct simulation of its own conditions
    opt = SimulationOptions(**SHORT)
    for (_, t, *cond), row in zip(jobs, rows):
        sc = Scenario(c, t, conditions=cond[0] if cond else EvaluationConditions())
        direct = simulate([sc], p, opt)
        assert row["rms_force_N"] == float(direct.rms_force_N[0])
    assert rows[0]["rms_force_N"] != rows[1]["rms_force_N"] != rows[2]["rms_force_N"]
    assert rows[2]["conditions"]["noise_std_N"] == 0.5 and "conditions" not in rows[0]
    assert rows[2]["rms_noise_drive_command"][0] > 0
    # a fresh cache object on the same directory: all hits, the same rows
    cache2 = _Cache(tmp_path)
    again = _simulate_all(jobs, p, SHORT, cache2, "s", 1, False, "t")
    strip = lambda rs: [{k: v for k, v in r.items() if k != "key"} for r in rs]  # noqa: E731
    assert cache2.hits == 3 and cache2.misses == 0 and strip(again) == strip(rows)
    # another seed is a miss
    other = EvaluationConditions(sample_period_s=1 / 2000, delay_samples=1, noise_std_N=0.5,
                                 seed=4)
    _simulate_all([(c, 0.0025, other)], p, SHORT, cache2, "s", 1, False, "t")
    assert cache2.misses == 1


@pytest.mark.parametrize("member,delta,omega0", [
    ("pd[delta_rad_s=1e+06,omega0_rad_s=478]", 1e6, 478.0),
    ("pd[delta_rad_s=inf,omega0_rad_s=250]", math.inf, 250.0),
])
def test_default_path_reproduces_the_committed_refutation_rows(member, delta, omega0):
    """The simulation stage without conditions gives the committed paper/refute rows bit for
    bit (the PD design is closed form, so the member is rebuilt exactly)."""
    committed = pd.read_csv(ROOT / "paper" / "refute" / "refute_simulations.csv")
    want = committed[committed["member_id"] == member].sort_values("tau_m_s")
    assert len(want) == 5
    opt = {"t_end_s": 2.0, "dt_s": 2e-4, "t_metric_start_s": 1.0,
           "max_position_error_m": 0.05, "max_force_error_N": 1e4}
    c = pd_controller(omega0, delta)
    rows = _simulate_all([(c, float(t)) for t in want["tau_m_s"]], StudyParams(), opt,
                         _Cache(None), _salt(), 1, False, "t")
    for (_, w), r in zip(want.iterrows(), rows):
        for col in ("rms_force_N", "rms_position_m", "max_force_N", "rms_position_euclid_m"):
            assert r[col] == float(w[col]), (member, col)
        assert r["status"] == w["status"]
