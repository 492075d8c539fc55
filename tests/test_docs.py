"""The README's python-control workflow runs (so it cannot rot)."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_readme_python_control_workflow_runs(capsys):
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    block = next(b for b in blocks if "design_controller" in b and "certify_margin" in b)
    assert len(block.strip().splitlines()) == 5
    exec(compile(block, "README.md", "exec"), {})
    tau_max_s, rms_force_N = map(float, capsys.readouterr().out.split())
    assert 1 / 400 < tau_max_s < 1.0            # the H∞ design at 400 rad/s tolerates τ_m = 1/400
    assert 0 < rms_force_N < 100.0
