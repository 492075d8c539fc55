"""Generated LaTeX: booktabs/siunitx tables, and the report compiles (fails on errors)."""

import math

import pandas as pd
import pytest

from rtverify.report import Column, compile_report, latex_escape, latex_table, latexmk_available

needs_latexmk = pytest.mark.skipif(not latexmk_available(),
                                   reason="latexmk/pdflatex not installed (CI installs them)")

PREAMBLE = (r"\documentclass{article}\usepackage{booktabs}\usepackage{siunitx}"
            r"\usepackage{graphicx}\usepackage[hidelinks]{hyperref}\begin{document}")


def table():
    df = pd.DataFrame({"label": ["PD_1 & co", "H-inf 50%"], "w": [400.0, 800.0],
                       "e": [3.2e-6, math.nan], "f": [math.inf, 2.0], "ok": [True, False]})
    return latex_table(df, [Column("label", "controller", kind="text"),
                            Column("w", r"$\omega_0$", r"\radian\per\second"),
                            Column("e", "error", r"\micro\metre", scale=1e6, missing="unst."),
                            Column("f", "force", r"\newton"),
                            Column("ok", "certified", kind="bool")],
                       caption="A test.", label="tab:test", note="A note.", size="small")


def test_table_structure():
    t = table()
    assert t.count(r"\toprule") == 1 and t.count(r"\midrule") == 1 and t.count(r"\bottomrule") == 1
    assert r"{[\unit{\radian\per\second}]}" in t
    # numbers in siunitx S columns with one number of decimals per column
    assert r"\begin{tabular}{lS[table-format=3]S[table-format=1.2]S[table-format=1.2]r}" in t
    assert "400 & 3.20 & {$\\infty$}" in t and "{unst.} & 2.00" in t
    assert r"PD\_1 \& co" in t and r"50\%" in t
    assert r"\label{tab:test}" in t
    assert "A note." in t and "A note.." not in t


def test_non_stable_values_are_flagged_and_explained():
    df = pd.DataFrame({"w": [100.0, 200.0, 300.0, 400.0], "e": [1.234, 94.5, 7.0, math.nan],
                       "status": ["stable", "contact_lost", "growing", "diverged"]})
    t = latex_table(df, [Column("w", "w", decimals=0), Column("e", "e", decimals=2,
                                                              status="status")],
                    caption="c", label="tab:x")
    body = t[t.index(r"\midrule"):]
    assert "100 & 1.23 \\\\" in body
    assert r"200 & 94.50{\textsuperscript{c}}" in body
    assert r"300 & 7.00{\textsuperscript{g}}" in body
    assert "400 & {div.}" in body
    for word in ("lost contact", "grows from one period", "diverged"):
        assert word in body                       # the note explains every flag used
    # without non-stable rows there is no flag note
    t2 = latex_table(df.iloc[:1], [Column("e", "e", status="status")], caption="c", label="x")
    assert "lost contact" not in t2


def test_column_decimals_from_the_median_magnitude():
    c = Column("e", "e", digits=3)
    assert c.column_decimals([0.5, 2.0, 3.0, 400.0]) == 2        # median 2.5 -> 3 digits
    assert c.column_decimals([30.4, 52.8, 1990.0]) == 1
    assert Column("e", "e", decimals=0).column_decimals([0.1]) == 0
    assert Column("w", "w", decimals=0).cell(1000.0) == "1000"     # not 1e+03


def test_header_groups_span_the_columns():
    df = pd.DataFrame({"a": [1.0], "b": [2.0], "c": [3.0]})
    cols = [Column(n, n, decimals=1) for n in "abc"]
    t = latex_table(df, cols, caption="c", label="x", header_groups=[("", 1), ("AB", 2)])
    assert r"& \multicolumn{2}{c}{AB} \\" in t and r"\cmidrule(lr){2-3}" in t
    with pytest.raises(ValueError, match="header_groups"):
        latex_table(df, cols, caption="c", label="x", header_groups=[("AB", 2)])


def test_escape_unicode():
    assert latex_escape("ω0 ≈ 400 µm_x, τ_m") == r"$\omega_0$ $\approx$ 400 \textmu{}m\_x, $\tau_m$"
    # relations in math mode (a raw ">" prints as an inverted question mark in OT1)
    assert latex_escape("ω0 > 800, at >= 75%") == r"$\omega_0$ $>$ 800, at $\ge$ 75\%"
    assert latex_escape("H∞, W₃ = lag cover; H₂") == r"$H_\infty$, $W_3$ = lag cover; $H_2$"
    assert latex_escape("refute --out x") == "refute -{}-out x"      # no en-dash ligature
    assert latex_escape("1–2 s") == "1--2 s"


@needs_latexmk
def test_generated_table_compiles(tmp_path):
    (tmp_path / "main.tex").write_text(PREAMBLE + table() + r"\end{document}")
    build = compile_report(tmp_path)
    assert build.status == "compiled", build.log_tail
    assert build.pdf.is_file() and build.pdf.stat().st_size > 1000


@needs_latexmk
def test_latex_error_is_reported_as_failure(tmp_path):
    (tmp_path / "main.tex").write_text(PREAMBLE + r"\undefinedmacro \end{document}")
    build = compile_report(tmp_path, timeout_s=120)
    assert build.status == "failed"
    assert "Undefined control sequence" in build.message + build.log_tail


def test_missing_latexmk_is_skipped_clearly(tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))
    (tmp_path / "main.tex").write_text(PREAMBLE + r"\end{document}")
    build = compile_report(tmp_path)
    assert build.status == "skipped" and "latexmk" in build.message
