"""lmi: H-infinity / H2 synthesis, norms and robust stability as verified LMIs (cvxpy + Clarabel).

Public modules
--------------
plant        generalized plants (mixed sensitivity with improper W3), partition, lower LFT
norms        H∞ norm (bounded real lemma LMI, Hamiltonian iteration), H2 norm (Gramian, LMI)
synthesis    H∞ / H2 output-feedback synthesis (change of variables), bisection on a weight
stability    Lyapunov, polytopic quadratic and affine parameter-dependent stability
certificate  frozen, re-checkable certificates (float64 and exact rational)
riccati      Riccati-based H∞ existence test (the independent cross-check)
"""

from .certificate import Certificate, LmiConstraint, Verification
from .norms import NormResult, h2_norm, hinf_norm, hinf_norm_hamiltonian
from .plant import GeneralizedPlant, lft_lower, mixsyn_plant, partition, scale_frequency

__all__ = [
    "Certificate", "LmiConstraint", "Verification",
    "NormResult", "h2_norm", "hinf_norm", "hinf_norm_hamiltonian",
    "GeneralizedPlant", "lft_lower", "mixsyn_plant", "partition", "scale_frequency",
]
