"""The paper's designs stored on disk, so a one-case command needs no synthesis.

Every weight of the paper's designs is a function of s/ω0, so the design at ω0 is the design
at ω0 = 1 rescaled, K(s) = ω0² K̃(s/ω0) (:func:`rtverify.design.scale_controller`; bitwise
equal to a fresh design, tested). :func:`design_summary` keeps the unit design of each kind
(default options) in a JSON file keyed by the source of the design code and the versions of
the numerical libraries, and rescales it; on a miss it runs the design once and stores it.
Loading needs numpy only, not python-control, slycot or the LMI solvers.

The store lives in ``$RTVERIFY_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/rtverify`` or
``~/.cache/rtverify`` (``designs/`` inside it). Deleting it is always safe.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
from importlib import metadata
from pathlib import Path

import numpy as np

from rtverify._io import atomic_write_text
from rtverify._validate import check_positive
from rtverify.controller import ForceController

__all__ = ["design_summary", "stored_force_controller", "cache_root"]

_ROOT = Path(__file__).resolve().parents[2]
#: Sources that can change a design (over-approximated: whole packages, no import parsing).
_SOURCES = ("rtverify/design", "rtverify/controller.py", "rtverify/_validate.py",
            "rtverify/model", "lmi")
_LIBS = ("numpy", "scipy", "slycot", "control", "cvxpy", "clarabel")
_KINDS = ("pd", "hinf", "h2")
_SCALAR = ("rho", "order", "dimension", "achieved_norm", "norm_kind", "stable", "verified",
           "method")


def cache_root() -> Path:
    """Directory of rtverify's per-user cache (see the module docstring)."""
    env = os.environ.get("RTVERIFY_CACHE_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "rtverify"


def _code_key() -> str:
    h = hashlib.sha256()
    for src in _SOURCES:
        p = _ROOT / src
        files = sorted(p.rglob("*.py")) if p.is_dir() else [p]
        for f in files:
            h.update(f.relative_to(_ROOT).as_posix().encode() + b"\0" + f.read_bytes() + b"\0")
    for lib in _LIBS:
        try:
            h.update(f"{lib}={metadata.version(lib)};".encode())
        except metadata.PackageNotFoundError:
            h.update(f"{lib}=none;".encode())
    return h.hexdigest()[:32]


def _unit(kind: str) -> tuple[dict, bool]:
    """The stored unit design of ``kind`` (computing and storing it on a miss)."""
    path = cache_root() / "designs" / f"{kind}-{_code_key()}.json"
    try:
        return json.loads(path.read_text()), True
    except (OSError, ValueError):
        pass
    from rtverify.design._design import design_controller     # python-control, slycot, ...

    d = design_controller(kind, 1.0)
    K = d.controller
    unit = {k: getattr(d, k) for k in _SCALAR}
    unit["rho"] = None if not math.isfinite(unit["rho"]) else unit["rho"]
    unit.update(bandwidth_rad_s=d.bandwidth_rad_s,
                closed_loop_max_real_rad_s=d.closed_loop_max_real_rad_s,
                wall_s=d.wall_s,
                **{m: np.asarray(getattr(K, m), float).tolist() for m in "ABCD"})
    try:
        atomic_write_text(path, json.dumps(unit))
    except OSError:                         # a read-only home: compute every time
        pass
    return unit, False


def design_summary(kind: str, omega0_rad_s: float) -> dict:
    """The default design of ``kind`` at ω0, as ``DesignResult.as_dict`` would give it.

    Parameters
    ----------
    kind : {"pd", "hinf", "h2"}
    omega0_rad_s : float
        Design frequency ω0 (rad/s), finite and > 0.

    Returns
    -------
    dict
        ``kind``, ``omega0_rad_s``, ``rho`` (None for the PD), ``order``, ``dimension``,
        ``achieved_norm``, ``norm_kind``, ``bandwidth_rad_s``, ``stable``, ``verified``,
        ``closed_loop_max_real_rad_s``, ``method``, ``A``, ``B``, ``C``, ``D`` (nested lists),
        ``design_wall_s`` (the unit design's own time), ``stored`` (True when it was loaded
        from the store) and ``wall_s`` (this call).
    """
    t0 = time.perf_counter()
    if kind not in _KINDS:
        raise ValueError(f"`kind` must be one of {list(_KINDS)}, got {kind!r}")
    w = check_positive("omega0_rad_s", omega0_rad_s)
    u, stored = _unit(kind)
    A, B, C, D = (np.asarray(u[m], float) for m in "ABCD")
    if A.size == 0:
        A, B, C = A.reshape(0, 0), B.reshape(0, 1), C.reshape(1, 0)
    out = {"kind": kind, "omega0_rad_s": w, **{k: u[k] for k in _SCALAR},
           "bandwidth_rad_s": u["bandwidth_rad_s"] * w,
           "closed_loop_max_real_rad_s": u["closed_loop_max_real_rad_s"] * w,
           # the operations of scale_controller, so the matrices are bitwise the design's
           "A": (w * A).tolist(), "B": (w**1.5 * B).tolist(), "C": (w**1.5 * C).tolist(),
           "D": (w * w * D).tolist(), "design_wall_s": u["wall_s"], "stored": stored}
    out["wall_s"] = time.perf_counter() - t0
    return out


def stored_force_controller(kind: str, omega0_rad_s: float) -> ForceController:
    """The default design of ``kind`` at ω0 as a :class:`ForceController` (from the store)."""
    d = design_summary(kind, omega0_rad_s)
    return ForceController(A=np.asarray(d["A"], float), B=np.asarray(d["B"], float),
                           C=np.asarray(d["C"], float), D=float(np.ravel(d["D"])[0]), name=kind)
