"""The seeded multi-time-scale family with known truth (50-digit roots): zero false
certificates, and the truly stable members certified."""

import pytest

from rtverify.certify import certify_loop, frozen_box_certificate, kappa_range
from rtverify.certify.family import family, truth_unstable

BOX = (1 / 800, 1 / 200)
KAPPA = kappa_range()


def test_frozen_route_on_the_family():
    members = family(24, seed=7)
    counts = {"false_certificates": 0, "stable": 0, "stable_certified": 0, "traps_unstable": 0,
              "traps": 0}
    for m in members:
        truly_unstable = truth_unstable(m.controller, BOX, KAPPA, n_tau=3, n_kappa=3)
        c = frozen_box_certificate(m.controller, BOX, KAPPA)
        assert truly_unstable == (m.kind != "stable"), m.kind      # the construction holds
        if truly_unstable:
            counts["traps"] += 1
            counts["false_certificates"] += c.status == "certified"
            counts["traps_unstable"] += c.status == "unstable"
        else:
            counts["stable"] += 1
            counts["stable_certified"] += c.status == "certified"
    assert counts["false_certificates"] == 0, counts
    assert counts["stable_certified"] >= 0.95 * counts["stable"], counts
    assert counts["traps_unstable"] == counts["traps"], counts


@pytest.mark.slow
def test_full_decision_on_family_members():
    stable, trap = family(2, seed=3, kinds=("stable", "trap_slow_rhp_zero"))
    a = certify_loop(stable.controller)
    assert a.status == "certified", a.reason
    assert a.routes["lmi_rate"]["status"] == "certified"
    b = certify_loop(trap.controller)
    assert b.status == "unstable" and b.witness["rhp_roots"] >= 1


def test_family_bad_input():
    with pytest.raises(ValueError, match="n"):
        family(0)
    with pytest.raises(ValueError, match="kinds"):
        family(3, kinds=("nope",))


def test_docs_family_counts_match_the_results_file():
    """docs/certify.md quotes the family counts from docs/data/certify_family.json; the
    counts must equal a recount of that file's rows (truth vs decision)."""
    import json
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parents[3]
    res = json.loads((root / "docs" / "data" / "certify_family.json").read_text())
    rows, c = res["rows"], res["counts"]
    traps = [r for r in rows if r["truth_unstable"]]
    stable = [r for r in rows if not r["truth_unstable"]]
    assert c["false_certificates_decision"] == sum(r["decision"] == "certified" for r in traps)
    assert c["stable_certified_decision"] == sum(r["decision"] == "certified" for r in stable)
    assert c["traps_unstable_decision"] == sum(r["decision"] == "unstable" for r in traps)
    text = (root / "docs" / "certify.md").read_text()
    quoted = re.search(r"<!-- family-counts -->(.*?)<!-- /family-counts -->", text).group(1)
    expect = (f"{c['n']} members, {c['truly_stable']} truly stable and {c['traps']} traps; "
              f"false certificates: {c['false_certificates_frozen']} (frozen route) and "
              f"{c['false_certificates_decision']} (decision); truly stable certified: "
              f"{c['stable_certified_decision']} of {c['truly_stable']} (decision); traps found "
              f"unstable: {c['traps_unstable_decision']} of {c['traps']}")
    assert quoted == expect
    assert c["false_certificates_decision"] == 0
    assert c["stable_certified_decision"] >= 0.95 * c["truly_stable"]
