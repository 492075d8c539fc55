"""Lyapunov, polytopic and parameter-dependent stability certificates."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from lmi.stability import (lyapunov_stability, parameter_dependent_stability,
                           quadratic_stability)

from .lmi_helpers import random_stable, random_unstable

SEEDED = settings(max_examples=10, deadline=None, derandomize=True)


@SEEDED
@given(st.integers(1, 6), st.integers(0, 10**6), st.sampled_from(["lmi", "equation"]))
def test_stable_certified_unstable_never(n, seed, method):
    rng = np.random.default_rng(seed)
    A = np.array(random_stable(rng, n, 1, 1).A)
    c = lyapunov_stability(A, method=method)
    assert c.status == "certified", c.message
    assert c.verify(exact=True)
    Au = np.array(random_unstable(rng, n, 1, 1).A)
    cu = lyapunov_stability(Au, method=method)
    assert cu.status != "certified"
    assert not cu.verify()


@SEEDED
@given(st.integers(2, 5), st.integers(0, 10**6))
def test_perturbed_lyapunov_certificate_fails(n, seed):
    A = np.array(random_stable(np.random.default_rng(seed), n, 1, 1).A)
    c = lyapunov_stability(A)
    P = np.array(c.variables["P"])
    assert not c.replace_variables(P=-P).verify()
    lam, V = np.linalg.eigh(P)
    assert not c.replace_variables(P=P - 1.01 * lam[0] * np.outer(V[:, 0], V[:, 0])).verify()


def test_decay_rate():
    A = np.array([[0.0, 1.0], [-2.0, -0.3]])      # eigenvalues -0.15 ± 1.41j
    assert lyapunov_stability(A, decay_rate=0.1).certified
    assert lyapunov_stability(A, decay_rate=0.1, method="equation").certified
    assert not lyapunov_stability(A, decay_rate=0.2).certified
    assert not lyapunov_stability(A, decay_rate=0.2, method="equation").certified


def _lag_loop(kp=1.0, kd=1.4):
    """Double integrator with PD through a first-order lag, θ = 1/τ: A(θ) = A0 + θ A1."""
    A0 = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]])
    A1 = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [-kp, -kd, -1.0]])
    return A0, A1


def test_parameter_dependent_lag_interval():
    A0, A1 = _lag_loop()
    # Routh: s³ + θ s² + θ kd s + θ kp stable iff θ kd > kp, i.e. θ > 1/1.4
    for lo, hi, stable in [(1.0, 50.0, True), (0.75, 20.0, True), (0.5, 20.0, False)]:
        c = parameter_dependent_stability(A0, A1, (lo, hi))
        cb = parameter_dependent_stability(A0, A1, (lo, hi), method="bernstein")
        if stable:
            assert cb.certified, cb.message
            assert cb.verify(exact=True)
            if c.certified:
                assert c.verify(exact=True)
                assert c.info["multiconvexity_min_eig"] >= -1e-6
        else:
            assert not c.certified and not cb.certified


def test_quadratic_stability_vertices():
    A0, A1 = _lag_loop()
    verts = [A0 + 2.0 * A1, A0 + 5.0 * A1]
    c = quadratic_stability(verts)
    assert c.certified and c.verify(exact=True)
    unstable = [A0 + 2.0 * A1, A0 + 0.5 * A1]
    assert not quadratic_stability(unstable).certified


def test_certified_interval_has_no_unstable_point():
    A0, A1 = _lag_loop()
    c = parameter_dependent_stability(A0, A1, (0.8, 30.0), method="bernstein")
    assert c.certified
    for th in np.linspace(0.8, 30.0, 300):
        assert np.max(np.linalg.eigvals(A0 + th * A1).real) < 0


def test_bad_inputs():
    with pytest.raises(ValueError, match="square"):
        lyapunov_stability(np.ones((2, 3)))
    with pytest.raises(ValueError, match="decay_rate"):
        lyapunov_stability(-np.eye(2), decay_rate=-1.0)
    with pytest.raises(ValueError, match="interval"):
        parameter_dependent_stability(-np.eye(2), np.eye(2), (1.0, 0.0))
    with pytest.raises(ValueError, match="same shape"):
        parameter_dependent_stability(-np.eye(2), np.eye(3), (0.0, 1.0))
    with pytest.raises(ValueError, match="vertices"):
        quadratic_stability([])
    with pytest.raises(ValueError, match="method"):
        lyapunov_stability(-np.eye(2), method="magic")
