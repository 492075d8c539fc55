"""Exact rational arithmetic: conversion, Bareiss elimination, inverse, Routh count, real roots.

Every float is a dyadic rational, so converting floats to :class:`fractions.Fraction` is exact
and the computations below decide signs, ranks and root counts *without rounding*. The
routines are the generic exact tools the package's certificates (and the lag-margin
certificates built on top of it) rely on:

* :func:`to_fraction`, :func:`fraction_array`, :func:`to_sympy_rational` — exact conversion.
* :func:`bareiss_leading_minors`, :func:`is_positive_definite_exact`,
  :func:`bareiss_determinant`, :func:`bareiss_solve` — fraction-free Gaussian elimination
  (E. H. Bareiss, "Sylvester's identity and multistep integer-preserving Gaussian
  elimination", Math. Comp. 22 (1968) 565–578): every intermediate pivot is a minor of the
  integer matrix, so no intermediate grows beyond the Hadamard bound.
* :func:`rational_inverse`, :func:`rational_matmul` — Gauss–Jordan inverse and products in
  rationals.
* :func:`routh_unstable_count` — number of right-half-plane roots of a real polynomial by the
  Routh array (Routh–Hurwitz criterion) in exact arithmetic.
* :func:`count_real_roots`, :func:`real_root_intervals`, :func:`first_positive_root` — exact
  real-root counting and isolation of rational polynomials (sympy ``Poly.count_roots`` /
  ``Poly.intervals``, Sturm sequences and continued-fraction isolation).
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Sequence

import numpy as np

__all__ = [
    "to_fraction", "fraction_array", "to_sympy_rational",
    "bareiss_leading_minors", "is_positive_definite_exact", "bareiss_determinant",
    "bareiss_solve", "rational_inverse", "rational_matmul",
    "routh_unstable_count", "count_real_roots", "real_root_intervals", "first_positive_root",
]


# ------------------------------------------------------------------------------ conversion
def to_fraction(x) -> Fraction:
    """Exact rational value of a finite real number.

    Parameters
    ----------
    x : int, float, fractions.Fraction or sympy Rational
        A finite real number (a float is converted exactly, as the dyadic rational it is).

    Returns
    -------
    fractions.Fraction

    Raises
    ------
    ValueError
        If ``x`` is NaN or infinite.
    """
    if isinstance(x, Fraction):
        return x
    if isinstance(x, (int, np.integer)):
        return Fraction(int(x))
    p, q = getattr(x, "p", None), getattr(x, "q", None)      # sympy Rational / Integer
    if isinstance(p, int) and isinstance(q, int):
        return Fraction(p, q)
    v = float(x)
    if not math.isfinite(v):
        raise ValueError(f"`x` must be finite to convert it to an exact rational, got {v!r}")
    return Fraction(v)


def fraction_array(a) -> np.ndarray:
    """Elementwise exact conversion of a finite float array to an object array of Fractions.

    Parameters
    ----------
    a : array_like of float
        Finite entries.

    Returns
    -------
    numpy.ndarray of object
        Same shape, entries :class:`fractions.Fraction`.

    Raises
    ------
    ValueError
        If an entry is NaN or infinite.
    """
    a = np.asarray(a, dtype=float)
    if not np.all(np.isfinite(a)):
        raise ValueError("non-finite entries cannot be converted to exact rationals")
    out = np.empty(a.shape, dtype=object)
    for idx, v in np.ndenumerate(a):
        out[idx] = Fraction(float(v))
    return out


def to_sympy_rational(x):
    """Exact ``sympy.Rational`` of a finite real number (see :func:`to_fraction`)."""
    import sympy as sp

    f = to_fraction(x)
    return sp.Rational(f.numerator, f.denominator)


def _fraction_rows(M) -> list[list[Fraction]]:
    if isinstance(M, np.ndarray) and M.dtype != object:
        return fraction_array(M).tolist()
    rows = [[to_fraction(v) for v in row] for row in M]
    if rows and any(len(r) != len(rows[0]) for r in rows):
        raise ValueError("`M` must be a rectangular matrix")
    return rows


def _square_rows(M, name="M") -> list[list[Fraction]]:
    rows = _fraction_rows(M)
    n = len(rows)
    if any(len(r) != n for r in rows):
        raise ValueError(f"`{name}` must be square, got {n} rows of lengths "
                         f"{sorted({len(r) for r in rows})}")
    return rows


def _integer_rows(rows) -> list[list[int]]:
    """``L M`` with ``L`` the least common denominator of the entries (exact integers)."""
    den = 1
    for row in rows:
        for v in row:
            den = math.lcm(den, v.denominator)
    return [[int(v * den) for v in row] for row in rows]


# ----------------------------------------------------------------- fraction-free elimination
def bareiss_leading_minors(M) -> list[int]:
    """Leading principal minors of ``L M`` (``L`` the common denominator) by Bareiss elimination.

    No pivoting: the k-th pivot of the fraction-free elimination is the k-th leading
    principal minor. Elimination stops at the first zero minor (the later ones are then not
    defined by this recursion); the returned list ends with that zero.

    Parameters
    ----------
    M : array_like of numbers (exactly rational)
        Square matrix.

    Returns
    -------
    list of int
        ``det((L M)[:k, :k])`` for k = 1, 2, … up to n or up to the first zero.
    """
    A = _integer_rows(_square_rows(M))
    n = len(A)
    minors = []
    prev = 1
    for k in range(n):
        piv = A[k][k]
        minors.append(piv)
        if piv == 0:
            break
        for i in range(k + 1, n):
            Ai, Aik, Ak = A[i], A[i][k], A[k]
            for j in range(k + 1, n):
                Ai[j] = (Ai[j] * piv - Aik * Ak[j]) // prev
        prev = piv
    return minors


def is_positive_definite_exact(F) -> tuple[bool, int]:
    """Exact positive-definiteness test of a symmetric rational matrix.

    Fraction-free Gaussian elimination (Bareiss) on the integer matrix ``L F`` (``L`` the
    least common denominator): every pivot is a leading principal minor of ``L F``, and
    ``F`` is positive definite iff they are all positive (Sylvester's criterion).

    Parameters
    ----------
    F : array_like of fractions.Fraction or int
        Square, exactly symmetric matrix.

    Returns
    -------
    (bool, int)
        Whether ``F`` is positive definite, and the index of the first non-positive leading
        minor (``-1`` if none).

    Raises
    ------
    ValueError
        If ``F`` is not square or not exactly symmetric.
    """
    F = np.asarray(F, dtype=object)
    n = F.shape[0] if F.ndim else 0
    if F.shape != (n, n):
        raise ValueError(f"`F` must be square, got shape {F.shape}")
    fr = [[Fraction(F[i, j]) for j in range(n)] for i in range(n)]
    for i in range(n):
        for j in range(i + 1, n):
            if fr[i][j] != fr[j][i]:
                raise ValueError("`F` must be exactly symmetric")
    M = _integer_rows(fr)
    prev = 1
    for k in range(n):
        piv = M[k][k]
        if piv <= 0:
            return False, k
        for i in range(k + 1, n):
            Mi, Mik = M[i], M[i][k]
            Mk = M[k]
            for j in range(k + 1, n):
                Mi[j] = (Mi[j] * piv - Mik * Mk[j]) // prev
        prev = piv
    return True, -1


def _bareiss_forward(A: list[list[int]], ncols_pivot: int):
    """In-place Bareiss elimination with row swaps on the first ``ncols_pivot`` columns.

    Returns ``(sign, rank_deficient)``: the permutation sign and whether a pivot column had no
    non-zero entry. After the call ``A`` is upper triangular in those columns and
    ``A[n-1][n-1]`` equals ``sign * det`` of the leading square block.
    """
    n = len(A)
    sign = 1
    prev = 1
    for k in range(ncols_pivot):
        p = next((i for i in range(k, n) if A[i][k] != 0), None)
        if p is None:
            return sign, True
        if p != k:
            A[k], A[p] = A[p], A[k]
            sign = -sign
        piv = A[k][k]
        width = len(A[k])
        for i in range(k + 1, n):
            Ai, Aik, Ak = A[i], A[i][k], A[k]
            for j in range(k + 1, width):
                Ai[j] = (Ai[j] * piv - Aik * Ak[j]) // prev
            Ai[k] = 0
        prev = piv
    return sign, False


def bareiss_determinant(M) -> Fraction:
    """Exact determinant of a rational matrix by fraction-free elimination (with row swaps).

    Parameters
    ----------
    M : array_like of numbers (exactly rational)
        Square matrix (n ≥ 0; the empty matrix has determinant 1).

    Returns
    -------
    fractions.Fraction
    """
    rows = _square_rows(M)
    n = len(rows)
    if n == 0:
        return Fraction(1)
    den = 1
    for row in rows:
        for v in row:
            den = math.lcm(den, v.denominator)
    A = [[int(v * den) for v in row] for row in rows]
    sign, deficient = _bareiss_forward(A, n)
    if deficient:
        return Fraction(0)
    return Fraction(sign * A[n - 1][n - 1], den ** n)


def bareiss_solve(A, b):
    """Exact solution of ``A x = b`` (fraction-free forward elimination, rational back substitution).

    Parameters
    ----------
    A : array_like of numbers (exactly rational)
        Square, non-singular matrix (n × n).
    b : array_like of numbers
        Right-hand side, shape (n,) or (n, k).

    Returns
    -------
    list of Fraction (b 1-D) or list of lists of Fraction (b 2-D), or None if ``A`` is singular.
    """
    rows = _square_rows(A, "A")
    n = len(rows)
    vec = not (len(b) and isinstance(b[0], (list, tuple, np.ndarray)))
    brows = [[to_fraction(v)] for v in b] if vec else _fraction_rows(b)
    if len(brows) != n:
        raise ValueError(f"`b` must have {n} rows, got {len(brows)}")
    aug = [ra + rb for ra, rb in zip(rows, brows)]
    M = _integer_rows(aug)          # scaling rows of [A b] by one constant leaves x unchanged
    _, deficient = _bareiss_forward(M, n)
    if deficient or (n and M[n - 1][n - 1] == 0):
        return None
    k = len(brows[0]) if brows else 0
    x = [[Fraction(0)] * k for _ in range(n)]
    for i in range(n - 1, -1, -1):
        for c in range(k):
            s = Fraction(M[i][n + c]) - sum(M[i][j] * x[j][c] for j in range(i + 1, n))
            x[i][c] = s / M[i][i]
    return [r[0] for r in x] if vec else x


# ---------------------------------------------------------------------------- Gauss–Jordan
def rational_inverse(M):
    """Exact inverse of a rational (or float) matrix by Gauss–Jordan elimination in rationals.

    Parameters
    ----------
    M : array_like of numbers (exactly rational)
        Square matrix.

    Returns
    -------
    list of lists of Fraction, or None if ``M`` is singular.
    """
    rows = _square_rows(M)
    n = len(rows)
    a = [row[:] + [Fraction(int(i == j)) for j in range(n)] for i, row in enumerate(rows)]
    for k in range(n):
        piv = max(range(k, n), key=lambda i: abs(a[i][k]))
        if a[piv][k] == 0:
            return None
        a[k], a[piv] = a[piv], a[k]
        pk = a[k][k]
        a[k] = [x / pk for x in a[k]]
        for i in range(n):
            if i != k and a[i][k] != 0:
                f = a[i][k]
                a[i] = [x - f * y for x, y in zip(a[i], a[k])]
    return [row[n:] for row in a]


def rational_matmul(X, Y):
    """Exact product of two rational matrices given as nested sequences (lists of lists)."""
    X = _fraction_rows(X)
    Y = _fraction_rows(Y)
    n, m = len(X), len(Y)
    p = len(Y[0]) if Y else 0
    if X and len(X[0]) != m:
        raise ValueError(f"inner dimensions differ: {len(X[0])} and {m}")
    return [[sum((X[i][k] * Y[k][j] for k in range(m) if X[i][k] and Y[k][j]), Fraction(0))
             for j in range(p)] for i in range(n)]


# -------------------------------------------------------------------------------- Routh
def routh_unstable_count(coeffs_desc: Sequence) -> int | None:
    """Number of right-half-plane roots by the Routh array in exact arithmetic.

    Parameters
    ----------
    coeffs_desc : sequence of numbers (converted to Fraction exactly)
        Polynomial coefficients, highest power first; leading zeros are dropped.

    Returns
    -------
    int or None
        Sign changes of the first column of the Routh array; None when a zero appears in
        the first column (degenerate case: roots on or symmetric about the imaginary axis)
        or when all coefficients are zero.
    """
    c = [Fraction(x) for x in coeffs_desc]
    while c and c[0] == 0:
        c.pop(0)
    if not c:
        return None
    n = len(c) - 1
    if n == 0:
        return 0
    r0 = c[0::2]
    r1 = c[1::2]
    width = len(r0)
    r1 = r1 + [Fraction(0)] * (width - len(r1))
    first = [r0[0], r1[0]]
    rows = [r0, r1]
    for _ in range(n - 1):
        a, b = rows[-2], rows[-1]
        if b[0] == 0:
            return None
        new = [(b[0] * a[j + 1] - a[0] * b[j + 1]) / b[0] for j in range(width - 1)] + [Fraction(0)]
        rows.append(new)
        first.append(new[0])
    if any(x == 0 for x in first):
        return None
    return sum(1 for x, y in zip(first, first[1:]) if (x > 0) != (y > 0))


# ----------------------------------------------------------------------------- real roots
def count_real_roots(poly, lo=None, hi=None) -> int | None:
    """Exact number of distinct real roots of a rational polynomial in the closed interval [lo, hi].

    Parameters
    ----------
    poly : sympy.Poly
        Univariate polynomial with rational coefficients.
    lo, hi : number or None
        Interval ends (exact rationals of the given numbers); None means unbounded.

    Returns
    -------
    int or None
        The count (sympy's Sturm-sequence ``count_roots``), None for the zero polynomial.
    """
    if poly.is_zero:
        return None
    a = None if lo is None else to_sympy_rational(lo)
    b = None if hi is None else to_sympy_rational(hi)
    return int(poly.count_roots(a, b))


def real_root_intervals(poly, inf=None, sup=None, eps=None) -> list[tuple[Fraction, Fraction]]:
    """Disjoint isolating intervals of the real roots of a rational polynomial, sorted.

    Parameters
    ----------
    poly : sympy.Poly
        Univariate, rational coefficients, not the zero polynomial.
    inf, sup : number or None
        Only roots in [inf, sup] are isolated (None: unbounded).
    eps : number or None
        Refine every interval to width at most ``eps`` (sympy ``Poly.intervals``).

    Returns
    -------
    list of (Fraction, Fraction)
        ``(a, b)`` with exactly one root in each (a = b for a rational root found exactly).
    """
    if poly.is_zero:
        raise ValueError("`poly` must not be the zero polynomial")
    kw = {}
    if inf is not None:
        kw["inf"] = to_sympy_rational(inf)
    if sup is not None:
        kw["sup"] = to_sympy_rational(sup)
    if eps is not None:
        kw["eps"] = to_sympy_rational(eps)
    ivs = poly.intervals(**kw)
    return sorted((to_fraction(a), to_fraction(b)) for (a, b), _ in ivs)


def first_positive_root(poly, rel: float = 1e-12) -> float | None:
    """Smallest positive real root of a rational polynomial, isolated exactly.

    The roots are isolated with sympy ``Poly.intervals`` on [0, ∞) (after dividing out a root
    at 0), then the first isolating interval is bisected with exact sign evaluation until its
    relative width is at most ``rel``.

    Parameters
    ----------
    poly : sympy.Poly
        Univariate polynomial with rational coefficients.
    rel : float
        Relative width of the final interval.

    Returns
    -------
    float or None
        Midpoint of the final interval; ``inf`` if there is no positive real root; None for the
        zero polynomial.
    """
    import sympy as sp

    if poly.is_zero:
        return None
    r = poly
    if r.eval(0) == 0:                       # divide out the root at 0
        t = r.gen
        while r.eval(0) == 0:
            r = sp.Poly(sp.quo(r.as_expr(), t), t)
    ivs = r.intervals(inf=0)
    pos = sorted((Fraction(int(sp.Rational(a).p), int(sp.Rational(a).q)),
                  Fraction(int(sp.Rational(b).p), int(sp.Rational(b).q))) for (a, b), _ in ivs
                 if sp.Rational(b) > 0)
    if not pos:
        return math.inf
    a, b = pos[0]
    a = max(a, Fraction(0))
    for _ in range(200):                    # bisection with exact sign evaluation
        if b - a <= Fraction(rel) * b:
            break
        m = (a + b) / 2
        va = r.eval(to_sympy_rational(a)) if a > 0 else r.eval(0)
        vm = r.eval(sp.Rational(m.numerator, m.denominator))
        if vm == 0:
            a = b = m
            break
        if (va > 0) == (vm > 0):
            a = m
        else:
            b = m
    return float((a + b) / 2)
