"""``booktabs`` + ``siunitx`` LaTeX tables generated from result tables."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
import pandas as pd

__all__ = ["Column", "latex_table", "latex_escape", "latex_tt"]

_ESC = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#",
        "_": r"\_", "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}", "^": r"\^{}"}
_UNICODE = {"∞": r"$\infty$", "≈": r"$\approx$", "≤": r"$\le$", "≥": r"$\ge$", "µ": r"\textmu{}",
            "τ": r"$\tau$", "ω": r"$\omega$", "δ": r"$\delta$", "θ": r"$\theta$", "ρ": r"$\rho$",
            "×": r"$\times$", "→": r"$\to$", "–": "--", "—": "---", "±": r"$\pm$",
            "₀": r"$_0$", "₁": r"$_1$", "₂": r"$_2$", "₃": r"$_3$", "⁶": r"$^6$", "²": r"$^2$", "√": r"$\surd$", "≠": r"$\neq$",
            "ε": r"$\varepsilon$", "κ": r"$\kappa$", "ψ": r"$\psi$", "⁻": r"$^-$",
            "¹": r"$^1$", "⁴": r"$^4$", "⁵": r"$^5$", "“": "``", "”": "''"}


_TOKENS = {"ω0": r"$\omega_0$", "τ_m": r"$\tau_m$", "τ_max": r"$\tau_{\max}$",
           "θ2": r"$\theta_2$", "H∞": r"$H_\infty$", "H₂": r"$H_2$", "W₁": r"$W_1$",
           "W₃": r"$W_3$", "10³": r"$10^3$", "10²": r"$10^2$", "10⁶": r"$10^6$", "§": r"\S{}",
           ">=": r"$\ge$", "<=": r"$\le$", ">": r"$>$", "<": r"$<$", "H2": r"$H_2$"}
_TOKEN_RE = re.compile("|".join(re.escape(t) for t in sorted(_TOKENS, key=len, reverse=True)))


def _escape_chars(text: str) -> str:
    # an ASCII "--" (a command-line option) stays two hyphens, not an en-dash ligature
    text = text.replace("--", "-\0-")
    return "".join(_ESC.get(ch) or _UNICODE.get(ch) or ("{}" if ch == "\0" else ch)
                   for ch in text)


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


#: Flag of a simulated value by status: superscript after the number, or the whole cell.
STATUS_FLAGS = {"contact_lost": ("c", None), "growing": ("g", None), "diverged": (None, "div."),
                "not_converged": (None, "n.c.")}

#: What each flag means (the note under a table that uses it).
FLAG_NOTES = {
    "c": r"\textsuperscript{c}\,lost contact with the disk (a bounded limit cycle bouncing on "
         r"the surface, not a stabilised force loop)",
    "g": r"\textsuperscript{g}\,bounded over the horizon, but the deviation from the periodic "
         r"orbit grows from one period to the next",
    "div.": r"div.\ = the simulation diverged (no RMS value exists)",
    "n.c.": r"n.c.\ = no two successive steps agreed before the step limit (no value)",
}


def latex_tt(text: str) -> str:
    """``\\texttt{...}`` of literal text (a command line, a file name): escaped, and ``--``
    kept as two hyphens (no en-dash ligature)."""
    return r"\texttt{" + latex_escape(text).replace("-", "-{}") + "}"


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
        Significant digits of the column's median non-zero magnitude; sets the column's
        (common) number of decimals when ``decimals`` is not given.
    kind : {"num", "text", "bool", "int", "raw"}
        ``num`` → an siunitx ``S`` column with a common number of decimals, ``text`` →
        escaped text, ``raw`` → verbatim LaTeX.
    missing : str
        Shown for NaN / None (LaTeX text).
    formatter : callable, optional
        Custom ``value -> LaTeX`` (overrides ``kind``; the column is left-aligned text).
    decimals : int, optional
        Fixed number of decimals of a ``num`` column.
    status : str, optional
        DataFrame column with the simulation status of the row's value: non-stable values are
        flagged (:data:`STATUS_FLAGS`), and the table note explains the flags.
    """

    name: str
    header: str
    unit: str | None = None
    scale: float = 1.0
    digits: int = 3
    kind: str = "num"
    missing: str = "--"
    formatter: Callable | None = None
    decimals: int | None = None
    status: str | None = None

    @property
    def numeric(self) -> bool:
        return self.kind == "num" and self.formatter is None

    def _value(self, v) -> float | None:
        if v is None or isinstance(v, str):
            return None
        try:
            x = float(v) * self.scale
        except (TypeError, ValueError):
            return None
        return None if math.isnan(x) else x

    def column_decimals(self, values) -> int:
        """The common number of decimals of this column for ``values`` (unscaled)."""
        if self.decimals is not None:
            return self.decimals
        mags = [abs(x) for x in (self._value(v) for v in values)
                if x is not None and math.isfinite(x) and x != 0.0]
        if not mags:
            return 0
        lead = math.floor(math.log10(float(np.median(mags))))
        return int(min(4, max(0, self.digits - 1 - lead)))

    def cell(self, v, decimals: int | None = None, status: str | None = None) -> str:
        """LaTeX of one cell (``decimals``: of a ``num`` column; ``status``: its flag)."""
        if self.formatter is not None:
            return self.formatter(v)
        flag, whole = STATUS_FLAGS.get(str(status), (None, None)) if status else (None, None)
        if whole is not None:
            return "{" + whole + "}" if self.numeric else whole
        if self.kind == "num":
            x = self._value(v)
            if x is None:
                return "{" + self.missing + "}"
            if math.isinf(x):
                return r"{$\infty$}" if x > 0 else r"{$-\infty$}"
            d = self.column_decimals([v / self.scale if self.scale else v]) if decimals is None \
                else decimals
            text = f"{x:.{d}f}"
            if text.lstrip("-").strip("0.") == "" and x != 0.0:
                text = f"{x:.2g}"          # would print as zero: show the magnitude instead
            return text + (rf"{{\textsuperscript{{{flag}}}}}" if flag else "")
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
        raise ValueError(f"`kind` must be one of num, text, bool, int, raw; got {self.kind!r}")

    @property
    def align(self) -> str:
        return "r" if self.kind in ("int", "bool") and self.formatter is None else \
            "S" if self.numeric else "l"

    def head(self) -> str:
        """Header cell: the header lines (split at ``\\n``) and the unit, stacked."""
        lines = self.header.split("\n")
        if self.unit:
            lines.append(rf"{{[\unit{{{self.unit}}}]}}")   # braces: not read as \\[len]
        text = lines[0] if len(lines) == 1 else r"\shortstack{" + r" \\ ".join(lines) + "}"
        return "{" + text + "}" if self.numeric else text


def _s_spec(col: Column, cells: list[str]) -> str:
    """``S[table-format=I.D]`` for the numbers of a column (flags and text cells excluded)."""
    ints, decs, neg = 1, 0, False
    for c in cells:
        m = re.match(r"^(-?)(\d+)(?:\.(\d+))?", c)
        if not m:
            continue
        neg |= bool(m.group(1))
        ints = max(ints, len(m.group(2)))
        decs = max(decs, len(m.group(3) or ""))
    fmt = ("-" if neg else "") + f"{ints}" + (f".{decs}" if decs else "")
    return f"S[table-format={fmt}]"


def latex_table(df: pd.DataFrame | None, columns: Sequence[Column], *, caption: str, label: str,
                note: str | None = None, size: str | None = None, placement: str = "htbp",
                colspec: str | None = None, groups: Sequence[tuple[str, pd.DataFrame]] | None = None,
                fit_width: bool = False, empty: str = "(no data)",
                header_groups: Sequence[tuple[str, int]] | None = None) -> str:
    """Render a DataFrame as a floating ``booktabs`` table with ``siunitx`` numbers.

    Numeric columns are siunitx ``S`` columns with one number of decimals per column; values
    whose ``status`` column says ``contact_lost``, ``growing`` or ``diverged`` are flagged,
    and the note under the table explains the flags used.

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
        Float placement (``"htbp"``, ``"H"``, ...), or ``"longtable"`` for a table in the
        text flow that breaks across pages (needs the ``longtable`` package; no float, so
        no page is left part-empty before a long table).
    colspec : str, optional
        Override the column specification (e.g. with ``p{}`` columns for long text).
    groups : sequence of (str, DataFrame), optional
        Row groups instead of ``df``: each starts with its title (LaTeX) spanning the
        table, groups are separated by a rule.
    fit_width : bool
        Scale the tabular down to the line width if it is wider (``\\resizebox``).
    empty : str
        Text of the row shown for an empty table or group (LaTeX).
    header_groups : sequence of (str, int), optional
        A header row above the column headers: (LaTeX text, number of columns spanned), in
        column order, covering every column; spans with text get a rule underneath.

    Returns
    -------
    str
        A complete ``table`` environment, or a ``longtable`` (needs ``booktabs`` and
        ``siunitx``).
    """
    n = len(columns)
    frames = [df] if groups is None else [g for _, g in groups]
    frames = [f for f in frames if f is not None and len(f)]
    decimals = {}
    for c in columns:
        if c.numeric:
            vals = [v for f in frames for v in f[c.name]] if frames else []
            decimals[c.name] = c.column_decimals(vals)
    used_flags: set[str] = set()

    def status_of(row, c):
        if c.status is None or c.status not in row:
            return None
        st = str(row[c.status])
        flag, whole = STATUS_FLAGS.get(st, (None, None))
        if flag or whole:
            used_flags.add(flag or whole)
        return st

    def body(frame):
        if frame is None or len(frame) == 0:
            return [rf"\multicolumn{{{n}}}{{c}}{{{empty}}} \\"]
        return [[c.cell(row[c.name], decimals.get(c.name), status_of(row, c)) for c in columns]
                for _, row in frame.iterrows()]

    blocks = []
    if groups is None:
        blocks.append((None, body(df)))
    else:
        for title, frame in groups:
            blocks.append((title, body(frame)))
    if colspec is None:
        specs = []
        for j, c in enumerate(columns):
            if c.numeric:
                cells = [r[j] for _, rows in blocks for r in rows if isinstance(r, list)]
                specs.append(_s_spec(c, cells))
            else:
                specs.append(c.align)
        colspec = "".join(specs)
    long = placement == "longtable"
    if long and fit_width:
        raise ValueError("`fit_width` needs a floating table, not placement='longtable'")
    if long:        # in the text flow, broken across pages (no float left behind)
        lines = [r"\begingroup"] + (["\\" + size] if size else [])
        lines += [rf"\begin{{longtable}}{{{colspec}}}",
                  rf"\caption{{{caption}}}\label{{{label}}}\\", r"\toprule"]
    else:
        lines = [rf"\begin{{table}}[{placement}]", r"\centering"]
        if size:
            lines.append("\\" + size)
        lines += [rf"\caption{{{caption}}}", rf"\label{{{label}}}"]
        if fit_width:
            lines.append(r"\resizebox{\ifdim\width>\linewidth\linewidth\else\width\fi}"
                         r"{!}{%")
        lines += [rf"\begin{{tabular}}{{{colspec}}}", r"\toprule"]
    if header_groups:
        if sum(k for _, k in header_groups) != n:
            raise ValueError(f"`header_groups` must span the {n} columns, got "
                             f"{sum(k for _, k in header_groups)}")
        cells, rules, j = [], [], 1
        for text, k in header_groups:
            cells.append(rf"\multicolumn{{{k}}}{{c}}{{{text}}}" if text else
                         " & ".join([""] * k) if k > 1 else "")
            if text:
                rules.append(rf"\cmidrule(lr){{{j}-{j + k - 1}}}")
            j += k
        lines += [" & ".join(cells) + r" \\", " ".join(rules)]
    lines += [" & ".join(c.head() for c in columns) + r" \\", r"\midrule"]
    if long:
        lines += [r"\endfirsthead",
                  rf"\multicolumn{{{n}}}{{l}}{{\emph{{Table~\ref{{{label}}}, continued}}}} \\",
                  r"\toprule", " & ".join(c.head() for c in columns) + r" \\", r"\midrule",
                  r"\endhead"]
    for i, (title, rows) in enumerate(blocks):
        if title is not None:
            if i:
                lines.append(r"\midrule")
            lines.append(rf"\multicolumn{{{n}}}{{l}}{{{title}}} \\")
        lines += [r if isinstance(r, str) else " & ".join(r) + r" \\" for r in rows]
    lines += [r"\bottomrule", r"\end{longtable}" if long else
              r"\end{tabular}" + ("}" if fit_width else "")]
    notes = [note] if note else []
    notes += [FLAG_NOTES[f] for f in ("c", "g", "div.", "n.c.") if f in used_flags]
    if notes:
        text = "; ".join(n.rstrip(". ") for n in notes) + "."
        lines += ([] if long else [r"\par\smallskip"]) + [rf"{{\footnotesize {text}\par}}"]
    lines += [r"\endgroup" if long else r"\end{table}", ""]
    return "\n".join(lines)
