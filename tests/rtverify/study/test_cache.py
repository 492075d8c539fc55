"""Content-addressed cache: hits, misses, keys, atomic chunk files."""

import dataclasses
import json

import numpy as np
import pandas as pd
import pytest

from rtverify.study import RowCache, ScenarioSpec, run_sweep
from rtverify._io import atomic_write_text

from .conftest import FAST, counting_factory, fast_specs


def test_key_depends_on_spec_and_salt_not_label():
    a = ScenarioSpec("pd", 400.0, 1 / 400, options=(("delta_rad_s", 1e6),), **FAST)
    assert a.key() == dataclasses.replace(a, label="other name").key()
    assert a.key() != dataclasses.replace(a, omega0_rad_s=401.0).key()
    assert a.key() != dataclasses.replace(a, tau_m_s=1 / 300).key()
    assert a.key() != dataclasses.replace(a, theta2_kg_m=5.0).key()
    assert a.key() != dataclasses.replace(a, options=(("delta_rad_s", 1e3),)).key()
    assert a.key() != dataclasses.replace(a, dt_s=2.5e-4).key()
    assert a.key(salt="x") != a.key(salt="y")
    # options are order-insensitive
    b = ScenarioSpec("hinf", 400.0, options=(("m3", 1), ("m1", 2)))
    c = ScenarioSpec("hinf", 400.0, options=(("m1", 2), ("m3", 1)))
    assert b.key() == c.key()


def test_cache_hit_and_miss(tmp_path, calls):
    specs = fast_specs(omegas=(100.0, 200.0, 300.0))
    df1 = run_sweep(specs, cache_dir=tmp_path, jobs=1, progress=False,
                    controller_factory=counting_factory)
    assert len(calls) == 3
    assert len(RowCache(tmp_path)) == 3
    calls.clear()
    df2 = run_sweep(specs, cache_dir=tmp_path, jobs=1, progress=False,
                    controller_factory=counting_factory)
    assert calls == []                                   # all hits
    pd.testing.assert_frame_equal(df1, df2, check_exact=True)  # bit-identical
    calls.clear()
    more = specs + fast_specs(omegas=(400.0,))
    df3 = run_sweep(more, cache_dir=tmp_path, jobs=1, progress=False,
                    controller_factory=counting_factory)
    assert calls == [("pd", 400.0)]                      # only the missing row
    pd.testing.assert_frame_equal(df3.iloc[:3].reset_index(drop=True), df1, check_exact=True)
    assert list(df3["omega0_rad_s"]) == [100.0, 200.0, 300.0, 400.0]


def test_factory_identity_is_part_of_the_key(tmp_path, calls):
    specs = fast_specs(omegas=(100.0,))
    run_sweep(specs, cache_dir=tmp_path, jobs=1, progress=False)            # default factory
    run_sweep(specs, cache_dir=tmp_path, jobs=1, progress=False,
              controller_factory=counting_factory)                          # other factory
    assert len(calls) == 1
    assert len(RowCache(tmp_path)) == 2


def test_no_cache_dir_computes_everything(calls):
    specs = fast_specs(omegas=(100.0,))
    run_sweep(specs, jobs=1, progress=False, controller_factory=counting_factory)
    run_sweep(specs, jobs=1, progress=False, controller_factory=counting_factory)
    assert len(calls) == 2


def test_result_table_shape_and_units(tmp_path):
    specs = fast_specs(omegas=(100.0, 200.0), taus=(1 / 800, 1 / 400))
    df = run_sweep(specs, cache_dir=tmp_path, jobs=1, progress=False)
    assert len(df) == 4
    for col in ("omega0_rad_s", "tau_m_s", "rms_position_m", "rms_force_N",
                "rms_position_euclid_m", "max_force_N", "status", "key"):
        assert col in df
    assert set(df["status"]) <= {"stable", "contact_lost", "growing", "diverged"}
    assert np.all(np.isfinite(df.loc[df["status"] == "stable", "rms_force_N"]))


def test_unavailable_rows_are_not_cached(tmp_path):
    def factory(kind, w, opts):  # never builds anything
        from rtverify.study import ControllerUnavailable
        raise ControllerUnavailable("not here")
    specs = fast_specs(omegas=(100.0,))
    df = run_sweep(specs, cache_dir=tmp_path, jobs=1, progress=False,
                   controller_factory=factory)
    assert df["status"].tolist() == ["unavailable"]
    assert np.isnan(df["rms_force_N"].iloc[0])
    assert len(RowCache(tmp_path)) == 0


def test_corrupt_or_partial_files_are_ignored(tmp_path):
    specs = fast_specs(omegas=(100.0,))
    df = run_sweep(specs, cache_dir=tmp_path, jobs=1, progress=False)
    (tmp_path / "rows" / ".junk.json.abc.tmp").write_text('{"rows": [')   # killed writer
    (tmp_path / "rows" / "broken.json").write_text('{"rows": [')          # foreign damage
    with pytest.warns(RuntimeWarning, match="broken.json"):
        cache = RowCache(tmp_path)
        assert len(cache) == 1
    with pytest.warns(RuntimeWarning):
        df2 = run_sweep(specs, cache_dir=tmp_path, jobs=1, progress=False)
    pd.testing.assert_frame_equal(df, df2, check_exact=True)


def test_atomic_write_replaces_whole_file(tmp_path):
    p = tmp_path / "a" / "t.json"
    atomic_write_text(p, json.dumps({"x": 1}))
    atomic_write_text(p, json.dumps({"x": 2}))
    assert json.loads(p.read_text()) == {"x": 2}
    assert [f.name for f in p.parent.iterdir()] == ["t.json"]
