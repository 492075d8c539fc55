"""CLI-facing functions: certify_margin, stability_limit and their consistency."""

import math

import pytest

from rtverify.certify import (DEFAULT_PD_DELTA_FACTOR, certify_margin, make_controller,
                              omega0_limit_analytic, stability_limit)
from rtverify.controller import pd_controller
from rtverify.simulate import Scenario, SimulationOptions, simulate


def test_certify_margin_pd_default():
    m = certify_margin("pd", 400.0)
    assert m.certified and m.status == "certified" and m.delta_rad_s == DEFAULT_PD_DELTA_FACTOR * 400.0
    assert m.tau_max_s == pytest.approx(m.tau_max_closed_form_s, rel=1e-9)
    assert 6.5e-3 < m.tau_max_s < 6.8e-3
    assert m.tau_max_no_lagged_compensation_s < m.tau_max_s
    d = m.as_dict()
    assert d["certified"] is True and d["tau_max_best_s"] is None   # ∞ → None


def test_literal_delta_is_unstable_at_nominal_lag():
    m = certify_margin("pd", 400.0, 1e3)
    assert m.certified and m.tau_max_s < 1 / 400


def test_stability_limit_routes_are_ordered():
    r = stability_limit("pd", 1 / 400, math.inf, simulate=False)
    assert r.omega0_max_analytic_rad_s == pytest.approx(400 + math.sqrt(400**2 + 4.0e4), rel=1e-4)
    assert r.omega0_max_no_lagged_compensation_rad_s == pytest.approx(800.0)
    # certified (time-varying) ≤ frozen worst ≤ exact periodic-orbit limit
    assert r.omega0_max_lmi_rad_s <= r.omega0_max_analytic_rad_s
    assert r.omega0_max_lmi_rad_s > 0.95 * r.omega0_max_analytic_rad_s
    assert r.omega0_max_analytic_rad_s < r.omega0_max_floquet_rad_s
    # the periodic-orbit limit against a second algorithm: the nonlinear simulation is
    # stable 2 % below it and not 2 % above it
    w = r.omega0_max_floquet_rad_s
    res = simulate([Scenario(pd_controller(0.98 * w, math.inf), 1 / 400),
                    Scenario(pd_controller(1.02 * w, math.inf), 1 / 400)],
                   options=SimulationOptions(t_end_s=2.0))
    assert list(res.stable) == [True, False]


def test_bad_arguments():
    with pytest.raises(ValueError, match="kind"):
        make_controller("lqr", 400.0)
    with pytest.raises(ValueError, match="omega0_rad_s"):
        certify_margin("pd", -1.0)
    with pytest.raises(ValueError, match="delta_rad_s"):
        make_controller("hinf", 400.0, 1e6)
    with pytest.raises(TypeError):
        make_controller("pd", 400.0, foo=1)


def test_analytic_limit_monotone_in_tau():
    ws = [omega0_limit_analytic("pd", t, 1e6) for t in (1 / 800, 1 / 400, 1 / 200)]
    assert ws[0] > ws[1] > ws[2]


@pytest.mark.slow
def test_stability_limit_with_simulation():
    r = stability_limit("pd", 1 / 400, 1e6, simulate=True)
    assert abs(r.omega0_max_simulated_rad_s - r.omega0_max_floquet_rad_s) < 0.03 * r.omega0_max_floquet_rad_s


@pytest.mark.parametrize("kind", ["hinf", "h2"])
def test_rescaled_design_equals_fresh_design(kind):
    import numpy as np
    a = make_controller(kind, 640.0)
    b = make_controller(kind, 640.0, exact_design=True)
    w = np.logspace(0, 6, 60)
    assert np.max(np.abs(a.frequency_response(w) - b.frequency_response(w))
                  / np.abs(b.frequency_response(w))) < 1e-8


@pytest.mark.parametrize("kind", ["hinf", "h2"])
def test_margin_of_designed_controllers(kind):
    m = certify_margin(kind, 400.0)
    assert m.certified and 1e-3 < m.tau_max_s < 1e-2


@pytest.mark.parametrize("kind", ["pd", "hinf", "h2"])
def test_margin_decreases_with_omega0(kind):
    # the bisection of omega0_limit_analytic relies on τ_max(ω0) being decreasing
    import numpy as np
    taus = [certify_margin(kind, float(w), certify=False).tau_max_s
            for w in np.geomspace(150.0, 3000.0, 25)]
    assert all(a > b or (math.isinf(a) and a >= b) for a, b in zip(taus, taus[1:]))
