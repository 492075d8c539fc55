"""Bisection on a scalar weight parameter with the H∞ elimination LMIs (compiled once)."""

from __future__ import annotations

import time
from typing import Callable, Mapping

import numpy as np

from .bisection import bisect_boundary
from ._synthesis_common import ParameterSearchResult, _check_gamma, _check_solver_options
from .certificate import DEFAULT_MARGIN
from .hinf import HinfWorkspace, _elimination_gamma, _prepare, hinf_synthesis
from .plant import GeneralizedPlant

__all__ = ["maximize_parameter"]

# --------------------------------------------------------------------------------------
# bisection on a weight parameter
# --------------------------------------------------------------------------------------


def maximize_parameter(make_plant: Callable[[float], GeneralizedPlant], lo: float, hi: float,
                       *, gamma: float = 1.0, rtol: float = 1e-3,
                       solver_options: Mapping | None = None, margin: float = DEFAULT_MARGIN,
                       omega: float | None = None, known_states=None, max_iter: int = 60,
                       final_backoff: float = 0.01, max_final_steps: int = 4,
                       ) -> ParameterSearchResult:
    """Largest scalar weight parameter ρ in ``[lo, hi]`` with an H∞ controller achieving γ.

    Bisection (geometric) on ρ: ρ is feasible when the minimised γ*(ρ) of the elimination
    LMIs is ``< gamma``; γ*(ρ) must be nondecreasing in ρ (true when ρ scales a weight up).
    One parametrised cvxpy problem (plant data as ``cp.Parameter``s) is compiled and
    re-solved for every ρ.  The controller is then synthesised at
    ``ρ_f = value / (1 + final_backoff)^j`` with ``gamma`` fixed, ``j = 1, 2, ...`` until it
    is certified (at most ``max_final_steps`` tries).

    Parameters
    ----------
    make_plant : callable
        ``make_plant(rho) -> GeneralizedPlant`` (same structure for every ρ).
    lo, hi : float
        Bracket, ``0 < lo < hi``.
    gamma : float
        Required closed-loop H∞ level.
    rtol : float
        Relative width of the final bracket, in ``(0, 1)``.
    solver_options, margin, omega, known_states
        As in :func:`hinf_synthesis`.
    max_iter : int
        Limit on the number of bisection steps.
    final_backoff : float
        Relative step down in ρ for the certified controller, in ``[0, 1)``.
    max_final_steps : int
        Number of steps tried.

    Returns
    -------
    ParameterSearchResult
    """
    t0 = time.perf_counter()
    for name, val in (("lo", lo), ("hi", hi)):
        if isinstance(val, bool) or not isinstance(val, (int, float, np.floating, np.integer)):
            raise TypeError(f"`{name}` must be a float, got {type(val).__name__}")
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo < hi):
        raise ValueError(f"`lo` and `hi` must satisfy 0 < lo < hi < inf, got lo={lo}, hi={hi}")
    gamma = _check_gamma(gamma)
    if not (0 < rtol < 1):
        raise ValueError(f"`rtol` must be in (0, 1), got {rtol}")
    if not (0 <= final_backoff < 1):
        raise ValueError(f"`final_backoff` must be in [0, 1), got {final_backoff}")
    if not callable(make_plant):
        raise TypeError("`make_plant` must be callable: rho -> GeneralizedPlant")
    _check_solver_options(solver_options)
    ws = HinfWorkspace()
    log = []

    def plant_of(rho):
        gp = make_plant(float(rho))
        if not isinstance(gp, GeneralizedPlant):
            raise TypeError(f"`make_plant` must return a GeneralizedPlant, got "
                            f"{type(gp).__name__}")
        return gp

    warm = {"T": None}

    def feasible(rho):
        ts = time.perf_counter()
        pp = _prepare(plant_of(rho), None, None, omega, known_states)
        status, g, _, T = _elimination_gamma(pp, ws, solver_options, normalisers=warm["T"],
                                             return_normalisers=True)
        if T is not None:
            warm["T"] = T
        # an inaccurate solve still bounds γ* well away from the threshold; near it the
        # final synthesis (re-checked) has the last word
        feas = g is not None and status in ("optimal", "optimal_inaccurate") and g < gamma
        log.append({"rho": float(rho), "gamma_opt": g, "feasible": bool(feas),
                    "status": status, "wall_s": time.perf_counter() - ts})
        return feas

    if not feasible(lo):
        return ParameterSearchResult(None, lo, "infeasible", None, tuple(log), len(log),
                                     time.perf_counter() - t0)
    upper = None
    if feasible(hi):
        lo_f = hi
    else:
        br = bisect_boundary(feasible, lo, hi, rtol=rtol, max_iter=max_iter, geometric=True,
                             ratio_stop=True)
        lo_f, upper = br.lo, br.hi
    syn = None
    for j in range(1, max_final_steps + 1):
        rho_f = lo_f / (1 + final_backoff) ** j
        syn = hinf_synthesis(plant_of(rho_f), gamma=gamma, solver_options=solver_options,
                             margin=margin, omega=omega, known_states=known_states,
                             workspace=ws)
        log.append({"rho": rho_f, "gamma_opt": None, "feasible": syn.certified,
                    "status": syn.status, "wall_s": syn.info.get("wall_s", float("nan")),
                    "synthesis": True})
        if syn.certified:
            break
    return ParameterSearchResult(lo_f, upper, syn.status, syn, tuple(log), len(log),
                                 time.perf_counter() - t0)

