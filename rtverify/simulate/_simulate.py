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
from rtverify.model import EvaluationConditions, StudyParams, inverse_kinematics
from rtverify.simulate._discrete import discretise
from rtverify.simulate._integrator import HermiteStepper
from rtverify.simulate._kernel import run_batch
from rtverify.simulate._kernel_paper import run_batch_paper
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
    conditions : EvaluationConditions
        True stiffness, sampled-data control, sensor noise and drive limits of this run
        (default: none, the paper's evaluation model).
    """

    controller: ForceController
    tau_m_s: float | None = 1.0 / 400.0
    label: str = ""
    conditions: EvaluationConditions = field(default_factory=EvaluationConditions)

    def __post_init__(self) -> None:
        object.__setattr__(self, "controller", as_force_controller(self.controller))
        if self.tau_m_s is not None:
            check_positive("tau_m_s", self.tau_m_s)
        if not isinstance(self.conditions, EvaluationConditions):
            raise TypeError(f"`conditions` must be an EvaluationConditions, got "
                            f"{type(self.conditions).__name__}")


#: Step of ``SimulationOptions`` by default (s); the step-doubling check ``"auto"`` applies
#: above it.
DEFAULT_DT_S = 2.0e-4
#: Values of ``SimulationOptions.step_check``.
STEP_CHECKS = ("auto", "always", "never")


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
    settle_N : float
        Growth-test floor (N): a deviation from periodicity at or below this counts as
        settled, never as growth (see ``SimulationResult.classify``). Default 1e-3.
    refine_divergence : bool
        Re-run a diverged scenario at a quarter of the step and report that run instead;
        ``diverged`` then means it diverged at both steps (default True).
    step_check : {"auto", "always", "never"}
        Step-doubling accuracy check (see :func:`simulate`). ``"auto"`` (default) checks
        only when ``dt_s`` is coarser than the default step 2e-4 s, whose accuracy the
        convergence evidence in the README documents: the results at the default step or
        finer are unchanged by it.
    step_rtol : float
        Relative agreement of the RMS force and position errors between a run and the run at
        half its step that the check accepts, in (0, 0.1]. Default 1e-3.
    """

    t_end_s: float = 2.0
    dt_s: float = DEFAULT_DT_S
    t_metric_start_s: float = 1.0
    max_position_error_m: float = 0.05
    max_force_error_N: float = 1.0e4
    record_stride: int | None = None
    settle_N: float = 1.0e-3
    refine_divergence: bool = True
    step_check: str = "auto"
    step_rtol: float = 1.0e-3

    def __post_init__(self) -> None:
        if self.step_check not in STEP_CHECKS:
            raise ValueError(f"`step_check` must be one of {', '.join(STEP_CHECKS)}, "
                             f"got {self.step_check!r}")
        if not (isinstance(self.step_rtol, (int, float)) and 0 < self.step_rtol <= 0.1):
            raise ValueError(f"`step_rtol` must be in (0, 0.1], got {self.step_rtol!r}")
        check_positive("t_end_s", self.t_end_s)
        check_positive("dt_s", self.dt_s)
        check_positive("max_position_error_m", self.max_position_error_m)
        check_positive("max_force_error_N", self.max_force_error_N)
        check_positive("settle_N", self.settle_N)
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
        ``x_m`` (n, N, 2), ``drive_command`` (n, N, 2) (commanded τ after the limit, N and
        N·m) and ``e_force_measured_N`` (n, N) (the force error the controller reads, with
        the sensor noise). ``t_s`` is (n, N), NaN-padded, when the scenarios run on
        different step grids (sampled or noisy ones).
    deviation_N : ndarray, shape (N, n_periods)
        deviation_N[i, j] = max over the task period (jP, (j+1)P] of
        D(t) = |e_F(t) − e_F(t − P)| (N); NaN where not simulated (column 0 is always NaN:
        D needs one period of history). May extend one period beyond t_end (see
        :meth:`classify`).
    period_s : float
        Task period P = 2π/ψ̇_d (s).
    extension_diverged : ndarray of bool
        The run diverged in the period simulated beyond t_end for the growth test.
    late_deviation_N : ndarray
        max D over the last half period of the horizon (N), the settling test.
    settle_N : float
        Growth-test floor of the options (N).
    t_end_s : float
        Horizon (s).
    refined : ndarray of bool
        The scenario diverged at its step and its reported result is the re-run at a
        quarter of that step (``dt_used_s``).
    dt_used_s : ndarray
        Step actually used per scenario (s): ``dt_s`` or ``dt_s``/m for a fast drive lag
        (for sampled or noisy scenarios: the step aligned to their sampling instants).
    rms_drive_command : ndarray, shape (N, 2)
        RMS over the metric window of the commanded drive values (F in N, M in N·m), after
        the drive limit; NaN for diverged runs.
    rms_noise_drive_command : ndarray, shape (N, 2)
        For a noisy scenario, RMS over the metric window of τ − τ_twin, the difference from
        the same run without noise (same conditions otherwise): the drive command the noise
        causes (N, N·m). NaN without noise or when either run diverged.
    saturated_samples : ndarray of int, shape (N, 2)
        Per drive, the number of grid points t_k = k·``dt_used_s`` in [0, horizon] at which
        the commanded value exceeded the drive limit (0 without a limit).
    twin_diverged_at_s : ndarray
        Divergence time of the noise-free twin of a noisy scenario (s), NaN otherwise. A
        noisy scenario's growth test (``deviation_N``, ``late_deviation_N``,
        ``extension_diverged``) is that of its twin: the noise is an exogenous input and
        would mask the period-to-period comparison.
    t_horizon_s : ndarray
        Simulated horizon per scenario (s): ``t_end_s``, or up to one step more when the
        step is aligned to sampling instants.
    step_change : ndarray
        With the step-doubling check: the largest relative change of the RMS force and
        position errors between the reported run and the run at half its step; NaN when not
        checked (or when the reported run diverged).
    step_converged : ndarray of bool
        False where the step-doubling check found no pair of steps that agree before the
        step limit (status ``not_converged``, no RMS values).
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
    deviation_N: np.ndarray = field(default=None, repr=False)
    period_s: float = 1.0
    extension_diverged: np.ndarray = field(default=None, repr=False)
    late_deviation_N: np.ndarray = field(default=None, repr=False)
    settle_N: float = 1.0e-3
    t_end_s: float = 2.0
    refined: np.ndarray = field(default=None, repr=False)
    dt_used_s: np.ndarray = field(default=None, repr=False)
    rms_drive_command: np.ndarray = field(default=None, repr=False)
    rms_noise_drive_command: np.ndarray = field(default=None, repr=False)
    saturated_samples: np.ndarray = field(default=None, repr=False)
    twin_diverged_at_s: np.ndarray = field(default=None, repr=False)
    t_horizon_s: np.ndarray = field(default=None, repr=False)
    step_change: np.ndarray = field(default=None, repr=False)
    step_converged: np.ndarray = field(default=None, repr=False)

    @property
    def stable(self) -> np.ndarray:
        """Boolean array: status ``stable`` (bounded, contact kept, not growing)."""
        return self.status == Status.STABLE.value

    @property
    def bounded(self) -> np.ndarray:
        """Boolean array: the run stayed bounded over the horizon (its RMS values exist)."""
        return np.isin(self.status, [s.value for s in BOUNDED_STATUSES])

    def classify(self, *, growth: float = 1.0) -> np.ndarray:
        """The instability rule: one ``rtverify.status.Status`` value per scenario.

        * ``diverged``: non-finite state or an error beyond the thresholds of
          ``SimulationOptions``, at the step and again at a quarter of it;
        * ``contact_lost``: bounded, but the penetration reached zero in [0, t_end];
        * ``growing``: the deviation from the 1-periodic steady state grows from one whole
          task period to the next;
        * ``stable``: otherwise.

        Growth test. The steady state of the loop is P-periodic (P = 2π/ψ̇_d, 1 s), and
        the loop is periodically time-varying, so only whole periods compare like with like:
        with d_j = max over (jP, (j+1)P] of |e_F(t) − e_F(t − P)|, the run grows if
        d_J > ``growth`` · d_{J−1} and d_J > ``settle_N``, J the last whole period. A stable
        orbit's d_j shrinks like its largest Floquet multiplier, |μ|^j; an unstable one grows
        like |μ|^j. d_j needs period j − 1 as history, so two values need three periods.
        With t_end ≥ 3P the last two whole periods of the run are used. With
        2P ≤ t_end < 3P (the default t_end = 2 s) only d_1 exists inside the horizon, and it
        also holds the start-up transient (D at t ∈ (P, 2P] looks back into (0, P]). A run
        whose D stays ≤ ``settle_N`` over the last half period of the horizon (looking back
        at (P/2, P], after the start-up transient) has settled onto the periodic orbit and
        is not tested further; any other bounded run in contact is simulated one period
        beyond t_end (metrics, contact and final state still refer to [0, t_end]) and d_2
        is compared with d_1; diverging in that period counts as growing. Limitation: a
        growing mode whose deviation is still below ``settle_N`` at t_end is not seen. With t_end < 2P no
        growth test is possible and bounded runs in contact are reported ``stable``.

        Parameters
        ----------
        growth : float
            Factor of per-period growth that flags instability, > 0 (default 1).

        Returns
        -------
        ndarray of str
        """
        growth = check_positive("growth", growth)
        N = len(self.scenarios)
        alive = np.isnan(self.diverged_at_s)
        grow = np.zeros(N, dtype=bool)
        dev = self.deviation_N
        if dev is not None:
            P = self.period_s
            j_last = int(math.floor(self.t_end_s / P + 1e-9)) - 1   # last whole period
            if j_last >= 2:
                d0, d1 = dev[:, j_last - 1], dev[:, j_last]
                grow = (d1 > growth * d0) & (d1 > self.settle_N)
            elif j_last == 1:
                d0 = dev[:, 1]
                d1 = dev[:, 2] if dev.shape[1] > 2 else np.full(N, np.nan)
                with np.errstate(invalid="ignore"):
                    grow = (d1 > growth * d0) & (d1 > self.settle_N)
                grow |= self.extension_diverged
        if self.twin_diverged_at_s is not None:   # the noise-free twin of a noisy run diverged
            grow |= ~np.isnan(self.twin_diverged_at_s)
        out = np.where(alive, Status.STABLE.value, Status.DIVERGED.value).astype(object)
        out[alive & grow] = Status.GROWING.value
        out[alive & self.contact_lost] = Status.CONTACT_LOST.value
        if self.step_converged is not None:
            out[~self.step_converged] = Status.NOT_CONVERGED.value
        return np.array(out, dtype=str)

    def row(self, i: int) -> dict:
        """Scenario ``i`` as a plain dict (JSON-ready floats, None for missing values)."""
        def f(x):
            x = float(x)
            return None if math.isnan(x) else x
        out = {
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
        cond = self.scenarios[i].conditions
        if not cond.is_default:   # the paper's rows keep their keys
            out["conditions"] = cond.as_dict()
            out.update(self.condition_row(i))
        return out

    def condition_row(self, i: int) -> dict:
        """Drive-command and saturation results of scenario ``i`` (JSON-ready)."""
        def f(x):
            x = float(x)
            return None if math.isnan(x) else x
        return {
            "rms_drive_command": [f(x) for x in self.rms_drive_command[i]],
            "rms_noise_drive_command": [f(x) for x in self.rms_noise_drive_command[i]],
            "saturated_samples": [int(x) for x in self.saturated_samples[i]],
            "dt_used_s": float(self.dt_used_s[i]),
        }


def initial_state(params: StudyParams, stiffness_N_per_m: float | None = None
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Initial joint state on the desired trajectory (paper Sec. 5).

    The end effector starts at ψ_d(0) with the penetration that gives the desired force
    (radius R_d − F_n/K_e) and the desired velocity ẋ_d(0).

    Parameters
    ----------
    params : StudyParams
    stiffness_N_per_m : float, optional
        True stiffness K_e of the surface (N/m); default the nominal
        ``params.environment.stiffness_N_per_m``.

    Returns
    -------
    q0, qd0 : ndarray, shape (2,)
    """
    env, task = params.environment, params.task
    ke = env.stiffness_N_per_m if stiffness_N_per_m is None else stiffness_N_per_m
    psi0 = task.phase0_rad
    Rd = params.desired_radius_m
    nrm = np.array([math.cos(psi0), math.sin(psi0)])
    x0 = np.asarray(env.center_m) + (Rd - task.force_N / ke) * nrm
    xd0 = Rd * task.angular_rate_rad_s * np.array([-nrm[1], nrm[0]])
    q0 = inverse_kinematics(x0)
    r, phi = q0
    Jinv = np.array([[math.cos(phi), math.sin(phi)], [-math.sin(phi) / r, math.cos(phi) / r]])
    return q0, Jinv @ xd0


#: A realisation whose feedthrough exceeds its DC gain by more than this is simulated in
#: the rate-input form (see ``_controller_arrays``).
RATE_FORM_RATIO = 1.0e6
#: Largest controller coefficient the simulation accepts (products must stay finite).
MAX_COEFFICIENT = 1.0e150


def _rate_form(c: ForceController):
    """(A, B', C, D', z0-gain) of the rate-input form of c, or None to keep (A, B, C, D).

    With w = z + A⁻¹B e the controller reads ẇ = A w + (A⁻¹B) ė, v = C w + K(0) e + D_ė ė,
    K(0) = D − C A⁻¹ B, w(0) = A⁻¹B e(0): the same input-output map, stepped exactly under
    the same Hermite model (ė is the derivative of the cubic). When the feedthrough D is
    much larger than K(0) (a tame differentiator with δ ≫ ω0: D = k_p + k_d δ) the original
    output D e + C z cancels catastrophically, while C w + K(0) e does not.
    """
    k = c.order
    if k == 0:
        return None
    A = np.asarray(c.A, float); B = np.asarray(c.B, float)
    C = np.asarray(c.C, float); D = float(c.D)
    if np.linalg.cond(A) > 1e12:
        return None
    AiB = np.linalg.solve(A, B)
    K0 = D - float(C @ AiB)
    if not abs(D) > RATE_FORM_RATIO * abs(K0):
        return None
    return A, AiB, C, K0, AiB


def _controller_arrays(ctrls: Sequence[ForceController], h: float):
    """Propagators and output maps, each controller at its own order, then padded.

    The exact propagators of a controller are computed from its own (A, B) only, and the
    padding (identity block of Φ, zero rows of G, zero C and zero initial gain) makes every
    padded operation of the kernel an exact no-op (x + 0·0 = x), so a scenario's arithmetic
    does not depend on the other controllers of its batch.
    """
    n = max(c.order for c in ctrls)
    N = len(ctrls)
    C = np.zeros((N, n)); Z0 = np.zeros((N, n))
    D = np.array([c.D for c in ctrls], dtype=float)
    Dd = np.array([c.D_dot for c in ctrls], dtype=float)
    rate = np.zeros(N, dtype=np.bool_)
    Phi_f = np.zeros((N, n, n)); G_f = np.zeros((N, 4, n))
    Phi_h = np.zeros((N, n, n)); G_h = np.zeros((N, 4, n))
    cache: dict = {}
    for i, c in enumerate(ctrls):
        k = c.order
        key = id(c)
        if key not in cache:
            big = max([abs(float(c.D)), abs(float(c.D_dot))]
                      + [float(np.max(np.abs(x))) for x in (c.A, c.B, c.C) if np.size(x)])
            if not big <= MAX_COEFFICIENT:
                raise ValueError(f"controller of scenario {i}: a coefficient of magnitude "
                                 f"{big:.3g} exceeds {MAX_COEFFICIENT:.0e}, beyond what the "
                                 "double-precision simulation can evaluate (for a PD, use the "
                                 "ideal derivative delta_rad_s=inf)")
            rf = _rate_form(c)
            if rf is None:
                A, B, Ck, Dk, z0 = (np.asarray(c.A, float), np.asarray(c.B, float),
                                    np.asarray(c.C, float), float(c.D), np.zeros(k))
            else:
                A, B, Ck, Dk, z0 = rf
            A = A.reshape(1, k, k); B = B.reshape(1, k)
            cache[key] = (HermiteStepper.build(A, B, h), HermiteStepper.build(A, B, h / 2),
                          Ck, Dk, z0, rf is not None)
        full, half, Ck, Dk, z0, is_rate = cache[key]
        C[i, :k] = Ck
        D[i] = Dk
        Z0[i, :k] = z0
        rate[i] = is_rate
        for Phi, G, st in ((Phi_f, G_f, full), (Phi_h, G_h, half)):
            Phi[i] = np.eye(n)
            Phi[i, :k, :k] = st.Phi[0]
            G[i, :, :k] = st.G[0]
    return Phi_f, G_f, Phi_h, G_h, C, D, Dd, rate, Z0


def _noise_sequence(cond: EvaluationConditions, n_samples: int) -> np.ndarray:
    """The first ``n_samples`` held noise samples (n_samples, 2) of ``cond`` (N).

    Drawn from numpy's PCG64 generator seeded with ``cond.seed`` only, row by row, so a
    longer sequence starts with the shorter one and the noise of a scenario does not depend
    on its batch."""
    rng = np.random.Generator(np.random.PCG64(cond.seed))
    return cond.noise_std_N * rng.standard_normal((n_samples, 2))


def _ratio(T: float, h: float) -> int:
    """T / h as an int (T is a multiple of h by construction)."""
    return max(1, int(round(T / h)))


def _condition_arrays(scenarios, params, h, n_steps, n_ext, n_ctrl):
    """Per-scenario parameter rows, initial states and the arrays of the conditions."""
    N = len(scenarios)
    P = np.empty((N, 14))
    y_init = np.zeros((N, 6))
    mode = np.zeros(N, dtype=np.int64)
    m_s = np.ones(N, dtype=np.int64)
    delay = np.zeros(N, dtype=np.int64)
    Ad = np.zeros((N, n_ctrl, n_ctrl)); Bd = np.zeros((N, n_ctrl)); Cd = np.zeros((N, n_ctrl))
    Ddisc = np.zeros(N); Dback = np.zeros(N)
    m_n = np.zeros(N, dtype=np.int64)
    limits = np.zeros((N, 3))
    noises = {}
    states: dict = {}
    cache: dict = {}
    for i, sc in enumerate(scenarios):
        c = sc.conditions
        ke = c.true_stiffness(params.environment.stiffness_N_per_m)
        P[i] = pack_params(params, ke)
        if ke not in states:
            states[ke] = initial_state(params, ke)
        y_init[i, 0:2], y_init[i, 2:4] = states[ke]
        if c.sampled:
            mode[i] = 2 if c.sample_whole_law else 1
            m_s[i] = _ratio(c.sample_period_s, h)
            delay[i] = c.delay_samples
            key = (id(sc.controller), c.sample_period_s, c.discretisation, c.prewarp_rad_s)
            if key not in cache:
                cache[key] = discretise(sc.controller, c.sample_period_s, c.discretisation,
                                        c.prewarp_rad_s)
            dc = cache[key]
            k = sc.controller.order
            Ad[i, :k, :k] = dc.Ad; Bd[i, :k] = dc.Bd; Cd[i, :k] = dc.Cd
            Ddisc[i] = dc.Dd; Dback[i] = dc.D_back
        if c.noisy:
            m_n[i] = _ratio(c.noise_period_s, h)
            n_noise = (n_steps + n_ext) // m_n[i] + 2
            noises[i] = _noise_sequence(c, n_noise)
        if c.torque_limit is not None:
            limits[i] = (1.0, *c.torque_limit)
    n_noise = max([len(w) for w in noises.values()], default=1)
    noise = np.zeros((N, n_noise, 2))
    for i, w in noises.items():
        noise[i, :len(w)] = w
    return P, y_init, mode, m_s, delay, Ad, Bd, Cd, Ddisc, Dback, noise, m_n, limits


def _twin_groups(m_n, *arrays) -> tuple[np.ndarray, np.ndarray]:
    """(twin_group, twin_rep) of the kernel: the noisy scenarios whose per-scenario inputs
    ``arrays`` are byte-identical (they differ only in the noise) share one noise-free twin.

    twin_group[i] is the group of scenario i (−1: not noisy, or alone in its group) and
    twin_rep[g] the first scenario of group g.
    """
    N = len(m_n)
    groups: dict = {}
    for i in np.flatnonzero(np.asarray(m_n) > 0):
        key = b"".join(np.ascontiguousarray(a[i]).tobytes() for a in arrays)
        groups.setdefault(key, []).append(int(i))
    twin_group = np.full(N, -1, dtype=np.int64)
    reps = []
    for members in groups.values():
        if len(members) > 1:
            twin_group[members] = len(reps)
            reps.append(members[0])
    return twin_group, np.array(reps, dtype=np.int64)


def _run(scenarios, params, opt, h, n_steps, stride):
    """One kernel call for the batch at step h (s); returns the raw output arrays."""
    N = len(scenarios)
    P_task = params.task.angular_rate_rad_s
    period = 2.0 * math.pi / abs(P_task) if P_task != 0 else 1.0
    q = period / h
    n_metric0 = int(math.ceil(opt.t_metric_start_s / h - 1e-9))
    j_last = int(math.floor(opt.t_end_s / period + 1e-9)) - 1
    n_ext = int(math.ceil(period / h - 1e-9)) if j_last == 1 else 0
    n_per = int(math.ceil((n_steps + n_ext) / q - 1e-9)) + 1
    Phi_f, G_f, Phi_h, G_h, C, D, Dd, rate, Z0 = _controller_arrays(
        [s.controller for s in scenarios], h)
    has_lag = np.array([s.tau_m_s is not None for s in scenarios])
    inv_tau = np.array([0.0 if s.tau_m_s is None else 1.0 / s.tau_m_s for s in scenarios])
    (P, y_init, mode, m_s, delay, Ad, Bd, Cd, Ddisc, Dback, noise, m_n,
     limits) = _condition_arrays(scenarios, params, h, n_steps, n_ext, C.shape[1])
    n_rec = n_steps // stride + 1 if stride else 1
    out = {
        "rec_et": np.full((n_rec, N), np.nan), "rec_eF": np.full((n_rec, N), np.nan),
        "rec_x": np.full((n_rec, N, 2), np.nan), "rec_tau": np.full((n_rec, N, 2), np.nan),
        "rec_eFm": np.full((n_rec, N), np.nan),
        "metrics": np.zeros((N, 7)),
        "diverged_at": np.full(N, np.nan), "contact_lost": np.zeros(N, dtype=np.bool_),
        "final": np.zeros((N, 6 + C.shape[1])), "deviation": np.full((N, n_per), np.nan),
        "ext_diverged": np.zeros(N, dtype=np.bool_), "late_dev": np.full(N, np.nan),
        "sat_count": np.zeros((N, 2), dtype=np.int64), "noise_acc": np.zeros((N, 2)),
        "twin_diverged_at": np.full(N, np.nan),
    }
    if all(s.conditions.is_default for s in scenarios):   # the paper's model: its own kernel
        run_batch_paper(P[0], n_steps, n_ext, h, n_metric0, q, Phi_f, G_f, Phi_h, G_h, C, D,
                        Dd, has_lag, inv_tau, rate, Z0, y_init, opt.max_position_error_m,
                        opt.max_force_error_N, opt.settle_N, stride, out["rec_et"],
                        out["rec_eF"], out["rec_x"], out["rec_tau"], out["metrics"],
                        out["diverged_at"], out["contact_lost"], out["final"],
                        out["deviation"], out["late_dev"], out["ext_diverged"])
        out["rec_eFm"][:] = out["rec_eF"]
        out["period"] = period
        out["n_metric0"] = n_metric0
        return out
    run_batch(P, n_steps, n_ext, h, n_metric0, q, Phi_f, G_f, Phi_h, G_h,
              C, D, Dd, has_lag, inv_tau, rate, Z0, y_init, opt.max_position_error_m,
              opt.max_force_error_N, opt.settle_N, stride, out["rec_et"], out["rec_eF"],
              out["rec_x"], out["rec_tau"], out["rec_eFm"], out["metrics"], out["diverged_at"],
              out["contact_lost"], out["final"], out["deviation"], out["late_dev"],
              out["ext_diverged"], mode, m_s, delay, Ad, Bd, Cd, Ddisc, Dback, noise, m_n,
              limits, out["sat_count"], out["noise_acc"], out["twin_diverged_at"],
              *_twin_groups(m_n, P, Phi_f, G_f, Phi_h, G_h, C, D, Dd, has_lag, inv_tau, rate,
                            Z0, y_init, mode, m_s, delay, Ad, Bd, Cd, Ddisc, Dback, limits))
    out["period"] = period
    out["n_metric0"] = n_metric0
    return out


#: Refinement factor of the divergence check (the step is divided by it).
REFINE_FACTOR = 4
#: Stated step bound for the drive lag: h ≤ LAG_STEP_BOUND · τ_m. Classical RK4 is stable on
#: the negative real axis for h·λ ≤ 2.785; the bound keeps the drive pole λ = −1/τ_m inside
#: with a 28 % margin (the paper's τ_m ≥ 1/800 s at the default step gives h/τ_m ≤ 1.6).
LAG_STEP_BOUND = 2.0
#: Largest number of steps of one scenario that ``simulate`` accepts (≈ 2 min of compute).
MAX_STEPS = 50_000_000


def _step_factor(h: float, tau_m_s: float | None) -> int:
    """Integer m ≥ 1 such that h/m ≤ LAG_STEP_BOUND · τ_m."""
    if tau_m_s is None:
        return 1
    return max(1, int(math.ceil(h / (LAG_STEP_BOUND * tau_m_s) - 1e-9)))


def _base_grid(opt: SimulationOptions, cond: EvaluationConditions) -> tuple[float, int]:
    """(h, n_steps) of a scenario before the drive-lag factor.

    Without sampling or noise: h = t_end / ceil(t_end / dt). Otherwise the steps are
    aligned to the sampling (or noise) instants: h = T / ceil(T / dt), T the noise hold
    period when noisy (it divides T_s), else T_s, and n_steps = ceil(t_end / h), so the
    horizon n_steps·h ends at most one step after t_end."""
    if not (cond.sampled or cond.noisy):
        n = int(math.ceil(opt.t_end_s / opt.dt_s - 1e-9))
        return opt.t_end_s / n, n
    T = cond.noise_period_s if cond.noisy else cond.sample_period_s
    if T > opt.t_end_s:
        name = "noise_sample_period_s" if cond.noisy else "sample_period_s"
        raise ValueError(f"`{name}` = {T:g} s must be <= t_end_s = {opt.t_end_s:g} s")
    h = T / int(math.ceil(T / opt.dt_s - 1e-9))
    return h, int(math.ceil(opt.t_end_s / h - 1e-9))


_REC = ("rec_et", "rec_eF", "rec_x", "rec_tau", "rec_eFm")
_PER = ("metrics", "diverged_at", "contact_lost", "ext_diverged", "late_dev", "sat_count",
        "noise_acc", "twin_diverged_at")


def _scatter(out, idx, o):
    """Write the kernel outputs ``o`` of the scenarios ``idx`` into the batch arrays ``out``."""
    for k in _REC:
        out[k][:, idx] = np.nan
        out[k][:o[k].shape[0], idx] = o[k]
    for k in _PER:
        out[k][idx] = o[k]
    out["final"][idx] = 0.0
    out["final"][np.ix_(idx, np.arange(o["final"].shape[1]))] = o["final"]
    out["deviation"][idx] = np.nan
    out["deviation"][np.ix_(idx, np.arange(o["deviation"].shape[1]))] = o["deviation"]


def _merge(parts, N, n_ctrl):
    """Scatter per-group kernel outputs (index arrays, outputs) into batch arrays."""
    first = parts[0][1]
    n_per = max(o["deviation"].shape[1] for _, o in parts)
    n_rec = max(o["rec_et"].shape[0] for _, o in parts)
    out = {
        "rec_et": np.full((n_rec, N), np.nan), "rec_eF": np.full((n_rec, N), np.nan),
        "rec_x": np.full((n_rec, N, 2), np.nan), "rec_tau": np.full((n_rec, N, 2), np.nan),
        "rec_eFm": np.full((n_rec, N), np.nan),
        "metrics": np.zeros((N, 7)), "diverged_at": np.full(N, np.nan),
        "contact_lost": np.zeros(N, dtype=bool), "final": np.zeros((N, 6 + n_ctrl)),
        "deviation": np.full((N, n_per), np.nan), "ext_diverged": np.zeros(N, dtype=bool),
        "late_dev": np.full(N, np.nan), "period": first["period"],
        "sat_count": np.zeros((N, 2), dtype=np.int64), "noise_acc": np.zeros((N, 2)),
        "twin_diverged_at": np.full(N, np.nan),
    }
    for idx, o in parts:
        _scatter(out, idx, o)
    return out


def _take(o: dict, sel: np.ndarray) -> dict:
    """The kernel outputs ``o`` of the positions ``sel`` of its group."""
    t = {k: o[k][:, sel] for k in _REC}
    t.update({k: o[k][sel] for k in _PER})
    t.update(final=o["final"][sel], deviation=o["deviation"][sel], period=o["period"])
    return t


def _metric_window(hb, nb, opt) -> np.ndarray:
    """Length (s) of the metric window [t_metric_start, horizon] per scenario."""
    n_metric0 = np.ceil(opt.t_metric_start_s / hb - 1e-9).astype(np.int64)
    return (nb - n_metric0) * hb


def _window_rms(acc, hb, nb, factors, opt) -> np.ndarray:
    """RMS over the metric window of the accumulated squares ``acc`` (k, N) of kernel runs at
    the steps hb/factors (NaN where the window is empty)."""
    window = _metric_window(hb, nb, opt)
    hs = hb / factors
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(window > 0, np.sqrt(acc * hs / window), np.nan)


def _step_metrics(out: dict, hb, nb, factors, opt) -> tuple[np.ndarray, np.ndarray]:
    """(alive, metrics) of kernel outputs at the steps hb/factors: metrics (N, 4) are the
    RMS and max of the force and position errors over the metric window."""
    rms = _window_rms(out["metrics"][:, :2].T, hb, nb, factors, opt).T
    m = np.column_stack([rms, out["metrics"][:, 3:5]])
    alive = np.isnan(out["diverged_at"]) & np.isnan(out["twin_diverged_at"])
    return alive, m


#: Floors (position m, force N, same for the max) under which a relative step change is
#: measured against the floor instead: errors this small are converged whatever their digits.
_STEP_FLOORS = np.array([1e-12, 1e-9, 1e-12, 1e-9])


def _step_doubling(out, run_groups, hb, nb, factors, opt, N, n_ctrl) -> dict:
    """Step-doubling check of every scenario; adopts finer runs into ``out`` in place.

    Returns ``{i: (change, multiplier)}``: ``change`` the relative change of the metrics
    between the reported run and the run at half its step (inf: no agreeing pair before the
    step limit), ``multiplier`` the reported run's step factor.
    """
    result = {}
    mult = factors.copy()
    pending = list(range(N))
    while pending:
        trial = mult.copy()
        trial[pending] *= 2
        over = [i for i in pending if nb[i] * trial[i] > MAX_STEPS]
        for i in over:
            result[i] = (math.inf, int(mult[i]))
        pending = [i for i in pending if i not in over]
        if not pending:
            break
        parts = run_groups(pending, trial)
        fine = _merge(parts, N, n_ctrl)
        a_cur, m_cur = _step_metrics(out, hb, nb, mult, opt)
        a_fine, m_fine = _step_metrics(fine, hb, nb, trial, opt)
        nxt = []
        for i in pending:
            h_cur = hb[i] / mult[i]
            if a_cur[i] and a_fine[i]:
                change = float(np.max(np.abs(m_cur[i] - m_fine[i])
                                      / np.maximum(np.abs(m_fine[i]), _STEP_FLOORS)))
                if change <= opt.step_rtol:
                    result[i] = (change, int(mult[i]))
                    continue
            elif (not a_cur[i] and not a_fine[i]) and h_cur <= DEFAULT_DT_S * (1 + 1e-9):
                result[i] = (math.nan, int(mult[i]))
                continue          # diverged at two steps, the coarser no coarser than default
            nxt.append(i)
        for idx, o in parts:      # adopt the finer runs of the scenarios still pending
            sel = np.flatnonzero(np.isin(idx, nxt))
            if sel.size:
                _scatter(out, idx[sel], _take(o, sel))
        for i in nxt:
            mult[i] = trial[i]
        pending = nxt
    return result


def simulate(scenarios: Sequence[Scenario], params: StudyParams | None = None,
             options: SimulationOptions | None = None) -> SimulationResult:
    """Simulate a batch of scenarios of the hybrid closed loop at once.

    The mechanical state (q, q̇) and the drive forces f are integrated with the classical
    fixed-step Runge–Kutta method of order 4; the LTI force-controller states are stepped
    exactly (matrix exponential) with a cubic-Hermite model of the force-error input, built
    from the exact force-error rate at the stage points (see ``_integrator``). The loop over
    scenarios and steps is compiled (numba) and runs the scenarios in parallel threads. A
    scenario stops at its last finite state when it diverges. A scenario's arithmetic does
    not depend on the other scenarios of its batch: the results are the same bits alone or in
    any batch.

    The integrator never decides stability:

    * the drive pole −1/τ_m is kept inside RK4's stability region by a stated bound: a
      scenario whose τ_m is below ``options.dt_s / 2`` is run at the step h/m with the
      smallest integer m such that h/m ≤ 2 τ_m (same sample times, metric window and
      recording; ``dt_used_s`` reports it). More than 5·10⁷ steps are refused (ValueError);
    * a scenario that diverges is re-run at a quarter of its step, and that run is
      reported instead (``refined``, ``dt_used_s``): ``diverged`` means it diverged at both
      steps; a loop that only the coarse step made diverge gets its verdict from the
      refined run;
    * a step coarser than the default (or ``options.step_check="always"``) is checked by
      step doubling: each scenario is re-run at half its step, and halved again until the
      RMS and max force and position errors of two successive steps agree to
      ``options.step_rtol`` (the coarser run of the agreeing pair is reported, its relative
      change in ``step_change``), and a divergence is accepted only at two successive steps
      of which the coarser is no coarser than the default. A scenario that reaches the step
      limit first is reported ``not_converged``, without values.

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
        ``status`` is set by :meth:`SimulationResult.classify`.

    Raises
    ------
    ValueError
        A scenario would need more than 5·10⁷ steps (names ``dt_s`` / ``tau_m_s``).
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
    for i, sc in enumerate(scenarios):
        c = sc.conditions
        if c.noisy and not c.sampled and sc.controller.D_dot != 0:
            raise ValueError(f"`scenarios[{i}]`: sensor noise with the ideal PD (D_dot != 0, "
                             "delta = inf) in continuous time has an unbounded command (the "
                             "derivative of the held noise); use a finite delta_rad_s or a "
                             "sampled controller (sample_period_s)")
    grids = [_base_grid(opt, s.conditions) for s in scenarios]
    hb = np.array([g[0] for g in grids])
    nb = np.array([g[1] for g in grids], dtype=np.int64)
    stride = opt.record_stride or 0
    factors = np.array([_step_factor(hb[i], s.tau_m_s) for i, s in enumerate(scenarios)])
    i = int(np.argmax(nb))
    if nb[i] * REFINE_FACTOR > MAX_STEPS:
        raise ValueError(f"`dt_s` = {opt.dt_s:g} s over t_end_s = {opt.t_end_s:g} s needs "
                         f"{nb[i] * REFINE_FACTOR:.3g} steps (with the divergence check); "
                         f"the limit is {MAX_STEPS:.3g}: use dt_s >= "
                         f"{opt.t_end_s * REFINE_FACTOR / MAX_STEPS:.3g} s")
    i = int(np.argmax(nb * factors))
    steps_needed = int(nb[i] * factors[i]) * REFINE_FACTOR
    if steps_needed > MAX_STEPS:
        tau = scenarios[i].tau_m_s
        h = hb[i]
        raise ValueError(f"`scenarios[{i}].tau_m_s` = {tau:g} s needs a step <= "
                         f"{LAG_STEP_BOUND:g}·tau_m = {LAG_STEP_BOUND * tau:.3g} s, i.e. "
                         f"{steps_needed:.3g} steps with the divergence check (limit "
                         f"{MAX_STEPS:.3g}); use tau_m_s >= "
                         f"{h * nb[i] * REFINE_FACTOR / (LAG_STEP_BOUND * MAX_STEPS):.3g} s "
                         "or tau_m_s=None (no drive lag)")
    n_ctrl = max(s.controller.order for s in scenarios)

    def run_groups(sel, mult):
        """Kernel runs of the scenarios ``sel``, one per (base grid, step factor)."""
        parts = []
        keys = sorted({(hb[i], int(nb[i]), int(mult[i])) for i in sel})
        for h_b, n_b, m in keys:
            idx = np.array([i for i in sel if hb[i] == h_b and nb[i] == n_b and mult[i] == m],
                           dtype=np.int64)
            sub = tuple(scenarios[i] for i in idx)
            parts.append((idx, _run(sub, params, opt, h_b / m, n_b * m, stride * m)))
        return parts

    out = _merge(run_groups(range(N), factors), N, n_ctrl)
    refined = np.zeros(N, dtype=bool)
    if opt.refine_divergence:
        bad = np.flatnonzero(~np.isnan(out["diverged_at"]) | ~np.isnan(out["twin_diverged_at"]))
        if bad.size:
            mult = factors * REFINE_FACTOR
            for idx, fine in run_groups(bad.tolist(), mult):
                _scatter(out, idx, fine)
            factors[bad] = mult[bad]
            refined[bad] = True
    step_change = np.full(N, np.nan)
    converged = np.ones(N, dtype=bool)
    if opt.step_check == "always" or (opt.step_check == "auto"
                                      and opt.dt_s > DEFAULT_DT_S * (1 + 1e-9)):
        for i, (change, mult_i) in _step_doubling(out, run_groups, hb, nb, factors, opt, N,
                                                   n_ctrl).items():
            step_change[i], converged[i] = change, not math.isinf(change)
            if mult_i != factors[i]:       # a finer run was adopted
                factors[i], refined[i] = mult_i, True
    diverged_at = out["diverged_at"]
    alive = np.isnan(diverged_at)
    acc = out["metrics"][:, :3].T
    mx = out["metrics"][:, 3:5].T
    rec = None
    if stride:
        n_rec = out["rec_et"].shape[0]
        if np.all(hb == hb[0]) and np.all(nb == nb[0]):
            t_s = np.arange(n_rec) * stride * hb[0]
        else:   # scenarios on different step grids: one time column each
            t_s = np.full((n_rec, N), np.nan)
            for i in range(N):
                k = int(nb[i]) // stride + 1
                t_s[:k, i] = np.arange(k) * stride * hb[i]
        rec = {"t_s": t_s, "e_tangential_m": out["rec_et"],
               "e_force_N": out["rec_eF"], "x_m": out["rec_x"],
               "drive_command": out["rec_tau"], "e_force_measured_N": out["rec_eFm"]}

    window = _metric_window(hb, nb, opt)
    hs = hb / factors
    rms = _window_rms(acc, hb, nb, factors, opt)
    with np.errstate(invalid="ignore", divide="ignore"):
        rms_cmd = np.sqrt(out["metrics"][:, 5:7] * (hs / window)[:, None])
        rms_noise = np.sqrt(out["noise_acc"] * (hs / window)[:, None])
    noisy = np.array([s.conditions.noisy for s in scenarios])
    twin_ok = np.isnan(out["twin_diverged_at"])
    rms_noise[~(noisy & twin_ok)] = np.nan
    nan = np.where(alive & converged, 1.0, np.nan)
    step_change[np.isinf(step_change)] = np.nan
    res = SimulationResult(
        scenarios=scenarios,
        status=np.where(alive, Status.STABLE.value, Status.DIVERGED.value),
        diverged_at_s=diverged_at,
        contact_lost=out["contact_lost"],
        rms_position_m=rms[0] * nan, rms_force_N=rms[1] * nan,
        rms_position_euclid_m=rms[2] * nan,
        max_position_m=mx[0] * nan, max_force_N=mx[1] * nan,
        dt_s=float(hb[0]), wall_s=time.perf_counter() - wall0,
        final_state=out["final"], trajectories=rec,
        deviation_N=out["deviation"], period_s=out["period"],
        extension_diverged=out["ext_diverged"], late_deviation_N=out["late_dev"],
        settle_N=opt.settle_N, t_end_s=opt.t_end_s,
        refined=refined, dt_used_s=hs,
        rms_drive_command=rms_cmd * nan[:, None],
        rms_noise_drive_command=rms_noise * nan[:, None],
        saturated_samples=out["sat_count"],
        twin_diverged_at_s=out["twin_diverged_at"],
        t_horizon_s=nb * hb,
        step_change=step_change, step_converged=converged,
    )
    object.__setattr__(res, "status", res.classify())
    return res
