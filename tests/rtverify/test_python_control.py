"""python-control objects in and out: design returns a named StateSpace, and simulate, certify,
the candidate registry and the lag margin accept StateSpace / TransferFunction / (A, B, C, D)."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from rtverify.certify import certify_margin, kappa_range, lag_margin, margin_over_kappa
from rtverify.controller import ForceController, as_force_controller, pd_controller
from rtverify.design import design_controller
from rtverify.simulate import Scenario, SimulationOptions, simulate

PD = pd_controller(400.0, 4.0e5)


def test_design_returns_named_statespace():
    res = design_controller("pd", 400.0)
    K = res.controller
    assert isinstance(K, control.StateSpace)
    assert K.input_labels == ["e_F"] and K.output_labels == ["v"] and K.name == "pd"
    w = np.array([1.0, 300.0, 3e4])
    np.testing.assert_allclose(K(1j * w).ravel(), res.force_controller.frequency_response(w),
                               rtol=1e-12)


@pytest.mark.parametrize("form", ["ss", "tf", "abcd"])
def test_coercion_preserves_the_transfer_function(form):
    ss = PD.to_statespace()
    obj = {"ss": ss, "tf": control.ss2tf(ss), "abcd": (ss.A, ss.B, ss.C, ss.D)}[form]
    fc = as_force_controller(obj, name="k")
    w = np.logspace(-1, 6, 15)
    np.testing.assert_allclose(fc.frequency_response(w), PD.frequency_response(w), rtol=1e-9)
    assert fc.name == "k"


def test_clear_errors_for_mimo_improper_discrete():
    with pytest.raises(ValueError, match="SISO"):
        as_force_controller(control.ss(-np.eye(2), np.eye(2), np.eye(2), np.zeros((2, 2))))
    with pytest.raises(ValueError, match="proper"):
        as_force_controller(control.tf([1.0, 2.0, 0.0], [1.0, 1.0]))
    with pytest.raises(ValueError, match="continuous"):
        as_force_controller(control.ss(0.5, 1.0, 1.0, 0.0, dt=0.01))
    with pytest.raises(TypeError, match="ForceController"):
        as_force_controller("pd")
    with pytest.raises(ValueError, match="improper"):
        pd_controller(400.0, math.inf).to_statespace()


def test_simulate_accepts_statespace_and_gives_the_same_numbers():
    opt = SimulationOptions(t_end_s=0.3, t_metric_start_s=0.1)
    a = simulate([Scenario(PD, 1 / 400)], options=opt)
    b = simulate([Scenario(PD.to_statespace(), 1 / 400),
                  Scenario(control.ss2tf(PD.to_statespace()), 1 / 400)], options=opt)
    assert isinstance(Scenario(PD.to_statespace(), 1 / 400).controller, ForceController)
    for i in range(2):
        assert b.row(i)["rms_force_N"] == pytest.approx(a.row(0)["rms_force_N"], rel=1e-9)
    with pytest.raises(TypeError, match="controller"):
        Scenario(42, 1 / 400)


def test_certify_accepts_controller_objects():
    K = design_controller("pd", 400.0, delta_rad_s=4.0e5).controller
    by_kind = certify_margin("pd", 400.0, 4.0e5, certify=False)
    by_obj = certify_margin(K, certify=False)
    assert by_obj.tau_max_s == pytest.approx(by_kind.tau_max_s, rel=1e-9)
    assert math.isnan(by_obj.omega0_rad_s) and by_obj.as_dict()["omega0_rad_s"] is None
    worst, _, _ = margin_over_kappa(K, kappa_range(), certify=False)
    assert worst.tau_max_s == pytest.approx(by_kind.tau_max_s, rel=1e-9)
    kap = kappa_range()[0]
    assert lag_margin(control.ss2tf(K), kap, certify=False).tau_max_s == pytest.approx(
        lag_margin(PD, kap, certify=False).tau_max_s, rel=1e-9)
    with pytest.raises(TypeError, match="controller kind"):
        certify_margin(K, 400.0)
