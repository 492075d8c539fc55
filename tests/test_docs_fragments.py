"""Every generated number of README.md and docs/*.md equals its results file, and the results
files are from the current code (recomputed here where that is cheap).

The fragments are the Markdown between ``<!-- name -->`` and ``<!-- /name -->``, rendered by
``rtverify.report._docs`` from ``docs/data/*.json``; ``python experiments/update_docs.py``
rewrites them.
"""

from __future__ import annotations

import importlib.util
import json
import math
import shutil

import pytest

from rtverify.report import _docs
from rtverify.report._docs import (FRAGMENTS, ROOT, check_text, doc_files, fragments_in,
                                   load_results_file, stale_results_files, update_text)


def _experiment(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "experiments" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("path", doc_files(), ids=lambda p: p.name)
def test_every_fragment_equals_its_rendering(path):
    problems = check_text(path.read_text())
    assert not problems, "\n".join(problems) + "\n(run python experiments/update_docs.py)"


def test_every_registered_fragment_is_used():
    used = {name for p in doc_files() for name, _, _ in fragments_in(p.read_text())}
    assert used - set(_docs.CHECKED_ELSEWHERE) == set(FRAGMENTS)
    for test in set(_docs.CHECKED_ELSEWHERE.values()):
        assert (ROOT / test).is_file(), test


def test_results_files_are_from_the_current_code():
    assert not stale_results_files(), "\n".join(stale_results_files())


def test_an_altered_number_fails_the_check(tmp_path):
    """Fixture: a copy of the README with one digit of a generated table changed."""
    text = (ROOT / "README.md").read_text()
    name, body, _ = next(f for f in fragments_in(text) if f[0] == "delta-evidence")
    row = next(ln for ln in body.splitlines() if ln.strip().startswith("| 400 | 10⁶"))
    cells = row.split("|")
    cells[6] = f" {float(cells[6]) + 0.001:.3f} "     # the RMS force error, 1 mN off
    altered = text.replace(row, "|".join(cells))
    assert altered != text
    (tmp_path / "README.md").write_text(altered)
    problems = check_text((tmp_path / "README.md").read_text())
    assert len(problems) == 1 and "'delta-evidence'" in problems[0]
    # update_text repairs it, and leaves everything outside the markers alone
    assert update_text(altered) == text


def test_a_stale_results_file_is_detected(tmp_path, monkeypatch):
    """Fixture: a results file whose recorded code version is not the current one."""
    (tmp_path / "docs" / "data").mkdir(parents=True)
    for data in {f.data for f in FRAGMENTS.values() if f.data is not None}:
        (tmp_path / data).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(ROOT / data, tmp_path / data)
    raw = json.loads((tmp_path / _docs._SENS).read_text())
    raw["code_version"] = "0" * 64
    (tmp_path / _docs._SENS).write_text(json.dumps(raw))
    stale = stale_results_files(tmp_path)
    assert len(stale) == 1 and "eps_w2_sensitivity.py" in stale[0]


def test_code_version_ignores_docstrings_and_comments(tmp_path):
    a = tmp_path / "a.py"
    a.write_text('"""doc."""\n# comment\nx = 1\n')
    b = tmp_path / "b.py"
    b.write_text('"""other doc."""\nx = 1  # other\n')
    c = tmp_path / "c.py"
    c.write_text('"""doc."""\nx = 2\n')
    n = _docs._normalised_source
    assert n(a) == n(b) != n(c)


def test_delta_evidence_recomputed():
    """The δ evidence is cheap: recompute it and compare with its results file."""
    mod = _experiment("delta_evidence")
    stored = load_results_file(ROOT / "docs" / "data" / "delta_evidence.json")["rows"]
    fresh = mod.compute()
    assert len(stored) == len(fresh)
    for s, f in zip(stored, fresh):
        assert (s["omega0_rad_s"], s["delta_rad_s"]) == (f["omega0_rad_s"], f["delta_rad_s"])
        assert s["status"] == f["status"] and s["contact_lost"] == f["contact_lost"]
        for k in ("rms_position_m", "rms_force_N", "max_force_N"):
            assert math.isclose(s[k], f[k], rel_tol=1e-9), (k, s, f)


def test_design_table_recomputed():
    """Designs are cheap: recompute the first and last ω0 and compare the printed cells."""
    from rtverify.design import design_controller

    stored = load_results_file(ROOT / "docs" / "data" / "design_table.json")["rows"]
    for w0 in (stored[0]["omega0_rad_s"], stored[-1]["omega0_rad_s"]):
        for kind in ("pd", "hinf", "h2"):
            s = next(r for r in stored if r["omega0_rad_s"] == w0 and r["kind"] == kind)
            r = design_controller(kind, w0)
            fresh = {"kind": kind, "rho": r.rho, "order": r.order, "dimension": r.dimension,
                     "bandwidth_ratio": r.bandwidth_rad_s / w0,
                     "achieved_norm": r.achieved_norm, "norm_kind": r.norm_kind}
            assert _docs.design_row_cells(s) == _docs.design_row_cells(fresh)


def test_design_constants_recomputed_and_closed_forms():
    """The PD loop's bandwidth point and α3: recomputed, and against their closed forms."""
    mod = _experiment("design_constants")
    stored = load_results_file(ROOT / "docs" / "data" / "design_constants.json")
    fresh = mod.compute()
    assert fresh.keys() == stored.keys()
    for k in ("omega_b_ratio", "peak", "alpha_b", "omega_b_ratio_first_definition",
              "pd_excess"):
        assert math.isclose(stored[k], fresh[k], rel_tol=1e-9), k
    r2 = math.sqrt(2)
    assert math.isclose(stored["omega_b_ratio"], math.sqrt(2 + 1.5 * r2), rel_tol=1e-7)
    assert math.isclose(stored["peak"], 2 / math.sqrt(3), rel_tol=1e-7)
    assert math.isclose(stored["alpha_b"], math.sqrt(2 / 3), rel_tol=1e-7)
    assert math.isclose(stored["omega_b_ratio_first_definition"], math.sqrt(3 + math.sqrt(10)),
                        rel_tol=1e-7)
    assert math.isclose(stored["alpha3"]["1"], math.sqrt(2 + r2), rel_tol=1e-7)
    # the H2 comparison: the printed precision is at most 3 digits; γ = 10³ is closer to the
    # genuine H2 controller than γ = 10², and the strictly proper W1 is another problem
    sh, fh = stored["h2"], fresh["h2"]
    for k, v in sh.items():
        assert fh[k] == pytest.approx(v, rel=1e-3, abs=1e-9), k
    assert sh["gamma_1e3_vs_d11_dropped"] < sh["gamma_1e2_vs_d11_dropped"] < 0.01
    assert sh["w1_strictly_proper_vs_d11_dropped"][1] > 0.01
    assert sh["w1_strictly_proper_cost"] <= sh["gamma_1e3_cost_w1_strictly_proper"]
    # the frozen loop along the circle: recomputed, and the ideal-PD closed form at its ends
    sl, fl = stored["loop"], fresh["loop"]
    for k, v in sl.items():
        assert math.isclose(fl[k], v, rel_tol=1e-9), k
    for end, kappa in (("worst", sl["kappa_min"]), ("best", sl["kappa_max"])):
        assert math.isclose(sl[f"ideal_pd_limit_400_{end}"], 400 + math.sqrt(400**2 + kappa),
                            rel_tol=1e-9)


def test_stability_table_and_claims_carry_a_code_version(tmp_path):
    """Fixture: the JSON of the stability table's run from older code makes the CSV tables
    stale; a results file without a code version and without a reason is reported."""
    for data in {f.data for f in FRAGMENTS.values() if f.data is not None}:
        (tmp_path / data).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(ROOT / data, tmp_path / data)
    assert not stale_results_files(tmp_path)
    for name in ("stability_table_timing.json", "claims.json"):
        raw = json.loads((ROOT / "docs" / "data" / name).read_text())
        assert raw["code_version"] == _docs.code_version(raw["modules"]), name
    timing = tmp_path / _docs.CSV_VERSION[_docs._STAB]
    raw = json.loads(timing.read_text())
    raw["code_version"] = "0" * 64
    timing.write_text(json.dumps(raw))
    stale = stale_results_files(tmp_path)
    assert len(stale) == 1 and "stability_table.csv" in stale[0], stale
    claims = tmp_path / _docs._CLAIMS
    raw = json.loads(claims.read_text())
    del raw["code_version"]
    claims.write_text(json.dumps(raw))
    assert any("claims.json records no code version" in s for s in stale_results_files(tmp_path))
    assert _docs._CLAIMS not in _docs.UNVERSIONED and _docs._STAB not in _docs.UNVERSIONED
