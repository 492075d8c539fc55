"""End to end on a tiny configuration: sweeps, figures, tables, claims and the PDF.

The run itself is the session fixture ``tiny_run`` (conftest.py), shared with the test of the
compiled report's text (test_report_pdf.py)."""

import json
import re

import pytest

from rtverify.report import latexmk_available
from rtverify.report._paper import FIGURES, TABLES
from rtverify.study import load_config
from rtverify.study._claims import CLAIMS
from rtverify.pipeline import reproduce

def test_outputs_exist(tiny_run):
    out, res = tiny_run
    for stem in FIGURES:
        for ext in ("png", "pdf"):
            assert (out / "figures" / f"{stem}.{ext}").stat().st_size > 1000, stem
    for stem in TABLES:
        assert (out / "report" / "generated" / "tables" / f"{stem}.tex").is_file(), stem
    assert (out / "results" / "sweeps.csv").is_file()
    summary = json.loads((out / "timings.json").read_text())
    assert {"designs", "sweeps+certify+time_response", "figures", "tables"} <= set(
        summary["stage_times_s"])
    assert list(res.claims["claim_id"]) == list(CLAIMS)


def test_main_tex_inputs_every_generated_table(tiny_run):
    out, _ = tiny_run
    tex = (out / "report" / "main.tex").read_text()
    inputs = set(re.findall(r"\\input\{generated/tables/(\w+)\.tex\}", tex))
    assert inputs - {"refutation"} == set(TABLES)        # refutation: optional
    figs = set(re.findall(r"\\includegraphics(?:\[[^]]*\])?\{(\w+)\}", tex))
    assert figs == set(FIGURES)


@pytest.mark.skipif(not latexmk_available(),
                    reason="latexmk/pdflatex not installed (CI installs them)")
def test_report_compiles(tiny_run):
    out, res = tiny_run
    assert res.report.status == "compiled", res.report.message + "\n" + res.report.log_tail
    assert (out / "report" / "main.pdf").stat().st_size > 20000


def test_rerun_is_served_from_cache(tiny_run):
    out, first = tiny_run
    cfg = load_config(out.parent / "tiny.toml")
    rows = out / "cache" / "rows"
    chunks = {p.name: p.read_bytes() for p in rows.glob("*.json")}
    assert chunks                                         # the first run filled the cache
    again = reproduce(out, jobs=1, config=cfg, progress=False, compile_pdf=False,
                      log=lambda s: None)
    # nothing was recomputed: a computed row is always written as a new chunk file
    assert {p.name: p.read_bytes() for p in rows.glob("*.json")} == chunks
    assert again.results.equals(first.results)


def test_figures_embed_no_type3_fonts(tiny_run):
    out, res = tiny_run
    pdfs = sorted((out / "report" / "generated" / "figures").glob("*.pdf"))
    pdfs.append(out / "report" / "refute_tau_max.pdf")
    assert len(pdfs) >= 10
    for f in pdfs:
        data = f.read_bytes()
        assert b"/Type3" not in data, f.name
        assert b"/FontFile2" in data, f.name                 # TrueType (Type 42) embedded


def test_sources_say_computed_or_cached_and_by_which_run(tiny_run):
    out, first = tiny_run
    assert first.sources["sweeps"].endswith("computed in this run")
    assert first.provenance["command"].startswith("rtverify reproduce --out ")
    assert set(first.provenance["packages"]) >= {"rtverify", "numpy", "scipy"}
    again = reproduce(out, jobs=1, config=out.parent / "tiny.toml", progress=False,
                      compile_pdf=False, log=lambda s: None)
    date = first.provenance["date_utc"]
    for part in ("sweeps", "time_response", "certify"):
        assert "from the cache" in again.sources[part], part
        assert f"written by the run of {date}" in again.sources[part], again.sources[part]
    # the refutation is the committed result, re-rendered, and says so
    assert "not recomputed in this run" in again.sources["refute"]
    meta = (out / "report" / "generated" / "meta.tex").read_text("utf-8")
    assert r"\newcommand{\gensrcsweeps}{all" in meta and "from the cache" in meta


def test_committed_section_prefers_this_output_then_committed_then_none(tmp_path):
    """The report's refutation/realistic sections come from ``out/<name>/`` when the command
    wrote there, else from the committed results; with neither, the section's files are
    removed and the source says so; a section that cannot be read is not rendered."""
    from types import SimpleNamespace

    from rtverify.pipeline._reproduce import _committed_section

    out, rep, committed = tmp_path / "out", tmp_path / "rep", tmp_path / "paper" / "refute"
    rep.mkdir()
    written, logged = [], []

    def load(src):
        if (src / "broken").exists():
            raise ValueError("unreadable")
        return SimpleNamespace(summary={"provenance": {"command": "c", "commit": "a" * 40,
                                                       "dirty": False, "date_utc": "d"}},
                               src=src)

    def write(rep_dir, result, *, source, data):
        written.append((result.src, source))
        (rep_dir / "refute_section.tex").write_text("x")

    kw = dict(name="refute", committed=committed, command="rtverify refute",
              files=("refute_section.tex",), load=load, write=write)
    assert _committed_section(out, rep, logged.append, **kw).startswith("not available")
    committed.mkdir(parents=True)
    (committed / "refute_summary.json").write_text("{}")
    msg = _committed_section(out, rep, logged.append, **kw)
    assert "committed with the code (paper/refute/)" in msg and written[-1][0] == committed
    assert msg.endswith("that run: c, commit aaaaaaaaaaaa (clean), d")
    (out / "refute").mkdir(parents=True)
    (out / "refute" / "refute_summary.json").write_text("{}")
    msg = _committed_section(out, rep, logged.append, **kw)
    assert "into this output directory (refute/)" in msg and written[-1][0] == out / "refute"
    (out / "refute" / "broken").write_text("")
    assert _committed_section(out, rep, logged.append, **kw).startswith("not available")
    assert not (rep / "refute_section.tex").exists() and "unreadable" in logged[-1]
