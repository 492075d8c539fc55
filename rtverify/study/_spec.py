"""Scenario specifications and their content addresses (cache keys).

A :class:`ScenarioSpec` is everything that determines one closed-loop run: the controller
(kind, design frequency, design options), the drive lag, the robot parameter θ2 and the
simulation options. Its *key* is the SHA-256 of a canonical JSON encoding of those fields
plus a *salt* that changes whenever the code that computes a row changes (package version,
cache schema and the source text of the study's evaluation modules and of every ``rtverify``
or ``lmi`` module they import, directly or not, function-level imports included). Presentation-only fields (``label``) are not part of the key, so two
sweeps that share a scenario share its cached row.
"""

from __future__ import annotations

import ast
import functools
import hashlib
import json
import math
import threading
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path

from rtverify._validate import check_finite, check_positive
from rtverify.model import RobotParams

__all__ = ["ScenarioSpec", "CONTROLLER_KINDS", "code_salt", "CACHE_SCHEMA", "source_files",
           "source_digest"]

#: Controller kinds understood by the default controller factory.
CONTROLLER_KINDS = ("pd", "hinf", "h2")

#: Bump when the layout of a cached row changes.
CACHE_SCHEMA = 1

# Modules that compute a row; the salt covers them and everything they import.
_SALT_ENTRIES = ("rtverify.study._evaluate", "rtverify.study._spec")
# Top-level packages whose imports are followed.
_FOLLOW = ("rtverify", "lmi")
_ROOT = Path(__file__).resolve().parent.parent.parent     # the directory holding rtverify/, lmi/


def _module_file(name: str) -> Path | None:
    base = _ROOT.joinpath(*name.split("."))
    for f in (base.with_suffix(".py"), base / "__init__.py"):
        if f.is_file():
            return f
    return None


def _imported_modules(name: str, path: Path) -> set[str]:
    """Names of the rtverify / lmi modules one source file imports (anywhere in the file)."""
    is_pkg = path.name == "__init__.py"
    package = name if is_pkg else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_bytes(), filename=str(path))):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[:len(parts) - node.level + 1])
                mod = f"{base}.{node.module}" if node.module else base
            else:
                mod = node.module or ""
            out.add(mod)
            out.update(f"{mod}.{a.name}" for a in node.names)     # submodules imported by name
    return {m for m in out if m.split(".")[0] in _FOLLOW}


_PARSE_LOCK = threading.Lock()   # ast.parse is not thread-safe in CPython 3.11 (run in threads)


def source_files(entry_modules) -> list[Path]:
    """Source files of ``entry_modules`` and of every rtverify/lmi module they import.

    The import graph is followed transitively by parsing the sources (``ast``), so imports
    inside functions count too; importing ``a.b.c`` also runs the ``__init__`` of ``a`` and
    ``a.b``, which are included. The file list is computed once per process (as the salt
    itself), under a lock.

    Parameters
    ----------
    entry_modules : iterable of str
        Dotted module names, e.g. ``"rtverify.study._evaluate"``.

    Returns
    -------
    list of Path
        Sorted by path.
    """
    with _PARSE_LOCK:
        return list(_source_files(tuple(entry_modules)))


@functools.lru_cache(maxsize=16)
def _source_files(entry_modules: tuple) -> tuple:
    seen: dict[str, Path] = {}
    todo = list(entry_modules)
    while todo:
        name = todo.pop()
        parts = name.split(".")
        for k in range(1, len(parts) + 1):          # the module and its parent packages
            mod = ".".join(parts[:k])
            if mod in seen:
                continue
            f = _module_file(mod)
            if f is None:
                continue                            # an attribute, not a module
            seen[mod] = f
            todo.extend(_imported_modules(mod, f))
    return tuple(sorted(set(seen.values())))


def source_digest(entry_modules) -> str:
    """SHA-256 (hex) of the relative paths and contents of :func:`source_files`."""
    h = hashlib.sha256()
    for f in source_files(entry_modules):
        h.update(f.relative_to(_ROOT).as_posix().encode() + b"\0")
        h.update(f.read_bytes() + b"\0")
    return h.hexdigest()


def _canonical(value):
    """JSON-ready canonical form: floats by ``repr`` (exact, handles inf), sorted dicts."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, int):
        return value
    if isinstance(value, float):
        return {"f": repr(value)}
    if isinstance(value, dict):
        return {str(k): _canonical(v) for k, v in sorted(value.items())}
    if isinstance(value, (tuple, list)):
        return [_canonical(v) for v in value]
    raise TypeError(f"cannot canonicalise a {type(value).__name__} in a scenario spec")


@functools.lru_cache(maxsize=1)
def code_salt() -> str:
    """Hex digest identifying the code that computes rows (version + relevant sources).

    Returns
    -------
    str
        64 hex characters. Changes when the package version, ``CACHE_SCHEMA`` or the source
        of the study's evaluation code or of any rtverify / lmi module it imports (design,
        simulate, closedloop, model, controller, ``lmi`` …, see :func:`source_files`)
        changes; a changed salt makes every cached row a miss.
    """
    h = hashlib.sha256()
    try:
        version = metadata.version("rtverify")
    except metadata.PackageNotFoundError:  # pragma: no cover - running from a bare tree
        version = "0"
    h.update(f"rtverify={version};schema={CACHE_SCHEMA}\n".encode())
    h.update(source_digest(_SALT_ENTRIES).encode())
    return h.hexdigest()


@dataclass(frozen=True)
class ScenarioSpec:
    """One scenario of a sweep (SI units).

    Parameters
    ----------
    controller : str
        Controller kind, one of ``CONTROLLER_KINDS``.
    omega0_rad_s : float
        Design frequency ω0 (rad/s), > 0.
    tau_m_s : float or None
        Drive time constant τ_m (s); ``None`` simulates the design model (no lag).
    options : tuple of (str, value)
        Design options passed to the controller factory, e.g. ``(("delta_rad_s", 1e6),)``
        for PD or ``(("m1", 2), ("m3", 1))`` for H∞ / H2. Stored sorted by name.
    theta2_kg_m : float
        Robot parameter θ2 (kg·m) of the evaluation model. Default 10 (Table 1).
    t_end_s, dt_s, t_metric_start_s : float
        Simulated time, nominal step and start of the RMS window (s).
    label : str
        Display name of the controller variant (e.g. ``"pd (delta=1e3)"``); not hashed.
    """

    controller: str
    omega0_rad_s: float
    tau_m_s: float | None = 1.0 / 400.0
    options: tuple = ()
    theta2_kg_m: float = 10.0
    t_end_s: float = 2.0
    dt_s: float = 1.0e-4
    t_metric_start_s: float = 1.0
    label: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        if self.controller not in CONTROLLER_KINDS:
            raise ValueError(f"`controller` must be one of {CONTROLLER_KINDS}, "
                             f"got {self.controller!r}")
        object.__setattr__(self, "omega0_rad_s", check_positive("omega0_rad_s", self.omega0_rad_s))
        if self.tau_m_s is not None:
            object.__setattr__(self, "tau_m_s", check_positive("tau_m_s", self.tau_m_s))
        opts = dict(self.options)
        if len(opts) != len(tuple(self.options)):
            raise ValueError("`options` must not repeat a name")
        norm = []
        for k, v in sorted(opts.items()):
            if not isinstance(k, str):
                raise TypeError(f"option names must be str, got {type(k).__name__}")
            if isinstance(v, float) and math.isnan(v):
                raise ValueError(f"option `{k}` must not be NaN")
            norm.append((k, v))
        object.__setattr__(self, "options", tuple(norm))
        object.__setattr__(self, "theta2_kg_m", check_finite("theta2_kg_m", self.theta2_kg_m))
        RobotParams(theta2_kg_m=self.theta2_kg_m)        # |θ2| < √(θ1 θ3), named in the error
        for name in ("t_end_s", "dt_s"):
            object.__setattr__(self, name, check_positive(name, getattr(self, name)))
        t0 = check_finite("t_metric_start_s", self.t_metric_start_s)
        if not 0 <= t0 < self.t_end_s:
            raise ValueError(f"`t_metric_start_s` must be in [0, t_end_s) = [0, {self.t_end_s:g}) "
                             f"s, got {self.t_metric_start_s!r}")
        object.__setattr__(self, "t_metric_start_s", t0)
        if self.dt_s > self.t_end_s:
            raise ValueError(f"`dt_s` must be in (0, t_end_s] = (0, {self.t_end_s:g}] s, got "
                             f"{self.dt_s!r}")
        if not self.label:
            object.__setattr__(self, "label", self.controller)

    # -- identity ---------------------------------------------------------------------------
    def identity(self) -> dict:
        """The hashed fields as a plain dict (``label`` excluded)."""
        return {"controller": self.controller, "omega0_rad_s": self.omega0_rad_s,
                "tau_m_s": self.tau_m_s, "options": dict(self.options),
                "theta2_kg_m": self.theta2_kg_m, "t_end_s": self.t_end_s, "dt_s": self.dt_s,
                "t_metric_start_s": self.t_metric_start_s}

    def key(self, salt: str | None = None) -> str:
        """Content address: SHA-256 of the canonical spec and the code salt (hex)."""
        salt = code_salt() if salt is None else salt
        payload = json.dumps({"salt": salt, "spec": _canonical(self.identity())},
                             sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(payload.encode()).hexdigest()

    @property
    def batch_group(self) -> tuple:
        """Fields that must be equal within one simulation batch (params and options)."""
        return (self.theta2_kg_m, self.t_end_s, self.dt_s, self.t_metric_start_s)

    def columns(self) -> dict:
        """The spec as table columns (units in the names)."""
        opts = dict(self.options)
        return {"label": self.label, "controller": self.controller,
                "omega0_rad_s": self.omega0_rad_s,
                "tau_m_s": math.nan if self.tau_m_s is None else self.tau_m_s,
                "delta_rad_s": float(opts.get("delta_rad_s", math.nan)),
                "theta2_kg_m": self.theta2_kg_m,
                "options": json.dumps(_canonical(opts), sort_keys=True),
                "t_end_s": self.t_end_s, "dt_s": self.dt_s}
