"""The shared status vocabulary."""

import json

from rtverify.status import (BOUNDED_STATUSES, CERTIFICATION_STATUSES, SIMULATION_STATUSES,
                             Status)


def test_values_are_plain_strings():
    assert Status.STABLE == "stable" and str(Status.CONTACT_LOST) == "contact_lost"
    assert json.dumps({"s": Status.GROWING}) == '{"s": "growing"}'
    assert Status("diverged") is Status.DIVERGED


def test_groups():
    assert set(BOUNDED_STATUSES) < set(SIMULATION_STATUSES)
    assert Status.DIVERGED not in BOUNDED_STATUSES
    assert {s.value for s in CERTIFICATION_STATUSES} == {"certified", "unstable", "not_certified"}
    assert not set(CERTIFICATION_STATUSES) & set(SIMULATION_STATUSES)
    assert [s for s in Status if s.is_stable] == [Status.STABLE, Status.CERTIFIED]


def test_margin_statuses_are_in_the_vocabulary():
    """Every status a lag margin can carry is a Status value (no layer-private strings)."""
    from rtverify.certify import kappa_range, lag_margin, margin_over_kappa
    from rtverify.controller import ForceController, pd_controller
    from rtverify.status import MARGIN_STATUSES
    unstable_pole = ForceController([[1.0]], [1.0], [1.0], 1.0)   # K(s) = 1 + 1/(s - 1)
    seen = {lag_margin(pd_controller(400.0, 4e5), 5e4).status,
            lag_margin(pd_controller(400.0, 4e5), 5e4, certify=False).status,
            lag_margin(unstable_pole, 5e4).status,
            margin_over_kappa(pd_controller(400.0, 4e5), kappa_range())[0].status}
    assert seen <= {s.value for s in MARGIN_STATUSES}
    assert "unstable_nominal" in seen and "certified" in seen and "not_certified" in seen
