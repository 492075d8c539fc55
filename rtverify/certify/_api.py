"""Functions the CLI calls: ``certify_margin`` and ``stability_limit``."""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, field

import numpy as np

from lmi.bisection import bisect_boundary
from rtverify._io import finite_or_none
from rtverify._validate import check_positive
from rtverify.certify._floquet import floquet_multipliers
from rtverify.certify._linear import kappa_range, kappa_rate_bound
from rtverify.certify._margin import (margin_over_kappa, pd_lag_margin_closed_form,
                                      pd_omega0_limit_closed_form)
from rtverify.controller import ForceController, as_force_controller, pd_controller
from rtverify.model import StudyParams

__all__ = ["DEFAULT_PD_DELTA_FACTOR", "DEFAULT_PD_DELTA_RAD_S", "KINDS", "MarginResult", "LimitResult", "make_controller",
           "certify_margin", "stability_limit", "omega0_limit_analytic", "omega0_limit_lmi",
           "omega0_limit_floquet", "omega0_limit_simulated", "simulated_instability"]

#: Default tame-differentiator pole of the PD relative to ω0: δ = 10³ ω0 (the reading
#: "δ much larger — 10³ times — than the design frequency", the same as
#: ``rtverify.design.DEFAULT_DELTA_FACTOR``). The literal δ = 10³ rad/s is unstable already
#: at ω0 = 400 rad/s, τ_m = 1/400 s (see docs/certify.md).
DEFAULT_PD_DELTA_FACTOR = 1.0e3
#: Kept for callers that want a fixed δ (rad/s); equivalent to the default at ω0 = 1000.
DEFAULT_PD_DELTA_RAD_S = 1.0e6

KINDS = ("pd", "hinf", "h2")


def _design_controller():
    try:
        from rtverify.design import design_controller
    except ImportError as exc:  # pragma: no cover - depends on the design package
        raise NotImplementedError("H∞ / H2 controllers need rtverify.design.design_controller"
                                  ) from exc
    return design_controller


@functools.lru_cache(maxsize=64)
def _unit_design(kind: str, options: tuple) -> ForceController:
    """The design at ω0 = 1 rad/s (the design package synthesises there anyway); the default
    designs come from the on-disk design store (bitwise the same controller, no synthesis)."""
    if not options:
        from rtverify.design._store import stored_force_controller
        return stored_force_controller(kind, 1.0)
    return _design_controller()(kind, 1.0, **dict(options)).force_controller


@functools.lru_cache(maxsize=512)
def _design(kind: str, omega0: float, options: tuple, exact: bool) -> ForceController:
    """H∞/H2 design at ω0: K(s) = ω0² K̃(s/ω0) from the unit design (exact for these weights,
    which scale with ω0; checked against a fresh design in the tests), or a fresh design."""
    if exact:
        return _design_controller()(kind, omega0, **dict(options)).force_controller
    k = _unit_design(kind, options)
    return ForceController(A=omega0 * k.A, B=omega0 * k.B, C=omega0**2 * k.C,
                           D=omega0**2 * k.D, D_dot=omega0 * k.D_dot, name=k.name)


def make_controller(kind: str, omega0_rad_s: float, delta_rad_s: float | None = None, *,
                    exact_design: bool = False, **design_options) -> ForceController:
    """The force controller of a kind at a design frequency.

    Parameters
    ----------
    kind : {"pd", "hinf", "h2"}
    omega0_rad_s : float
        Design frequency ω0 (rad/s).
    delta_rad_s : float or None
        PD only: tame-differentiator pole δ (rad/s), ``math.inf`` for the ideal PD;
        None means δ = ``DEFAULT_PD_DELTA_FACTOR`` · ω0.
    exact_design : bool
        H∞/H2: run the synthesis at this ω0 instead of rescaling the cached unit design.
    **design_options
        Passed to ``rtverify.design.design_controller`` for H∞ / H2 (cached).

    Returns
    -------
    ForceController
    """
    w0 = check_positive("omega0_rad_s", omega0_rad_s)
    if kind == "pd":
        if design_options:
            raise TypeError(f"unexpected options for the PD controller: {sorted(design_options)}")
        d = DEFAULT_PD_DELTA_FACTOR * w0 if delta_rad_s is None else delta_rad_s
        return pd_controller(w0, d)
    if kind not in KINDS:
        raise ValueError(f"`kind` must be one of {KINDS}, got {kind!r}")
    if delta_rad_s is not None:
        raise ValueError("`delta_rad_s` applies to the PD controller only")
    return _design(kind, float(w0), tuple(sorted(design_options.items())), bool(exact_design))


@functools.lru_cache(maxsize=8)
def _kappa_range(params: StudyParams) -> tuple[float, float]:
    return kappa_range(params)


@functools.lru_cache(maxsize=8)
def _kappa(params: StudyParams) -> tuple[float, float, float]:
    """κ' range and rate bound (the rate only where the time variation matters: LMI)."""
    k0, k1 = _kappa_range(params)
    return k0, k1, kappa_rate_bound(params)


# ----------------------------------------------------------------------------- margins
@dataclass(frozen=True)
class MarginResult:
    """Certified lag margin of one controller over every configuration of the task.

    Attributes
    ----------
    kind : str
    omega0_rad_s : float
    delta_rad_s : float or None
        PD tame-differentiator pole used (None for H∞/H2).
    tau_max_s : float
        Largest τ_max: stable for all τ_m ∈ [0, τ_max) at every frozen configuration (s).
    crossing_rad_s : float
        Imaginary-axis crossing frequency at τ_max (rad/s).
    certified : bool
        The exact checks (Sturm count of the τ-resultant, exact Routh below/above) passed.
    status : str
        ``certified`` / ``not_certified`` / ``unstable_nominal``.
    method : str
        ``crossing+exact`` (general) — the PD closed form is reported alongside.
    kappa_worst_1_s2 : float
        κ' = K_e/m_n of the worst configuration (1/s²); m_n = K_e/κ'.
    tau_max_best_s : float
        τ_max at the most favourable configuration (s), for the spread along the circle.
    tau_max_closed_form_s : float or None
        PD only: the closed form at the worst configuration.
    tau_max_no_lagged_compensation_s : float
        The counterfactual without lag on the −Jᵀ F_e path (s).
    wall_s : float
    """

    kind: str
    omega0_rad_s: float
    delta_rad_s: float | None
    tau_max_s: float
    crossing_rad_s: float
    certified: bool
    status: str
    method: str
    kappa_worst_1_s2: float
    tau_max_best_s: float
    tau_max_closed_form_s: float | None
    tau_max_no_lagged_compensation_s: float
    wall_s: float
    checks: dict = field(default_factory=dict, repr=False)

    def as_dict(self) -> dict:
        """JSON-ready dict (inf/NaN become None)."""
        f = finite_or_none
        return {"kind": self.kind, "omega0_rad_s": f(self.omega0_rad_s),
                "delta_rad_s": f(self.delta_rad_s), "tau_max_s": f(self.tau_max_s),
                "crossing_rad_s": f(self.crossing_rad_s), "certified": self.certified,
                "status": self.status, "method": self.method,
                "kappa_worst_1_s2": self.kappa_worst_1_s2,
                "m_n_worst_kg": None, "tau_max_best_s": f(self.tau_max_best_s),
                "tau_max_closed_form_s": f(self.tau_max_closed_form_s),
                "tau_max_no_lagged_compensation_s": f(self.tau_max_no_lagged_compensation_s),
                "wall_s": self.wall_s}


def certify_margin(controller, omega0_rad_s: float | None = None,
                   delta_rad_s: float | None = None, *, params: StudyParams | None = None,
                   certify: bool = True, **design_options) -> MarginResult:
    """Certified lag margin τ_max of a controller for every configuration along the circle.

    Parameters
    ----------
    controller : ForceController, control.StateSpace, control.TransferFunction, (A, B, C, D) or str
        The SISO force controller ``v = K(s) e_F`` (coerced by
        :func:`rtverify.controller.as_force_controller`), or a controller kind
        ``"pd"``, ``"hinf"``, ``"h2"`` designed at ``omega0_rad_s``.
    omega0_rad_s : float, optional
        Kind only: design frequency ω0 (rad/s).
    delta_rad_s : float or None
        Kind ``"pd"`` only: tame-differentiator pole (rad/s); None: 10³ ω0
        (``DEFAULT_PD_DELTA_FACTOR``); ``inf``: ideal.
    params : StudyParams, optional
    certify : bool
        Run the exact rational checks (default) or only the float crossing computation.
    **design_options
        Kind ``"hinf"`` / ``"h2"`` only.

    Returns
    -------
    MarginResult
        For a controller object ``kind`` is its name and ``omega0_rad_s`` is NaN.

    Raises
    ------
    TypeError
        If ``controller`` is of no supported type, or ``omega0_rad_s``, ``delta_rad_s`` or
        design options are given with a controller object.
    """
    t0 = time.perf_counter()
    params = StudyParams() if params is None else params
    if isinstance(controller, str):
        kind = controller
        if omega0_rad_s is None:
            raise TypeError("`omega0_rad_s` is required with a controller kind")
        ctrl = make_controller(kind, omega0_rad_s, delta_rad_s, **design_options)
    else:
        if omega0_rad_s is not None or delta_rad_s is not None or design_options:
            raise TypeError("`omega0_rad_s`, `delta_rad_s` and design options apply to a "
                            "controller kind, not to a controller object")
        ctrl = as_force_controller(controller)
        kind = ctrl.name
    k0, k1 = _kappa_range(params)
    worst, kap, taus = margin_over_kappa(ctrl, (k0, k1), certify=certify)
    no_lag, _, _ = margin_over_kappa(ctrl, (k0, k0), lag_on_force_compensation=False,
                                     certify=False, n_grid=1)
    d = None
    cf = None
    if isinstance(controller, str) and kind == "pd":
        d = DEFAULT_PD_DELTA_FACTOR * float(omega0_rad_s) if delta_rad_s is None else float(delta_rad_s)
        cf = pd_lag_margin_closed_form(float(omega0_rad_s), d, worst.kappa_1_s2)[0]
    best = float(np.max(taus))
    return MarginResult(kind=kind,
                        omega0_rad_s=float(omega0_rad_s) if omega0_rad_s is not None else math.nan,
                        delta_rad_s=d,
                        tau_max_s=worst.tau_max_s, crossing_rad_s=worst.crossing_rad_s,
                        certified=worst.certified, status=worst.status, method=worst.method,
                        kappa_worst_1_s2=worst.kappa_1_s2, tau_max_best_s=best,
                        tau_max_closed_form_s=cf,
                        tau_max_no_lagged_compensation_s=no_lag.tau_max_s,
                        wall_s=time.perf_counter() - t0, checks=dict(worst.checks))


# ----------------------------------------------------------------------------- limits
def _bisect(pred, lo: float, hi: float, rel_tol: float, max_iter: int = 60) -> float:
    """Largest x in [lo, hi] with pred(x) True, assuming pred(lo) True, pred(hi) False."""
    return bisect_boundary(pred, lo, hi, rtol=rel_tol, max_iter=max_iter).lo


def _bracket(pred, start: float, grow: float = 1.5, max_expand: int = 30) -> tuple[float, float]:
    lo = hi = start
    if pred(start):
        for _ in range(max_expand):
            hi = lo * grow
            if not pred(hi):
                return lo, hi
            lo = hi
        return lo, math.inf
    for _ in range(max_expand):
        lo = hi / grow
        if pred(lo):
            return lo, hi
        hi = lo
    return 0.0, hi


def omega0_limit_analytic(kind: str, tau_m_s: float, delta_rad_s: float | None = None, *,
                          params: StudyParams | None = None, rel_tol: float = 1e-6,
                          lag_on_force_compensation: bool = True,
                          **design_options) -> float:
    """Largest ω0 (rad/s) whose design is stable at τ_m for every frozen configuration.

    ω0 → design → lag margin at the worst configuration; bisection on τ_max(ω0) > τ_m after
    bracketing from ω0 = 1/τ_m. For the ideal PD the closed form 1/τ + √(1/τ² + κ_min)
    is returned directly.
    """
    params = StudyParams() if params is None else params
    tau = check_positive("tau_m_s", tau_m_s)
    k0, k1 = _kappa_range(params)
    if kind == "pd" and delta_rad_s is not None and math.isinf(delta_rad_s):
        return pd_omega0_limit_closed_form(tau, k0, lag_on_force_compensation=lag_on_force_compensation)

    def ok(w):
        ctrl = make_controller(kind, w, delta_rad_s, **design_options)
        kint = (k0, k1) if lag_on_force_compensation else (k0, k0)
        m, _, _ = margin_over_kappa(ctrl, kint, certify=False,
                                    lag_on_force_compensation=lag_on_force_compensation,
                                    n_grid=9 if lag_on_force_compensation else 1)
        return m.tau_max_s > tau

    lo, hi = _bracket(ok, 1.0 / tau)
    if not math.isfinite(hi):
        return math.inf
    if lo == 0.0:
        return 0.0
    return _bisect(ok, lo, hi, rel_tol)


def omega0_limit_lmi(kind: str, tau_m_s: float, delta_rad_s: float | None = None, *,
                     params: StudyParams | None = None, tau_lo_s: float | None = None,
                     rel_tol: float = 2e-3, omega0_upper_rad_s: float | None = None,
                     **design_options) -> float:
    """Largest ω0 (rad/s) with a Lyapunov certificate over τ ∈ [τ_lo, τ_m] and every configuration.

    A certified ω0 is proved stable for every constant τ_m ∈ [τ_lo, τ_m] and every
    configuration signal κ'(t) ∈ [κ_min, κ_max] with |κ̇'| ≤ ``kappa_rate_bound()``: the
    rate-bounded Lyapunov route of ``certify_loop`` (``lmi.box_parameter_stability``, a
    parameter-dependent P(θ, κ) = P0 + θ P1 + κ P2 on an exactly similar model, every strict
    LMI re-checked in exact rational arithmetic).

    The bisection steps solve with Clarabel only (fast). Each step is preconditioned by the
    certificates of the steps before it (``preconditioner_of``, applied exactly); the first
    point, if Clarabel cannot certify it unaided (the multi-time-scale H∞/H2 loops), gets
    one full solve with the multiprecision step, whose certificate preconditions the rest.
    A failed step means "not certified by Clarabel with these preconditioners", not
    "unstable", so the result is a certified lower bound. τ_lo defaults to min(1/800, τ_m)
    (the paper's range). The analytic limit ω_an (every frozen vertex stable) bounds it
    from above; the bisection runs on [0.95 ω_an, ω_an], or on [ω_an/4, ω_an] if 0.95 ω_an
    is not certified.

    Returns
    -------
    float
        ω0 limit (rad/s); NaN if even ω_an/4 is not certified.
    """
    from rtverify.certify._decide import _lmi_route, preconditioner_of

    params = StudyParams() if params is None else params
    tau = check_positive("tau_m_s", tau_m_s)
    k0, k1, rate = _kappa(params)
    lo_tau = min(1.0 / 800.0, tau) if tau_lo_s is None else float(tau_lo_s)
    hi = omega0_upper_rad_s or omega0_limit_analytic(kind, tau, delta_rad_s, params=params,
                                                     rel_tol=1e-4, **design_options)
    Ke = params.environment.stiffness_N_per_m
    hints: list = []

    def ok(w, use_sdpa=False):
        ctrl = make_controller(kind, w, delta_rad_s, **design_options)
        # the table's chain of preconditioned Clarabel steps (seeded by the full
        # multiprecision SDP), without the modal basis and the kappa-independent SDP
        r, cert = _lmi_route(ctrl, (lo_tau, tau), (k0, k1), rate, Ke, use_sdpa,
                             hints[-2:][::-1], modal=False, common_kappa=False)
        H = preconditioner_of(cert)
        if H is not None:
            hints.append(H)
        return r["status"] == "certified"

    for lo in (0.95 * hi, hi / 4.0):
        if ok(lo) or ok(lo, use_sdpa=True):
            break
    else:
        return math.nan
    if ok(hi):
        return hi
    return _bisect(ok, lo, hi, rel_tol)


def omega0_limit_floquet(kind: str, tau_m_s: float, delta_rad_s: float | None = None, *,
                         params: StudyParams | None = None, bracket: tuple | None = None,
                         n_grid: int = 8, n_rounds: int = 3, n_steps: int = 400,
                         **design_options) -> tuple[float, dict]:
    """Largest ω0 (rad/s) with the periodic orbit locally stable (all |μ| < 1), batched.

    Each round evaluates ``n_grid`` ω0 values at once in one Floquet batch and narrows
    the bracket to the grid cell where the spectral radius crosses 1; the limit is the
    log-linear interpolation of ρ(ω0) = 1 in the last cell.

    Returns
    -------
    omega0_max : float
    info : dict
        ``grid_rad_s``, ``spectral_radius`` of the last round, ``wall_s``.
    """
    t0 = time.perf_counter()
    params = StudyParams() if params is None else params
    tau = check_positive("tau_m_s", tau_m_s)
    if bracket is None:
        an = omega0_limit_analytic(kind, tau, delta_rad_s, params=params, rel_tol=1e-4,
                                   **design_options)
        bracket = (0.8 * an, 1.3 * an)
    lo, hi = bracket
    grid = rad = None
    for _ in range(n_rounds):
        grid = np.linspace(lo, hi, n_grid)
        ctrls = [make_controller(kind, float(w), delta_rad_s, **design_options) for w in grid]
        res = floquet_multipliers(ctrls, tau, params, n_steps=n_steps, newton_iterations=3)
        rad = res.spectral_radius
        stable = rad < 1.0
        if stable.all():
            lo, hi = hi, hi + (hi - lo)
            continue
        if not stable.any():
            lo, hi = max(lo - (hi - lo), 0.5 * lo), lo
            continue
        k = int(np.argmin(stable)) - 1          # last stable before the first unstable
        if k < 0:
            lo, hi = max(lo - (hi - lo), 0.5 * lo), lo
            continue
        lo, hi = float(grid[k]), float(grid[k + 1])
    info = {"grid_rad_s": grid, "spectral_radius": rad, "wall_s": time.perf_counter() - t0}
    r0, r1 = np.interp([lo, hi], grid, rad) if rad is not None else (np.nan, np.nan)
    if np.isfinite(r0) and np.isfinite(r1) and r0 > 0 and r1 > 1 > r0:
        w = lo + (hi - lo) * (0 - math.log(r0)) / (math.log(r1) - math.log(r0))
    else:
        w = lo
    return float(w), info


def simulated_instability(result, *, growth: float = 1.0) -> np.ndarray:
    """Instability verdict per scenario of a ``simulate`` batch: status not ``stable``.

    The rule itself is ``SimulationResult.classify`` (diverged, contact lost, or a
    deviation from the periodic steady state that grows from one whole task period to the
    next); this is its boolean view. The growth floor is ``SimulationOptions.settle_N``.

    Parameters
    ----------
    result : SimulationResult
    growth : float
        Per-period growth factor that flags instability (``SimulationResult.classify``).

    Returns
    -------
    ndarray of bool
    """
    return result.classify(growth=growth) != "stable"


def omega0_limit_simulated(cases, *, params: StudyParams | None = None, n_grid: int = 12,
                           t_end_s: float = 2.0, dt_s: float | None = None) -> tuple[list, dict]:
    """Simulated stability limits for several (kind, τ_m, δ, bracket) cases in one batch.

    Parameters
    ----------
    cases : sequence of dict
        Keys ``kind``, ``tau_m_s``, ``bracket`` (lo, hi) in rad/s, optional ``delta_rad_s``
        and ``design_options``.
    n_grid : int
        ω0 values per case (all cases × grid are simulated as one batch).

    Returns
    -------
    limits : list of float
        Per case the largest grid ω0 judged stable below the first unstable one (NaN if
        the first grid point is already unstable, the bracket top if none is).
    info : dict
        ``grid`` (per case), ``unstable`` (per case), ``wall_s``.
    """
    from rtverify.simulate import Scenario, SimulationOptions, simulate

    t0 = time.perf_counter()
    params = StudyParams() if params is None else params
    scen, grids = [], []
    for c in cases:
        g = np.linspace(c["bracket"][0], c["bracket"][1], n_grid)
        grids.append(g)
        for w in g:
            ctrl = make_controller(c["kind"], float(w), c.get("delta_rad_s"),
                                   **c.get("design_options", {}))
            scen.append(Scenario(ctrl, c["tau_m_s"], label=f"{c['kind']}:{w:.1f}"))
    kw = {"t_end_s": t_end_s}
    if dt_s is not None:
        kw["dt_s"] = dt_s
    res = simulate(scen, params, SimulationOptions(**kw))
    uns = simulated_instability(res).reshape(len(cases), n_grid)
    limits = []
    for g, u in zip(grids, uns):
        if u[0]:
            limits.append(math.nan)
        elif not u.any():
            limits.append(float(g[-1]))
        else:
            limits.append(float(g[int(np.argmax(u)) - 1]))
    return limits, {"grid": grids, "unstable": uns, "wall_s": time.perf_counter() - t0}


@dataclass(frozen=True)
class LimitResult:
    """Largest stable design frequency at a given τ_m by four routes (rad/s).

    Attributes
    ----------
    kind : str
    tau_m_s : float
    delta_rad_s : float or None
    omega0_max_analytic_rad_s : float
        Frozen worst configuration, exact crossing (necessary for the time-varying loop).
    omega0_max_lmi_rad_s : float
        LMI certificate over τ ∈ [τ_lo, τ_m] and the rate-bounded configuration variation.
    omega0_max_floquet_rad_s : float
        Periodic orbit of the nonlinear evaluation model locally stable.
    omega0_max_simulated_rad_s : float or None
        Nonlinear simulation (2 s, instability criterion of ``simulated_instability``);
        None when not requested.
    omega0_max_no_lagged_compensation_rad_s : float
        Analytic limit of the counterfactual model without lag on −Jᵀ F_e.
    wall_s : float
    """

    kind: str
    tau_m_s: float
    delta_rad_s: float | None
    omega0_max_analytic_rad_s: float
    omega0_max_lmi_rad_s: float
    omega0_max_floquet_rad_s: float
    omega0_max_simulated_rad_s: float | None
    omega0_max_no_lagged_compensation_rad_s: float
    wall_s: float

    def as_dict(self) -> dict:
        """JSON-ready dict."""
        f = finite_or_none
        return {"kind": self.kind, "tau_m_s": self.tau_m_s, "delta_rad_s": f(self.delta_rad_s)
                if self.delta_rad_s is not None else None,
                "omega0_max_analytic_rad_s": f(self.omega0_max_analytic_rad_s),
                "omega0_max_lmi_rad_s": f(self.omega0_max_lmi_rad_s),
                "omega0_max_floquet_rad_s": f(self.omega0_max_floquet_rad_s),
                "omega0_max_simulated_rad_s": f(self.omega0_max_simulated_rad_s),
                "omega0_max_no_lagged_compensation_rad_s":
                    f(self.omega0_max_no_lagged_compensation_rad_s),
                "wall_s": self.wall_s}


def stability_limit(kind: str, tau_m_s: float, delta_rad_s: float | None = None, *,
                    params: StudyParams | None = None, simulate: bool = True,
                    **design_options) -> LimitResult:
    """Largest ω0 stable at τ_m, by the analytic, LMI, Floquet and simulation routes.

    Parameters
    ----------
    kind : {"pd", "hinf", "h2"}
    tau_m_s : float
        Drive time constant τ_m (s).
    delta_rad_s : float or None
        PD only (None: δ = 10³ ω0 for each ω0 tried).
    params : StudyParams, optional
    simulate : bool
        Run the simulated bisection (≈ 10–20 s); False leaves it None.
    **design_options
        For H∞ / H2.

    Returns
    -------
    LimitResult
    """
    t0 = time.perf_counter()
    params = StudyParams() if params is None else params
    tau = check_positive("tau_m_s", tau_m_s)
    an = omega0_limit_analytic(kind, tau, delta_rad_s, params=params, **design_options)
    nolag = omega0_limit_analytic(kind, tau, delta_rad_s, params=params,
                                  lag_on_force_compensation=False, **design_options)
    lmi = omega0_limit_lmi(kind, tau, delta_rad_s, params=params, omega0_upper_rad_s=an,
                           **design_options)
    fl, _ = omega0_limit_floquet(kind, tau, delta_rad_s, params=params,
                                 bracket=(0.8 * an, 1.3 * an), **design_options)
    sim = None
    if simulate:
        lims, _ = omega0_limit_simulated(
            [{"kind": kind, "tau_m_s": tau, "delta_rad_s": delta_rad_s,
              "design_options": design_options, "bracket": (0.985 * fl, 1.015 * fl)}],
            params=params, n_grid=16)     # the stability table's grid: the same number
        sim = lims[0]
    return LimitResult(kind=kind, tau_m_s=tau, delta_rad_s=delta_rad_s,
                       omega0_max_analytic_rad_s=an, omega0_max_lmi_rad_s=lmi,
                       omega0_max_floquet_rad_s=fl, omega0_max_simulated_rad_s=sim,
                       omega0_max_no_lagged_compensation_rad_s=nolag,
                       wall_s=time.perf_counter() - t0)
