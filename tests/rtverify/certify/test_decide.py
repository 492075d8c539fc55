"""certify_loop: a decided answer (certified / unstable / not_certified) with routes."""

import json
import subprocess
import sys

import control as ct
import numpy as np
import pytest

from rtverify.certify import certify_loop, make_controller, pd_lag_margin_closed_form, kappa_range

K0, K1 = kappa_range()


def test_pd_inside_the_limit_is_certified_by_both_routes():
    c = certify_loop(make_controller("pd", 400.0))
    assert c.status == "certified"
    assert c.routes["frozen_edge"]["status"] == "certified"
    assert c.routes["lmi_rate"]["status"] == "certified"
    # the frozen worst margin is the PD closed form at the heaviest configuration
    tm = min(pd_lag_margin_closed_form(400.0, 4e5, k)[0] for k in np.linspace(K0, K1, 201))
    assert c.tau_max_s == pytest.approx(tm, rel=1e-6)


def test_pd_beyond_the_limit_is_unstable_with_an_exact_witness():
    c = certify_loop(make_controller("pd", 500.0, 1e6))
    assert c.status == "unstable"
    w = c.witness
    assert w["rhp_roots"] > 0
    assert w["tau_m_s"] > pd_lag_margin_closed_form(500.0, 1e6, w["kappa_1_s2"])[0]


def test_python_control_objects_are_accepted():
    tf = ct.tf([2 * 400.0, 400.0**2], [1]) * ct.tf([4e5], [1, 4e5])
    a = certify_loop(tf)
    b = certify_loop(ct.ss(tf))
    assert a.status == b.status == "certified"
    with pytest.raises(ValueError, match="SISO"):
        certify_loop(ct.ss(np.eye(2) * -1, np.eye(2), np.eye(2), np.zeros((2, 2))))
    with pytest.raises(ValueError, match="proper"):
        certify_loop(ct.tf([1, 0, 0], [1, 1]))


def _run(*args):
    return subprocess.run([sys.executable, "-m", "rtverify.cli", *args], capture_output=True,
                          text=True, timeout=300)


def _write(tmp_path, obj, name="k.json"):
    p = tmp_path / name
    p.write_text(obj if isinstance(obj, str) else json.dumps(obj))
    return str(p)


def test_cli_controller_file_good(tmp_path):
    K = make_controller("pd", 400.0)
    f = _write(tmp_path, {"A": K.A.tolist(), "B": K.B.tolist(), "C": K.C.tolist(), "D": K.D})
    r = _run("certify", "--controller-file", f, "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["status"] == "certified"
    assert out["tau_m_range_s"] == pytest.approx([1 / 800, 1 / 200])
    assert out["witness"] is None and "frozen_edge" in out["routes"] and out["wall_s"] > 0
    r = _run("certify", "--controller-file", f, "--tau-m-range", "0.001", "0.009", "--json")
    assert json.loads(r.stdout)["status"] == "unstable"
    assert json.loads(r.stdout)["witness"]["tau_m_s"] > 0.0066


@pytest.mark.parametrize("content, word", [
    ('{"A": [[1]], "B": [1]}', "lacks key"),
    ("not json", "not valid JSON"),
    ('{"A": [[1, 2]], "B": [1], "C": [1], "D": 0}', "square"),
    ('{"A": [[-1]], "B": [1, 2], "C": [1], "D": 0}', "B"),
    ('{"A": [[-1]], "B": [1], "C": [1], "D": NaN}', "finite"),
    ('{"A": [[-1]], "B": [[1, 1]], "C": [1], "D": 0}', "SISO"),
    ("[1, 2]", "JSON object"),
])
def test_cli_controller_file_bad(tmp_path, content, word):
    f = _write(tmp_path, content)
    r = _run("certify", "--controller-file", f)
    assert r.returncode == 2
    assert word in r.stderr and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr


def test_cli_controller_file_missing(tmp_path):
    r = _run("certify", "--controller-file", str(tmp_path / "nope.json"))
    assert r.returncode == 2 and "cannot read" in r.stderr


@pytest.mark.slow
@pytest.mark.parametrize("kind, omega0, expected", [
    ("pd", 200.0, "certified"), ("pd", 800.0, "unstable"),
    ("hinf", 400.0, "certified"), ("hinf", 800.0, "unstable"),
    ("h2", 400.0, "unstable"),
])
def test_paper_designs_decided(kind, omega0, expected):
    """The paper's designs at omega0 = 200/400/800: the decision agrees with the exact lag
    margin (tau_max vs the upper end 1/200 s), and a witness lies beyond that margin."""
    c = certify_loop(make_controller(kind, omega0))
    assert c.status == expected, c.reason
    assert c.tau_max_status == "certified"
    if expected == "unstable":
        assert c.tau_max_s < 1 / 200
        assert c.witness["tau_m_s"] > c.tau_max_s and c.witness["rhp_roots"] > 0
    else:
        assert c.tau_max_s > 1 / 200
        assert c.routes["lmi_rate"]["status"] == "certified"


def test_cli_simulate_and_limit_take_the_same_file(tmp_path):
    # the file is what `rtverify design --json` prints for the controller `simulate` uses
    d = json.loads(_run("design", "--controller", "pd", "--omega0", "400", "--json").stdout)
    f = _write(tmp_path, {k: d[k] for k in ("A", "B", "C", "D")})
    a = json.loads(_run("simulate", "--controller-file", f, "--tau-m", "0.0025", "--json").stdout)
    b = json.loads(_run("simulate", "--controller", "pd", "--omega0", "400", "--tau-m", "0.0025",
                        "--json").stdout)
    assert a["status"] == b["status"] == "stable"
    assert a["rms_force_N"] == b["rms_force_N"]          # the same realisation, the same bits
    lim = json.loads(_run("limit", "--controller-file", f, "--json").stdout)
    tm = min(pd_lag_margin_closed_form(400.0, 4e5, k)[0] for k in np.linspace(K0, K1, 201))
    assert lim["status"] == "certified" and lim["tau_m_max_s"] == pytest.approx(tm, rel=1e-6)
    r = _run("limit", "--controller-file", f, "--tau-m", "0.002")
    assert r.returncode == 2 and "--tau-m" in r.stderr


@pytest.mark.slow
@pytest.mark.parametrize("make", [
    lambda c: c.design_hinf_lag_cover(400.0, m1=2),
    lambda c: c.design_hinf_nominal_lag(400.0, tau_design_s=1 / 200),
    lambda c: c.design_h2_lag_cover(400.0, rho=0.3),
], ids=["hinf_lag_cover", "hinf_nominal_lag", "h2_lag_cover"])
def test_multi_time_scale_refutation_members_are_certified(make):
    """The refutation's H-inf/H2 loops (modes from 1e-6 to 1e5 rad/s), which the vertex LMI
    could not certify, are certified by the multiprecision-preconditioned Lyapunov route with
    the exact re-check, and their frozen margin exceeds the upper end of the interval."""
    from rtverify.refute import candidates

    c = certify_loop(candidates.as_force_controller(make(candidates), "member"))
    assert c.status == "certified", c.reason
    assert c.routes["frozen_edge"]["status"] == "certified"
    assert c.routes["lmi_rate"]["status"] == "certified"
    # the modal basis does not help: the multiprecision step (or the congruence of its
    # solution) certifies
    assert c.routes["lmi_rate"]["route"].startswith(("sdpa_gmp", "congruence+",
                                                     "common_kappa+"))
    assert c.tau_max_s > 1 / 200


@pytest.mark.slow
def test_full_route_certifies_above_the_fast_lmi_column():
    """The stability table's LMI column for H-inf at tau_m = 1/300 s stops at the lower end of
    its bisection (0.95 of the analytic limit, Clarabel steps); the full route (the centre
    loop's modal basis with Clarabel, else the multiprecision step) certifies a higher omega0
    (665 rad/s, 1.5 % below the analytic limit)."""
    import csv
    from pathlib import Path

    from rtverify.certify import omega0_limit_analytic

    rows = list(csv.DictReader(open(Path(__file__).resolve().parents[3] / "docs" / "data"
                                    / "stability_table.csv")))
    row = [r for r in rows if r["controller"] == "hinf"
           and abs(float(r["tau_m_s"]) - 1 / 300) < 1e-12][0]
    assert float(row["omega0_max_lmi_rad_s"]) < 665.0 < omega0_limit_analytic("hinf", 1 / 300)
    c = certify_loop(make_controller("hinf", 665.0), (1 / 800, 1 / 300))
    assert c.status == "certified"
    assert c.routes["lmi_rate"]["route"] in ("modal+clarabel", "sdpa_gmp", "congruence+clarabel",
                                             "congruence+sdpa_gmp",
                                             "common_kappa+congruence+clarabel",
                                             "common_kappa+congruence+sdpa_gmp")


@pytest.mark.slow
def test_congruence_of_the_common_kappa_solution_replaces_the_full_multiprecision_sdp():
    """A member at the certified edge (frozen-stable, Lyapunov LMI infeasible in the affine
    family): with the common-kappa solution as the congruence's preconditioner the full
    multiprecision SDP is skipped and recorded so; the decision and its frozen part equal
    those of the earlier route (full SDP, then its congruence), and so does the sign of the
    measured strictness."""
    from rtverify.controller import pd_controller

    c = pd_controller(478.0, 1.0e5)
    new = certify_loop(c)
    old = certify_loop(c, modal=False, common_kappa=False)
    assert new.status == old.status == "not_certified"
    steps = {a["step"]: a["status"] for a in new.routes["lmi_rate"]["attempts"]}
    assert steps["sdpa_gmp"] == "skipped" and "congruence+sdpa_gmp" not in steps
    assert "common_kappa+congruence+sdpa_gmp" in steps
    assert "skipped" not in {a["status"] for a in old.routes["lmi_rate"]["attempts"]}
    assert new.routes["frozen_edge"] == {**old.routes["frozen_edge"],
                                         "wall_s": new.routes["frozen_edge"]["wall_s"]}
    assert new.routes["lmi_rate"]["best_slack"] < 0 and old.routes["lmi_rate"]["best_slack"] < 0
    assert "frozen-stable" in new.reason and "strictness" in new.reason
