"""Recorded time responses for Figs. 6-8 (cached as ``.npz`` by content address)."""

from __future__ import annotations

import hashlib
import io
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from rtverify.model import RobotParams, StudyParams
from rtverify.simulate import Scenario, SimulationOptions, simulate
from rtverify._io import atomic_write_bytes
from rtverify.study._evaluate import SIMULATION_LOCK, default_controller_factory, factory_salt
from rtverify.study._spec import ScenarioSpec, _canonical, code_salt

__all__ = ["TimeResponse", "time_response"]


@dataclass(frozen=True)
class TimeResponse:
    """Recorded signals of one scenario.

    Attributes
    ----------
    spec : ScenarioSpec
    status : str
        Simulation status (``rtverify.status.Status`` value).
    t_s : ndarray (n,)
        Sample times (s).
    e_tangential_m, e_force_N : ndarray (n,)
        Tangential position error t·(x_d − x) (m) and normal force error (N).
    x_m : ndarray (n, 2)
        End-effector position (m).
    psi_rad : ndarray (n,)
        Actual angle ψ = atan2(x2 − b, x1 − a) on the disk (rad).
    rms_position_m, rms_force_N : float
        RMS over the metric window (NaN if unstable).
    """

    spec: ScenarioSpec
    status: str
    t_s: np.ndarray
    e_tangential_m: np.ndarray
    e_force_N: np.ndarray
    x_m: np.ndarray
    psi_rad: np.ndarray
    rms_position_m: float
    rms_force_N: float


def _key(specs, stride, salt):
    payload = json.dumps({"salt": salt, "stride": stride,
                          "specs": [_canonical(s.identity()) for s in specs]}, sort_keys=True)
    return hashlib.sha256(payload.encode()).hexdigest()[:32]


def time_response(specs: Sequence[ScenarioSpec], *, record_stride: int = 10,
                  cache_dir: str | os.PathLike | None = None,
                  controller_factory: Callable | None = None) -> list[TimeResponse]:
    """Simulate specs (one batch per θ2 / options group) and record their signals.

    Parameters
    ----------
    specs : sequence of ScenarioSpec
        Must share θ2 and the simulation options.
    record_stride : int
        Keep every ``record_stride``-th integration step.
    cache_dir : path-like, optional
        Store / reuse the recording under ``cache_dir/traj/<key>.npz``.
    controller_factory : callable, optional
        As in :func:`rtverify.study.run_sweep`.

    Returns
    -------
    list of TimeResponse
        In the order of ``specs``; controllers that cannot be built are left out.
    """
    specs = list(specs)
    if len({s.batch_group for s in specs}) != 1:
        raise ValueError("time_response: all specs must share theta2 and simulation options")
    factory = default_controller_factory if controller_factory is None else controller_factory
    ok, ctrls = [], []
    for s in specs:
        try:
            ctrls.append(factory(s.controller, s.omega0_rad_s, dict(s.options)))
            ok.append(s)
        except Exception:  # unavailable / failed design: no trace for it
            continue
    if not ok:
        return []
    salt = factory_salt(controller_factory, code_salt())
    path = None
    data = None
    if cache_dir is not None:
        path = Path(cache_dir) / "traj" / f"{_key(ok, record_stride, salt)}.npz"
        if path.is_file():
            try:
                with np.load(path, allow_pickle=False) as z:
                    data = {k: z[k] for k in z.files}
            except (OSError, ValueError):
                data = None
    if data is None:
        s0 = ok[0]
        params = StudyParams(robot=RobotParams(theta2_kg_m=s0.theta2_kg_m))
        opt = SimulationOptions(t_end_s=s0.t_end_s, dt_s=s0.dt_s,
                                t_metric_start_s=s0.t_metric_start_s,
                                record_stride=record_stride)
        with SIMULATION_LOCK:
            res = simulate([Scenario(c, s.tau_m_s, s.label) for c, s in zip(ctrls, ok)],
                           params, opt)
        tr = res.trajectories
        data = {"t_s": tr["t_s"], "e_tangential_m": tr["e_tangential_m"],
                "e_force_N": tr["e_force_N"], "x_m": tr["x_m"],
                "status": np.array(res.status, dtype="U16"),
                "rms_position_m": res.rms_position_m, "rms_force_N": res.rms_force_N}
        if path is not None:
            buf = io.BytesIO()
            np.savez(buf, **data)
            atomic_write_bytes(path, buf.getvalue())
    center = np.asarray(StudyParams().environment.center_m)
    out = []
    for j, s in enumerate(ok):
        x = data["x_m"][:, j, :]
        psi = np.arctan2(x[:, 1] - center[1], x[:, 0] - center[0])
        out.append(TimeResponse(spec=s, status=str(data["status"][j]), t_s=data["t_s"],
                                e_tangential_m=data["e_tangential_m"][:, j],
                                e_force_N=data["e_force_N"][:, j], x_m=x, psi_rad=psi,
                                rms_position_m=float(data["rms_position_m"][j]),
                                rms_force_N=float(data["rms_force_N"][j])))
    return out
