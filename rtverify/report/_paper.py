"""The report's figures and tables, made from the study's result tables.

Each ``make_*`` function takes computed results, writes files into a directory and returns
the paths; the experiment scripts and :func:`reproduce` both call them.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import pandas as pd

from rtverify.report._figures import (figure_controller_magnitudes, figure_force_error_circle,
                                      figure_force_error_time, figure_position_error_circle,
                                      figure_rms_against, figure_stability_boundary, save_figure)
from rtverify.report._latex import Column, latex_escape, latex_table
from rtverify._io import atomic_write_text
from rtverify.status import BOUNDED_STATUSES

__all__ = ["design_summary", "make_fig05", "make_fig06_07_08", "make_fig09_10", "make_fig11_12",
           "make_fig_stability", "make_tables", "numeric_bandwidth_rad_s", "FIGURES", "TABLES"]

#: Figure file stems (written as .png and .pdf).
FIGURES = ("fig05_controllers", "fig06_position_error", "fig07_force_error",
           "fig08_force_error_time", "fig09_rms_position_omega0", "fig10_rms_force_omega0",
           "fig11_rms_position_tau", "fig12_rms_force_tau", "fig_stability_boundary")

#: Table file stems (written as .tex).
TABLES = ("designs", "certified", "rms_omega0", "rms_tau", "theta2", "claims")


# -- designs ------------------------------------------------------------------------------------
def numeric_bandwidth_rad_s(controller, *, level=1 / math.sqrt(2)) -> float:
    """Bandwidth of T = K/(s² + K) on ë = u: highest ω with |T| >= level · max|T| (rad/s).

    Used only when ``rtverify.design`` (which computes it properly) is unavailable.
    """
    w = np.logspace(-1, 7, 40001)
    K = controller.frequency_response(w)
    T = np.abs(K / (-(w ** 2) + K))
    thr = level * T.max()
    above = np.flatnonzero(T >= thr)
    if not len(above) or above[-1] == len(w) - 1:
        return math.nan
    i = above[-1]
    # log-linear interpolation between w[i] (above) and w[i+1] (below)
    f = (T[i] - thr) / (T[i] - T[i + 1])
    return float(np.exp(np.log(w[i]) + f * (np.log(w[i + 1]) - np.log(w[i]))))


def design_summary(config, omega0_rad_s: float = 400.0, controller_factory=None):
    """Designs of every controller variant of a configuration at one ω0.

    Parameters
    ----------
    config : StudyConfig
    omega0_rad_s : float
    controller_factory : callable, optional
        Fallback builder (default: the study's factory).

    Returns
    -------
    (pandas.DataFrame, dict)
        Table ``variant, label, controller, omega0_rad_s, order, dimension, rho,
        bandwidth_rad_s, bandwidth_ratio, source, note`` and ``{label: ForceController}``
        of the designs that could be built.
    """
    from rtverify.study._evaluate import default_controller_factory
    try:
        from rtverify.design import design_controller
    except ImportError:
        design_controller = None
    factory = controller_factory or default_controller_factory
    rows, ctrls = [], {}
    for name, c in config.controllers.items():
        opts = dict(c.options)
        row = {"variant": name, "label": c.label, "controller": c.kind,
               "omega0_rad_s": omega0_rad_s, "order": math.nan, "dimension": math.nan,
               "rho": math.nan, "bandwidth_rad_s": math.nan, "source": "", "note": ""}
        try:
            if design_controller is not None:
                r = design_controller(c.kind, omega0_rad_s, **opts)
                fc = r.force_controller
                row.update(order=int(r.order), dimension=int(r.dimension),
                           rho=float(r.rho) if r.rho is not None else math.nan,
                           bandwidth_rad_s=float(r.bandwidth_rad_s), source="rtverify.design")
            else:
                fc = factory(c.kind, omega0_rad_s, opts)
                row.update(order=fc.order, dimension=2 * fc.order,
                           bandwidth_rad_s=numeric_bandwidth_rad_s(fc),
                           source="closedloop.pd_controller (design module unavailable)")
            ctrls[c.label] = fc
        except Exception as exc:
            row["note"] = f"{type(exc).__name__}: {exc}"[:160]
        rows.append(row)
    df = pd.DataFrame(rows)
    df["bandwidth_ratio"] = df["bandwidth_rad_s"] / df["omega0_rad_s"]
    return df, ctrls


# -- figures ------------------------------------------------------------------------------------
def make_fig05(controllers: dict, fig_dir, omega0_rad_s=400.0) -> list[Path]:
    """Fig. 5: controller magnitudes at ω0."""
    return save_figure(figure_controller_magnitudes(controllers, omega0_rad_s=omega0_rad_s),
                       Path(fig_dir) / "fig05_controllers")


def make_fig06_07_08(responses, fig_dir) -> list[Path]:
    """Figs. 6-8 from time responses (the first response is the paper's H∞ one)."""
    if not responses:
        return []
    fig_dir = Path(fig_dir)
    main = responses[0]
    out = save_figure(figure_position_error_circle(main), fig_dir / "fig06_position_error")
    out += save_figure(figure_force_error_circle(main), fig_dir / "fig07_force_error")
    out += save_figure(figure_force_error_time(responses), fig_dir / "fig08_force_error_time")
    return out


def make_fig09_10(results: pd.DataFrame, fig_dir) -> list[Path]:
    """Figs. 9-10: RMS position / force error against ω0 (sweep ``omega0``)."""
    d = results[results["sweep"] == "omega0"]
    kw = dict(x="omega0_rad_s", xlabel=r"design frequency $\omega_0$ [rad/s]", mark_limit=800.0)
    out = save_figure(figure_rms_against(d, y="rms_position_m", y_scale=1e6,
                                         ylabel=r"RMS tangential position error [µm]",
                                         title=r"Fig. 9: position error, $\tau_m$ = 1/400 s",
                                         **kw), Path(fig_dir) / "fig09_rms_position_omega0")
    out += save_figure(figure_rms_against(d, y="rms_force_N", ylabel="RMS normal force error [N]",
                                          title=r"Fig. 10: force error, $\tau_m$ = 1/400 s", **kw),
                       Path(fig_dir) / "fig10_rms_force_omega0")
    return out


def make_fig11_12(results: pd.DataFrame, fig_dir) -> list[Path]:
    """Figs. 11-12: RMS position / force error against τ_m (sweep ``tau``), all controllers."""
    d = results[results["sweep"] == "tau"].copy()
    d["tau_m_ms"] = d["tau_m_s"] * 1e3
    kw = dict(x="tau_m_ms", xlabel=r"motor time constant $\tau_m$ [ms]")
    out = save_figure(figure_rms_against(d, y="rms_position_m", y_scale=1e6,
                                         ylabel="RMS tangential position error [µm]",
                                         title=r"Fig. 11: position error, $\omega_0$ = 400 rad/s",
                                         **kw), Path(fig_dir) / "fig11_rms_position_tau")
    out += save_figure(figure_rms_against(d, y="rms_force_N", ylabel="RMS normal force error [N]",
                                          title=r"Fig. 12: force error, $\omega_0$ = 400 rad/s",
                                          **kw), Path(fig_dir) / "fig12_rms_force_tau")
    return out


def make_fig_stability(results: pd.DataFrame, certified: pd.DataFrame | None, fig_dir):
    """Certified τ_max(ω0) against the simulated stability grid (sweep ``stability_map``)."""
    d = results[results["sweep"] == "stability_map"]
    cert = None
    if certified is not None and len(certified):
        cert = certified[certified["variant"].isin(set(d["variant"]))]
    return save_figure(figure_stability_boundary(d, cert), Path(fig_dir) / "fig_stability_boundary")


# -- tables -------------------------------------------------------------------------------------
def _wide(d: pd.DataFrame, index: str, variants: list, labels: dict) -> pd.DataFrame:
    out = pd.DataFrame(index=sorted(d[index].unique()))
    for v in variants:
        g = d[d["variant"] == v].set_index(index)
        for m in ("rms_position_m", "rms_force_N"):
            s = g[m].where(g["status"].isin([s.value for s in BOUNDED_STATUSES]))
            out[f"{v}:{m}"] = s.reindex(out.index)
            out[f"{v}:status"] = g["status"].reindex(out.index)
    out.index.name = index
    return out.reset_index()


def _contiguous(x: np.ndarray, good: np.ndarray) -> tuple[float, float]:
    """Last x of the first contiguous run of ``good`` and the first x after it (NaN if none)."""
    idx = np.flatnonzero(good)
    if not len(idx):
        return math.nan, math.nan
    i = idx[0]
    while i + 1 < len(x) and good[i + 1]:
        i += 1
    return float(x[i]), float(x[i + 1]) if i + 1 < len(x) else math.nan


def _short(label: str) -> str:
    """Compact LaTeX name of a controller variant for table headers."""
    m = {"H-infinity": r"$H_\infty$", "H2": r"$H_2$", "PD": "PD"}
    if label in m:
        return m[label]
    if label.startswith("PD (delta = "):
        return r"PD, $\delta{=}$" + latex_escape(label[len("PD (delta = "):].split(" ")[0])
    return latex_escape(label)


def _rms_table(d, index, index_col: Column, caption, label, labels):
    variants = list(dict.fromkeys(d["variant"]))
    w = _wide(d, index, variants, labels)
    cols = [index_col]
    for v in variants:
        lab = _short(labels.get(v, v))
        cols.append(Column(f"{v}:rms_position_m", f"{lab}\n$e_t$", r"\micro\metre", scale=1e6,
                           missing="unst."))
        cols.append(Column(f"{v}:rms_force_N", f"{lab}\n$e_F$", r"\newton", missing="unst."))
    note = ("RMS over 1--2\\,s of the tangential position error $e_t$ and the normal force "
            "error $e_F$; ``unst.'' = the simulation diverged, ``--'' = not computed.")
    return latex_table(w, cols, caption=caption, label=label, note=note, size="footnotesize")


def make_tables(results: pd.DataFrame, designs: pd.DataFrame, certified: pd.DataFrame | None,
                claims: pd.DataFrame, table_dir) -> list[Path]:
    """Write every LaTeX table of the report into ``table_dir`` (``TABLES`` stems)."""
    table_dir = Path(table_dir)
    labels = dict(zip(results["variant"], results["label"]))
    labels.update(dict(zip(designs["variant"], designs["label"])))
    out = []

    def put(stem, text):
        out.append(atomic_write_text(table_dir / f"{stem}.tex", text))

    put("designs", latex_table(designs, [
        Column("label", "controller", kind="text"),
        Column("omega0_rad_s", r"$\omega_0$", r"\radian\per\second"),
        Column("order", "order\nper axis", kind="int"),
        Column("dimension", "dimension", kind="int"),
        Column("rho", r"$\rho$", digits=4),
        Column("bandwidth_rad_s", r"$\omega_b$", r"\radian\per\second", digits=4),
        Column("bandwidth_ratio", r"$\omega_b/\omega_0$", digits=4),
    ], caption=r"Force-controller designs at $\omega_0 = \qty{400}{\radian\per\second}$ "
               r"(dimension = both task axes).", label="tab:designs",
        note=latex_escape("; ".join(f"{r.label}: {r.note}" for r in designs.itertuples()
                                    if r.note)) or None))

    if certified is not None and len(certified):
        rows = []
        sm = results[(results["sweep"] == "omega0")]
        for v, g in certified.groupby("variant", sort=False):
            g = g.sort_values("omega0_rad_s")
            at = g[g["exact"].astype(bool) & np.isclose(g["omega0_rad_s"], 400.0)]
            gv = sm[sm["variant"] == v].sort_values("omega0_rad_s")
            bounded = gv["status"].isin([s.value for s in BOUNDED_STATUSES]).to_numpy()
            works = bounded & ~gv["contact_lost"].astype(bool).to_numpy()
            w_b, w_un = _contiguous(gv["omega0_rad_s"].to_numpy(float), bounded)
            w_c, _ = _contiguous(gv["omega0_rad_s"].to_numpy(float), works)
            ok = g[np.isfinite(g["tau_max_s"].astype(float))]
            rows.append({"label": g["label"].iloc[0],
                         "tau400": float(at["tau_max_s"].iloc[0]) if len(at) else math.nan,
                         "cert400": bool(at["certified"].iloc[0]) if len(at) else False,
                         "w_lim": float(g["omega0_limit_analytic_rad_s"].iloc[0]),
                         "w_contact": w_c, "w_sim": w_b, "w_un": w_un,
                         "note": "" if len(ok) else str(g["note"].iloc[0])[:60]})
        put("certified", latex_table(pd.DataFrame(rows), [
            Column("label", "controller", kind="text"),
            Column("tau400", "$\\tau_{\\max}$ at\n$\\omega_0{=}400$", r"\milli\second",
                   scale=1e3, digits=4),
            Column("cert400", "exact\ncheck", kind="bool"),
            Column("w_lim", "analytic\n$\\omega_{0,\\max}$", r"\radian\per\second", digits=4),
            Column("w_contact", "sim.: last\nin contact", r"\radian\per\second", digits=4),
            Column("w_sim", "sim.: last\nbounded", r"\radian\per\second", digits=4),
            Column("w_un", "sim.: first\nunstable", r"\radian\per\second", digits=4),
        ], caption=r"Certified lag margin at $\omega_0 = \qty{400}{\radian\per\second}$ and "
                   r"largest stable design frequency at $\tau_m = \qty{2.5}{\milli\second}$: "
                   r"analytic (linearised evaluation loop, worst configuration) against the "
                   r"nonlinear simulation ($\omega_0$ sweep grid).", label="tab:certified",
            note="``exact check'': the exact rational certification of rtverify.certify "
                 "passed. Simulated limits: the contiguous run of grid points, from the "
                 "lowest good $\\omega_0$ upwards, that keeps contact with the disk / stays "
                 "bounded, and the first diverged point above it. ``--'': none."))
    else:
        note = "" if certified is None else certified.attrs.get("note", "")
        put("certified", "\\begin{table}[htbp]\\centering\\caption{Certified lag margins.}"
            "\\label{tab:certified}\n\\begin{tabular}{l}\\toprule\nnot available: "
            f"{latex_escape(note or 'certify module missing')}\\\\\n\\bottomrule\\end{{tabular}}"
            "\n\\end{table}\n")

    om = results[results["sweep"] == "omega0"]
    put("rms_omega0", _rms_table(om, "omega0_rad_s",
                                 Column("omega0_rad_s", r"$\omega_0$", r"\radian\per\second"),
                                 r"RMS errors against the design frequency at "
                                 r"$\tau_m = \qty{2.5}{\milli\second}$ (Figs.~9--10).",
                                 "tab:rms-omega0", labels))
    tau = results[results["sweep"] == "tau"].copy()
    put("rms_tau", _rms_table(tau, "tau_m_s",
                              Column("tau_m_s", r"$\tau_m$", r"\milli\second", scale=1e3, digits=4),
                              r"RMS errors against the motor time constant at "
                              r"$\omega_0 = \qty{400}{\radian\per\second}$ (Figs.~11--12).",
                              "tab:rms-tau", labels))
    th = results[results["sweep"] == "theta2"].copy()
    if len(th):
        th = th.sort_values(["variant", "omega0_rad_s", "theta2_kg_m"])
        put("theta2", latex_table(th, [
            Column("label", "controller", kind="text"),
            Column("omega0_rad_s", r"$\omega_0$", r"\radian\per\second"),
            Column("theta2_kg_m", r"$\theta_2$", r"\kilo\gram\metre"),
            Column("rms_position_m", r"$e_t$", r"\micro\metre", scale=1e6, missing="unst."),
            Column("rms_force_N", r"$e_F$", r"\newton", missing="unst."),
        ], caption=r"Sensitivity to $\theta_2$ (Table~1: 10; formula (3): 5), "
                   r"$\tau_m = \qty{2.5}{\milli\second}$.", label="tab:theta2"))
    else:
        put("theta2", "% no theta2 sweep\n")
    put("claims", latex_table(claims, [
        Column("claim", "claim", kind="text"),
        Column("evidence", "evidence", kind="text"),
        Column("verdict", "verdict", kind="text"),
    ], caption="The paper's claims against the recomputed results.", label="tab:claims",
        colspec=r"p{0.2\linewidth}p{0.55\linewidth}p{0.17\linewidth}", size="footnotesize"))
    return out
