"""The frozen linear loop against a finite-difference linearization of the nonlinear loop."""

import math

import numpy as np
import pytest
import scipy.linalg as sla

from rtverify.certify import (ControllerBatch, closed_loop_rhs, fd_jacobian, frozen_configuration,
                              frozen_loop_matrix, held_equilibrium, kappa_range,
                              normal_axis_matrix, task_coordinates_transform)
from rtverify.controller import pd_controller
from rtverify.model import StudyParams

PARAMS = StudyParams()
TAU = 1.0 / 400.0


def _compare(ctrl, psi, lag, *, drop_lagged_term=False):
    y, held = held_equilibrium(ctrl, psi, PARAMS, lag_on_force_compensation=lag)

    def f(Y):
        return closed_loop_rhs(0.0, Y, ControllerBatch.build([ctrl] * len(Y), TAU), held,
                               lag_on_force_compensation=lag)

    res = np.abs(f(y[None]))[0]
    zs = 1e3 * (1.0 + (np.abs(ctrl.A).max() if ctrl.order else 0.0))
    ref = np.r_[1.0, 1.0, 1.0, 1.0, (np.abs(y[4:6]) + 100.0) / TAU, np.full(ctrl.order, zs)]
    assert np.all(res <= 1e-7 * ref)                     # it is an equilibrium
    scales = np.r_[0.5, 1.0, 1.0, 1.0, np.abs(y[4:6]) + 1.0, np.ones(ctrl.order)]
    J = fd_jacobian(f, y, scales, 1e-7)
    cfg = frozen_configuration(psi, held)
    T = task_coordinates_transform(cfg, ctrl.order, held, lag_on_force_compensation=lag)
    A = frozen_loop_matrix(ctrl, TAU, cfg, held,
                           lag_on_force_compensation=lag and not drop_lagged_term)
    At = T @ J @ np.linalg.inv(T)
    _, (d, _) = sla.matrix_balance(A, permute=False, separate=True)
    rel = np.abs((At - A) / d[:, None] * d[None, :]).max() / np.abs(A / d[:, None] * d[None, :]).max()
    ev_fd = np.sort_complex(np.linalg.eigvals(J))
    ev = np.sort_complex(np.linalg.eigvals(A))
    return rel, np.max(np.abs(ev_fd - ev) / np.abs(ev)), ev


CTRLS = [pd_controller(400.0, 1e3), pd_controller(400.0, math.inf), pd_controller(700.0, 1e6)]


@pytest.mark.parametrize("ctrl", CTRLS, ids=["pd-1e3", "pd-ideal", "pd-1e6"])
@pytest.mark.parametrize("psi", [0.3, 2.0, 4.12])
@pytest.mark.parametrize("lag", [True, False])
def test_structured_model_equals_fd_linearization(ctrl, psi, lag):
    rel, ev_rel, _ = _compare(ctrl, psi, lag)
    assert rel < 1e-6
    assert ev_rel < 1e-6


def test_missing_lagged_compensation_is_detected():
    # the model without the (1 − L) Jᵀ F_e path does not describe the evaluation model
    rel, ev_rel, _ = _compare(pd_controller(400.0, math.inf), 4.12, True, drop_lagged_term=True)
    assert rel > 1e-3 and ev_rel > 1e-2


@pytest.mark.parametrize("psi", [0.26, 4.12])
def test_normal_axis_roots_are_full_model_eigenvalues(psi):
    ctrl = pd_controller(600.0, 1e6)
    cfg = frozen_configuration(psi, PARAMS)
    full = np.linalg.eigvals(frozen_loop_matrix(ctrl, TAU, cfg, PARAMS))
    normal = np.linalg.eigvals(normal_axis_matrix(ctrl, TAU, cfg.kappa_1_s2))
    for lam in normal:
        assert np.min(np.abs(full - lam)) <= 1e-3 * abs(lam)


def test_effective_mass_range():
    k0, k1 = kappa_range(PARAMS)
    Ke = PARAMS.environment.stiffness_N_per_m
    # m_n = K_e/κ' spans ≈ 6.2 … 25 kg; θ1 = 15 kg where the normal is along the prismatic axis
    assert 24.5 < Ke / k0 < 25.5 and 6.0 < Ke / k1 < 6.4
    cfg = frozen_configuration(math.pi / 2, PARAMS)        # top of the disk: normal ∥ r axis
    assert cfg.m_n_kg == pytest.approx(PARAMS.robot.theta1_kg, rel=1e-9)
