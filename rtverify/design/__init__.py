"""Force-controller designs of the paper (§4): PD, H∞ and H2 mixed sensitivity on G = 1/s².

Public API
----------
design_controller, DesignResult
    ``design_controller(kind, omega0_rad_s, **options)`` for kind ∈ {"pd", "hinf", "h2"}.
design_pd, design_hinf, design_h2
    The individual designs with all options.
max_rho, RhoSearch
    Bisection for the maximal ρ of W1 (Riccati existence test or LMI).
MixedSensitivityWeights, alpha3_for
    The paper's weights W1, W2, W3 and the generalized plant.
bandwidth, BandwidthResult, pd_bandwidth, pd_closed_loop
    The paper's bandwidth definition, computed numerically.
hinf_exists, ExistenceTest
    Full Glover–Doyle existence test at one γ.
remove_pole_factor, minimal_realization, hankel_singular_values
    Controller-order tools.
weighted_hinf_norm, weighted_response, h2_norm_strictly_proper, closed_loop_max_real
    Independent re-checks on the true design model.
scale_controller
    K(s) = ω0² K̃(s/ω0).
DEFAULT_DELTA_FACTOR, DEFAULT_BACKOFF, DEFAULT_W2_REL, DEFAULT_EPS_REL, H2_GAMMA, NORM_TOL
    Defaults (one place each).

Sign convention: the controller maps the normal force error e_F (N) to v (N/s²) with
ë_F = −v for the design model, so it is the ordinary negative-feedback controller K of
G = 1/s² (PD: K = k_p + k_d δ s/(s + δ)).
"""

from rtverify.design._bandwidth import BandwidthResult, bandwidth, pd_bandwidth, pd_closed_loop
from rtverify.design._design import (DEFAULT_BACKOFF, DEFAULT_DELTA_FACTOR, H2_GAMMA, NORM_TOL,
                                     DesignResult, RhoSearch, design_controller, design_h2,
                                     design_hinf, design_pd, max_rho, scale_controller)
from rtverify.design._reduce import hankel_singular_values, minimal_realization, remove_pole_factor
from rtverify.design._riccati import ExistenceTest, hinf_exists
from rtverify.design._verify import (closed_loop_max_real, h2_norm_strictly_proper,
                                     weighted_hinf_norm, weighted_response)
from rtverify.design._weights import (DEFAULT_EPS_REL, DEFAULT_W2_REL, MixedSensitivityWeights,
                                      alpha3_for)

__all__ = [
    "design_controller", "DesignResult", "design_pd", "design_hinf", "design_h2", "max_rho",
    "RhoSearch", "MixedSensitivityWeights", "alpha3_for", "bandwidth", "BandwidthResult",
    "pd_bandwidth", "pd_closed_loop", "hinf_exists", "ExistenceTest", "remove_pole_factor",
    "minimal_realization", "hankel_singular_values", "weighted_hinf_norm", "weighted_response",
    "h2_norm_strictly_proper", "closed_loop_max_real", "scale_controller",
    "DEFAULT_DELTA_FACTOR", "DEFAULT_BACKOFF", "DEFAULT_W2_REL", "DEFAULT_EPS_REL", "H2_GAMMA",
    "NORM_TOL",
]
