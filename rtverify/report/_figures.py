"""Matplotlib (Agg) figures of the study: paper Figs. 5-12 and the stability boundary.

Every function takes computed results (tables / time responses / controllers), returns a
``matplotlib.figure.Figure`` made at its print size (:data:`FULL_WIDTH_IN`,
:data:`HALF_WIDTH_IN`, text ≥ 8 pt, Type 42 fonts: :data:`RC`) and never computes anything
expensive itself. Figures carry no titles or figure numbers: the report's captions say what
is shown.
"""

from __future__ import annotations

import io
import os
from pathlib import Path
from typing import Mapping, Sequence

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from rtverify.model import StudyParams
from rtverify.status import BOUNDED_STATUSES, SIMULATION_STATUSES

__all__ = ["save_figure", "style_for", "figure_controller_magnitudes",
           "figure_position_error_angle", "figure_position_error_circle", "figure_force_error_circle",
           "figure_force_error_time", "figure_rms_against", "figure_stability_boundary"]

_KIND_COLOR = {"pd": ("C0", "C9"), "hinf": ("C3", "C1"), "h2": ("C2", "C8")}
_KIND_MARKER = {"pd": "o", "hinf": "s", "h2": "^"}

#: Print widths (inches) of the report's figures: the PDF is included at its natural size
#: (A4, 2.2 cm margins: 6.5 in text width), so the font sizes below are the printed ones.
FULL_WIDTH_IN = 6.3
HALF_WIDTH_IN = 3.1

#: Matplotlib settings of every figure: TrueType (Type 42) fonts in PDF and PS, and text of
#: at least 8 pt at print size. Applied with ``plt.rc_context`` (never globally).
RC = {"pdf.fonttype": 42, "ps.fonttype": 42, "font.size": 8.0, "axes.titlesize": 8.0,
      "axes.labelsize": 8.0, "xtick.labelsize": 8.0, "ytick.labelsize": 8.0,
      "legend.fontsize": 8.0, "figure.titlesize": 8.0, "legend.frameon": False,
      "lines.linewidth": 1.1, "lines.markersize": 3.5, "axes.linewidth": 0.6,
      "grid.linewidth": 0.4, "savefig.dpi": 200}


def style_for(kind: str, label: str = "", index: int = 0) -> dict:
    """Line style of a controller: colour by kind; ``index`` > 0 (a further variant of the
    same kind, e.g. another δ) is dashed, in a second colour, with open markers."""
    secondary = index > 0
    pair = _KIND_COLOR.get(kind, (f"C{4 + index % 4}", f"C{5 + index % 4}"))
    return {"color": pair[1] if secondary else pair[0],
            "marker": _KIND_MARKER.get(kind, "x"),
            "linestyle": "--" if secondary else "-",
            "markerfacecolor": "none" if secondary else None}


def _variant_styles(pairs) -> dict:
    """``{label: style}`` for (label, kind) pairs in order: the n-th variant of a kind gets
    ``index`` n."""
    seen: dict = {}
    out = {}
    for label, kind in pairs:
        if label in out:
            continue
        out[label] = style_for(kind, label, seen.get(kind, 0))
        seen[kind] = seen.get(kind, 0) + 1
    return out


def _figure(width_in: float, height_in: float, **kw):
    with plt.rc_context(RC):
        return plt.subplots(figsize=(width_in, height_in), layout="constrained", **kw)


def save_figure(fig, path: str | os.PathLike, *, formats: Sequence[str] = ("png", "pdf"),
                dpi: int = 200) -> list[Path]:
    """Save ``fig`` atomically as ``path.<fmt>`` for each format and close it.

    The figure keeps its size (it is made at print size); PDFs embed TrueType (Type 42)
    fonts.

    Returns
    -------
    list of Path
    """
    from rtverify._io import atomic_write_bytes
    path = Path(path)
    out = []
    with plt.rc_context(RC):
        for fmt in formats:
            buf = io.BytesIO()
            fig.savefig(buf, format=fmt, dpi=dpi,
                        metadata={"CreationDate": None} if fmt == "pdf" else None)
            out.append(atomic_write_bytes(path.with_suffix(f".{fmt}"), buf.getvalue()))
    plt.close(fig)
    return out


def _legend_below(fig, ax=None, ncol: int = 3, last=()):
    """One legend below the axes; entries named in ``last`` (markers) go after the lines."""
    handles, labels = (ax or fig.axes[0]).get_legend_handles_labels()
    order = sorted(range(len(labels)), key=lambda i: (labels[i] in last, i))
    handles, labels = [handles[i] for i in order], [labels[i] for i in order]
    if handles:
        fig.legend(handles, labels, loc="outside lower center", ncol=ncol,
                   handlelength=1.8, columnspacing=0.9, handletextpad=0.5)


def _plain_log_ticks(axis) -> None:
    """Decade ticks of a log axis as plain numbers (0.1, 1, 10, 100) when the range is
    small, else as powers of ten; minor ticks unlabelled (no colliding labels)."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter
    lo, hi = axis.get_view_interval()
    decades = np.log10(max(hi, 1e-300)) - np.log10(max(lo, 1e-300))
    if decades < 2.0:
        subs = (1.0, 2.0, 5.0)
    else:
        subs = (1.0,)
    axis.set_major_locator(LogLocator(base=10.0, subs=subs, numticks=12))
    axis.set_minor_locator(LogLocator(base=10.0, subs=np.arange(2, 10), numticks=12))
    axis.set_minor_formatter(NullFormatter())
    if max(abs(np.log10(max(lo, 1e-300))), abs(np.log10(max(hi, 1e-300)))) <= 4.5:
        axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))


def figure_controller_magnitudes(controllers: Mapping[str, object], *,
                                 omega_rad_s: np.ndarray | None = None,
                                 omega0_rad_s: float = 400.0, eps_rel: float | None = None,
                                 sensitive_below_rel: float | None = 0.1):
    """Fig. 5: Bode diagram (magnitude in dB, phase) of the force controllers at one ω0.

    Parameters
    ----------
    controllers : mapping label -> ForceController
    omega_rad_s : ndarray, optional
        Frequencies (rad/s); default 10⁻² … 10⁸ rad/s.
    omega0_rad_s : float
        Design frequency (rad/s), marked on the axis.
    eps_rel : float, optional
        The H∞/H₂ design's plant-pole shift ε relative to ω0; ε·ω0 is marked.
    sensitive_below_rel : float, optional
        Shade ω < this × ω0, the band where the H∞/H₂ controllers depend on ε.
    """
    w = np.logspace(-2, 8, 1201) if omega_rad_s is None else np.asarray(omega_rad_s, float)
    fig, (ax_m, ax_p) = _figure(FULL_WIDTH_IN, 4.4, nrows=2, sharex=True)
    kinds = [(label, getattr(c, "name", "lti")) for label, c in controllers.items()]
    styles = _variant_styles(kinds)
    with plt.rc_context(RC):
        for label, c in controllers.items():
            st = styles[label]
            K = np.asarray(c.frequency_response(w), complex)
            ax_m.semilogx(w, 20 * np.log10(np.abs(K)), color=st["color"],
                          linestyle=st["linestyle"], label=label)
            ax_p.semilogx(w, np.degrees(np.unwrap(np.angle(K))), color=st["color"],
                          linestyle=st["linestyle"])
        for ax in (ax_m, ax_p):
            if sensitive_below_rel:
                ax.axvspan(w[0], sensitive_below_rel * omega0_rad_s, color="0.93", zorder=-2,
                           label=(rf"$\omega < {sensitive_below_rel:g}\,\omega_0$"
                                  if ax is ax_m else None))
            ax.axvline(omega0_rad_s, color="0.45", lw=0.8, ls=":",
                       label=r"$\omega_0$" if ax is ax_m else None)
            if eps_rel:
                ax.axvline(eps_rel * omega0_rad_s, color="0.45", lw=0.8, ls="--",
                           label=(r"$\varepsilon = 10^{%d}\,\omega_0$" % round(np.log10(eps_rel))
                                  if ax is ax_m else None))
            ax.grid(True, which="major", alpha=0.35)
            ax.set_xlim(w[0], w[-1])
        ax_m.set_ylabel(r"$|K(j\omega)|$ [dB]")
        ax_p.set_ylabel(r"$\angle K(j\omega)$ [deg]")
        ax_p.set_xlabel(r"frequency $\omega$ [rad/s]")
        ax_p.set_xticks(10.0 ** np.arange(-2, 9, 2))
        _legend_below(fig, ax_m, ncol=4)
    return fig


def _window(resp, t_window):
    if t_window is None:
        t_window = (resp.spec.t_metric_start_s, resp.spec.t_end_s)
    t = resp.t_s
    return (t >= t_window[0]) & (t <= t_window[1])


def _response_styles(resps) -> dict:
    return _variant_styles([(r.spec.label, r.spec.controller) for r in resps])


def figure_position_error_angle(resps: Sequence, *, t_window=None):
    """Fig. 6: tangential position error against the path angle ψ over one revolution.

    The first response is drawn emphasised, the others (other controllers) for comparison.

    Parameters
    ----------
    resps : sequence of TimeResponse
    t_window : (float, float), optional
        Times shown (s); default the RMS window of the first scenario (paper: 1-2 s).
    """
    fig, ax = _figure(FULL_WIDTH_IN, 2.5)
    styles = _response_styles(resps)
    with plt.rc_context(RC):
        for i, r in enumerate(resps):
            m = _window(r, t_window if t_window is not None else
                        (resps[0].spec.t_metric_start_s, resps[0].spec.t_end_s))
            psi = np.degrees(np.mod(r.psi_rad[m], 2 * np.pi))
            order = np.argsort(psi, kind="stable")
            st = styles[r.spec.label]
            ax.plot(psi[order], r.e_tangential_m[m][order] * 1e6, color=st["color"],
                    linestyle="-" if i == 0 else "--", lw=1.3 if i == 0 else 0.9,
                    label=f"{r.spec.label} (RMS {r.rms_position_m * 1e6:.1f} µm)")
        ax.axhline(0.0, color="0.5", lw=0.6)
        ax.set_xlim(0, 360)
        ax.set_xticks(np.arange(0, 361, 45))
        ax.set_xlabel(r"path angle $\psi$ [deg]")
        ax.set_ylabel(r"tangential error $e_t$ [µm]")
        ax.grid(True, alpha=0.35)
        _legend_below(fig, ax, ncol=3)
    return fig


def figure_position_error_circle(resp, *, scale: float = 400.0, t_window=None,
                                 params: StudyParams | None = None):
    """The tangential position error drawn along the circle, magnified ``scale`` times.

    The curve is c + (R_d + scale · e_t(ψ)) (cos ψ, sin ψ) at the actual angle ψ over
    ``t_window``; the reference circle is drawn for comparison (the paper's Fig. 6 idiom;
    the report uses :func:`figure_position_error_angle`).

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
    fig, ax = _figure(HALF_WIDTH_IN, HALF_WIDTH_IN + 0.3)
    with plt.rc_context(RC):
        ax.plot(a + R * np.cos(th), b + R * np.sin(th), color="0.5", lw=1.0, label="reference")
        rr = R + scale * e
        ax.plot(a + rr * np.cos(psi), b + rr * np.sin(psi), color="C3", lw=1.2,
                label=f"tangential error × {scale:g}")
        ax.plot([a], [b], "k+")
        ax.set_aspect("equal")
        ax.set_xlabel(r"$x_1$ [m]")
        ax.set_ylabel(r"$x_2$ [m]")
        _legend_below(fig, ax, ncol=2)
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
    from matplotlib.collections import LineCollection
    p = StudyParams() if params is None else params
    a, b = p.environment.center_m
    R = p.desired_radius_m
    m = np.flatnonzero(_window(resp, t_window))
    idx = m[np.linspace(0, len(m) - 1, min(n_lines, len(m))).astype(int)]
    psi, e = resp.psi_rad[idx], resp.e_force_N[idx]
    th = np.linspace(0, 2 * np.pi, 400)
    fig, ax = _figure(HALF_WIDTH_IN, HALF_WIDTH_IN)
    with plt.rc_context(RC):
        ax.plot(a + R * np.cos(th), b + R * np.sin(th), color="0.5", lw=1.0)
        c, s = np.cos(psi), np.sin(psi)
        r_end = R - R * e / force_scale_N
        segs = np.stack([np.stack([a + R * c, b + R * s], -1),
                         np.stack([a + r_end * c, b + r_end * s], -1)], axis=1)
        ax.add_collection(LineCollection(segs, colors="C0", linewidths=1.0))
        ax.plot([a, a + R], [b, b], color="0.3", lw=2.0)
        ax.annotate(f"{force_scale_N:g} N", (a + R / 2, b), textcoords="offset points",
                    xytext=(0, 4), ha="center")
        ax.set_aspect("equal")
        ax.set_xlabel(r"$x_1$ [m]")
        ax.set_ylabel(r"$x_2$ [m]")
    return fig


def figure_force_error_time(resps: Sequence, *, t_window=None):
    """Fig. 8: normal force error against time (one line per response, first emphasised).

    Parameters
    ----------
    resps : sequence of TimeResponse
    t_window : (float, float)
    """
    fig, ax = _figure(HALF_WIDTH_IN, HALF_WIDTH_IN)
    if t_window is None and resps:
        t_window = (0.0, resps[0].spec.t_end_s)
    styles = _response_styles(resps)
    with plt.rc_context(RC):
        for i, r in enumerate(resps):
            m = _window(r, t_window)
            st = styles[r.spec.label]
            ax.plot(r.t_s[m], r.e_force_N[m], color=st["color"], lw=1.1 if i == 0 else 0.7,
                    alpha=1.0 if i == 0 else 0.75, label=r.spec.label, zorder=3 - i * 0.1)
        if resps:
            ax.axvspan(resps[0].spec.t_metric_start_s, resps[0].spec.t_end_s, color="0.92",
                       zorder=-1, label="RMS window")
        ax.set_xlabel("time [s]")
        ax.set_ylabel(r"normal force error $e_F$ [N]")
        ax.grid(True, alpha=0.35)
        _legend_below(fig, ax, ncol=2)
    return fig


def figure_rms_against(df: pd.DataFrame, *, x: str, y: str, xlabel: str, ylabel: str,
                       y_scale: float = 1.0, title: str = "", logy: bool = True,
                       mark_limit: float | None = None):
    """Figs. 9-12: an RMS metric against ω0 or τ_m, one line per controller variant.

    The line joins the bounded runs; runs that lost contact with the disk are circled, runs
    whose deviation from periodicity grows are boxed, and diverged runs (no RMS exists) are
    crosses on the lower axis edge. The legend sits below the axes.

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
        Axes title (the report leaves it empty: the caption says what is shown).
    logy : bool
    mark_limit : float, optional
        Draw a vertical line here (e.g. the paper's ω0 = 800 rad/s).
    """
    fig, ax = _figure(HALF_WIDTH_IN, 3.3)
    d = df[df["status"].isin([s.value for s in SIMULATION_STATUSES])]
    styles = _variant_styles(zip(d["label"], d["controller"]))
    unstable_x = []
    marks = {"contact_lost": dict(marker="o", markersize=8, label="contact lost"),
             "growing": dict(marker="s", markersize=8, label="growing")}
    drawn = set()
    with plt.rc_context(RC):
        for label, g in d.groupby("label", sort=False):
            g = g.sort_values(x)
            st = styles[label]
            ok = g["status"].isin([s.value for s in BOUNDED_STATUSES])
            ax.plot(g[x][ok], g[y][ok] * y_scale, label=label, color=st["color"],
                    marker=st["marker"], linestyle=st["linestyle"],
                    markerfacecolor=st["markerfacecolor"])
            lost = g["status"].eq("contact_lost")
            if "contact_lost" in g:
                lost |= ok & g["contact_lost"].astype(bool)
            for status, flag in (("contact_lost", lost), ("growing", g["status"].eq("growing"))):
                if flag.any():
                    mk = dict(marks[status])
                    lab = mk.pop("label")
                    ax.plot(g[x][flag], g[y][flag] * y_scale, linestyle="none",
                            markerfacecolor="none", markeredgecolor="0.35", markeredgewidth=0.7,
                            label=lab if status not in drawn else None, **mk)
                    drawn.add(status)
            unstable_x.append((g[x][~ok], st))
        if logy:
            ax.set_yscale("log")
            _plain_log_ticks(ax.yaxis)
        lo = ax.get_ylim()[0]
        first = True
        for xs, st in unstable_x:
            if len(xs):
                ax.plot(xs, np.full(len(xs), lo), linestyle="none", marker="x", markersize=5,
                        color=st["color"], clip_on=False,
                        label="diverged" if first else None)
                first = False
        ax.set_ylim(bottom=lo)
        if mark_limit is not None:
            ax.axvline(mark_limit, color="0.5", lw=0.8, ls=":")
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        if title:
            ax.set_title(title)
        ax.grid(True, which="major", alpha=0.35)
        _legend_below(fig, ax, ncol=2, last=("contact lost", "growing", "diverged"))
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
    fig, axes = _figure(FULL_WIDTH_IN, 2.9, ncols=n, sharey=True, squeeze=False)
    styles = _variant_styles(zip(d["label"], d["controller"]))
    with plt.rc_context(RC):
        for ax, label in zip(axes[0], labels):
            g = d[d["label"] == label]
            st = styles[label]
            stable = g["status"].eq("stable")
            if "contact_lost" in g:
                stable &= ~g["contact_lost"].astype(bool)
            bounded = g["status"].isin([s.value for s in BOUNDED_STATUSES])
            other = bounded & ~stable
            ax.scatter(g["omega0_rad_s"][stable], g["tau_m_s"][stable] * 1e3, s=12, marker="o",
                       facecolors="none", edgecolors=st["color"], linewidths=0.8,
                       label="simulated stable")
            if other.any():
                ax.scatter(g["omega0_rad_s"][other], g["tau_m_s"][other] * 1e3, s=16,
                           marker="^", color="orange", label="bounded, contact lost or growing")
            ax.scatter(g["omega0_rad_s"][~bounded], g["tau_m_s"][~bounded] * 1e3, s=14,
                       marker="x", color="k", linewidths=0.8, label="diverged")
            if certified is not None and len(certified):
                c = certified[(certified["label"] == label)].sort_values("omega0_rad_s")
                if len(c):
                    tm = c["tau_max_s"].to_numpy(float) * 1e3
                    ax.plot(c["omega0_rad_s"], np.where(np.isfinite(tm), tm, np.nan),
                            color=st["color"], lw=1.4, label=r"certified $\tau_{\max}(\omega_0)$")
            ax.axhline(2.5, color="0.6", lw=0.7, ls=":")
            ax.axvline(800, color="0.6", lw=0.7, ls=":")
            ax.set_title(label)
            ax.set_xlabel(r"$\omega_0$ [rad/s]")
            ax.set_ylim(0, 1.15 * max(5.0, float(np.nanmax(g["tau_m_s"])) * 1e3))
            ax.xaxis.set_major_locator(plt.MaxNLocator(4))
            ax.grid(True, alpha=0.35)
        axes[0][0].set_ylabel(r"$\tau_m$ [ms]")
        handles, names = {}, []
        for ax in axes[0]:
            for h, lab in zip(*ax.get_legend_handles_labels()):
                if lab not in handles:
                    handles[lab] = h
                    names.append(lab)
        fig.legend([handles[k] for k in names], names, loc="outside lower center",
                   ncol=len(names))
    return fig
