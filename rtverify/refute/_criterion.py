"""The refutation criterion: qualification and ranking of recomputed rows, and the verdict.

A pure function of the member and simulation tables (see :mod:`rtverify.refute` for the
criterion in words).
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
import pandas as pd

__all__ = ["qualify_and_rank", "verdict", "TAU_GRID_S", "BEAT_RTOL", "CONVERGENCE_RTOL"]

#: τ_m grid (s) of the simulations: both ends of [1/800, 1/200] and three inner points.
TAU_GRID_S = (1.0 / 800.0, 1.0 / 600.0, 1.0 / 400.0, 1.0 / 300.0, 1.0 / 200.0)
#: A design beats another when its worst-case RMS force error is lower by more than this.
BEAT_RTOL = 0.05
#: Relative agreement of the RMS values at the step dt and dt/2 required for convergence.
CONVERGENCE_RTOL = 0.02


def qualify_and_rank(members: pd.DataFrame, sims: pd.DataFrame, *,
                     tau_grid_s: Sequence[float] = TAU_GRID_S, tau_hi_s: float | None = None,
                     bandwidth_cap_rad_s: float | None = None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Apply the criterion to recomputed rows; pure function of its inputs.

    Parameters
    ----------
    members : DataFrame
        One row per design: ``member_id``, ``candidate``, ``family``, ``baseline``, ``order``,
        ``tau_max_s``, ``analytic_ok``, ``lmi_ok``, ``bandwidth_rad_s``, and optionally
        ``analytic_interval_ok`` (the exact interval certificate on [τ_lo, τ_hi]; when True the
        analytic condition holds without τ_max > τ_hi, for designs stable only away from
        τ = 0), and optionally
        ``converged`` (bool; missing means not yet checked = True). Any other column (e.g. a
        claimed RMS) is ignored.
    sims : DataFrame
        One row per (``member_id``, ``tau_m_s``): ``stable``, ``contact_lost``,
        ``rms_force_N``, ``rms_position_m``.
    tau_grid_s : sequence of float
        Every τ_m of the grid must be present for a member to qualify (s).
    tau_hi_s : float, optional
        Upper end of the interval (s); default max(tau_grid_s).
    bandwidth_cap_rad_s : float, optional
        Additionally require ``bandwidth_rad_s`` ≤ cap (secondary ranking).

    Returns
    -------
    members : DataFrame
        Input plus ``worst_rms_force_N``, ``worst_rms_position_m``, ``sim_ok``,
        ``qualified`` and ``reason``.
    ranking : DataFrame
        Best qualified member per candidate, sorted by (worst_rms_force_N, candidate), with
        ``rank`` from 1.
    """
    tau_hi = max(tau_grid_s) if tau_hi_s is None else float(tau_hi_s)
    grid = sorted(float(t) for t in tau_grid_s)
    m = members.copy()
    s = sims.copy()
    s["tau_m_s"] = s["tau_m_s"].astype(float)
    worst_f, worst_p, sim_ok = [], [], []
    for mid in m["member_id"]:
        g = s[s["member_id"] == mid]
        have = sorted(g["tau_m_s"].tolist())
        complete = len(have) == len(grid) and np.allclose(have, grid, rtol=1e-12, atol=0)
        good = complete and bool(g["stable"].all()) and not bool(g["contact_lost"].any()) \
            and bool(np.isfinite(g["rms_force_N"].astype(float)).all())
        sim_ok.append(good)
        worst_f.append(float(g["rms_force_N"].astype(float).max()) if good else math.nan)
        worst_p.append(float(g["rms_position_m"].astype(float).max()) if good else math.nan)
    m["worst_rms_force_N"] = worst_f
    m["worst_rms_position_m"] = worst_p
    m["sim_ok"] = sim_ok
    conv = m["converged"].map(lambda x: True if x is None or (isinstance(x, float)
                                                               and math.isnan(x)) else bool(x)) \
        if "converged" in m else pd.Series(True, index=m.index)
    reasons = []
    for i, r in m.iterrows():
        why = []
        interval = "analytic_interval_ok" in m and bool(r["analytic_interval_ok"])
        if not (bool(r["analytic_ok"]) and (interval or float(r["tau_max_s"]) > tau_hi)):
            why.append("analytic margin")
        if not bool(r["lmi_ok"]):
            why.append("LMI")
        if not bool(r["sim_ok"]):
            why.append("simulation")
        if not bool(conv.loc[i]):
            why.append("not converged")
        if bandwidth_cap_rad_s is not None and not (
                float(r["bandwidth_rad_s"]) <= float(bandwidth_cap_rad_s)):
            why.append("bandwidth")
        reasons.append("; ".join(why))
    m["reason"] = reasons
    m["qualified"] = m["reason"] == ""
    q = m[m["qualified"]].sort_values(["worst_rms_force_N", "member_id"], kind="mergesort")
    best = q.groupby("candidate", sort=True).head(1)
    ranking = best.sort_values(["worst_rms_force_N", "candidate"], kind="mergesort")
    ranking = ranking.reset_index(drop=True)
    ranking.insert(0, "rank", np.arange(1, len(ranking) + 1))
    m = m.sort_values(["candidate", "member_id"], kind="mergesort").reset_index(drop=True)
    return m, ranking


def verdict(ranking: pd.DataFrame) -> dict:
    """Compare the best H∞/H2 design and the best design overall against the baseline PD.

    Parameters
    ----------
    ranking : DataFrame
        Output of :func:`qualify_and_rank`.

    Returns
    -------
    dict
        ``baseline``, ``best_hinf_h2``, ``best_overall`` (or None), ``refuted`` (bool or
        None), ``factor`` (baseline / best H∞/H2 worst-case RMS force error) and ``text``.
    """
    base = ranking[ranking["baseline"].astype(bool)]
    out = {"baseline": None, "best_hinf_h2": None, "best_overall": None,
           "refuted": None, "factor": None, "text": ""}
    if base.empty:
        out["text"] = "no design of the baseline PD family qualified: no comparison possible"
        return out
    b = base.iloc[0]
    out["baseline"] = {"member_id": b["member_id"], "worst_rms_force_N": b["worst_rms_force_N"]}
    rh = ranking[ranking["family"].isin(["hinf", "h2"])]
    nonbase = ranking[~ranking["baseline"].astype(bool)]
    if not nonbase.empty:
        o = nonbase.iloc[0]
        out["best_overall"] = {"member_id": o["member_id"], "candidate": o["candidate"],
                               "family": o["family"], "worst_rms_force_N": o["worst_rms_force_N"],
                               "factor": float(b["worst_rms_force_N"] / o["worst_rms_force_N"])}
    if rh.empty:
        out["refuted"] = False
        out["text"] = "no H-infinity/H2 design qualified under the criterion: not refuted"
        return out
    h = rh.iloc[0]
    factor = float(b["worst_rms_force_N"] / h["worst_rms_force_N"])
    out["best_hinf_h2"] = {"member_id": h["member_id"], "candidate": h["candidate"],
                           "worst_rms_force_N": h["worst_rms_force_N"], "factor": factor}
    out["factor"] = factor
    out["refuted"] = bool(factor > 1.0 / (1.0 - BEAT_RTOL))
    out["text"] = (f"{'refuted' if out['refuted'] else 'not refuted'}: best H-inf/H2 design "
                   f"{h['member_id']} has worst-case RMS force error "
                   f"{h['worst_rms_force_N']:.4g} N vs {b['worst_rms_force_N']:.4g} N for the "
                   f"best certified paper PD {b['member_id']} (factor {factor:.3g})")
    return out
