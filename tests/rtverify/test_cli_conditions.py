"""`rtverify simulate` evaluation-condition options: JSON echo, results, one-line errors."""

import json

import pytest

from rtverify.cli import main
from rtverify.design import design_controller
from rtverify.model import EvaluationConditions
from rtverify.simulate import Scenario, SimulationOptions, simulate

BASE = ["simulate", "--controller", "hinf", "--omega0", "400", "--tau-m", "0.0025",
        "--t-end", "0.6", "--json"]


def _json(capsys, *extra):
    assert main(BASE + list(extra)) == 0
    return json.loads(capsys.readouterr().out)


def test_conditions_are_echoed_and_results_equal_the_api(capsys):
    out = _json(capsys, "--stiffness", "5e5", "--sample-period", "0.00025", "--delay-samples",
                "1", "--discretisation", "tustin", "--noise-std", "0.2", "--seed", "7",
                "--torque-limit", "1e4", "150")
    c = out["conditions"]
    assert c["stiffness_N_per_m"] == 5e5 and c["sample_period_s"] == 0.00025
    assert c["delay_samples"] == 1 and c["discretisation"] == "tustin"
    assert c["noise_std_N"] == 0.2 and c["seed"] == 7 and c["torque_limit"] == [1e4, 150.0]
    assert c["sample_whole_law"] is False and c["noise_period_s"] == 0.00025
    cond = EvaluationConditions(stiffness_N_per_m=5e5, sample_period_s=0.00025,
                                delay_samples=1, discretisation="tustin", noise_std_N=0.2,
                                seed=7, torque_limit=(1e4, 150.0))
    res = simulate([Scenario(design_controller("hinf", 400.0).force_controller, 0.0025, "",
                             cond)], options=SimulationOptions(t_end_s=0.6,
                                                               t_metric_start_s=0.3))
    assert out["status"] == res.status[0] == "stable"
    assert out["bounded_rms_force_N"] == res.rms_force_N[0]
    assert out["rms_drive_command"] == list(res.rms_drive_command[0])
    assert out["rms_noise_drive_command"] == list(res.rms_noise_drive_command[0])
    assert out["saturated_samples"] == [int(x) for x in res.saturated_samples[0]]
    assert out["saturated_samples"][1] > 0 and out["rms_noise_drive_command"][0] > 0


def test_defaults_echo_the_paper_model(capsys):
    out = _json(capsys)
    c = out["conditions"]
    assert c["stiffness_N_per_m"] is None and c["sample_period_s"] is None
    assert c["noise_std_N"] == 0.0 and c["torque_limit"] is None
    assert out["saturated_samples"] == [0, 0] and out["rms_noise_drive_command"] == [None, None]
    assert all(x > 0 for x in out["rms_drive_command"])


def test_one_torque_limit_for_both_drives(capsys):
    out = _json(capsys, "--torque-limit", "140")
    assert out["conditions"]["torque_limit"] == [140.0, 140.0]
    assert out["saturated_samples"][1] > 0


def test_text_output_reports_the_drive_command(capsys):
    assert main(BASE[:-1] + ["--noise-std", "0.1", "--torque-limit", "inf", "140"]) == 0
    text = capsys.readouterr().out
    assert "RMS drive command from noise" in text and "saturated samples" in text


@pytest.mark.parametrize("extra, name", [
    (["--stiffness", "0"], "--stiffness"),
    (["--stiffness", "1e12"], "--stiffness"),
    (["--sample-period", "-1"], "--sample-period"),
    (["--sample-period", "1"], "--sample-period"),
    (["--delay-samples", "2"], "--delay-samples"),          # needs --sample-period
    (["--delay-samples", "-1", "--sample-period", "1e-3"], "--delay-samples"),
    (["--delay-samples", "1.5", "--sample-period", "1e-3"], "--delay-samples"),
    (["--discretisation", "euler"], "--discretisation"),
    (["--prewarp", "5000", "--sample-period", "1e-3"], "--prewarp"),
    (["--noise-std", "-0.1"], "--noise-std"),
    (["--noise-std", "nan"], "--noise-std"),
    (["--noise-period", "3e-4", "--sample-period", "1e-3"], "--noise-period"),
    (["--seed", "-3"], "--seed"),
    (["--seed", "x"], "--seed"),
    (["--torque-limit", "0"], "--torque-limit"),
    (["--torque-limit", "1", "2", "3"], "--torque-limit"),
    (["--sample-whole-law"], "--sample-whole-law"),
])
def test_bad_condition_values_exit_2_with_one_line(capsys, extra, name):
    with pytest.raises(SystemExit) as exc:
        rc = main(BASE + extra)
        raise SystemExit(rc)
    assert exc.value.code == 2
    cap = capsys.readouterr()
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1 and name in lines[0], cap.err
    assert cap.out == ""
