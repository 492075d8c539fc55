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

Every validation error is a :class:`ConfigError` naming the file, the key and the expected
type.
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

from rtverify.study._spec import CONTROLLER_KINDS, ScenarioSpec

__all__ = ["ConfigError", "StudyConfig", "SweepConfig", "ControllerConfig", "load_config",
           "parse_config", "CONFIG_DIR"]

#: Directory of the shipped configurations (``experiments/configs`` of the repository).
CONFIG_DIR = Path(__file__).resolve().parents[2] / "experiments" / "configs"

#: ω0-limit routes of the [certify] section (rtverify.certify): frozen-configuration analytic,
#: LMI (τ_m interval and rate-bounded configuration variation), Floquet (periodic orbit).
LIMIT_ROUTES = ("analytic", "lmi", "floquet")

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


# -- parsing -----------------------------------------------------------------------------------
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
    p = Path(path)
    if not p.is_file() and not p.suffix and (CONFIG_DIR / f"{p.name}.toml").is_file():
        p = CONFIG_DIR / f"{p.name}.toml"
    with open(p, "rb") as fh:
        try:
            raw = tomllib.load(fh)
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(p.name, "<document>", "valid TOML", detail=str(exc)) from exc
    return parse_config(raw, source=p.name)


def _table(src, raw, key, path):
    v = raw.get(key, {})
    if not isinstance(v, dict):
        raise ConfigError(src, path, "a table", v)
    return v


def _unknown(src, tbl, allowed, prefix):
    for k in tbl:
        if k not in allowed:
            raise ConfigError(src, f"{prefix}{k}", f"one of the known keys {sorted(allowed)}",
                              detail=f"unknown key {k!r}")


def _pos(src, key, v, *, integer=False):
    if integer:
        if not isinstance(v, int) or isinstance(v, bool) or v < 1:
            raise ConfigError(src, key, "a positive integer", v)
        return v
    if not _is_num(v) or not math.isfinite(v) or v <= 0:
        raise ConfigError(src, key, "a positive number", v)
    return float(v)


def _axis(src, key, v, *, integer=False, allow_reciprocal=False, positive=True):
    expected = ("a positive number, a non-empty list of positive numbers, or a table "
                "{start, stop, step} / {start, stop, num}"
                + (" / {reciprocal = [...]}" if allow_reciprocal else ""))
    if integer:
        expected = "a positive integer or a non-empty list of positive integers"
    check = (lambda k, x: _pos(src, k, x, integer=integer)) if positive else None
    if isinstance(v, dict):
        if integer:
            raise ConfigError(src, key, expected, v)
        if allow_reciprocal and set(v) == {"reciprocal"}:
            rec = v["reciprocal"]
            if not isinstance(rec, list) or not rec:
                raise ConfigError(src, f"{key}.reciprocal", "a non-empty list of positive numbers",
                                  rec)
            return tuple(1.0 / _pos(src, f"{key}.reciprocal[{i}]", x) for i, x in enumerate(rec))
        if set(v) not in ({"start", "stop", "step"}, {"start", "stop", "num"}):
            raise ConfigError(src, key, expected, detail=f"got a table with keys {sorted(v)}")
        start = _pos(src, f"{key}.start", v["start"])
        stop = _pos(src, f"{key}.stop", v["stop"])
        if stop < start:
            raise ConfigError(src, f"{key}.stop", f"a number >= start = {start:g}", v["stop"])
        if "num" in v:
            num = _pos(src, f"{key}.num", v["num"], integer=True)
            if num == 1:
                return (start,)
            return tuple(start + (stop - start) * i / (num - 1) for i in range(num))
        step = _pos(src, f"{key}.step", v["step"])
        n = int(math.floor((stop - start) / step + 1e-9))
        return tuple(round(start + i * step, 12) for i in range(n + 1))
    if isinstance(v, list):
        if not v:
            raise ConfigError(src, key, expected, v)
        vals = tuple(check(f"{key}[{i}]", x) for i, x in enumerate(v))
    else:
        if isinstance(v, (str, bool)) or not (_is_num(v)):
            raise ConfigError(src, key, expected, v)
        vals = (check(key, v),)
    if len(set(vals)) != len(vals):
        raise ConfigError(src, key, "distinct values", list(v) if isinstance(v, list) else v)
    return vals


def _str_list(src, key, v, known=None):
    if not isinstance(v, list) or not v or not all(isinstance(x, str) for x in v):
        raise ConfigError(src, key, "a non-empty list of strings", v)
    if known is not None:
        for i, x in enumerate(v):
            if x not in known:
                raise ConfigError(src, f"{key}[{i}]", f"a controller name defined under "
                                  f"[controllers] ({sorted(known)})", x)
    return tuple(v)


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
    _unknown(src, raw, {"study", "simulation", "run", "controllers", "sweeps",
                        "time_response", "certify"}, "")
    study = _table(src, raw, "study", "study")
    _unknown(src, study, {"name", "description"}, "study.")
    for k in ("name", "description"):
        if k in study and not isinstance(study[k], str):
            raise ConfigError(src, f"study.{k}", "a string", study[k])
    sim_raw = _table(src, raw, "simulation", "simulation")
    _unknown(src, sim_raw, {"t_end_s", "dt_s", "t_metric_start_s"}, "simulation.")
    sim = {"t_end_s": 2.0, "dt_s": 1.0e-4, "t_metric_start_s": 1.0}
    for k in sim:
        if k in sim_raw:
            v = sim_raw[k]
            if k == "t_metric_start_s":
                if not _is_num(v) or v < 0:
                    raise ConfigError(src, f"simulation.{k}", "a non-negative number", v)
                sim[k] = float(v)
            else:
                sim[k] = _pos(src, f"simulation.{k}", v)
    if sim["t_metric_start_s"] >= sim["t_end_s"]:
        raise ConfigError(src, "simulation.t_metric_start_s",
                          f"a number < simulation.t_end_s = {sim['t_end_s']:g}",
                          sim["t_metric_start_s"])
    run = _table(src, raw, "run", "run")
    _unknown(src, run, {"chunk_size"}, "run.")
    chunk = _pos(src, "run.chunk_size", run.get("chunk_size", 256), integer=True)

    ctrl_raw = _table(src, raw, "controllers", "controllers")
    if not ctrl_raw:
        raise ConfigError(src, "controllers", "a table with at least one controller "
                          "[controllers.NAME]", detail="missing or empty")
    controllers = {}
    for name, c in ctrl_raw.items():
        key = f"controllers.{name}"
        if not isinstance(c, dict):
            raise ConfigError(src, key, "a table", c)
        if "kind" not in c:
            raise ConfigError(src, f"{key}.kind", f"one of {list(CONTROLLER_KINDS)}",
                              detail="missing")
        if c["kind"] not in CONTROLLER_KINDS:
            raise ConfigError(src, f"{key}.kind", f"one of {list(CONTROLLER_KINDS)}", c["kind"])
        label = c.get("label", name)
        if not isinstance(label, str):
            raise ConfigError(src, f"{key}.label", "a string", label)
        opts = {}
        for k, v in c.items():
            if k in ("kind", "label"):
                continue
            if k in _INT_OPTIONS:
                opts[k] = _pos(src, f"{key}.{k}", v, integer=True)
            elif k == "delta_rad_s":
                if isinstance(v, str) and v.lower() == "inf":
                    v = math.inf
                if not _is_num(v) or v <= 0:
                    raise ConfigError(src, f"{key}.{k}", 'a positive number or "inf"', v)
                opts[k] = float(v)
            elif _is_num(v):
                opts[k] = float(v) if isinstance(v, float) else v
            elif isinstance(v, (str, bool)):
                opts[k] = v
            else:
                raise ConfigError(src, f"{key}.{k}", "a number, string or boolean", v)
        controllers[name] = ControllerConfig(name=name, kind=c["kind"], label=label,
                                             options=tuple(sorted(opts.items())))

    sw_raw = raw.get("sweeps", [])
    if not isinstance(sw_raw, list) or not all(isinstance(s, dict) for s in sw_raw):
        raise ConfigError(src, "sweeps", "an array of tables [[sweeps]]", sw_raw)
    sweeps, names = [], set()
    allowed = {"name", "controllers", "omega0_rad_s", "tau_m_s", "theta2_kg_m", *OPTION_AXES}
    for i, s in enumerate(sw_raw):
        pre = f"sweeps[{i}]"
        _unknown(src, s, allowed, f"{pre}.")
        nm = s.get("name")
        if not isinstance(nm, str) or not nm:
            raise ConfigError(src, f"{pre}.name", "a non-empty string", nm)
        if nm in names:
            raise ConfigError(src, f"{pre}.name", "a unique sweep name", nm)
        names.add(nm)
        if "controllers" not in s:
            raise ConfigError(src, f"{pre}.controllers", "a non-empty list of strings",
                              detail="missing")
        ctrls = _str_list(src, f"{pre}.controllers", s["controllers"], controllers)
        if "omega0_rad_s" not in s:
            raise ConfigError(src, f"{pre}.omega0_rad_s", "a positive number or a list / range",
                              detail="missing")
        axes = {"omega0_rad_s": _axis(src, f"{pre}.omega0_rad_s", s["omega0_rad_s"]),
                "tau_m_s": _axis(src, f"{pre}.tau_m_s", s.get("tau_m_s", 1.0 / 400.0),
                                 allow_reciprocal=True),
                "theta2_kg_m": _axis(src, f"{pre}.theta2_kg_m", s.get("theta2_kg_m", 10.0))}
        for a in OPTION_AXES:
            if a in s:
                axes[a] = _axis(src, f"{pre}.{a}", s[a], integer=a in _INT_OPTIONS)
        sweeps.append(SweepConfig(name=nm, controllers=ctrls, axes=tuple(axes.items())))

    tr = None
    if "time_response" in raw:
        t = _table(src, raw, "time_response", "time_response")
        _unknown(src, t, {"controllers", "omega0_rad_s", "tau_m_s", "record_stride"},
                 "time_response.")
        tr = {"controllers": _str_list(src, "time_response.controllers",
                                       t.get("controllers"), controllers),
              "omega0_rad_s": _pos(src, "time_response.omega0_rad_s", t.get("omega0_rad_s")),
              "tau_m_s": _pos(src, "time_response.tau_m_s", t.get("tau_m_s", 1.0 / 400.0)),
              "record_stride": _pos(src, "time_response.record_stride",
                                    t.get("record_stride", 10), integer=True)}
    cert = None
    if "certify" in raw:
        t = _table(src, raw, "certify", "certify")
        _unknown(src, t, {"controllers", "omega0_rad_s", "limit_routes"}, "certify.")
        routes = t.get("limit_routes", ["analytic"])
        if (not isinstance(routes, list) or not routes
                or not set(routes) <= set(LIMIT_ROUTES) or "analytic" not in routes):
            raise ConfigError(src, "certify.limit_routes",
                              f"a list of {list(LIMIT_ROUTES)} containing 'analytic'", routes)
        cert = {"controllers": _str_list(src, "certify.controllers", t.get("controllers"),
                                         controllers),
                "omega0_rad_s": _axis(src, "certify.omega0_rad_s", t.get("omega0_rad_s")),
                "limit_routes": tuple(r for r in LIMIT_ROUTES if r in routes)}
    return StudyConfig(source=src, name=study.get("name", Path(src).stem),
                       description=study.get("description", ""), simulation=sim,
                       chunk_size=chunk, controllers=controllers, sweeps=tuple(sweeps),
                       time_response=tr, certify=cert, raw=raw)
