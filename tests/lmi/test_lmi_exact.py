"""lmi.exact against independent computations (sympy's exact linear algebra, numpy roots)."""

from fractions import Fraction

import numpy as np
import pytest
import sympy as sp

from lmi.exact import (bareiss_determinant, bareiss_leading_minors, bareiss_solve,
                       count_real_roots, first_positive_root, fraction_array,
                       is_positive_definite_exact, rational_inverse, rational_matmul,
                       real_root_intervals, routh_unstable_count, to_fraction,
                       to_sympy_rational)


def _rand_rational(rng, n, m=None):
    m = n if m is None else m
    return [[Fraction(int(rng.integers(-9, 10)), int(rng.integers(1, 7))) for _ in range(m)]
            for _ in range(n)]


def _sympy(M):
    return sp.Matrix([[sp.Rational(x.numerator, x.denominator) for x in row] for row in M])


def test_conversion_is_exact():
    x = 0.1
    f = to_fraction(x)
    assert f == Fraction(3602879701896397, 36028797018963968)       # 0.1 as a binary64
    assert float(f) == x
    assert to_fraction(sp.Rational(2, 7)) == Fraction(2, 7)
    assert to_sympy_rational(0.25) == sp.Rational(1, 4)
    a = fraction_array(np.array([[0.5, -3.0]]))
    assert a.dtype == object and a[0, 0] == Fraction(1, 2) and a[0, 1] == -3
    with pytest.raises(ValueError, match="finite"):
        to_fraction(float("nan"))
    with pytest.raises(ValueError, match="non-finite"):
        fraction_array([1.0, np.inf])


@pytest.mark.parametrize("seed", range(6))
def test_determinant_solve_inverse_match_sympy(seed):
    rng = np.random.default_rng(seed)
    n = 1 + seed
    A = _rand_rational(rng, n)
    As = _sympy(A)
    assert bareiss_determinant(A) == to_fraction(As.det())
    if As.det() == 0:
        assert rational_inverse(A) is None and bareiss_solve(A, [1] * n) is None
        return
    b = [Fraction(int(rng.integers(-5, 6)), 3) for _ in range(n)]
    x = bareiss_solve(A, b)
    xs = As.LUsolve(sp.Matrix([sp.Rational(v.numerator, v.denominator) for v in b]))
    assert x == [to_fraction(v) for v in xs]
    inv = rational_inverse(A)
    assert inv == [[to_fraction(v) for v in row] for row in As.inv().tolist()]
    eye = rational_matmul(A, inv)
    assert eye == [[Fraction(int(i == j)) for j in range(n)] for i in range(n)]
    # matrix right-hand side: X = A⁻¹ B
    B = _rand_rational(rng, n, 2)
    assert bareiss_solve(A, B) == rational_matmul(inv, B)


def test_determinant_needs_row_swaps_and_singular():
    assert bareiss_determinant([[0, 1], [1, 0]]) == -1
    assert bareiss_determinant([[1, 2], [2, 4]]) == 0
    assert bareiss_determinant([[Fraction(1, 2), 0], [0, Fraction(1, 3)]]) == Fraction(1, 6)
    assert bareiss_determinant([]) == 1
    with pytest.raises(ValueError, match="square"):
        bareiss_determinant([[1, 2, 3], [4, 5, 6]])


def test_leading_minors_and_positive_definiteness():
    rng = np.random.default_rng(7)
    G = _rand_rational(rng, 4)
    S = rational_matmul(G, [list(r) for r in zip(*G)])        # G Gᵀ, positive semidefinite
    S = [[S[i][j] + (1 if i == j else 0) for j in range(4)] for i in range(4)]
    Ss = _sympy(S)
    den = 1
    for row in S:
        for v in row:
            den = np.lcm(den, v.denominator)
    minors = bareiss_leading_minors(S)
    assert minors == [int(den ** k * Ss[:k, :k].det()) for k in range(1, 5)]
    assert is_positive_definite_exact(np.array(S, dtype=object)) == (True, -1)
    T = [row[:] for row in S]
    T[2][2] = -T[2][2]
    expected_first_bad = next(k for k in range(4) if _sympy(T)[:k + 1, :k + 1].det() <= 0)
    assert is_positive_definite_exact(np.array(T, dtype=object)) == (False, expected_first_bad)
    with pytest.raises(ValueError, match="symmetric"):
        is_positive_definite_exact(np.array([[1, 2], [3, 1]], dtype=object))


def test_routh_count_matches_numpy_roots():
    decided = 0
    for seed in range(40):
        rng = np.random.default_rng(100 + seed)
        roots = []
        for _ in range(int(rng.integers(1, 4))):
            if rng.random() < 0.5:
                roots.append(complex(rng.choice([-1, 1]) * rng.integers(1, 6)))
            else:
                re, im = rng.choice([-1, 1]) * rng.integers(1, 6), rng.integers(1, 6)
                roots += [complex(re, im), complex(re, -im)]
        coeffs = np.real(np.poly(roots)).round().astype(int)    # integer coefficients, exact
        n_rhp = routh_unstable_count(coeffs.tolist())
        if n_rhp is None:                   # a zero in the first column: degenerate array
            continue
        decided += 1
        assert n_rhp == sum(1 for r in roots if r.real > 0), coeffs
    assert decided >= 30


def test_routh_degenerate_cases():
    assert routh_unstable_count([1, 0, 1]) is None           # ±j on the axis
    assert routh_unstable_count([0, 0]) is None
    assert routh_unstable_count([5]) == 0
    assert routh_unstable_count([0, 1, 2]) == 0              # leading zero dropped: s + 2


def test_real_roots_count_and_isolation():
    t = sp.Symbol("t")
    # roots 1/3, 1/2, 2, and a complex pair: independent truth known by construction
    p = sp.Poly((3 * t - 1) * (2 * t - 1) * (t - 2) * (t ** 2 + 1), t)
    assert count_real_roots(p) == 3
    assert count_real_roots(p, 0, Fraction(1, 2)) == 2                # closed interval
    assert count_real_roots(p, Fraction(1, 2) + Fraction(1, 10**9), 1) == 0
    ivs = real_root_intervals(p, eps=Fraction(1, 10**6))
    truth = [Fraction(1, 3), Fraction(1, 2), Fraction(2)]
    assert len(ivs) == 3 and all(a <= r <= b for (a, b), r in zip(ivs, truth))
    assert count_real_roots(sp.Poly(0, t)) is None


def test_first_positive_root_against_numpy():
    t = sp.Symbol("t")
    p = sp.Poly(t * (t ** 2 - 2) * (t + 5), t)               # roots 0, ±√2, −5
    r = first_positive_root(p, rel=1e-13)
    assert abs(r - np.sqrt(2.0)) <= 2e-13 * np.sqrt(2.0)
    assert first_positive_root(sp.Poly((t + 1) * (t ** 2 + 1), t)) == np.inf
    assert first_positive_root(sp.Poly(0, t)) is None
