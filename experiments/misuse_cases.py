"""The bad-input table: misuse of the CLI, the Python API and the study TOML files.

One source for ``tests/test_misuse.py`` (a parametrised test) and ``experiments/audit.py``
(the printed table). Every case must end in

* CLI: exit status 2 and exactly one line on stderr that names the argument (``expect``),
  no traceback (a ``"runs"`` case instead must exit 0 without a traceback);
* API: ``ValueError`` or ``TypeError`` whose message names the parameter (``expect``);
* TOML: ``rtverify.study.ConfigError`` (a ValueError) naming the file and the key path.

Run ``python experiments/misuse_cases.py`` to print the table.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import subprocess
import sys
import textwrap
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

__all__ = ["Case", "CASES", "run_case", "GOOD_TOML"]


@dataclass(frozen=True)
class Case:
    """One misuse: ``kind`` is ``cli``, ``api`` or ``toml``."""

    id: str
    kind: str
    what: str                       # the input, for the table
    expect: tuple                   # words the one-line message must contain
    args: tuple = ()                # cli: argv ("{tmp}" is the case's scratch folder)
    env: dict = field(default_factory=dict)   # cli: run as a subprocess with this env
    outcome: str = "exit2"          # cli: "exit2" or "runs"
    call: Callable | None = None    # api: raises
    toml: tuple = ()                # toml: (old, new) edits of GOOD_TOML, or ("", text)


# ------------------------------------------------------------------------------------- CLI
_SIM = ("simulate", "--controller", "pd", "--omega0", "400", "--tau-m", "0.0025")


def _cli(id, what, expect, *args, env=None, outcome="exit2"):
    return Case(id, "cli", what, (expect,) if isinstance(expect, str) else tuple(expect),
                args=tuple(args), env=env or {}, outcome=outcome)


CLI_CASES = [
    _cli("cli-omega0-huge", "--omega0 1e300", "--omega0", "simulate", "--controller", "pd",
         "--omega0", "1e300", "--tau-m", "0.0025"),
    _cli("cli-omega0-tiny", "--omega0 1e-300", "--omega0", "simulate", "--controller", "pd",
         "--omega0", "1e-300", "--tau-m", "0.0025"),
    _cli("cli-omega0-nan", "--omega0 nan", "--omega0", "simulate", "--controller", "pd",
         "--omega0", "nan", "--tau-m", "0.0025"),
    _cli("cli-omega0-text", "--omega0 fast", "--omega0", "design", "--controller", "pd",
         "--omega0", "fast"),
    _cli("cli-omega0-zero", "design --omega0 0", "--omega0", "design", "--controller", "pd",
         "--omega0", "0"),
    _cli("cli-certify-omega0-range", "certify --omega0 1e8", "--omega0", "certify",
         "--controller", "pd", "--omega0", "1e8"),
    _cli("cli-tau-tiny", "--tau-m 1e-12", "--tau-m", "simulate", "--controller", "pd",
         "--omega0", "400", "--tau-m", "1e-12"),
    _cli("cli-tau-negative", "--tau-m -1", "--tau-m", "simulate", "--controller", "pd",
         "--omega0", "400", "--tau-m", "-1"),
    _cli("cli-tau-inf", "--tau-m inf", "--tau-m", "simulate", "--controller", "pd",
         "--omega0", "400", "--tau-m", "inf"),
    _cli("cli-tau-needs-steps", "--tau-m 1e-8 (too many lag steps)", "--tau-m", "simulate",
         "--controller", "pd", "--omega0", "400", "--tau-m", "1e-8"),
    _cli("cli-t-end-huge", "--t-end 1e9", "--t-end", *_SIM, "--t-end", "1e9"),
    _cli("cli-t-end-tiny", "--t-end 1e-4 (shorter than the default step)", "--t-end", *_SIM,
         "--t-end", "1e-4"),
    _cli("cli-dt-tiny", "--dt 1e-12", "--dt", *_SIM, "--dt", "1e-12"),
    _cli("cli-dt-zero", "--dt 0", "--dt", *_SIM, "--dt", "0"),
    _cli("cli-dt-above-t-end", "--dt 3 --t-end 2", "--dt", *_SIM, "--dt", "3"),
    _cli("cli-theta2-nan", "--theta2 nan", "--theta2", *_SIM, "--theta2", "nan"),
    _cli("cli-theta2-range", "--theta2 100", "--theta2", *_SIM, "--theta2", "100"),
    _cli("cli-delta-huge", "--delta 1e300", "--delta", *_SIM, "--delta", "1e300"),
    _cli("cli-delta-negative", "--delta -5", "--delta", *_SIM, "--delta", "-5"),
    _cli("cli-delta-hinf-simulate", "simulate --controller hinf --delta 1e6", "--delta",
         "simulate", "--controller", "hinf", "--omega0", "400", "--tau-m", "0.0025",
         "--delta", "1e6"),
    _cli("cli-design-delta-inf", "design --delta inf", "--delta", "design", "--controller",
         "pd", "--omega0", "400", "--delta", "inf"),
    _cli("cli-certify-delta-hinf", "certify --controller hinf --delta 1e6", "--delta",
         "certify", "--controller", "hinf", "--omega0", "400", "--delta", "1e6"),
    _cli("cli-limit-delta-h2", "limit --controller h2 --delta 1e6", "--delta", "limit",
         "--controller", "h2", "--tau-m", "0.0025", "--delta", "1e6"),
    _cli("cli-controller-unknown", "--controller lqg", "--controller", "simulate",
         "--controller", "lqg", "--omega0", "400", "--tau-m", "0.0025"),
    _cli("cli-tau-missing", "simulate without --tau-m", "--tau-m", "simulate",
         "--controller", "pd", "--omega0", "400"),
    _cli("cli-omega0-missing", "simulate --controller pd without --omega0", "--omega0",
         "simulate", "--controller", "pd", "--tau-m", "0.0025"),
    _cli("cli-certify-nothing", "certify without a controller", "--controller", "certify"),
    _cli("cli-limit-tau-missing", "limit --controller pd without --tau-m", "--tau-m", "limit",
         "--controller", "pd"),
    _cli("cli-tau-range-no-file", "certify --tau-m-range without --controller-file",
         "--tau-m-range", "certify", "--controller", "pd", "--omega0", "400",
         "--tau-m-range", "0.001", "0.002"),
    _cli("cli-tau-range-reversed", "certify --tau-m-range 0.004 0.001", "--tau-m-range",
         "certify", "--controller-file", "{tmp}/pd.json", "--tau-m-range", "0.004", "0.001"),
    _cli("cli-file-missing", "--controller-file missing.json", "--controller-file",
         "simulate", "--controller-file", "{tmp}/missing.json", "--tau-m", "0.0025"),
    _cli("cli-file-not-json", "--controller-file with invalid JSON", "--controller-file",
         "simulate", "--controller-file", "{tmp}/garbage.json", "--tau-m", "0.0025"),
    _cli("cli-file-nan", "--controller-file with a NaN entry", "--controller-file",
         "simulate", "--controller-file", "{tmp}/nan.json", "--tau-m", "0.0025"),
    _cli("cli-file-mimo", "--controller-file with two outputs", "--controller-file",
         "certify", "--controller-file", "{tmp}/mimo.json"),
    _cli("cli-file-and-kind", "--controller-file with --controller", "--controller-file",
         "simulate", "--controller", "pd", "--controller-file", "{tmp}/pd.json",
         "--tau-m", "0.0025"),
    _cli("cli-limit-file-tau", "limit --controller-file with --tau-m", "--tau-m", "limit",
         "--controller-file", "{tmp}/pd.json", "--tau-m", "0.0025"),
    _cli("cli-reproduce-out-empty", 'reproduce --out ""', "--out", "reproduce", "--out", ""),
    _cli("cli-reproduce-out-file", "reproduce --out FILE", "--out", "reproduce", "--out",
         "{tmp}/file.txt"),
    _cli("cli-reproduce-out-uncreatable", "reproduce --out FILE/sub", "--out", "reproduce",
         "--out", "{tmp}/file.txt/sub"),
    _cli("cli-reproduce-jobs-0", "reproduce --jobs 0", "--jobs", "reproduce", "--jobs", "0"),
    _cli("cli-reproduce-jobs-negative", "reproduce --jobs -3", "--jobs", "reproduce", "--jobs",
         "-3"),
    _cli("cli-reproduce-jobs-text", "reproduce --jobs many", "--jobs", "reproduce", "--jobs",
         "many"),
    _cli("cli-reproduce-scheduler-malformed", "reproduce --scheduler notanaddress",
         "--scheduler", "reproduce", "--scheduler", "notanaddress", "--out", "{tmp}/o"),
    _cli("cli-refute-out-file", "refute --out FILE", "--out", "refute", "--out",
         "{tmp}/file.txt"),
    _cli("cli-refute-jobs-0", "refute --jobs 0", "--jobs", "refute", "--jobs", "0"),
    _cli("cli-command-unknown", "rtverify frobnicate", "command", "frobnicate"),
    _cli("cli-command-missing", "rtverify (no command)", "command"),
    _cli("cli-ascii-stdout", "PYTHONIOENCODING=ascii, output with non-ASCII characters",
         "", "certify", "--controller", "pd", "--omega0", "400",
         env={"PYTHONIOENCODING": "ascii", "LANG": "C", "LC_ALL": "C"}, outcome="runs"),
]


# ------------------------------------------------------------------------------------- API
def _api(id, what, expect, call):
    return Case(id, "api", what, (expect,) if isinstance(expect, str) else tuple(expect),
                call=call)


def _pd(*a):
    from rtverify.controller import pd_controller
    return pd_controller(*a)


def _spec(**kw):
    from rtverify.study import ScenarioSpec
    return ScenarioSpec("pd", 400.0, **kw)


def _simulate_with(**opts):
    from rtverify.simulate import Scenario, SimulationOptions, simulate
    return simulate([Scenario(_pd(400.0, 4e5), 1 / 400)], options=SimulationOptions(**opts))


def _lag(*a, **k):
    from rtverify.certify import lag_margin
    return lag_margin(*a, **k)


def _fc(*a, **k):
    from rtverify.controller import ForceController
    return ForceController(*a, **k)


def _norm(A):
    import control

    from lmi import hinf_norm
    return hinf_norm(control.ss(A, [[1.0]], [[1.0]], [[0.0]]))


def _mimo():
    import control

    from rtverify.controller import as_force_controller
    return as_force_controller(control.ss([[-1.0]], [[1.0, 1.0]], [[1.0]], [[0.0, 0.0]]))


API_CASES = [
    _api("api-spec-theta2-nan", "ScenarioSpec(theta2_kg_m=nan)", "theta2_kg_m",
         lambda: _spec(theta2_kg_m=math.nan)),
    _api("api-spec-theta2-range", "ScenarioSpec(theta2_kg_m=100)", "theta2_kg_m",
         lambda: _spec(theta2_kg_m=100.0)),
    _api("api-spec-metric-nan", "ScenarioSpec(t_metric_start_s=nan)", "t_metric_start_s",
         lambda: _spec(t_metric_start_s=math.nan)),
    _api("api-spec-metric-late", "ScenarioSpec(t_metric_start_s=3 > t_end_s=2)",
         "t_metric_start_s", lambda: _spec(t_metric_start_s=3.0)),
    _api("api-spec-dt-above", "ScenarioSpec(dt_s=5 > t_end_s=2)", "dt_s",
         lambda: _spec(dt_s=5.0)),
    _api("api-spec-kind", "ScenarioSpec(controller='lqg')", "controller",
         lambda: __import__("rtverify.study", fromlist=["ScenarioSpec"]).ScenarioSpec(
             "lqg", 400.0)),
    _api("api-spec-omega0", "ScenarioSpec(omega0_rad_s=-1)", "omega0_rad_s",
         lambda: __import__("rtverify.study", fromlist=["ScenarioSpec"]).ScenarioSpec(
             "pd", -1.0)),
    _api("api-spec-tau-nan", "ScenarioSpec(tau_m_s=nan)", "tau_m_s",
         lambda: _spec(tau_m_s=math.nan)),
    _api("api-sim-dt", "SimulationOptions(dt_s=-1)", "dt_s", lambda: _simulate_with(dt_s=-1.0)),
    _api("api-sim-t-end-nan", "SimulationOptions(t_end_s=nan)", "t_end_s",
         lambda: _simulate_with(t_end_s=math.nan)),
    _api("api-sim-steps", "SimulationOptions(dt_s=1e-12) (too many steps)", "dt_s",
         lambda: _simulate_with(dt_s=1e-12)),
    _api("api-scenario-type", "simulate(['pd'])", "scenarios[0]",
         lambda: __import__("rtverify.simulate", fromlist=["simulate"]).simulate(["pd"])),
    _api("api-pd-nan", "pd_controller(nan)", "omega0_rad_s", lambda: _pd(math.nan)),
    _api("api-pd-delta", "pd_controller(400, -1)", "delta_rad_s", lambda: _pd(400.0, -1.0)),
    _api("api-fc-square", "ForceController(A 1x2)", "A",
         lambda: _fc([[1.0, 2.0]], [1.0], [1.0])),
    _api("api-fc-inf", "ForceController(A = [[inf]])", "A",
         lambda: _fc([[math.inf]], [1.0], [1.0])),
    _api("api-fc-mimo", "as_force_controller(two-input StateSpace)", "SISO", _mimo),
    _api("api-lag-kappa", "lag_margin(K, kappa=-1)", "kappa_1_s2",
         lambda: _lag(_pd(400.0), -1.0)),
    _api("api-lag-kappa-nan", "lag_margin(K, kappa=nan)", "kappa_1_s2",
         lambda: _lag(_pd(400.0), math.nan)),
    _api("api-lag-gap", "lag_margin(K, 5e4, rel_gap=0.5)", "rel_gap",
         lambda: _lag(_pd(400.0), 5e4, rel_gap=0.5)),
    _api("api-margin-interval", "margin_over_kappa(K, (2, 1))", "kappa_interval",
         lambda: __import__("rtverify.certify", fromlist=["margin_over_kappa"])
         .margin_over_kappa(_pd(400.0), (2.0, 1.0))),
    _api("api-box-tau", "frozen_box_certificate(K, (0, 1e-3), ...)", "tau_interval_s",
         lambda: __import__("rtverify.certify", fromlist=["frozen_box_certificate"])
         .frozen_box_certificate(_pd(400.0), (0.0, 1e-3), (4e4, 1.6e5))),
    _api("api-certify-loop-range", "certify_loop(K, (2e-3, 1e-3))", "tau",
         lambda: __import__("rtverify.certify", fromlist=["certify_loop"])
         .certify_loop(_pd(400.0, 4e5), (2e-3, 1e-3))),
    _api("api-design-kind", "design_controller('lqg', 400)", "kind",
         lambda: __import__("rtverify.design", fromlist=["design_controller"])
         .design_controller("lqg", 400.0)),
    _api("api-design-option", "design_controller('pd', 400, bogus=1)", "bogus",
         lambda: __import__("rtverify.design", fromlist=["design_controller"])
         .design_controller("pd", 400.0, bogus=1)),
    _api("api-robot-theta2", "RobotParams(theta2_kg_m=100)", "theta2_kg_m",
         lambda: __import__("rtverify.model", fromlist=["RobotParams"])
         .RobotParams(theta2_kg_m=100.0)),
    _api("api-sweep-type", "run_sweep(['not a spec'])", "specs[0]",
         lambda: __import__("rtverify.study", fromlist=["run_sweep"])
         .run_sweep(["not a spec"], progress=False)),
    _api("api-lmi-nan", "lmi.hinf_norm(ss(A = [[nan]], ...))", "`sys`",
         lambda: _norm([[math.nan]])),
    _api("api-family-n", "random_controllers(0)", "n",
         lambda: __import__("rtverify.certify.family", fromlist=["random_controllers"])
         .random_controllers(0)),
]


# ------------------------------------------------------------------------------------ TOML
GOOD_TOML = textwrap.dedent("""
    [simulation]
    t_end_s = 0.5
    t_metric_start_s = 0.25
    dt_s = 1e-4
    [run]
    chunk_size = 64
    [controllers.pd]
    kind = "pd"
    delta_rad_s = 1e6
    [controllers.hinf]
    kind = "hinf"
    m1 = 2
    [[sweeps]]
    name = "a"
    controllers = ["pd"]
    omega0_rad_s = { start = 100.0, stop = 300.0, step = 100.0 }
    tau_m_s = { reciprocal = [800, 400] }
    theta2_kg_m = 10.0
    [time_response]
    controllers = ["pd"]
    omega0_rad_s = 400.0
    record_stride = 10
    """)


def _toml(id, what, key, old, new):
    return Case(id, "toml", what, (f"key `{key}`",), toml=(old, new))


_OM = "omega0_rad_s = { start = 100.0, stop = 300.0, step = 100.0 }"
TOML_CASES = [
    _toml("toml-omega0-text", 'omega0_rad_s = "fast"', "sweeps[0].omega0_rad_s", _OM,
          'omega0_rad_s = "fast"'),
    _toml("toml-omega0-negative", "omega0_rad_s = [100, -1]", "sweeps[0].omega0_rad_s[1]",
          _OM, "omega0_rad_s = [100.0, -1]"),
    _toml("toml-grid-huge", "omega0 grid {start = 1, stop = 1e12, step = 1}",
          "sweeps[0].omega0_rad_s", _OM, "omega0_rad_s = { start = 1, stop = 1e12, step = 1 }"),
    _toml("toml-sweep-huge", "a sweep of 200,000 scenarios", "sweeps[0]", _OM,
          "omega0_rad_s = { start = 1.0, stop = 1000.0, num = 100000 }"),
    _toml("toml-design-key", "unknown design option `bogus`", "controllers.pd.bogus",
          "delta_rad_s = 1e6", "delta_rad_s = 1e6\nbogus = 1"),
    _toml("toml-design-key-hinf", "PD option `delta_rad_s` on an H-inf controller",
          "controllers.hinf.delta_rad_s", "m1 = 2", "m1 = 2\ndelta_rad_s = 1e6"),
    _toml("toml-dt-above-t-end", "dt_s = 1 > t_end_s = 0.5", "simulation.dt_s",
          "dt_s = 1e-4", "dt_s = 1.0"),
    _toml("toml-horizon-huge", "t_end_s = 1e6 at dt_s = 1e-4", "simulation.dt_s",
          "t_end_s = 0.5", "t_end_s = 1e6"),
    _toml("toml-metric-late", "t_metric_start_s = 0.9 > t_end_s", "simulation.t_metric_start_s",
          "t_metric_start_s = 0.25", "t_metric_start_s = 0.9"),
    _toml("toml-metric-nan", "t_metric_start_s = nan", "simulation.t_metric_start_s",
          "t_metric_start_s = 0.25", "t_metric_start_s = nan"),
    _toml("toml-theta2-range", "theta2_kg_m = 100", "sweeps[0].theta2_kg_m",
          "theta2_kg_m = 10.0", "theta2_kg_m = 100.0"),
    _toml("toml-theta2-nan", "theta2_kg_m = nan", "sweeps[0].theta2_kg_m",
          "theta2_kg_m = 10.0", "theta2_kg_m = nan"),
    _toml("toml-theta2-list", "theta2_kg_m = [5, 50]", "sweeps[0].theta2_kg_m[1]",
          "theta2_kg_m = 10.0", "theta2_kg_m = [5.0, 50.0]"),
    _toml("toml-kind", 'kind = "lqg"', "controllers.pd.kind", 'kind = "pd"', 'kind = "lqg"'),
    _toml("toml-kind-missing", "controller without kind", "controllers.hinf.kind",
          'kind = "hinf"\n', ""),
    _toml("toml-sweep-controller", "sweep names an undefined controller",
          "sweeps[0].controllers[1]", 'controllers = ["pd"]\nomega0',
          'controllers = ["pd", "nope"]\nomega0'),
    _toml("toml-sweep-duplicate", "two sweeps named a", "sweeps[1].name", "",
          '\n[[sweeps]]\nname = "a"\ncontrollers = ["pd"]\nomega0_rad_s = 100.0\n'),
    _toml("toml-m1-zero", "m1 = 0", "controllers.hinf.m1", "m1 = 2", "m1 = 0"),
    _toml("toml-delta-negative", "delta_rad_s = -5", "controllers.pd.delta_rad_s",
          "delta_rad_s = 1e6", "delta_rad_s = -5.0"),
    _toml("toml-reciprocal", "tau_m_s = {reciprocal = 400}", "sweeps[0].tau_m_s.reciprocal",
          "tau_m_s = { reciprocal = [800, 400] }", "tau_m_s = { reciprocal = 400 }"),
    _toml("toml-section-typo", "[simulaton]", "simulaton", "[simulation]", "[simulaton]"),
    _toml("toml-simulation-key", "simulation.t_end = 2", "simulation.t_end",
          "t_end_s = 0.5", "t_end_s = 0.5\nt_end = 2"),
    _toml("toml-chunk-zero", "chunk_size = 0", "run.chunk_size", "chunk_size = 64",
          "chunk_size = 0"),
    _toml("toml-stride-zero", "record_stride = 0", "time_response.record_stride",
          "record_stride = 10", "record_stride = 0"),
    _toml("toml-syntax", "invalid TOML", "<document>", "[simulation]", "[simulation"),
    _toml("toml-omega0-missing", "sweep without omega0_rad_s", "sweeps[0].omega0_rad_s",
          _OM + "\n", ""),
]

CASES: list[Case] = [*CLI_CASES, *API_CASES, *TOML_CASES]


# ---------------------------------------------------------------------------------- runner
def _scratch(tmp: Path) -> None:
    """Files the CLI cases refer to as ``{tmp}/...``."""
    tmp.mkdir(parents=True, exist_ok=True)
    (tmp / "file.txt").write_text("not a directory\n")
    (tmp / "garbage.json").write_text("{not json")
    (tmp / "nan.json").write_text('{"A": [[-1.0]], "B": [1.0], "C": [NaN], "D": 1.0}')
    (tmp / "mimo.json").write_text(json.dumps({"A": [[-1.0]], "B": [[1.0]],
                                               "C": [[1.0], [2.0]], "D": [[0.0], [0.0]]}))
    (tmp / "pd.json").write_text(json.dumps({"A": [[-4e5]], "B": [1.0],
                                             "C": [-4e5 * 800.0], "D": 160000.0 + 800.0 * 4e5}))


def _one_line(text: str) -> bool:
    return text.count("\n") == 1 and text.endswith("\n")


def run_case(case: Case, tmp: Path) -> dict:
    """Run one case; returns ``{"id", "kind", "what", "outcome", "message", "ok", "wall_s"}``.

    ``outcome`` is what happened (``exit 2``, ``exit 0``, ``ValueError``, ...), ``message``
    the first line of the error, ``ok`` whether it is what the table requires.
    """
    t0 = time.perf_counter()
    tmp = Path(tmp)
    out = {"id": case.id, "kind": case.kind, "what": case.what}
    if case.kind == "cli":
        _scratch(tmp)
        argv = [a.replace("{tmp}", str(tmp)) for a in case.args]
        if case.env:
            env = dict(os.environ, **case.env)
            p = subprocess.run([sys.executable, "-m", "rtverify.cli", *argv], env=env,
                               capture_output=True, timeout=600)
            code, err = p.returncode, p.stderr.decode("utf-8", "replace")
            stdout = p.stdout.decode("utf-8", "replace")
        else:
            from rtverify.cli import main
            ebuf, obuf = io.StringIO(), io.StringIO()
            with contextlib.redirect_stderr(ebuf), contextlib.redirect_stdout(obuf):
                try:
                    code = main(argv)
                except SystemExit as exc:
                    code = exc.code if isinstance(exc.code, int) else 1
            err, stdout = ebuf.getvalue(), obuf.getvalue()
        out["outcome"] = f"exit {code}"
        if case.outcome == "runs":
            out["message"] = (stdout.splitlines() or [""])[0]
            out["ok"] = code == 0 and "Traceback" not in err and bool(stdout.strip())
        else:
            out["message"] = (err.splitlines() or [""])[0]
            out["ok"] = (code == 2 and _one_line(err) and "Traceback" not in err
                         and all(w in err for w in case.expect))
    elif case.kind == "api":
        try:
            case.call()
        except (ValueError, TypeError) as exc:
            msg = str(exc)
            out["outcome"] = type(exc).__name__
            out["message"] = msg.splitlines()[0] if msg else ""
            out["ok"] = all(w in msg for w in case.expect)
        except Exception as exc:  # noqa: BLE001 - the table reports any other failure
            out.update(outcome=type(exc).__name__, message=str(exc).split("\n")[0], ok=False)
        else:
            out.update(outcome="accepted", message="", ok=False)
    elif case.kind == "toml":
        from rtverify.study import ConfigError, load_config
        old, new = case.toml
        if old and old not in GOOD_TOML:
            raise AssertionError(f"{case.id}: {old!r} is not in GOOD_TOML")
        text = GOOD_TOML.replace(old, new, 1) if old else GOOD_TOML + new
        tmp.mkdir(parents=True, exist_ok=True)
        path = tmp / "study.toml"
        path.write_text(text)
        try:
            load_config(path)
        except ConfigError as exc:
            msg = str(exc)
            out["outcome"] = "ConfigError"
            out["message"] = msg.splitlines()[0]
            out["ok"] = msg.startswith("study.toml: ") and all(w in msg for w in case.expect) \
                and "\n" not in msg
        except Exception as exc:  # noqa: BLE001
            out.update(outcome=type(exc).__name__, message=str(exc).split("\n")[0], ok=False)
        else:
            out.update(outcome="accepted", message="", ok=False)
    else:
        raise ValueError(f"unknown case kind {case.kind!r}")
    out["wall_s"] = time.perf_counter() - t0
    # the case's scratch directory is of this run only: name it, not its path on this machine
    out["message"] = out["message"].replace(str(tmp), "<scratch>")
    return out


def main() -> int:
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        rows = [run_case(c, Path(d) / c.id) for c in CASES]
    for r in rows:
        print(f"{'ok ' if r['ok'] else 'BAD'} {r['kind']:4s} {r['what'][:48]:48s} "
              f"{r['outcome']:12s} {r['message'][:110]}")
    print(f"{sum(r['ok'] for r in rows)}/{len(rows)} as required")
    return 0 if all(r["ok"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
