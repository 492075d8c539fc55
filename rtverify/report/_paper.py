"""The report's figures and tables, made from the study's result tables.

Each ``make_*`` function takes computed results, writes files into a directory and returns
the paths; the experiment scripts and :func:`reproduce` both call them.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from rtverify.report._figures import (figure_controller_magnitudes, figure_force_error_circle,
                                      figure_force_error_time, figure_position_error_angle,
                                      figure_rms_against, figure_stability_boundary, save_figure)
from rtverify.report._latex import Column, latex_escape, latex_table
from rtverify._io import atomic_write_text
from rtverify.status import BOUNDED_STATUSES

__all__ = ["design_summary", "make_fig05", "make_fig06_07_08", "make_fig09_10", "make_fig11_12",
           "make_fig_stability", "make_tables", "certified_table", "numeric_bandwidth_rad_s",
           "FIGURES", "TABLES"]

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
    """Fig. 5: Bode diagram of the controllers at ω0 (ε of the H∞/H₂ designs marked)."""
    try:
        from rtverify.design import DEFAULT_EPS_REL as eps_rel
    except ImportError:
        eps_rel = None
    return save_figure(figure_controller_magnitudes(controllers, omega0_rad_s=omega0_rad_s,
                                                    eps_rel=eps_rel),
                       Path(fig_dir) / "fig05_controllers")


def make_fig06_07_08(responses, fig_dir) -> list[Path]:
    """Figs. 6-8 from time responses (the first response is the paper's H∞ one)."""
    if not responses:
        return []
    fig_dir = Path(fig_dir)
    main = responses[0]
    out = save_figure(figure_position_error_angle(responses), fig_dir / "fig06_position_error")
    out += save_figure(figure_force_error_circle(main), fig_dir / "fig07_force_error")
    out += save_figure(figure_force_error_time(responses), fig_dir / "fig08_force_error_time")
    return out


def make_fig09_10(results: pd.DataFrame, fig_dir) -> list[Path]:
    """Figs. 9-10: RMS position / force error against ω0 (sweep ``omega0``)."""
    d = results[results["sweep"] == "omega0"]
    kw = dict(x="omega0_rad_s", xlabel=r"design frequency $\omega_0$ [rad/s]", mark_limit=800.0)
    out = save_figure(figure_rms_against(d, y="rms_position_m", y_scale=1e6,
                                         ylabel=r"RMS tangential error $e_t$ [µm]", **kw),
                      Path(fig_dir) / "fig09_rms_position_omega0")
    out += save_figure(figure_rms_against(d, y="rms_force_N",
                                          ylabel=r"RMS normal force error $e_F$ [N]", **kw),
                       Path(fig_dir) / "fig10_rms_force_omega0")
    return out


def make_fig11_12(results: pd.DataFrame, fig_dir) -> list[Path]:
    """Figs. 11-12: RMS position / force error against τ_m (sweep ``tau``), all controllers."""
    d = results[results["sweep"] == "tau"].copy()
    d["tau_m_ms"] = d["tau_m_s"] * 1e3
    kw = dict(x="tau_m_ms", xlabel=r"motor time constant $\tau_m$ [ms]")
    out = save_figure(figure_rms_against(d, y="rms_position_m", y_scale=1e6,
                                         ylabel=r"RMS tangential error $e_t$ [µm]", **kw),
                      Path(fig_dir) / "fig11_rms_position_tau")
    out += save_figure(figure_rms_against(d, y="rms_force_N",
                                          ylabel=r"RMS normal force error $e_F$ [N]", **kw),
                       Path(fig_dir) / "fig12_rms_force_tau")
    return out


def make_fig_stability(results: pd.DataFrame, certified: pd.DataFrame | None, fig_dir):
    """Certified τ_max(ω0) against the simulated stability grid (sweep ``stability_map``)."""
    d = results[results["sweep"] == "stability_map"]
    cert = None
    if certified is not None and len(certified):
        cert = certified[certified["variant"].isin(set(d["variant"]))]
    return save_figure(figure_stability_boundary(d, cert), Path(fig_dir) / "fig_stability_boundary")


# -- tables -------------------------------------------------------------------------------------
def _status(g: pd.DataFrame) -> pd.Series:
    """The row statuses, with bounded runs that lost contact marked ``contact_lost``."""
    st = g["status"].astype(str)
    if "contact_lost" in g:
        st = st.where(~(g["contact_lost"].astype(bool) & st.eq("stable")), "contact_lost")
    return st


def _wide(d: pd.DataFrame, index: str, variants: list) -> pd.DataFrame:
    out = pd.DataFrame(index=sorted(d[index].unique()))
    for v in variants:
        g = d[d["variant"] == v].set_index(index)
        bounded = g["status"].isin([s.value for s in BOUNDED_STATUSES])
        for m in ("rms_position_m", "rms_force_N"):
            out[f"{v}:{m}"] = g[m].where(bounded).reindex(out.index)
        out[f"{v}:status"] = _status(g).reindex(out.index)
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


def _rms_table(d, index, index_col: Column, caption, label, labels):
    variants = list(dict.fromkeys(d["variant"]))
    w = _wide(d, index, variants)
    cols, groups = [index_col], [("", 1)]
    for v in variants:
        cols.append(Column(f"{v}:rms_position_m", "$e_t$", r"\micro\metre", scale=1e6,
                           decimals=1, status=f"{v}:status"))
        cols.append(Column(f"{v}:rms_force_N", "$e_F$", r"\newton", decimals=2,
                           status=f"{v}:status"))
        groups.append((latex_escape(labels.get(v, v)), 2))
    note = ("RMS over the last second of the run (1--2\\,s) of the tangential position error "
            "$e_t$ and the normal force error $e_F$; ``--'' = not computed")
    return latex_table(w, cols, caption=caption, label=label, note=note, size="footnotesize",
                       header_groups=groups, fit_width=True)


def _certified_rows(results, certified, limits) -> pd.DataFrame:
    rows = []
    sm = results[(results["sweep"] == "omega0")]
    lim = {} if limits is None or not len(limits) else limits.set_index("variant").to_dict("index")
    for v, g in certified.groupby("variant", sort=False):
        g = g.sort_values("omega0_rad_s")
        at = g[g["exact"].astype(bool) & np.isclose(g["omega0_rad_s"], 400.0)]
        gv = sm[sm["variant"] == v].sort_values("omega0_rad_s")
        bounded = gv["status"].isin([s.value for s in BOUNDED_STATUSES]).to_numpy()
        works = _status(gv).eq("stable").to_numpy()
        w_b, _ = _contiguous(gv["omega0_rad_s"].to_numpy(float), bounded)
        w_c, _ = _contiguous(gv["omega0_rad_s"].to_numpy(float), works)
        above = gv[(gv["omega0_rad_s"] > (w_b if np.isfinite(w_b) else -1.0))
                   & gv["status"].eq("diverged")]
        rows.append({"label": g["label"].iloc[0],
                     "tau400": float(at["tau_max_s"].iloc[0]) if len(at) else math.nan,
                     "cert400": bool(at["certified"].iloc[0]) if len(at) else False,
                     "w_lim": float(g["omega0_limit_analytic_rad_s"].iloc[0]),
                     "w_lmi": float(lim.get(v, {}).get("omega0_limit_lmi_rad_s", math.nan)),
                     "w_floquet": float(lim.get(v, {}).get("omega0_limit_floquet_rad_s",
                                                           math.nan)),
                     "w_contact": w_c, "w_sim": w_b,
                     "w_div": float(above["omega0_rad_s"].min()) if len(above) else math.nan})
    return pd.DataFrame(rows)


def certified_table(results: pd.DataFrame, certified: pd.DataFrame,
                    limits: pd.DataFrame | None = None) -> tuple[pd.DataFrame, str]:
    """The stability-limits table (lag margin at ω0 = 400 and ω0 limits by every route).

    Returns
    -------
    (DataFrame, str)
        The rows (``label``, ``tau400``, ``cert400``, ``w_lim``, ``w_lmi``, ``w_floquet``,
        ``w_contact``, ``w_sim``, ``w_div``) and the LaTeX table.
    """
    rows = _certified_rows(results, certified, limits)
    grid = results.loc[results["sweep"] == "omega0", "omega0_rad_s"]
    step = float(np.median(np.diff(np.sort(grid.unique())))) if grid.nunique() > 1 else math.nan
    text = latex_table(rows, [
        Column("label", "controller", kind="text"),
        Column("tau400", "$\\tau_{\\max}$", r"\milli\second", scale=1e3, decimals=3),
        Column("cert400", "exact", kind="bool"),
        Column("w_lim", "analytic", decimals=1),
        Column("w_lmi", "LMI", decimals=1),
        Column("w_floquet", "Floquet", decimals=1),
        Column("w_contact", "in contact", decimals=0),
        Column("w_sim", "bounded", decimals=0),
        Column("w_div", "diverged", decimals=0),
    ], caption=r"Stability limits. Certified lag margin $\tau_{\max}$ at "
               r"$\omega_0 = \qty{400}{\radian\per\second}$, and the largest stable design "
               r"frequency $\omega_0$ [\unit{\radian\per\second}] at "
               r"$\tau_m = \qty{2.5}{\milli\second}$ by every route.", label="tab:certified",
        header_groups=[("", 1), (r"at $\omega_0 = 400$", 2),
                       (r"$\omega_{0,\max}$ [\unit{\radian\per\second}]", 3),
                       (r"simulation, $\omega_0$ grid [\unit{\radian\per\second}]", 3)],
        note="``exact'': the margin passed the exact rational check. Analytic: every frozen "
             "configuration of the linearised evaluation loop is stable. LMI: a "
             "parameter-dependent Lyapunov function certifies every $\\tau \\in "
             "[1/800\\,\\mathrm{s}, \\tau_m]$ and the rate-bounded variation of the "
             "configuration. Floquet: the periodic orbit of the nonlinear evaluation model "
             "is locally stable. Simulation"
             + (f" (grid step \\qty{{{step:g}}}{{\\radian\\per\\second}})"
                if np.isfinite(step) else "")
             + ": the last $\\omega_0$ of the contiguous run from the lowest good point "
             "upwards that keeps contact with the disk, the last that stays bounded, and the "
             "first diverged point above it; ``--'' = none on the grid or not computed",
        fit_width=True)
    return rows, text


def make_tables(results: pd.DataFrame, designs: pd.DataFrame, certified: pd.DataFrame | None,
                claims: pd.DataFrame, table_dir, limits: pd.DataFrame | None = None) -> list[Path]:
    """Write every LaTeX table of the report into ``table_dir`` (``TABLES`` stems).

    ``limits``: :func:`rtverify.study.stability_limits` (LMI and Floquet ω0 limits).
    """
    table_dir = Path(table_dir)
    labels = dict(zip(results["variant"], results["label"]))
    labels.update(dict(zip(designs["variant"], designs["label"])))
    out = []

    def put(stem, text):
        out.append(atomic_write_text(table_dir / f"{stem}.tex", text))

    put("designs", latex_table(designs, [
        Column("label", "controller", kind="text"),
        Column("order", "order\nper axis", kind="int"),
        Column("dimension", "dimension", kind="int"),
        Column("rho", r"$\rho$", decimals=4),
        Column("bandwidth_rad_s", r"$\omega_b$", r"\radian\per\second", decimals=1),
        Column("bandwidth_ratio", r"$\omega_b/\omega_0$", decimals=3),
    ], caption=r"Force-controller designs at $\omega_0 = \qty{400}{\radian\per\second}$: "
               r"order per task axis and dimension for both axes, the $H_\infty$ "
               r"weight parameter $\rho$, and the bandwidth $\omega_b$ of $K/(s^2+K)$.",
        label="tab:designs",
        note=latex_escape("; ".join(f"{r.label}: {r.note}" for r in designs.itertuples()
                                    if r.note)) or None))

    if certified is not None and len(certified):
        put("certified", certified_table(results, certified, limits)[1])
    else:
        note = "" if certified is None else certified.attrs.get("note", "")
        put("certified", "\\begin{table}[htbp]\\centering\\caption{Stability limits.}"
            "\\label{tab:certified}\n\\begin{tabular}{l}\\toprule\nnot available: "
            f"{latex_escape(note or 'certify module missing')}\\\\\n\\bottomrule\\end{{tabular}}"
            "\n\\end{table}\n")

    om = results[results["sweep"] == "omega0"]
    put("rms_omega0", _rms_table(om, "omega0_rad_s",
                                 Column("omega0_rad_s", r"$\omega_0$", r"\radian\per\second",
                                        decimals=0),
                                 r"RMS errors against the design frequency at "
                                 r"$\tau_m = \qty{2.5}{\milli\second}$ (Figs.~\ref{fig:rms-omega0}"
                                 r"a and b).", "tab:rms-omega0", labels))
    tau = results[results["sweep"] == "tau"].copy()
    put("rms_tau", _rms_table(tau, "tau_m_s",
                              Column("tau_m_s", r"$\tau_m$", r"\milli\second", scale=1e3,
                                     decimals=3),
                              r"RMS errors against the motor time constant at "
                              r"$\omega_0 = \qty{400}{\radian\per\second}$ "
                              r"(Figs.~\ref{fig:rms-tau}a and b).", "tab:rms-tau", labels))
    th = results[results["sweep"] == "theta2"].copy()
    if len(th):
        order = {v: i for i, v in enumerate(dict.fromkeys(results["variant"]))}
        th = th.assign(_o=th["variant"].map(order), status=_status(th))
        th = th.sort_values(["_o", "omega0_rad_s", "theta2_kg_m"])
        put("theta2", latex_table(th, [
            Column("label", "controller", kind="text"),
            Column("omega0_rad_s", r"$\omega_0$", r"\radian\per\second", decimals=0),
            Column("theta2_kg_m", r"$\theta_2$", r"\kilo\gram\metre", decimals=0),
            Column("rms_position_m", r"$e_t$", r"\micro\metre", scale=1e6, decimals=1,
                   status="status"),
            Column("rms_force_N", r"$e_F$", r"\newton", decimals=2, status="status"),
        ], caption=r"Sensitivity to $\theta_2$ (Table~1 of the paper: 10; formula (3): 5) at "
                   r"$\tau_m = \qty{2.5}{\milli\second}$.", label="tab:theta2",
            size="footnotesize"))
    else:
        put("theta2", "% no theta2 sweep\n")
    put("claims", latex_table(claims, [
        Column("claim", "claim", kind="text"),
        Column("evidence", "evidence", kind="text"),
        Column("verdict", "verdict", kind="text"),
    ], caption="The paper's claims against the recomputed results.", label="tab:claims",
        colspec=r">{\raggedright\arraybackslash}p{0.2\linewidth}"
                r">{\raggedright\arraybackslash}p{0.53\linewidth}"
                r">{\raggedright\arraybackslash}p{0.19\linewidth}",
        size="footnotesize", placement="longtable"))
    return out
