"""Orchestration above study, refute and report: the two end-to-end runs of the CLI.

Public API
----------
reproduce, ReproduceResult, time_response_specs
    The paper study end to end: designs, sweeps, certified margins, claims, figures, tables
    and the compiled report.
refute
    The refutation study, run and written (tables, LaTeX section, figure, summary).
refute_realistic
    The realistic scenario (``refute --config``), run and written.
"""

from rtverify.pipeline._refute import refute, refute_realistic
from rtverify.pipeline._reproduce import ReproduceResult, reproduce, time_response_specs

__all__ = ["reproduce", "ReproduceResult", "time_response_specs", "refute", "refute_realistic"]
