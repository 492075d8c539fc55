"""``lmi`` norms at their edges: bad data, zero systems, unstable systems, numerical failures,
and the seeded audit family against rigorous (Arb ball arithmetic) ground truth."""

import control
import numpy as np
import pytest

import lmi.norms as norms
from lmi.norms import (brl_certificate, h2_certificate, h2_norm, hinf_norm,
                       hinf_norm_hamiltonian)

from . import lmi_audit as au
from .lmi_helpers import random_stable

pytest.importorskip("flint")  # python-flint (Arb) is in the test extra

RTOL = 1e-7


def _routines(sys):
    s0 = control.ss(sys.A, sys.B, sys.C, np.zeros(np.shape(sys.D)))
    return {
        "hinf_lmi": lambda: hinf_norm(sys),
        "hinf_hamiltonian": lambda: hinf_norm(sys, method="hamiltonian"),
        "hamiltonian": lambda: hinf_norm_hamiltonian(sys),
        "h2_gramian": lambda: h2_norm(s0),
        "h2_lmi": lambda: h2_norm(s0, method="lmi"),
        "brl_certificate": lambda: brl_certificate(sys, 10.0),
        "h2_certificate": lambda: h2_certificate(s0, 10.0),
    }


@pytest.mark.parametrize("which", ["A", "B", "C", "D"])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf, 1e300])
def test_non_finite_or_huge_entries_are_refused_naming_the_argument(which, bad):
    sys = random_stable(np.random.default_rng(3), 3, 2, 2)
    mats = {k: np.array(getattr(sys, k), dtype=float) for k in "ABCD"}
    mats[which][0, 0] = bad
    bad_sys = control.ss(mats["A"], mats["B"], mats["C"], mats["D"])
    for name, f in _routines(bad_sys).items():
        if which == "D" and name.startswith("h2"):
            continue  # the D = 0 copy has no bad entry
        msg = "non-finite" if not np.isfinite(bad) else "magnitude"
        with pytest.raises(ValueError, match=rf"`sys`.*{msg}.*{which}|`sys`.*{which}.*{msg}"):
            f()


def test_non_finite_transfer_function_is_refused():
    g = control.tf([1.0, np.nan], [1.0, 2.0, 1.0])
    for f in (lambda: hinf_norm(g), lambda: hinf_norm_hamiltonian(g), lambda: h2_norm(g)):
        with pytest.raises(ValueError, match="`sys` has a non-finite numerator"):
            f()


@pytest.mark.parametrize("sys", [
    control.ss([[-1.0]], [[0.0]], [[0.0]], [[0.0]]),                 # zero system, stable A
    control.ss(np.zeros((2, 2)), np.zeros((2, 1)), np.zeros((1, 2)), [[0.0]]),  # A = 0 too
    control.ss(-np.eye(3), np.ones((3, 2)), np.zeros((2, 3)), np.zeros((2, 2))),  # C = 0
    control.ss(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((2, 0)), np.zeros((2, 2))),
])
def test_zero_system_has_norm_zero(sys):
    for method in ("lmi", "hamiltonian"):
        r = hinf_norm(sys, method=method)
        assert r.value == 0.0 and r.status == "computed" and r.estimate == 0.0
    for method in ("gramian", "lmi"):
        r = h2_norm(sys, method=method)
        assert r.value == 0.0 and r.status == "computed"


def test_constant_transfer_function_has_norm_sigma_max_of_d():
    D = np.array([[3.0, 4.0], [0.0, 0.0]])                          # σ̄(D) = 5 exactly
    sys = control.ss(-np.eye(2), np.zeros((2, 2)), np.ones((2, 2)), D)
    assert hinf_norm(sys).value == 5.0 and hinf_norm_hamiltonian(sys).value == 5.0


def test_uncertified_result_has_no_value_but_an_estimate():
    sys = random_stable(np.random.default_rng(8), 4, 2, 2)
    # no P can pass a margin of 0.5 on the equilibrated BRL matrix (its diagonal is < 2 and
    # the matrix is singular at the norm): the result must not be certified
    r = hinf_norm(sys, margin=0.5)
    h = hinf_norm_hamiltonian(sys).value
    assert r.status != "certified"
    assert r.value is None and np.isnan(r.rel_gap) and r.info["reason"]
    assert r.estimate == pytest.approx(h, rel=1e-9)
    s0 = control.ss(sys.A, sys.B, sys.C, 0 * sys.D)
    r2 = h2_norm(s0, method="lmi", margin=0.5)
    assert r2.status != "certified" and r2.value is None and r2.info["reason"]
    assert r2.estimate == pytest.approx(h2_norm(s0).value, rel=1e-12)


def test_linalg_errors_become_a_status(monkeypatch):
    sys = random_stable(np.random.default_rng(9), 3, 1, 1)

    def boom(*args, **kwargs):
        raise np.linalg.LinAlgError("SVD did not converge")

    monkeypatch.setattr(norms, "_hinf_norm_lmi_attempt", boom)
    monkeypatch.setattr(norms, "brl_certificate", boom)
    r = hinf_norm(sys)
    assert r.status == "solver_failed" and r.value is None
    assert "LinAlgError" in r.info["reason"] and "SVD did not converge" in r.info["reason"]
    assert r.estimate == pytest.approx(hinf_norm_hamiltonian(sys).value)
    monkeypatch.setattr(norms, "_h2_sdp", boom)
    monkeypatch.setattr(norms, "_h2_lyapunov_bound", boom)
    r = h2_norm(control.ss(sys.A, sys.B, sys.C, 0 * sys.D), method="lmi")
    assert r.status == "solver_failed" and r.value is None and "LinAlgError" in r.info["reason"]


def test_unstable_systems_are_refused_by_every_routine():
    systems = au.unstable_family(5, 24)
    for s in systems:
        assert au.stability_truth(s.A) == "unstable"   # rigorous eigenvalue enclosures
        for name, f in _routines(s).items():
            with pytest.raises(ValueError, match="stable"):
                f()


def test_barely_unstable_non_normal_system_is_refused():
    # eigenvalues +1e-12 and -1 behind a similarity with condition number 1e8: float64
    # eigenvalues alone cannot decide the sign, the routine must not return a number
    T = np.array([[1.0, 1e4], [0.0, 1e-4]])
    A = T @ np.diag([1e-12, -1.0]) @ np.linalg.inv(T)
    sys = control.ss(A, [[1.0], [1.0]], [[1.0, 1.0]], [[0.0]])
    assert au.stability_truth(A) in ("unstable", "unknown")
    for f in (lambda: hinf_norm_hamiltonian(sys), lambda: hinf_norm(sys)):
        with pytest.raises(ValueError, match="stable"):
            f()


def test_exact_verify_accepts_a_certificate_at_the_float_margin_edge():
    # the certified t is bisected down to where the float check barely passes the margin;
    # the exact check proves the strict LMI there
    sys = random_stable(np.random.default_rng(21), 5, 2, 2)
    r = hinf_norm(sys)
    assert r.certified
    lam = min(r.certificate.verification.min_eigenvalues.values())
    assert lam < 1e3 * r.certificate.margin          # close to the edge
    assert r.certificate.verify(exact=True)


# --------------------------------------------------------------------------- the audit family
def _check(summary):
    for key in ("hinf", "h2"):
        s = summary[key]
        assert s["false_certificates"] == 0, s
        assert s["uncertified_with_value"] == 0, s
        assert s["exact_recheck_failed"] == 0, s
        assert s["rel_gap_understated"] == 0, s
    assert summary["ham"]["below_rigorous_lower_bound"] == 0, summary["ham"]


def test_audit_family_lmi_subset():
    """The seeded family, 8 systems of each of the 6 classes, through every routine."""
    records = [au.evaluate(cls, s, rtol=RTOL) for cls, _, s in au.family(2026, 8)]
    summary = au.summarize(records, rtol=RTOL)
    assert summary["truth_unknown"] == 0 and summary["hinf_bracket_missing"] == 0
    _check(summary)
    # tightness: most certified bounds are within 10 rtol of the truth, and every certified
    # bound's reported rel_gap is honest (checked in _check)
    for key in ("hinf", "h2"):
        s = summary[key]
        certified = s["status"].get("certified", 0)
        assert certified >= 0.75 * summary["systems"], s
        assert s["within_1e-3"] >= 0.8 * certified, s


def test_audit_family_hamiltonian():
    """The Hamiltonian norm on 40 systems of each class: never below the rigorous bound."""
    records = [au.evaluate(cls, s, lmi=False) for cls, _, s in au.family(7, 40)]
    summary = au.summarize(records)
    assert summary["truth_unknown"] == 0
    assert summary["ham"]["status"] == {"computed": len(records)}
    assert summary["ham"]["below_rigorous_lower_bound"] == 0, summary["ham"]
    # and within 1e-6 of the truth from above, too (a float evaluation at the peak)
    assert summary["ham"]["rel_error_quantiles"][1.0] < 1e-6, summary["ham"]


@pytest.mark.parametrize("A", [
    [[-1.0, 1e3], [0.0, -1.0]],                                  # defective, non-normal
    [[-1e-3, 1.0], [0.0, -1e-3]],
    [[-1.0, 1.0, 0.0], [0.0, -1.0, 1.0], [0.0, 0.0, -1.0]],      # Jordan block of order 3
])
def test_defective_stable_matrix_is_accepted_by_the_exact_routh_test(A):
    # a defective eigenvalue has an unbounded condition number, so the float64 eigenvalue
    # test cannot prove stability; the exact Routh test of the characteristic polynomial does
    A = np.array(A)
    assert norms._stability_margin(A)[1] >= 0 and norms._exact_hurwitz(A) is True
    n = A.shape[0]
    sys = control.ss(A, np.ones((n, 1)), np.ones((1, n)), [[0.0]])
    ref = control.norm(sys, "inf", tol=1e-12, method="slycot")
    assert hinf_norm_hamiltonian(sys).value == pytest.approx(ref, rel=1e-9)
    r = hinf_norm(sys)
    assert r.certified and ref <= r.value <= ref * (1 + 1e-5)


def test_exact_characteristic_polynomial_and_routh_test():
    rng = np.random.default_rng(4)
    for n in range(1, 8):
        M = rng.integers(-9, 10, size=(n, n))
        c = norms._charpoly_integer(M.tolist())
        assert np.allclose(c, np.poly(M), rtol=1e-9, atol=1e-6)      # numpy's float charpoly
        A = M - (np.max(np.linalg.eigvals(M).real) + 0.5) * np.eye(n)   # eigenvalues <= -0.5
        assert norms._exact_hurwitz(A) is True
        B = M - (np.max(np.linalg.eigvals(M).real) - 0.25) * np.eye(n)  # one at +0.25
        assert norms._exact_hurwitz(B) is False
    # an eigenvalue exactly on the axis is not Hurwitz
    assert norms._exact_hurwitz(np.array([[0.0, 1.0], [-1.0, 0.0]])) is False
    assert norms._exact_hurwitz(np.array([[-1.0, 0.0], [0.0, 0.0]])) is False
