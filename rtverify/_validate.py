"""Input validation helpers: clear errors that name the parameter and the allowed range."""

from __future__ import annotations

import math
import numbers

import numpy as np

__all__ = ["check_finite", "check_positive", "check_array", "check_in_range"]


def _as_real(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (numbers.Real, np.floating, np.integer)):
        raise TypeError(f"`{name}` must be a real number, got {type(value).__name__}")
    return float(value)


def check_finite(name: str, value) -> float:
    """Return ``value`` as float; raise if it is not a finite real number."""
    v = _as_real(name, value)
    if not math.isfinite(v):
        raise ValueError(f"`{name}` must be finite, got {value!r}")
    return v


def check_positive(name: str, value, *, allow_inf: bool = False) -> float:
    """Return ``value`` as float; raise unless it is a real number in (0, inf)."""
    v = _as_real(name, value)
    if math.isnan(v) or (math.isinf(v) and not allow_inf):
        raise ValueError(f"`{name}` must be finite and > 0, got {value!r}")
    if v <= 0:
        rng = "(0, inf]" if allow_inf else "(0, inf)"
        raise ValueError(f"`{name}` must be in {rng}, got {value!r}")
    return v


def check_in_range(name: str, value, lo: float, hi: float) -> float:
    """Return ``value`` as float; raise unless lo <= value <= hi."""
    v = check_finite(name, value)
    if not lo <= v <= hi:
        raise ValueError(f"`{name}` must be in [{lo:g}, {hi:g}], got {value!r}")
    return v


def check_array(name: str, value, shape: tuple[int | None, ...]) -> np.ndarray:
    """Return ``value`` as a finite float64 array of the given shape (None = any length)."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"`{name}` must be a numeric array, got {type(value).__name__}") from exc
    if arr.ndim != len(shape) or any(s is not None and s != a for s, a in zip(shape, arr.shape)):
        want = "(" + ", ".join("n" if s is None else str(s) for s in shape) + ")"
        raise ValueError(f"`{name}` must have shape {want}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"`{name}` must contain only finite values")
    return arr
