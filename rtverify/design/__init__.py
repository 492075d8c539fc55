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
design_summary, stored_force_controller
    The default designs from an on-disk store (unit design rescaled; no synthesis on a hit).
DEFAULT_DELTA_FACTOR, DEFAULT_BACKOFF, DEFAULT_W2_REL, DEFAULT_EPS_REL, H2_GAMMA, NORM_TOL
    Defaults (one place each).

Sign convention: the controller maps the normal force error e_F (N) to v (N/s²) with
ë_F = −v for the design model, so it is the ordinary negative-feedback controller K of
G = 1/s² (PD: K = k_p + k_d δ s/(s + δ)).
"""

import importlib

# Public names by submodule, imported on first use (PEP 562): the design modules need
# python-control and slycot, which a command that only loads a stored design should not pay for.
_EXPORTS = {
    "_bandwidth": ("BandwidthResult", "bandwidth", "pd_bandwidth", "pd_closed_loop"),
    "_design": ("DEFAULT_BACKOFF", "DEFAULT_DELTA_FACTOR", "H2_GAMMA", "NORM_TOL",
                "DesignResult", "RhoSearch", "design_controller", "design_h2", "design_hinf",
                "design_pd", "max_rho", "scale_controller"),
    "_reduce": ("hankel_singular_values", "minimal_realization", "remove_pole_factor"),
    "_riccati": ("ExistenceTest", "hinf_exists"),
    "_verify": ("closed_loop_max_real", "h2_norm_strictly_proper", "weighted_hinf_norm",
                "weighted_response"),
    "_weights": ("DEFAULT_EPS_REL", "DEFAULT_W2_REL", "MixedSensitivityWeights", "alpha3_for"),
    "_store": ("design_summary", "stored_force_controller"),
}
_WHERE = {name: mod for mod, names in _EXPORTS.items() for name in names}


def __getattr__(name):
    mod = _WHERE.get(name)
    if mod is None:
        raise AttributeError(f"module 'rtverify.design' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"rtverify.design.{mod}"), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_WHERE))


__all__ = [
    "design_controller", "DesignResult", "design_pd", "design_hinf", "design_h2", "max_rho",
    "RhoSearch", "MixedSensitivityWeights", "alpha3_for", "bandwidth", "BandwidthResult",
    "pd_bandwidth", "pd_closed_loop", "hinf_exists", "ExistenceTest", "remove_pole_factor",
    "minimal_realization", "hankel_singular_values", "weighted_hinf_norm", "weighted_response",
    "h2_norm_strictly_proper", "closed_loop_max_real", "scale_controller",
    "DEFAULT_DELTA_FACTOR", "DEFAULT_BACKOFF", "DEFAULT_W2_REL", "DEFAULT_EPS_REL", "H2_GAMMA",
    "NORM_TOL", "design_summary", "stored_force_controller",
]
