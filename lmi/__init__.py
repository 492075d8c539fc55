"""lmi: H-infinity / H2 synthesis, norms and robust stability as verified LMIs (cvxpy + Clarabel).

Public modules
--------------
plant        generalized plants (mixed sensitivity with improper W3), partition, lower LFT
norms        H∞ norm (bounded real lemma LMI, Hamiltonian iteration), H2 norm (Gramian, LMI),
             solver-free bounded-real and H2 certificates
synthesis    H∞ / H2 output-feedback synthesis, feasibility at fixed γ, bisection on a weight
             (entry point re-exporting hinf, h2 and parameter_search)
hinf         H∞: elimination LMIs (γ*), change of variables (plain or in balanced
             coordinates), exact closed-loop certificate, feasibility at fixed γ
h2           H2 synthesis
parameter_search  bisection on a scalar weight parameter (compiled problems)
stability    Lyapunov, polytopic quadratic and affine parameter-dependent stability
certificate  frozen, re-checkable certificates (float64 and exact rational)
riccati      Riccati-based H∞ existence test (the independent cross-check)
exact        exact rational arithmetic: Bareiss, rational inverse, Routh count, real roots

Every LMI answer is a frozen result with a status in ``{"certified", "not_certified",
"solver_failed", "infeasible"}`` and a :class:`~lmi.certificate.Certificate` whose
``verify()`` re-checks the inequalities without the solver.  Solver options are per call.
"""

from .certificate import Certificate, LmiConstraint, Verification
from .norms import (NormResult, brl_certificate, h2_certificate, h2_norm, hinf_norm,
                    hinf_norm_hamiltonian)
from .plant import (GeneralizedPlant, PlantBlocks, lft_lower, mixsyn_plant, partition,
                    scale_frequency)
from .riccati import RiccatiTest, hinf_riccati_test, riccati_optimal_gamma
from .stability import (box_parameter_stability, lyapunov_stability,
                        parameter_dependent_stability, quadratic_stability)
from .synthesis import (FeasibilityResult, H2SynthesisResult, HinfWorkspace,
                        ParameterSearchResult, SynthesisResult, SynthesisResultBase,
                        h2_synthesis, hinf_feasible, hinf_synthesis, maximize_parameter)

__all__ = [
    "Certificate", "LmiConstraint", "Verification",
    "NormResult", "brl_certificate", "h2_certificate", "h2_norm", "hinf_norm",
    "hinf_norm_hamiltonian",
    "GeneralizedPlant", "PlantBlocks", "lft_lower", "mixsyn_plant", "partition",
    "scale_frequency",
    "RiccatiTest", "hinf_riccati_test", "riccati_optimal_gamma",
    "lyapunov_stability", "parameter_dependent_stability", "quadratic_stability",
    "box_parameter_stability",
    "FeasibilityResult", "H2SynthesisResult", "HinfWorkspace", "ParameterSearchResult",
    "SynthesisResult", "SynthesisResultBase", "h2_synthesis", "hinf_feasible",
    "hinf_synthesis", "maximize_parameter",
]
