"""Batched fixed-step simulation of the hybrid closed loop and the RMS metrics of paper Sec. 5."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from rtverify._validate import check_positive
from rtverify.controller import ForceController, as_force_controller
from rtverify.closedloop._kernel import pack_params
from rtverify.model import StudyParams, inverse_kinematics
from rtverify.simulate._integrator import HermiteStepper
from rtverify.simulate._kernel import run_batch
from rtverify.status import BOUNDED_STATUSES, Status

__all__ = ["Scenario", "SimulationOptions", "SimulationResult", "simulate", "initial_state"]


@dataclass(frozen=True)
class Scenario:
    """One closed-loop run: a force controller and a drive time constant.

    Parameters
    ----------
    controller : ForceController, control.StateSpace, control.TransferFunction or (A, B, C, D)
        The SISO force controller v = K(s) e_F (coerced to a ForceController at the edge).
    tau_m_s : float or None
        Drive time constant τ_m (s), > 0 (evaluation model); ``None`` simulates the design
        model (no drive lag, f = τ).
    label : str
        Free text carried into the result.
    """

    controller: ForceController
    tau_m_s: float | None = 1.0 / 400.0
    label: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "controller", as_force_controller(self.controller))
        if self.tau_m_s is not None:
            check_positive("tau_m_s", self.tau_m_s)


@dataclass(frozen=True)
class SimulationOptions:
    """Options of ``simulate`` (SI units).

    Parameters
    ----------
    t_end_s : float
        Simulated time (s), default 2.
    dt_s : float
        Nominal fixed step (s); the step actually used is t_end / ceil(t_end / dt).
        Default 2e-4 (RMS errors converged to ~1e-5 relative, see README).
    t_metric_start_s : float
        Start of the RMS window (s); the window is [t_metric_start, t_end]. Default 1.
    max_position_error_m : float
        A tangential position error beyond this marks the run diverged (unstable). 0.05.
    max_force_error_N : float
        A normal force error beyond this marks the run diverged. Default 1e4.
    record_stride : int or None
        Record the error signals every ``record_stride`` steps (None: no recording).
    """

    t_end_s: float = 2.0
    dt_s: float = 2.0e-4
    t_metric_start_s: float = 1.0
    max_position_error_m: float = 0.05
    max_force_error_N: float = 1.0e4
    record_stride: int | None = None

    def __post_init__(self) -> None:
        check_positive("t_end_s", self.t_end_s)
        check_positive("dt_s", self.dt_s)
        check_positive("max_position_error_m", self.max_position_error_m)
        check_positive("max_force_error_N", self.max_force_error_N)
        if not 0 <= self.t_metric_start_s < self.t_end_s:
            raise ValueError(f"`t_metric_start_s` must be in [0, t_end_s={self.t_end_s}), "
                             f"got {self.t_metric_start_s!r}")
        if self.dt_s > self.t_end_s:
            raise ValueError(f"`dt_s` must be <= t_end_s={self.t_end_s}, got {self.dt_s!r}")
        if self.record_stride is not None and (not isinstance(self.record_stride, int)
                                               or self.record_stride < 1):
            raise ValueError(f"`record_stride` must be a positive int or None, "
                             f"got {self.record_stride!r}")


@dataclass(frozen=True)
class SimulationResult:
    """Per-scenario outcome of a batch (arrays of shape (N,)).

    Attributes
    ----------
    scenarios : tuple of Scenario
    status : ndarray of str
        Per scenario a ``rtverify.status.Status`` value, as decided by :meth:`classify`:
        ``"stable"``, ``"contact_lost"``, ``"growing"`` or ``"diverged"``.
    diverged_at_s : ndarray
        Time of divergence (s), NaN if none.
    contact_lost : ndarray of bool
        Whether the penetration was ever ≤ 0 (contact lost at least once).
    rms_position_m, rms_force_N, rms_position_euclid_m : ndarray
        RMS over [t_metric_start, t_end] of the tangential position error, the normal force
        error and the Euclidean position error |x_d − x|; NaN for unstable runs.
    max_position_m, max_force_N : ndarray
        Max |error| over the same window; NaN for unstable runs.
    wall_s : float
        Wall-clock time of the whole batch (s).
    final_state : ndarray, shape (N, 6 + n)
        (q, q̇, f, z) at t_end (at divergence for unstable runs); z padded to the largest
        controller order n of the batch.
    trajectories : dict or None
        With ``record_stride``: ``t_s`` (n,), ``e_tangential_m``, ``e_force_N`` (n, N),
        ``x_m`` (n, N, 2).
    """

    scenarios: tuple
    status: np.ndarray
    diverged_at_s: np.ndarray
    contact_lost: np.ndarray
    rms_position_m: np.ndarray
    rms_force_N: np.ndarray
    rms_position_euclid_m: np.ndarray
    max_position_m: np.ndarray
    max_force_N: np.ndarray
    dt_s: float
    wall_s: float
    final_state: np.ndarray = field(default=None, repr=False)
    trajectories: dict | None = field(default=None, repr=False)

    @property
    def stable(self) -> np.ndarray:
        """Boolean array: status ``stable`` (bounded, contact kept, not growing)."""
        return self.status == Status.STABLE.value

    @property
    def bounded(self) -> np.ndarray:
        """Boolean array: the run stayed bounded over the horizon (its RMS values exist)."""
        return np.isin(self.status, [s.value for s in BOUNDED_STATUSES])

    def classify(self, *, floor_N: float = 1e-3, growth: float = 1.0) -> np.ndarray:
        """The instability rule: one status per scenario (``rtverify.status.Status`` values).

        ``diverged`` if the run diverged (non-finite state or an error beyond the thresholds
        of ``SimulationOptions``); else ``contact_lost`` if the penetration ever reached zero;
        else ``growing`` if the deviation from the 1-periodic steady state grows; else
        ``stable``. The growth test uses D(t) = |e_F(t) − e_F(t − 1 s)| over the last second of
        the recorded run: growing if max D over the second half of that second exceeds
        ``growth`` × max D over its first half and ``floor_N``. Without recorded trajectories
        (or with t_end < 2 s) no growth test is made.

        Parameters
        ----------
        floor_N : float
            Deviations below this (N) never count as growth.
        growth : float
            Growth factor that flags instability (default 1: any growth).

        Returns
        -------
        ndarray of str
        """
        alive = np.isnan(self.diverged_at_s)
        grow = np.zeros(alive.shape, dtype=bool)
        tr = self.trajectories
        if tr is not None and tr["t_s"][-1] >= 2.0 - 1e-9:
            t = tr["t_s"]
            e = tr["e_force_N"]
            t_end = t[-1]
            i1 = np.searchsorted(t, t_end - 1.0 - 1e-9)
            lag = np.searchsorted(t, t[i1] + 1.0 - 1e-9) - i1
            idx = np.arange(i1, t.size)
            idx = idx[idx - lag >= 0]
            with np.errstate(invalid="ignore"):
                D = np.abs(e[idx] - e[idx - lag])
                half = idx.size // 2
                d1 = np.max(D[:half], axis=0)
                d2 = np.max(D[half:], axis=0)
                grow = ((d2 > growth * d1) & (d2 > floor_N)) | ~np.isfinite(d2)
        out = np.where(alive, Status.STABLE.value, Status.DIVERGED.value).astype(object)
        out[alive & grow] = Status.GROWING.value
        out[alive & self.contact_lost] = Status.CONTACT_LOST.value
        return np.array(out, dtype=str)

    def row(self, i: int) -> dict:
        """Scenario ``i`` as a plain dict (JSON-ready floats, None for missing values)."""
        def f(x):
            x = float(x)
            return None if math.isnan(x) else x
        return {
            "label": self.scenarios[i].label,
            "stable": bool(self.stable[i]),
            "status": str(self.status[i]),
            "diverged_at_s": f(self.diverged_at_s[i]),
            "contact_lost": bool(self.contact_lost[i]),
            "rms_position_m": f(self.rms_position_m[i]),
            "rms_force_N": f(self.rms_force_N[i]),
            "rms_position_euclid_m": f(self.rms_position_euclid_m[i]),
            "max_position_m": f(self.max_position_m[i]),
            "max_force_N": f(self.max_force_N[i]),
        }


def initial_state(params: StudyParams) -> tuple[np.ndarray, np.ndarray]:
    """Initial joint state on the desired trajectory (paper Sec. 5).

    The end effector starts at ψ_d(0) with the penetration that gives the desired force
    (radius R_d − F_n/K_e) and the desired velocity ẋ_d(0).

    Returns
    -------
    q0, qd0 : ndarray, shape (2,)
    """
    env, task = params.environment, params.task
    psi0 = task.phase0_rad
    Rd = params.desired_radius_m
    nrm = np.array([math.cos(psi0), math.sin(psi0)])
    x0 = np.asarray(env.center_m) + (Rd - task.force_N / env.stiffness_N_per_m) * nrm
    xd0 = Rd * task.angular_rate_rad_s * np.array([-nrm[1], nrm[0]])
    q0 = inverse_kinematics(x0)
    r, phi = q0
    Jinv = np.array([[math.cos(phi), math.sin(phi)], [-math.sin(phi) / r, math.cos(phi) / r]])
    return q0, Jinv @ xd0


def _pad_controllers(ctrls: Sequence[ForceController]):
    n = max(c.order for c in ctrls)
    N = len(ctrls)
    A = np.zeros((N, n, n)); B = np.zeros((N, n)); C = np.zeros((N, n))
    D = np.array([c.D for c in ctrls]); Dd = np.array([c.D_dot for c in ctrls])
    for i, c in enumerate(ctrls):
        k = c.order
        A[i, :k, :k] = c.A; B[i, :k] = c.B; C[i, :k] = c.C
    return A, B, C, D, Dd


def simulate(scenarios: Sequence[Scenario], params: StudyParams | None = None,
             options: SimulationOptions | None = None) -> SimulationResult:
    """Simulate a batch of scenarios of the hybrid closed loop at once.

    The mechanical state (q, q̇) and the drive forces f are integrated with the classical
    fixed-step Runge–Kutta method of order 4; the LTI force-controller states are stepped
    exactly (matrix exponential) with a cubic-Hermite model of the force-error input, built
    from the exact force-error rate at the stage points (see ``_integrator``). The loop over
    scenarios and steps is compiled (numba) and runs the scenarios in parallel threads. A
    scenario stops at its last finite state when it diverges, so it cannot affect others.

    Parameters
    ----------
    scenarios : sequence of Scenario
        At least one.
    params : StudyParams, optional
        Robot, environment, task and trajectory gains (paper defaults).
    options : SimulationOptions, optional

    Returns
    -------
    SimulationResult
    """
    scenarios = tuple(scenarios)
    if not scenarios:
        raise ValueError("`scenarios` must contain at least one Scenario")
    for i, s in enumerate(scenarios):
        if not isinstance(s, Scenario):
            raise TypeError(f"`scenarios[{i}]` must be a Scenario, got {type(s).__name__}")
    params = StudyParams() if params is None else params
    if not isinstance(params, StudyParams):
        raise TypeError(f"`params` must be a StudyParams, got {type(params).__name__}")
    opt = SimulationOptions() if options is None else options
    wall0 = time.perf_counter()

    N = len(scenarios)
    n_steps = int(math.ceil(opt.t_end_s / opt.dt_s - 1e-9))
    h = opt.t_end_s / n_steps
    n_metric0 = int(math.ceil(opt.t_metric_start_s / h - 1e-9))

    A, B, C, D, Dd = _pad_controllers([s.controller for s in scenarios])
    full = HermiteStepper.build(A, B, h)
    half = HermiteStepper.build(A, B, h / 2)
    has_lag = np.array([s.tau_m_s is not None for s in scenarios])
    inv_tau = np.array([0.0 if s.tau_m_s is None else 1.0 / s.tau_m_s for s in scenarios])

    q0, qd0 = initial_state(params)
    y_init = np.zeros((N, 6))
    y_init[:, 0:2] = q0
    y_init[:, 2:4] = qd0
    stride = opt.record_stride or 0
    n_rec = n_steps // stride + 1 if stride else 1
    rec_et = np.full((n_rec, N), np.nan)
    rec_eF = np.full((n_rec, N), np.nan)
    rec_x = np.full((n_rec, N, 2), np.nan)
    metrics = np.zeros((N, 5))
    diverged_at = np.full(N, np.nan)
    contact_lost = np.zeros(N, dtype=np.bool_)
    final = np.zeros((N, 6 + A.shape[1]))
    run_batch(pack_params(params), n_steps, h, n_metric0, full.Phi, full.G, half.Phi, half.G,
              C, D, Dd, has_lag, inv_tau, y_init, opt.max_position_error_m,
              opt.max_force_error_N, stride, rec_et, rec_eF, rec_x,
              metrics, diverged_at, contact_lost, final)
    alive = np.isnan(diverged_at)
    acc = metrics[:, :3].T
    mx = metrics[:, 3:].T
    rec = None
    if stride:
        rec = {"t_s": np.arange(n_rec) * stride * h, "e_tangential_m": rec_et,
               "e_force_N": rec_eF, "x_m": rec_x}

    window = (n_steps - n_metric0) * h
    rms = np.sqrt(acc * h / window) if window > 0 else np.full((3, N), np.nan)
    nan = np.where(alive, 1.0, np.nan)
    res = SimulationResult(
        scenarios=scenarios,
        status=np.where(alive, Status.STABLE.value, Status.DIVERGED.value),
        diverged_at_s=diverged_at,
        contact_lost=contact_lost,
        rms_position_m=rms[0] * nan, rms_force_N=rms[1] * nan,
        rms_position_euclid_m=rms[2] * nan,
        max_position_m=mx[0] * nan, max_force_N=mx[1] * nan,
        dt_s=h, wall_s=time.perf_counter() - wall0,
        final_state=final, trajectories=rec,
    )
    object.__setattr__(res, "status", res.classify())
    return res
