"""The `rtverify` command: JSON contract and one-line errors with exit status 2."""

import json
import subprocess
import sys

import pytest

from rtverify.cli import main


def run(*args):
    return subprocess.run([sys.executable, "-m", "rtverify.cli", *args], capture_output=True,
                          text=True, timeout=300)


def test_simulate_json_contract(capsys):
    assert main(["simulate", "--controller", "pd", "--omega0", "400", "--tau-m", "0.0025",
                 "--delta", "1e5", "--t-end", "1.5", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("stable", "rms_position_m", "rms_force_N", "rms_position_euclid_m", "wall_s"):
        assert key in out
    assert out["stable"] is True
    assert 1.0 < out["rms_force_N"] < 5.0


def test_simulate_coarse_step_is_checked(capsys):
    """A --dt far coarser than the default is refined by step doubling; the JSON says so and
    the RMS agrees with the default step's run."""
    base = ["simulate", "--controller", "pd", "--omega0", "400", "--tau-m", "0.0025", "--json"]
    assert main(base) == 0
    ref = json.loads(capsys.readouterr().out)
    assert ref["step_check"] == "auto" and ref["step_change"] is None
    assert main(base + ["--dt", "0.5"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "stable" and 0 <= out["step_change"] <= 1e-3
    assert out["dt_used_s"] < 0.5 / 64
    assert abs(out["rms_force_N"] / ref["rms_force_N"] - 1) < 2e-3
    assert main(base + ["--dt", "0.5", "--step-check", "never"]) == 0
    raw = json.loads(capsys.readouterr().out)
    assert raw["step_change"] is None and abs(raw["rms_force_N"] / ref["rms_force_N"] - 1) > 1


@pytest.mark.parametrize("args, name", [
    (["simulate", "--controller", "pd", "--omega0", "-3", "--tau-m", "0.0025"], "--omega0"),
    (["simulate", "--controller", "pd", "--omega0", "400", "--tau-m", "0"], "--tau-m"),
    (["simulate", "--controller", "pd", "--omega0", "nan", "--tau-m", "0.0025"], "--omega0"),
    (["simulate", "--controller", "pid", "--omega0", "400", "--tau-m", "0.0025"], "--controller"),
    (["simulate", "--controller", "pd", "--omega0", "400", "--tau-m", "0.0025",
      "--theta2", "50"], "--theta2"),
    (["simulate", "--controller", "pd", "--omega0", "400", "--tau-m", "0.0025",
      "--delta", "-1"], "--delta"),
    (["simulate", "--controller", "pd", "--tau-m", "0.0025"], "--omega0"),
])
def test_bad_arguments_exit_2_with_one_line(args, name):
    proc = run(*args)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and name in lines[0], proc.stderr
    assert proc.stdout == ""


@pytest.mark.parametrize("omega0, delta, status", [
    ("3000", "1e6", "diverged"),          # far beyond every limit
    ("400", "1e3", "contact_lost"),       # literal delta: a bounded limit cycle off the disk
    ("915", "inf", "growing"),            # just above the Floquet limit (~905 rad/s)
    ("890", "inf", "stable"),             # just below it
])
def test_simulate_instability_criterion(capsys, omega0, delta, status):
    assert main(["simulate", "--controller", "pd", "--omega0", omega0, "--tau-m", "0.0025",
                 "--delta", delta, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == status
    assert out["stable"] is (status == "stable")
    if status != "stable":
        assert out["rms_force_N"] is None and out["rms_position_m"] is None
    else:
        assert 0 < out["rms_force_N"] < 1.0
