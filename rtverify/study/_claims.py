"""The paper's claims (paper Sec. 5) checked against the computed results.

Verdicts: ``reproduced``, ``contradicted``, ``depends on reading ...``, ``not checked``
(the needed results are unavailable, e.g. no H∞ design yet). Thresholds are stated in the
evidence text so every verdict can be re-derived from the tables.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from rtverify.status import BOUNDED_STATUSES, SIMULATION_STATUSES

__all__ = ["check_claims", "CLAIMS"]

#: Claim ids and the paper's wording.
CLAIMS = {
    "magnitudes": "Errors of several µm and several N at ω0 = 400 rad/s (H∞, τ_m = 1/400 s; "
                  "paper §6.1, Figs. 6-7)",
    "ranking": "PD ≈ H∞, both better than H2 (paper §6.2)",
    "limit800": "No controller stabilises for ω0 > 800 rad/s at τ_m = 1/400 s (paper §6.1)",
    "monotone_tau": "RMS errors grow monotonically with τ_m (H∞, ω0 = 400 rad/s; paper "
                    "Figs. 11-12)",
    "dimensions": "Controller dimensions 2, 6, 8 for PD, H∞, H2 (paper §4)",
    "theta2": "Sensitivity to θ2 (paper Table 1: 10 kg m; its formula (3): 5 kg m) -- no claim "
              "in the paper",
    "eps_w2": "The small weights ε and W2 have no perceptible influence (paper §4)",
}

#: "Perceptible": a change above 1 % of the RMS force error or of |K(jω)| in the loop's
#: band 0.1–10 ω0, for one decade of ε or W2 either side of the default.
_PERCEPTIBLE_PCT = 1.0

_SEVERAL = (1.0, 10.0)   # "several" = between 1 and 10 units
_APPROX = (2.0 / 3.0, 1.5)  # "≈": ratio within a factor 1.5


def _ok(df):
    return df[df["status"].isin([s.value for s in SIMULATION_STATUSES])]


def _variants(df, kind):
    return list(dict.fromkeys(df.loc[df["controller"] == kind, "variant"]))


def _row(cid, evidence, verdict):
    return {"claim_id": cid, "claim": CLAIMS[cid], "evidence": evidence, "verdict": verdict}


def _fmt_um(x):
    return "no value" if not np.isfinite(x) else f"{x * 1e6:.3g} µm"


def _fmt_N(x):
    return "no value" if not np.isfinite(x) else f"{x:.3g} N"


_STATUS_WORDS = {"contact_lost": "lost contact", "growing": "growing",
                 "diverged": "diverged", "not_converged": "step not converged",
                 "unavailable": "not computed",
                 "design_failed": "design failed"}


def _status_of(r) -> str:
    """A row's status, with a bounded run that lost contact reported as ``contact_lost``."""
    st = str(r["status"])
    if st == "stable" and bool(r.get("contact_lost", False)):
        return "contact_lost"
    return st


def _flag(r) -> str:
    """`` (lost contact)`` etc. for a non-stable row, empty for a stable one."""
    st = _status_of(r)
    return "" if st == "stable" else f" ({_STATUS_WORDS.get(st, st)})"


def _magnitudes(om, labels):
    at = _ok(om[np.isclose(om["omega0_rad_s"], 400.0) & np.isclose(om["tau_m_s"], 1 / 400)])
    if at.empty:
        return _row("magnitudes", "no results at ω0 = 400 rad/s", "not checked")
    ev, in_range = [], {}
    for _, r in at.iterrows():
        p, f = r["rms_position_m"], r["rms_force_N"]
        ok = (r["status"] == "stable" and _SEVERAL[0] <= p * 1e6 < _SEVERAL[1]
              and _SEVERAL[0] <= f < _SEVERAL[1])
        in_range[r["variant"]] = (ok, p, f)
        ev.append(f"{labels.get(r['variant'], r['variant'])}: {_fmt_um(p)}, {_fmt_N(f)}"
                  + _flag(r))
    text = ("RMS (1-2 s) tangential position / normal force error: " + "; ".join(ev)
            + f". “Several” taken as [{_SEVERAL[0]:g}, {_SEVERAL[1]:g}) µm and N; a run that "
            "lost contact or diverged does not count.")
    hinf = [v for v in in_range if v.startswith("hinf") or v == "hinf"]
    main = hinf[0] if hinf else None
    if main is None:
        return _row("magnitudes", text + " H∞ results unavailable.", "not checked")
    ok, p, f = in_range[main]
    pos_ok = np.isfinite(p) and _SEVERAL[0] <= p * 1e6 < _SEVERAL[1]
    f_ok = np.isfinite(f) and _SEVERAL[0] <= f < _SEVERAL[1]
    if ok:
        verdict = "reproduced"
    elif f_ok and not pos_ok:
        verdict = (f"partly: force reproduced, position contradicted ({_fmt_um(p)}, set by "
                   "the fixed 140 rad/s trajectory loop)")
    elif pos_ok and not f_ok:
        verdict = "partly: position reproduced, force contradicted"
    else:
        verdict = "contradicted"
    pd_v = [v for v in in_range if v.startswith("pd")]
    if len({in_range[v][0] for v in pd_v}) > 1:
        verdict += "; for PD it depends on reading δ"
    return _row("magnitudes", text, verdict)


def _ranking(om, labels):
    d = om[_works(om)]          # contact lost, growing or diverged: not a stable run
    need = {k: _variants(d, k) for k in ("pd", "hinf", "h2")}
    if not all(need.values()):
        missing = [k for k, v in need.items() if not v]
        return _row("ranking", f"no stable results for {missing}", "not checked")
    pv, hv, h2v = need["pd"][0], need["hinf"][0], need["h2"][0]
    piv = d[d["variant"].isin([pv, hv, h2v])].pivot_table(
        index="omega0_rad_s", columns="variant", values=["rms_force_N", "rms_position_m"])
    piv = piv.dropna()
    if piv.empty:
        return _row("ranking", "no ω0 at which all three are stable", "not checked")
    ev, approx, h2_worse = [], True, True
    for m, name in (("rms_force_N", "force"), ("rms_position_m", "position")):
        r_h = float(np.median(piv[m][hv] / piv[m][pv]))
        r_2 = float(np.median(piv[m][h2v] / piv[m][pv]))
        frac = float(np.mean(piv[m][h2v] > np.maximum(piv[m][pv], piv[m][hv])))
        ev.append(f"{name}: median H∞/PD = {r_h:.3g}, median H2/PD = {r_2:.3g}, "
                  f"H2 worst at {frac:.0%} of ω0")
        approx &= _APPROX[0] <= r_h <= _APPROX[1]
        if name == "force":
            h2_worse = frac >= 0.75
    n = len(piv)
    text = (f"Over the {n} ω0 values (τ_m = 1/400 s) where {labels.get(pv, pv)}, "
            f"{labels.get(hv, hv)} and {labels.get(h2v, h2v)} are all stable: " + "; ".join(ev)
            + f". “≈” taken as a ratio in [{_APPROX[0]:.2f}, {_APPROX[1]:.2f}]; "
            "“better than H2” as H2 having the largest RMS force error at ≥ 75 % of ω0. "
            "Only stable runs count: runs that lost contact, grew or diverged are left out.")
    if approx and h2_worse:
        verdict = "reproduced"
    elif approx:
        verdict = "partly: PD ≈ H∞ reproduced, H2 not worse"
    elif h2_worse:
        verdict = "partly: H2 worst reproduced, PD and H∞ not comparable"
    else:
        verdict = "contradicted"
    return _row("ranking", text, verdict)


def _works(g):
    """Stable in simulation *and* contact with the disk kept (no bounded limit cycle)."""
    lost = g["contact_lost"].astype(bool) if "contact_lost" in g else False
    return (g["status"] == "stable") & ~lost


def _limit(om, labels, cert):
    d = _ok(om[np.isclose(om["tau_m_s"], 1 / 400)])
    if d.empty:
        return _row("limit800", "no ω0 sweep at τ_m = 1/400 s", "not checked")
    ev, lim = [], {}
    for v, g in d.groupby("variant", sort=False):
        g = g.sort_values("omega0_rad_s")
        works = _works(g)
        # ignore the loose-control contact loss at the lowest ω0: take the last ω0 of the
        # first contiguous working run that reaches the middle of the grid
        w_ok = g["omega0_rad_s"][works]
        fails_above = g[(~works) & (g["omega0_rad_s"] > (w_ok.min() if len(w_ok) else 0))]
        first_fail = float(fails_above["omega0_rad_s"].min()) if len(fails_above) else math.nan
        last_ok = (float(w_ok[w_ok < first_fail].max()) if np.isfinite(first_fail)
                   else float(w_ok.max()) if len(w_ok) else math.nan)
        st = g[g["status"].isin([s.value for s in BOUNDED_STATUSES])]["omega0_rad_s"]
        s = (f"{labels.get(v, v)}: simulation keeps contact and converges up to ω0 = "
             f"{last_ok:g} rad/s, fails from "
             + (f"{first_fail:g} rad/s" if np.isfinite(first_fail) else "— (none on the grid)")
             + f" (bounded runs up to {float(st.max()):g} rad/s)")
        a = math.nan
        if cert is not None and len(cert) and "omega0_limit_analytic_rad_s" in cert:
            c = cert[cert["variant"] == v]
            if len(c):
                a = float(c["omega0_limit_analytic_rad_s"].iloc[0])
                s += f"; analytic (certified, linearised) limit {a:.4g} rad/s"
        lim[v] = (a, last_ok, first_fail)
        ev.append(s)
    text = ("; ".join(ev) + ". “Fails” = diverged or lost contact (bounded limit cycle with RMS "
            "force errors of 10²–10³ N). The paper's grid is read as 100 rad/s steps, so its "
            "claim means a limit in [800, 900) rad/s.")
    main = {k: _variants(d, k) for k in ("pd", "hinf", "h2")}
    have = [main[k][0] for k in ("pd", "hinf", "h2") if main[k]]

    def consistent(v):
        a, _, _ = lim[v]
        return np.isfinite(a) and 800.0 <= a < 900.0

    if not main["hinf"] or not main["h2"]:
        verdict = "not checked (H∞/H2 unavailable)"
    else:
        vals = [consistent(v) for v in have]
        if not any(np.isfinite(lim[v][0]) for v in have):
            verdict = "not checked (no certified limits)"
        elif all(vals):
            verdict = "reproduced (certified limits)"
        elif not any(vals):
            verdict = "contradicted"
        else:
            verdict = ("partly: the certified limit is in [800, 900) rad/s for "
                       + ", ".join(labels.get(v, v) for v, ok in zip(have, vals) if ok)
                       + "; not for " + ", ".join(f"{labels.get(v, v)} ({lim[v][0]:.0f})"
                                                  for v, ok in zip(have, vals) if not ok))
        sim_above = [labels.get(v, v) for v in have if np.isfinite(lim[v][1]) and lim[v][1] > 800]
        if sim_above:
            verdict += ("; the nonlinear simulation still works above 800 rad/s for "
                        + ", ".join(sim_above))
    pdv = main["pd"]
    if len(pdv) > 1 and len({consistent(v) for v in pdv}) > 1:
        verdict += "; for PD it depends on reading δ (" + ", ".join(
            f"{labels.get(v, v)}: {lim[v][0]:.0f}" for v in pdv) + " rad/s)"
    return _row("limit800", text, verdict)


def _monotone(tau, labels):
    d = _ok(tau[np.isclose(tau["omega0_rad_s"], 400.0)])
    if d.empty:
        return _row("monotone_tau", "no τ_m sweep at ω0 = 400 rad/s", "not checked")
    ev, mono = [], {}
    for v, g in d.groupby("variant", sort=False):
        g = g.sort_values("tau_m_s")
        ok = True
        parts = []
        for m, name, scale, unit in (("rms_position_m", "position", 1e6, " µm"),
                                     ("rms_force_N", "force", 1.0, " N")):
            y = g[m].to_numpy(float) * scale
            y = np.where(g["status"].isin([s.value for s in BOUNDED_STATUSES]), y, np.inf)  # diverged = unbounded
            dif = np.diff(y)
            inc = bool(np.all((dif > 0) | (np.isinf(y[1:]) & np.isinf(y[:-1]))))
            ok &= inc
            fin = y[np.isfinite(y)]
            parts.append(f"{name} {'increasing' if inc else 'NOT monotone'}"
                         + (f" ({fin[0]:.3g} → {fin[-1]:.3g}{unit})" if len(fin) else ""))
        mono[v] = ok
        bad = [(t, _status_of(r)) for t, (_, r) in zip(g["tau_m_s"], g.iterrows())
               if _status_of(r) != "stable"]
        if bad:
            parts.append("; ".join(f"{_STATUS_WORDS.get(st, st)} at τ_m = "
                                   + ", ".join(f"{t * 1e3:.3g}" for t, s2 in bad if s2 == st)
                                   + " ms" for st in dict.fromkeys(s2 for _, s2 in bad)))
        ev.append(f"{labels.get(v, v)}: " + ", ".join(parts))
    taus = sorted(d["tau_m_s"].unique())
    text = (f"τ_m from {taus[0] * 1e3:.3g} to {taus[-1] * 1e3:.3g} ms ({len(taus)} values; "
            "unstable counted as unbounded): " + "; ".join(ev))
    hv = _variants(d, "hinf")
    if not hv:
        others = [v for v in mono if v.startswith("pd")]
        verdict = "not checked (H∞ unavailable)"
        if others:
            verdict += "; PD: " + ("monotone" if all(mono[v] for v in others) else "not monotone")
        return _row("monotone_tau", text, verdict)
    verdict = "reproduced" if mono[hv[0]] else "contradicted"
    not_mono = [labels.get(v, v) for v, m in mono.items() if not m]
    if not_mono and mono[hv[0]]:
        verdict += " for H∞ (not monotone: " + ", ".join(not_mono) + ")"
    return _row("monotone_tau", text, verdict)


def _dimensions(designs):
    want = {"pd": 2, "hinf": 6, "h2": 8}
    if designs is None or designs.empty:
        return _row("dimensions", "no designs", "not checked")
    ev, got = [], {}
    for _, r in designs.iterrows():
        k = r["controller"]
        if k in want and k not in got and np.isfinite(r.get("dimension", np.nan)):
            got[k] = int(r["dimension"])
            ev.append(f"{r['label']}: order {int(r['order'])} per axis, dimension "
                      f"{int(r['dimension'])} (paper {want[k]})")
    text = "; ".join(ev) + ". Dimension = 2 axes × per-axis order."
    if set(got) != set(want):
        return _row("dimensions", text, f"not checked for {sorted(set(want) - set(got))}"
                    + ("; PD matches" if got.get("pd") == 2 else ""))
    bad = [k for k in want if got[k] != want[k]]
    return _row("dimensions", text, "reproduced" if not bad else
                "contradicted for " + ", ".join(bad))


def _theta2(th, labels):
    d = th[_works(th)] if len(th) else th
    if d.empty or d["theta2_kg_m"].nunique() < 2:
        return _row("theta2", "no θ2 sweep", "not checked")
    ev = []
    for (v, w), g in d.groupby(["variant", "omega0_rad_s"], sort=False):
        g = g.set_index("theta2_kg_m")
        if 5.0 in g.index and 10.0 in g.index:
            rp = g.loc[5.0, "rms_position_m"] / g.loc[10.0, "rms_position_m"] - 1
            rf = g.loc[5.0, "rms_force_N"] / g.loc[10.0, "rms_force_N"] - 1
            ev.append(f"{labels.get(v, v)} at {w:g} rad/s: position {rp:+.1%}, force {rf:+.1%}")
    for _, r in th.iterrows():
        if _status_of(r) != "stable":
            ev.append(f"{labels.get(r['variant'], r['variant'])} at {r['omega0_rad_s']:g} rad/s, "
                      f"θ2 = {r['theta2_kg_m']:g}: {_STATUS_WORDS.get(_status_of(r), r['status'])}"
                      " (not compared)")
    return _row("theta2", "RMS change for θ2 = 5 relative to θ2 = 10: " + "; ".join(ev),
                "sensitivity (informational)")


def _eps_w2(sens):
    if not sens or not sens.get("rows"):
        return _row("eps_w2", "no ε/W2 sensitivity results", "not checked")
    d = sens["defaults"]
    loop_band = next(i for i, (lo, hi) in enumerate(sens["bands_rel"])
                     if lo <= 1.0 <= hi)
    ev, bad = [], []
    for param, name in (("eps_rel", "ε"), ("w2_rel", "W2")):
        rows = [r for r in sens["rows"] if r["varied"] == param and r.get("bands")
                and not r["is_default"] and (math.isclose(r["value_rel"], 10 * d[param])
                                             or math.isclose(r["value_rel"], 0.1 * d[param]))]
        if not rows:
            continue
        k = max(r["bands"][loop_band]["magnitude_pct"] for r in rows)
        lo_band = max(r["bands"][0]["magnitude_pct"] for r in rows)
        rms = max(abs(r[f"theta2_{t:g}"]["rms_force_change_pct"] or 0.0)
                  for r in rows for t in sens["theta2s_kg_m"])
        ev.append(f"{name} ×10 and ×0.1: |K| in {sens['bands_rel'][loop_band][0]:g}–"
                  f"{sens['bands_rel'][loop_band][1]:g} ω0 ±{k:.2g} %, below "
                  f"{sens['bands_rel'][0][1]:g} ω0 up to {lo_band:.0f} %, RMS force error "
                  f"±{rms:.2g} %")
        if k > _PERCEPTIBLE_PCT or rms > _PERCEPTIBLE_PCT:
            bad.append(name)
    if not ev:
        return _row("eps_w2", "no decade around the default in the results", "not checked")
    text = ("; ".join(ev) + f" (perceptible: above {_PERCEPTIBLE_PCT:g} % of the RMS force error "
            f"or of |K| near ω0)")
    return _row("eps_w2", text, "reproduced" if not bad else
                "partly: perceptible for " + ", ".join(bad))


def check_claims(results: pd.DataFrame, designs: pd.DataFrame | None = None,
                 certified: pd.DataFrame | None = None, sensitivity: dict | None = None
                 ) -> pd.DataFrame:
    """Check the paper's claims against a study's results.

    Parameters
    ----------
    results : DataFrame
        :func:`run_study` output with sweeps ``omega0``, ``tau`` and (optionally) ``theta2``.
    designs : DataFrame, optional
        Design summary (``controller``, ``label``, ``order``, ``dimension``).
    certified : DataFrame, optional
        :func:`certified_margins` output.
    sensitivity : dict, optional
        :func:`rtverify.study._sensitivity.eps_w2_sensitivity` output (the ``eps_w2`` claim;
        "not checked" without it).

    Returns
    -------
    pandas.DataFrame
        ``claim_id``, ``claim``, ``evidence``, ``verdict`` (one row per entry of ``CLAIMS``).
    """
    labels = dict(zip(results["variant"], results["label"]))
    om = results[results["sweep"] == "omega0"]
    tau = results[results["sweep"] == "tau"]
    th = results[results["sweep"] == "theta2"]
    rows = [_magnitudes(om, labels), _ranking(om, labels), _limit(om, labels, certified),
            _monotone(tau, labels), _dimensions(designs), _theta2(th, labels),
            _eps_w2(sensitivity)]
    return pd.DataFrame(rows, columns=["claim_id", "claim", "evidence", "verdict"])
