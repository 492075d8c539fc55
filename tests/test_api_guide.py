"""docs/api.md runs: every ``python`` block, in order, in one namespace (so the guide cannot rot),
and what it prints agrees with what the library computes by a second route."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _blocks():
    text = (ROOT / "docs" / "api.md").read_text(encoding="utf-8")
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


@pytest.mark.slow
def test_api_guide_runs_and_agrees(capsys):
    blocks = _blocks()
    assert len(blocks) == 5, "design, certify, simulate, sweep, tabulate"
    ns: dict = {}
    for i, block in enumerate(blocks):
        exec(compile(block, f"docs/api.md block {i + 1}", "exec"), ns)
    out = capsys.readouterr().out.splitlines()
    # 1: a SISO controller
    assert out[0].split()[:2] == ["1", "1"]
    # 2: the analytic margin of the brought PD against the closed form route of the library
    tau_s = float(re.search(r"tau_max = ([0-9.]+) ms", out[1]).group(1)) * 1e-3
    assert ns["margin"].tau_max_s == pytest.approx(tau_s, rel=1e-3)
    assert ns["loop"].status in ("certified", "unstable", "not_certified")
    # the decided answer agrees with the margin: stable over [1/800, 1/400] needs tau_max > 1/400
    if ns["loop"].status == "certified":
        assert ns["margin"].tau_max_s > 1 / 400
    if ns["loop"].status == "unstable":
        assert ns["margin"].tau_max_s < 1 / 400
    # 3/4: the sweep's PD row at 400 rad/s equals a direct simulation of the same PD
    table = ns["table"]
    assert list(table["omega0_rad_s"]) == [200.0, 400.0, 600.0]
    from rtverify.controller import pd_controller
    from rtverify.design import DEFAULT_DELTA_FACTOR
    from rtverify.simulate import Scenario, SimulationOptions, simulate
    row = table[table["omega0_rad_s"] == 400.0].iloc[0]
    spec = ns["specs"][1]          # a spec's PD: the design default δ = 10³ ω0, the spec's dt
    direct = simulate([Scenario(pd_controller(400.0, DEFAULT_DELTA_FACTOR * 400.0), 1 / 400)],
                      options=SimulationOptions(dt_s=spec.dt_s)).row(0)
    assert row["rms_force_N"] == pytest.approx(direct["rms_force_N"], rel=1e-9)
    # 5: a booktabs table with one row per scenario
    tex = ns["tex"]
    assert tex.lstrip().startswith("\\begin{table}")
    assert tex.count("\\\\") >= 3
