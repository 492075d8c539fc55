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

import importlib

# Public names by submodule. They are imported on first use (PEP 562), so that importing one
# light submodule (``lmi.exact``, ``lmi.bisection``) does not import cvxpy and python-control.
_EXPORTS = {
    "certificate": ("Certificate", "LmiConstraint", "Verification"),
    "norms": ("NormResult", "brl_certificate", "h2_certificate", "h2_norm", "hinf_norm",
              "hinf_norm_hamiltonian"),
    "plant": ("GeneralizedPlant", "PlantBlocks", "lft_lower", "mixsyn_plant", "partition",
              "scale_frequency"),
    "riccati": ("RiccatiTest", "hinf_riccati_test", "riccati_optimal_gamma"),
    "stability": ("box_parameter_stability", "box_parameter_stability_refined",
                  "lyapunov_stability", "parameter_dependent_stability", "quadratic_stability"),
    "synthesis": ("FeasibilityResult", "H2SynthesisResult", "HinfWorkspace",
                  "ParameterSearchResult", "SynthesisResult", "SynthesisResultBase",
                  "h2_synthesis", "hinf_feasible", "hinf_synthesis", "maximize_parameter"),
}
_WHERE = {name: mod for mod, names in _EXPORTS.items() for name in names}


def __getattr__(name):
    mod = _WHERE.get(name)
    if mod is None:
        raise AttributeError(f"module 'lmi' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{mod}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_WHERE))


__all__ = [
    "Certificate", "LmiConstraint", "Verification",
    "NormResult", "brl_certificate", "h2_certificate", "h2_norm", "hinf_norm",
    "hinf_norm_hamiltonian",
    "GeneralizedPlant", "PlantBlocks", "lft_lower", "mixsyn_plant", "partition",
    "scale_frequency",
    "RiccatiTest", "hinf_riccati_test", "riccati_optimal_gamma",
    "lyapunov_stability", "parameter_dependent_stability", "quadratic_stability",
    "box_parameter_stability", "box_parameter_stability_refined",
    "FeasibilityResult", "H2SynthesisResult", "HinfWorkspace", "ParameterSearchResult",
    "SynthesisResult", "SynthesisResultBase", "h2_synthesis", "hinf_feasible",
    "hinf_synthesis", "maximize_parameter",
]
