"""lmi.bisection against closed-form boundaries."""

import math

import pytest

from lmi.bisection import bisect_boundary


def test_arithmetic_bisection_finds_sqrt2():
    br = bisect_boundary(lambda x: x * x < 2.0, 1.0, 2.0, rtol=1e-12)
    assert br.lo < math.sqrt(2.0) <= br.hi
    assert br.hi - br.lo <= 1e-12 * br.hi
    # each step halves the bracket: ceil(log2(1 / (rtol * hi))) steps, within one
    assert abs(br.iterations - math.log2(1.0 / (1e-12 * math.sqrt(2.0)))) <= 1.5


def test_geometric_ratio_stop_over_decades():
    boundary = 3.7e-5
    br = bisect_boundary(lambda x: x < boundary, 1e-9, 1e3, rtol=1e-8, geometric=True,
                         ratio_stop=True)
    assert br.lo < boundary <= br.hi and br.hi / br.lo <= 1 + 1e-8
    # the log-width halves per step
    assert br.iterations == math.ceil(math.log2(math.log(1e12) / math.log1p(1e-8)))


def test_fixed_iterations_and_predicate_calls():
    calls = []

    def pred(x):
        calls.append(x)
        return x < 0.3

    br = bisect_boundary(pred, 0.0, 1.0, max_iter=7)
    assert br.iterations == 7 and len(calls) == 7
    assert br.hi - br.lo == pytest.approx(2.0 ** -7) and br.lo < 0.3 <= br.hi


def test_bad_arguments():
    with pytest.raises(ValueError, match="lo <= hi"):
        bisect_boundary(lambda x: True, 2.0, 1.0, rtol=1e-3)
    with pytest.raises(ValueError, match="lo > 0"):
        bisect_boundary(lambda x: True, 0.0, 1.0, rtol=1e-3, geometric=True)
    with pytest.raises(ValueError, match="rtol"):
        bisect_boundary(lambda x: True, 0.0, 1.0)
