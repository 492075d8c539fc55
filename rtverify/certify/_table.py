"""The stability table: ω0 limits by four routes for every controller and τ_m.

All routes are batched across the table: one Floquet batch per refinement round for all
(kind, τ_m, ω0) points, one simulation batch for all cases, the LMI bisections in a second
process while the main process runs Floquet (2 cores).
"""

from __future__ import annotations

import math
import time
import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np

from rtverify.certify._api import (certify_margin, make_controller, omega0_limit_analytic,
                                   omega0_limit_lmi, omega0_limit_simulated)
from rtverify.certify._floquet import floquet_multipliers
from rtverify.model import StudyParams

__all__ = ["TableRow", "stability_table", "floquet_limits_batched", "PAPER_TAUS_S"]

#: τ_m values of the table (s).
PAPER_TAUS_S = (1 / 800, 1 / 600, 1 / 400, 1 / 300, 1 / 200)


@dataclass(frozen=True)
class TableRow:
    """One row: a controller kind at one τ_m (limits in rad/s, margins in s)."""

    kind: str
    tau_m_s: float
    omega0_max_analytic_rad_s: float
    omega0_max_lmi_rad_s: float
    omega0_max_floquet_rad_s: float
    omega0_max_simulated_rad_s: float
    omega0_max_no_lagged_compensation_rad_s: float
    tau_max_at_400_s: float
    tau_max_at_400_certified: bool


def floquet_limits_batched(cases, *, params: StudyParams | None = None, n_grid: int = 8,
                           n_rounds: int = 3, n_steps: int = 400,
                           newton_iterations: int = 3) -> list[float]:
    """Floquet ω0 limits for many cases at once.

    The defaults are the resolution of :func:`rtverify.certify.omega0_limit_floquet` (the
    ``rtverify limit`` command): the same grid, steps per period and Newton iterations, so a
    table entry agrees with that command to ≈ 0.01 rad/s.

    Parameters
    ----------
    cases : sequence of dict
        ``kind``, ``tau_m_s``, ``bracket`` (lo, hi) rad/s, optional ``delta_rad_s``.
    n_grid, n_rounds : int
        ω0 points per round and rounds of bracket narrowing.
    n_steps : int
        Integration steps per task period of the periodic orbit.
    newton_iterations : int
        Newton refinements of the periodic orbit.

    Returns
    -------
    list of float
        Per case ω0 where the spectral radius crosses 1 (log-linear interpolation in the
        final grid cell); NaN if the bracket could not be established.
    """
    params = StudyParams() if params is None else params
    br = [list(c["bracket"]) for c in cases]
    last = [None] * len(cases)
    for _ in range(n_rounds):
        grids = [np.linspace(lo, hi, n_grid) for lo, hi in br]
        ctrls, taus = [], []
        for c, g in zip(cases, grids):
            for w in g:
                ctrls.append(make_controller(c["kind"], float(w), c.get("delta_rad_s")))
                taus.append(c["tau_m_s"])
        res = floquet_multipliers(ctrls, np.array(taus), params, n_steps=n_steps,
                                  newton_iterations=newton_iterations)
        rad = res.spectral_radius.reshape(len(cases), n_grid)
        for i, (g, r) in enumerate(zip(grids, rad)):
            st = r < 1.0
            last[i] = (g, r)
            if st.all():
                w = g[-1] - g[0]
                br[i] = [g[-1], g[-1] + w]
            elif not st[0]:
                w = g[-1] - g[0]
                br[i] = [max(g[0] - w, 0.5 * g[0]), g[0]]
            else:
                k = int(np.argmin(st)) - 1
                br[i] = [float(g[k]), float(g[k + 1])]
    out = []
    for (g, r), (lo, hi) in zip(last, br):
        i = np.searchsorted(g, lo)
        if i + 1 < g.size and np.isclose(g[i], lo) and r[i] < 1 < r[i + 1] and r[i] > 0:
            a, b = math.log(r[i]), math.log(r[i + 1]) if np.isfinite(r[i + 1]) else None
            if b is None:
                out.append(float(lo))
            else:
                out.append(float(lo + (hi - lo) * (-a) / (b - a)))
        else:
            out.append(math.nan)
    return out


def _lmi_job(args):
    kind, tau, an = args
    return omega0_limit_lmi(kind, tau, omega0_upper_rad_s=an, rel_tol=3e-3)


def _sim_job(args):
    cases, n_grid = args
    return omega0_limit_simulated(cases, n_grid=n_grid)[0]


def stability_table(kinds=("pd", "hinf", "h2"), taus_s=PAPER_TAUS_S, *,
                    simulate: bool = True, workers: int = 2, sim_grid: int = 16,
                    verbose: bool = False) -> tuple[list[TableRow], dict]:
    """Compute the stability table (defaults: PD with δ = 10³ ω0, paper H∞/H2 weights).

    Parameters
    ----------
    kinds : sequence of str
    taus_s : sequence of float
        τ_m values (s).
    simulate : bool
        Include the simulated limits (the slowest column).
    workers : int
        Processes for the LMI and simulation columns (1: everything in this process).
    sim_grid : int
        ω0 points per case in the single simulation batch, over [0.985, 1.015] × Floquet limit
        (0.2 % spacing with the default 16; a simulated limit outside gives NaN or the top).
    verbose : bool
        Print stage timings.

    Returns
    -------
    rows : list of TableRow
    timing : dict
        Wall time of each stage (s).
    """
    timing = {}
    t0 = time.perf_counter()
    cases = [(k, float(t)) for k in kinds for t in taus_s]
    an = [omega0_limit_analytic(k, t, rel_tol=1e-5) for k, t in cases]
    nolag = [omega0_limit_analytic(k, t, rel_tol=1e-5, lag_on_force_compensation=False)
             for k, t in cases]
    margins = {k: certify_margin(k, 400.0) for k in kinds}
    timing["analytic_s"] = time.perf_counter() - t0
    if verbose:
        print(f"analytic + margins: {timing['analytic_s']:.2f} s", flush=True)

    # spawn, not fork: a parent that has already run the LMI solver / numba's parallel kernel
    # holds thread pools that a forked child inherits in a locked state (seen: a deadlock)
    pool = (ProcessPoolExecutor(max_workers=workers - 1,
                                mp_context=multiprocessing.get_context("spawn"))
            if workers > 1 else None)
    try:
        t1 = time.perf_counter()
        lmi_args = [(k, t, a) for (k, t), a in zip(cases, an)]
        lmi_f = pool.map(_lmi_job, lmi_args) if pool else None
        fl = floquet_limits_batched([{"kind": k, "tau_m_s": t, "bracket": (0.95 * a, 1.25 * a)}
                                     for (k, t), a in zip(cases, an)])
        timing["floquet_s"] = time.perf_counter() - t1
        if verbose:
            print(f"floquet: {timing['floquet_s']:.2f} s", flush=True)
        sim = [math.nan] * len(cases)
        sim_f = None
        if simulate:
            sim_cases = [{"kind": k, "tau_m_s": t,
                          "bracket": (0.985 * f if np.isfinite(f) else 0.9 * a,
                                      1.015 * f if np.isfinite(f) else 1.3 * a)}
                         for (k, t), a, f in zip(cases, an, fl)]
            t2 = time.perf_counter()
            if pool:
                half = len(sim_cases) // 2
                sim_f = pool.submit(_sim_job, (sim_cases[:half], sim_grid))
                sim_b = _sim_job((sim_cases[half:], sim_grid))
                sim = list(sim_f.result()) + list(sim_b)
            else:
                sim = _sim_job((sim_cases, sim_grid))
            timing["simulation_s"] = time.perf_counter() - t2
            if verbose:
                print(f"simulation: {timing['simulation_s']:.2f} s", flush=True)
        t3 = time.perf_counter()
        lmi = list(lmi_f) if pool else [_lmi_job(a) for a in lmi_args]
        timing["lmi_wait_s"] = time.perf_counter() - t3
    finally:
        if pool:
            pool.shutdown()
    rows = [TableRow(kind=k, tau_m_s=t, omega0_max_analytic_rad_s=a, omega0_max_lmi_rad_s=l,
                     omega0_max_floquet_rad_s=f, omega0_max_simulated_rad_s=s,
                     omega0_max_no_lagged_compensation_rad_s=nl,
                     tau_max_at_400_s=margins[k].tau_max_s,
                     tau_max_at_400_certified=margins[k].certified)
            for (k, t), a, l, f, s, nl in zip(cases, an, lmi, fl, sim, nolag)]
    timing["total_s"] = time.perf_counter() - t0
    return rows, timing
