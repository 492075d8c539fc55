"""The ``rtverify`` command: simulate, design, certify and limit one case, or reproduce and
refute the whole study.

Every command that computes numbers accepts ``--json`` and then prints exactly one JSON object
on stdout (SI units); without it a short human-readable summary. Bad arguments exit with
status 2 and a one-line message on stderr that names the argument. Heavy libraries are
imported inside the commands that use them, so a one-case command starts quickly.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

from rtverify import _io

__all__ = ["main"]

CONTROLLERS = ("pd", "hinf", "h2")


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one line on stderr and exit status 2."""

    def error(self, message: str):  # noqa: D401 - argparse API
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(2)


class UsageError(Exception):
    """A bad argument detected after parsing (exit status 2)."""


#: Accepted ranges of the physical arguments (SI units): beyond them the models are
#: meaningless or the arithmetic overflows, so they are refused up front with the range.
_RANGES = {"--omega0": (1e-3, 1e7), "--tau-m": (1e-9, 10.0), "--tau-m-range": (1e-9, 10.0),
           "--stiffness-range": (1.0, 1e12), "--sample-period": (1e-7, 1.0)}


def _positive(name: str, *, allow_inf: bool = False):
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if math.isnan(value) or (math.isinf(value) and not allow_inf) or value <= 0:
            rng = "(0, inf]" if allow_inf else "(0, inf)"
            raise argparse.ArgumentTypeError(f"{name} must be in {rng}, got {text!r}")
        if name in _RANGES:
            lo, hi = _RANGES[name]
            if not lo <= value <= hi:
                raise argparse.ArgumentTypeError(f"{name} must be in [{lo:g}, {hi:g}], got "
                                                 f"{text!r}")
        return value
    parse.__name__ = name
    return parse


def _finite(name: str):
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{name} must be finite, got {text!r}")
        return value
    parse.__name__ = name
    return parse


def _nonneg_int(name: str, hi: int):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be an integer in [0, {hi}], got "
                                             f"{text!r}") from None
        if not 0 <= value <= hi:
            raise argparse.ArgumentTypeError(f"{name} must be an integer in [0, {hi}], got "
                                             f"{text!r}")
        return value
    parse.__name__ = name
    return parse


def _nonneg(name: str, hi: float):
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not 0 <= value <= hi:   # also refuses nan
            raise argparse.ArgumentTypeError(f"{name} must be in [0, {hi:g}], got {text!r}")
        return value
    parse.__name__ = name
    return parse


#: Option of each EvaluationConditions field (CLI messages name the option).
_CONDITION_OPTIONS = {
    "stiffness_N_per_m": "--stiffness", "sample_period_s": "--sample-period",
    "delay_samples": "--delay-samples", "discretisation": "--discretisation",
    "prewarp_rad_s": "--prewarp", "sample_whole_law": "--sample-whole-law",
    "noise_std_N": "--noise-std", "noise_sample_period_s": "--noise-period", "seed": "--seed",
    "torque_limit": "--torque-limit",
}


def _condition_args(s) -> None:
    """The evaluation-condition options of ``simulate`` (all off by default)."""
    g = s.add_argument_group("evaluation conditions (default: the paper's ideal loop)")
    g.add_argument("--stiffness", type=_positive("--stiffness"), default=None,
                   metavar="N_PER_M",
                   help="true environment stiffness K_e (N/m) in [1e3, 1e10]; the control law "
                        "keeps the nominal 1e6 N/m")
    g.add_argument("--sample-period", type=_positive("--sample-period"), default=None,
                   metavar="S", help="sampling period T_s (s) in [1e-6, 0.1] of a digital force "
                                     "controller (zero-order hold); default continuous")
    g.add_argument("--delay-samples", type=_nonneg_int("--delay-samples", 1000), default=0,
                   metavar="D", help="computation delay in samples, 0..1000 (needs "
                                     "--sample-period)")
    g.add_argument("--discretisation", choices=("tustin", "zoh"), default="tustin",
                   help="discretisation of the continuous controller (default tustin)")
    g.add_argument("--prewarp", type=_positive("--prewarp"), default=None, metavar="RAD_S",
                   help="Tustin prewarping frequency (rad/s) in (0, pi/T_s)")
    g.add_argument("--sample-whole-law", action="store_true",
                   help="sample and hold the whole commanded drive value, not only the force "
                        "controller")
    g.add_argument("--noise-std", type=_nonneg("--noise-std", 1e4), default=0.0, metavar="N",
                   help="force-sensor noise standard deviation (N) in [0, 1e4], per Cartesian "
                        "component of the measured F_e")
    g.add_argument("--noise-period", type=_positive("--noise-period"), default=None,
                   metavar="S", help="hold period of the noise (s); default T_s, or 1e-4 s "
                                     "for a continuous controller")
    g.add_argument("--seed", type=_nonneg_int("--seed", 2**63 - 1), default=0, metavar="INT",
                   help="seed of the noise (integer >= 0, default 0)")
    g.add_argument("--torque-limit", type=_positive("--torque-limit", allow_inf=True),
                   nargs="+", default=None, metavar="NM",
                   help="drive limits: one value for both drives, or two values (prismatic "
                        "drive in N, rotational drive in N m); inf = unlimited")


def _conditions(args):
    """EvaluationConditions from the options; a bad combination exits 2 naming the option."""
    from rtverify.model import EvaluationConditions
    if args.torque_limit is not None and len(args.torque_limit) > 2:
        raise UsageError("argument --torque-limit: one value (both drives) or two values "
                         f"(prismatic N, rotational N m), got {len(args.torque_limit)}")
    if args.stiffness is not None and not 1e3 <= args.stiffness <= 1e10:
        raise UsageError(f"argument --stiffness: must be in [1e3, 1e10] N/m, got "
                         f"{args.stiffness:g}")
    if args.sample_period is not None and not 1e-6 <= args.sample_period <= 0.1:
        raise UsageError(f"argument --sample-period: must be in [1e-6, 0.1] s, got "
                         f"{args.sample_period:g}")
    try:
        return EvaluationConditions(
            stiffness_N_per_m=args.stiffness, sample_period_s=args.sample_period,
            delay_samples=args.delay_samples, discretisation=args.discretisation,
            prewarp_rad_s=args.prewarp, sample_whole_law=args.sample_whole_law,
            noise_std_N=args.noise_std, noise_sample_period_s=args.noise_period,
            seed=args.seed,
            torque_limit=None if args.torque_limit is None else tuple(args.torque_limit))
    except (TypeError, ValueError) as exc:
        raise UsageError(f"argument {_condition_option(str(exc))}: {exc}") from None


def _condition_option(message: str) -> str:
    """The option a condition error message is about (the first field it names)."""
    hits = [(message.find(f"`{k}"), o) for k, o in _CONDITION_OPTIONS.items()
            if f"`{k}" in message]
    return min(hits)[1] if hits else "--sample-period"


def _emit(args, payload: dict, lines: list[str]) -> None:
    if args.json:
        print(_io.dumps(payload, allow_nan=False))
    else:
        print("\n".join(lines))


def _study_params(args):
    from rtverify.model import RobotParams, StudyParams
    try:
        return StudyParams(robot=RobotParams(theta2_kg_m=args.theta2))
    except ValueError as exc:
        raise UsageError(f"argument --theta2: {exc}") from None


#: δ = DELTA_FACTOR · ω0 is the PD's default tame-differentiator pole (the value of
#: ``rtverify.design.DEFAULT_DELTA_FACTOR``, kept here so that no design import is needed).
DELTA_FACTOR = 1e3


def _delta_used(kind, omega0, delta):
    """The δ (rad/s) a PD command actually uses (None for H∞/H2 or without ω0)."""
    if kind != "pd":
        return None
    if delta is not None:
        return _io.finite_or_none(delta)
    return None if omega0 is None else DELTA_FACTOR * omega0


def _force_controller(kind: str, omega0: float, delta):
    """The per-axis force controller of ``kind`` designed at ``omega0`` (rtverify.design)."""
    if kind == "pd" and delta is not None:     # any δ, including ∞ (the ideal PD)
        from rtverify.controller import pd_controller
        return pd_controller(omega0, delta), None
    # the default designs (PD: δ = 10³ ω0) in the realisation `design --json` prints, from
    # the design store (no synthesis on a hit)
    from rtverify.design._store import stored_force_controller
    return stored_force_controller(kind, omega0), None


def _file_or_kind(args, *, needs):
    """The controller of a command: ``--controller-file`` or ``--controller`` + ``needs``."""
    if args.controller_file is not None:
        if args.controller is not None:
            raise UsageError("argument --controller-file: not allowed with --controller")
        for opt in ("omega0", "delta"):
            if getattr(args, opt, None) is not None:
                raise UsageError(f"argument --{opt}: only with --controller, not with "
                                 "--controller-file")
        from rtverify.certify import load_controller_file
        try:
            return load_controller_file(args.controller_file)
        except ValueError as exc:
            raise UsageError(f"argument --controller-file: {exc}") from None
    if args.controller is None:
        raise UsageError("argument --controller: required (or give --controller-file)")
    missing = [f"--{n.replace('_', '-')}" for n in needs if getattr(args, n, None) is None]
    if missing:
        raise UsageError(f"argument {missing[0]}: required with --controller")
    return None


def cmd_simulate(args) -> int:
    from rtverify.simulate import Scenario, SimulationOptions, simulate
    file_ctrl = _file_or_kind(args, needs=("omega0",))
    if args.delta is not None and args.controller != "pd":
        raise UsageError("argument --delta: only applies to --controller pd")
    params = _study_params(args)
    if file_ctrl is not None:
        ctrl = file_ctrl
        args.controller = "file"
    else:
        ctrl, _ = _force_controller(args.controller, args.omega0, args.delta)
    opts = {"t_end_s": args.t_end, "step_check": args.step_check}
    if args.dt is not None:
        opts["dt_s"] = args.dt
    if args.t_end <= 1.0:
        opts["t_metric_start_s"] = 0.5 * args.t_end
    try:
        SimulationOptions(**opts)
    except ValueError as exc:     # blame what the user gave: --dt only if it was given
        arg = "--dt" if args.dt is not None and "dt_s" in str(exc) else "--t-end"
        raise UsageError(f"argument {arg}: {exc}") from None
    options = SimulationOptions(**opts)
    cond = _conditions(args)
    wall0 = time.perf_counter()
    try:
        res = simulate([Scenario(ctrl, args.tau_m, label=args.controller, conditions=cond)],
                       params, options)
    except ValueError as exc:     # a refused step count or controller realisation
        msg = str(exc)
        arg = "--tau-m" if "tau_m_s" in msg else \
            ("--dt" if args.dt is not None else "--t-end") if "dt_s" in msg else \
            "--noise-std" if "noise" in msg else \
            _condition_option(msg) if any(f"`{k}" in msg for k in _CONDITION_OPTIONS) else \
            "--delta" if args.controller == "pd" else "--omega0"
        raise UsageError(f"argument {arg}: {exc}") from None
    row = res.row(0)
    extra = res.condition_row(0)
    # the one instability rule: SimulationResult.classify (diverged, contact lost, growing)
    status = row["status"]
    stable = status == "stable"
    metrics = ("rms_position_m", "rms_force_N", "rms_position_euclid_m", "max_position_m",
               "max_force_N")
    payload = {
        "controller": args.controller, "omega0_rad_s": args.omega0, "tau_m_s": args.tau_m,
        "delta_rad_s": _delta_used(args.controller, args.omega0, args.delta),
        "ideal_derivative": args.delta == math.inf,
        "theta2_kg_m": args.theta2, "t_end_s": args.t_end,
        "dt_s": res.dt_s, "order": ctrl.order, "stable": stable, "status": status,
        "diverged_at_s": row["diverged_at_s"], "contact_lost": row["contact_lost"],
        **{k: (row[k] if stable else None) for k in metrics},
        "bounded_rms_force_N": row["rms_force_N"],
        "conditions": cond.as_dict(),
        "rms_drive_command": extra["rms_drive_command"],
        "rms_noise_drive_command": extra["rms_noise_drive_command"],
        "saturated_samples": extra["saturated_samples"],
        "dt_used_s": extra["dt_used_s"],
        "step_check": args.step_check,
        "step_change": _io.finite_or_none(float(res.step_change[0])),
        "wall_s": time.perf_counter() - wall0,
    }
    where = "" if args.omega0 is None else f" at omega0 = {args.omega0:g} rad/s,"
    lines = [f"{args.controller}{where} tau_m = {args.tau_m:g} s: {status}"]
    if stable:
        lines.append(f"  RMS tangential position error {row['rms_position_m']:.4e} m")
        lines.append(f"  RMS normal force error        {row['rms_force_N']:.4e} N")
        lines.append(f"  RMS Euclidean position error  {row['rms_position_euclid_m']:.4e} m")
    elif status == "diverged":
        lines.append(f"  diverged at t = {row['diverged_at_s']:.4g} s")
    elif status == "not_converged":
        lines.append("  no two successive steps agree before the step limit: no value is "
                     "reported (use a smaller --dt or a shorter --t-end)")
    else:
        lines.append(f"  not stabilised ({status}); RMS force error of the bounded run "
                     f"{row['rms_force_N']:.4g} N")
    if math.isfinite(res.step_change[0]):
        lines.append(f"  step check: step {extra['dt_used_s']:.4g} s, relative change at half "
                     f"of it {res.step_change[0]:.2e}")
    if not cond.is_default and status not in ("diverged", "not_converged"):
        cmd = extra["rms_drive_command"]
        lines.append(f"  RMS drive command             {cmd[0]:.4e} N, {cmd[1]:.4e} N m")
        noise = extra["rms_noise_drive_command"]
        if noise[0] is not None:
            lines.append(f"  RMS drive command from noise  {noise[0]:.4e} N, {noise[1]:.4e} N m")
        if cond.torque_limit is not None:
            sat = extra["saturated_samples"]
            lines.append(f"  saturated samples             {sat[0]} (F), {sat[1]} (M) at a "
                         f"step of {extra['dt_used_s']:.4g} s")
    _emit(args, payload, lines)
    return 0


def cmd_design(args) -> int:
    if args.delta is not None:
        if args.controller != "pd":
            raise UsageError("argument --delta: only applies to --controller pd")
        if math.isinf(args.delta):
            raise UsageError("argument --delta: design needs a finite delta in (0, inf) rad/s "
                             "(inf, the ideal PD, has no proper realisation to print)")
        import numpy as np
        from rtverify.design import design_controller
        res = design_controller(args.controller, args.omega0, delta_rad_s=args.delta)
        d = {"rho": res.rho, "order": res.order, "dimension": res.dimension,
             "achieved_norm": res.achieved_norm, "bandwidth_rad_s": res.bandwidth_rad_s,
             "wall_s": res.wall_s, "stored": False,
             **{m: np.asarray(getattr(res.controller, m)).tolist() for m in "ABCD"}}
    else:       # the default design: from the design store (the unit design, rescaled)
        from rtverify.design._store import design_summary
        d = design_summary(args.controller, args.omega0)
    payload = {
        "controller": args.controller, "omega0_rad_s": args.omega0,
        "delta_rad_s": _delta_used(args.controller, args.omega0, args.delta),
        "order": int(d["order"]), "dimension": int(d["dimension"]),
        "rho": _io.finite_or_none(d["rho"]),
        "bandwidth_rad_s": _io.finite_or_none(d["bandwidth_rad_s"]),
        "achieved_norm": _io.finite_or_none(d["achieved_norm"]),
        "A": d["A"], "B": d["B"], "C": d["C"], "D": d["D"],
        "from_design_store": bool(d["stored"]),
        "wall_s": _io.finite_or_none(d["wall_s"]),
    }
    rho = "-" if payload["rho"] is None else f"{payload['rho']:.6g}"
    lines = [f"{args.controller} design at omega0 = {args.omega0:g} rad/s: order {d['order']} "
             f"per axis (dimension {d['dimension']}), rho = {rho}, "
             f"bandwidth = {d['bandwidth_rad_s']:.6g} rad/s"]
    _emit(args, payload, lines)
    return 0


def _certify_conditions(args):
    """Validated --stiffness-range / --sample-period / --delay-samples / --discretisation."""
    srange = tuple(args.stiffness_range) if args.stiffness_range else None
    if srange is not None and srange[0] > srange[1]:
        raise UsageError(f"argument --stiffness-range: LO must be <= HI, got {srange[0]:g} "
                         f"{srange[1]:g}")
    if args.sample_period is None:
        for opt in ("delay_samples", "discretisation"):
            if getattr(args, opt) is not None:
                raise UsageError(f"argument --{opt.replace('_', '-')}: only with "
                                 "--sample-period")
    return srange


def _sampled_payload(args, res, extra):
    payload = {**res.as_dict(), **extra}
    lines = [f"{extra.get('controller', 'controller')} sampled at T_s = "
             f"{res.sample_period_s:.6g} s ({res.discretisation}, delay {res.delay_samples}) over "
             f"tau_m in [{res.tau_interval_s[0]:.6g}, {res.tau_interval_s[1]:.6g}] s"
             + (f", K_e in [{res.stiffness_range_N_per_m[0]:.6g}, "
                f"{res.stiffness_range_N_per_m[1]:.6g}] N/m" if res.stiffness_range_N_per_m
                else "") + f" and all configurations: {res.status.upper()}"]
    if res.status == "certified":
        lines.append(f"  {res.boxes} sub-box(es); {res.proves}")
    if res.reason:
        lines.append(f"  reason: {res.reason}")
    _emit(args, payload, lines)
    return 0


def _run_sampled(args, K, rng, srange, prewarp, extra):
    from rtverify.certify import sampled_certificate

    disc = args.discretisation or "tustin"
    wp = prewarp if (disc == "tustin" and prewarp is not None
                     and prewarp < math.pi / args.sample_period) else None
    res = sampled_certificate(K, rng, args.sample_period,
                              delay_samples=args.delay_samples or 0, discretisation=disc,
                              prewarp_rad_s=wp, stiffness_range_N_per_m=srange)
    return _sampled_payload(args, res, extra)


def _tau_range(args):
    from rtverify.certify import DEFAULT_TAU_RANGE_S

    rng = tuple(args.tau_m_range) if args.tau_m_range else DEFAULT_TAU_RANGE_S
    if rng[0] > rng[1]:
        raise UsageError(f"argument --tau-m-range: LO must be <= HI, got {rng[0]:g} {rng[1]:g}")
    return rng


def cmd_certify_file(args) -> int:
    """``certify --controller-file``: the decided answer over τ_m × all configurations."""
    from rtverify.certify import certify_loop, load_controller_file

    if args.controller is not None or args.omega0 is not None:
        raise UsageError("argument --controller-file: not allowed with --controller/--omega0")
    srange = _certify_conditions(args)
    try:
        K = load_controller_file(args.controller_file)
    except ValueError as exc:
        raise UsageError(f"argument --controller-file: {exc}") from None
    rng = _tau_range(args)
    if args.sample_period is not None:
        return _run_sampled(args, K, rng, srange, None,
                            {"controller": "controller file", "order": int(K.order)})
    res = certify_loop(K, rng, stiffness_range_N_per_m=srange)
    payload = {**res.as_dict(), "order": int(K.order)}
    lines = [f"controller file (order {K.order}) over tau_m in [{rng[0]:.6g}, {rng[1]:.6g}] s "
             + (f"and K_e in [{srange[0]:.6g}, {srange[1]:.6g}] N/m " if srange else "")
             + f"and all configurations: {res.status.upper()}",
             f"  frozen worst-configuration margin tau_max = {res.tau_max_s:.6g} s "
             f"({res.tau_max_status})"]
    for name, r in res.routes.items():
        lines.append(f"  route {name}: {r['status']}")
    if res.reason:
        lines.append(f"  reason: {res.reason}")
    _emit(args, payload, lines)
    return 0


def cmd_certify(args) -> int:
    if args.controller_file is not None:
        return cmd_certify_file(args)
    if args.controller is None or args.omega0 is None:
        raise UsageError("argument --controller: --controller and --omega0 are required "
                         "(or give --controller-file)")
    srange = _certify_conditions(args)
    if args.tau_m_range is not None and args.sample_period is None:
        raise UsageError("argument --tau-m-range: only with --controller-file or --sample-period")
    if args.delta is not None and args.controller != "pd":
        raise UsageError("argument --delta: only applies to --controller pd")
    if args.sample_period is not None:
        from rtverify.certify import make_controller
        K = make_controller(args.controller, args.omega0, args.delta)
        return _run_sampled(args, K, _tau_range(args), srange, args.omega0,
                            {"controller": args.controller, "omega0_rad_s": args.omega0,
                             "delta_rad_s": _io.finite_or_none(args.delta)})
    if srange is not None:
        from rtverify.certify import make_controller, margin_over_stiffness
        t0 = time.perf_counter()
        K = make_controller(args.controller, args.omega0, args.delta)
        worst, _, _ = margin_over_stiffness(K, srange)
        payload = {"controller": args.controller, "omega0_rad_s": args.omega0,
                   "delta_rad_s": _io.finite_or_none(args.delta),
                   "stiffness_range_N_per_m": list(srange),
                   "tau_max_s": _io.finite_or_none(worst.tau_max_s),
                   "crossing_rad_s": _io.finite_or_none(worst.crossing_rad_s),
                   "worst_stiffness_N_per_m": worst.checks.get("stiffness_N_per_m"),
                   "worst_kappa_1_s2": worst.kappa_1_s2,
                   "certified": worst.status == "certified", "status": worst.status,
                   "wall_s": time.perf_counter() - t0}
        lines = [f"{args.controller} at omega0 = {args.omega0:g} rad/s, K_e in "
                 f"[{srange[0]:.6g}, {srange[1]:.6g}] N/m (law at the nominal K_e): tau_max = "
                 f"{worst.tau_max_s:.6g} s ({worst.status}, worst K_e = "
                 f"{worst.checks.get('stiffness_N_per_m', math.nan):.6g} N/m)"]
        _emit(args, payload, lines)
        return 0
    from rtverify.certify import certify_margin
    res = certify_margin(args.controller, args.omega0, delta_rad_s=args.delta)
    payload = {"controller": args.controller, "omega0_rad_s": args.omega0,
               "delta_rad_s": _delta_used(args.controller, args.omega0, args.delta),
               "ideal_derivative": args.delta == math.inf,
               "tau_max_s": _io.finite_or_none(res.tau_max_s),
               "crossing_rad_s": _io.finite_or_none(getattr(res, "crossing_rad_s", None)),
               "certified": bool(res.certified), "method": str(res.method),
               "status": str(getattr(res, "status", ""))}
    lines = [f"{args.controller} at omega0 = {args.omega0:g} rad/s: tau_max = "
             f"{res.tau_max_s:.6g} s ({'certified' if res.certified else 'NOT certified'}, "
             f"{res.method})"]
    _emit(args, payload, lines)
    return 0


def cmd_limit(args) -> int:
    file_ctrl = _file_or_kind(args, needs=("tau_m",))
    if file_ctrl is not None:
        from rtverify.certify import kappa_range, margin_over_kappa
        if args.tau_m is not None:
            raise UsageError("argument --tau-m: only with --controller (a controller file "
                             "has no omega0 to limit; its limit is the largest tau_m)")
        t0 = time.perf_counter()
        worst, _, _ = margin_over_kappa(file_ctrl, kappa_range(), certify=True)
        payload = {"controller": "file", "order": int(file_ctrl.order),
                   "tau_m_max_s": _io.finite_or_none(worst.tau_max_s)
                   if worst.status != "unstable_nominal" else 0.0,
                   "status": worst.status, "kappa_worst_1_s2": worst.kappa_1_s2,
                   "crossing_rad_s": _io.finite_or_none(worst.crossing_rad_s),
                   "wall_s": time.perf_counter() - t0}
        lines = [f"controller file (order {file_ctrl.order}): largest drive time constant "
                 f"tau_m_max = {worst.tau_max_s:.6g} s over all configurations ({worst.status})"]
        _emit(args, payload, lines)
        return 0
    if args.delta is not None and args.controller != "pd":
        raise UsageError("argument --delta: only applies to --controller pd")
    from rtverify.certify import stability_limit
    res = stability_limit(args.controller, args.tau_m, delta_rad_s=args.delta)
    routes = (("analytic", "omega0_max_analytic_rad_s", "worst frozen configuration, certified"),
              ("LMI", "omega0_max_lmi_rad_s", "all configurations, tau_m in [min(1/800, tau_m), "
                                              "tau_m], certified"),
              ("Floquet", "omega0_max_floquet_rad_s", "nonlinear periodic orbit, |mu| < 1"),
              ("simulated", "omega0_max_simulated_rad_s", "2 s runs, whole-period growth test"),
              ("no lagged comp.", "omega0_max_no_lagged_compensation_rad_s",
               "analytic, force compensation without drive lag (counterfactual)"))
    payload = {"controller": args.controller, "tau_m_s": args.tau_m,
               **{k: _io.finite_or_none(getattr(res, k, None)) for _, k, _ in routes}}
    if args.controller == "pd":
        if args.delta is None:          # δ = 10³ ω0 at every ω0 tried: δ at each limit
            payload["delta_factor"] = DELTA_FACTOR
            payload["delta_at_limit_rad_s"] = {
                k.replace("omega0_max_", "").replace("_rad_s", ""):
                    None if payload[k] is None else DELTA_FACTOR * payload[k]
                for _, k, _ in routes}
        else:
            payload["delta_rad_s"] = _io.finite_or_none(args.delta)
            payload["ideal_derivative"] = args.delta == math.inf
    payload["wall_s"] = _io.finite_or_none(getattr(res, "wall_s", None))
    dtxt = ("" if args.controller != "pd" else
            " (delta = 1e3 x omega0)" if args.delta is None else f" (delta = {args.delta:g} rad/s)")
    lines = [f"{args.controller}{dtxt} at tau_m = {args.tau_m:g} s: largest stable omega0",
             f"  {'route':<16} {'omega0_max (rad/s)':>18}  what it covers"]
    for name, k, what in routes:
        v = payload[k]
        lines.append(f"  {name:<16} {'-' if v is None else f'{v:.1f}':>18}  {what}")
    _emit(args, payload, lines)
    return 0


def cmd_reproduce(args) -> int:
    if args.jobs is not None and args.jobs < 1:
        raise UsageError(f"argument --jobs: must be >= 1, got {args.jobs}")
    from rtverify._scheduler import SchedulerError, connect_scheduler
    if args.scheduler is not None:     # fail fast (a few seconds), before any import or work
        try:
            connect_scheduler(args.scheduler).close()
        except SchedulerError as exc:
            raise UsageError(f"argument --scheduler: {exc}") from None
    try:
        from rtverify.pipeline import reproduce
    except ImportError:
        raise UsageError("argument command: 'reproduce' is not yet available") from None
    _check_out_dir(args.out)
    try:
        result = reproduce(args.out, jobs=args.jobs, scheduler=args.scheduler,
                           progress=not args.json)
    except SchedulerError as exc:
        raise UsageError(f"argument --scheduler: {exc}") from None
    payload = result.summary()
    out = Path(args.out).resolve()
    payload["out_dir"] = str(out)
    report = payload.get("report") or {}
    if report.get("pdf"):
        report["pdf"] = str((out / report["pdf"]).resolve())
    lines = [f"reproduced the study into {out} in {payload['total_s']:.1f} s "
             f"({payload['n_scenarios']} scenarios)",
             f"report: {report.get('status')}" + (f" ({report.get('message')})"
                                                  if report.get("message") else "")]
    if report.get("pdf"):
        lines.append(f"  PDF      {report['pdf']}")
    for what, sub in (("tables", "results"), ("figures", "figures"), ("LaTeX", "report"),
                      ("cache", "cache")):
        lines.append(f"  {what:<8} {out / sub}")
    lines += [f"  claim {c['claim_id']}: {c['verdict']}" for c in payload.get("claims", [])]
    _emit(args, payload, lines)
    return 0


def _check_out_dir(out) -> None:
    """``--out`` must name a directory that exists or can be created, and is writable."""
    import os
    from pathlib import Path

    if not str(out).strip():
        raise UsageError("argument --out: must be a non-empty directory path")
    p = Path(out)
    if p.exists() and not p.is_dir():
        raise UsageError(f"argument --out: {str(out)!r} exists and is not a directory")
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"argument --out: cannot create {str(out)!r}: {exc.strerror}") from None
    if not os.access(p, os.W_OK):
        raise UsageError(f"argument --out: {str(out)!r} is not writable")


def cmd_refute(args) -> int:
    try:
        from rtverify.pipeline import refute
    except ImportError:
        raise UsageError("argument command: 'refute' is not yet available") from None
    if args.jobs is not None and args.jobs < 1:
        raise UsageError(f"argument --jobs: must be >= 1, got {args.jobs}")
    if args.config is not None:
        return _refute_config(args)
    if args.scheduler is not None:
        raise UsageError("argument --scheduler: only with --config (the realistic scenario's "
                         "simulations); the paper's refutation runs on local workers")
    if args.out is None:
        args.out = "out/refute"
    _check_out_dir(args.out)
    summary = refute(args.out, jobs=args.jobs, progress=not args.json)
    out = Path(args.out).resolve()
    payload = dict(summary, out_dir=str(out))
    payload["files"] = {k: (str(out / v) if k != "figure_error" else v)
                        for k, v in (summary.get("files") or {}).items()}
    _emit(args, payload, refute_summary_lines(payload))
    return 0


def _refute_config(args) -> int:
    """``refute --config FILE``: the realistic scenario of a TOML configuration."""
    from rtverify._scheduler import SchedulerError, connect_scheduler
    from rtverify.pipeline import refute_realistic
    from rtverify.study import ConfigError
    from rtverify.refute import load_realistic_config

    try:
        cfg = load_realistic_config(args.config)
    except ConfigError as exc:
        raise UsageError(f"argument --config: {exc}") from None
    except OSError as exc:
        raise UsageError(f"argument --config: cannot read {args.config!r}: "
                         f"{exc.strerror or exc}") from None
    if args.scheduler is not None:
        try:
            connect_scheduler(args.scheduler).close()
        except SchedulerError as exc:
            raise UsageError(f"argument --scheduler: {exc}") from None
    if args.out is None:
        args.out = f"out/{cfg.name}"
    _check_out_dir(args.out)
    summary = refute_realistic(args.out, cfg, jobs=args.jobs, scheduler=args.scheduler,
                               progress=not args.json,
                               command=_realistic_command(args))
    out = Path(args.out).resolve()
    payload = dict(summary, out_dir=str(out))
    payload["files"] = {k: (str(out / v) if not k.endswith("error") else v)
                        for k, v in (summary.get("files") or {}).items()}
    _emit(args, payload, realistic_summary_lines(payload))
    return 0


def _realistic_command(args) -> str:
    from rtverify.pipeline._provenance import command_line

    return command_line("refute", {"config": args.config, "out": args.out, "jobs": args.jobs,
                                   "scheduler": args.scheduler})


def realistic_summary_lines(summary: dict) -> list[str]:
    """Human-readable summary of ``rtverify refute --config``: verdicts and ranking per T_s."""
    def yes(x):
        return "n/a" if x is None else ("yes" if x else "no")

    lines = [f"realistic scenario {summary.get('config', {}).get('name', '?')}: "
             f"{summary.get('n_members', '?')} designs, {summary.get('n_runs', '?')} runs, "
             f"{_fmt((summary.get('timings_s') or {}).get('total'), '.0f')} s"]
    for blk in summary.get("per_sample_period") or []:
        v = blk["verdict"]
        lines += ["", f"  T_s = 1/{round(1 / blk['sample_period_s'])} s: "
                      f"{blk['n_qualified']} of {blk['n_members']} qualified; dynamic beats PD: "
                      f"{yes(v.get('dynamic_beats_pd'))}, H-inf/H2 beat PD: "
                      f"{yes(v.get('hinf_h2_beats_pd'))}",
                  f"  {'rank':>4}  {'design':<48} {'RMS force (N)':>13} {'noise gain':>10} "
                  f"{'Pareto':>6}"]
        for r in blk["ranking"]:
            lines.append(f"  {r['rank']:>4}  {r['member_id']:<48} "
                         f"{_fmt(r['worst_rms_force_N'], '.3f'):>13} "
                         f"{_fmt(r['noise_gain'], '.1f'):>10} {'*' if r['pareto'] else '':>6}")
    flips = summary.get("flips") or []
    lines += ["", f"  verdict flips: {len(flips)} (see realistic_flips.csv)"]
    c = summary.get("cache") or {}
    if c:
        lines.append(f"  cache: {c.get('hits', 0)} hits, {c.get('misses', 0)} misses")
    return lines


def _fmt(x, spec, scale=1.0):
    try:
        v = float(x) * scale
    except (TypeError, ValueError):
        return "-"
    return format(v, spec) if math.isfinite(v) else "-"


def _design_name(row: dict) -> str:
    """Human label of a ranked design: the candidate registry's label and its parameters."""
    if row.get("label"):
        return str(row["label"])
    mid = str(row.get("member_id") or row.get("candidate", "?"))
    params = mid[mid.index("[") + 1:-1].replace(",", ", ") if "[" in mid else ""
    try:
        from rtverify.refute import get_candidate
        label = get_candidate(str(row.get("candidate"))).label
    except (ImportError, KeyError, AttributeError):
        return mid
    return f"{label} ({params})" if params else label


def refute_summary_lines(summary: dict) -> list[str]:
    """The human-readable summary of ``rtverify refute``: verdict, ranking table, files."""
    v = summary.get("verdict") or {}
    lines = [f"refutation: {'REFUTED' if v.get('refuted') else 'not refuted'} "
             f"({summary.get('n_qualified', '?')} of {summary.get('n_members', '?')} designs "
             f"qualified; {_fmt((summary.get('timings_s') or {}).get('total'), '.0f')} s)"]
    if v.get("text"):
        lines.append(f"  {v['text']}")
    vb = summary.get("verdict_bandwidth") or {}
    if vb.get("text"):
        lines.append(f"  at the baseline's bandwidth: {vb['text']}")
    rows = summary.get("ranking") or []
    if rows:
        names = [_design_name(r) + (" [baseline]" if r.get("baseline") else "") for r in rows]
        w = max(6, *map(len, names))
        lines += ["", f"  {'rank':>4}  {'design':<{w}} {'order':>5} {'RMS force (N)':>13} "
                      f"{'RMS pos. (um)':>13} {'tau_max (ms)':>12} {'w_b (rad/s)':>11}"]
        for r, name in zip(rows, names):
            lines.append(f"  {r.get('rank', ''):>4}  {name:<{w}} {r.get('order', ''):>5} "
                         f"{_fmt(r.get('worst_rms_force_N'), '.3f'):>13} "
                         f"{_fmt(r.get('worst_rms_position_m'), '.1f', 1e6):>13} "
                         f"{_fmt(r.get('tau_max_s'), '.2f', 1e3):>12} "
                         f"{_fmt(r.get('bandwidth_rad_s'), '.0f'):>11}")
    files = summary.get("files") or {}
    if files:
        lines += ["", f"  outputs in {summary.get('out_dir')}:"]
        lines += [f"    {k:<28} {p}" for k, p in files.items()]
    c = summary.get("cache") or {}
    if c:
        lines.append(f"  cache {Path(summary.get('out_dir', '.')) / 'cache'}: "
                     f"{c.get('hits', 0)} hits, {c.get('misses', 0)} misses")
    return lines


_EPILOG = ("Every number is in SI units (rad/s, s, N, m). Examples:\n"
           "  rtverify simulate --controller pd --omega0 400 --tau-m 0.0025\n"
           "  rtverify limit --controller hinf --tau-m 0.0025\n"
           "  rtverify reproduce --out out")

_JSON_HELP = "print exactly one JSON object (SI units) instead of the summary"
_KIND_HELP = ("force controller of the paper: pd (PD with tame differentiator), hinf (H-inf "
              "mixed sensitivity), h2 (central H-inf at gamma = 1e3), designed at --omega0")
_FILE_HELP = ('JSON file {"A","B","C","D"} of any SISO force controller (input e_F in N, '
              "output v, SI units; e.g. the output of `rtverify design --json`) instead of "
              "--controller")
_DELTA_HELP = ("tame-differentiator pole of the PD (rad/s; inf = ideal PD; default 1e3 x "
               "omega0); only with --controller pd")
_OMEGA0_HELP = "design frequency omega0 (rad/s, in [1e-3, 1e7])"
_TAU_HELP = "drive time constant tau_m (s, in [1e-9, 10]); the paper's nominal value is 1/400"


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``rtverify`` command."""
    p = _Parser(prog="rtverify", formatter_class=argparse.RawDescriptionHelpFormatter,
                description="Verifier for robust force control of an RT robot: simulate, "
                            "design, certify and limit one case, or reproduce and refute the "
                            "paper's study.", epilog=_EPILOG)
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser,
                           metavar="command", help="one of the commands below; "
                                                   "`rtverify command --help` for its options")

    s = sub.add_parser("simulate", help="simulate the nonlinear hybrid closed loop (2 s) and "
                                        "print its status and RMS errors",
                       description="Simulate the nonlinear hybrid closed loop of the paper's "
                                   "task and print its status and RMS errors.")
    s.add_argument("--controller", choices=CONTROLLERS, default=None, help=_KIND_HELP)
    s.add_argument("--controller-file", default=None, metavar="PATH", help=_FILE_HELP)
    s.add_argument("--omega0", type=_positive("--omega0"), default=None,
                   help=_OMEGA0_HELP + ", with --controller")
    s.add_argument("--tau-m", required=True, type=_positive("--tau-m"), help=_TAU_HELP)
    s.add_argument("--delta", type=_positive("--delta", allow_inf=True), default=None,
                   help=_DELTA_HELP)
    s.add_argument("--t-end", type=_positive("--t-end"), default=2.0,
                   help="simulated horizon (s, default 2: two task periods)")
    s.add_argument("--dt", type=_positive("--dt"), default=None,
                   help="fixed RK4 step (s, default 2e-4); a coarser step is checked by "
                        "step doubling (see --step-check)")
    s.add_argument("--step-check", choices=("auto", "always", "never"), default="auto",
                   help="step-doubling accuracy check: halve the step until two successive "
                        "steps agree to 1e-3 (auto: only for a --dt coarser than the "
                        "default; default auto)")
    s.add_argument("--theta2", type=_finite("--theta2"), default=10.0,
                   help="inertia parameter theta2 of the rotational joint (kg m; default 10, "
                        "the paper's Table 1; 5 is m l / 2 of its formula (3))")
    s.add_argument("--json", action="store_true", help=_JSON_HELP)
    _condition_args(s)
    s.set_defaults(func=cmd_simulate)

    d = sub.add_parser("design", help="design a force controller and print its realisation",
                       description="Design the paper's PD, H-inf or H2 force controller at "
                                   "omega0 and print its per-axis realisation (A, B, C, D).")
    d.add_argument("--controller", required=True, choices=CONTROLLERS, help=_KIND_HELP)
    d.add_argument("--omega0", required=True, type=_positive("--omega0"), help=_OMEGA0_HELP)
    d.add_argument("--delta", type=_positive("--delta", allow_inf=True), default=None,
                   help="tame-differentiator pole of the PD (rad/s, finite; default 1e3 x "
                        "omega0); only with --controller pd")
    d.add_argument("--json", action="store_true", help=_JSON_HELP)
    d.set_defaults(func=cmd_design)

    c = sub.add_parser("certify", help="certified drive-lag margin tau_max, or the decided "
                                       "robust-stability answer for a controller file",
                       description="With --controller: the largest drive time constant "
                                   "tau_max the loop tolerates at its worst frozen "
                                   "configuration, certified in exact arithmetic. With "
                                   "--controller-file: certified / unstable / not_certified "
                                   "over a tau_m range and every configuration.")
    c.add_argument("--controller", choices=CONTROLLERS, default=None,
                   help=_KIND_HELP + " (with --omega0)")
    c.add_argument("--controller-file", default=None, metavar="PATH",
                   help=_FILE_HELP + "; decides certified / unstable / not_certified over the "
                                     "tau_m range and all configurations")
    c.add_argument("--tau-m-range", nargs=2, type=_positive("--tau-m-range"), default=None,
                   metavar=("LO", "HI"), help="drive time-constant range (s), default "
                                              "1/800 1/200 (with --controller-file)")
    c.add_argument("--omega0", type=_positive("--omega0"), default=None,
                   help=_OMEGA0_HELP + ", with --controller")
    c.add_argument("--delta", type=_positive("--delta", allow_inf=True), default=None,
                   help=_DELTA_HELP)
    c.add_argument("--json", action="store_true", help=_JSON_HELP)
    c.add_argument("--stiffness-range", nargs=2, type=_positive("--stiffness-range"),
                   default=None, metavar=("LO", "HI"),
                   help="true surface stiffness range K_e (N/m); the law keeps the nominal "
                        "1e6 N/m (kind: lag margin over K_e; file: decided answer)")
    c.add_argument("--sample-period", type=_positive("--sample-period"), default=None,
                   metavar="S", help="digital force controller at period T_s (s) with ZOH: "
                                     "sampled-data certificate over the tau_m range")
    c.add_argument("--delay-samples", type=_nonneg_int("--delay-samples", 1000), default=None,
                   metavar="D", help="computation delay (samples), with --sample-period")
    c.add_argument("--discretisation", choices=("tustin", "zoh"), default=None,
                   help="discretisation of the controller (default tustin, prewarped at "
                        "omega0 for --controller), with --sample-period")
    c.set_defaults(func=cmd_certify)

    lim = sub.add_parser("limit", help="largest stable omega0 at a drive time constant, by "
                                       "four routes; for a controller file, the largest "
                                       "certified tau_m",
                         description="Largest stable design frequency omega0 at a drive time "
                                     "constant tau_m: analytic (worst frozen configuration, "
                                     "certified), LMI (all configurations), Floquet "
                                     "(nonlinear periodic orbit) and simulated. Takes about a "
                                     "minute.")
    lim.add_argument("--controller", choices=CONTROLLERS, default=None, help=_KIND_HELP)
    lim.add_argument("--controller-file", default=None, metavar="PATH", help=_FILE_HELP)
    lim.add_argument("--tau-m", type=_positive("--tau-m"), default=None,
                     help=_TAU_HELP + "; with --controller")
    lim.add_argument("--delta", type=_positive("--delta", allow_inf=True), default=None,
                     help="tame-differentiator pole of the PD (rad/s; inf = ideal PD; default "
                          "1e3 x each omega0 tried); only with --controller pd")
    lim.add_argument("--json", action="store_true", help=_JSON_HELP)
    lim.set_defaults(func=cmd_limit)

    r = sub.add_parser("reproduce", help="reproduce the paper's study (figures, tables, PDF)",
                       description="Reproduce the paper's study: sweeps, certified margins, "
                                   "figures, LaTeX tables and (with latexmk) the PDF report, "
                                   "all under --out. The row cache lives in OUT/cache, so a "
                                   "re-run into the same directory only computes what changed.")
    r.add_argument("--out", default="out",
                   help="output directory (default: out); results/, figures/, report/, "
                        "cache/ and timings.json are written there")
    r.add_argument("--jobs", type=int, default=None,
                   help="local worker processes (>= 1; default: all cores)")
    r.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="dask.distributed scheduler address (e.g. tcp://host:8786); the "
                        "sweeps run on that cluster instead of local processes")
    r.add_argument("--json", action="store_true", help=_JSON_HELP)
    r.set_defaults(func=cmd_reproduce)

    f = sub.add_parser("refute", help="the certified attempt to refute the paper's conclusion",
                       description="Design, certify and simulate every registered candidate, "
                                   "rank the qualified ones and write the ranking CSVs, the "
                                   "LaTeX table and section and the figure under --out "
                                   "(cache in OUT/cache). Takes about 4 minutes cold on 2 "
                                   "cores, seconds from the cache.")
    f.add_argument("--out", default=None,
                   help="output directory (default: out/refute, or out/NAME with "
                        "--config; `reproduce --out out` then includes its section)")
    f.add_argument("--jobs", type=int, default=None,
                   help="worker processes for the certificates and simulations (>= 1; "
                        "default: all usable cores)")
    f.add_argument("--config", default=None, metavar="TOML",
                   help="run a realistic scenario instead (true stiffness range, sampled "
                        "control, sensor noise, drive limits), e.g. "
                        "experiments/configs/realistic.toml")
    f.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="with --config: dask.distributed scheduler address (e.g. "
                        "tcp://host:8786) for the simulations")
    f.add_argument("--json", action="store_true", help=_JSON_HELP)
    f.set_defaults(func=cmd_refute)
    return p


def _safe_streams() -> None:
    """Never crash on a non-UTF-8 terminal (LANG=C, PYTHONIOENCODING=ascii): characters the
    stream cannot encode (µ, τ, ≤ in summaries and messages) are written as escapes."""
    for stream in (sys.stdout, sys.stderr):
        enc = (getattr(stream, "encoding", None) or "").lower().replace("-", "")
        if enc not in ("utf8", "utf_8") and hasattr(stream, "reconfigure"):
            try:
                stream.reconfigure(errors="backslashreplace")
            except (ValueError, OSError):     # a closed or non-reconfigurable stream
                pass


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``rtverify`` command; returns the exit status."""
    _safe_streams()
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except UsageError as exc:
        sys.stderr.write(f"rtverify {args.command}: error: {exc}\n")
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
