"""The committed realistic-scenario results (paper/realistic/) are consistent: the
rankings, Pareto flags, verdicts and flips recomputed from its tables by the criterion's pure
functions equal the committed ones, and the section re-renders identically."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from rtverify.pipeline._reproduce import REALISTIC_DIR
from rtverify.refute import pareto_front, slice_verdict, verdict_flips
from rtverify.report import load_realistic, realistic_section

pytestmark = pytest.mark.skipif(not (REALISTIC_DIR / "realistic_summary.json").is_file(),
                                reason="no committed realistic results")


@pytest.fixture(scope="module")
def committed():
    return load_realistic(REALISTIC_DIR)


def test_scores_are_the_worst_case_of_the_committed_runs(committed):
    m, s = committed.members, committed.simulations
    q = m[m["qualified"].astype(bool)]
    assert len(q)
    for _, r in q.iterrows():
        g = s[(s["member_id"] == r["member_id"]) & (s["sample_period_s"] == r["sample_period_s"])]
        assert len(g) == r["n_runs"] and g["stable"].all() and not g["contact_lost"].any()
        assert r["worst_rms_force_N"] == pytest.approx(g["rms_force_N"].max(), rel=1e-12)
        gain = (g["rms_noise_drive_F_N"] / g["noise_std_N"]).max()
        assert r["noise_gain"] == pytest.approx(gain, rel=1e-12)
        assert r["max_spectral_radius"] < 1


def test_rankings_pareto_and_verdicts_recomputed(committed):
    m = committed.members
    beat = committed.summary["config"]["beat_rtol"]
    for blk in committed.summary["per_sample_period"]:
        sc = m[m["sample_period_s"] == blk["sample_period_s"]]
        q = sc[sc["qualified"].astype(bool)].sort_values(["worst_rms_force_N", "member_id"])
        assert [r["member_id"] for r in blk["ranking"]] == q["member_id"].tolist()
        assert q["pareto"].astype(bool).tolist() == pareto_front(
            q["worst_rms_force_N"], q["noise_gain"]).tolist()
        v = slice_verdict(sc, beat)
        for k in ("dynamic_beats_pd", "hinf_h2_beats_pd", "pd_on_front"):
            assert v[k] == blk["verdict"][k], (blk["sample_period_s"], k)


def test_flips_recomputed_from_the_sensitivity_table(committed):
    f = verdict_flips(committed.sensitivity, ("sample_period_s", "noise_std_N",
                                              "stiffness_ratio"))
    want = committed.flips
    assert len(f) == len(want)
    if len(f):
        cols = ["statement", "axis", "at", "from_answer", "to_answer"]
        assert f[cols].astype(str).values.tolist() == want[cols].astype(str).values.tolist()
        assert f["from_value"].astype(float).tolist() == pytest.approx(
            want["from_value"].astype(float).tolist())


def test_section_rerenders_and_states_its_provenance(committed):
    sec = realistic_section(committed)
    assert sec == (REALISTIC_DIR / "realistic_section.tex").read_text("utf-8")
    prov = committed.summary["provenance"]
    assert prov["commit"][:12] in sec
    body = sec.split("\n", 1)[1]
    for ident in ("omega0_rad_s", "delta_rad_s", "hinf_lag_cover", "pd["):
        assert ident not in body


def test_committed_runs_are_reproduced_by_the_current_code(committed):
    """The first run of each sampling period, re-designed from its member id and simulated."""
    from rtverify.model import StudyParams
    from rtverify.refute import get_candidate, parse_realistic_config
    from rtverify.refute._realistic import member_conditions
    from rtverify.refute.candidates import as_force_controller, closed_loop_bandwidth
    from rtverify.simulate import Scenario, SimulationOptions, simulate

    cfg = parse_realistic_config(
        __import__("tomllib").loads((REALISTIC_DIR.parents[1] / "experiments" / "configs"
                                     / "realistic.toml").read_text()), source="realistic.toml")
    s = committed.simulations
    rows = s.groupby("sample_period_s", sort=True).head(1)
    assert len(rows) == len(cfg.sample_period_s)
    for _, r in rows.iterrows():
        name, inner = r["member_id"].split("[", 1)
        params = {k: float(v) for k, v in (p.split("=") for p in inner[:-1].split(","))}
        params = {k: int(v) if k in ("m1", "m3", "order") else v for k, v in params.items()}
        c = as_force_controller(get_candidate(name).design(**params), name=name)
        cond = member_conditions(cfg, closed_loop_bandwidth(c), r["sample_period_s"],
                                 r["stiffness_N_per_m"], r["noise_std_N"], int(r["seed"]))
        d = simulate([Scenario(c, r["tau_m_s"], conditions=cond)], StudyParams(),
                     SimulationOptions(**cfg.simulation))
        assert str(d.status[0]) == r["status"]
        if r["stable"]:
            assert float(d.rms_force_N[0]) == pytest.approx(r["rms_force_N"], rel=1e-12)
