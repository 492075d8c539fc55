"""One place that calls the SDP solver: per-call options, no global state, status returned."""

from __future__ import annotations

import time
import warnings

import cvxpy as cp

__all__ = ["solve"]


def solve(prob: cp.Problem, solver_options: dict | None) -> tuple[str, float, str]:
    """Solve ``prob`` with Clarabel (or ``solver_options["solver"]``).

    Returns
    -------
    status : str
        cvxpy's status, or ``"solver_error: …"`` when the solver raised.
    wall_s : float
        Solve time (s).
    solver : str
        Name of the solver used.
    """
    opts = dict(solver_options or {})
    solver = opts.pop("solver", cp.CLARABEL)
    t0 = time.perf_counter()
    try:
        with warnings.catch_warnings():
            # cvxpy warns on inaccurate solutions; the status is reported and acted on by callers
            warnings.simplefilter("ignore", UserWarning)
            prob.solve(solver=solver, **opts)
        status = prob.status
    except cp.error.SolverError as err:  # pragma: no cover - depends on solver behaviour
        status = f"solver_error: {err}"
    return status, time.perf_counter() - t0, str(solver)
