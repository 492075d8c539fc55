"""Output of the refutation study: CSV tables, the LaTeX ranking table and section, the figure.

The numbers come from :func:`rtverify.refute.run_refutation`; this module only formats them.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from rtverify import _io
from rtverify._io import atomic_write_text
from rtverify.refute import BEAT_RTOL, CONVERGENCE_RTOL, Refutation, get_candidate
from rtverify.report._latex import Column, latex_escape, latex_table, latex_tt

__all__ = ["write_refutation", "load_refutation", "latex_ranking_table", "latex_section",
           "member_params_tex", "provenance_tex", "PARAMETER_TEX"]


def write_refutation(out_dir, result: Refutation, *, source: str | None = None,
                     data: bool = True) -> dict:
    """Write the refutation's tables, LaTeX section and figure into ``out_dir``.

    Parameters
    ----------
    out_dir : path-like
        Output directory (created): ``refute_members.csv``, ``refute_ranking.csv``,
        ``refute_ranking_bandwidth.csv``, ``refute_simulations.csv``, ``refute_table.tex``,
        ``refute_section.tex``, ``refute_tau_max.{png,pdf}`` and ``refute_summary.json``
        (the summary with the file names).
    result : rtverify.refute.Refutation
        The computed study (or one read back by :func:`load_refutation`).
    source : str, optional
        LaTeX phrase saying where the results come from (see :func:`latex_section`).
    data : bool
        Also write the CSV tables and the summary (False: only the LaTeX and the figure, to
        re-render results read by :func:`load_refutation`).

    Returns
    -------
    dict
        The written files by role (``"table"``, ``"section"``, ``"figure"``, ``"summary"``,
        and the CSV names); ``"figure_error"`` if the figure could not be drawn.
    """
    out = Path(out_dir)
    members_df, ranking, ranking_bw = result.members, result.ranking, result.ranking_bandwidth
    sims, summary = result.simulations, result.summary
    files = {}
    out.mkdir(parents=True, exist_ok=True)
    tables = [("refute_members.csv", members_df), ("refute_ranking.csv", ranking),
              ("refute_ranking_bandwidth.csv", ranking_bw), ("refute_simulations.csv", sims)]
    for name, df in tables if data else ():
        atomic_write_text(out / name, df.to_csv(index=False))
        files[name] = name
    table = latex_ranking_table(ranking, ranking_bw, summary)
    atomic_write_text(out / "refute_table.tex", table)
    files["table"] = "refute_table.tex"
    atomic_write_text(out / "refute_section.tex", latex_section(summary, table, source))
    files["section"] = "refute_section.tex"
    try:
        files["figure"] = _figure(out, members_df, ranking, summary)
    except Exception as exc:  # noqa: BLE001 - a missing matplotlib must not lose the numbers
        files["figure_error"] = f"{type(exc).__name__}: {exc}"
    if data:
        summary = dict(summary, files=files)
        atomic_write_text(out / "refute_summary.json",
                          _io.dumps(summary, indent=1, sort_keys=True))
        files["summary"] = "refute_summary.json"
    return files


def _label(cand: str) -> str:
    """LaTeX of a candidate's human label (the registry's ``label``)."""
    try:
        return latex_escape(get_candidate(cand).label)
    except KeyError:
        return latex_escape(cand.replace("_", " "))


def _plain_label(cand: str) -> str:
    """The registry label as plain text (matplotlib mathtext for the symbols)."""
    try:
        text = get_candidate(cand).label
    except KeyError:
        text = cand.replace("_", " ")
    for a, b in (("H∞", r"$H_\infty$"), ("H₂", r"$H_2$"), ("W₃", r"$W_3$"), ("W₁", r"$W_1$")):
        text = text.replace(a, b)
    return text


def _num(x, fmt="{:.3g}", scale=1.0):
    try:
        v = float(x) * scale
    except (TypeError, ValueError):
        return "--"
    return "--" if not math.isfinite(v) else fmt.format(v)


def _power_of_ten(v: float) -> str:
    k = math.log10(v) if v > 0 else math.nan
    if math.isfinite(k) and abs(k - round(k)) < 1e-9:
        return f"$10^{{{round(k)}}}$"
    return f"\\num{{{v:.4g}}}"


def _rad_s(v: float) -> str:
    return f"\\qty{{{v:.4g}}}{{\\radian\\per\\second}}"


#: Human LaTeX of the design parameters in the members' ids: name -> value -> LaTeX.
PARAMETER_TEX = {
    "omega0_rad_s": lambda v: f"$\\omega_0={v:.4g}$\\,\\unit{{\\radian\\per\\second}}",
    "delta_rad_s": lambda v: ("$\\delta=\\infty$" if math.isinf(v)
                              else f"$\\delta={_power_of_ten(v).strip('$')}$"
                              + "\\,\\unit{\\radian\\per\\second}"),
    "tau_design_s": lambda v: f"$\\tau_d=\\qty{{{v * 1e3:.4g}}}{{\\milli\\second}}$",
    "tau_cover_s": lambda v: f"$\\tau_c=\\qty{{{v * 1e3:.4g}}}{{\\milli\\second}}$",
    "m1": lambda v: f"$m_1={v:g}$", "m3": lambda v: f"$m_3={v:g}$",
    "rho": lambda v: f"$\\rho={v:g}$",
    "boost": lambda v: "integrator" if math.isinf(v) else f"boost {v:g}",
    "zero_ratio": lambda v: f"zero ratio {v:g}",
    "safety": lambda v: f"margin safety {v:g}",
    "bandwidth_max_rad_s": lambda v: f"$\\omega_b\\le{v:.4g}$\\,\\unit{{\\radian\\per\\second}}",
    "order": lambda v: f"order {v:g}",
}


def member_params_tex(member_id: str) -> str:
    """Human LaTeX of a member's parameters, e.g. ``ω0 = 478 rad/s, δ = 10⁶ rad/s``.

    ``member_id`` is ``name[key=value,...]`` (:func:`rtverify.refute.run_refutation`); keys
    outside :data:`PARAMETER_TEX` are shown as escaped ``key value``.
    """
    inner = member_id[member_id.index("[") + 1:-1] if "[" in member_id else ""
    parts = []
    for item in filter(None, inner.split(",")):
        k, _, v = item.partition("=")
        try:
            x = float(v)
        except ValueError:
            parts.append(latex_escape(f"{k.replace('_', ' ')} {v}"))
            continue
        f = PARAMETER_TEX.get(k)
        parts.append(f(x) if f else latex_escape(f"{k.replace('_', ' ')} {v}"))
    order = ["\\omega_0", "\\delta", "\\tau_d", "m_1", "m_3", "\\rho"]

    def rank(t):
        return next((i for i, o in enumerate(order) if o in t), len(order))

    return ", ".join(sorted(parts, key=rank))


def latex_ranking_table(ranking: pd.DataFrame, ranking_bw: pd.DataFrame, summary: dict) -> str:
    """booktabs table of both rankings (worst case over the τ_m grid), via :func:`latex_table`."""
    cols = [Column("rank", "", kind="int"),
            Column("candidate", "design", formatter=_label),
            Column("member_id", "parameters",
                   formatter=lambda m: f"{{\\footnotesize {member_params_tex(m)}}}"),
            Column("order", "order", kind="int"),
            Column("worst_rms_force_N", "RMS force", unit=r"\newton", decimals=3),
            Column("worst_rms_position_m", "RMS pos.", unit=r"\micro\metre", scale=1e6,
                   decimals=2),
            Column("tau_max_s", r"$\tau_{\max}$", unit=r"\milli\second", scale=1e3,
                   decimals=2),
            Column("bandwidth_rad_s", r"$\omega_b$", unit=r"\radian\per\second", decimals=0)]
    cap = summary["criterion"].get("bandwidth_cap_rad_s")
    lo, hi = summary["criterion"]["tau_interval_s"]
    groups = [(r"\emph{certified criterion}", ranking)]
    if cap is not None:
        groups.append((r"\emph{same criterion, bandwidth "
                       f"$\\omega_b \\le {cap:.0f}$\\,rad/s (that of the best PD)}}", ranking_bw))
    caption = ("Refutation study: qualified designs (certified stable for every "
               f"$\\tau_m \\in [{lo * 1e3:.2f}, {hi * 1e3:.2f}]$\\,ms and every configuration: "
               "frozen loops by the exact edge-theorem certificate, the rate-bounded "
               "configuration variation by an exactly verified Lyapunov certificate; simulated "
               "stable and step-converged on the $\\tau_m$ grid), best member "
               "per candidate, ranked by the worst-case RMS normal force error over the grid. "
               "Order per axis; $\\omega_b$ the bandwidth of $K/(s^2+K)$.")
    return latex_table(None, cols, caption=caption, label="tab:refute", size="small",
                       groups=groups, fit_width=True, empty="no design qualified")


def provenance_tex(prov: dict | None) -> str:
    """One LaTeX sentence from a provenance record (command, commit, dirty flag, date)."""
    if not prov:
        return "no provenance recorded"
    commit = prov.get("commit")
    code = ("code outside a git checkout" if not commit else
            f"code at commit {latex_tt(commit[:12])}"
            + (" with uncommitted changes" if prov.get("dirty") else
               " (clean)" if prov.get("dirty") is False else ""))
    pk = prov.get("packages", {})
    vers = ", ".join(f"{latex_escape(k)} {latex_escape(v)}" for k, v in pk.items())
    return (f"{latex_tt(prov.get('command', '?'))}, "
            f"{code}, {latex_escape(prov.get('date_utc', '?'))}"
            + (f"; Python {latex_escape(prov.get('python', '?'))}, {vers}" if vers else ""))


def latex_section(summary: dict, table: str = "", source: str | None = None) -> str:
    """The verdict section (``\\input``-able), written from the computed numbers.

    ``table`` (the ranking table) is included inline, so the section is self-contained; the
    figure is included when ``refute_tau_max.pdf`` is on the TeX path. ``source`` (LaTeX)
    says where the results come from (default: computed by the run in the summary's
    provenance); the provenance of that run follows it.
    """
    v, vb = summary["verdict"], summary["verdict_bandwidth"]
    rk = summary["ranking"]
    c = summary["criterion"]

    def who(d):
        return _label(d["candidate"]) if d and "candidate" in d else "--"

    base = v.get("baseline")
    prov = summary.get("provenance")
    src = source or "computed by \\texttt{rtverify refute}"
    lines = ["% generated by rtverify.pipeline.refute -- do not edit",
             "\\section{Refutation attempt}", "\\label{sec:refute}",
             f"\\par\\noindent{{\\small\\emph{{Source:}} {src}; that run: "
             f"{provenance_tex(prov)}.}}\\par\\medskip", "",
             "The paper concludes that $H_2$/$H_\\infty$ force controllers give no advantage "
             "over PD and invites refutation. We made the attempt under a criterion fixed in "
             "advance: a design qualifies only if it is certified stable for every "
             f"$\\tau_m\\in[{c['tau_interval_s'][0] * 1e3:.2f},"
             f"{c['tau_interval_s'][1] * 1e3:.2f}]$\\,ms and every configuration along the "
             "circle: the frozen loops on the whole $(\\tau_m,\\kappa')$ box are proved "
             "Hurwitz in exact arithmetic (edge theorem, resultant and Sturm counts) "
             "\\emph{and} a parameter-dependent Lyapunov function proves the loop stable for "
             "the actual, rate-bounded variation of the configuration, every linear matrix "
             "inequality re-checked in exact rational arithmetic---and if "
             "its simulations on the $\\tau_m$ grid "
             f"({', '.join(f'1/{round(1 / t):d}' for t in c['tau_grid_s'])}\\,s) are stable and "
             f"converge when the step is halved (within {CONVERGENCE_RTOL * 100:.0f}\\,\\%). "
             "Qualified designs are ranked on the worst-case RMS normal force error over the "
             "grid; the baseline is the best qualified PD of the paper's family "
             "($k_p=\\omega_0^2$, $k_d=2\\omega_0$, best over $\\omega_0$ and $\\delta$). "
             f"{summary['n_qualified']} of {summary['n_members']} designs qualified "
             "(Table~\\ref{tab:refute}, Fig.~\\ref{fig:refute}).", ""]
    if base is None:
        lines.append("No PD of the paper's family qualified, so no comparison is possible.")
    else:
        lines.append(f"\\paragraph{{Verdict.}} The best certified paper PD "
                     f"({member_params_tex(base['member_id'])}) has a worst-case RMS force error "
                     f"of {_num(base['worst_rms_force_N'])}\\,N.")
        h = v.get("best_hinf_h2")
        if h:
            if v["refuted"]:
                lines.append(f"The conclusion is \\textbf{{refuted}}: the best $H_\\infty$/$H_2$ "
                             f"design, {who(h)} ({member_params_tex(h['member_id'])}), reaches "
                             f"{_num(h['worst_rms_force_N'])}\\,N, a factor "
                             f"{_num(h['factor'])} lower.")
            else:
                lines.append(f"The conclusion is \\textbf{{not refuted}} by the $H_\\infty$/$H_2$ "
                             f"designs: the best one, {who(h)}, reaches "
                             f"{_num(h['worst_rms_force_N'])}\\,N (factor {_num(h['factor'])}).")
        else:
            hf = summary.get("hinf_h2", {})
            lines.append(f"None of the {hf.get('n', 0)} $H_\\infty$/$H_2$ designs qualified "
                         f"({latex_escape(hf.get('reasons', ''))}), so the conclusion is \\textbf{{not "
                         "refuted} for $H_\\infty$/$H_2$ as posed. In simulation "
                         f"{hf.get('n_sim_stable', 0)} of them are stable on the grid, the best "
                         f"with {_num(hf.get('best_sim_rms_force_N'))}\\,N, but they carry "
                         "closed-loop modes within a few $10^{-2}$\\,s$^{-1}$ of the imaginary "
                         "axis (from the paper's $W_1$ floor and the shifted design plant).")
        o = v.get("best_overall")
        if o:
            lines.append(f"The best design overall is {who(o)} with "
                         f"{_num(o['worst_rms_force_N'])}\\,N (factor {_num(o['factor'])}).")
        pdf = [r for r in rk if r["candidate"] == "pd_free"]
        if pdf and base["worst_rms_force_N"] / pdf[0]["worst_rms_force_N"] <= 1.0 / (1.0 - BEAT_RTOL):
            lines.append(f"A PD with free gains $(k_p,k_d)$, tuned under the same constraints, "
                         f"does not beat it ({_num(pdf[0]['worst_rms_force_N'])}\\,N): the "
                         "improvement comes from the controller dynamics (low-frequency boost), "
                         "not from retuning the PD.")
            pdf = []
        if pdf:
            f = base["worst_rms_force_N"] / pdf[0]["worst_rms_force_N"]
            lines.append(f"A PD with free gains $(k_p,k_d)$, tuned under the same margin "
                         f"constraint, already reaches {_num(pdf[0]['worst_rms_force_N'])}\\,N "
                         f"(factor {_num(f)}), with bandwidth "
                         f"{_num(pdf[0]['bandwidth_rad_s'], '{:.0f}')}\\,rad/s: most of the gain "
                         "comes from leaving the paper's critically damped parametrisation, "
                         "not from $H_\\infty$/$H_2$ as such.")
        bb = vb.get("baseline") if isinstance(vb, dict) else None
        if bb:
            hb, ob = vb.get("best_hinf_h2"), vb.get("best_overall")
            txt = (f"At equal bandwidth ($\\omega_b\\le{c['bandwidth_cap_rad_s']:.0f}$\\,rad/s, "
                   "that of the best PD) ")
            if hb:
                txt += (f"the best $H_\\infty$/$H_2$ design ({who(hb)}) reaches "
                        f"{_num(hb['worst_rms_force_N'])}\\,N (factor {_num(hb['factor'])})")
            else:
                txt += "no $H_\\infty$/$H_2$ design qualifies"
            if ob:
                txt += (f", the best design overall ({who(ob)}) "
                        f"{_num(ob['worst_rms_force_N'])}\\,N (factor {_num(ob['factor'])})")
            lines.append(txt + ".")
        lines += ["", "Why: the force error is almost entirely the response of the normal "
                  "loop to a 1-periodic disturbance that the drive lag creates in the computed "
                  "torque (its harmonics at $2\\pi k$\\,rad/s, $k\\le 10$, scale with $\\tau_m$ "
                  "and are independent of the force controller), so it is set by the loop gain "
                  "at low frequencies, $|e_k|\\approx|D_k|/|K(j2\\pi k)|$, while the lag limits "
                  "the gain near crossover. A PD with $k_d=2\\omega_0$ ties both to $\\omega_0$; "
                  "designs with a low-frequency boost (lag, integral action, $H_\\infty$ weights "
                  "that contain the lag) decouple them. The criterion contains no sensor noise, "
                  "sampling or actuator limit, which favours high-gain designs; the "
                  "equal-bandwidth ranking removes that advantage."]
    if table:
        lines += ["", table]
    lines += ["", "\\IfFileExists{refute_tau_max.pdf}{%", "\\begin{figure}[htbp]", "\\centering",
              "\\includegraphics{refute_tau_max}",
              "\\caption{Worst-case RMS normal force error over the $\\tau_m$ grid "
              f"({', '.join(f'1/{round(1 / t):d}' for t in c['tau_grid_s'])}\\,s, "
              "$\\theta_2=\\qty{10}{\\kilo\\gram\\metre}$) against the certified lag margin "
              "$\\tau_{\\max}$, one point per design: filled = qualified, open = not qualified, "
              "star = the candidate's best qualified design (Table~\\ref{tab:refute}). Dashed: "
              f"$\\tau_{{\\max}}=\\qty{{{c['tau_interval_s'][1] * 1e3:g}}}{{\\milli\\second}}$, "
              "the largest drive lag of the criterion.}", "\\label{fig:refute}",
              "\\end{figure}}{}", ""]
    return "\n".join(lines)


def _figure(out: Path, members_df, ranking, summary) -> str:
    import matplotlib.pyplot as plt

    from rtverify.report._figures import FULL_WIDTH_IN, RC, _plain_log_ticks, save_figure

    with plt.rc_context(RC):
        fig, ax = plt.subplots(figsize=(FULL_WIDTH_IN, 3.0), layout="constrained")
        cands = list(dict.fromkeys(members_df["candidate"]))
        cmap = plt.get_cmap("tab10")
        best_ids = set(ranking["member_id"]) if len(ranking) else set()
        for i, cand in enumerate(cands):
            g = members_df[(members_df["candidate"] == cand)
                           & np.isfinite(members_df["worst_rms_force_N"].astype(float))]
            if g.empty:
                continue
            qual = g["qualified"].astype(str).str.lower().isin(["true", "1"])
            q, nq = g[qual], g[~qual]
            col = cmap(i % 10)
            ax.scatter(q["tau_max_s"] * 1e3, q["worst_rms_force_N"], color=col, s=16,
                       label=_plain_label(cand))
            ax.scatter(nq["tau_max_s"].clip(lower=1e-4) * 1e3, nq["worst_rms_force_N"],
                       facecolors="none", edgecolors=[col], s=16, linewidths=0.7)
            b = g[g["member_id"].isin(best_ids)]
            ax.scatter(b["tau_max_s"] * 1e3, b["worst_rms_force_N"], color=col, s=80,
                       marker="*", edgecolors="k", linewidths=0.5, zorder=3)
        ax.axvline(summary["criterion"]["tau_interval_s"][1] * 1e3, color="k", ls="--", lw=0.8)
        ax.set_xscale("log")
        ax.set_yscale("log")
        for axis in (ax.xaxis, ax.yaxis):   # plain labels, minor ticks unlabelled
            _plain_log_ticks(axis)
        ax.set_xlabel(r"certified lag margin $\tau_{\max}$ [ms]")
        ax.set_ylabel("worst-case RMS force error [N]")
        ax.grid(True, which="major", lw=0.4, alpha=0.5)
        fig.legend(*ax.get_legend_handles_labels(), loc="outside right center", ncol=1)
    save_figure(fig, out / "refute_tau_max")
    return "refute_tau_max.png"


def load_refutation(out_dir) -> Refutation:
    """The refutation results written by :func:`write_refutation`, read back.

    Reads ``refute_summary.json``, ``refute_members.csv``, ``refute_ranking.csv`` and
    ``refute_ranking_bandwidth.csv`` (``refute_simulations.csv`` when present), so the
    section, table and figure can be re-rendered without recomputing.

    Parameters
    ----------
    out_dir : path-like

    Returns
    -------
    rtverify.refute.Refutation
    """
    out = Path(out_dir)
    summary = json.loads((out / "refute_summary.json").read_text("utf-8"))
    frames = {}
    for name in ("members", "ranking", "ranking_bandwidth", "simulations"):
        f = out / f"refute_{name}.csv"
        frames[name] = pd.read_csv(f) if f.is_file() else pd.DataFrame()
    return Refutation(frames["members"], frames["ranking"], frames["ranking_bandwidth"],
                      frames["simulations"], summary)
