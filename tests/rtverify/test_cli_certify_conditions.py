"""``rtverify certify`` under the evaluation conditions: a true-stiffness range, a sampled-data
controller (period, delay, discretisation); bad values exit 2 with one line naming the option."""

import json
import subprocess
import sys

import pytest

from rtverify.certify import make_controller, margin_over_stiffness, sampled_certificate


def _run(*args):
    return subprocess.run([sys.executable, "-m", "rtverify.cli", "certify", *args],
                          capture_output=True, text=True, timeout=600)


@pytest.mark.parametrize("args, word", [
    (["--stiffness-range", "3e6", "3e5"], "--stiffness-range"),
    (["--stiffness-range", "0", "3e5"], "--stiffness-range"),
    (["--sample-period", "0"], "--sample-period"),
    (["--sample-period", "5"], "--sample-period"),
    (["--delay-samples", "1"], "--delay-samples"),
    (["--discretisation", "zoh"], "--discretisation"),
    (["--sample-period", "1e-3", "--delay-samples", "-1"], "--delay-samples"),
    (["--sample-period", "1e-3", "--discretisation", "euler"], "--discretisation"),
    (["--tau-m-range", "0.001", "0.002"], "--tau-m-range"),
])
def test_bad_condition_exits_2_with_one_line(args, word):
    r = _run("--controller", "pd", "--omega0", "400", *args)
    assert r.returncode == 2, r.stderr
    assert word in r.stderr and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr


def test_sampled_certify_json_matches_the_library():
    args = ["--controller", "hinf", "--omega0", "400", "--sample-period", "5e-4",
            "--tau-m-range", "0.00125", "0.0025", "--delay-samples", "1", "--json"]
    r = _run(*args)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    lib = sampled_certificate(make_controller("hinf", 400.0), (0.00125, 0.0025), 5e-4,
                              delay_samples=1, prewarp_rad_s=400.0)
    assert out["status"] == lib.status
    assert out["delay_samples"] == 1 and out["discretisation"] == "tustin"
    assert out["prewarp_rad_s"] == 400.0
    assert out["witness"] == lib.as_dict()["witness"]


def test_stiffness_range_certify_json_matches_the_library():
    r = _run("--controller", "pd", "--omega0", "400", "--stiffness-range", "3e5", "3e6",
             "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    worst, _, _ = margin_over_stiffness(make_controller("pd", 400.0), (3e5, 3e6))
    assert out["tau_max_s"] == pytest.approx(worst.tau_max_s, rel=1e-12)
    assert out["status"] == worst.status == "certified"
