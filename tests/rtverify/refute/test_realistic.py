"""The realistic refutation scenario: configuration, criterion (pure functions), a small run."""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

try:
    import tomllib
except ImportError:  # Python 3.10
    import tomli as tomllib

from rtverify.refute import (evaluate_members, load_realistic_config, pareto_front,
                             parse_realistic_config, run_realistic, slice_verdict,
                             verdict_flips)
from rtverify.study import ConfigError

ROOT = Path(__file__).resolve().parents[3]
CONFIG = ROOT / "experiments" / "configs" / "realistic.toml"


def _raw():
    with open(CONFIG, "rb") as fh:
        return tomllib.load(fh)


# ----------------------------------------------------------------------------- config
def test_shipped_realistic_config_is_the_documented_scenario():
    c = load_realistic_config(CONFIG)
    assert c.stiffness_N_per_m == (3e5, 1e6, 3e6)
    assert c.sample_period_s == pytest.approx((1 / 4000, 1 / 2000, 1 / 1000))
    assert c.noise_std_N == (0.1, 0.5, 2.0) and c.seeds == (1, 2)
    assert c.delay_samples == 1 and c.discretisation == "tustin" and c.prewarp == "bandwidth"
    assert c.torque_limit == (800.0, 400.0)
    names = [g.name for g in c.candidates]
    assert "pd" in names and {"hinf_lag_cover", "h2_lag_cover"} <= set(names)
    pd_grid = next(g for g in c.candidates if g.name == "pd").params
    assert len(pd_grid) == 14 and {"omega0_rad_s", "delta_rad_s"} == set(pd_grid[0])
    # a bare name is looked up in the shipped configurations
    assert load_realistic_config("realistic") == c


@pytest.mark.parametrize("edit,key,expected", [
    (lambda r: r["conditions"].pop("sample_period_s"), "conditions.sample_period_s",
     "positive number"),
    (lambda r: r["conditions"].update(noise_std_N=[0.1, -1.0]), "conditions.noise_std_N[1]",
     ">= 0"),
    (lambda r: r["conditions"].update(delay_samples=-1), "conditions.delay_samples",
     "integer >= 0"),
    (lambda r: r["conditions"].update(discretisation="euler"), "conditions.discretisation",
     "tustin"),
    (lambda r: r["conditions"].update(seeds=[1, 1]), "conditions.seeds", "distinct"),
    (lambda r: r["conditions"].update(prewarp=5000.0), "conditions.prewarp", "pi/sample"),
    (lambda r: r["conditions"].update(torque_limit=[1.0, 2.0, 3.0]),
     "conditions.torque_limit", "one or two"),
    (lambda r: r["conditions"].update(stiffnes_N_per_m=[1e6]), "conditions.stiffnes_N_per_m",
     "known keys"),
    (lambda r: r["candidates"][0].update(name="nope"), "candidates[0].name",
     "registered candidate"),
    (lambda r: r["candidates"][0]["grid"].update(omega=[1.0]), "candidates[0].grid.omega",
     "design parameter"),
    (lambda r: r["candidates"].append(dict(r["candidates"][0])), "candidates[5].name",
     "named once"),
    (lambda r: r["criterion"].update(beat_rtol=1.5), "criterion.beat_rtol", "[0, 1)"),
    (lambda r: r["conditions"].update(seeds=list(range(60))), "conditions",
     "at most 20000 simulations"),
])
def test_config_errors_name_file_and_key(edit, key, expected):
    raw = copy.deepcopy(_raw())
    edit(raw)
    with pytest.raises(ConfigError) as e:
        parse_realistic_config(raw, source="realistic.toml")
    msg = str(e.value)
    assert msg.startswith("realistic.toml: key `" + key + "`"), msg
    assert expected in msg, msg


def test_config_cli_error_is_one_line_exit_2(tmp_path, capsys):
    from rtverify.cli import main

    bad = tmp_path / "bad.toml"
    bad.write_text(CONFIG.read_text().replace("delay_samples = 1", "delay_samples = -2"))
    assert main(["refute", "--config", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "bad.toml: key `conditions.delay_samples`" in err[0]


# ----------------------------------------------------------------------------- pure criterion
def test_pareto_front_hand_case():
    #          a    b    c    d    e     f (NaN)  g (= b)
    err = [1.0, 2.0, 3.0, 2.5, 0.5, np.nan, 2.0]
    gain = [5.0, 2.0, 1.0, 2.5, 9.0, 0.1, 2.0]
    # d is dominated by b; b and g tie (neither dominates the other); NaN never on the front
    assert pareto_front(err, gain).tolist() == [True, True, True, False, True, False, True]
    assert pareto_front([], []).tolist() == []


def _scored(rows):
    base = {"qualified": True, "noise_gain": 1.0}
    return pd.DataFrame([dict(base, **r) for r in rows])


def test_slice_verdict_hand_cases():
    s = _scored([
        {"member_id": "pd[a]", "candidate": "pd", "family": "pd", "worst_rms_force_N": 10.0,
         "noise_gain": 5.0},
        {"member_id": "hinf[a]", "candidate": "hinf_x", "family": "hinf",
         "worst_rms_force_N": 9.6, "noise_gain": 1.0},
        {"member_id": "lag[a]", "candidate": "pd_lag", "family": "classical",
         "worst_rms_force_N": 4.0, "noise_gain": 20.0},
    ])
    v = slice_verdict(s, 0.05)
    assert v["dynamic_beats_pd"] is True and v["factor_dynamic"] == pytest.approx(2.5)
    # 9.6 is not below 0.95 × 10 = 9.5: H∞ does not beat PD
    assert v["hinf_h2_beats_pd"] is False and v["factor_hinf_h2"] == pytest.approx(10 / 9.6)
    assert v["best_dynamic"]["member_id"] == "lag[a]"
    # pd (10, 5) is dominated by hinf (9.6, 1)
    assert v["pd_on_front"] is False
    s.loc[1, "worst_rms_force_N"] = 9.4
    assert slice_verdict(s, 0.05)["hinf_h2_beats_pd"] is True
    # no PD qualified, a competitor did: it beats PD; none of a group: False / None
    s2 = s.copy()
    s2.loc[0, "qualified"] = False
    v2 = slice_verdict(s2, 0.05)
    assert v2["dynamic_beats_pd"] is True and v2["best_pd"] is None
    s3 = s.copy()
    s3.loc[1, "qualified"] = False
    assert slice_verdict(s3, 0.05)["hinf_h2_beats_pd"] is False
    s4 = s.copy()
    s4["qualified"] = False
    v4 = slice_verdict(s4, 0.05)
    assert v4["dynamic_beats_pd"] is None and v4["hinf_h2_beats_pd"] is None


def test_evaluate_members_qualification_and_scores():
    members = pd.DataFrame([{"member_id": m, "candidate": m, "family": "pd"}
                            for m in ("a", "b", "c", "d")])
    stab = pd.DataFrame([{"member_id": "a", "spectral_radius": 0.99},
                         {"member_id": "b", "spectral_radius": 0.999},
                         {"member_id": "c", "spectral_radius": 1.01},
                         {"member_id": "d", "spectral_radius": 0.9}])
    runs = []
    for m in ("a", "b", "d"):
        for sigma, f, noise in ((0.5, 2.0, 4.0), (2.0, 3.0, 10.0)):
            runs.append({"member_id": m, "stable": True, "contact_lost": m == "b" and
                         sigma == 2.0, "rms_force_N": f, "noise_std_N": sigma,
                         "rms_noise_drive_F_N": noise, "saturated_F": 1, "saturated_M": 0})
    runs = pd.DataFrame(runs[:-1])          # d is missing one run
    e = evaluate_members(members, stab, runs, expected_runs=2,
                         require_certificate=False).set_index("member_id")
    assert e.loc["a", "qualified"] and e.loc["a", "worst_rms_force_N"] == 3.0
    assert e.loc["a", "noise_gain"] == 8.0      # max(4/0.5, 10/2)
    assert e.loc["a", "saturated_samples"] == 2
    assert not e.loc["b", "qualified"] and "1 of 2 runs" in e.loc["b", "reason"]
    assert not e.loc["c", "qualified"] and "not Schur" in e.loc["c", "reason"]
    assert not e.loc["d", "qualified"] and "1 of 2 runs" in e.loc["d", "reason"]
    assert math.isnan(e.loc["c", "worst_rms_force_N"])


def test_verdict_flips_hand_case():
    rows = []
    for T in (1, 2, 3):
        for s in (0.1, 2.0):
            dyn = not (T == 3 and s == 2.0)     # flips along T at s = 2 and along s at T = 3
            rows.append({"T": T, "s": s, "dynamic_beats_pd": dyn,
                         "hinf_h2_beats_pd": None if T == 1 else True})
    f = verdict_flips(pd.DataFrame(rows), ("T", "s"))
    d = f[f["statement"] == "dynamic_beats_pd"]
    assert sorted(zip(d["axis"], d["at"], d["from_value"], d["to_value"])) == [
        ("T", "s=2", 2, 3), ("s", "T=3", 0.1, 2.0)]
    assert set(d["from_answer"] + ">" + d["to_answer"]) == {"yes>no"}
    h = f[f["statement"] == "hinf_h2_beats_pd"]
    assert len(h) == 2 and set(h["from_answer"]) == {"n/a"} and set(h["axis"]) == {"T"}
    # no change, no flip
    same = pd.DataFrame([{"T": t, "s": 1.0, "dynamic_beats_pd": True,
                          "hinf_h2_beats_pd": False} for t in (1, 2)])
    assert verdict_flips(same, ("T", "s")).empty


# ----------------------------------------------------------------------------- a small run
TINY = """
[study]
name = "tiny"
[simulation]
t_end_s = 0.4
t_metric_start_s = 0.2
dt_s = 2e-4
[conditions]
tau_m_s = [0.00125, 0.005]
stiffness_N_per_m = [3.0e5, 3.0e6]
sample_period_s = [0.00025, 0.001]
noise_std_N = [0.5]
seeds = [1]
torque_limit = [800.0, 400.0]
[[candidates]]
name = "pd"
grid = { omega0_rad_s = [100.0, 200.0], delta_rad_s = [3.0e4] }
[[candidates]]
name = "pd_lag"
grid = { omega0_rad_s = [100.0] }
"""


def test_small_run_is_consistent_cached_and_matches_direct_simulation(tmp_path):
    from rtverify.certify import discretise_controller, sampled_loop_matrix
    from rtverify.model import StudyParams
    from rtverify.certify import kappa_range_at_stiffness
    from rtverify.refute._realistic import member_conditions, prewarp_rad_s
    from rtverify.refute.candidates import closed_loop_bandwidth, design_pd_paper
    from rtverify.simulate import Scenario, SimulationOptions, simulate

    cfg = parse_realistic_config(tomllib.loads(TINY), source="tiny.toml")
    r = run_realistic(cfg, tmp_path, jobs=1, progress=False)
    m = r.members
    assert len(m) == 3 * 2                       # members × sampling periods
    # a screened-out (member, T_s, K_e) is not simulated; every other one has all its runs
    for (mid, T, K), g in r.stability.groupby(["member_id", "sample_period_s",
                                               "stiffness_N_per_m"]):
        runs = r.simulations[(r.simulations["member_id"] == mid)
                             & (r.simulations["sample_period_s"] == T)
                             & (r.simulations["stiffness_N_per_m"] == K)]
        assert len(runs) == (2 if float(g["spectral_radius"].iloc[0]) < 1 else 0)
    # one run recomputed directly, and the screen's spectral radius from its own assembly
    mid = "pd[delta_rad_s=30000,omega0_rad_s=100]"
    row = r.simulations[r.simulations["member_id"] == mid].iloc[-1]
    c = design_pd_paper(100.0, 3.0e4)
    cond = member_conditions(cfg, closed_loop_bandwidth(c), row["sample_period_s"],
                             row["stiffness_N_per_m"], row["noise_std_N"], int(row["seed"]))
    d = simulate([Scenario(c, row["tau_m_s"], conditions=cond)], StudyParams(),
                 SimulationOptions(**cfg.simulation))
    assert float(d.rms_force_N[0]) == row["rms_force_N"]
    assert float(d.rms_noise_drive_command[0, 0]) == row["rms_noise_drive_F_N"]
    T, K = row["sample_period_s"], row["stiffness_N_per_m"]
    kd = discretise_controller(c, T, "tustin", cond.prewarp_rad_s)
    k0, k1 = kappa_range_at_stiffness(K)
    rho = max(max(abs(np.linalg.eigvals(sampled_loop_matrix(
        kd, t, k, stiffness_ratio=K / 1e6, delay_samples=1))))
        for t in (0.00125, 0.003125, 0.005) for k in np.linspace(k0, k1, 5))
    st = r.stability[(r.stability["member_id"] == mid) & (r.stability["sample_period_s"] == T)
                     & (r.stability["stiffness_N_per_m"] == K)]
    assert float(st["spectral_radius"].iloc[0]) == pytest.approx(rho, rel=1e-12)
    # the ranking at each T_s is the qualified members by worst-case error
    for T, g in m.groupby("sample_period_s"):
        q = g[g["qualified"]].sort_values("worst_rms_force_N")
        assert q["rank"].tolist() == list(range(1, len(q) + 1))
        assert q["pareto"].tolist() == pareto_front(q["worst_rms_force_N"],
                                                    q["noise_gain"]).tolist()
    # sensitivity: one row per (T_s, σ, K_e); flips consistent with it
    assert len(r.sensitivity) == 2 * 1 * 2
    assert r.flips.equals(verdict_flips(r.sensitivity, ("sample_period_s", "noise_std_N",
                                                        "stiffness_ratio")))
    # proof: a certificate for every simulated slice whose runs all passed, none elsewhere;
    # qualified = screened and certified at every K_e of T_s
    st = r.stability
    for _, srow in st.iterrows():
        runs = r.simulations[(r.simulations["member_id"] == srow["member_id"])
                             & (r.simulations["sample_period_s"] == srow["sample_period_s"])
                             & (r.simulations["stiffness_N_per_m"] == srow["stiffness_N_per_m"])]
        passed = len(runs) > 0 and runs["stable"].all() and not runs["contact_lost"].any()
        assert (srow["certificate"] is not None) == bool(passed)
    for _, mrow in m.iterrows():
        certs = st[(st["member_id"] == mrow["member_id"])
                   & (st["sample_period_s"] == mrow["sample_period_s"])]["certificate"]
        assert mrow["qualified"] == (mrow["screened"] and (certs == "certified").all())
        if mrow["screened"] and not mrow["qualified"]:
            assert "sampled-data certificate" in mrow["reason"]
    assert r.summary["certificates"]["n"] == int(st["certificate"].notna().sum()) > 0
    # a certified (member, T_s, K_e) agrees with the float spectral radius inside its box
    cm = {"pd[delta_rad_s=30000,omega0_rad_s=100]": design_pd_paper(100.0, 3.0e4),
          "pd[delta_rad_s=30000,omega0_rad_s=200]": design_pd_paper(200.0, 3.0e4)}
    cst = st[(st["certificate"] == "certified") & st["member_id"].isin(list(cm))].iloc[0]
    cc = cm[cst["member_id"]]
    kd = discretise_controller(cc, cst["sample_period_s"], "tustin", prewarp_rad_s(
        cfg, closed_loop_bandwidth(cc), cst["sample_period_s"]))
    k0, k1 = kappa_range_at_stiffness(cst["stiffness_N_per_m"])
    rng = np.random.default_rng(0)
    for _ in range(20):
        M = sampled_loop_matrix(kd, rng.uniform(0.00125, 0.005), rng.uniform(k0, k1),
                                stiffness_ratio=cst["stiffness_N_per_m"] / 1e6,
                                delay_samples=1)
        assert max(abs(np.linalg.eigvals(M))) < 1
    # half-step check: each leader's runs re-simulated at dt/2, recomputed directly here
    sc = r.summary["step_check"]
    assert sc["dt_half_s"] == cfg.simulation["dt_s"] / 2 and sc["leaders"]
    lead = next(x for x in sc["leaders"] if x["member_id"] in cm)
    lr = r.simulations[(r.simulations["member_id"] == lead["member_id"])
                       & (r.simulations["sample_period_s"] == lead["sample_period_s"])]
    assert lead["n_runs"] == len(lr) and lead["worst_rms_force_N"] == lr["rms_force_N"].max()
    x = lr.iloc[0]
    cc = cm[lead["member_id"]]
    cond = member_conditions(cfg, closed_loop_bandwidth(cc), x["sample_period_s"],
                             x["stiffness_N_per_m"], x["noise_std_N"], int(x["seed"]))
    hh = simulate([Scenario(cc, x["tau_m_s"], conditions=cond)], StudyParams(),
                  SimulationOptions(**dict(cfg.simulation, dt_s=cfg.simulation["dt_s"] / 2)))
    assert float(hh.dt_used_s[0]) < float(x["dt_used_s"])
    assert lead["worst_rms_force_N_half"] >= float(hh.rms_force_N[0])
    assert abs(float(hh.rms_force_N[0]) - x["rms_force_N"]) <= \
        lead["max_rel_change_rms_force"] * x["rms_force_N"] * (1 + 1e-9)
    # resumable: a second run reads everything from the cache
    r2 = run_realistic(cfg, tmp_path, jobs=1, progress=False)
    assert r2.summary["cache"]["misses"] == 0
    pd.testing.assert_frame_equal(r2.members, r.members)


def test_cli_scheduler_needs_config_and_config_runs_the_scenario(tmp_path, capsys, monkeypatch):
    import rtverify.pipeline
    from rtverify.cli import main

    assert main(["refute", "--scheduler", "tcp://127.0.0.1:1", "--out", str(tmp_path)]) == 2
    assert "--scheduler: only with --config" in capsys.readouterr().err
    seen = {}

    def fake(out, cfg, **kw):
        seen.update(out=out, cfg=cfg, **kw)
        return {"config": cfg.as_dict(), "n_members": 1, "n_runs": 2, "timings_s": {"total": 1},
                "per_sample_period": [{"sample_period_s": 0.001, "n_qualified": 1,
                                       "n_members": 1, "verdict": {"dynamic_beats_pd": None,
                                                                   "hinf_h2_beats_pd": True},
                                       "ranking": [{"rank": 1, "member_id": "pd[x=1]",
                                                    "worst_rms_force_N": 1.5,
                                                    "noise_gain": 2.0, "pareto": True}]}],
                "flips": [], "files": {"section": "realistic_section.tex"}}

    monkeypatch.setattr(rtverify.pipeline, "refute_realistic", fake)
    assert main(["refute", "--config", str(CONFIG), "--out", str(tmp_path / "o"),
                 "--jobs", "1"]) == 0
    out = capsys.readouterr().out
    assert seen["cfg"].name == "realistic" and seen["jobs"] == 1
    assert "T_s = 1/1000 s: 1 of 1 qualified; dynamic beats PD: n/a, H-inf/H2 beat PD: yes" \
        in out and "pd[x=1]" in out


def test_dask_scheduler_gives_the_same_rows_as_local_workers():
    distributed = pytest.importorskip("dask.distributed")
    raw = tomllib.loads(TINY)
    raw["conditions"].update(sample_period_s=[0.00025], stiffness_N_per_m=[1.0e6])
    raw["candidates"] = [{"name": "pd", "grid": {"omega0_rad_s": [150.0],
                                                  "delta_rad_s": [3.0e4]}}]
    cfg = parse_realistic_config(raw, source="mini.toml")
    local = run_realistic(cfg, None, jobs=1, progress=False)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        remote = run_realistic(cfg, None, scheduler=cluster.scheduler_address, progress=False)
    pd.testing.assert_frame_equal(local.simulations, remote.simulations, check_exact=True)
    pd.testing.assert_frame_equal(local.members, remote.members, check_exact=True)


def test_committed_realistic_results_are_from_this_configuration_and_carry_a_code_version():
    """paper/realistic/ was computed from the shipped configuration; its code version is
    checked against the current code by tests/test_docs_fragments.py (stale_results_files)."""
    import json

    from rtverify.pipeline._refute import REALISTIC_MODULES
    from rtverify.report._docs import FRAGMENTS, stale_results_files

    path = ROOT / "paper" / "realistic" / "realistic_summary.json"
    raw = json.loads(path.read_text())
    cfg = load_realistic_config(CONFIG)
    assert json.loads(json.dumps(cfg.as_dict())) == raw["config"]
    assert raw["modules"] == list(REALISTIC_MODULES) and len(raw["code_version"]) == 64
    assert any(f.data == "paper/realistic/realistic_summary.json" for f in FRAGMENTS.values())
    # every certified label of the committed results comes with a certificate row
    st = pd.read_csv(ROOT / "paper" / "realistic" / "realistic_stability.csv")
    mem = pd.read_csv(ROOT / "paper" / "realistic" / "realistic_members.csv")
    for _, q in mem[mem["qualified"]].iterrows():
        c = st[(st["member_id"] == q["member_id"])
               & (st["sample_period_s"] == q["sample_period_s"])]["certificate"]
        assert len(c) == len(cfg.stiffness_N_per_m) and (c == "certified").all()
    # the stale check sees an altered code version
    import shutil
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        for f in {f.data for f in FRAGMENTS.values() if f.data is not None}:
            (d / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy(ROOT / f, d / f)
        raw["code_version"] = "0" * 64
        (d / "paper" / "realistic" / "realistic_summary.json").write_text(json.dumps(raw))
        stale = stale_results_files(d)
        assert any("realistic_summary.json" in s for s in stale)
