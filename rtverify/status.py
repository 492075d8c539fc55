"""One status vocabulary for simulation, certification, refutation and the CLI.

``Status`` is a ``str`` enum, so its members compare equal to their values
(``Status.STABLE == "stable"``), serialise to JSON and CSV as plain strings and can be used
to filter tables (``df["status"] == Status.STABLE``).

Simulation outcomes (one per scenario, decided by ``SimulationResult.classify``):

``stable``
    Bounded, contact kept, and the deviation from the 1-periodic steady state does not grow
    from one task period to the next.
``contact_lost``
    Bounded, but the penetration reached zero at least once: a limit cycle bouncing on the
    surface is not a stabilised force loop.
``growing``
    Bounded over the horizon, contact kept, but the deviation from periodicity grows from
    one task period to the next (an unstable periodic orbit, not yet diverged).
``diverged``
    Non-finite state or an error beyond the divergence thresholds, at the step and again at a
    quarter of it (the integrator did not cause it).
``not_converged``
    The step-doubling check (a step coarser than the default, or ``step_check="always"``)
    found no pair of steps whose results agree before the step limit: no value is reported.

Certification outcomes:

``certified``
    A certificate proves stability (or the bound) on everything claimed.
``unstable``
    Instability was proved (e.g. an exact root-count finds a right-half-plane root).
``not_certified``
    Neither was proved.
``unstable_nominal``
    The lag margin does not exist: the design loop (τ_m = 0) itself is not Hurwitz (an
    exact Routh count when the margin is certified, float eigenvalues otherwise).

Rows that could not be computed at all carry ``unavailable`` (the controller kind cannot be
built here), ``design_failed`` (the design raised) or ``invalid`` (the simulator refused the
scenario, e.g. a drive lag that needs more steps than the limit; the row's note says why).
"""

from __future__ import annotations

from enum import Enum

__all__ = ["Status", "SIMULATION_STATUSES", "BOUNDED_STATUSES", "CERTIFICATION_STATUSES",
           "MARGIN_STATUSES"]


class Status(str, Enum):
    """Outcome of a simulation, a certification or a table row (values are plain strings)."""

    # simulation
    STABLE = "stable"
    CONTACT_LOST = "contact_lost"
    GROWING = "growing"
    DIVERGED = "diverged"
    NOT_CONVERGED = "not_converged"
    # certification
    CERTIFIED = "certified"
    UNSTABLE = "unstable"
    NOT_CERTIFIED = "not_certified"
    UNSTABLE_NOMINAL = "unstable_nominal"
    # rows that were not computed
    UNAVAILABLE = "unavailable"
    DESIGN_FAILED = "design_failed"
    INVALID = "invalid"

    def __str__(self) -> str:  # "stable", not "Status.STABLE"
        return self.value

    @property
    def is_stable(self) -> bool:
        """Whether the outcome is a positive stability verdict (``stable`` or ``certified``)."""
        return self in (Status.STABLE, Status.CERTIFIED)


#: Every status a simulated scenario can have.
SIMULATION_STATUSES = (Status.STABLE, Status.CONTACT_LOST, Status.GROWING, Status.DIVERGED,
                       Status.NOT_CONVERGED)
#: Simulated statuses whose run stayed bounded over the horizon (its RMS values exist).
BOUNDED_STATUSES = (Status.STABLE, Status.CONTACT_LOST, Status.GROWING)
#: Every status a certification can have.
CERTIFICATION_STATUSES = (Status.CERTIFIED, Status.UNSTABLE, Status.NOT_CERTIFIED)
#: Every status of a lag margin (``rtverify.certify.lag_margin`` / ``margin_over_kappa``).
MARGIN_STATUSES = (Status.CERTIFIED, Status.NOT_CERTIFIED, Status.UNSTABLE_NOMINAL)
