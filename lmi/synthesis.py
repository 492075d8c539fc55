"""Output-feedback H∞ and H2 synthesis by LMIs, verified (public entry point).

The implementation lives in :mod:`lmi.hinf` (H∞: elimination and change-of-variables LMIs,
feasibility at fixed γ), :mod:`lmi.h2` (H2), :mod:`lmi.parameter_search` (bisection on a weight
parameter), :mod:`lmi._balanced` (change of variables in balanced coordinates of the
elimination solution, exact closed-loop certificate) and :mod:`lmi._synthesis_common` (result
types with one status vocabulary, scaling, reconstruction).  This module re-exports the
public names.
"""

from ._synthesis_common import (CLOSED_LOOP_RTOL, SDP_STRICTNESS, XY_BOUND, FeasibilityResult,
                                H2SynthesisResult, ParameterSearchResult, SynthesisResult,
                                SynthesisResultBase)
from .h2 import H2_CONSTRAINTS, h2_synthesis
from .hinf import (HINF_CONSTRAINTS, EliminationProblem, HinfLmiProblem, HinfWorkspace,
                   hinf_feasible, hinf_synthesis)
from .parameter_search import maximize_parameter
from .plant import scale_frequency

__all__ = [
    "SynthesisResultBase",
    "SynthesisResult",
    "H2SynthesisResult",
    "FeasibilityResult",
    "ParameterSearchResult",
    "HinfLmiProblem",
    "EliminationProblem",
    "HinfWorkspace",
    "hinf_synthesis",
    "h2_synthesis",
    "hinf_feasible",
    "maximize_parameter",
    "scale_frequency",
    "CLOSED_LOOP_RTOL",
    "SDP_STRICTNESS",
    "XY_BOUND",
    "H2_CONSTRAINTS",
    "HINF_CONSTRAINTS",
]
