"""Shared helpers for the study tests: tiny, fast scenarios."""

import math

import pytest

from rtverify.controller import pd_controller
from rtverify.study import ScenarioSpec

FAST = dict(t_end_s=0.06, dt_s=5e-4, t_metric_start_s=0.02)


def fast_specs(omegas=(100.0, 200.0, 300.0), taus=(1 / 400,), delta=1e6, **kw):
    """PD specs with a very short simulation (fractions of a second each batch)."""
    opts = dict(FAST)
    opts.update(kw)
    return [ScenarioSpec("pd", w, t, options=(("delta_rad_s", delta),), **opts)
            for w in omegas for t in taus]


CALLS = []


def counting_factory(kind, omega0_rad_s, options):
    """PD-only factory that records every controller it builds (in-process runs only)."""
    CALLS.append((kind, omega0_rad_s))
    return pd_controller(omega0_rad_s, float(options.get("delta_rad_s", math.inf)))


counting_factory.cache_token = "closedloop.pd_controller"


@pytest.fixture
def calls():
    CALLS.clear()
    yield CALLS
    CALLS.clear()
