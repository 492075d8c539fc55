"""The certificate's discretisation (python-control) and the simulator's (scipy) are the same
discrete controller: equal transfer functions on the unit circle to 1e-12 (relative).

The layer contract forbids certify importing simulate, so the two stay separate code and
this test ties them together.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rtverify.certify import discretise_controller
from rtverify.controller import pd_controller
from rtverify.refute.candidates import design_h2_lag_cover, design_hinf_lag_cover, design_pd_lag
from rtverify.simulate._discrete import discretise

Z = np.exp(1j * np.linspace(0.01, math.pi - 0.01, 41))


def _h_cert(kd, z):
    n = kd.A.shape[0]
    return np.array([(kd.C @ np.linalg.solve(zz * np.eye(n) - kd.A, kd.B) if n else 0.0)
                     + kd.D for zz in z])


def _h_sim(kd, z):
    n = kd.Ad.shape[0]
    return np.array([(kd.Cd @ np.linalg.solve(zz * np.eye(n) - kd.Ad, kd.Bd) if n else 0.0)
                     + kd.Dd + kd.D_back * (1.0 - 1.0 / zz) for zz in z])


@pytest.mark.parametrize("ctrl", [pd_controller(300.0, 3e4), pd_controller(200.0, math.inf),
                                  design_pd_lag(150.0), design_hinf_lag_cover(100.0),
                                  design_h2_lag_cover(150.0)],
                         ids=["pd", "pd_ideal", "pd_lag", "hinf", "h2"])
@pytest.mark.parametrize("method,prewarp", [("tustin", None), ("tustin", 300.0),
                                            ("zoh", None)])
@pytest.mark.parametrize("T_s", [1 / 4000, 1 / 1000])
def test_both_discretisations_agree(ctrl, method, prewarp, T_s):
    a = discretise_controller(ctrl, T_s, method, prewarp)
    b = discretise(ctrl, T_s, method, prewarp)
    ha, hb = _h_cert(a, Z), _h_sim(b, Z)
    assert np.max(np.abs(ha - hb) / np.abs(hb)) < 1e-12


def test_sampled_limit_cross_check_row_recomputed():
    """One row of docs/data/sampled_limits_check.json (PD, Tustin, d = 0) recomputed."""
    import importlib.util
    import json
    from pathlib import Path

    root = Path(__file__).resolve().parents[3]
    spec = importlib.util.spec_from_file_location(
        "sampled_limits_check", root / "experiments" / "sampled_limits_check.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    limits = json.loads((root / "docs" / "data" / "sampled_limits.json").read_text())
    check = json.loads((root / "docs" / "data" / "sampled_limits_check.json").read_text())
    row = next(r for r in limits["rows"] if r["kind"] == "pd" and r["delay_samples"] == 0
               and r["discretisation"] == "tustin")
    want = next(r for r in check["results"]["rows"] if r["kind"] == "pd"
                and r["delay_samples"] == 0 and r["discretisation"] == "tustin")
    got = mod.check_row(row, tuple(limits["tau_m_range_s"]))
    assert json.loads(json.dumps(got)) == want
    assert all(x["status"] == "stable" for x in got["below"]["runs"])
