"""Sweeps of the study: declarative grids, content-addressed cache, executors, reproduction.

Public API
----------
ScenarioSpec
    One scenario (controller kind, ω0, τ_m, design options, θ2, simulation options).
load_config, parse_config, StudyConfig, SweepConfig, ControllerConfig, ConfigError
    TOML study configurations (``experiments/configs``) with validation.
run_sweep, plan_chunks, write_table
    Run specs through the cache and an executor; write result tables atomically.
RowCache
    The chunked, content-addressed row cache.
default_controller_factory, evaluate_chunk, Chunk, ControllerUnavailable
    What a worker runs.
time_response
    Recorded trajectories for Figs. 6-8.
check_claims
    The paper's claims (paper Sec. 5) against the computed results.

``reproduce`` (everything: sweeps, figures, tables, compiled report) is in
:mod:`rtverify.pipeline`, above this layer.
"""

from rtverify._io import atomic_write_bytes, atomic_write_text
from rtverify.study._cache import RowCache
from rtverify.study._config import (CONFIG_DIR, ConfigError, ControllerConfig, StudyConfig,
                                    SweepConfig, load_config, parse_config)
from rtverify.study._evaluate import (Chunk, ControllerUnavailable, default_controller_factory,
                                      design_available, evaluate_chunk)
from rtverify.study._spec import CONTROLLER_KINDS, ScenarioSpec, code_salt
from rtverify.study._sweep import plan_chunks, run_sweep, write_table

__all__ = [
    "ScenarioSpec", "CONTROLLER_KINDS", "code_salt",
    "load_config", "parse_config", "StudyConfig", "SweepConfig", "ControllerConfig",
    "ConfigError", "CONFIG_DIR",
    "run_sweep", "plan_chunks", "write_table", "RowCache", "atomic_write_bytes",
    "atomic_write_text",
    "default_controller_factory", "evaluate_chunk", "Chunk", "ControllerUnavailable",
    "design_available",
    "check_claims", "CLAIMS", "run_study", "certified_margins", "stability_limits",
    "time_response", "TimeResponse",
]


def __getattr__(name):
    if name in ("check_claims", "CLAIMS"):
        from rtverify.study import _claims
        return getattr(_claims, name)
    if name in ("run_study", "certified_margins", "stability_limits"):
        from rtverify.study import _study
        return getattr(_study, name)
    if name in ("time_response", "TimeResponse"):
        from rtverify.study import _timeresponse
        return getattr(_timeresponse, name)
    raise AttributeError(f"module 'rtverify.study' has no attribute {name!r}")
