"""lmi.box_parameter_stability: two affine parameters, one rate-bounded; exact re-check."""

import numpy as np
import pytest

from lmi import box_parameter_stability


def _oscillator(k_lo, k_hi):
    # x'' + c x' + k x = 0: A = A0 + k A2, damping c = 1
    A0 = np.array([[0.0, 1.0], [0.0, -1.0]])
    A1 = np.zeros((2, 2))
    A2 = np.array([[0.0, 0.0], [-1.0, 0.0]])
    return A0, A1, A2


def test_frozen_box_certified_and_exactly_verified():
    A0, A1, A2 = _oscillator(1, 4)
    c = box_parameter_stability(A0, A1, A2, (0.0, 0.0), (1.0, 4.0), kappa_rate=None)
    assert c.status == "certified"
    assert c.verify(exact=True)


def test_tampered_certificate_fails_verify():
    A0, A1, A2 = _oscillator(1, 4)
    c = box_parameter_stability(A0, A1, A2, (0.0, 0.0), (1.0, 4.0), kappa_rate=0.1)
    assert c.status == "certified"
    import dataclasses
    bad = dict(c.variables)
    bad["P0"] = -np.asarray(bad["P0"])
    assert not dataclasses.replace(c, variables=bad).verify(exact=True)


def test_unstable_vertex_is_never_certified():
    # k < 0 at the lower end: an unstable (saddle) frozen system inside the box
    A0, A1, A2 = _oscillator(-1, 4)
    c = box_parameter_stability(A0, A1, A2, (0.0, 0.0), (-1.0, 4.0), kappa_rate=None)
    assert c.status != "certified"


def test_fast_variation_is_refused_where_slow_is_certified():
    # parametric resonance: x'' + 0.1 x' + k(t) x, k in [0.5, 1.5]; a huge rate breaks the
    # Lyapunov argument (and the system can be destabilised by fast switching)
    A0 = np.array([[0.0, 1.0], [0.0, -0.1]])
    A2 = np.array([[0.0, 0.0], [-1.0, 0.0]])
    slow = box_parameter_stability(A0, np.zeros((2, 2)), A2, (0, 0), (0.5, 1.5), kappa_rate=1e-3)
    fast = box_parameter_stability(A0, np.zeros((2, 2)), A2, (0, 0), (0.5, 1.5), kappa_rate=1e3)
    assert slow.status == "certified" and slow.verify(exact=True)
    assert fast.status != "certified"


def test_bad_input():
    A0, A1, A2 = _oscillator(1, 4)
    with pytest.raises(ValueError, match="kappa_interval"):
        box_parameter_stability(A0, A1, A2, (0, 1), (4.0, 1.0))
    with pytest.raises(ValueError, match="kappa_rate"):
        box_parameter_stability(A0, A1, A2, (0, 1), (1.0, 4.0), kappa_rate=-1.0)
    with pytest.raises(ValueError, match="A2"):
        box_parameter_stability(A0, A1, np.full((2, 2), np.nan), (0, 1), (1.0, 4.0))


def test_kappa_independent_certificate_covers_any_variation():
    """P2 = 0 (``kappa_dependent=False``): a common Lyapunov function of every κ, checked
    against the full set of LMIs; it certifies even a huge rate where one exists (well damped
    oscillator), and refuses the lightly damped one that fast switching destabilises."""
    _, A1, A2 = _oscillator(1, 4)
    A0 = np.array([[0.0, 1.0], [0.0, -2.0]])          # damping 2
    c = box_parameter_stability(A0, A1, A2, (0.0, 0.0), (1.0, 4.0), kappa_rate=1e3,
                                kappa_dependent=False)
    assert c.status == "certified" and c.verify(exact=True)
    assert not np.any(np.asarray(c.variables["P2"]))
    assert len(c.constraints) == 4 + 18            # the full set, not the 10 of the SDP
    A0 = np.array([[0.0, 1.0], [0.0, -0.1]])
    light = box_parameter_stability(A0, np.zeros((2, 2)), A2, (0, 0), (0.5, 1.5),
                                    kappa_rate=1e-3, kappa_dependent=False)
    assert light.status != "certified"
