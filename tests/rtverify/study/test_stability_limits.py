"""LMI and Floquet ω0 limits of the report's stability table: consistent with the analytic
limit and with each other, and cached."""

import dataclasses
import textwrap

import pytest

from rtverify.certify import pd_omega0_limit_closed_form, kappa_range
from rtverify.study import load_config
from rtverify.study._study import stability_limits

CFG = textwrap.dedent("""
    [controllers.pd]
    kind = "pd"
    delta_rad_s = "inf"
    [[sweeps]]
    name = "a"
    controllers = ["pd"]
    omega0_rad_s = 400.0
    [certify]
    controllers = ["pd"]
    omega0_rad_s = [400.0]
    limit_routes = ["analytic", "lmi", "floquet"]
    """)


@pytest.mark.slow
def test_limits_bracket_the_closed_form_and_are_cached(tmp_path):
    p = tmp_path / "cfg.toml"
    p.write_text(CFG)
    cfg = load_config(p)
    df = stability_limits(cfg, tau_m_s=1 / 400, cache_dir=tmp_path / "cache")
    assert df.attrs["computed"] and list(df["variant"]) == ["pd"]
    lmi, flo = float(df["omega0_limit_lmi_rad_s"][0]), float(df["omega0_limit_floquet_rad_s"][0])
    # ideal PD: worst frozen configuration in closed form, 1/τ + √(1/τ² + κ_min)
    frozen = pd_omega0_limit_closed_form(1 / 400, kappa_range()[0])
    # the LMI certifies more (a τ interval, time variation): at most the frozen limit, within
    # its 2e-3 bisection tolerance and a few per cent of it
    assert 0.97 * frozen <= lmi <= frozen * (1 + 2e-3)
    # the periodic orbit only visits the worst configuration part of the time: above it
    assert frozen < flo < 1.3 * frozen
    again = stability_limits(cfg, tau_m_s=1 / 400, cache_dir=tmp_path / "cache")
    assert not again.attrs["computed"]
    assert again["omega0_limit_lmi_rad_s"][0] == lmi
    assert again["omega0_limit_floquet_rad_s"][0] == flo


def test_no_routes_no_rows():
    cfg = load_config("paper")
    assert "lmi" in cfg.certify["limit_routes"]
    bare = dataclasses.replace(cfg, certify=dict(cfg.certify, limit_routes=("analytic",)))
    df = stability_limits(bare)
    assert df.empty and not df.attrs["computed"]
