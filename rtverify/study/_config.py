"""Declarative study configurations in TOML (``experiments/configs/*.toml``).

Schema (every key optional unless marked; units in the names)::

    [study]                  name = "paper", description = "..."
    [simulation]             t_end_s = 2.0, dt_s = 1e-4, t_metric_start_s = 1.0
    [run]                    chunk_size = 256
    [controllers.NAME]       kind = "pd" | "hinf" | "h2"   (required)
                             label = "PD"                  (display name)
                             any other key: a design option (delta_rad_s, m1, m3, ...)
    [[sweeps]]               name = "omega0"               (required, unique)
                             controllers = ["pd", ...]     (required, names above)
                             omega0_rad_s = AXIS           (required)
                             tau_m_s = AXIS                (default 1/400)
                             theta2_kg_m = AXIS            (default 10)
                             delta_rad_s = AXIS            (overrides PD controllers' option)
                             m1 = AXIS, m3 = AXIS          (override H∞/H2 weight orders)
    [time_response]          controllers = [...], omega0_rad_s, tau_m_s, record_stride
    [certify]                controllers = [...], omega0_rad_s = AXIS,
                             limit_routes = ["analytic", "lmi", "floquet"]
                             (ω0 limits at τ_m = 1/400 s; default ["analytic"])

An AXIS is a number, a list of numbers, ``{start, stop, step}`` (stop included when on
the grid), ``{start, stop, num}`` (linspace) or, for ``tau_m_s``, ``{reciprocal = [...]}``
(τ_m = 1/x, e.g. ``[800, 400, 200]``). A sweep is the full product of its axes.

The schema is declared as pydantic v2 models (one per table); every validation error is a
:class:`ConfigError` naming the file, the key path (``sweeps[0].omega0_rad_s``) and the
expected type or range. Sizes are checked at load: an axis of more than ``MAX_AXIS_VALUES``
values, a sweep of more than ``MAX_SCENARIOS`` scenarios or a horizon of more than the
simulator's step limit is refused with the estimate in the message.
"""

from __future__ import annotations

import itertools
import math
import os
try:
    import tomllib
except ImportError:  # Python 3.10: the tomli backport has the same API
    import tomli as tomllib  # type: ignore[no-redef]
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, ValidationError
from pydantic import model_validator
from pydantic_core import PydanticCustomError

from rtverify._io import shipped_dir
from rtverify.study._spec import CONTROLLER_KINDS, ScenarioSpec

__all__ = ["ConfigError", "StudyConfig", "SweepConfig", "ControllerConfig", "load_config",
           "parse_config", "CONFIG_DIR", "MAX_AXIS_VALUES", "MAX_SCENARIOS"]

#: Directory of the shipped configurations (``experiments/configs`` of the repository, or
#: its copy installed as package data).
CONFIG_DIR = shipped_dir("configs")

#: ω0-limit routes of the [certify] section (rtverify.certify): frozen-configuration analytic,
#: LMI (τ_m interval and rate-bounded configuration variation), Floquet (periodic orbit).
LIMIT_ROUTES = ("analytic", "lmi", "floquet")

#: Largest number of values of one sweep axis (a grid is refused before it is built).
MAX_AXIS_VALUES = 100_000
#: Largest number of scenarios of one sweep (≈ 0.1 s each on one core: ≈ 3 h at the limit).
MAX_SCENARIOS = 100_000
#: Simulation cost used in the size messages (s per scenario and core, paper horizon).
_S_PER_SCENARIO = 0.1

# Design options that a sweep axis may override, and the kinds they apply to.
OPTION_AXES = {"delta_rad_s": ("pd",), "m1": ("hinf", "h2"), "m3": ("hinf", "h2")}
_INT_OPTIONS = ("m1", "m3")


class ConfigError(ValueError):
    """A configuration file is invalid; the message names the file, key and expected type."""

    def __init__(self, source: str, key: str, expected: str, got=None, *, detail: str = ""):
        self.source, self.key, self.expected = source, key, expected
        msg = f"{source}: key `{key}`: expected {expected}"
        if got is not None or detail:
            msg += f", got {_describe(got)}" if not detail else f" ({detail})"
        super().__init__(msg)


def _describe(v) -> str:
    r = repr(v)
    return f"{type(v).__name__} {r if len(r) < 40 else r[:37] + '...'}"


def _is_num(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


@dataclass(frozen=True)
class ControllerConfig:
    """A named controller variant: kind, display label and design options."""

    name: str
    kind: str
    label: str
    options: tuple = ()


@dataclass(frozen=True)
class SweepConfig:
    """A named grid: controllers × ω0 × τ_m × θ2 (× option overrides)."""

    name: str
    controllers: tuple
    axes: tuple  # ((name, tuple of values), ...)

    def axis(self, name: str) -> tuple:
        """Values of one axis."""
        return dict(self.axes)[name]


@dataclass(frozen=True)
class StudyConfig:
    """A validated study configuration.

    Attributes
    ----------
    source : str
        File name (for messages).
    name, description : str
    simulation : dict
        ``t_end_s``, ``dt_s``, ``t_metric_start_s``.
    chunk_size : int
    controllers : dict of str -> ControllerConfig
    sweeps : tuple of SweepConfig
    time_response : dict or None
    certify : dict or None
    """

    source: str
    name: str
    description: str
    simulation: dict
    chunk_size: int
    controllers: dict
    sweeps: tuple
    time_response: dict | None = None
    certify: dict | None = None
    raw: dict = field(default_factory=dict, repr=False, compare=False)

    def sweep(self, name: str) -> SweepConfig:
        """The sweep called ``name`` (KeyError naming the known ones otherwise)."""
        for s in self.sweeps:
            if s.name == name:
                return s
        raise KeyError(f"{self.source}: no sweep named {name!r}; have "
                       f"{[s.name for s in self.sweeps]}")

    def specs(self, sweep: str | SweepConfig) -> list[ScenarioSpec]:
        """All scenario specs of one sweep (product of its axes, controllers outermost)."""
        return [s for _, s in self.variant_specs(sweep)]

    def variant_specs(self, sweep: str | SweepConfig) -> list[tuple[str, ScenarioSpec]]:
        """``(controller name, spec)`` pairs of one sweep, in ``specs`` order."""
        sw = self.sweep(sweep) if isinstance(sweep, str) else sweep
        axes = dict(sw.axes)
        out = []
        for cname in sw.controllers:
            c = self.controllers[cname]
            over = [a for a in OPTION_AXES if a in axes and c.kind in OPTION_AXES[a]]
            names = ["omega0_rad_s", "tau_m_s", "theta2_kg_m", *over]
            for combo in itertools.product(*(axes[n] for n in names)):
                vals = dict(zip(names, combo))
                opts = dict(c.options)
                for a in over:
                    opts[a] = vals[a]
                label = c.label
                if over:
                    label += " (" + ", ".join(f"{a}={vals[a]:g}" for a in over) + ")"
                out.append((cname, ScenarioSpec(
                    controller=c.kind, omega0_rad_s=vals["omega0_rad_s"],
                    tau_m_s=vals["tau_m_s"], options=tuple(opts.items()),
                    theta2_kg_m=vals["theta2_kg_m"], label=label, **self.simulation)))
        return out

    def all_specs(self) -> list[ScenarioSpec]:
        """Specs of every sweep, concatenated."""
        return [s for sw in self.sweeps for s in self.specs(sw)]


# -- schema (pydantic v2 models) ----------------------------------------------------------------
def _fail(expected: str, got=None, *, detail: str = "", sub: str = ""):
    """A validation error with the expected type; ``sub`` is appended to the key path."""
    raise PydanticCustomError("config", "expected {expected}",
                              {"expected": expected, "got": got, "detail": detail, "sub": sub})


def _positive(v, *, integer=False, sub=""):
    if integer:
        if not isinstance(v, int) or isinstance(v, bool) or v < 1:
            _fail("a positive integer", v, sub=sub)
        return v
    if not _is_num(v) or not math.isfinite(v) or v <= 0:
        _fail("a positive number", v, sub=sub)
    return float(v)


def _non_negative(v):
    if not _is_num(v) or not math.isfinite(v) or v < 0:
        _fail("a non-negative number", v)
    return float(v)


def _string(v):
    if not isinstance(v, str):
        _fail("a string", v)
    return v


def _nonempty_string(v):
    if not isinstance(v, str) or not v:
        _fail("a non-empty string", v)
    return v


def _str_list(v):
    if not isinstance(v, list) or not v or not all(isinstance(x, str) for x in v):
        _fail("a non-empty list of strings", v)
    return tuple(v)


def _kind(v):
    if v not in CONTROLLER_KINDS:
        _fail(f"one of {list(CONTROLLER_KINDS)}", v)
    return v


def _axis_values(v, *, integer=False, allow_reciprocal=False):
    """An AXIS (see the module docstring) as a tuple of values; sizes checked first."""
    expected = ("a positive number, a non-empty list of positive numbers, or a table "
                "{start, stop, step} / {start, stop, num}"
                + (" / {reciprocal = [...]}" if allow_reciprocal else ""))
    if integer:
        expected = "a positive integer or a non-empty list of positive integers"
    if isinstance(v, dict):
        if integer:
            _fail(expected, v)
        if allow_reciprocal and set(v) == {"reciprocal"}:
            rec = v["reciprocal"]
            if not isinstance(rec, list) or not rec:
                _fail("a non-empty list of positive numbers", rec, sub=".reciprocal")
            _check_count(len(rec), ".reciprocal")
            return tuple(1.0 / _positive(x, sub=f".reciprocal[{i}]") for i, x in enumerate(rec))
        if set(v) not in ({"start", "stop", "step"}, {"start", "stop", "num"}):
            _fail(expected, detail=f"got a table with keys {sorted(v)}")
        start = _positive(v["start"], sub=".start")
        stop = _positive(v["stop"], sub=".stop")
        if stop < start:
            _fail(f"a number >= start = {start:g}", v["stop"], sub=".stop")
        if "num" in v:
            num = _positive(v["num"], integer=True, sub=".num")
            _check_count(num, ".num")
            if num == 1:
                return (start,)
            return tuple(start + (stop - start) * i / (num - 1) for i in range(num))
        step = _positive(v["step"], sub=".step")
        count = (stop - start) / step + 1
        _check_count(count, "")
        n = int(math.floor((stop - start) / step + 1e-9))
        return tuple(round(start + i * step, 12) for i in range(n + 1))
    if isinstance(v, list):
        if not v:
            _fail(expected, v)
        _check_count(len(v), "")
        vals = tuple(_positive(x, integer=integer, sub=f"[{i}]") for i, x in enumerate(v))
    else:
        if isinstance(v, (str, bool)) or not _is_num(v):
            _fail(expected, v)
        vals = (_positive(v, integer=integer),)
    if len(set(vals)) != len(vals):
        _fail("distinct values", v)
    return vals


def _check_count(count, sub):
    if count > MAX_AXIS_VALUES:
        _fail(f"at most {MAX_AXIS_VALUES} values", detail=f"the axis has {count:.3g} values, "
              f"≈ {8 * count:.3g} bytes before any simulation", sub=sub)


_Pos = Annotated[float, BeforeValidator(_positive)]
_PosInt = Annotated[int, BeforeValidator(lambda v: _positive(v, integer=True))]
_NonNeg = Annotated[float, BeforeValidator(_non_negative)]
_Str = Annotated[str, BeforeValidator(_string)]
_Name = Annotated[str, BeforeValidator(_nonempty_string)]
_Names = Annotated[tuple, BeforeValidator(_str_list)]
_Kind = Annotated[str, BeforeValidator(_kind)]
_Axis = Annotated[tuple, BeforeValidator(_axis_values)]
_IntAxis = Annotated[tuple, BeforeValidator(lambda v: _axis_values(v, integer=True))]
_TauAxis = Annotated[tuple, BeforeValidator(lambda v: _axis_values(v, allow_reciprocal=True))]


def _theta2_axis(v):
    from rtverify.model import RobotParams

    vals = _axis_values(v)
    for i, x in enumerate(vals):
        try:
            RobotParams(theta2_kg_m=x)
        except ValueError as exc:
            _fail("a theta2 for which the inertia matrix is positive definite", x,
                  detail=str(exc), sub=f"[{i}]" if len(vals) > 1 else "")
    return vals


_Theta2Axis = Annotated[tuple, BeforeValidator(_theta2_axis)]


class _Table(BaseModel):
    model_config = ConfigDict(extra="forbid", arbitrary_types_allowed=True)


class _StudyTable(_Table):
    name: _Str = None            # defaults are not validated: None = not given
    description: _Str = None


class _SimulationTable(_Table):
    t_end_s: _Pos = 2.0
    dt_s: _Pos = 1.0e-4
    t_metric_start_s: _NonNeg = 1.0

    @model_validator(mode="after")
    def _consistent(self):
        from rtverify.simulate._simulate import MAX_STEPS, REFINE_FACTOR

        if self.t_metric_start_s >= self.t_end_s:
            _fail(f"a number < simulation.t_end_s = {self.t_end_s:g}", self.t_metric_start_s,
                  sub=".t_metric_start_s")
        if self.dt_s > self.t_end_s:
            _fail(f"a number <= simulation.t_end_s = {self.t_end_s:g}", self.dt_s, sub=".dt_s")
        steps = self.t_end_s / self.dt_s * REFINE_FACTOR
        if steps > MAX_STEPS:
            _fail(f"a step with at most {MAX_STEPS:.3g} steps over the horizon (with the "
                  "divergence check)", detail=f"t_end_s / dt_s needs {steps:.3g} steps: use "
                  f"dt_s >= {self.t_end_s * REFINE_FACTOR / MAX_STEPS:.3g} s", sub=".dt_s")
        return self


class _RunTable(_Table):
    chunk_size: _PosInt = 256


class _ControllerTable(BaseModel):
    """``[controllers.NAME]``: kind, label and the design options of that kind."""

    model_config = ConfigDict(extra="allow")
    kind: _Kind
    label: _Str = None

    @model_validator(mode="after")
    def _options(self):
        allowed = _design_options(self.kind)
        opts = {}
        for k, v in (self.model_extra or {}).items():
            if k not in allowed:
                _fail(f"a design option of kind {self.kind!r} (one of {sorted(allowed)})",
                      detail=f"unknown key {k!r}", sub=f".{k}")
            if k in _INT_OPTIONS:
                opts[k] = _positive(v, integer=True, sub=f".{k}")
            elif k == "delta_rad_s":
                if isinstance(v, str) and v.lower() == "inf":
                    v = math.inf
                if not _is_num(v) or math.isnan(v) or v <= 0:
                    _fail('a positive number or "inf"', v, sub=f".{k}")
                opts[k] = float(v)
            elif _is_num(v):
                if isinstance(v, float) and not math.isfinite(v):
                    _fail("a finite number", v, sub=f".{k}")
                opts[k] = float(v) if isinstance(v, float) else v
            elif isinstance(v, (str, bool)):
                opts[k] = v
            else:
                _fail("a number, string or boolean", v, sub=f".{k}")
        object.__setattr__(self, "__pydantic_extra__", opts)
        return self


def _design_options(kind: str) -> frozenset:
    """Keyword options accepted by the design function of ``kind`` (rtverify.design)."""
    import inspect

    from rtverify.design import design_h2, design_hinf, design_pd

    f = {"pd": design_pd, "hinf": design_hinf, "h2": design_h2}[kind]
    return frozenset(n for n, p in inspect.signature(f).parameters.items()
                     if p.kind == p.KEYWORD_ONLY and n != "solver_options")


class _SweepTable(_Table):
    name: _Name
    controllers: _Names
    omega0_rad_s: _Axis
    tau_m_s: _TauAxis = (1.0 / 400.0,)
    theta2_kg_m: _Theta2Axis = (10.0,)
    delta_rad_s: _Axis = None
    m1: _IntAxis = None
    m3: _IntAxis = None


class _TimeResponseTable(_Table):
    controllers: _Names
    omega0_rad_s: _Pos
    tau_m_s: _Pos = 1.0 / 400.0
    record_stride: _PosInt = 10


def _limit_routes(v):
    if (not isinstance(v, list) or not v or not all(isinstance(r, str) for r in v)
            or not set(v) <= set(LIMIT_ROUTES) or "analytic" not in v):
        _fail(f"a list of {list(LIMIT_ROUTES)} containing 'analytic'", v)
    return tuple(r for r in LIMIT_ROUTES if r in v)


class _CertifyTable(_Table):
    controllers: _Names
    omega0_rad_s: _Axis
    limit_routes: Annotated[tuple, BeforeValidator(_limit_routes)] = ("analytic",)


class _StudyFile(_Table):
    study: _StudyTable = Field(default_factory=_StudyTable)
    simulation: _SimulationTable = Field(default_factory=_SimulationTable)
    run: _RunTable = Field(default_factory=_RunTable)
    controllers: dict[str, _ControllerTable] = Field(default_factory=dict)
    sweeps: list[_SweepTable] = Field(default_factory=list)
    time_response: _TimeResponseTable = None
    certify: _CertifyTable = None

    @model_validator(mode="after")
    def _references(self):
        if not self.controllers:
            _fail("a table with at least one controller [controllers.NAME]",
                  detail="missing or empty", sub="controllers")
        known = sorted(self.controllers)
        names = set()
        for i, sw in enumerate(self.sweeps):
            if sw.name in names:
                _fail("a unique sweep name", sw.name, sub=f"sweeps[{i}].name")
            names.add(sw.name)
            self._known(sw.controllers, f"sweeps[{i}].controllers", known)
            n = 1
            for a in ("omega0_rad_s", "tau_m_s", "theta2_kg_m", *OPTION_AXES):
                vals = getattr(sw, a)
                n *= len(vals) if vals is not None else 1
            n *= len(sw.controllers)
            if n > MAX_SCENARIOS:
                _fail(f"a sweep of at most {MAX_SCENARIOS} scenarios",
                      detail=f"its axes multiply to {n:.3g} scenarios, ≈ "
                      f"{n * _S_PER_SCENARIO / 3600:.3g} core-hours of simulation",
                      sub=f"sweeps[{i}]")
        for sec in ("time_response", "certify"):
            t = getattr(self, sec)
            if t is not None:
                self._known(t.controllers, f"{sec}.controllers", known)
        return self

    @staticmethod
    def _known(names, key, known):
        for j, x in enumerate(names):
            if x not in known:
                _fail(f"a controller name defined under [controllers] ({known})", x,
                      sub=f"{key}[{j}]")


#: What a missing required key should have been, by key name.
_MISSING = {"kind": f"one of {list(CONTROLLER_KINDS)}", "name": "a non-empty string",
            "controllers": "a non-empty list of strings",
            "omega0_rad_s": "a positive number or a list / range"}
#: Table models by key, to list the known keys of an unknown one.
_SECTIONS = {"study": _StudyTable, "simulation": _SimulationTable, "run": _RunTable,
             "sweeps": _SweepTable, "time_response": _TimeResponseTable,
             "certify": _CertifyTable}


def _key_path(loc) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


def pydantic_config_error(src: str, exc: ValidationError, *, root: type, sections: dict,
                          missing: dict, array_tables: dict) -> ConfigError:
    """The first pydantic error of a TOML file's validation as a one-line
    :class:`ConfigError` (file, key, expected).

    Parameters
    ----------
    src : str
        The file name shown in the message.
    exc : pydantic.ValidationError
    root : pydantic model class
        The whole file's model (its keys are listed for an unknown top-level key).
    sections : dict
        Table name -> model class (their keys are listed for an unknown key in that table).
    missing : dict
        Key -> what a missing value of that key should be.
    array_tables : dict
        Name of an array of tables -> its TOML spelling (e.g. ``{"sweeps": "[[sweeps]]"}``),
        for an entry or the whole array of the wrong type.
    """
    err = exc.errors(include_url=False)[0]
    loc = tuple(err["loc"])
    kind = err["type"]
    key = _key_path(loc)
    if kind == "config":
        ctx = err["ctx"]
        sub = ctx.get("sub", "")
        if sub.startswith((".", "[")):
            key += sub
        elif sub:                                   # a path from a model-level rule
            key = f"{key}.{sub}" if key else sub
        return ConfigError(src, key, ctx["expected"], ctx.get("got"),
                           detail=ctx.get("detail") or "")
    if kind == "extra_forbidden":
        parent = next((p for p in reversed(loc[:-1]) if isinstance(p, str)), None)
        model = sections.get(parent, root)
        return ConfigError(src, key, f"one of the known keys {sorted(model.model_fields)}",
                           detail=f"unknown key {loc[-1]!r}")
    if kind == "missing":
        return ConfigError(src, key, missing.get(str(loc[-1]), "a value"), detail="missing")
    if kind in ("model_type", "model_attributes_type", "dict_type"):
        if len(loc) == 2 and loc[0] in array_tables:
            return ConfigError(src, loc[0], f"an array of tables {array_tables[loc[0]]}",
                               err.get("input"))
        return ConfigError(src, key or "<document>", "a table" if loc else "a TOML table",
                           err.get("input"))
    if kind == "list_type" and loc and loc[0] in array_tables:
        return ConfigError(src, key, f"an array of tables {array_tables[loc[0]]}",
                           err.get("input"))
    return ConfigError(src, key or "<document>", err["msg"], err.get("input"))


def _to_config_error(src: str, exc: ValidationError) -> ConfigError:
    """The first pydantic error of a study file as a one-line :class:`ConfigError`."""
    return pydantic_config_error(src, exc, root=_StudyFile, sections=_SECTIONS,
                                 missing=_MISSING, array_tables={"sweeps": "[[sweeps]]"})


# -- loading -----------------------------------------------------------------------------------
def load_config(path: str | os.PathLike) -> StudyConfig:
    """Read and validate a study TOML file.

    Parameters
    ----------
    path : path-like
        A file; a bare name like ``"paper"`` is looked up in ``CONFIG_DIR``.

    Returns
    -------
    StudyConfig

    Raises
    ------
    ConfigError
        Invalid TOML or schema violation (message names file, key and expected type).
    FileNotFoundError
    """
    raw, p = read_toml(path)
    return parse_config(raw, source=p.name)


def read_toml(path: str | os.PathLike) -> tuple[dict, Path]:
    """The parsed TOML document of a configuration file and the file it was read from.

    A bare name like ``"paper"`` (no suffix, not a file) is looked up in ``CONFIG_DIR``.

    Raises
    ------
    ConfigError
        Invalid TOML (names the file).
    FileNotFoundError
    """
    p = Path(path)
    if not p.is_file() and not p.suffix and (CONFIG_DIR / f"{p.name}.toml").is_file():
        p = CONFIG_DIR / f"{p.name}.toml"
    with open(p, "rb") as fh:
        try:
            return tomllib.load(fh), p
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(p.name, "<document>", "valid TOML", detail=str(exc)) from exc


def parse_config(raw: dict, *, source: str = "<config>") -> StudyConfig:
    """Validate a parsed TOML document (see the module docstring for the schema).

    Parameters
    ----------
    raw : dict
        Output of ``tomllib.load``.
    source : str
        File name used in error messages.

    Returns
    -------
    StudyConfig
    """
    src = source
    if not isinstance(raw, dict):
        raise ConfigError(src, "<document>", "a TOML table", raw)
    try:
        doc = _StudyFile.model_validate(raw)
    except ValidationError as exc:
        raise _to_config_error(src, exc) from None
    sim = {"t_end_s": doc.simulation.t_end_s, "dt_s": doc.simulation.dt_s,
           "t_metric_start_s": doc.simulation.t_metric_start_s}
    controllers = {
        name: ControllerConfig(name=name, kind=c.kind, label=name if c.label is None else c.label,
                               options=tuple(sorted((c.model_extra or {}).items())))
        for name, c in doc.controllers.items()}
    sweeps = []
    for sw in doc.sweeps:
        axes = {"omega0_rad_s": sw.omega0_rad_s, "tau_m_s": sw.tau_m_s,
                "theta2_kg_m": sw.theta2_kg_m}
        for a in OPTION_AXES:
            if getattr(sw, a) is not None:
                axes[a] = getattr(sw, a)
        sweeps.append(SweepConfig(name=sw.name, controllers=sw.controllers,
                                  axes=tuple(axes.items())))
    tr = None
    if doc.time_response is not None:
        t = doc.time_response
        tr = {"controllers": t.controllers, "omega0_rad_s": t.omega0_rad_s,
              "tau_m_s": t.tau_m_s, "record_stride": t.record_stride}
    cert = None
    if doc.certify is not None:
        cert = {"controllers": doc.certify.controllers, "omega0_rad_s": doc.certify.omega0_rad_s,
                "limit_routes": doc.certify.limit_routes}
    return StudyConfig(source=src, name=doc.study.name or Path(src).stem,
                       description=doc.study.description or "", simulation=sim,
                       chunk_size=doc.run.chunk_size, controllers=controllers,
                       sweeps=tuple(sweeps), time_response=tr, certify=cert, raw=raw)
