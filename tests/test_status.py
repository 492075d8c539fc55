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
