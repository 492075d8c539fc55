"""H∞ / H2 norms: LMI vs Hamiltonian vs slycot; certificates; errors."""

import control
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from lmi.norms import (brl_certificate, h2_certificate, h2_norm, hinf_norm,
                       hinf_norm_hamiltonian)

from .lmi_helpers import random_stable, random_unstable

SEEDED = settings(max_examples=8, deadline=None, derandomize=True)


@SEEDED
@given(st.integers(1, 6), st.integers(1, 3), st.integers(1, 3), st.integers(0, 10**6))
def test_hamiltonian_matches_slycot(n, m, p, seed):
    sys = random_stable(np.random.default_rng(seed), n, m, p)
    ref = control.norm(sys, "inf", tol=1e-12, method="slycot")
    r = hinf_norm_hamiltonian(sys)
    assert r.status == "computed" and r.method == "hamiltonian"
    assert r.value == pytest.approx(ref, rel=1e-8)
    assert r.bounds[0] <= r.value <= r.bounds[1]


@SEEDED
@given(st.integers(1, 6), st.integers(1, 3), st.integers(1, 3), st.integers(0, 10**6))
def test_hinf_lmi_within_1e6_of_hamiltonian_and_certified(n, m, p, seed):
    sys = random_stable(np.random.default_rng(seed), n, m, p)
    h = hinf_norm_hamiltonian(sys).value
    r = hinf_norm(sys)
    assert r.status == "certified", r.certificate.message
    assert r.value >= h * (1 - 1e-12)          # a certified upper bound
    assert r.value == pytest.approx(h, rel=1e-6)
    assert r.certificate.verify(exact=True)


@SEEDED
@given(st.integers(1, 6), st.integers(1, 3), st.integers(1, 3), st.integers(0, 10**6))
def test_h2_gramian_and_lmi(n, m, p, seed):
    sys = random_stable(np.random.default_rng(seed), n, m, p, d=False)
    ref = control.norm(sys, 2)
    g = h2_norm(sys)
    assert g.value == pytest.approx(ref, rel=1e-9)
    r = h2_norm(sys, method="lmi")
    assert r.status == "certified", r.certificate.message
    assert r.value >= g.value * (1 - 1e-12)
    assert r.value == pytest.approx(g.value, rel=1e-6)
    assert r.certificate.verify(exact=True)


@SEEDED
@given(st.integers(2, 5), st.integers(0, 10**6))
def test_unstable_raise(n, seed):
    sys = random_unstable(np.random.default_rng(seed), n, 1, 1)
    for f in (lambda: hinf_norm(sys), lambda: hinf_norm_hamiltonian(sys),
              lambda: h2_norm(control.ss(sys.A, sys.B, sys.C, 0 * sys.D)),
              lambda: brl_certificate(sys, 10.0)):
        with pytest.raises(ValueError, match="stable"):
            f()


def test_h2_rejects_feedthrough():
    with pytest.raises(ValueError, match="D = 0"):
        h2_norm(control.ss(-1.0, 1.0, 1.0, 0.5))
    with pytest.raises(ValueError, match="D = 0"):
        h2_norm(control.ss(-1.0, 1.0, 1.0, 0.5), method="lmi")


def test_bad_method_and_rtol():
    sys = control.ss(-1.0, 1.0, 1.0, 0.0)
    with pytest.raises(ValueError, match="method"):
        hinf_norm(sys, method="bisection")
    with pytest.raises(ValueError, match="rtol"):
        hinf_norm(sys, rtol=2.0)
    with pytest.raises(TypeError, match="sys"):
        hinf_norm("not a system")


def test_known_values():
    # 1/(s+1): ||.||inf = 1, ||.||2 = 1/sqrt(2);  lightly damped 2nd order: 1/(2 zeta sqrt(1-zeta^2))
    g = control.tf([1], [1, 1])
    assert hinf_norm(g).value == pytest.approx(1.0, rel=1e-6)
    assert h2_norm(g).value == pytest.approx(np.sqrt(0.5), rel=1e-12)
    z = 0.05
    g2 = control.tf([1], [1, 2 * z, 1])
    peak = 1 / (2 * z * np.sqrt(1 - z**2))
    assert hinf_norm_hamiltonian(g2).value == pytest.approx(peak, rel=1e-9)
    assert hinf_norm(g2).value == pytest.approx(peak, rel=1e-6)


def test_perturbed_certificate_fails():
    sys = random_stable(np.random.default_rng(7), 4, 2, 2)
    r = hinf_norm(sys)
    cert = r.certificate
    assert cert.verify() and cert.verify(exact=True)
    t_true = hinf_norm_hamiltonian(sys).value ** 2
    # below the true norm no P can pass: the theorem, checked by verify()
    assert not cert.replace_variables(t=0.999 * t_true).verify()
    assert not cert.replace_variables(t=0.999 * t_true).verify(exact=True)
    P = np.array(cert.variables["P"])
    lam, V = np.linalg.eigh(P)
    P_bad = P - (lam[0] * 1.001) * np.outer(V[:, 0], V[:, 0])   # no longer positive definite
    assert not cert.replace_variables(P=P_bad).verify()
    assert not cert.replace_variables(P=-P).verify()


def test_solver_free_certificates():
    sys = random_stable(np.random.default_rng(11), 5, 2, 2)
    g = hinf_norm_hamiltonian(sys).value
    c = brl_certificate(sys, 1.001 * g)
    assert c.certified and c.verify(exact=True)
    assert not brl_certificate(sys, 0.999 * g).certified
    s0 = control.ss(sys.A, sys.B, sys.C, 0 * sys.D)
    h = h2_norm(s0).value
    assert h2_certificate(s0, (1.001 * h) ** 2).certified
    assert not h2_certificate(s0, (0.999 * h) ** 2).certified


def test_solver_options_are_per_call():
    sys = random_stable(np.random.default_rng(5), 3, 1, 1)
    a = hinf_norm(sys, solver_options={"max_iter": 1})
    # one interior-point iteration gives no SDP certificate: the bound, if any, comes from
    # the solver-free Riccati-built P
    assert a.status != "certified" or a.info["P_source"] == "riccati"
    b = hinf_norm(sys)
    assert b.status == "certified" and "P_source" not in b.info  # the SDP itself certified
