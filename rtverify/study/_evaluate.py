"""Evaluation of one chunk of scenarios: build the controllers, simulate them as one batch.

This module is what runs inside a worker (local process or Dask worker). It imports the
design package lazily, so the PD sweeps work before / without ``rtverify.design``.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass
from typing import Callable

from rtverify.controller import ForceController, pd_controller
from rtverify.model import RobotParams, StudyParams
from rtverify.simulate import Scenario, SimulationOptions, simulate
from rtverify.status import SIMULATION_STATUSES

__all__ = ["Chunk", "ControllerUnavailable", "default_controller_factory", "evaluate_chunk",
           "RESULT_COLUMNS", "design_available", "factory_salt", "SIMULATION_LOCK"]

#: Result columns of a row (besides the spec columns), in table order.
RESULT_COLUMNS = ("status", "stable", "diverged_at_s", "contact_lost", "controller_order",
                  "rms_position_m", "rms_force_N", "rms_position_euclid_m",
                  "max_position_m", "max_force_N", "note")

#: Serialises simulations started from different threads of one process (Dask threads, the
#: overlapped stages of ``reproduce``): numba's ``workqueue`` threading layer, the fallback
#: when neither OpenMP nor TBB is available, must not be entered concurrently.
SIMULATION_LOCK = threading.Lock()

#: Statuses of rows that are final and may be cached.
CACHEABLE = tuple(s.value for s in SIMULATION_STATUSES)


class ControllerUnavailable(RuntimeError):
    """The controller kind cannot be built in this environment (e.g. no design module)."""


def factory_salt(controller_factory, base_salt: str) -> str:
    """Cache salt for rows built by ``controller_factory`` (the default keeps ``base_salt``).

    A custom factory contributes its ``cache_token`` attribute (str) if it has one, else its
    qualified name, so rows built by different factories never share a cache key. Factories
    that build identical controllers may share a ``cache_token``.
    """
    if controller_factory is None or controller_factory is default_controller_factory:
        return base_salt
    token = getattr(controller_factory, "cache_token", None)
    if not isinstance(token, str):
        token = (f"{getattr(controller_factory, '__module__', '?')}."
                 f"{getattr(controller_factory, '__qualname__', repr(controller_factory))}")
    import hashlib
    return hashlib.sha256(f"{base_salt}\0factory={token}".encode()).hexdigest()


def design_available() -> bool:
    """Whether ``rtverify.design.design_controller`` can be imported."""
    try:
        from rtverify.design import design_controller  # noqa: F401
    except ImportError:
        return False
    return True


def default_controller_factory(kind: str, omega0_rad_s: float, options: dict) -> ForceController:
    """Build a force controller with ``rtverify.design`` (PD-only fallback without it).

    Parameters
    ----------
    kind : {"pd", "hinf", "h2"}
    omega0_rad_s : float
        Design frequency ω0 (rad/s).
    options : dict
        Keyword options of ``design_controller`` (e.g. ``delta_rad_s``, ``m1``, ``m3``).

    Returns
    -------
    ForceController

    Raises
    ------
    ControllerUnavailable
        ``kind`` is H∞ / H2 and ``rtverify.design`` is not importable.
    """
    try:
        from rtverify.design import design_controller
    except ImportError:
        design_controller = None
    if design_controller is not None:
        return design_controller(kind, omega0_rad_s, **options).force_controller
    if kind == "pd":
        unknown = set(options) - {"delta_rad_s"}
        if unknown:
            raise ValueError(f"unknown PD option(s) {sorted(unknown)}; expected `delta_rad_s`")
        return pd_controller(omega0_rad_s, float(options.get("delta_rad_s", math.inf)))
    raise ControllerUnavailable(f"controller {kind!r} needs rtverify.design, which is not "
                                "available")


@dataclass(frozen=True)
class Chunk:
    """Scenarios simulated together in one batch (they share ``batch_group``).

    Attributes
    ----------
    keys : tuple of str
        Cache keys, one per spec.
    specs : tuple of ScenarioSpec
    """

    keys: tuple
    specs: tuple


def _nan_row(status: str, note: str) -> dict:
    row = {c: math.nan for c in RESULT_COLUMNS}
    row.update(status=status, stable=False, contact_lost=False, controller_order=-1, note=note)
    return row


def evaluate_chunk(chunk: Chunk,
                   controller_factory: Callable[[str, float, dict], ForceController] | None = None,
                   ) -> list[dict]:
    """Simulate a chunk and return one result row per spec (same order).

    Parameters
    ----------
    chunk : Chunk
        All specs must share ``batch_group`` (θ2 and simulation options).
    controller_factory : callable, optional
        ``(kind, omega0_rad_s, options) -> ForceController``; default
        :func:`default_controller_factory`. Must be picklable for process/Dask executors.

    Returns
    -------
    list of dict
        Result columns (``RESULT_COLUMNS``) plus ``key``. Rows whose controller could not be
        built have status ``"unavailable"`` or ``"design_failed"``, rows the simulator
        refused ``"invalid"`` (the note says why); none of them is cached.
    """
    factory = default_controller_factory if controller_factory is None else controller_factory
    specs = chunk.specs
    groups = {s.batch_group for s in specs}
    if len(groups) != 1:
        raise ValueError("all specs of a chunk must share theta2 and the simulation options")
    rows: list[dict | None] = [None] * len(specs)
    built: dict = {}
    scenarios, where = [], []
    for i, s in enumerate(specs):
        ck = (s.controller, s.omega0_rad_s, s.options)
        if ck not in built:
            try:
                built[ck] = factory(s.controller, s.omega0_rad_s, dict(s.options))
            except ControllerUnavailable as exc:
                built[ck] = ("unavailable", str(exc))
            except Exception as exc:  # a failed design is a result, not a crash of the sweep
                built[ck] = ("design_failed", f"{type(exc).__name__}: {exc}")
        ctrl = built[ck]
        if isinstance(ctrl, tuple):
            rows[i] = _nan_row(*ctrl)
            continue
        try:
            scenarios.append(Scenario(ctrl, s.tau_m_s, s.label))
        except (ValueError, TypeError) as exc:
            rows[i] = _nan_row("invalid", f"{type(exc).__name__}: {exc}")
            continue
        where.append(i)
    if scenarios:
        s0 = specs[where[0]]
        try:
            params = StudyParams(robot=RobotParams(theta2_kg_m=s0.theta2_kg_m))
            opt = SimulationOptions(t_end_s=s0.t_end_s, dt_s=s0.dt_s,
                                    t_metric_start_s=s0.t_metric_start_s)
        except ValueError as exc:          # the whole chunk shares these: every row fails
            for i in where:
                rows[i] = _nan_row("invalid", f"{type(exc).__name__}: {exc}")
            scenarios = []
        results = []
        try:
            if scenarios:
                with SIMULATION_LOCK:
                    res = simulate(scenarios, params, opt)
                results = [(res, j) for j in range(len(scenarios))]
        except ValueError:
            # one refused scenario (e.g. a drive lag needing too many steps) must not abort
            # the others: simulate each alone (results are batch-independent, bit for bit)
            results = []
            for j, sc in enumerate(scenarios):
                try:
                    with SIMULATION_LOCK:
                        results.append((simulate([sc], params, opt), 0))
                except ValueError as exc:
                    results.append((f"{type(exc).__name__}: {exc}", None))
        for (res, j), i, sc in zip(results, where, scenarios):
            if j is None:
                rows[i] = _nan_row("invalid", res)
                continue
            rows[i] = {
                "status": str(res.status[j]), "stable": bool(res.stable[j]),
                "diverged_at_s": float(res.diverged_at_s[j]),
                "contact_lost": bool(res.contact_lost[j]),
                "controller_order": int(sc.controller.order),
                "rms_position_m": float(res.rms_position_m[j]),
                "rms_force_N": float(res.rms_force_N[j]),
                "rms_position_euclid_m": float(res.rms_position_euclid_m[j]),
                "max_position_m": float(res.max_position_m[j]),
                "max_force_N": float(res.max_force_N[j]), "note": "",
            }
    for k, row in zip(chunk.keys, rows):
        row["key"] = k
    return rows  # type: ignore[return-value]


