"""The committed refutation results (paper/refute/) re-render to the committed table, with
human labels and parameters, and the provenance of the run that computed them."""

from rtverify.pipeline._reproduce import REFUTE_DIR
from rtverify.report import latex_ranking_table, latex_section, load_refutation
from rtverify.report._refute import member_params_tex


def test_committed_table_is_the_rendering_of_the_committed_results():
    r = load_refutation(REFUTE_DIR)
    table = latex_ranking_table(r.ranking, r.ranking_bandwidth, r.summary)
    assert table == (REFUTE_DIR.parent / "refute_table.tex").read_text("utf-8")
    assert len(r.members) == r.summary["n_members"]
    assert int(r.members["qualified"].sum()) == r.summary["n_qualified"]


def test_section_has_no_code_identifiers_and_states_its_provenance():
    r = load_refutation(REFUTE_DIR)
    sec = latex_section(r.summary, "", source="taken from the committed results")
    prov = r.summary["provenance"]
    assert prov["commit"][:12] in sec and prov["date_utc"] in sec
    assert "taken from the committed results" in sec
    body = sec.split("\n", 1)[1]                       # without the generated-file comment
    for ident in ("omega0_rad_s", "delta_rad_s", "hinf_lag_cover", "pd["):
        assert ident not in body


def test_member_parameters_in_words():
    assert member_params_tex("pd[delta_rad_s=1e+06,omega0_rad_s=478]") == (
        r"$\omega_0=478$\,\unit{\radian\per\second}, "
        r"$\delta=10^{6}$\,\unit{\radian\per\second}")
    assert member_params_tex("hinf_nominal_lag[omega0_rad_s=300,tau_design_s=0.005]") == (
        r"$\omega_0=300$\,\unit{\radian\per\second}, $\tau_d=\qty{5}{\milli\second}$")
    assert member_params_tex("pd_lag[boost=inf,omega0_rad_s=350,zero_ratio=0.1]") == (
        r"$\omega_0=350$\,\unit{\radian\per\second}, integrator, zero ratio 0.1")
