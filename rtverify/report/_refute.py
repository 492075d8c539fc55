"""Output of the refutation study: CSV tables, the LaTeX ranking table and section, the figure.

The numbers come from :func:`rtverify.refute.run_refutation`; this module only formats them.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from rtverify import _io
from rtverify._io import atomic_write_text
from rtverify.refute import BEAT_RTOL, CONVERGENCE_RTOL, Refutation
from rtverify.report._latex import Column, latex_escape, latex_table

__all__ = ["write_refutation", "latex_ranking_table", "latex_section"]


def write_refutation(out_dir, result: Refutation) -> dict:
    """Write the refutation's tables, LaTeX section and figure into ``out_dir``.

    Parameters
    ----------
    out_dir : path-like
        Output directory (created): ``refute_members.csv``, ``refute_ranking.csv``,
        ``refute_ranking_bandwidth.csv``, ``refute_simulations.csv``, ``refute_table.tex``,
        ``refute_section.tex``, ``refute_tau_max.{png,pdf}`` and ``refute_summary.json``
        (the summary with the file names).
    result : rtverify.refute.Refutation
        The computed study.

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
    for name, df in (("refute_members.csv", members_df), ("refute_ranking.csv", ranking),
                     ("refute_ranking_bandwidth.csv", ranking_bw),
                     ("refute_simulations.csv", sims)):
        atomic_write_text(out / name, df.to_csv(index=False))
        files[name] = name
    table = latex_ranking_table(ranking, ranking_bw, summary)
    atomic_write_text(out / "refute_table.tex", table)
    files["table"] = "refute_table.tex"
    atomic_write_text(out / "refute_section.tex", latex_section(summary, table))
    files["section"] = "refute_section.tex"
    try:
        files["figure"] = _figure(out, members_df, ranking, summary)
    except Exception as exc:  # noqa: BLE001 - a missing matplotlib must not lose the numbers
        files["figure_error"] = f"{type(exc).__name__}: {exc}"
    summary = dict(summary, files=files)
    atomic_write_text(out / "refute_summary.json",
                      _io.dumps(summary, indent=1, sort_keys=True))
    files["summary"] = "refute_summary.json"
    return files


def _esc(text: str) -> str:
    return latex_escape(text)


_LABELS = {"pd": "PD (paper, $k_p=\\omega_0^2$, $k_d=2\\omega_0$)",
           "pd_free": "PD, free gains (optimised)",
           "pd_lag": "PD $\\times$ lag / PID",
           "hinf_lag_cover": "$H_\\infty$, $W_3$ = lag cover",
           "hinf_nominal_lag": "$H_\\infty$, lag in design plant",
           "h2_lag_cover": "$H_2$, strictly proper $W_1$, lag cover",
           "fixed_order_opt": "fixed order, optimised"}


def _label(cand: str) -> str:
    return _LABELS.get(cand, _esc(cand))


def _num(x, fmt="{:.3g}", scale=1.0):
    try:
        v = float(x) * scale
    except (TypeError, ValueError):
        return "--"
    return "--" if not math.isfinite(v) else fmt.format(v)


def _member_params_tex(member_id: str) -> str:
    inner = member_id[member_id.index("[") + 1:-1] if "[" in member_id else ""
    return _esc(inner.replace(",", ", "))


def latex_ranking_table(ranking: pd.DataFrame, ranking_bw: pd.DataFrame, summary: dict) -> str:
    """booktabs table of both rankings (worst case over the τ_m grid), via :func:`latex_table`."""
    cols = [Column("rank", "", kind="int"),
            Column("candidate", "design", formatter=_label),
            Column("member_id", "parameters",
                   formatter=lambda m: f"{{\\footnotesize {_member_params_tex(m)}}}"),
            Column("order", "order", kind="int"),
            Column("worst_rms_force_N", "RMS force", unit=r"\newton", digits=3),
            Column("worst_rms_position_m", "RMS pos.", unit=r"\micro\metre", scale=1e6, digits=4),
            Column("tau_max_s", r"$\tau_{\max}$", unit=r"\milli\second", scale=1e3, digits=3),
            Column("bandwidth_rad_s", r"$\omega_b$", unit=r"\radian\per\second", digits=4)]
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
                       colspec="rllrrrrr", groups=groups, fit_width=True,
                       empty="no design qualified")


def latex_section(summary: dict, table: str = "") -> str:
    """The verdict section (``\\input``-able), written from the computed numbers.

    ``table`` (the ranking table) is included inline, so the section is self-contained; the
    figure is included when ``refute_tau_max.pdf`` is on the TeX path.
    """
    v, vb = summary["verdict"], summary["verdict_bandwidth"]
    rk = summary["ranking"]
    c = summary["criterion"]

    def who(d):
        return _label(d["candidate"]) if d and "candidate" in d else "--"

    base = v.get("baseline")
    lines = ["% generated by rtverify.pipeline.refute -- do not edit",
             "\\section{Refutation attempt}", "\\label{sec:refute}", "",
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
                     f"(\\texttt{{{_esc(base['member_id'])}}}) has a worst-case RMS force error "
                     f"of {_num(base['worst_rms_force_N'])}\\,N.")
        h = v.get("best_hinf_h2")
        if h:
            if v["refuted"]:
                lines.append(f"The conclusion is \\textbf{{refuted}}: the best $H_\\infty$/$H_2$ "
                             f"design, {who(h)} (\\texttt{{{_esc(h['member_id'])}}}), reaches "
                             f"{_num(h['worst_rms_force_N'])}\\,N, a factor "
                             f"{_num(h['factor'])} lower.")
            else:
                lines.append(f"The conclusion is \\textbf{{not refuted}} by the $H_\\infty$/$H_2$ "
                             f"designs: the best one, {who(h)}, reaches "
                             f"{_num(h['worst_rms_force_N'])}\\,N (factor {_num(h['factor'])}).")
        else:
            hf = summary.get("hinf_h2", {})
            lines.append(f"None of the {hf.get('n', 0)} $H_\\infty$/$H_2$ designs qualified "
                         f"({_esc(hf.get('reasons', ''))}), so the conclusion is \\textbf{{not "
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
    lines += ["", "\\IfFileExists{refute_tau_max.pdf}{%", "\\begin{figure}[htbp]", "\\centering",
              "\\includegraphics[width=0.8\\linewidth]{refute_tau_max}",
              "\\caption{Worst-case RMS force error over the $\\tau_m$ grid against the "
              "certified lag margin $\\tau_{\\max}$, one point per design (filled: qualified). "
              "Dashed: $\\tau_{\\max}=1/200$\\,s.}", "\\label{fig:refute}", "\\end{figure}}{}",
              ""]
    if table:
        lines.append(table)
    return "\n".join(lines)


def _figure(out: Path, members_df, ranking, summary) -> str:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    cands = sorted(members_df["candidate"].unique())
    cmap = plt.get_cmap("tab10")
    best_ids = set(ranking["member_id"])
    for i, cand in enumerate(cands):
        g = members_df[(members_df["candidate"] == cand)
                       & np.isfinite(members_df["worst_rms_force_N"].astype(float))]
        if g.empty:
            continue
        q = g[g["qualified"]]
        nq = g[~g["qualified"]]
        col = cmap(i % 10)
        ax.scatter(q["tau_max_s"] * 1e3, q["worst_rms_force_N"], color=col, s=22,
                   label=cand.replace("_", " "))
        ax.scatter(nq["tau_max_s"].clip(lower=1e-4) * 1e3, nq["worst_rms_force_N"],
                   facecolors="none", edgecolors=[col], s=22)
        b = g[g["member_id"].isin(best_ids)]
        ax.scatter(b["tau_max_s"] * 1e3, b["worst_rms_force_N"], color=col, s=90, marker="*",
                   edgecolors="k", linewidths=0.5)
    ax.axvline(summary["criterion"]["tau_interval_s"][1] * 1e3, color="k", ls="--", lw=0.8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"certified lag margin $\tau_{\max}$ [ms]")
    ax.set_ylabel("worst-case RMS force error [N]")
    ax.legend(fontsize=7, loc="best")
    ax.grid(True, which="both", lw=0.3)
    fig.tight_layout()
    for ext in ("png", "pdf"):
        fig.savefig(out / f"refute_tau_max.{ext}", dpi=150)
    plt.close(fig)
    return "refute_tau_max.png"
