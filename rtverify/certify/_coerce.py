"""Bring your own controller: a SISO force controller from a JSON file (validated, one-line errors).

Python objects (python-control StateSpace/TransferFunction, (A, B, C, D)) are coerced by
:func:`rtverify.controller.as_force_controller`.
"""

from __future__ import annotations

import json
import math

import numpy as np

from rtverify.controller import ForceController

__all__ = ["load_controller_file"]


def _matrix(name, value, shape=None):
    try:
        M = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"`{name}` must be a numeric matrix") from None
    if M.ndim == 0:
        M = M.reshape(1, 1)
    if M.ndim == 1:
        M = M.reshape(1, -1) if name == "C" else M.reshape(-1, 1)
    if M.ndim != 2:
        raise ValueError(f"`{name}` must be 2-D, got {M.ndim} dimensions")
    if shape is not None and M.shape != shape:
        raise ValueError(f"`{name}` must have shape {shape}, got {M.shape}")
    if not np.all(np.isfinite(M)):
        raise ValueError(f"`{name}` must have finite entries")
    return M


def _from_abcd(A, B, C, D, name):
    A = np.zeros((0, 0)) if A is None or np.size(A) == 0 else _matrix("A", A)
    n = A.shape[0]
    if A.shape != (n, n):
        raise ValueError(f"`A` must be square, got shape {A.shape}")
    B = np.zeros((0, 1)) if n == 0 else _matrix("B", B)
    C = np.zeros((1, 0)) if n == 0 else _matrix("C", C)
    D = _matrix("D", D)
    if B.shape[1] != 1 or C.shape[0] != 1 or D.shape != (1, 1):
        raise ValueError("the force controller must be SISO (one input e_F in N, one output "
                         f"v): got B {B.shape}, C {C.shape}, D {D.shape}")
    if B.shape[0] != n or C.shape[1] != n:
        raise ValueError(f"`B` must be ({n}, 1) and `C` (1, {n}) for a {n}-state `A`, got "
                         f"{B.shape} and {C.shape}")
    return ForceController(A, B.ravel(), C.ravel(), float(D[0, 0]), 0.0, name)


def load_controller_file(path) -> ForceController:
    """Read a SISO force controller from JSON ``{"A": [[...]], "B": ..., "C": ..., "D": ...}``.

    SI units; input the normal force error e_F (N), output v (as ``simulate``). An empty
    ``A`` (``[]``) is a static gain D.

    Raises
    ------
    ValueError
        Unreadable file, invalid JSON, missing keys, wrong shapes, non-finite entries.
    """
    try:
        with open(path, encoding="utf-8") as fh:
            raw = json.load(fh)
    except OSError as exc:
        raise ValueError(f"cannot read controller file {str(path)!r}: {exc.strerror}") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"controller file {str(path)!r} is not valid JSON: {exc}") from None
    if not isinstance(raw, dict):
        raise ValueError(f"controller file {str(path)!r} must hold a JSON object with keys "
                         "A, B, C, D")
    missing = [k for k in ("A", "B", "C", "D") if k not in raw]
    if missing:
        raise ValueError(f"controller file {str(path)!r} lacks key(s) {', '.join(missing)} "
                         "(needs A, B, C, D)")
    for k in ("A", "B", "C", "D"):
        if _has_nonfinite(raw[k]):
            raise ValueError(f"controller file {str(path)!r}: `{k}` must have finite entries")
    try:
        return _from_abcd(raw["A"], raw["B"], raw["C"], raw["D"], str(raw.get("name", "file")))
    except ValueError as exc:
        raise ValueError(f"controller file {str(path)!r}: {exc}") from None


def _has_nonfinite(v) -> bool:
    if isinstance(v, (list, tuple)):
        return any(_has_nonfinite(x) for x in v)
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return not math.isfinite(v)
    return False
