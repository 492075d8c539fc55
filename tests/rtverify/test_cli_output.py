"""What a well-used `rtverify` command shows: help text on every option, the δ actually used
in the JSON, summary tables for `limit` and `refute`, absolute output paths, and progress bars
that are drawn from the start of a stage."""

import argparse
import json
import time
from pathlib import Path

import numpy as np
import pytest

import rtverify.certify
import rtverify.pipeline
from rtverify import cli
from rtverify.cli import build_parser, main


def _subparsers(parser):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return action
    raise AssertionError("no subcommands")


def test_every_option_of_every_command_has_help_text():
    root = build_parser()
    sub = _subparsers(root)
    helped = {a.dest: a.help for a in sub._choices_actions}
    assert set(helped) == set(sub.choices)
    assert all(h and len(h) > 10 for h in helped.values()), helped
    for name, p in sub.choices.items():
        assert p.description, name
        for action in p._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            assert action.help and len(action.help) > 10, (name, action.option_strings)
        text = p.format_help() + root.format_help()
        for bad in ("DESIGN.md", "SPEC", "LMI_NOTES", "shared/", "issue"):
            assert bad not in text, (name, bad)


def test_delta_factor_is_the_design_default():
    from rtverify.design import DEFAULT_DELTA_FACTOR
    assert cli.DELTA_FACTOR == DEFAULT_DELTA_FACTOR


def test_json_reports_the_delta_actually_used(capsys):
    from rtverify.controller import pd_controller
    from rtverify.certify import certify_margin

    w0 = 400.0
    assert main(["design", "--controller", "pd", "--omega0", "400", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["delta_rad_s"] == pytest.approx(1e3 * w0)
    K = pd_controller(w0, d["delta_rad_s"])        # the printed δ rebuilds the printed PD
    np.testing.assert_allclose(np.ravel(d["A"]), np.ravel(K.A), rtol=1e-12)   # pole -δ
    cb = float(np.ravel(d["C"]) @ np.ravel(d["B"]))                          # same residue
    assert cb == pytest.approx(float(np.ravel(K.C) @ np.ravel(K.B)), rel=1e-12)
    assert float(np.ravel(d["D"])[0]) == pytest.approx(float(K.D), rel=1e-12)

    assert main(["certify", "--controller", "pd", "--omega0", "400", "--json"]) == 0
    c = json.loads(capsys.readouterr().out)
    assert c["delta_rad_s"] == d["delta_rad_s"]
    again = certify_margin("pd", w0, delta_rad_s=c["delta_rad_s"])
    assert again.tau_max_s == pytest.approx(c["tau_max_s"], rel=1e-12)

    assert main(["simulate", "--controller", "pd", "--omega0", "400", "--tau-m", "0.0025",
                 "--t-end", "0.2", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["delta_rad_s"] == d["delta_rad_s"]
    assert main(["simulate", "--controller", "pd", "--omega0", "400", "--tau-m", "0.0025",
                 "--t-end", "0.2", "--delta", "5e4", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["delta_rad_s"] == 5e4
    assert main(["certify", "--controller", "hinf", "--omega0", "400", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["delta_rad_s"] is None    # no δ in an H∞


def _fake_limit(kind, tau, delta_rad_s=None):
    return rtverify.certify.LimitResult(
        kind=kind, tau_m_s=tau, delta_rad_s=delta_rad_s, omega0_max_analytic_rad_s=846.04,
        omega0_max_lmi_rad_s=843.6, omega0_max_floquet_rad_s=904.21,
        omega0_max_simulated_rad_s=903.9, omega0_max_no_lagged_compensation_rad_s=798.0,
        wall_s=1.0)


def test_limit_prints_a_summary_table(capsys, monkeypatch):
    monkeypatch.setattr(rtverify.certify, "stability_limit", _fake_limit)
    assert main(["limit", "--controller", "pd", "--tau-m", "0.0025"]) == 0
    out = capsys.readouterr().out
    assert "{" not in out                                    # not JSON
    rows = {ln.split()[0]: ln for ln in out.splitlines()[2:]}
    assert "846.0" in rows["analytic"] and "843.6" in rows["LMI"]
    assert "904.2" in rows["Floquet"] and "903.9" in rows["simulated"]
    assert "delta = 1e3 x omega0" in out.splitlines()[0]
    assert main(["limit", "--controller", "pd", "--tau-m", "0.0025", "--json"]) == 0
    j = json.loads(capsys.readouterr().out)
    assert j["delta_factor"] == 1e3
    assert j["delta_at_limit_rad_s"]["floquet"] == pytest.approx(904.21e3)
    assert "delta_rad_s" not in j                            # no null standing in for δ


_SUMMARY = {
    "verdict": {"refuted": True, "text": "refuted: best design 0.21 N vs 3.44 N (factor 16.3)"},
    "verdict_bandwidth": {"refuted": True, "text": "refuted (factor 2.26)"},
    "n_members": 84, "n_qualified": 61, "timings_s": {"total": 233.0},
    "cache": {"hits": 5, "misses": 7},
    "ranking": [
        {"rank": 1, "member_id": "hinf_lag_cover[m1=3]", "order": 5, "baseline": False,
         "worst_rms_force_N": 0.2111, "worst_rms_position_m": 5.28e-5, "tau_max_s": 0.01214,
         "bandwidth_rad_s": 3796.0},
        {"rank": 2, "member_id": "pd[omega0_rad_s=478]", "order": 1, "baseline": True,
         "worst_rms_force_N": 3.437, "worst_rms_position_m": 5.28e-5, "tau_max_s": 0.00507,
         "bandwidth_rad_s": 971.0}],
    "files": {"table": "refute_table.tex", "section": "refute_section.tex"},
}


def test_refute_prints_a_summary_with_absolute_paths(capsys, monkeypatch, tmp_path):
    monkeypatch.setattr(rtverify.pipeline, "refute", lambda out, **kw: json.loads(
        json.dumps(_SUMMARY)))
    monkeypatch.chdir(tmp_path)
    assert main(["refute", "--out", "rel/out"]) == 0
    out = capsys.readouterr().out
    assert len(out.splitlines()) < 30 and "REFUTED" in out.splitlines()[0]
    row = next(ln for ln in out.splitlines() if ln.strip().startswith("2 "))
    assert "[baseline]" in row and "3.437" in row and "52.8" in row and "5.07" in row
    table = next(ln for ln in out.splitlines() if "refute_table.tex" in ln).split()[-1]
    assert Path(table).is_absolute() and Path(table) == tmp_path / "rel" / "out" / \
        "refute_table.tex"
    assert main(["refute", "--out", "rel/out", "--json"]) == 0
    j = json.loads(capsys.readouterr().out)
    assert Path(j["out_dir"]) == tmp_path / "rel" / "out"
    assert all(Path(p).is_absolute() for p in j["files"].values())


class _FakeRun:
    def __init__(self, out):
        self.out = Path(out)

    def summary(self):
        return {"out_dir": str(self.out), "total_s": 1.0, "n_scenarios": 3, "claims": [],
                "report": {"status": "compiled", "message": "compiled main.pdf",
                           "pdf": "report/main.pdf"}}


def test_reproduce_prints_absolute_paths(capsys, monkeypatch, tmp_path):
    monkeypatch.setattr(rtverify.pipeline, "reproduce", lambda out, **kw: _FakeRun(out))
    monkeypatch.chdir(tmp_path)
    assert main(["reproduce", "--out", "o"]) == 0
    out = capsys.readouterr().out
    pdf = next(ln for ln in out.splitlines() if "PDF" in ln).split()[-1]
    assert Path(pdf) == tmp_path / "o" / "report" / "main.pdf"
    assert str(tmp_path / "o" / "cache") in out
    assert main(["reproduce", "--out", "o", "--json"]) == 0
    j = json.loads(capsys.readouterr().out)
    assert Path(j["report"]["pdf"]).is_absolute() and Path(j["out_dir"]).is_absolute()


def test_progress_bar_is_drawn_and_ticks_before_the_first_update(capsys):
    from rtverify._progress import progress_bar

    bar = progress_bar(3, "stage", unit="run", tick_s=0.05)
    time.sleep(0.5)
    err_before = capsys.readouterr().err
    bar.update(3)
    bar.close()
    assert "stage" in err_before and "0/3" in err_before
    assert err_before.count("\r") >= 3              # redrawn while nothing was finished
    silent = progress_bar(3, "quiet", enabled=False)
    time.sleep(0.1)
    silent.close()
    assert "quiet" not in capsys.readouterr().err
