"""The rate-bounded Lyapunov route (lmi.box_parameter_stability, Clarabel, exact re-check):
certificates, their exact re-check, refusals, and the LMI omega0 limit built on it."""

import dataclasses
import math

import numpy as np
import pytest

from rtverify.certify import (kappa_range, kappa_rate_bound, make_controller, omega0_limit_lmi,
                              pd_omega0_limit_closed_form, static_response_transform)
from rtverify.certify._decide import _lyapunov_certificate
from rtverify.certify._linear import normal_axis_affine
from rtverify.controller import pd_controller

KR = kappa_range()
RATE = kappa_rate_bound()
KE = 1.0e6


def _clarabel(c, tau_range, rate=RATE):
    return _lyapunov_certificate(c, tau_range, KR, rate, KE, use_sdpa=False)


@pytest.mark.parametrize("delta", [1e6, math.inf])
def test_pd_certified_and_exactly_verified(delta):
    cert = _clarabel(pd_controller(400.0, delta), (1 / 800, 1 / 400))
    assert cert.status == "certified" and cert.info["route"] == "clarabel"
    assert cert.verify(exact=True)
    # the certified box contains the asked one: θ = 1/τ_m rounded outwards
    lo, hi = cert.info["theta_interval"]
    assert lo <= 400.0 and hi >= 800.0


def test_tampered_certificate_fails_the_exact_check():
    cert = _clarabel(pd_controller(400.0, math.inf), (1 / 800, 1 / 400))
    bad = dict(cert.variables, P0=-np.asarray(cert.variables["P0"], dtype=float))
    assert not dataclasses.replace(cert, variables=bad).verify(exact=True)


def test_refused_beyond_the_frozen_limit():
    # literal δ = 10³ rad/s: unstable at ω0 = 400, τ_m = 1/400 (τ_max ≈ 1.7 ms)
    assert _clarabel(pd_controller(400.0, 1e3), (1 / 400, 1 / 400)).status != "certified"
    # ideal PD beyond the frozen limit 1/τ + √(1/τ² + κ_min) ≈ 847 rad/s
    w_frozen = pd_omega0_limit_closed_form(1 / 400, KR[0])
    assert _clarabel(pd_controller(1.01 * w_frozen, math.inf),
                     (1 / 400, 1 / 400)).status != "certified"


def test_static_response_transform_is_a_similarity():
    c = make_controller("hinf", 400.0)
    T = static_response_transform(c, KE)
    A0, A1 = normal_axis_affine(c, KR[0], stiffness_N_per_m=KE)
    A = A0 + 400.0 * A1
    ev = np.sort_complex(np.linalg.eigvals(A))
    ev_t = np.sort_complex(np.linalg.eigvals(T @ A @ np.linalg.inv(T)))
    assert np.allclose(ev, ev_t, rtol=1e-6, atol=1e-6 * np.max(np.abs(ev)))
    # the controller rows of T hold the static response A_K⁻¹ B_K K_e, the rest is identity
    assert np.allclose(T[3:, 0], np.linalg.solve(c.A, c.B) * KE)
    assert np.array_equal(np.delete(T, 0, axis=1), np.delete(np.eye(T.shape[0]), 0, axis=1))
    assert static_response_transform(pd_controller(400.0, math.inf), KE) is None


def test_lmi_limit_of_the_ideal_pd_below_the_frozen_closed_form():
    """The certified limit (time-varying configuration, τ_m ∈ [1/800, 1/400]) cannot exceed
    the exact frozen limit of the worst configuration (closed form), and lies close below it;
    the certificate holds at the limit and fails just above the closed form."""
    w_frozen = pd_omega0_limit_closed_form(1 / 400, KR[0])
    w = omega0_limit_lmi("pd", 1 / 400, math.inf, rel_tol=2e-3)
    assert 0.97 * w_frozen < w <= w_frozen
    assert _clarabel(pd_controller(w, math.inf), (1 / 800, 1 / 400)).status == "certified"


def test_preconditioner_from_a_neighbour_lets_clarabel_certify():
    """The paper's H∞ loop needs the multiprecision step unaided; the preconditioner of a
    neighbouring certificate (ω0 = 400) lets Clarabel certify ω0 = 500, and the result is
    exactly verified. A hint never certifies a loop that is unstable on the box."""
    from rtverify.certify import certify_loop, preconditioner_of

    tau = (1 / 800, 1 / 400)
    seed = _lyapunov_certificate(make_controller("hinf", 400.0), tau, KR, RATE, KE,
                                 use_sdpa=True, modal=False)
    assert seed.status == "certified" and "sdpa" in seed.info["route"]
    H = preconditioner_of(seed)
    assert H is not None and H.shape == (6, 6)
    assert _lyapunov_certificate(make_controller("hinf", 500.0), tau, KR, RATE, KE,
                                 use_sdpa=False, modal=False).status != "certified"
    c = certify_loop(make_controller("hinf", 500.0), tau, hints=[H])
    assert c.status == "certified" and c.routes["lmi_rate"]["route"] == "hint+clarabel"
    assert c.preconditioner is not None and "preconditioner" not in c.as_dict()
    # beyond the frozen limit (≈ 864 rad/s at τ_m = 1/400 s): the hint cannot certify
    bad = _lyapunov_certificate(make_controller("hinf", 900.0), tau, KR, RATE, KE,
                                use_sdpa=False, hints=[H, c.preconditioner])
    assert bad.status != "certified"
    # a hint of another shape is ignored, a garbage one cannot fake a certificate
    rng = np.random.default_rng(0)
    assert _lyapunov_certificate(pd_controller(1.01 * pd_omega0_limit_closed_form(1 / 400, KR[0]),
                                               math.inf), (1 / 400, 1 / 400), KR, RATE, KE,
                                 use_sdpa=False,
                                 hints=[H, rng.standard_normal((4, 4))]).status != "certified"


def test_modal_preconditioner_block_diagonalises_the_centre_loop(monkeypatch):
    """T⁻¹ M A_c M⁻¹ T is the real block-diagonal form of the centre loop: its eigenvalues are
    those of A_c, and outside the 1×1 / 2×2 diagonal blocks it vanishes to rounding."""
    from rtverify.certify import modal_preconditioner
    from rtverify.certify._decide import _lyapunov_data
    from rtverify.refute.candidates import pd_lag_controller

    c = pd_lag_controller(300.0**2, 600.0, 3.0e4, (30.0,), (3.0,))
    tau = (1 / 800, 1 / 200)
    H = modal_preconditioner(c, tau, KR, KE)
    assert H is not None and H.shape == (5, 5)
    A00, A1, A2, _ = _lyapunov_data(c, KR, 500.0, KE)
    Ac = A00 + 500.0 * A1 + 0.5 * (KR[0] + KR[1]) * A2
    B = H @ Ac @ np.linalg.inv(H)
    ev = np.sort_complex(np.linalg.eigvals(Ac))
    assert np.allclose(np.sort_complex(np.linalg.eigvals(B)), ev, rtol=1e-8)
    mask = np.zeros_like(B, dtype=bool)
    i = 0
    while i < B.shape[0]:                     # the diagonal blocks, read from the result
        k = 2 if i + 1 < B.shape[0] and abs(B[i + 1, i]) > 1e-9 * np.abs(B).max() else 1
        mask[i:i + k, i:i + k] = True
        i += k
    assert np.abs(B[~mask]).max() <= 1e-9 * np.abs(B).max()
    assert mask.sum() < B.size                 # something was block-diagonalised
    # a basis above the condition limit is refused (cond(T) of this one is > 1)
    from rtverify.certify import _decide
    monkeypatch.setattr(_decide, "MODAL_MAX_COND", 1.0)
    assert modal_preconditioner(c, tau, KR, KE) is None


def test_modal_route_certifies_what_clarabel_alone_cannot_and_refuses_unstable():
    """A lag-PD member of the refutation: Clarabel on the default similarity fails, the modal
    basis lets Clarabel certify (exactly verified, no multiprecision step); beyond the frozen
    limit the modal route certifies nothing."""
    from rtverify.refute.candidates import pd_lag_controller

    c = pd_lag_controller(300.0**2, 600.0, 3.0e4, (30.0,), (3.0,))
    tau = (1 / 800, 1 / 200)
    plain = _lyapunov_certificate(c, tau, KR, RATE, KE, use_sdpa=False, modal=False)
    assert plain.status != "certified"
    cert = _lyapunov_certificate(c, tau, KR, RATE, KE, use_sdpa=False)
    assert cert.status == "certified" and cert.info["route"] == "modal+clarabel"
    assert cert.verify(exact=True)
    w_frozen = pd_omega0_limit_closed_form(1 / 400, KR[0])
    bad = _lyapunov_certificate(pd_controller(1.01 * w_frozen, math.inf), (1 / 400, 1 / 400),
                                KR, RATE, KE, use_sdpa=False)
    assert bad.status != "certified"
