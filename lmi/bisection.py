"""Bisection for the boundary of a monotone predicate: the one bisection of ``lmi`` and its users."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

__all__ = ["Bracket", "bisect_boundary"]


@dataclass(frozen=True)
class Bracket:
    """Final bracket of :func:`bisect_boundary`: ``pred(lo)`` holds, ``pred(hi)`` does not.

    Attributes
    ----------
    lo, hi : float
        Bracket ends (same unit as the searched variable).
    iterations : int
        Number of predicate evaluations made by the bisection.
    """

    lo: float
    hi: float
    iterations: int


def bisect_boundary(pred: Callable[[float], bool], lo: float, hi: float, *, rtol: float = 0.0,
                    max_iter: int | None = None, geometric: bool = False,
                    ratio_stop: bool = False) -> Bracket:
    """Bisection for the boundary of a monotone predicate, ``pred(lo)`` true and ``pred(hi)`` false.

    Each step evaluates ``pred`` at the midpoint (arithmetic ``(lo + hi)/2`` or, with
    ``geometric``, ``sqrt(lo hi)``) and keeps the half whose ends still disagree. The ends
    themselves are not evaluated (the caller knows them).

    Parameters
    ----------
    pred : callable
        ``pred(x) -> bool``, assumed true below and false above the boundary.
    lo, hi : float
        Initial bracket, ``lo <= hi`` (``lo > 0`` for ``geometric``).
    rtol : float
        Stop when ``hi - lo <= rtol * hi`` (or, with ``ratio_stop``, when
        ``hi / lo <= 1 + rtol``); 0 runs exactly ``max_iter`` steps.
    max_iter : int or None
        Largest number of steps (None: no limit, then ``rtol`` must be positive).
    geometric : bool
        Geometric midpoints (for variables spanning decades).
    ratio_stop : bool
        Use the ratio form of the stopping rule.

    Returns
    -------
    Bracket

    Raises
    ------
    ValueError
        If the bracket or the stopping rule is invalid.
    """
    if not (lo <= hi) or (geometric and not lo > 0):
        raise ValueError(f"need lo <= hi (and lo > 0 if geometric), got lo={lo!r}, hi={hi!r}")
    if max_iter is None and not rtol > 0:
        raise ValueError(f"`rtol` must be > 0 when `max_iter` is None, got {rtol!r}")
    it = 0
    while max_iter is None or it < max_iter:
        if rtol > 0 and ((hi / lo <= 1 + rtol) if ratio_stop else (hi - lo <= rtol * hi)):
            break
        mid = math.sqrt(lo * hi) if geometric else 0.5 * (lo + hi)
        if pred(mid):
            lo = mid
        else:
            hi = mid
        it += 1
    return Bracket(lo, hi, it)
