"""Certificates: statuses, float and exact re-checks, tamper detection."""

from fractions import Fraction

import dataclasses
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from lmi.certificate import (Certificate, LmiConstraint, is_positive_definite_exact,
                             make_certificate)


def _pd_constraint():
    return (LmiConstraint("P", lambda d, v, xp: v["P"], "P > 0"),)


@settings(max_examples=30, deadline=None, derandomize=True)
@given(st.integers(1, 7), st.integers(0, 10_000))
def test_exact_pd_agrees_with_eigenvalues(n, seed):
    rng = np.random.default_rng(seed)
    M = rng.normal(size=(n, n))
    S = M @ M.T + rng.uniform(-1.0, 1.0) * np.eye(n)  # sometimes indefinite
    lam = np.linalg.eigvalsh(S)
    if abs(lam).min() < 1e-9:
        return
    F = np.array([[Fraction(float(x)) for x in row] for row in 0.5 * (S + S.T)], dtype=object)
    ok, _ = is_positive_definite_exact(F)
    assert ok == bool(lam[0] > 0)


def test_exact_pd_detects_tiny_negative_eigenvalue():
    # lambda_min = -2**-60: invisible to a loose float test, caught exactly
    F = np.array([[Fraction(1), Fraction(1)], [Fraction(1), Fraction(1) - Fraction(1, 2**60)]],
                 dtype=object)
    assert is_positive_definite_exact(F)[0] is False
    F[1, 1] = Fraction(1) + Fraction(1, 2**60)
    assert is_positive_definite_exact(F)[0] is True


def test_exact_pd_rejects_asymmetric():
    F = np.array([[Fraction(2), Fraction(1)], [Fraction(0), Fraction(2)]], dtype=object)
    with pytest.raises(ValueError, match="symmetric"):
        is_positive_definite_exact(F)


@pytest.mark.parametrize("status, expected", [
    ("optimal", "certified"),
    ("optimal_inaccurate", "not_certified"),
    ("infeasible", "infeasible"),
    ("infeasible_inaccurate", "infeasible"),
    ("solver_error: boom", "not_certified"),
])
def test_status_mapping(status, expected):
    cert = make_certificate(kind="t", solver_status=status, solver="x", data={},
                            variables={"P": np.eye(2)}, constraints=_pd_constraint(), value=1.0)
    assert cert.status == expected
    assert cert.certified == (expected == "certified")


def test_none_values_are_solver_failed():
    cert = make_certificate(kind="t", solver_status="optimal", solver="x", data={},
                            variables={"P": None}, constraints=_pd_constraint(), value=None)
    assert cert.status == "solver_failed"
    assert not cert.verify()


def test_failed_recheck_is_not_certified():
    cert = make_certificate(kind="t", solver_status="optimal", solver="x", data={},
                            variables={"P": np.diag([1.0, -1e-3])}, constraints=_pd_constraint(),
                            value=1.0)
    assert cert.status == "not_certified"
    assert "P" in cert.verification.failed


def test_margin_is_applied():
    cert = make_certificate(kind="t", solver_status="optimal", solver="x", data={},
                            variables={"P": np.diag([1.0, 1.0])}, constraints=_pd_constraint(),
                            value=1.0)
    assert cert.verify(margin=0.5)
    assert not cert.verify(margin=1.5)  # diag(D F D) = 1: lambda_min = 1 < 1.5
    assert not cert.verify(exact=True, margin=1.5)


def test_certificate_is_frozen_and_readonly():
    cert = make_certificate(kind="t", solver_status="optimal", solver="x", data={},
                            variables={"P": np.eye(2)}, constraints=_pd_constraint(), value=1.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        cert.status = "certified"  # type: ignore[misc]
    with pytest.raises(ValueError):
        cert.variables["P"][0, 0] = -1.0
    with pytest.raises(TypeError):
        cert.variables["P"] = np.eye(2)  # type: ignore[index]


def test_bad_status_rejected():
    with pytest.raises(ValueError, match="status"):
        Certificate("t", "maybe", None, 0.0, None, "x", {}, {}, ())
