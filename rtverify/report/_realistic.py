"""Output of the realistic refutation scenario: CSV tables, summary, figures, LaTeX section.

The numbers come from :func:`rtverify.refute.run_realistic`; this module only formats them.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from rtverify import _io
from rtverify._io import atomic_write_text
from rtverify.refute import RealisticRefutation, get_candidate
from rtverify.report._latex import Column, latex_escape, latex_table
from rtverify.report._refute import member_params_tex, provenance_tex

__all__ = ["write_realistic", "load_realistic", "realistic_section", "REALISTIC_TABLES"]

#: CSV tables of the scenario (attribute of RealisticRefutation -> file name).
REALISTIC_TABLES = {"members": "realistic_members.csv", "stability": "realistic_stability.csv",
                    "simulations": "realistic_simulations.csv",
                    "sensitivity": "realistic_sensitivity.csv", "flips": "realistic_flips.csv"}


def _label(cand: str) -> str:
    try:
        return latex_escape(get_candidate(cand).label)
    except KeyError:
        return latex_escape(str(cand).replace("_", " "))


def _plain(cand: str) -> str:
    try:
        text = get_candidate(cand).label
    except KeyError:
        text = str(cand).replace("_", " ")
    for a, b in (("H∞", r"$H_\infty$"), ("H₂", r"$H_2$"), ("W₃", r"$W_3$"), ("W₁", r"$W_1$")):
        text = text.replace(a, b)
    return text


def _num(x, fmt="{:.3g}"):
    try:
        v = float(x)
    except (TypeError, ValueError):
        return "--"
    return "--" if not math.isfinite(v) else fmt.format(v)


def _period(T: float) -> str:
    return f"1/{round(1.0 / float(T)):d}"


def _yes(x) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    if isinstance(x, str):
        return {"True": "yes", "False": "no"}.get(x, x)
    return "yes" if bool(x) else "no"


def write_realistic(out_dir, result: RealisticRefutation, *, source: str | None = None,
                    data: bool = True) -> dict:
    """Write the scenario's tables, summary, figures and LaTeX section into ``out_dir``.

    Parameters
    ----------
    out_dir : path-like
        Created if needed: the CSVs of :data:`REALISTIC_TABLES`, ``realistic_summary.json``,
        ``realistic_pareto.{png,pdf}``, ``realistic_sensitivity.{png,pdf}`` and
        ``realistic_section.tex``.
    result : RealisticRefutation
    source : str, optional
        LaTeX phrase saying where the results come from.
    data : bool
        Also write the CSVs and the summary (False: only LaTeX and figures).

    Returns
    -------
    dict
        Written files by role; ``figure_error`` if a figure could not be drawn.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = {}
    if data:
        for attr, name in REALISTIC_TABLES.items():
            atomic_write_text(out / name, getattr(result, attr).to_csv(index=False))
            files[attr] = name
    try:
        files["figure_pareto"] = _pareto_figure(out, result)
        files["figure_sensitivity"] = _sensitivity_figure(out, result)
    except Exception as exc:  # noqa: BLE001 - a missing matplotlib must not lose the numbers
        files["figure_error"] = f"{type(exc).__name__}: {exc}"
    atomic_write_text(out / "realistic_section.tex", realistic_section(result, source))
    files["section"] = "realistic_section.tex"
    if data:
        summary = dict(result.summary, files=files)
        atomic_write_text(out / "realistic_summary.json",
                          _io.dumps(summary, indent=1, sort_keys=True))
        files["summary"] = "realistic_summary.json"
    return files


def load_realistic(out_dir) -> RealisticRefutation:
    """The results written by :func:`write_realistic`, read back (no recomputation)."""
    out = Path(out_dir)
    summary = json.loads((out / "realistic_summary.json").read_text("utf-8"))
    frames = {}
    for attr, name in REALISTIC_TABLES.items():
        f = out / name
        kw = {"keep_default_na": False, "na_values": [""]} if attr == "flips" else {}
        frames[attr] = pd.read_csv(f, **kw) if f.is_file() else pd.DataFrame()   # "n/a" kept
    return RealisticRefutation(summary=summary, **frames)


# ----------------------------------------------------------------------------- LaTeX
def _ranking_table(summary: dict) -> str:
    cols = [Column("rank", "", kind="int"),
            Column("candidate", "design", formatter=_label),
            Column("member_id", "parameters",
                   formatter=lambda m: f"{{\\footnotesize {member_params_tex(m)}}}"),
            Column("worst_rms_force_N", "RMS force", unit=r"\newton", decimals=2),
            Column("noise_gain", "noise gain", unit=r"\newton\per\newton", decimals=1),
            Column("pareto", "Pareto", formatter=lambda p: "$\\bullet$" if p else ""),
            Column("max_spectral_radius", r"$\rho_{\max}$", decimals=4)]
    groups = []
    for blk in summary["per_sample_period"]:
        df = pd.DataFrame(blk["ranking"])
        groups.append((f"\\emph{{$T_s = {_period(blk['sample_period_s'])}$\\,s: "
                       f"{blk['n_qualified']} of {blk['n_members']} designs qualified}}", df))
    caption = ("Realistic scenario: qualified designs at each sampling period $T_s$, ranked by "
               "the worst-case RMS normal force error over every $\\tau_m$, true stiffness "
               "$K_e$, noise level and seed; noise gain = worst-case RMS prismatic drive "
               "command caused by the sensor noise per newton of its standard deviation; "
               "$\\bullet$ = on the Pareto front (error, noise gain); $\\rho_{\\max}$ the "
               "largest spectral radius of the frozen sampled loop on the screening grid "
               "(a float diagnostic; every listed design's sampled loop is proved Schur "
               "stable by the sampled-data certificate).")
    return latex_table(None, cols, caption=caption, label="tab:realistic", size="small",
                       groups=groups, fit_width=True, empty="no design qualified")


def _sensitivity_table(result: RealisticRefutation) -> str:
    d = result.sensitivity.copy()
    d["Ts"] = d["sample_period_s"].map(_period)
    d["dyn"] = d["dynamic_beats_pd"].map(_yes)
    d["hh"] = d["hinf_h2_beats_pd"].map(_yes)
    cols = [Column("Ts", "$T_s$ [s]", kind="text"),
            Column("noise_std_N", r"$\sigma$", unit=r"\newton", decimals=1),
            Column("stiffness_ratio", r"$K_e/K_{e,0}$", decimals=1),
            Column("best_pd_rms_force_N", "best PD", unit=r"\newton", decimals=2),
            Column("best_dynamic_rms_force_N", "best dynamic", unit=r"\newton", decimals=2),
            Column("best_hinf_h2_rms_force_N", r"best $H_\infty$/$H_2$", unit=r"\newton",
                   decimals=2),
            Column("dyn", "dynamic $>$ PD", kind="text"),
            Column("hh", r"$H_\infty$/$H_2$ $>$ PD", kind="text")]
    return latex_table(d, cols, caption="Sensitivity of the verdicts, condition by condition "
                       "(worst case over $\\tau_m$ and the seeds): best qualified design of each "
                       "group and whether it beats the best PD by more than the criterion's "
                       "margin.", label="tab:realistic-sensitivity", size="small",
                       fit_width=True)


def _flip_sentences(result: RealisticRefutation) -> list[str]:
    f = result.flips
    names = {"dynamic_beats_pd": "``dynamic controllers beat PD''",
             "hinf_h2_beats_pd": "``$H_\\infty$/$H_2$ beat PD''"}
    axes = {"sample_period_s": "sampling period", "noise_std_N": "noise level",
            "stiffness_ratio": "stiffness ratio"}
    out = []
    for st, nm in names.items():
        g = f[f["statement"] == st] if len(f) else f
        if g is None or len(g) == 0:
            out.append(f"{nm} does not change its answer over the conditions.")
            continue
        parts = []
        for ax, an in axes.items():
            h = g[g["axis"] == ax]
            if len(h):
                parts.append(f"{len(h)} times along the {an}")
        out.append(f"{nm} flips " + ", ".join(parts) + " (Fig.~\\ref{fig:realistic-sens}).")
    return out


def _proof_sentence(s: dict) -> str:
    c = s.get("certificates")
    if not c:
        return ""
    txt = (f"Of the {c['n']} certificates (design, $T_s$, $K_e$), {c['certified']} are "
           f"certified, {c['not_certified']} not certified within the budget of "
           f"{c['max_boxes']} sub-boxes and {c['unstable']} unstable.")
    scr = []
    for blk in s["per_sample_period"]:
        vs = blk.get("verdict_screened") or {}
        ids = {vs[k]["member_id"] for k in ("best_pd", "best_dynamic", "best_hinf_h2")
               if vs.get(k)}
        for x in blk.get("screened_only", []):
            if x["member_id"] in ids:
                scr.append(f"{_label(x['member_id'].split('[', 1)[0])} "
                           f"({member_params_tex(x['member_id'])}) at "
                           f"$T_s={_period(blk['sample_period_s'])}$\\,s")
    if scr:
        txt += (" Without a proof, and therefore left out of the ranking and the verdicts, "
                "although they lead the screened ranking of their group: " + "; ".join(scr)
                + ".")
    st = s.get("step_check")
    if st and st.get("leaders"):
        txt += (f" Every run of the leaders repeated at half the integration step changes the "
                f"RMS force error by at most {_num(100 * max(x['max_rel_change_rms_force'] for x in st['leaders']))}\\,\\% "
                f"and the noise-caused drive command by at most "
                f"{_num(100 * max(x['max_rel_change_noise_drive'] for x in st['leaders']))}\\,\\%.")
    return txt


def realistic_section(result: RealisticRefutation, source: str | None = None) -> str:
    """The realistic scenario's section (``\\input``-able), from the computed numbers."""
    s = result.summary
    c = s["config"]
    prov = s.get("provenance")
    src = source or "computed by \\texttt{rtverify refute --config}"
    Ts = ", ".join(f"{_period(t)}" for t in c["sample_period_s"])
    Ke = ", ".join(f"{k / 1e6:g}" for k in c["stiffness_N_per_m"])
    sig = ", ".join(f"{x:g}" for x in c["noise_std_N"])
    lim = c.get("torque_limit")
    lines = ["% generated by rtverify.pipeline.refute (realistic scenario) -- do not edit",
             "\\subsection{Realistic scenario}", "\\label{sec:realistic}",
             f"\\par\\noindent{{\\small\\emph{{Source:}} {src}; that run: "
             f"{provenance_tex(prov)}.}}\\par\\medskip", "",
             "The criterion above has no sensor noise, no sampling, no drive limit and a "
             "known surface. The realistic scenario keeps its structure and adds: a true "
             f"stiffness $K_e \\in \\{{{Ke}\\}}\\cdot 10^6$\\,N/m while the law keeps the "
             "nominal $10^6$\\,N/m; a digital force controller at "
             f"$T_s \\in \\{{{Ts}\\}}$\\,s with zero-order hold and a computation delay of "
             f"{c['delay_samples']} sample, discretised by Tustin's transform prewarped at the "
             "design's bandwidth; force-sensor noise of standard deviation "
             f"$\\sigma \\in \\{{{sig}\\}}$\\,N held per sample (seeds "
             f"{', '.join(str(x) for x in c['seeds'])})"
             + (f"; drive limits {lim[0]:g}\\,N and {lim[1]:g}\\,N\\,m" if lim else "")
             + ". A design qualifies at $T_s$ when every run at $T_s$ is stable with contact "
             "kept and, at every $K_e$, its sampled-data loop is proved Schur stable over "
             "$\\tau_m\\in[1/800, 1/200]$\\,s and every configuration (ball-arithmetic "
             "enclosure of the exact discretisation and a discrete Lyapunov certificate per "
             "sub-box); a floating-point spectral-radius screen on a "
             "$\\tau_m\\times K_e\\times\\kappa'$ grid only decides what is simulated. "
             + _proof_sentence(s) + " The candidates were re-tuned for these conditions through their "
             "gain knobs, the PD baseline included "
             "(Table~\\ref{tab:realistic}, Fig.~\\ref{fig:realistic-pareto}).", ""]
    for blk in s["per_sample_period"]:
        v = blk["verdict"]
        T = _period(blk["sample_period_s"])
        bp, bd, bh = v.get("best_pd"), v.get("best_dynamic"), v.get("best_hinf_h2")

        def who(b):
            return (f"{_label(b['candidate'])} ({member_params_tex(b['member_id'])}, "
                    f"{_num(b['worst_rms_force_N'])}\\,N, noise gain "
                    f"{_num(b['noise_gain'])}\\,N/N)") if b else "none"
        lines.append(f"\\paragraph{{$T_s={T}$\\,s.}} Best PD: {who(bp)}. Best dynamic "
                     f"design: {who(bd)}. Best $H_\\infty$/$H_2$: {who(bh)}. "
                     f"Dynamic controllers beat PD: \\textbf{{{_yes(v['dynamic_beats_pd'])}}}; "
                     f"$H_\\infty$/$H_2$ beat PD: \\textbf{{{_yes(v['hinf_h2_beats_pd'])}}}.")
    lines += [""] + _flip_sentences(result) + ["", _ranking_table(s).replace(
        "\\begin{table}[htbp]", "\\begin{table}[H]", 1), "",
        _sensitivity_table(result).replace("\\begin{table}[htbp]", "\\begin{table}[H]", 1)]
    for stem, cap, lab in (
            ("realistic_pareto", "Worst-case RMS force error against the noise gain, one "
             "point per qualified design, one panel per sampling period; circled: the Pareto "
             "front.", "fig:realistic-pareto"),
            ("realistic_sensitivity", "The verdicts condition by condition: "
             "each cell one (noise level, sampling period) at one stiffness ratio; green = the "
             "statement holds, red = it does not, grey = no answer; the number is the best PD's "
             "worst-case error divided by the best competitor's (``no PD'': no PD design "
             "qualifies).", "fig:realistic-sens")):
        lines += [f"\\IfFileExists{{{stem}.pdf}}{{%", "\\begin{figure}[htbp]", "\\centering",
                  f"\\includegraphics[width=\\linewidth]{{{stem}}}", f"\\caption{{{cap}}}",
                  f"\\label{{{lab}}}", "\\end{figure}}{}", ""]
    return "\n".join(lines)


# ----------------------------------------------------------------------------- figures
def _pareto_figure(out: Path, result: RealisticRefutation) -> str:
    import matplotlib.pyplot as plt

    from rtverify.report._figures import FULL_WIDTH_IN, RC, _plain_log_ticks, save_figure

    m = result.members
    periods = sorted(m["sample_period_s"].unique()) if len(m) else []
    with plt.rc_context(RC):
        fig, axes = plt.subplots(1, max(1, len(periods)), figsize=(FULL_WIDTH_IN, 2.6),
                                 layout="constrained", squeeze=False)
        cands = list(dict.fromkeys(m["candidate"])) if len(m) else []
        cmap = plt.get_cmap("tab10")
        for ax, T in zip(axes[0], periods):
            g = m[(m["sample_period_s"] == T) & m["qualified"].astype(bool)]
            for i, cand in enumerate(cands):
                h = g[g["candidate"] == cand]
                if h.empty:
                    continue
                ax.scatter(h["noise_gain"], h["worst_rms_force_N"], color=cmap(i % 10), s=14,
                           label=_plain(cand))
                p = h[h["pareto"].astype(bool)]
                ax.scatter(p["noise_gain"], p["worst_rms_force_N"], facecolors="none",
                           edgecolors="k", s=60, linewidths=0.8)
            f = g[g["pareto"].astype(bool)].sort_values("noise_gain")
            ax.plot(f["noise_gain"], f["worst_rms_force_N"], "k-", lw=0.6)
            ax.set_xscale("log")
            ax.set_yscale("log")
            for axis in (ax.xaxis, ax.yaxis):   # plain labels, minor ticks unlabelled
                _plain_log_ticks(axis)
            ax.set_title(f"$T_s$ = {_period(T)} s")
            ax.set_xlabel("noise gain [N/N]")
            ax.grid(True, lw=0.4, alpha=0.5)
        axes[0][0].set_ylabel("worst-case RMS force error [N]")
        handles, labels = [], []
        for ax in axes[0]:
            for h, lab in zip(*ax.get_legend_handles_labels()):
                if lab not in labels:
                    handles.append(h)
                    labels.append(lab)
        if handles:
            fig.legend(handles, labels, loc="outside lower center", ncol=3)
    save_figure(fig, out / "realistic_pareto")
    return "realistic_pareto.png"


def _sensitivity_figure(out: Path, result: RealisticRefutation) -> str:
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap

    from rtverify.report._figures import FULL_WIDTH_IN, RC, save_figure

    d = result.sensitivity
    ratios = sorted(d["stiffness_ratio"].unique())
    periods = sorted(d["sample_period_s"].unique())
    sigmas = sorted(d["noise_std_N"].unique())
    code = {"yes": 2, "no": 0, "n/a": 1}
    cmap = ListedColormap(["#d9534f", "#bbbbbb", "#5cb85c"])
    with plt.rc_context(RC):
        fig, axes = plt.subplots(2, len(ratios), figsize=(FULL_WIDTH_IN, 3.8),
                                 layout="constrained", squeeze=False)
        for row, (st, fac, title) in enumerate((
                ("dynamic_beats_pd", "factor_dynamic", "dynamic > PD"),
                ("hinf_h2_beats_pd", "factor_hinf_h2", r"$H_\infty$/$H_2$ > PD"))):
            for col, r in enumerate(ratios):
                ax = axes[row][col]
                grid = np.full((len(periods), len(sigmas)), 1.0)
                for i, T in enumerate(periods):
                    for j, sg in enumerate(sigmas):
                        h = d[(d["sample_period_s"] == T) & (d["noise_std_N"] == sg)
                              & (d["stiffness_ratio"] == r)]
                        if len(h):
                            grid[i, j] = code[_yes(_bool(h.iloc[0][st]))]
                            f = h.iloc[0][fac]
                            txt = _num(f, "{:.2g}") if not (isinstance(f, str)) else f
                            if txt == "--" or txt == "inf":
                                txt = "no PD" if grid[i, j] == 2 else "--"
                            ax.text(j, i, txt, ha="center", va="center", fontsize=6)
                ax.imshow(grid, cmap=cmap, vmin=0, vmax=2, aspect="auto")
                ax.set_xticks(range(len(sigmas)), [f"{s:g}" for s in sigmas])
                ax.set_yticks(range(len(periods)), [_period(T) for T in periods])
                ax.set_title(f"{title}, $K_e/K_{{e,0}}$ = {r:g}")
                if row == 1:
                    ax.set_xlabel("noise σ [N]")
                if col == 0:
                    ax.set_ylabel("$T_s$ [s]")
    save_figure(fig, out / "realistic_sensitivity")
    return "realistic_sensitivity.png"


def _bool(x):
    if isinstance(x, str):
        return {"True": True, "False": False}.get(x, None)
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return None
    return bool(x)
