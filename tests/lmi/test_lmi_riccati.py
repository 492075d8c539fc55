"""The Riccati existence test used as the independent reference."""

import control
import numpy as np
import pytest

from lmi.riccati import hinf_riccati_test, riccati_optimal_gamma
from lmi.norms import hinf_norm_hamiltonian
from lmi.plant import lft_lower

from .lmi_helpers import random_generalized_plant, textbook_plant


def test_monotone_in_gamma():
    gp = textbook_plant()
    g = riccati_optimal_gamma(gp, rtol=1e-8)
    grid = np.linspace(0.5 * g, 3 * g, 40)
    flags = [bool(hinf_riccati_test(gp, gamma=x)) for x in grid]
    assert flags == sorted(flags)       # False ... False True ... True
    assert hinf_riccati_test(gp, gamma=g * (1 + 1e-6))
    assert not hinf_riccati_test(gp, gamma=g * (1 - 1e-6))


def test_feasible_level_admits_a_controller():
    """Above the Riccati γ*, slycot's suboptimal controller at that γ achieves it."""
    import slycot
    P = random_generalized_plant(np.random.default_rng(1))
    g = riccati_optimal_gamma(P, 1, 1)
    gt = 1.05 * g
    n, m, p = P.nstates, P.ninputs, P.noutputs
    Ak, Bk, Ck, Dk, _ = slycot.sb10fd(n, m, p, 1, 1, gt, np.array(P.A), np.array(P.B),
                                      np.array(P.C), np.array(P.D))
    CL = lft_lower(P, control.ss(Ak, Bk, Ck, Dk), 1, 1)
    assert np.max(np.linalg.eigvals(CL.A).real) < 0
    assert hinf_norm_hamiltonian(CL).value < gt


def test_rank_assumptions():
    P = random_generalized_plant(np.random.default_rng(0))
    D = np.array(P.D)
    D[-1, :-1] = 0.0
    with pytest.raises(ValueError, match="D21"):
        hinf_riccati_test(control.ss(P.A, P.B, P.C, D), 1, 1, 10.0)
    with pytest.raises(ValueError, match="gamma"):
        hinf_riccati_test(P, 1, 1, -1.0)
