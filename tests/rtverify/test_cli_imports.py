"""One-case commands import only what they use, and the design store gives the design bits.

Start-up time itself is measured by ``experiments/bench_cli.py``; here the test is which heavy
libraries a command loads (a regression shows up as a name in ``sys.modules``).
"""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

HEAVY = ("control", "cvxpy", "pandas", "matplotlib", "dask", "sympy",
         # scipy's slow-to-import subpackages (scipy.signal alone takes ≈ 1 s, with scipy.stats)
         "scipy.signal", "scipy.stats", "scipy.interpolate")

_PROBE = """
import json, sys, io, contextlib
from rtverify.cli import main
buf = io.StringIO()
with contextlib.redirect_stdout(buf):
    rc = main({argv!r})
print(json.dumps({{"rc": rc, "modules": sorted(sys.modules)}}))
"""


def _loaded(argv, cache_dir):
    env = dict(os.environ, RTVERIFY_CACHE_DIR=str(cache_dir))
    proc = subprocess.run([sys.executable, "-c", _PROBE.format(argv=argv)], env=env,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["rc"] == 0
    return set(out["modules"])


@pytest.mark.parametrize("argv, allowed", [
    (["simulate", "--controller", "pd", "--omega0", "400", "--tau-m", "0.0025", "--t-end",
      "0.2", "--json"], set()),
    (["simulate", "--controller", "hinf", "--omega0", "400", "--tau-m", "0.0025", "--t-end",
      "0.2", "--json"], set()),
    (["design", "--controller", "hinf", "--omega0", "400", "--json"], set()),
    (["design", "--controller", "h2", "--omega0", "123", "--json"], set()),
    (["certify", "--controller", "pd", "--omega0", "400", "--json"], {"sympy"}),
    (["certify", "--controller", "hinf", "--omega0", "400", "--json"], {"sympy"}),
])
def test_one_case_commands_do_not_import_heavy_libraries(argv, allowed, tmp_path):
    _loaded(argv, tmp_path)                   # fills the design store (a miss designs)
    heavy = _loaded(argv, tmp_path) & set(HEAVY)
    assert heavy <= allowed, f"{argv[0]} imported {sorted(heavy - allowed)}"


def test_design_store_gives_the_design_bitwise(tmp_path, monkeypatch):
    from rtverify.design import design_controller
    from rtverify.design._store import design_summary, stored_force_controller

    monkeypatch.setenv("RTVERIFY_CACHE_DIR", str(tmp_path))
    for kind in ("pd", "hinf", "h2"):
        first = design_summary(kind, 400.0)
        assert first["stored"] is False
        assert len(list((tmp_path / "designs").glob(f"{kind}-*.json"))) == 1
        for w0 in (400.0, 1234.5):
            s = design_summary(kind, w0)
            assert s["stored"] is True
            d = design_controller(kind, w0)
            ref = d.as_dict()
            for m in "ABCD":
                assert np.array_equal(np.asarray(s[m]), np.asarray(ref[m])), (kind, w0, m)
            for k in ("order", "dimension", "achieved_norm", "norm_kind", "bandwidth_rad_s",
                      "stable", "verified", "closed_loop_max_real_rad_s", "method"):
                assert s[k] == ref[k], (kind, w0, k)
            assert (s["rho"] is None) if kind == "pd" else s["rho"] == d.rho
            fc, ref_fc = stored_force_controller(kind, w0), d.force_controller
            for m in ("A", "B", "C", "D", "D_dot"):
                assert np.array_equal(getattr(fc, m), getattr(ref_fc, m)), (kind, w0, m)


def test_design_store_key_follows_the_code(tmp_path, monkeypatch):
    from rtverify.design import _store

    monkeypatch.setenv("RTVERIFY_CACHE_DIR", str(tmp_path))
    _store.design_summary("pd", 10.0)
    monkeypatch.setattr(_store, "_code_key", lambda: "other-code")
    assert _store.design_summary("pd", 10.0)["stored"] is False     # a new key: designed again
    assert len(list((tmp_path / "designs").glob("pd-*.json"))) == 2
    with pytest.raises(ValueError, match="kind"):
        _store.design_summary("pid", 10.0)
    with pytest.raises(ValueError, match="omega0_rad_s"):
        _store.design_summary("pd", -1.0)
