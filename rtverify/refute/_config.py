"""The realistic refutation scenario as a TOML file (``experiments/configs/realistic.toml``).

Schema (units in the key names; every key optional unless marked)::

    [study]          name = "realistic", description = "..."
    [simulation]     t_end_s = 2.0, dt_s = 1e-4, t_metric_start_s = 1.0
    [conditions]     tau_m_s = AXIS               drive time constants (s; {reciprocal = [...]})
                     stiffness_N_per_m = AXIS     true K_e (N/m; the law keeps the nominal)
                     sample_period_s = AXIS       T_s (s; {reciprocal = [...]})   (required)
                     delay_samples = 1            computation delay d (samples, >= 0)
                     discretisation = "tustin"    "tustin" | "zoh"
                     prewarp = "bandwidth"        "bandwidth" (ω_b of the design, capped
                                                  at prewarp_cap × π/T_s) | "none" | rad/s
                     prewarp_cap = 0.5            (0, 1)
                     noise_std_N = AXIS           σ of the force-sensor noise (N)  (required)
                     seeds = [1, 2]               noise seeds (ints >= 0)
                     torque_limit = [L_F, L_M]    drive limits (N, N·m), or one value
    [criterion]      beat_rtol = 0.05, kappa_points = 5,
                     certificate_max_boxes = 400  sub-box budget of each sampled-data
                                                  certificate (ints >= 1)
                     step_rtol = 0.02             half-step check of the leaders: largest
                                                  relative change of their results at dt/2
    [[candidates]]   name = "pd"                  a registered candidate          (required)
                     grid = {omega0_rad_s = [...], delta_rad_s = [...]}
                                                  design keyword arguments; the product of
                                                  the lists (numbers, "inf", strings, bools)

An AXIS is a number or a non-empty list of numbers (or ``{reciprocal = [...]}``, see
:mod:`rtverify.study._config`). Validated by pydantic v2 models; every error is a
:class:`rtverify.study.ConfigError` naming the file, the key path and what was expected.
"""

from __future__ import annotations

import inspect
import itertools
import math
import numbers
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, ValidationError
from pydantic import model_validator

from rtverify.study._config import (ConfigError, _axis_values, _fail, pydantic_config_error,
                                    _non_negative, _positive, _SimulationTable, _StudyTable,
                                    read_toml)

__all__ = ["RealisticConfig", "CandidateGrid", "load_realistic_config",
           "parse_realistic_config", "is_realistic_config"]

#: Largest number of simulations a realistic configuration may ask for.
MAX_RUNS = 20_000


@dataclass(frozen=True)
class CandidateGrid:
    """A registered candidate and the parameter sets (product of the grid lists)."""

    name: str
    params: tuple  # tuple of dicts


@dataclass(frozen=True)
class RealisticConfig:
    """A validated realistic-refutation configuration (see the module docstring)."""

    source: str
    name: str
    description: str
    simulation: dict
    tau_m_s: tuple
    stiffness_N_per_m: tuple
    sample_period_s: tuple
    delay_samples: int
    discretisation: str
    prewarp: object            # "bandwidth", None or a float (rad/s)
    prewarp_cap: float
    noise_std_N: tuple
    seeds: tuple
    torque_limit: tuple | None
    beat_rtol: float
    kappa_points: int
    candidates: tuple          # of CandidateGrid
    certificate_max_boxes: int = 400
    step_rtol: float = 0.02
    raw: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def n_runs(self) -> int:
        """Largest number of simulations (every member at every condition)."""
        n_members = sum(len(c.params) for c in self.candidates)
        return (n_members * len(self.tau_m_s) * len(self.stiffness_N_per_m)
                * len(self.sample_period_s) * len(self.noise_std_N) * len(self.seeds))

    def as_dict(self) -> dict:
        """JSON-ready echo of the configuration (for the summary)."""
        return {"name": self.name, "description": self.description,
                "simulation": dict(self.simulation), "tau_m_s": list(self.tau_m_s),
                "stiffness_N_per_m": list(self.stiffness_N_per_m),
                "sample_period_s": list(self.sample_period_s),
                "delay_samples": self.delay_samples, "discretisation": self.discretisation,
                "prewarp": self.prewarp, "prewarp_cap": self.prewarp_cap,
                "noise_std_N": list(self.noise_std_N), "seeds": list(self.seeds),
                "torque_limit": None if self.torque_limit is None else list(self.torque_limit),
                "beat_rtol": self.beat_rtol, "kappa_points": self.kappa_points,
                "certificate_max_boxes": self.certificate_max_boxes,
                "step_rtol": self.step_rtol,
                "candidates": {c.name: [dict(p) for p in c.params] for c in self.candidates}}


# ----------------------------------------------------------------------------- validators
def _seeds(v):
    if not isinstance(v, list) or not v:
        _fail("a non-empty list of integers >= 0", v)
    for i, s in enumerate(v):
        if isinstance(s, bool) or not isinstance(s, int) or s < 0:
            _fail("an integer >= 0", s, sub=f"[{i}]")
    if len(set(v)) != len(v):
        _fail("distinct seeds", v)
    return tuple(v)


def _int_at_least(lo: int):
    """A validator of an integer (not a bool) >= ``lo``."""
    def check(v):
        if isinstance(v, bool) or not isinstance(v, int) or v < lo:
            _fail(f"an integer >= {lo}", v)
        return v
    return check


def _discretisation(v):
    if v not in ("tustin", "zoh"):
        _fail("one of ['tustin', 'zoh']", v)
    return v


def _prewarp(v):
    if v in ("bandwidth", "none"):
        return None if v == "none" else v
    return _positive(v)


def _cap(v):
    if not isinstance(v, numbers.Real) or isinstance(v, bool) or not 0 < v < 1:
        _fail("a number in (0, 1)", v)
    return float(v)


def _limit(v):
    if isinstance(v, list):
        if len(v) not in (1, 2):
            _fail("one or two positive numbers (N, N m)", v)
        vals = tuple(_positive(x, sub=f"[{i}]") for i, x in enumerate(v))
    else:
        vals = (_positive(v),)
    return vals * 2 if len(vals) == 1 else vals


def _noise_axis(v):
    vals = v if isinstance(v, list) else [v]
    if not vals:
        _fail("a non-empty list of numbers >= 0", v)
    out = []
    for i, x in enumerate(vals):
        try:
            out.append(_non_negative(x))
        except Exception:
            _fail("a number >= 0", x, sub=f"[{i}]" if isinstance(v, list) else "")
    if len(set(out)) != len(out):
        _fail("distinct values", v)
    return tuple(out)




def _step_rtol(v):
    if not isinstance(v, numbers.Real) or isinstance(v, bool) or not 0 < v < 1:
        _fail("a number in (0, 1)", v)
    return float(v)


def _beat(v):
    if not isinstance(v, numbers.Real) or isinstance(v, bool) or not 0 <= v < 1:
        _fail("a number in [0, 1)", v)
    return float(v)


_Axis = Annotated[tuple, BeforeValidator(lambda v: _axis_values(v, allow_reciprocal=True))]


class _Table(BaseModel):
    model_config = ConfigDict(extra="forbid", arbitrary_types_allowed=True)


class _ConditionsTable(_Table):
    tau_m_s: _Axis = (1.0 / 800.0, 1.0 / 200.0)
    stiffness_N_per_m: _Axis = (1.0e6,)
    sample_period_s: _Axis
    delay_samples: Annotated[int, BeforeValidator(_int_at_least(0))] = 1
    discretisation: Annotated[str, BeforeValidator(_discretisation)] = "tustin"
    prewarp: Annotated[object, BeforeValidator(_prewarp)] = "bandwidth"
    prewarp_cap: Annotated[float, BeforeValidator(_cap)] = 0.5
    noise_std_N: Annotated[tuple, BeforeValidator(_noise_axis)]
    seeds: Annotated[tuple, BeforeValidator(_seeds)] = (1,)
    torque_limit: Annotated[tuple, BeforeValidator(_limit)] = None

    @model_validator(mode="after")
    def _consistent(self):
        if self.prewarp is not None and self.prewarp != "bandwidth":
            for i, T in enumerate(self.sample_period_s):
                if not self.prewarp < math.pi / T:
                    _fail(f"a prewarping frequency < pi/sample_period_s = {math.pi / T:.6g} "
                          f"rad/s (sample_period_s[{i}])", self.prewarp, sub=".prewarp")
        if self.prewarp is not None and self.discretisation != "tustin":
            _fail('"none" with discretisation = "zoh" (prewarping is a Tustin option)',
                  self.prewarp, sub=".prewarp")
        return self


class _CriterionTable(_Table):
    beat_rtol: Annotated[float, BeforeValidator(_beat)] = 0.05
    kappa_points: Annotated[int, BeforeValidator(_int_at_least(2))] = 5
    certificate_max_boxes: Annotated[int, BeforeValidator(_int_at_least(1))] = 400
    step_rtol: Annotated[float, BeforeValidator(_step_rtol)] = 0.02


class _CandidateTable(_Table):
    name: Annotated[str, BeforeValidator(lambda v: v if isinstance(v, str) and v
                                         else _fail("a non-empty string", v))]
    grid: dict = Field(default_factory=dict)

    @model_validator(mode="after")
    def _grid(self):
        from rtverify.refute.candidates import registry

        reg = registry()
        if self.name not in reg:
            _fail(f"a registered candidate (one of {sorted(reg)})", self.name, sub=".name")
        sig = inspect.signature(reg[self.name].design)
        allowed = sorted(n for n, p in sig.parameters.items()
                         if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)
                         and n != "disturbance")
        grid = {}
        for k, v in self.grid.items():
            if k not in allowed:
                _fail(f"a design parameter of candidate {self.name!r} (one of {allowed})",
                      detail=f"unknown key {k!r}", sub=f".grid.{k}")
            vals = v if isinstance(v, list) else [v]
            if not vals:
                _fail("a non-empty list", v, sub=f".grid.{k}")
            out = []
            for i, x in enumerate(vals):
                if isinstance(x, str) and x.lower() in ("inf", "infinity"):
                    x = math.inf
                elif isinstance(x, float) and not math.isfinite(x):
                    _fail('a finite number or "inf"', x, sub=f".grid.{k}[{i}]")
                elif not isinstance(x, (int, float, str, bool)):
                    _fail("a number, string or boolean", x, sub=f".grid.{k}[{i}]")
                out.append(float(x) if isinstance(x, float) else x)
            grid[k] = out
        object.__setattr__(self, "grid", grid)
        return self


class _RealisticFile(_Table):
    study: _StudyTable = Field(default_factory=_StudyTable)
    simulation: _SimulationTable = Field(default_factory=_SimulationTable)
    conditions: _ConditionsTable
    criterion: _CriterionTable = Field(default_factory=_CriterionTable)
    candidates: list[_CandidateTable]

    @model_validator(mode="after")
    def _sizes(self):
        if not self.candidates:
            _fail("a non-empty array of tables [[candidates]]", detail="missing or empty",
                  sub="candidates")
        names = [c.name for c in self.candidates]
        for i, n in enumerate(names):
            if names.index(n) != i:
                _fail("a candidate named once", n, sub=f"candidates[{i}].name")
        c = self.conditions
        n_members = sum(math.prod(len(v) for v in t.grid.values()) for t in self.candidates)
        runs = (n_members * len(c.tau_m_s) * len(c.stiffness_N_per_m)
                * len(c.sample_period_s) * len(c.noise_std_N) * len(c.seeds))
        if runs > MAX_RUNS:
            _fail(f"a scenario of at most {MAX_RUNS} simulations",
                  detail=f"{n_members} members × the condition axes give {runs} simulations",
                  sub="conditions")
        return self


_SECTIONS = {"study": _StudyTable, "simulation": _SimulationTable,
             "conditions": _ConditionsTable, "criterion": _CriterionTable,
             "candidates": _CandidateTable}
_MISSING = {"sample_period_s": "a positive number or a list of them (s)",
            "noise_std_N": "a number >= 0 or a list of them (N)",
            "conditions": "a table [conditions]", "candidates": "an array of tables [[candidates]]",
            "name": "a registered candidate name"}


def _error(src: str, exc: ValidationError) -> ConfigError:
    return pydantic_config_error(src, exc, root=_RealisticFile, sections=_SECTIONS,
                                 missing=_MISSING,
                                 array_tables={"candidates": "[[candidates]]"})


def is_realistic_config(raw: dict) -> bool:
    """True for a parsed TOML document of this schema (it has ``[conditions]``)."""
    return isinstance(raw, dict) and "conditions" in raw


def parse_realistic_config(raw: dict, *, source: str = "<config>") -> RealisticConfig:
    """Validate a parsed TOML document (schema: the module docstring).

    Parameters
    ----------
    raw : dict
        Output of ``tomllib.load``.
    source : str
        File name used in the error messages.

    Returns
    -------
    RealisticConfig

    Raises
    ------
    ConfigError
        Naming the file, the key path and what was expected.
    """
    if not isinstance(raw, dict):
        raise ConfigError(source, "<document>", "a TOML table", raw)
    try:
        doc = _RealisticFile.model_validate(raw)
    except ValidationError as exc:
        raise _error(source, exc) from None
    c = doc.conditions
    cands = []
    for t in doc.candidates:
        keys = sorted(t.grid)
        params = tuple(dict(zip(keys, combo))
                       for combo in itertools.product(*(t.grid[k] for k in keys)))
        cands.append(CandidateGrid(t.name, params))
    sim = {"t_end_s": doc.simulation.t_end_s, "dt_s": doc.simulation.dt_s,
           "t_metric_start_s": doc.simulation.t_metric_start_s}
    return RealisticConfig(
        source=source, name=doc.study.name or Path(source).stem,
        description=doc.study.description or "", simulation=sim,
        tau_m_s=tuple(sorted(c.tau_m_s)), stiffness_N_per_m=tuple(sorted(c.stiffness_N_per_m)),
        sample_period_s=tuple(sorted(c.sample_period_s)), delay_samples=c.delay_samples,
        discretisation=c.discretisation, prewarp=c.prewarp, prewarp_cap=c.prewarp_cap,
        noise_std_N=tuple(sorted(c.noise_std_N)), seeds=c.seeds, torque_limit=c.torque_limit,
        beat_rtol=doc.criterion.beat_rtol, kappa_points=doc.criterion.kappa_points,
        candidates=tuple(cands), raw=raw,
        certificate_max_boxes=doc.criterion.certificate_max_boxes,
        step_rtol=doc.criterion.step_rtol)


def load_realistic_config(path: str | os.PathLike) -> RealisticConfig:
    """Read and validate a realistic-refutation TOML file.

    Parameters
    ----------
    path : path-like
        A file; a bare name like ``"realistic"`` is looked up in the shipped configurations.

    Returns
    -------
    RealisticConfig

    Raises
    ------
    ConfigError
        Invalid TOML or schema violation (file, key path, expected).
    FileNotFoundError
    """
    raw, p = read_toml(path)
    return parse_realistic_config(raw, source=p.name)
