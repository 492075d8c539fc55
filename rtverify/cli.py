"""The ``rtverify`` command (the CLI contract, docs/architecture.md).

Every command that computes numbers accepts ``--json`` and then prints exactly one JSON object
on stdout (SI units). Bad arguments exit with status 2 and a one-line message on stderr that
names the argument.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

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


def _nonnegative_int(name: str):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be an integer >= 0, got {text!r}") \
                from None
        if value < 0 or value > 1000:
            raise argparse.ArgumentTypeError(f"{name} must be in [0, 1000], got {text!r}")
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


def _force_controller(kind: str, omega0: float, delta):
    """The per-axis force controller of ``kind`` designed at ``omega0`` (rtverify.design)."""
    from rtverify.controller import pd_controller
    from rtverify.design import design_controller
    if kind == "pd" and delta is not None:     # any δ, including ∞ (the ideal PD)
        return pd_controller(omega0, delta), None
    result = design_controller(kind, omega0)
    return result.force_controller, result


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
    opts = {"t_end_s": args.t_end}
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
        "delta_rad_s": _io.finite_or_none(args.delta), "ideal_derivative": args.delta == math.inf,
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
    else:
        lines.append(f"  not stabilised ({status}); RMS force error of the bounded run "
                     f"{row['rms_force_N']:.4g} N")
    if not cond.is_default and status != "diverged":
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
    try:
        from rtverify.design import design_controller
    except ImportError:
        raise UsageError("argument command: 'design' is not yet available") from None
    import numpy as np
    options = {}
    if args.delta is not None:
        if args.controller != "pd":
            raise UsageError("argument --delta: only applies to --controller pd")
        if math.isinf(args.delta):
            raise UsageError("argument --delta: design needs a finite delta in (0, inf) rad/s "
                             "(inf, the ideal PD, has no proper realisation to print)")
        options["delta_rad_s"] = args.delta
    res = design_controller(args.controller, args.omega0, **options)
    K = res.controller
    payload = {
        "controller": args.controller, "omega0_rad_s": args.omega0, "order": int(res.order),
        "dimension": int(res.dimension), "rho": _io.finite_or_none(res.rho),
        "bandwidth_rad_s": _io.finite_or_none(res.bandwidth_rad_s),
        "achieved_norm": _io.finite_or_none(getattr(res, "achieved_norm", None)),
        "A": np.asarray(K.A).tolist(), "B": np.asarray(K.B).tolist(),
        "C": np.asarray(K.C).tolist(), "D": np.asarray(K.D).tolist(),
        "wall_s": _io.finite_or_none(getattr(res, "wall_s", None)),
    }
    lines = [f"{args.controller} design at omega0 = {args.omega0:g} rad/s: order {res.order} "
             f"per axis (dimension {res.dimension}), rho = {res.rho}, "
             f"bandwidth = {res.bandwidth_rad_s:.6g} rad/s"]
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
               "delta_rad_s": _io.finite_or_none(args.delta), "tau_max_s": _io.finite_or_none(res.tau_max_s),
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
    keys = ("omega0_max_analytic_rad_s", "omega0_max_lmi_rad_s", "omega0_max_simulated_rad_s",
            "omega0_max_floquet_rad_s")
    payload = {"controller": args.controller, "tau_m_s": args.tau_m,
               "delta_rad_s": _io.finite_or_none(args.delta),
               **{k: _io.finite_or_none(getattr(res, k, None)) for k in keys}}
    lines = [f"{args.controller} at tau_m = {args.tau_m:g} s:"] + [
        f"  {k} = {payload[k]}" for k in keys]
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
    report = payload.get("report") or {}
    lines = [f"reproduced the study into {payload['out_dir']} in {payload['total_s']:.1f} s "
             f"({payload['n_scenarios']} scenarios)",
             f"report: {report.get('status')}" + (f" ({report.get('message')})"
                                                  if report.get("message") else "")]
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
    _check_out_dir(args.out)
    summary = refute(args.out, jobs=args.jobs)
    payload = summary if isinstance(summary, dict) else {"out": str(args.out)}
    _emit(args, payload, [_io.dumps(payload, indent=2)])
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``rtverify`` command."""
    p = _Parser(prog="rtverify", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def _controller_args(sp):
        sp.add_argument("--controller", choices=CONTROLLERS, default=None,
                        help="force controller kind")
        sp.add_argument("--controller-file", default=None, metavar="PATH",
                        help='JSON {"A","B","C","D"} of any SISO force controller (e_F in N '
                             "-> v, SI units) instead of --controller")
        sp.add_argument("--json", action="store_true", help="print one JSON object")

    def common(sp, *, controller=True):
        if controller:
            sp.add_argument("--controller", required=True, choices=CONTROLLERS,
                            help="force controller kind")
        sp.add_argument("--json", action="store_true", help="print one JSON object")

    s = sub.add_parser("simulate", help="simulate the hybrid closed loop for 2 s")
    _controller_args(s)
    s.add_argument("--omega0", type=_positive("--omega0"), default=None,
                   help="design frequency (rad/s), with --controller")
    s.add_argument("--tau-m", required=True, type=_positive("--tau-m"),
                   help="drive time constant (s)")
    s.add_argument("--delta", type=_positive("--delta", allow_inf=True), default=None,
                   help="tame-differentiator pole of the PD (rad/s; inf = ideal PD)")
    s.add_argument("--t-end", type=_positive("--t-end"), default=2.0, help="horizon (s)")
    s.add_argument("--dt", type=_positive("--dt"), default=None, help="fixed step (s)")
    s.add_argument("--theta2", type=_finite("--theta2"), default=10.0,
                   help="theta2 (kg m), Table 1 value 10 by default")
    _condition_args(s)
    s.set_defaults(func=cmd_simulate)

    d = sub.add_parser("design", help="design a force controller")
    common(d)
    d.add_argument("--omega0", required=True, type=_positive("--omega0"))
    d.add_argument("--delta", type=_positive("--delta", allow_inf=True), default=None)
    d.set_defaults(func=cmd_design)

    c = sub.add_parser("certify", help="certified drive-lag margin tau_max, or the decided "
                                       "robust-stability answer for a controller file")
    c.add_argument("--controller", choices=CONTROLLERS, default=None,
                   help="force controller kind (with --omega0)")
    c.add_argument("--controller-file", default=None, metavar="PATH",
                   help='JSON {"A","B","C","D"} of any SISO force controller (e_F in N -> v, '
                        "SI units); decides certified / unstable / not_certified over the "
                        "tau_m range and all configurations")
    c.add_argument("--tau-m-range", nargs=2, type=_positive("--tau-m-range"), default=None,
                   metavar=("LO", "HI"), help="drive time-constant range (s), default "
                                              "1/800 1/200 (with --controller-file)")
    c.add_argument("--json", action="store_true", help="print one JSON object")
    c.add_argument("--omega0", type=_positive("--omega0"), default=None,
                   help="design frequency (rad/s), with --controller")
    c.add_argument("--delta", type=_positive("--delta", allow_inf=True), default=None,
                   help="tame-differentiator pole of the PD (rad/s)")
    c.add_argument("--stiffness-range", nargs=2, type=_positive("--stiffness-range"),
                   default=None, metavar=("LO", "HI"),
                   help="true surface stiffness range K_e (N/m); the law keeps the nominal "
                        "1e6 N/m (kind: lag margin over K_e; file: decided answer)")
    c.add_argument("--sample-period", type=_positive("--sample-period"), default=None,
                   metavar="S", help="digital force controller at period T_s (s) with ZOH: "
                                     "sampled-data certificate over the tau_m range")
    c.add_argument("--delay-samples", type=_nonnegative_int("--delay-samples"), default=None,
                   metavar="D", help="computation delay (samples), with --sample-period")
    c.add_argument("--discretisation", choices=("tustin", "zoh"), default=None,
                   help="discretisation of the controller (default tustin, prewarped at "
                        "omega0 for --controller), with --sample-period")
    c.set_defaults(func=cmd_certify)

    lim = sub.add_parser("limit", help="largest stable omega0 at a drive time constant; for "
                                       "a controller file, the largest certified tau_m")
    _controller_args(lim)
    lim.add_argument("--tau-m", type=_positive("--tau-m"), default=None,
                     help="drive time constant (s), with --controller")
    lim.add_argument("--delta", type=_positive("--delta", allow_inf=True), default=None)
    lim.set_defaults(func=cmd_limit)

    r = sub.add_parser("reproduce", help="reproduce the paper's study (figures, tables, PDF)")
    common(r, controller=False)
    r.add_argument("--out", default="out", help="output directory")
    r.add_argument("--jobs", type=int, default=None, help="worker processes (default: all cores)")
    r.add_argument("--scheduler", default=None, help="dask.distributed scheduler address")
    r.set_defaults(func=cmd_reproduce)

    f = sub.add_parser("refute", help="the certified attempt to refute the paper's conclusion")
    common(f, controller=False)
    f.add_argument("--out", default="out/refute", help="output directory")
    f.add_argument("--jobs", type=int, default=None)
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
