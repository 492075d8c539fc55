"""experiments/diff_results.py: identical tables pass, any changed cell is reported."""

import importlib.util
import json
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parent.parent
_spec = importlib.util.spec_from_file_location("diff_results", ROOT / "experiments" / "diff_results.py")
diff_results = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(diff_results)


def _write(d: Path, rms: float, wall: float, key: str):
    (d / "results").mkdir(parents=True)
    pd.DataFrame({"label": ["pd", "hinf"], "rms_force_N": [0.5, rms], "wall_s": [wall, wall],
                  "key": [key, key]}).to_csv(d / "results" / "sweeps.csv", index=False)
    (d / "summary.json").write_text(json.dumps({"n": 2, "timings_s": {"total": wall},
                                                "best": {"rms": rms}}))
    (d / "cache").mkdir()
    (d / "cache" / "rows.json").write_text(key)          # not a result table: skipped


def test_identical_up_to_timings_and_cache_keys(tmp_path):
    _write(tmp_path / "a", 0.25, 1.0, "k1")
    _write(tmp_path / "b", 0.25, 9.0, "k2")
    assert diff_results.diff_dirs(tmp_path / "a", tmp_path / "b") == {}
    assert diff_results.main([str(tmp_path / "a"), str(tmp_path / "b")]) == 0


def test_a_changed_number_is_reported(tmp_path):
    _write(tmp_path / "a", 0.25, 1.0, "k")
    _write(tmp_path / "b", 0.25 * (1 + 1e-12), 1.0, "k")
    d = diff_results.diff_dirs(tmp_path / "a", tmp_path / "b")
    assert set(d) == {"results/sweeps.csv", "summary.json"}
    assert "rms_force_N" in d["results/sweeps.csv"][0]
    assert diff_results.diff_dirs(tmp_path / "a", tmp_path / "b", rtol=1e-9) == {}
    assert diff_results.main([str(tmp_path / "a"), str(tmp_path / "b")]) == 1
    assert diff_results.main([str(tmp_path / "a"), str(tmp_path / "missing")]) == 2
