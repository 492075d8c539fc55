"""The paper's problem: mixed-sensitivity H∞ on G = 1/s² with the paper's §4 weights."""

import math

import numpy as np
import pytest

from lmi.norms import hinf_norm_hamiltonian
from lmi.plant import lft_lower
from lmi.riccati import hinf_riccati_test, riccati_optimal_gamma
from lmi.synthesis import hinf_synthesis, maximize_parameter

from .lmi_paper_problem import bandwidth, plant

OMEGA0 = 400.0
# ε (RHP shift of the double pole, relative to ω0) and w2 (|W2| in the units where u is
# scaled by ω0²) at which the LMI route is as accurate as the Riccati route; see
# docs/lmi.md for what happens with smaller values.
EPS, W2 = 1e-2, 1e-2


def _riccati_rho(eps, w2, lo=0.05, hi=5.0, rtol=1e-5):
    assert hinf_riccati_test(plant(OMEGA0, lo, eps=eps, w2=w2), gamma=1.0)
    assert not hinf_riccati_test(plant(OMEGA0, hi, eps=eps, w2=w2), gamma=1.0)
    while hi / lo > 1 + rtol:
        mid = math.sqrt(lo * hi)
        if hinf_riccati_test(plant(OMEGA0, mid, eps=eps, w2=w2), gamma=1.0):
            lo = mid
        else:
            hi = mid
    return lo


def test_bandwidth_definition():
    wb, ab = bandwidth(OMEGA0)
    assert wb / OMEGA0 == pytest.approx(2.03, abs=0.01)
    assert ab == pytest.approx(math.sqrt(2 / 3), rel=1e-9)
    # closed form: u = (ω/ω0)² solves 2u² - 8u - 1 = 0
    assert (wb / OMEGA0) ** 2 == pytest.approx((8 + math.sqrt(72)) / 4, rel=1e-9)


def test_plant_structure():
    gp = plant(OMEGA0, 1.0, eps=EPS, w2=W2)
    assert gp.P.nstates == 4            # G (2) + W1 (2); W2 static, W3 polynomial: none
    assert gp.known_states == (2, 3)
    assert gp.omega == OMEGA0


def test_synthesis_solves_and_matches_riccati():
    gp = plant(OMEGA0, 0.6, eps=EPS, w2=W2)
    g_ric = riccati_optimal_gamma(gp, rtol=1e-7)
    res = hinf_synthesis(gp)
    assert res.gamma_opt == pytest.approx(g_ric, rel=1e-3)
    assert res.status == "certified", res.message
    CL = lft_lower(gp.P, res.controller, 1, 1)
    assert np.max(np.linalg.eigvals(CL.A).real) < 0
    assert hinf_norm_hamiltonian(CL).value <= res.gamma_lmi * (1 + 1e-6)


def test_maximal_rho_agrees_with_riccati_bisection():
    rho_ric = _riccati_rho(EPS, W2)
    res = maximize_parameter(lambda r: plant(OMEGA0, r, eps=EPS, w2=W2), 0.05, 5.0,
                             gamma=1.0, rtol=1e-4)
    assert res.value == pytest.approx(rho_ric, rel=5e-3)
    assert res.upper is not None and res.value < res.upper <= res.value * (1 + 2e-4)
    # the delivered controller: certified at γ = 1 for a ρ just below the maximum
    assert res.status == "certified", res.synthesis.message
    rho_f = [e for e in res.log if e.get("synthesis")][-1]["rho"]
    assert rho_f >= 0.95 * rho_ric
    gp = plant(OMEGA0, rho_f, eps=EPS, w2=W2)
    CL = lft_lower(gp.P, res.synthesis.controller, 1, 1)
    assert hinf_norm_hamiltonian(CL).value <= 1.0 + 1e-6


def test_smaller_eps_is_conservative_not_wrong():
    """With ε = 1e-3 the LMI bound is slightly conservative (never optimistic)."""
    gp = plant(OMEGA0, 0.7, eps=1e-3, w2=W2)
    g_ric = riccati_optimal_gamma(gp, rtol=1e-7)
    res = hinf_synthesis(gp)
    assert g_ric * (1 - 1e-4) <= res.gamma_opt <= g_ric * 1.01
    if res.controller is not None and res.closed_loop_stable:
        assert res.gamma_closed_loop >= g_ric * (1 - 1e-4)


# ---------------------------------------------------------------- the design defaults
_RHO_STAR = {}


def _rho_star(eps):
    if eps not in _RHO_STAR:
        _RHO_STAR[eps] = _riccati_rho(eps, eps, rtol=1e-7)
    return _RHO_STAR[eps]


@pytest.mark.parametrize("eps", [1e-4, 1e-3])
@pytest.mark.parametrize("frac", [0.9, 0.99])
def test_certified_controller_at_small_eps_and_w2(eps, frac):
    """ε = w2 = 1e-4 (the design defaults) and 1e-3, ρ = 0.9 ρ* and 0.99 ρ*: a certified
    controller whose closed-loop γ is within 0.1 % of the Riccati optimum."""
    gp = plant(OMEGA0, frac * _rho_star(eps), eps=eps, w2=eps)
    g_ric = riccati_optimal_gamma(gp, rtol=1e-8)
    res = hinf_synthesis(gp, backoff=5e-4)
    assert res.status == "certified", res.message
    # independent re-check on the original plant: eigenvalues and the Hamiltonian norm
    CL = lft_lower(gp.P, res.controller, 1, 1)
    assert np.max(np.linalg.eigvals(CL.A).real) < 0
    g_cl = hinf_norm_hamiltonian(CL).value
    assert g_cl == pytest.approx(res.gamma_closed_loop, rel=1e-6)
    assert g_ric * (1 - 1e-6) <= g_cl <= g_ric * (1 + 1e-3)     # nothing beats the optimum
    assert g_cl <= res.gamma_lmi
    # the certified level: within 0.15 % on this (companion-form W1) realisation; the design
    # plant of rtverify (cascaded W1 sections) gets within 0.1 % (tests/rtverify/design)
    assert res.gamma_lmi <= g_ric * (1 + 1.5e-3)
    # the certificate is a proof in exact arithmetic, and it is not vacuous: the same P
    # fails below the true norm
    cert = res.certificate
    assert cert.verify(exact=True, margin=0.0)
    assert not cert.replace_variables(t=(0.999 * g_cl) ** 2).verify(exact=True, margin=0.0)
    assert res.info["filter_certificate"].certified


def test_plain_reconstruction_fails_at_the_defaults():
    """Why the balanced coordinates are needed: the plain change-of-variables SDP (X, Y ⪯ 1e6 I)
    has no certified controller at the defaults."""
    gp = plant(OMEGA0, 0.9 * _rho_star(1e-4), eps=1e-4, w2=1e-4)
    res = hinf_synthesis(gp, backoff=5e-4, reconstruction="plain")
    assert res.status != "certified"
    bal = hinf_synthesis(gp, backoff=5e-4, reconstruction="balanced")
    assert bal.status == "certified", bal.message
    assert bal.info["route"] == "balanced"
