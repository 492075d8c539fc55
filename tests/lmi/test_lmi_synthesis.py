"""H∞ / H2 synthesis against independent Riccati and slycot computations."""

import control
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from lmi.norms import h2_norm, hinf_norm_hamiltonian
from lmi.plant import lft_lower
from lmi.riccati import hinf_riccati_test, riccati_optimal_gamma
from lmi.synthesis import (HinfWorkspace, h2_synthesis, hinf_feasible, hinf_synthesis)

from .lmi_helpers import random_generalized_plant, textbook_plant, textbook_plant_h2


def _check_controller(res, P, nmeas=1, ncon=1):
    """Independent re-check of what the result claims."""
    CL = lft_lower(P, res.controller, nmeas, ncon)
    assert np.max(np.linalg.eigvals(CL.A).real) < 0
    g = hinf_norm_hamiltonian(CL).value
    assert g == pytest.approx(res.gamma_closed_loop, rel=1e-6)
    assert g <= res.gamma_lmi * (1 + 1e-6)
    return g


def test_textbook_hinf_matches_riccati_and_slycot():
    gp = textbook_plant()
    g_ric = riccati_optimal_gamma(gp, rtol=1e-7)
    K, CL, g_sly, _ = control.hinfsyn(gp.P, 1, 1)
    assert g_sly == pytest.approx(g_ric, rel=1e-4)      # slycot agrees here
    res = hinf_synthesis(gp)
    assert res.status == "certified", res.message
    assert res.gamma_opt == pytest.approx(g_ric, rel=5e-3)
    # certified at γ* (1 + backoff·2^k), k the number of back-off doublings needed
    assert any(res.gamma_lmi == pytest.approx((1 + 0.01 * 2**k) * res.gamma_opt, rel=1e-12)
               for k in range(4))
    _check_controller(res, gp.P)
    assert res.certificate.verify(exact=True)
    assert res.info["filter_certificate"].certified


@settings(max_examples=6, deadline=None, derandomize=True)
@given(st.integers(0, 10**6), st.booleans())
def test_random_plants_gamma_opt_within_half_percent_of_riccati(seed, d11):
    P = random_generalized_plant(np.random.default_rng(seed), d11=d11)
    g_ric = riccati_optimal_gamma(P, 1, 1, rtol=1e-7)
    res = hinf_synthesis(P, 1, 1)
    assert res.gamma_opt == pytest.approx(g_ric, rel=5e-3)
    assert res.status == "certified", res.message
    g = _check_controller(res, P)
    assert g >= g_ric * (1 - 1e-4)   # nothing beats the optimum
    # the Riccati test agrees with the certified level and rejects clearly infeasible ones
    assert hinf_riccati_test(P, 1, 1, res.gamma_lmi)
    assert not hinf_riccati_test(P, 1, 1, 0.99 * g_ric)


def test_slycot_is_not_a_feasibility_oracle():
    """sb10ad can report a γ below the optimum; the Riccati test and
    the LMI do not."""
    found = False
    for seed in range(12):
        P = random_generalized_plant(np.random.default_rng(seed))
        try:
            _, CL, g_sly, _ = control.hinfsyn(P, 1, 1)
        except Exception:
            continue
        g_ric = riccati_optimal_gamma(P, 1, 1)
        if g_sly < 0.9 * g_ric:
            found = True
            stable = np.max(np.linalg.eigvals(CL.A).real) < 0
            if stable:  # then its closed-loop norm must exceed the claim
                assert hinf_norm_hamiltonian(CL).value > g_sly
            res = hinf_synthesis(P, 1, 1)
            assert res.gamma_opt == pytest.approx(g_ric, rel=5e-3)
            break
    assert found, "expected at least one seed where slycot under-reports γ"


def test_fixed_gamma_and_feasibility():
    gp = textbook_plant()
    g_ric = riccati_optimal_gamma(gp)
    ws = HinfWorkspace()
    assert hinf_feasible(gp, gamma=1.02 * g_ric, workspace=ws)
    assert not hinf_feasible(gp, gamma=0.98 * g_ric, workspace=ws)
    f = hinf_feasible(gp, gamma=1.5 * g_ric, method="change_of_variables", workspace=ws)
    assert f and f.certificate.certified
    f = hinf_feasible(gp, gamma=0.9 * g_ric, method="change_of_variables", workspace=ws)
    assert not f and f.status in ("infeasible", "not_certified", "solver_failed")
    res = hinf_synthesis(gp, gamma=1.05 * g_ric, workspace=ws)
    assert res.status == "certified" and res.gamma_opt is None
    _check_controller(res, gp.P)
    bad = hinf_synthesis(gp, gamma=0.9 * g_ric, workspace=ws)
    assert bad.status != "certified"


def test_d22_nonzero():
    P = random_generalized_plant(np.random.default_rng(4))
    D = np.array(P.D)
    D[-1, -1] = 0.7
    P = control.ss(P.A, P.B, P.C, D)
    res = hinf_synthesis(P, 1, 1)
    assert res.status == "certified", res.message
    _check_controller(res, P)
    assert res.gamma_opt == pytest.approx(riccati_optimal_gamma(P, 1, 1), rel=5e-3)


def test_known_states_must_be_reconstructible():
    P = random_generalized_plant(np.random.default_rng(2))
    with pytest.raises(ValueError, match="known_states"):
        hinf_synthesis(P, 1, 1, known_states=(0,))


def test_bad_arguments():
    gp = textbook_plant()
    with pytest.raises(ValueError, match="gamma"):
        hinf_synthesis(gp, gamma=-1.0)
    with pytest.raises(ValueError, match="backoff"):
        hinf_synthesis(gp, backoff=2.0)
    with pytest.raises(TypeError, match="solver_options"):
        hinf_synthesis(gp, solver_options=[("max_iter", 3)])
    with pytest.raises(TypeError, match="nmeas"):
        hinf_synthesis(gp.P)
    with pytest.raises(TypeError, match="P"):
        hinf_synthesis("plant", 1, 1)


# ---------------------------------------------------------------------------- H2


def _h2_reference(P):
    K = control.h2syn(P, 1, 1)
    return h2_norm(lft_lower(P, K, 1, 1)).value


def test_textbook_h2_matches_slycot():
    gp = textbook_plant_h2()
    ref = _h2_reference(gp.P)
    res = h2_synthesis(gp)
    assert res.h2_opt == pytest.approx(ref, rel=5e-3)
    assert res.status == "certified", res.message
    assert res.h2_closed_loop <= res.h2_lmi * (1 + 1e-6)
    assert res.h2_closed_loop >= ref * (1 - 1e-6)
    assert res.certificate.verify(exact=True)


@settings(max_examples=5, deadline=None, derandomize=True)
@given(st.integers(0, 10**6))
def test_random_h2_within_half_percent_of_slycot(seed):
    P = random_generalized_plant(np.random.default_rng(seed), d11=False)
    ref = _h2_reference(P)
    res = h2_synthesis(P, 1, 1)
    assert res.h2_opt == pytest.approx(ref, rel=5e-3)
    assert res.status == "certified", res.message
    CL = lft_lower(P, res.controller, 1, 1)
    assert h2_norm(control.ss(CL.A, CL.B, CL.C, 0 * CL.D)).value == \
        pytest.approx(res.h2_closed_loop, rel=1e-6)


def test_h2_rejects_d11_and_drop_option():
    gp = textbook_plant()                    # biproper W1: D11 != 0
    with pytest.raises(ValueError, match="D11"):
        h2_synthesis(gp)
    res = h2_synthesis(gp, drop_d11=True)
    assert res.status == "certified", res.message
    assert res.info["drop_d11"] is True


def test_hinf_and_h2_results_share_one_base_and_status_vocabulary():
    from lmi.certificate import STATUSES
    from lmi.synthesis import H2SynthesisResult, SynthesisResult, SynthesisResultBase

    gp = textbook_plant()
    r_inf = hinf_synthesis(gp)
    r_2 = h2_synthesis(textbook_plant_h2())
    for r, kind in ((r_inf, "hinf"), (r_2, "h2")):
        assert isinstance(r, SynthesisResultBase)
        assert r.status in STATUSES and r.norm_kind == kind
        assert r.certified == (r.status == "certified")
    assert (r_inf.bound, r_inf.optimum, r_inf.closed_loop_norm) == (
        r_inf.gamma_lmi, r_inf.gamma_opt, r_inf.gamma_closed_loop)
    assert (r_2.bound, r_2.optimum, r_2.closed_loop_norm) == (
        r_2.h2_lmi, r_2.h2_opt, r_2.h2_closed_loop)
    for cls in (SynthesisResult, H2SynthesisResult):
        with pytest.raises(ValueError, match="status"):
            cls(controller=None, status="ok")
