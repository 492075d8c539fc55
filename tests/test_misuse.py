"""The bad-input table (experiments/misuse_cases.py, also printed by experiments/audit.py):
every misuse of the CLI, the API or a study TOML file ends in exit 2 with one line naming
the argument, or a ValueError/TypeError naming the parameter, or a ConfigError naming file
and key — never a traceback, a hang or a silently accepted input."""

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
_spec = importlib.util.spec_from_file_location("misuse_cases",
                                               ROOT / "experiments" / "misuse_cases.py")
misuse = importlib.util.module_from_spec(_spec)
sys.modules["misuse_cases"] = misuse          # dataclasses look their module up
_spec.loader.exec_module(misuse)


def test_the_table_has_at_least_60_cases_of_each_origin():
    kinds = [c.kind for c in misuse.CASES]
    assert len(kinds) >= 60 and {"cli", "api", "toml"} == set(kinds)
    assert len({c.id for c in misuse.CASES}) == len(kinds)


@pytest.mark.parametrize("case", misuse.CASES, ids=[c.id for c in misuse.CASES])
def test_misuse(case, tmp_path):
    row = misuse.run_case(case, tmp_path)
    assert row["ok"], row


def test_size_refusals_state_the_estimate(tmp_path):
    """A grid or a sweep too large is refused before anything is built, with its size."""
    by_id = {c.id: c for c in misuse.CASES}
    grid = misuse.run_case(by_id["toml-grid-huge"], tmp_path / "a")["message"]
    assert "1e+12 values" in grid and "bytes" in grid
    sweep = misuse.run_case(by_id["toml-sweep-huge"], tmp_path / "b")["message"]
    assert "2e+05 scenarios" in sweep and "core-hours" in sweep
    horizon = misuse.run_case(by_id["toml-horizon-huge"], tmp_path / "c")["message"]
    assert "4e+10 steps" in horizon


def test_one_invalid_scenario_is_one_failed_row():
    """A scenario the simulator refuses (its drive lag needs too many steps) is one
    ``invalid`` row; the others of the sweep are computed as if it were not there."""
    from rtverify.study import ScenarioSpec, run_sweep
    kw = dict(options=(("delta_rad_s", 1e6),), t_end_s=0.2, t_metric_start_s=0.1)
    good = ScenarioSpec("pd", 400.0, tau_m_s=1 / 400, **kw)
    bad = ScenarioSpec("pd", 400.0, tau_m_s=1e-9, **kw)
    both = run_sweep([good, bad], jobs=1, progress=False)
    alone = run_sweep([good], jobs=1, progress=False)
    assert list(both["status"]) == [alone["status"][0], "invalid"]
    assert both["rms_force_N"][0] == alone["rms_force_N"][0]
    assert "tau_m_s" in both["note"][1]
