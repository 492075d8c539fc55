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
    assert r"\num{3.2}" in t and "unst." in t and r"$\infty$" in t
    assert r"PD\_1 \& co" in t and r"50\%" in t
    assert r"\label{tab:test}" in t


def test_escape_unicode():
    assert latex_escape("ω0 ≈ 400 µm_x, τ_m") == r"$\omega_0$ $\approx$ 400 \textmu{}m\_x, $\tau_m$"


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
