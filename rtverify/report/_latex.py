"""``booktabs`` + ``siunitx`` LaTeX tables generated from result tables."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Callable, Sequence

import pandas as pd

__all__ = ["Column", "latex_table", "latex_escape"]

_ESC = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#",
        "_": r"\_", "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}", "^": r"\^{}"}
_UNICODE = {"∞": r"$\infty$", "≈": r"$\approx$", "≤": r"$\le$", "≥": r"$\ge$", "µ": r"\textmu{}",
            "τ": r"$\tau$", "ω": r"$\omega$", "δ": r"$\delta$", "θ": r"$\theta$", "ρ": r"$\rho$",
            "×": r"$\times$", "→": r"$\to$", "–": "--", "—": "---", "±": r"$\pm$",
            "₀": r"$_0$", "₂": r"$_2$", "²": r"$^2$", "√": r"$\surd$", "≠": r"$\neq$",
            "ε": r"$\varepsilon$"}


_TOKENS = {"ω0": r"$\omega_0$", "τ_m": r"$\tau_m$", "τ_max": r"$\tau_{\max}$",
           "θ2": r"$\theta_2$", "H∞": r"$H_\infty$", "10³": r"$10^3$", "10²": r"$10^2$",
           "§": r"\S{}"}
_TOKEN_RE = re.compile("|".join(re.escape(t) for t in sorted(_TOKENS, key=len, reverse=True)))


def _escape_chars(text: str) -> str:
    return "".join(_ESC.get(ch) or _UNICODE.get(ch) or ch for ch in text)


def latex_escape(text: str) -> str:
    """Escape LaTeX specials and map the Unicode symbols used in messages to LaTeX.

    Multi-character tokens of the study's messages (``ω0``, ``τ_m``, ``H∞``, ...) become
    proper math (``$\\omega_0$``); everything else is escaped character by character.
    """
    text = str(text)
    out, pos = [], 0
    for m in _TOKEN_RE.finditer(text):
        out.append(_escape_chars(text[pos:m.start()]))
        out.append(_TOKENS[m.group()])
        pos = m.end()
    out.append(_escape_chars(text[pos:]))
    return "".join(out)


@dataclass(frozen=True)
class Column:
    """One column of a generated table.

    Parameters
    ----------
    name : str
        DataFrame column.
    header : str
        LaTeX header text (already LaTeX); ``"\\n"`` breaks it into stacked lines.
    unit : str, optional
        siunitx unit macro string, e.g. ``r"\\micro\\metre"``; shown as ``[\\unit{...}]``.
    scale : float
        Multiply values before formatting (e.g. 1e6 for µm).
    digits : int
        Significant digits for numbers.
    kind : {"num", "text", "bool", "int", "raw"}
        ``num`` → ``\\num{}``, ``text`` → escaped text, ``raw`` → verbatim LaTeX.
    missing : str
        Shown for NaN / None.
    formatter : callable, optional
        Custom ``value -> LaTeX`` (overrides ``kind``).
    """

    name: str
    header: str
    unit: str | None = None
    scale: float = 1.0
    digits: int = 3
    kind: str = "num"
    missing: str = "--"
    formatter: Callable | None = None

    def cell(self, v) -> str:
        if self.formatter is not None:
            return self.formatter(v)
        if v is None or (isinstance(v, float) and math.isnan(v)):
            return self.missing
        if self.kind == "text":
            return latex_escape(v)
        if self.kind == "raw":
            return str(v)
        if self.kind == "bool":
            return "yes" if bool(v) else "no"
        if self.kind == "int":
            return f"{int(v):d}"
        x = float(v) * self.scale
        if math.isinf(x):
            return r"$\infty$" if x > 0 else r"$-\infty$"
        return rf"\num{{{x:.{self.digits}g}}}"

    @property
    def align(self) -> str:
        return "l" if self.kind in ("text", "raw") else "r"

    def head(self) -> str:
        """Header cell: the header lines (split at ``\\n``) and the unit, stacked."""
        lines = self.header.split("\n")
        if self.unit:
            lines.append(rf"{{[\unit{{{self.unit}}}]}}")   # braces: not read as \\[len]
        if len(lines) == 1:
            return lines[0]
        return r"\shortstack{" + r" \\ ".join(lines) + "}"


def latex_table(df: pd.DataFrame | None, columns: Sequence[Column], *, caption: str, label: str,
                note: str | None = None, size: str | None = None, placement: str = "htbp",
                colspec: str | None = None, groups: Sequence[tuple[str, pd.DataFrame]] | None = None,
                fit_width: bool = False, empty: str = "(no data)") -> str:
    """Render a DataFrame as a floating ``booktabs`` table with ``siunitx`` numbers.

    Parameters
    ----------
    df : DataFrame or None
        The rows (None when ``groups`` is given).
    columns : sequence of Column
    caption : str
        LaTeX caption text.
    label : str
        ``\\label`` key (e.g. ``"tab:designs"``).
    note : str, optional
        LaTeX text set in small type under the table.
    size : str, optional
        A font-size command for the table body, e.g. ``"small"`` or ``"footnotesize"``.
    placement : str
    colspec : str, optional
        Override the column specification (e.g. with ``p{}`` columns for long text).
    groups : sequence of (str, DataFrame), optional
        Row groups instead of ``df``: each starts with its title (LaTeX) spanning the
        table, groups are separated by a rule.
    fit_width : bool
        Scale the tabular to the line width (``\\resizebox``, needs graphicx).
    empty : str
        Text of the row shown for an empty table or group (LaTeX).

    Returns
    -------
    str
        A complete ``table`` environment (needs ``booktabs`` and ``siunitx``).
    """
    spec = colspec or "".join(c.align for c in columns)
    n = len(columns)
    lines = [rf"\begin{{table}}[{placement}]", r"\centering"]
    if size:
        lines.append("\\" + size)
    lines += [rf"\caption{{{caption}}}", rf"\label{{{label}}}"]
    if fit_width:
        lines.append(r"\resizebox{\linewidth}{!}{%")
    lines += [rf"\begin{{tabular}}{{{spec}}}", r"\toprule",
              " & ".join(c.head() for c in columns) + r" \\", r"\midrule"]

    def body(frame):
        if frame is None or len(frame) == 0:
            return [rf"\multicolumn{{{n}}}{{c}}{{{empty}}} \\"]
        return [" & ".join(c.cell(row[c.name]) for c in columns) + r" \\"
                for _, row in frame.iterrows()]

    if groups is None:
        lines += body(df)
    else:
        for i, (title, frame) in enumerate(groups):
            if i:
                lines.append(r"\midrule")
            lines.append(rf"\multicolumn{{{n}}}{{l}}{{{title}}} \\")
            lines += body(frame)
    lines += [r"\bottomrule", r"\end{tabular}" + ("}" if fit_width else "")]
    if note:
        lines += [r"\par\smallskip", rf"{{\footnotesize {note}\par}}"]
    lines += [r"\end{table}", ""]
    return "\n".join(lines)
