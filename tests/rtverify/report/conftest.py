"""One tiny end-to-end ``reproduce`` run, shared by the report tests of this directory."""

import textwrap

import pytest

from rtverify.pipeline import reproduce

TINY = textwrap.dedent("""
    [study]
    name = "tiny"
    [simulation]
    t_end_s = 0.08
    t_metric_start_s = 0.03
    dt_s = 5e-4
    [controllers.pd]
    kind = "pd"
    label = "PD (δ = 10⁶ rad/s)"
    delta_rad_s = 1e6
    [controllers.pd_delta1e3]
    kind = "pd"
    label = "PD (δ = 10³ rad/s)"
    delta_rad_s = 1e3
    [[sweeps]]
    name = "omega0"
    controllers = ["pd", "pd_delta1e3"]
    omega0_rad_s = [200.0, 400.0, 900.0]
    tau_m_s = 0.0025
    [[sweeps]]
    name = "tau"
    controllers = ["pd"]
    omega0_rad_s = 400.0
    tau_m_s = { reciprocal = [800, 400, 200] }
    [[sweeps]]
    name = "stability_map"
    controllers = ["pd"]
    omega0_rad_s = [200.0, 900.0]
    tau_m_s = { reciprocal = [800, 200] }
    [[sweeps]]
    name = "theta2"
    controllers = ["pd"]
    omega0_rad_s = 400.0
    theta2_kg_m = [5.0, 10.0]
    [time_response]
    controllers = ["pd"]
    omega0_rad_s = 400.0
    record_stride = 4
    [certify]
    controllers = ["pd"]
    omega0_rad_s = [200.0, 400.0]
    """)


@pytest.fixture(scope="session")
def tiny_run(tmp_path_factory):
    """(output directory, ReproduceResult) of ``reproduce`` on :data:`TINY` (PDF compiled
    when latexmk is installed)."""
    d = tmp_path_factory.mktemp("repro")
    cfg_path = d / "tiny.toml"
    cfg_path.write_text(TINY, encoding="utf-8")
    res = reproduce(d / "out", jobs=1, config=cfg_path, progress=False, log=lambda s: None)
    return d / "out", res
