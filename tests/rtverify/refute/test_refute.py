"""Tests of the refutation study: criterion, exclusion, order invariance, registry."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from rtverify.controller import pd_controller
from rtverify.refute.candidates import (Candidate, as_force_controller, closed_loop_bandwidth,
                                        get_candidate, register_candidate,
                                        surrogate_rms_force, unregister_candidate)
from rtverify.pipeline import refute
from rtverify.refute import controller_key, qualify_and_rank

GRID = (1.0 / 800.0, 1.0 / 200.0)


def _members(**over):
    rows = [
        {"member_id": "a[w=1]", "candidate": "a", "family": "pd", "baseline": True, "order": 1,
         "tau_max_s": 0.01, "analytic_ok": True, "lmi_ok": True, "bandwidth_rad_s": 600.0},
        {"member_id": "b[w=2]", "candidate": "b", "family": "hinf", "baseline": False,
         "order": 3, "tau_max_s": 0.02, "analytic_ok": True, "lmi_ok": True,
         "bandwidth_rad_s": 900.0},
        {"member_id": "c[w=3]", "candidate": "c", "family": "h2", "baseline": False,
         "order": 4, "tau_max_s": 0.03, "analytic_ok": True, "lmi_ok": True,
         "bandwidth_rad_s": 500.0},
    ]
    for mid, changes in over.items():
        for r in rows:
            if r["member_id"] == mid:
                r.update(changes)
    return pd.DataFrame(rows)


def _sims(rms):
    rows = []
    for mid, vals in rms.items():
        for t, v in zip(GRID, vals):
            rows.append({"member_id": mid, "tau_m_s": t, "stable": True, "contact_lost": False,
                         "rms_force_N": v, "rms_position_m": 3e-5})
    return pd.DataFrame(rows)


SIMS = {"a[w=1]": (1.0, 3.0), "b[w=2]": (0.5, 1.0), "c[w=3]": (0.1, 0.2)}


def test_ranking_uses_worst_case_over_the_grid():
    _, rk = qualify_and_rank(_members(), _sims(SIMS), tau_grid_s=GRID)
    assert rk["member_id"].tolist() == ["c[w=3]", "b[w=2]", "a[w=1]"]
    assert rk["worst_rms_force_N"].tolist() == [0.2, 1.0, 3.0]
    assert rk["rank"].tolist() == [1, 2, 3]


def test_failed_lmi_certificate_excludes_the_best_rms_design():
    m, rk = qualify_and_rank(_members(**{"c[w=3]": {"lmi_ok": False}}), _sims(SIMS),
                             tau_grid_s=GRID)
    assert "c[w=3]" not in rk["member_id"].tolist()
    row = m[m["member_id"] == "c[w=3]"].iloc[0]
    assert not row["qualified"] and "LMI" in row["reason"]


def test_analytic_margin_below_tau_hi_excludes():
    m, rk = qualify_and_rank(_members(**{"c[w=3]": {"tau_max_s": 0.0049}}), _sims(SIMS),
                             tau_grid_s=GRID)
    assert "c[w=3]" not in rk["member_id"].tolist()
    assert "analytic margin" in m.set_index("member_id").loc["c[w=3]", "reason"]


def test_unstable_or_missing_simulation_excludes():
    s = _sims(SIMS)
    s.loc[(s["member_id"] == "c[w=3]") & (s["tau_m_s"] == GRID[1]), "stable"] = False
    _, rk = qualify_and_rank(_members(), s, tau_grid_s=GRID)
    assert "c[w=3]" not in rk["member_id"].tolist()
    s2 = _sims(SIMS)
    s2 = s2[~((s2["member_id"] == "b[w=2]") & (s2["tau_m_s"] == GRID[1]))]   # end point missing
    _, rk2 = qualify_and_rank(_members(), s2, tau_grid_s=GRID)
    assert "b[w=2]" not in rk2["member_id"].tolist()


def test_claimed_numbers_are_ignored_and_recomputed():
    mem = _members()
    mem["worst_rms_force_N"] = [0.0, 0.0, 99.0]          # what a design might claim
    _, rk = qualify_and_rank(mem, _sims(SIMS), tau_grid_s=GRID)
    assert rk.set_index("member_id").loc["c[w=3]", "worst_rms_force_N"] == 0.2


def test_ranking_invariant_to_input_order():
    m0, r0 = qualify_and_rank(_members(), _sims(SIMS), tau_grid_s=GRID)
    rng = np.random.default_rng(2345)
    for _ in range(5):
        mem = _members().sample(frac=1.0, random_state=int(rng.integers(1 << 30)))
        sims = _sims(SIMS).sample(frac=1.0, random_state=int(rng.integers(1 << 30)))
        m1, r1 = qualify_and_rank(mem, sims, tau_grid_s=tuple(reversed(GRID)))
        pd.testing.assert_frame_equal(r0.reset_index(drop=True), r1.reset_index(drop=True))
        pd.testing.assert_frame_equal(m0, m1)


def test_bandwidth_cap():
    _, rk = qualify_and_rank(_members(), _sims(SIMS), tau_grid_s=GRID, bandwidth_cap_rad_s=700.0)
    assert rk["member_id"].tolist() == ["c[w=3]", "a[w=1]"]


# ----------------------------------------------------------------------------- registry
def test_registry_roundtrip_and_duplicates():
    c = Candidate("test_tmp_pd", "tmp", "pd", lambda omega0_rad_s: pd_controller(omega0_rad_s),
                  grid=({"omega0_rad_s": 300.0},))
    register_candidate(c)
    try:
        assert get_candidate("test_tmp_pd") is c
        with pytest.raises(ValueError, match="already registered"):
            register_candidate(c)
    finally:
        unregister_candidate("test_tmp_pd")
    with pytest.raises(KeyError, match="unknown candidate"):
        get_candidate("test_tmp_pd")
    with pytest.raises(ValueError, match="`name`"):
        Candidate("bad name", "x", "pd", pd_controller, grid=({},))
    with pytest.raises(TypeError, match="DesignResult"):
        as_force_controller(42)


def test_default_candidates_design_and_surrogate():
    c = as_force_controller(get_candidate("pd_lag").design(omega0_rad_s=300.0))
    assert c.order == 2
    p = pd_controller(400.0, 1e6)
    assert surrogate_rms_force(c) < surrogate_rms_force(p)
    assert closed_loop_bandwidth(p) / 400.0 == pytest.approx(2.0301, rel=2e-3)


def test_controller_key_is_content_address():
    assert controller_key(pd_controller(300.0, 1e6)) == controller_key(pd_controller(300.0, 1e6))
    assert controller_key(pd_controller(300.0, 1e6)) != controller_key(pd_controller(300.0, 1e5))


# ----------------------------------------------------------------------------- integration
def _pd_cand(name, w, baseline):
    return Candidate(name, name, "pd" if baseline else "hinf",
                     lambda omega0_rad_s: pd_controller(omega0_rad_s, 1e6),
                     grid=({"omega0_rad_s": w},), baseline=baseline)


def _broken(omega0_rad_s):
    raise RuntimeError("synthesis failed on purpose")


SHORT = {"t_end_s": 0.3, "t_metric_start_s": 0.15, "dt_s": 4e-4}


@pytest.fixture(scope="module")
def small_runs(tmp_path_factory):
    """Two real runs of the study with the candidates in opposite orders (shared cache)."""
    out = tmp_path_factory.mktemp("refute")
    cands = [_pd_cand("a_pd300", 300.0, True), _pd_cand("b_pd450", 450.0, False),
             _pd_cand("c_pd600", 600.0, False),
             Candidate("d_broken", "broken", "h2", _broken, grid=({"omega0_rad_s": 1.0},))]
    kw = dict(tau_grid_s=GRID, sim_options=SHORT, jobs=1, progress=False,
              convergence_check=False)
    s1 = refute(out, candidates=cands, **kw)
    s2 = refute(out, candidates=list(reversed(cands)), **kw)
    return s1, s2, out


def test_small_study_excludes_non_qualifying(small_runs):
    s1, _, out = small_runs
    ids = [r["candidate"] for r in s1["ranking"]]
    assert "c_pd600" not in ids            # τ_max ≈ 3.7 ms < 5 ms: excluded
    assert "d_broken" not in ids           # design failed: reported, excluded
    assert ids == ["b_pd450", "a_pd300"]   # higher ω0 → lower force error, both certified
    mem = pd.read_csv(out / "refute_members.csv")
    assert "RuntimeError" in mem.set_index("candidate").loc["d_broken", "design_error"]
    for f in ("refute_ranking.csv", "refute_table.tex", "refute_section.tex",
              "refute_summary.json"):
        assert (out / f).is_file()
    assert "\\toprule" in (out / "refute_table.tex").read_text()


def test_small_study_order_invariant_and_cached(small_runs):
    s1, s2, _ = small_runs
    assert s1["ranking"] == s2["ranking"]
    assert s2["cache"]["misses"] == 0


def test_failed_certificate_excludes_best_rms_in_study(tmp_path, monkeypatch):
    import rtverify.certify as cert

    real = cert.certify_loop

    def fake(controller, *a, **k):
        r = real(controller, *a, **k)
        if controller.D > 450.0**2 + 2 * 450.0 * 1e6 - 1:      # the ω0 = 450 PD
            import dataclasses
            routes = dict(r.routes, lmi_rate={"status": "not_certified"})
            return dataclasses.replace(r, status="not_certified", routes=routes)
        return r

    monkeypatch.setattr(cert, "certify_loop", fake)
    cands = [_pd_cand("a_pd300", 300.0, True), _pd_cand("b_pd450", 450.0, False)]
    s = refute(tmp_path, candidates=cands, tau_grid_s=GRID, sim_options=SHORT, jobs=1,
               progress=False, convergence_check=False, cache=False, write=False)
    assert [r["candidate"] for r in s["ranking"]] == ["a_pd300"]


def test_certificate_chains_group_neighbours():
    """Chains: one candidate and controller order each, grid order kept, at most chain_max
    members, higher orders first; chain_max = 1 is one member per task."""
    from types import SimpleNamespace

    from rtverify.refute._run import _certificate_chains

    def m(mid, order):
        return (mid, "key", SimpleNamespace(order=order))
    todo = [m("pd[w=1]", 1), m("pd[w=2]", 1), m("hinf[a=1]", 6), m("pd[w=3]", 1),
            m("hinf[a=2]", 5), m("hinf[a=3]", 6), m("pd[w=4]", 1)]
    assert _certificate_chains(todo, 3) == [[2, 5], [4], [0, 1, 3], [6]]
    one = _certificate_chains(todo, 1)
    assert sorted(i for c in one for i in c) == list(range(7)) and all(len(c) == 1 for c in one)


@pytest.mark.slow
def test_parallel_designs_equal_the_sequential_ones(tmp_path):
    """With two workers the registered candidates are designed one per task; the members
    (controllers, edge bisections, order) equal those of one process, and a second run is
    served from the cache the workers' rows were written to."""
    from rtverify.refute import run_refutation

    kw = dict(candidates=["pd", "hinf_nominal_lag"], tau_grid_s=GRID, sim_options=SHORT,
              lmi=False, convergence_check=False, progress=False)
    one = run_refutation(tmp_path / "one", jobs=1, **kw)
    two = run_refutation(tmp_path / "two", jobs=2, **kw)
    again = run_refutation(tmp_path / "two", jobs=2, **kw)
    cols = [c for c in one.members.columns if c != "design_s"]
    pd.testing.assert_frame_equal(one.members[cols], two.members[cols])
    pd.testing.assert_frame_equal(one.members[cols], again.members[cols])
    assert two.summary["cache"]["misses"] > 0 and again.summary["cache"]["misses"] == 0


def test_design_cache_keys_the_exact_knob_value():
    """Two knob values that differ in the 8th significant digit (equal when rounded to 6, as
    in the member id) are two designs with two cache entries; the same value is a hit."""
    from rtverify.refute._run import _Cache, _design_member, _salt

    calls = []

    def design(omega0_rad_s):
        calls.append(omega0_rad_s)
        return pd_controller(omega0_rad_s, 1e6)
    cand = Candidate("knob_test", "knob test", "pd", design, grid=({"omega0_rad_s": 400.0},))
    cache, salt = _Cache(None), _salt()
    a, b = 481.73712, 481.73714                # differ in the 8th digit, equal at 6
    assert f"{a:.6g}" == f"{b:.6g}"
    ma = _design_member(cand, {"omega0_rad_s": a}, None, cache, salt)
    mb = _design_member(cand, {"omega0_rad_s": b}, None, cache, salt)
    assert ma.member_id == mb.member_id        # the displayed id rounds ...
    assert calls == [a, b] and len(cache.mem) == 2 and cache.misses == 2   # ... the key not
    assert controller_key(ma.controller) != controller_key(mb.controller)
    assert controller_key(ma.controller) == controller_key(pd_controller(a, 1e6))
    again = _design_member(cand, {"omega0_rad_s": b}, None, cache, salt)
    assert calls == [a, b] and cache.hits == 1
    assert controller_key(again.controller) == controller_key(mb.controller)


def test_design_tasks_cover_every_grid_member_and_edge_longest_first():
    from rtverify.refute._run import _design_tasks, _resolve_candidates

    cands = _resolve_candidates(None)
    tasks = _design_tasks(cands)
    expect = {(c.name, i) for c in cands for i in range(len(c.grid))} | \
        {(c.name, None) for c in cands if c.edge is not None}
    assert len(tasks) == len(expect) and set(tasks) == expect
    # the surrogate-optimised fixed-order designs of order 3 start first
    first = get_candidate(tasks[0][0]).grid[tasks[0][1]]
    assert tasks[0][0] == "fixed_order_opt" and first["order"] == 3
