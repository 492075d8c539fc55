"""Matplotlib (Agg) figures of the study: paper Figs. 5-12 and the stability boundary.

Every function takes computed results (tables / time responses / controllers), returns a
``matplotlib.figure.Figure`` and never computes anything expensive itself.
"""

from __future__ import annotations

import io
import math
import os
from pathlib import Path
from typing import Mapping, Sequence

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from rtverify.model import StudyParams
from rtverify.status import BOUNDED_STATUSES, SIMULATION_STATUSES

__all__ = ["save_figure", "style_for", "figure_controller_magnitudes",
           "figure_position_error_circle", "figure_force_error_circle",
           "figure_force_error_time", "figure_rms_against", "figure_stability_boundary"]

_KIND_COLOR = {"pd": "C0", "hinf": "C3", "h2": "C2"}
_KIND_MARKER = {"pd": "o", "hinf": "s", "h2": "^"}


def style_for(kind: str, label: str = "", index: int = 0) -> dict:
    """Line style for a controller: colour by kind, dashed for secondary variants."""
    secondary = "delta" in label.lower() or index > 0
    return {"color": _KIND_COLOR.get(kind, f"C{4 + index}"),
            "marker": _KIND_MARKER.get(kind, "x"),
            "linestyle": "--" if secondary else "-",
            "markerfacecolor": "none" if secondary else None}


def save_figure(fig, path: str | os.PathLike, *, formats: Sequence[str] = ("png", "pdf"),
                dpi: int = 150) -> list[Path]:
    """Save ``fig`` atomically as ``path.<fmt>`` for each format and close it.

    Returns
    -------
    list of Path
    """
    from rtverify._io import atomic_write_bytes
    path = Path(path)
    out = []
    for fmt in formats:
        buf = io.BytesIO()
        fig.savefig(buf, format=fmt, dpi=dpi, bbox_inches="tight",
                    metadata={"CreationDate": None} if fmt == "pdf" else None)
        out.append(atomic_write_bytes(path.with_suffix(f".{fmt}"), buf.getvalue()))
    plt.close(fig)
    return out


def figure_controller_magnitudes(controllers: Mapping[str, object], *,
                                 omega_rad_s: np.ndarray | None = None, omega0_rad_s: float = 400.0):
    """Fig. 5: |K(jω)| of the force controllers designed for one ω0.

    Parameters
    ----------
    controllers : mapping label -> ForceController
    omega_rad_s : ndarray, optional
        Frequencies (rad/s); default 1 ... 1e6 rad/s.
    omega0_rad_s : float
        Design frequency (rad/s), marked on the axis.
    """
    w = np.logspace(0, 6, 600) if omega_rad_s is None else np.asarray(omega_rad_s, float)
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    for i, (label, c) in enumerate(controllers.items()):
        kind = getattr(c, "name", "lti")
        st = style_for(kind, label)
        ax.loglog(w, np.abs(c.frequency_response(w)), color=st["color"],
                  linestyle=st["linestyle"], label=label)
    ax.axvline(omega0_rad_s, color="0.6", lw=0.8, ls=":")
    ax.set_xlabel(r"frequency $\omega$ [rad/s]")
    ax.set_ylabel(r"$|K(j\omega)|$ [1/s$^2$ per N]")
    ax.set_title(rf"Force controllers designed for $\omega_0$ = {omega0_rad_s:g} rad/s")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    return fig


def _window(resp, t_window):
    if t_window is None:
        t_window = (resp.spec.t_metric_start_s, resp.spec.t_end_s)
    t = resp.t_s
    return (t >= t_window[0]) & (t <= t_window[1])


def figure_position_error_circle(resp, *, scale: float = 400.0, t_window=None,
                                 params: StudyParams | None = None):
    """Fig. 6: tangential position error drawn along the circle, magnified ``scale`` times.

    The curve is c + (R_d + scale · e_t(ψ)) (cos ψ, sin ψ) at the actual angle ψ over
    ``t_window``; the reference circle is drawn for comparison.

    Parameters
    ----------
    resp : TimeResponse
    scale : float
        Magnification of the position error (paper: 400).
    t_window : (float, float), optional
        Times shown (s); default the RMS window of the scenario (paper: 1-2 s).
    params : StudyParams, optional
    """
    p = StudyParams() if params is None else params
    a, b = p.environment.center_m
    R = p.desired_radius_m
    m = _window(resp, t_window)
    psi, e = resp.psi_rad[m], resp.e_tangential_m[m]
    th = np.linspace(0, 2 * np.pi, 400)
    fig, ax = plt.subplots(figsize=(5.2, 5.2))
    ax.plot(a + R * np.cos(th), b + R * np.sin(th), color="0.5", lw=1.0, label="reference")
    rr = R + scale * e
    ax.plot(a + rr * np.cos(psi), b + rr * np.sin(psi), color="C3", lw=1.2,
            label=f"position error × {scale:g}")
    ax.plot([a], [b], "k+")
    ax.set_aspect("equal")
    ax.set_xlabel(r"$x_1$ [m]")
    ax.set_ylabel(r"$x_2$ [m]")
    rms = resp.rms_position_m
    ax.set_title(f"{resp.spec.label}, $\\omega_0$ = {resp.spec.omega0_rad_s:g} rad/s: "
                 f"tangential error (RMS {rms * 1e6:.2g} µm)", fontsize=9)
    ax.legend(loc="upper right", fontsize=8)
    return fig


def figure_force_error_circle(resp, *, force_scale_N: float = 100.0, t_window=None,
                              n_lines: int = 180, params: StudyParams | None = None):
    """Fig. 7: normal force error as radial lines on the circle.

    A line from the circumference to the centre equals ``force_scale_N`` (paper: 100 N);
    positive errors (too little force) point inwards.

    Parameters
    ----------
    resp : TimeResponse
    force_scale_N : float
        Force represented by a line of length R_d.
    t_window : (float, float), optional
        Default the RMS window of the scenario.
    n_lines : int
        Number of lines drawn (evenly spaced samples of the window).
    params : StudyParams, optional
    """
    p = StudyParams() if params is None else params
    a, b = p.environment.center_m
    R = p.desired_radius_m
    m = np.flatnonzero(_window(resp, t_window))
    idx = m[np.linspace(0, len(m) - 1, min(n_lines, len(m))).astype(int)]
    psi, e = resp.psi_rad[idx], resp.e_force_N[idx]
    th = np.linspace(0, 2 * np.pi, 400)
    fig, ax = plt.subplots(figsize=(5.2, 5.2))
    ax.plot(a + R * np.cos(th), b + R * np.sin(th), color="0.5", lw=1.0)
    c, s = np.cos(psi), np.sin(psi)
    r_end = R - R * e / force_scale_N
    segs = np.stack([np.stack([a + R * c, b + R * s], -1),
                     np.stack([a + r_end * c, b + r_end * s], -1)], axis=1)
    from matplotlib.collections import LineCollection
    ax.add_collection(LineCollection(segs, colors="C0", linewidths=1.0))
    ax.plot([a, a + R], [b, b], color="0.3", lw=2.0)
    ax.annotate(f"{force_scale_N:g} N", (a + R / 2, b), textcoords="offset points",
                xytext=(0, 4), ha="center", fontsize=8)
    ax.set_aspect("equal")
    ax.set_xlabel(r"$x_1$ [m]")
    ax.set_ylabel(r"$x_2$ [m]")
    ax.set_title(f"{resp.spec.label}, $\\omega_0$ = {resp.spec.omega0_rad_s:g} rad/s: "
                 f"normal force error (RMS {resp.rms_force_N:.2g} N)", fontsize=9)
    return fig


def figure_force_error_time(resps: Sequence, *, t_window=None):
    """Fig. 8: normal force error against time (one line per response, first emphasised).

    Parameters
    ----------
    resps : sequence of TimeResponse
    t_window : (float, float)
    """
    fig, ax = plt.subplots(figsize=(6.5, 3.6))
    if t_window is None and resps:
        t_window = (0.0, resps[0].spec.t_end_s)
    for i, r in enumerate(resps):
        m = _window(r, t_window)
        st = style_for(r.spec.controller, r.spec.label)
        ax.plot(r.t_s[m], r.e_force_N[m], color=st["color"], lw=1.2 if i == 0 else 0.8,
                alpha=1.0 if i == 0 else 0.7, label=r.spec.label)
    if resps:
        ax.axvspan(resps[0].spec.t_metric_start_s, resps[0].spec.t_end_s, color="0.92",
                   zorder=-1, label="RMS window")
    ax.set_xlabel("time [s]")
    ax.set_ylabel(r"normal force error $e_F$ [N]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def figure_rms_against(df: pd.DataFrame, *, x: str, y: str, xlabel: str, ylabel: str,
                       y_scale: float = 1.0, title: str = "", logy: bool = True,
                       mark_limit: float | None = None):
    """Figs. 9-12: an RMS metric against ω0 or τ_m, one line per controller variant.

    Unstable scenarios are drawn as crosses on the lower axis edge (no RMS exists); bounded
    runs that lost contact with the disk are circled.

    Parameters
    ----------
    df : DataFrame
        Sweep table (``label``, ``controller``, ``status``, ``x``, ``y`` columns).
    x, y : str
        Column names.
    xlabel, ylabel : str
    y_scale : float
        Multiplier for display (e.g. 1e6 for µm).
    title : str
    logy : bool
    mark_limit : float, optional
        Draw a vertical line here (e.g. the paper's ω0 = 800 rad/s).
    """
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    d = df[df["status"].isin([s.value for s in SIMULATION_STATUSES])]
    unstable_x = []
    lost_drawn = False
    for label, g in d.groupby("label", sort=False):
        g = g.sort_values(x)
        st = style_for(g["controller"].iloc[0], label)
        ok = g["status"].isin([s.value for s in BOUNDED_STATUSES])
        ax.plot(g[x][ok], g[y][ok] * y_scale, label=label, color=st["color"],
                marker=st["marker"], linestyle=st["linestyle"], markersize=4,
                markerfacecolor=st["markerfacecolor"])
        if "contact_lost" in g:
            lost = ok & g["contact_lost"].astype(bool)
            if lost.any():
                ax.plot(g[x][lost], g[y][lost] * y_scale, linestyle="none", marker="o",
                        markersize=9, markerfacecolor="none", markeredgecolor="0.4",
                        label="contact lost" if not lost_drawn else None)
                lost_drawn = True
        unstable_x.append((g[x][~ok], st))
    if logy:
        ax.set_yscale("log")
    lo = ax.get_ylim()[0]
    first = True
    for xs, st in unstable_x:
        if len(xs):
            ax.plot(xs, np.full(len(xs), lo), linestyle="none", marker="x", color=st["color"],
                    clip_on=False, label="unstable (colour: controller)" if first else None)
            first = False
    ax.set_ylim(bottom=lo)
    if mark_limit is not None:
        ax.axvline(mark_limit, color="0.5", lw=0.8, ls=":")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def figure_stability_boundary(map_df: pd.DataFrame, certified: pd.DataFrame | None = None):
    """Certified lag margin τ_max(ω0) against the simulated stable / unstable grid.

    Parameters
    ----------
    map_df : DataFrame
        Stability-map sweep (``label``, ``controller``, ``omega0_rad_s``, ``tau_m_s``,
        ``status``, optionally ``contact_lost``: bounded runs that lost contact are drawn
        as triangles).
    certified : DataFrame, optional
        ``label``, ``controller``, ``omega0_rad_s``, ``tau_max_s`` (certified margin; the
        loop is stable for τ_m < τ_max). Omitted when the certify module is unavailable.
    """
    d = map_df[map_df["status"].isin([s.value for s in SIMULATION_STATUSES])]
    labels = list(dict.fromkeys(d["label"]))
    n = max(1, len(labels))
    fig, axes = plt.subplots(1, n, figsize=(3.6 * n, 3.8), sharey=True, squeeze=False)
    for ax, label in zip(axes[0], labels):
        g = d[d["label"] == label]
        kind = g["controller"].iloc[0]
        st = style_for(kind, label)
        ok = g["status"].isin([s.value for s in BOUNDED_STATUSES])
        lost = ok & g["contact_lost"].astype(bool) if "contact_lost" in g else ok & False
        keep = ok & ~lost
        ax.scatter(g["omega0_rad_s"][keep], g["tau_m_s"][keep] * 1e3, s=14, marker="o",
                   facecolors="none", edgecolors=st["color"], label="simulated stable")
        if lost.any():
            ax.scatter(g["omega0_rad_s"][lost], g["tau_m_s"][lost] * 1e3, s=18, marker="^",
                       color="orange", label="bounded, contact lost")
        ax.scatter(g["omega0_rad_s"][~ok], g["tau_m_s"][~ok] * 1e3, s=16, marker="x",
                   color="k", label="simulated unstable")
        if certified is not None and len(certified):
            c = certified[(certified["label"] == label)].sort_values("omega0_rad_s")
            if len(c):
                tm = c["tau_max_s"].to_numpy(float) * 1e3
                ax.plot(c["omega0_rad_s"], np.where(np.isfinite(tm), tm, np.nan),
                        color=st["color"], lw=1.5, label=r"certified $\tau_{max}(\omega_0)$")
        ax.axhline(2.5, color="0.6", lw=0.7, ls=":")
        ax.axvline(800, color="0.6", lw=0.7, ls=":")
        ax.set_title(label, fontsize=10)
        ax.set_xlabel(r"$\omega_0$ [rad/s]")
        ax.set_ylim(0, 1.15 * max(5.0, float(np.nanmax(g["tau_m_s"])) * 1e3))
        ax.grid(True, alpha=0.3)
    axes[0][0].set_ylabel(r"$\tau_m$ [ms]")
    handles, names = {}, []
    for ax in axes[0]:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in handles:
                handles[lab] = h
                names.append(lab)
    fig.tight_layout(rect=(0, 0.1, 1, 1))
    fig.legend([handles[n] for n in names], names, loc="lower center", ncol=len(names),
               fontsize=8, frameon=False)
    return fig
