"""The realistic refutation scenario: stiffness uncertainty, sampled-data control, sensor noise,
drive limits (beyond the paper's idealised evaluation).

The criterion (documented in docs/refute.md, "Realistic scenario", before the run):

* **conditions** — true K_e ∈ ``stiffness_N_per_m`` (the law keeps the nominal 10⁶ N/m),
  the force controller sampled at each T_s ∈ ``sample_period_s`` with zero-order hold and a
  computation delay of ``delay_samples``, discretised by Tustin prewarped at the design's
  closed-loop bandwidth ω_b (capped at ``prewarp_cap`` · π/T_s), force-sensor noise
  σ ∈ ``noise_std_N`` held per sample (one reading per T_s) with every seed, the drive limits
  ``torque_limit``, τ_m ∈ ``tau_m_s``;
* **qualification at T_s** — (i) screen: the exactly discretised frozen sampled loop
  (``rtverify.certify.sampled_loop_matrix``) has spectral radius < 1 at every member of the
  grid τ_m ∈ {τ_lo, mid, τ_hi} × K_e × ``kappa_points`` configurations κ' (floating point:
  it only decides what is simulated); (ii) every simulation at that T_s (every τ_m, K_e, σ,
  seed) is stable with contact kept; (iii) proof: at every K_e the sampled-data certificate
  (:func:`rtverify.certify.sampled_certificate`: exact ZOH discretisation of plant and lag
  in arb ball arithmetic, a discrete Lyapunov certificate per sub-box) is ``certified``
  over the whole interval [τ_lo, τ_hi] × every configuration κ' of that surface, within a
  budget of ``certificate_max_boxes`` sub-boxes. A design passing (i)–(ii) but not (iii)
  is *screened only*: it is reported with the certificate's reason, and the verdicts are
  computed twice, on the proven designs (the headline) and on the screened ones;
* **ranking at T_s** — the worst-case RMS normal force error over all runs at T_s, and the
  noise amplification: the worst-case RMS of the prismatic drive command caused by the noise
  (the run minus its noise-free twin) per newton of σ; the Pareto front of the two;
* **verdicts** — "dynamic controllers beat PD" (the best qualified non-PD design's
  worst-case error is lower than the best qualified PD-family design's by more than
  ``beat_rtol``) and "H∞/H2 beat PD" (the same for the best H∞/H2 design); per T_s and, for the
  sensitivity, per condition (T_s, σ, K_e): the same evaluation restricted to that slice.

The pure functions (:func:`evaluate_members`, :func:`pareto_front`, :func:`slice_verdict`,
:func:`verdict_flips`) make the criterion checkable on hand-made tables.
"""

from __future__ import annotations

import hashlib
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from rtverify.model import EvaluationConditions, StudyParams
from rtverify.refute._config import RealisticConfig
from rtverify.refute._run import (_Cache, _design_member, _fc_from_row, _fc_to_row, _f,
                                  _key, _salt, _simulate_all, controller_key)
from rtverify.refute.candidates import closed_loop_bandwidth, get_candidate

__all__ = ["run_realistic", "RealisticRefutation", "evaluate_members", "pareto_front",
           "slice_verdict", "verdict_flips", "member_conditions", "STATEMENTS", "PD_FAMILY"]

#: Family of the baseline designs (the paper's PD and the free-gain PD).
PD_FAMILY = "pd"
#: Families counted as H∞/H2.
HINF_H2 = ("hinf", "h2")
#: The two statements whose sensitivity is reported.
STATEMENTS = ("dynamic_beats_pd", "hinf_h2_beats_pd")
#: Index of the prismatic drive in the drive-command arrays.
_F = 0


def _realistic_salt() -> str:
    from rtverify.study._spec import source_digest

    h = hashlib.sha256(_salt().encode())
    h.update(source_digest(("rtverify.refute._realistic",)).encode())
    return h.hexdigest()


def prewarp_rad_s(config: RealisticConfig, bandwidth_rad_s: float, sample_period_s: float):
    """Tustin prewarping frequency (rad/s) of a design at T_s, or None (see the module doc)."""
    if config.discretisation != "tustin" or config.prewarp is None:
        return None
    cap = config.prewarp_cap * math.pi / sample_period_s
    if config.prewarp == "bandwidth":
        w = bandwidth_rad_s if math.isfinite(bandwidth_rad_s) else cap
        return float(min(w, cap))
    return float(config.prewarp)


def member_conditions(config: RealisticConfig, bandwidth_rad_s: float, sample_period_s: float,
                      stiffness_N_per_m: float, noise_std_N: float,
                      seed: int) -> EvaluationConditions:
    """The evaluation conditions of one run of a design of closed-loop bandwidth ω_b."""
    return EvaluationConditions(
        stiffness_N_per_m=stiffness_N_per_m, sample_period_s=sample_period_s,
        delay_samples=config.delay_samples, discretisation=config.discretisation,
        prewarp_rad_s=prewarp_rad_s(config, bandwidth_rad_s, sample_period_s),
        noise_std_N=noise_std_N, seed=int(seed),
        torque_limit=config.torque_limit)


def _spectral_radius(kd, config, K, params, kappa_range) -> float:
    """Largest spectral radius of the frozen sampled loop of the discrete controller ``kd``
    over τ_m × κ' ∈ ``kappa_range`` (1/s², at the true K_e) (float screen)."""
    from rtverify.certify import sampled_loop_matrix

    K_nom = params.environment.stiffness_N_per_m
    k0, k1 = kappa_range
    taus = sorted({min(config.tau_m_s), 0.5 * (min(config.tau_m_s) + max(config.tau_m_s)),
                   max(config.tau_m_s)})
    rho = 0.0
    for kap in np.linspace(k0, k1, config.kappa_points):
        for t in taus:
            M = sampled_loop_matrix(kd, t, kap, stiffness_ratio=K / K_nom,
                                    delay_samples=config.delay_samples)
            rho = max(rho, float(np.max(np.abs(np.linalg.eigvals(M)))))
    return rho


# ============================================================================ pure criterion
def pareto_front(error, gain) -> np.ndarray:
    """Non-dominated points of two objectives, both minimised.

    A point is dominated when another is ≤ in both objectives and < in at least one. NaN
    points are never on the front and dominate nothing.

    Parameters
    ----------
    error, gain : array_like, shape (n,)

    Returns
    -------
    ndarray of bool, shape (n,)
    """
    e = np.asarray(error, float)
    g = np.asarray(gain, float)
    ok = np.isfinite(e) & np.isfinite(g)
    front = ok.copy()
    for i in np.flatnonzero(ok):
        for j in np.flatnonzero(ok):
            if j != i and e[j] <= e[i] and g[j] <= g[i] and (e[j] < e[i] or g[j] < g[i]):
                front[i] = False
                break
    return front


def evaluate_members(members: pd.DataFrame, stability: pd.DataFrame, sims: pd.DataFrame,
                     expected_runs: int, *, require_certificate: bool = True) -> pd.DataFrame:
    """Qualify and score every member on one slice of conditions (pure function).

    Parameters
    ----------
    members : DataFrame
        ``member_id``, ``candidate``, ``family`` (one row per design).
    stability : DataFrame
        ``member_id``, ``spectral_radius`` of the slice (one row per K_e of the slice) and,
        when ``require_certificate``, ``certificate`` (the sampled-data certificate's status,
        or None where none was computed) and ``certificate_reason``.
    sims : DataFrame
        The slice's runs: ``member_id``, ``stable``, ``contact_lost``, ``rms_force_N``,
        ``noise_std_N``, ``rms_noise_drive_F_N``, ``saturated_F``, ``saturated_M``.
    expected_runs : int
        Runs a member must have in the slice (every τ_m, K_e, σ, seed of it).
    require_certificate : bool
        Qualify only members whose certificate is ``certified`` at every K_e of the slice
        (False: the screen and the runs suffice).

    Returns
    -------
    DataFrame
        ``members`` plus ``max_spectral_radius``, ``n_runs``, ``worst_rms_force_N``,
        ``noise_gain`` (worst RMS noise-caused prismatic command per N of σ, N/N),
        ``saturated_samples``, ``screened`` (screen and runs passed), ``certificate``
        (``certified`` when every K_e of the slice is, else the status of the first that is
        not: ``unstable`` / ``not_certified`` / None), ``qualified``, ``reason``.
    """
    if require_certificate and "certificate" not in stability.columns:
        raise ValueError("`stability` needs a 'certificate' column when "
                         "require_certificate=True")
    out = []
    for _, m in members.iterrows():
        mid = m["member_id"]
        st = stability[stability["member_id"] == mid]
        rho = float(st["spectral_radius"].max()) if len(st) else math.nan
        g = sims[sims["member_id"] == mid]
        why = []
        if not (rho < 1.0):
            why.append("sampled loop not Schur (spectral radius "
                       f"{rho:.4g})" if math.isfinite(rho) else "no design")
        ok_runs = (len(g) == expected_runs and bool(g["stable"].astype(bool).all())
                   and not bool(g["contact_lost"].astype(bool).any()))
        if not why and not ok_runs:
            bad = int((~g["stable"].astype(bool) | g["contact_lost"].astype(bool)).sum())
            why.append(f"simulation ({bad} of {len(g)} runs unstable or lost contact)"
                       if len(g) == expected_runs else
                       f"simulation ({len(g)} of {expected_runs} runs)")
        screened = not why
        cert = None
        if "certificate" in st.columns and len(st):
            bad = st[st["certificate"] != "certified"].sort_values(
                "stiffness_N_per_m" if "stiffness_N_per_m" in st.columns else "member_id")
            cert = "certified" if bad.empty else bad["certificate"].iloc[0]
            if require_certificate and screened and not bad.empty:
                b = bad.iloc[0]
                at = (f" at K_e = {float(b['stiffness_N_per_m']):.6g} N/m"
                      if "stiffness_N_per_m" in bad.columns else "")
                why.append(f"sampled-data certificate {b['certificate'] or 'not computed'}"
                           f"{at}" + (f" ({b['certificate_reason']})"
                                      if "certificate_reason" in bad.columns
                                      and isinstance(b["certificate_reason"], str)
                                      and b["certificate_reason"] else ""))
        good = not why
        gain = math.nan
        if good and len(g):
            sig = g["noise_std_N"].astype(float)
            gain = (g["rms_noise_drive_F_N"].astype(float) / sig.where(sig > 0)).max()
        out.append(dict(m, max_spectral_radius=rho, n_runs=int(len(g)),
                        worst_rms_force_N=float(g["rms_force_N"].astype(float).max())
                        if good else math.nan,
                        noise_gain=float(gain) if good else math.nan,
                        saturated_samples=int(g[["saturated_F", "saturated_M"]].sum().sum())
                        if len(g) else 0,
                        screened=screened, certificate=cert,
                        qualified=good, reason="; ".join(why)))
    return pd.DataFrame(out)


def slice_verdict(scored: pd.DataFrame, beat_rtol: float) -> dict:
    """The two statements on one evaluated slice (output of :func:`evaluate_members`).

    "X beats PD" holds when the best qualified X design has a worst-case RMS force error
    below (1 − ``beat_rtol``) × that of the best qualified PD-family design. When no PD design
    qualifies but an X design does, X beats PD (PD cannot meet the conditions at all); when
    no X design qualifies the statement is False; when neither qualifies it is None (no
    answer).

    Returns
    -------
    dict
        ``best_pd``, ``best_dynamic``, ``best_hinf_h2`` (member id, error, noise gain or
        None), ``dynamic_beats_pd``, ``hinf_h2_beats_pd`` (True / False / None),
        ``factor_dynamic``, ``factor_hinf_h2`` (PD error / X error), ``pd_on_front``.
    """
    q = scored[scored["qualified"].astype(bool)].sort_values(["worst_rms_force_N",
                                                              "member_id"], kind="mergesort")

    def best(mask):
        g = q[mask(q)]
        if g.empty:
            return None
        r = g.iloc[0]
        return {"member_id": r["member_id"], "candidate": r["candidate"],
                "family": r["family"], "worst_rms_force_N": float(r["worst_rms_force_N"]),
                "noise_gain": float(r["noise_gain"])}

    pd_best = best(lambda d: d["family"] == PD_FAMILY)
    dyn = best(lambda d: d["family"] != PD_FAMILY)
    hh = best(lambda d: d["family"].isin(HINF_H2))
    out = {"best_pd": pd_best, "best_dynamic": dyn, "best_hinf_h2": hh,
           "n_qualified": int(len(q))}
    for name, x in (("dynamic", dyn), ("hinf_h2", hh)):
        if x is None:
            holds = None if pd_best is None else False
            factor = None
        elif pd_best is None:
            holds, factor = True, math.inf
        else:
            factor = pd_best["worst_rms_force_N"] / x["worst_rms_force_N"]
            holds = bool(x["worst_rms_force_N"] < (1.0 - beat_rtol) * pd_best["worst_rms_force_N"])
        out[f"{name}_beats_pd"] = holds
        out[f"factor_{name}"] = factor
    if len(q):
        front = pareto_front(q["worst_rms_force_N"], q["noise_gain"])
        on = set(q["member_id"][front])
        out["pd_on_front"] = (None if pd_best is None else
                              bool(any(i in on for i in q[q["family"] == PD_FAMILY]["member_id"])))
    else:
        out["pd_on_front"] = None
    return out


def verdict_flips(table: pd.DataFrame, axes, statements=STATEMENTS) -> pd.DataFrame:
    """Where a statement's answer changes along one axis, the other axes held fixed.

    Parameters
    ----------
    table : DataFrame
        One row per condition: the ``axes`` columns and the ``statements`` columns
        (True / False / None; None is its own answer, "no answer").
    axes : sequence of str
    statements : sequence of str

    Returns
    -------
    DataFrame
        ``statement``, ``axis``, ``at`` (the other axes' values, as text), ``from_value``,
        ``to_value`` (adjacent axis values, ascending), ``from_answer``, ``to_answer``.
    """
    rows = []
    axes = list(axes)
    for st in statements:
        for ax in axes:
            others = [a for a in axes if a != ax]
            groups = table.groupby(others, sort=True) if others else [((), table)]
            for key, g in groups:
                key = key if isinstance(key, tuple) else (key,)
                g = g.sort_values(ax)
                vals, ans = g[ax].tolist(), [_answer(x) for x in g[st]]
                for i in range(1, len(vals)):
                    if ans[i] != ans[i - 1]:
                        rows.append({"statement": st, "axis": ax,
                                     "at": ", ".join(f"{a}={_g(v)}" for a, v in zip(others, key)),
                                     "from_value": vals[i - 1], "to_value": vals[i],
                                     "from_answer": ans[i - 1], "to_answer": ans[i]})
    return pd.DataFrame(rows, columns=["statement", "axis", "at", "from_value", "to_value",
                                       "from_answer", "to_answer"])


def _answer(x) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    if isinstance(x, str):
        return x
    return "yes" if bool(x) else "no"


def _g(v) -> str:
    return f"{v:.6g}" if isinstance(v, (float, np.floating)) else str(v)


# ============================================================================ certificates
def _sampled_cert_worker(item, params):
    """Worker: the sampled-data certificate of one (design, T_s, K_e) as a row.

    Without the vertex-SDP fallback (each failed sub-box would cost a Clarabel solve): a
    sub-box test then takes milliseconds, so a larger sub-box budget is cheaper; with the
    budget probe (designs whose centre box of 1/max_boxes is not certified stop at once).
    """
    from rtverify.certify import sampled_certificate

    ctrl, T, K, tau_lo, tau_hi, d, disc, wp, max_boxes = item
    r = sampled_certificate(_fc_from_row(ctrl), (tau_lo, tau_hi), T, delay_samples=d,
                            discretisation=disc, prewarp_rad_s=wp,
                            stiffness_range_N_per_m=(K, K), params=params, common=False,
                            max_boxes=max_boxes, vertex_sdp=False, probe=True)
    return {"status": r.status, "reason": r.reason, "boxes": int(r.boxes),
            "wall_s": float(r.wall_s), "witness": r.witness}


def _certificates(todo, config, params, store, salt, jobs, scheduler, progress):
    """Certificate rows for ``todo`` = [(controller, T_s, K_e, ω_p)], through the cache."""
    from rtverify._progress import progress_bar
    from rtverify.study._executors import map_unordered

    tau = (float(min(config.tau_m_s)), float(max(config.tau_m_s)))
    out, work = {}, []
    for i, (c, T, K, wp) in enumerate(todo):
        key = _key("sampled_certificate", {
            "ctrl": controller_key(c), "T": _f(T), "K": _f(K), "tau": [_f(t) for t in tau],
            "d": config.delay_samples, "disc": config.discretisation,
            "wp": None if wp is None else _f(wp), "max_boxes": config.certificate_max_boxes,
            "vertex_sdp": False, "probe": True,
            "params": repr(params)}, salt)
        row = store.get(key)
        if row is not None:
            out[i] = row
        else:
            work.append((i, key, (_fc_to_row(c), float(T), float(K), *tau,
                                  config.delay_samples, config.discretisation, wp,
                                  config.certificate_max_boxes)))
    bar = progress_bar(len(todo), "certificates", enabled=progress, unit="cert")
    bar.update(len(todo) - len(work))
    for idx, row in map_unordered(_sampled_cert_worker, [w[2] for w in work], args=(params,),
                                  jobs=jobs, scheduler=scheduler):
        i, key, _ = work[idx]
        store.put(key, row)
        out[i] = row
        bar.update(1)
    bar.close()
    store.flush()
    return [out[i] for i in range(len(todo))]


# ============================================================================ run
@dataclass(frozen=True)
class RealisticRefutation:
    """The computed realistic scenario (nothing written yet).

    Attributes
    ----------
    members : DataFrame
        One row per (design, T_s): qualification, scores, Pareto flag, rank.
    stability : DataFrame
        Spectral radius per (design, T_s, K_e).
    simulations : DataFrame
        One row per run.
    sensitivity : DataFrame
        One row per condition (T_s, σ, K_e): the two statements and the best designs.
    flips : DataFrame
        Where a statement's answer changes (:func:`verdict_flips`).
    summary : dict
    """

    members: pd.DataFrame
    stability: pd.DataFrame
    simulations: pd.DataFrame
    sensitivity: pd.DataFrame
    flips: pd.DataFrame
    summary: dict


def _member_table(members) -> pd.DataFrame:
    return pd.DataFrame([{"member_id": m.member_id, "candidate": m.candidate,
                          "family": m.family, "order": m.controller.order
                          if m.controller is not None else -1,
                          "design_error": m.error} for m in members])


def run_realistic(config: RealisticConfig, cache_dir=None, *, jobs: int | None = None,
                  scheduler=None, params: StudyParams | None = None,
                  progress: bool = True) -> RealisticRefutation:
    """Run the realistic refutation scenario of ``config`` (designs, screen, runs, verdicts).

    Parameters
    ----------
    config : RealisticConfig
        From :func:`rtverify.refute.load_realistic_config`.
    cache_dir : path-like, optional
        Row cache directory (designs and simulations; None: no persistent cache). A re-run
        computes only what is missing (resumable).
    jobs : int, optional
        Local worker processes for the simulations (default: all usable cores).
    scheduler : str or dask.distributed.Client, optional
        Run the simulations on this Dask cluster instead.
    params : StudyParams, optional
    progress : bool

    Returns
    -------
    RealisticRefutation
    """
    t_start = time.perf_counter()
    timings: dict = {}
    params = StudyParams() if params is None else params
    salt = _realistic_salt()
    store = _Cache(Path(cache_dir) if cache_dir is not None else None)
    opt_kw = dict(config.simulation, max_position_error_m=0.05, max_force_error_N=1.0e4)

    t0 = time.perf_counter()
    members = []
    for cg in config.candidates:
        cand = get_candidate(cg.name)
        seen = set()
        for p in cg.params:
            m = _design_member(cand, dict(p), None, store, salt)
            if m.member_id not in seen:
                seen.add(m.member_id)
                members.append(m)
    store.flush()
    timings["design"] = time.perf_counter() - t0
    designed = [m for m in members if m.controller is not None]
    bw = {m.member_id: closed_loop_bandwidth(m.controller) for m in designed}

    t0 = time.perf_counter()
    from rtverify.certify import discretise_controller, kappa_range_at_stiffness

    kap = {K: kappa_range_at_stiffness(K, params) for K in config.stiffness_N_per_m}
    stab = []
    for m in designed:
        for T in config.sample_period_s:
            try:
                kd = discretise_controller(m.controller, T, config.discretisation,
                                           prewarp_rad_s(config, bw[m.member_id], T))
            except Exception:  # noqa: BLE001 - recorded as NaN: not qualified
                kd = None
            for K in config.stiffness_N_per_m:
                try:
                    rho = math.nan if kd is None else _spectral_radius(kd, config, K, params,
                                                                             kap[K])
                except Exception:  # noqa: BLE001
                    rho = math.nan
                stab.append({"member_id": m.member_id, "sample_period_s": T,
                             "stiffness_N_per_m": K, "spectral_radius": rho})
    stab_df = pd.DataFrame(stab)
    timings["screen"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    runs, meta = [], []
    for m in designed:
        for T in config.sample_period_s:
            for K in config.stiffness_N_per_m:
                r = stab_df[(stab_df["member_id"] == m.member_id)
                            & (stab_df["sample_period_s"] == T)
                            & (stab_df["stiffness_N_per_m"] == K)]["spectral_radius"].iloc[0]
                if not (r < 1.0):
                    continue            # not Schur: excluded at this (T_s, K_e), not simulated
                # τ_m outside σ and seed: the runs sharing a noise-free twin are adjacent
                for tau in config.tau_m_s:
                    for sigma in config.noise_std_N:
                        for seed in (config.seeds if sigma > 0 else config.seeds[:1]):
                            cond = member_conditions(config, bw[m.member_id], T, K, sigma, seed)
                            runs.append((m.controller, tau, cond))
                            meta.append({"member_id": m.member_id, "sample_period_s": T,
                                         "stiffness_N_per_m": K, "noise_std_N": sigma,
                                         "seed": seed, "tau_m_s": tau,
                                         "prewarp_rad_s": cond.prewarp_rad_s})
    rows = _simulate_all(runs, params, opt_kw, store, salt, jobs, progress, "realistic",
                         scheduler=scheduler)
    timings["simulate"] = time.perf_counter() - t0
    sims = pd.DataFrame([dict(mt, **_flat(r)) for mt, r in zip(meta, rows)])
    if sims.empty:
        sims = pd.DataFrame(columns=list(meta[0]) if meta else ["member_id"])
    store.flush()

    # proof: the sampled-data certificate of every (design, T_s, K_e) that passed the screen
    # and all of its runs (the only ones that can qualify)
    t0 = time.perf_counter()
    by_id = {m.member_id: m for m in designed}
    ok_slice = set()
    if len(sims):
        g = sims.groupby(["member_id", "sample_period_s", "stiffness_N_per_m"])
        for k, grp in g:
            if bool(grp["stable"].astype(bool).all()) and \
                    not bool(grp["contact_lost"].astype(bool).any()):
                ok_slice.add(k)
    cert_idx, cert_todo = [], []
    for i, r in stab_df.iterrows():
        k = (r["member_id"], r["sample_period_s"], r["stiffness_N_per_m"])
        if r["spectral_radius"] < 1.0 and k in ok_slice:
            T = r["sample_period_s"]
            cert_idx.append(i)
            cert_todo.append((by_id[k[0]].controller, T, k[2],
                              prewarp_rad_s(config, bw[k[0]], T)))
    cert_rows = _certificates(cert_todo, config, params, store, salt, jobs, scheduler,
                              progress)
    stab_df["certificate"] = None
    stab_df["certificate_reason"] = ""
    stab_df["certificate_boxes"] = 0
    stab_df["certificate_wall_s"] = math.nan
    for i, cr in zip(cert_idx, cert_rows):
        stab_df.at[i, "certificate"] = cr["status"]
        stab_df.at[i, "certificate_reason"] = cr["reason"]
        stab_df.at[i, "certificate_boxes"] = int(cr["boxes"])
        stab_df.at[i, "certificate_wall_s"] = float(cr["wall_s"])
    timings["certify"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    mdf = _member_table(members)
    n_seeds = {s: (len(config.seeds) if s > 0 else 1) for s in config.noise_std_N}
    per_T = []
    for T in config.sample_period_s:
        st = stab_df[stab_df["sample_period_s"] == T]
        sm = sims[sims["sample_period_s"] == T] if len(sims) else sims
        expected = (len(config.tau_m_s) * len(config.stiffness_N_per_m)
                    * sum(n_seeds.values()))
        sc = evaluate_members(mdf, st, sm, expected)
        scr = evaluate_members(mdf, st, sm, expected, require_certificate=False)
        sc["screened_worst_rms_force_N"] = scr["worst_rms_force_N"].to_numpy()
        sc["screened_noise_gain"] = scr["noise_gain"].to_numpy()
        sc.insert(1, "sample_period_s", T)
        q = sc["qualified"].astype(bool)
        sc["pareto"] = False
        sc.loc[q, "pareto"] = pareto_front(sc.loc[q, "worst_rms_force_N"],
                                           sc.loc[q, "noise_gain"])
        sc["rank"] = np.nan
        order = sc[q].sort_values(["worst_rms_force_N", "member_id"], kind="mergesort").index
        sc.loc[order, "rank"] = np.arange(1, len(order) + 1)
        sc["bandwidth_rad_s"] = sc["member_id"].map(bw)
        v = slice_verdict(sc, config.beat_rtol)
        v_scr = slice_verdict(scr, config.beat_rtol)
        per_T.append((T, sc, v, v_scr))
    members_df = pd.concat([sc for _, sc, _, _ in per_T], ignore_index=True)
    timings["evaluate"] = time.perf_counter() - t0

    # half-step check: every run of the leaders (proven and screened) at dt/2
    t0 = time.perf_counter()
    step = _half_step_check(config, per_T, sims, runs, meta, params, opt_kw, store, salt,
                            jobs, progress, scheduler)
    timings["step_check"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    sens = []
    for T in config.sample_period_s:
        for sigma in config.noise_std_N:
            for K in config.stiffness_N_per_m:
                st = stab_df[(stab_df["sample_period_s"] == T)
                             & (stab_df["stiffness_N_per_m"] == K)]
                sm = sims[(sims["sample_period_s"] == T) & (sims["noise_std_N"] == sigma)
                          & (sims["stiffness_N_per_m"] == K)] if len(sims) else sims
                n_exp = len(config.tau_m_s) * n_seeds[sigma]
                v = slice_verdict(evaluate_members(mdf, st, sm, n_exp), config.beat_rtol)
                vs = slice_verdict(evaluate_members(mdf, st, sm, n_exp,
                                                    require_certificate=False),
                                   config.beat_rtol)
                row = _sens_row(T, sigma, K, params, v)
                for stmt in STATEMENTS:
                    row[f"{stmt}_screened"] = vs[stmt]
                sens.append(row)
    sens_df = pd.DataFrame(sens)
    flips = verdict_flips(sens_df, ("sample_period_s", "noise_std_N", "stiffness_ratio"))
    timings["evaluate"] += time.perf_counter() - t0
    timings["total"] = time.perf_counter() - t_start

    done = stab_df[stab_df["certificate"].notna()]
    walls = done["certificate_wall_s"].astype(float)
    summary = {
        "config": config.as_dict(), "source": config.source,
        "criterion": {
            "conditions": "true K_e (law nominal), sampled force controller with ZOH and "
                          f"a {config.delay_samples}-sample delay, {config.discretisation} "
                          "discretisation, sensor noise held per sample, drive limits",
            "qualification": "screen: frozen sampled loop Schur on the tau_m x K_e x kappa "
                             "grid (float spectral radius < 1; decides what is simulated); "
                             "every run at T_s stable with contact kept; proof: at every "
                             "K_e the sampled-data certificate (arb enclosure of the exact "
                             "discretisation, discrete Lyapunov certificate per sub-box) "
                             "certified over [tau_lo, tau_hi] x every configuration",
            "verdict_basis": "verdict: designs with a proof; verdict_screened: designs "
                             "passing the screen and the runs (no proof)",
            "rank_on": "worst-case RMS normal force error over the runs at T_s; noise gain "
                       "= worst-case RMS noise-caused prismatic drive command per N of sigma",
            "beat_rtol": config.beat_rtol},
        "per_sample_period": [
            {"sample_period_s": T, "verdict": _json_verdict(v),
             "verdict_screened": _json_verdict(vs),
             "ranking": _ranking_records(sc), "n_members": int(len(sc)),
             "n_screened": int(sc["screened"].sum()),
             "n_qualified": int(sc["qualified"].sum()),
             "screened_only": _screened_only(sc)} for T, sc, v, vs in per_T],
        "sensitivity": [_json_sens(r) for r in sens],
        "flips": flips.to_dict(orient="records"),
        "certificates": {
            "n": int(len(done)),
            "certified": int((done["certificate"] == "certified").sum()),
            "not_certified": int((done["certificate"] == "not_certified").sum()),
            "unstable": int((done["certificate"] == "unstable").sum()),
            "wall_s_total": float(walls.sum()) if len(done) else 0.0,
            "wall_s_max": float(walls.max()) if len(done) else 0.0,
            "wall_s_median": float(walls.median()) if len(done) else 0.0,
            "max_boxes": config.certificate_max_boxes},
        "step_check": step,
        "n_members": len(members), "n_designed": len(designed),
        "n_runs": int(len(sims)), "n_runs_max": config.n_runs,
        "timings_s": timings, "cache": {"hits": store.hits, "misses": store.misses},
        "files": {},
    }
    return RealisticRefutation(members_df, stab_df, sims, sens_df, flips, summary)


def _half_step_check(config, per_T, sims, runs, meta, params, opt_kw, store, salt, jobs,
                     progress, scheduler) -> dict:
    """Re-run every run of the leaders at each T_s (the best PD, dynamic and H∞/H2 designs,
    proven and screened) at half the integration step; relative changes of the results."""
    half = dict(opt_kw, dt_s=opt_kw["dt_s"] / 2.0)
    leaders = {}
    for T, _, v, vs in per_T:
        for verdict in (v, vs):
            for k in ("best_pd", "best_dynamic", "best_hinf_h2"):
                if verdict[k] is not None:
                    leaders.setdefault((verdict[k]["member_id"], T), None)
    idx = [j for j, mt in enumerate(meta) if (mt["member_id"], mt["sample_period_s"]) in leaders]
    rows = _simulate_all([runs[j] for j in idx], params, half, store, salt, jobs, progress,
                         "half step", scheduler=scheduler) if idx else []
    half_df = pd.DataFrame([dict(meta[j], **_flat(r)) for j, r in zip(idx, rows)])
    full_df = sims.iloc[idx].reset_index(drop=True) if idx else sims.iloc[:0]

    def rel(a, b):
        a, b = np.asarray(a, float), np.asarray(b, float)
        return np.abs(a - b) / np.maximum(np.abs(b), 1e-9)

    out = []
    for (mid, T) in leaders:
        sel = ((full_df["member_id"] == mid) & (full_df["sample_period_s"] == T)).to_numpy()
        f, h = full_df[sel], half_df[sel]
        sig = f["noise_std_N"].astype(float).to_numpy()
        stable = bool(h["stable"].astype(bool).all() and not h["contact_lost"].astype(bool).any())
        d_force = float(np.max(rel(f["rms_force_N"], h["rms_force_N"])))
        d_noise = float(np.max(rel(f["rms_noise_drive_F_N"], h["rms_noise_drive_F_N"])))
        w, wh = float(f["rms_force_N"].max()), float(h["rms_force_N"].max())
        g = float(np.max(f["rms_noise_drive_F_N"].to_numpy(float) / sig))
        gh = float(np.max(h["rms_noise_drive_F_N"].to_numpy(float) / sig))
        out.append({"member_id": mid, "sample_period_s": T, "n_runs": int(sel.sum()),
                    "dt_used_s": sorted({float(x) for x in f["dt_used_s"]}),
                    "dt_used_half_s": sorted({float(x) for x in h["dt_used_s"]}),
                    "stable_at_half_step": stable,
                    "max_rel_change_rms_force": d_force,
                    "max_rel_change_noise_drive": d_noise,
                    "worst_rms_force_N": w, "worst_rms_force_N_half": wh,
                    "noise_gain": g, "noise_gain_half": gh,
                    "converged": bool(stable and max(d_force, d_noise) <= config.step_rtol)})
    return {"dt_s": opt_kw["dt_s"], "dt_half_s": half["dt_s"], "rtol": config.step_rtol,
            "n_runs": len(idx), "leaders": out,
            "max_rel_change": max([max(r["max_rel_change_rms_force"],
                                       r["max_rel_change_noise_drive"]) for r in out],
                                  default=0.0),
            "all_converged": all(r["converged"] for r in out)}


def _screened_only(sc: pd.DataFrame) -> list:
    """Designs passing the screen and the runs but without a proof, with the reason."""
    g = sc[sc["screened"].astype(bool) & ~sc["qualified"].astype(bool)]
    g = g.sort_values(["screened_worst_rms_force_N", "member_id"], kind="mergesort")
    return [{"member_id": r["member_id"], "family": r["family"],
             "certificate": r["certificate"], "reason": r["reason"],
             "worst_rms_force_N": _num(r["screened_worst_rms_force_N"]),
             "noise_gain": _num(r["screened_noise_gain"])} for _, r in g.iterrows()]


def _flat(r: dict) -> dict:
    cmd = r.get("rms_drive_command") or [None, None]
    noise = r.get("rms_noise_drive_command") or [None, None]
    sat = r.get("saturated_samples") or [0, 0]
    nan = lambda x: math.nan if x is None else float(x)  # noqa: E731
    return {"status": r["status"], "stable": bool(r["stable"]),
            "contact_lost": bool(r["contact_lost"]), "rms_force_N": nan(r["rms_force_N"]),
            "rms_position_m": nan(r["rms_position_m"]), "max_force_N": nan(r["max_force_N"]),
            "rms_drive_F_N": nan(cmd[0]), "rms_drive_M_Nm": nan(cmd[1]),
            "rms_noise_drive_F_N": nan(noise[0]), "rms_noise_drive_M_Nm": nan(noise[1]),
            "saturated_F": int(sat[0]), "saturated_M": int(sat[1]),
            "dt_used_s": r.get("dt_used_s")}


def _sens_row(T, sigma, K, params, v) -> dict:
    row = {"sample_period_s": T, "noise_std_N": sigma, "stiffness_N_per_m": K,
           "stiffness_ratio": K / params.environment.stiffness_N_per_m,
           "n_qualified": v["n_qualified"]}
    for s in STATEMENTS:
        row[s] = v[s]
    for k in ("pd", "dynamic", "hinf_h2"):
        b = v[f"best_{k}"]
        row[f"best_{k}"] = b["member_id"] if b else None
        row[f"best_{k}_rms_force_N"] = b["worst_rms_force_N"] if b else math.nan
        row[f"best_{k}_noise_gain"] = b["noise_gain"] if b else math.nan
    row["factor_dynamic"] = v["factor_dynamic"]
    row["factor_hinf_h2"] = v["factor_hinf_h2"]
    row["pd_on_front"] = v["pd_on_front"]
    return row


def _num(x):
    if x is None:
        return None
    x = float(x)
    return None if math.isnan(x) else ("inf" if math.isinf(x) else x)


def _json_sens(r: dict) -> dict:
    return {k: (_num(v) if isinstance(v, (float, np.floating)) else
                (bool(v) if isinstance(v, (bool, np.bool_)) else v)) for k, v in r.items()}


def _json_verdict(v: dict) -> dict:
    out = {}
    for k, x in v.items():
        if isinstance(x, dict):
            out[k] = {kk: (_num(vv) if isinstance(vv, (float, np.floating)) else vv)
                      for kk, vv in x.items()}
        elif isinstance(x, (float, np.floating)):
            out[k] = _num(x)
        else:
            out[k] = x
    return out


def _ranking_records(sc: pd.DataFrame) -> list:
    q = sc[sc["qualified"].astype(bool)].sort_values("rank")
    return [{"rank": int(r["rank"]), "member_id": r["member_id"], "candidate": r["candidate"],
             "family": r["family"], "order": int(r["order"]),
             "worst_rms_force_N": _num(r["worst_rms_force_N"]),
             "noise_gain": _num(r["noise_gain"]), "pareto": bool(r["pareto"]),
             "max_spectral_radius": _num(r["max_spectral_radius"]),
             "certificate": r["certificate"],
             "bandwidth_rad_s": _num(r["bandwidth_rad_s"]),
             "saturated_samples": int(r["saturated_samples"])} for _, r in q.iterrows()]
