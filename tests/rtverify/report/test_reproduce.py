"""End to end on a tiny configuration: sweeps, figures, tables, claims and the PDF."""

import json
import re
import textwrap

import pytest

from rtverify.report import latexmk_available
from rtverify.report._paper import FIGURES, TABLES
from rtverify.study import load_config
from rtverify.study._claims import CLAIMS
from rtverify.pipeline import reproduce

TINY = textwrap.dedent("""
    [study]
    name = "tiny"
    [simulation]
    t_end_s = 0.08
    t_metric_start_s = 0.03
    dt_s = 5e-4
    [controllers.pd]
    kind = "pd"
    label = "PD"
    delta_rad_s = 1e6
    [controllers.pd_delta1e3]
    kind = "pd"
    label = "PD (delta = 1e3 rad/s)"
    delta_rad_s = 1e3
    [[sweeps]]
    name = "omega0"
    controllers = ["pd", "pd_delta1e3"]
    omega0_rad_s = [200.0, 400.0, 900.0]
    tau_m_s = 0.0025
    [[sweeps]]
    name = "tau"
    controllers = ["pd"]
    omega0_rad_s = 400.0
    tau_m_s = { reciprocal = [800, 400, 200] }
    [[sweeps]]
    name = "stability_map"
    controllers = ["pd"]
    omega0_rad_s = [200.0, 900.0]
    tau_m_s = { reciprocal = [800, 200] }
    [[sweeps]]
    name = "theta2"
    controllers = ["pd"]
    omega0_rad_s = 400.0
    theta2_kg_m = [5.0, 10.0]
    [time_response]
    controllers = ["pd"]
    omega0_rad_s = 400.0
    record_stride = 4
    [certify]
    controllers = ["pd"]
    omega0_rad_s = [200.0, 400.0]
    """)


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("repro")
    cfg_path = d / "tiny.toml"
    cfg_path.write_text(TINY)
    res = reproduce(d / "out", jobs=1, config=cfg_path, progress=False, log=lambda s: None)
    return d / "out", res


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
