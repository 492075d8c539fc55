"""Output helpers shared by every layer: atomic file writes and the one JSON encoding.

* :func:`atomic_write_bytes` / :func:`atomic_write_text` write to a temporary file in the
  target directory and move it into place with ``os.replace``, so a killed run leaves either
  the complete file or none.
* :func:`json_default` is the one ``default=`` hook for :func:`json.dumps` (numpy scalars and
  arrays, paths, enums); :func:`to_jsonable` converts a nested value to plain Python and can
  map non-finite floats to ``None`` (strict JSON); :func:`dumps` combines both.
"""

from __future__ import annotations

import enum
import json
import math
import os
import tempfile
from pathlib import Path, PurePath

import numpy as np

__all__ = ["atomic_write_bytes", "atomic_write_text", "json_default", "to_jsonable",
           "finite_or_none", "dumps", "shipped_dir"]


def shipped_dir(name: str) -> Path:
    """Directory of files shipped with rtverify: ``"configs"`` or ``"paper"``.

    From a source checkout (editable install or ``PYTHONPATH``) these are the repository's
    ``experiments/configs`` and ``paper``; a wheel installs copies as package data under
    ``rtverify/_shipped/`` (pyproject.toml), used when the repository is not there.
    """
    where = {"configs": ("experiments", "configs"), "paper": ("paper",)}
    if name not in where:
        raise ValueError(f"`name` must be one of {sorted(where)}, got {name!r}")
    here = Path(__file__).resolve().parent
    repo = here.parent.joinpath(*where[name])
    if repo.is_dir():
        return repo
    return here / "_shipped" / name


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temporary file in the same dir + os.replace).

    Parameters
    ----------
    path : path-like
        Target file; its directory is created if needed.
    data : bytes

    Returns
    -------
    Path
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return path


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """UTF-8 text version of :func:`atomic_write_bytes`."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def json_default(obj):
    """``default=`` hook of :func:`json.dumps`: numpy scalars/arrays, paths and enums.

    Raises
    ------
    TypeError
        For any other type (as :func:`json.dumps` itself would).
    """
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (np.floating, np.integer, np.bool_)):
        return obj.item()
    if isinstance(obj, enum.Enum):
        return obj.value
    if isinstance(obj, PurePath):
        return str(obj)
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def finite_or_none(x):
    """``float(x)``, or ``None`` for ``None`` and non-finite values (strict JSON has no inf/NaN)."""
    if x is None:
        return None
    v = float(x)
    return v if math.isfinite(v) else None


def to_jsonable(value, *, nonfinite_to_none: bool = False):
    """Nested value as plain Python (dict, list, str, int, float, bool, None).

    Parameters
    ----------
    value : object
        Dicts, sequences, numpy arrays and scalars, enums, paths and plain values.
    nonfinite_to_none : bool
        Map NaN and ±inf floats to ``None``.

    Returns
    -------
    object
    """
    if isinstance(value, dict):
        return {k: to_jsonable(v, nonfinite_to_none=nonfinite_to_none) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        seq = value.tolist() if isinstance(value, np.ndarray) else value
        return [to_jsonable(v, nonfinite_to_none=nonfinite_to_none) for v in seq]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return finite_or_none(value) if nonfinite_to_none else float(value)
    if value is None or isinstance(value, str):
        return value
    return json_default(value)


def dumps(obj, *, strict: bool = False, **kwargs) -> str:
    """:func:`json.dumps` with :func:`json_default`; ``strict`` maps inf/NaN to ``null`` first.

    Parameters
    ----------
    obj : object
    strict : bool
        Emit strict JSON (non-finite floats become ``null``, ``allow_nan=False``).
    **kwargs
        Passed to :func:`json.dumps` (``indent``, ``sort_keys``, ...).
    """
    if strict:
        obj = to_jsonable(obj, nonfinite_to_none=True)
        kwargs.setdefault("allow_nan", False)
    return json.dumps(obj, default=json_default, **kwargs)
