"""Certified stability of the hybrid force loop against the drive lag (beyond the paper; see docs/certify.md).

Public API
----------
certify_margin, MarginResult
    Certified lag margin τ_max of a controller over every configuration (CLI ``certify``).
stability_limit, LimitResult
    Largest stable ω0 at a τ_m: analytic, LMI, Floquet and simulated (CLI ``limit``).
make_controller, DEFAULT_PD_DELTA_FACTOR, DEFAULT_PD_DELTA_RAD_S, KINDS
    Controllers by kind; the default PD tame-differentiator pole.
lag_margin, LagMargin, margin_over_kappa, pd_lag_margin_closed_form,
pd_omega0_limit_closed_form, loop_polynomials, controller_polynomials, routh_unstable_count
    Imaginary-axis crossings of A(τ) from the state space (Kronecker-sum pencil, polished on
    τ(jω)), exact Routh / Sturm certification in rational arithmetic.
lag_interval_certificate, interval_certificate_over_kappa, LagIntervalCertificate
    Exact proof of stability for every τ_m in [τ_a, τ_b] (no stability at τ = 0 needed).
omega0_limit_analytic, omega0_limit_lmi, omega0_limit_floquet, omega0_limit_simulated,
simulated_instability
    The individual routes to the ω0 limit (``omega0_limit_lmi``: bisection over ω0 with the
    rate-bounded Lyapunov route of ``certify_loop``, Clarabel, exact re-check).
certify_loop, LoopCertificate, preconditioner_of
    The decided answer over tau_m x all configurations: frozen edge theorem (exact) +
    rate-bounded Lyapunov LMI (lmi.box_parameter_stability, exact re-check); a certificate's
    preconditioner speeds up the certificates of neighbouring loops (``hints``).
frozen_box_certificate, triangle_margin_certificate
    Exact frozen certificates on the kappa continuum (edge theorem).
frozen_stiffness_certificate, margin_over_stiffness, StiffnessBoxCertificate,
kappa_range_at_stiffness, hull_hurwitz
    Uncertain environment stiffness: exact frozen certificates and lag margins over
    tau_m x K_e x configuration (the law keeps the nominal K_e; vertex-hull edge test).
sampled_certificate, SampledCertificate, largest_certified_sample_period, SampleLimit,
discretise_controller, DiscreteController, sampled_loop_matrix
    Sampled-data (digital) force controller at period T_s with ZOH and a computation delay:
    exact discretisation of plant + drive lag enclosed in ball arithmetic, discrete
    Lyapunov certificates over tau_m x configuration (lmi.discrete).
load_controller_file
    Bring your own controller: a JSON file {"A","B","C","D"} (validated).
floquet_multipliers, FloquetResult, reference_orbit
    Monodromy of the periodic steady state of the nonlinear evaluation model.
FrozenConfiguration, frozen_configuration, trajectory_configurations, kappa_range,
kappa_rate_bound, frozen_loop_matrix, normal_axis_matrix, normal_axis_affine,
closed_loop_rhs, ControllerBatch, held_reference_params, held_equilibrium, fd_jacobian,
task_coordinates_transform, static_response_transform
    Linear loop models from the evaluation model and the nonlinear vector field they are
    tested against.
"""

from rtverify.certify._linear import (ControllerBatch, FrozenConfiguration, closed_loop_rhs,
                                      fd_jacobian, frozen_configuration, frozen_loop_matrix,
                                      held_equilibrium, held_reference_params, kappa_range,
                                      kappa_rate_bound, normal_axis_affine, normal_axis_matrix,
                                      static_response_transform, task_coordinates_transform,
                                      trajectory_configurations)
from rtverify.certify._margin import (LagIntervalCertificate, LagMargin, controller_polynomials,
                                      interval_certificate_over_kappa, lag_interval_certificate,
                                      lag_margin,
                                      loop_polynomials, margin_over_kappa,
                                      pd_lag_margin_closed_form, pd_omega0_limit_closed_form,
                                      routh_unstable_count)
from rtverify.certify._edge import FrozenBoxCertificate, frozen_box_certificate, triangle_margin_certificate
from rtverify.certify._stiffness import (StiffnessBoxCertificate, frozen_stiffness_certificate,
                                         hull_hurwitz, kappa_range_at_stiffness,
                                         margin_over_stiffness)
from rtverify.certify._sampled import (DiscreteController, SampledCertificate, SampleLimit,
                                       discretise_controller, largest_certified_sample_period,
                                       sampled_certificate, sampled_loop_matrix)
from rtverify.certify._decide import (DEFAULT_TAU_RANGE_S, LoopCertificate, certify_loop,
                                      modal_preconditioner, preconditioner_of)
from rtverify.certify._coerce import load_controller_file
from rtverify.certify._floquet import FloquetResult, floquet_multipliers, reference_orbit
from rtverify.certify._api import (DEFAULT_PD_DELTA_FACTOR, DEFAULT_PD_DELTA_RAD_S, KINDS, LimitResult, MarginResult,
                                   certify_margin, make_controller, omega0_limit_analytic,
                                   omega0_limit_floquet, omega0_limit_lmi,
                                   omega0_limit_simulated, simulated_instability,
                                   stability_limit)

__all__ = [
    "certify_loop", "LoopCertificate", "DEFAULT_TAU_RANGE_S", "preconditioner_of", "frozen_box_certificate",
    "modal_preconditioner",
    "FrozenBoxCertificate", "triangle_margin_certificate", "load_controller_file",
    "frozen_stiffness_certificate", "margin_over_stiffness", "StiffnessBoxCertificate",
    "kappa_range_at_stiffness", "hull_hurwitz",
    "sampled_certificate", "SampledCertificate", "largest_certified_sample_period",
    "SampleLimit", "discretise_controller", "DiscreteController", "sampled_loop_matrix",
    "certify_margin", "MarginResult", "stability_limit", "LimitResult", "make_controller",
    "DEFAULT_PD_DELTA_FACTOR", "DEFAULT_PD_DELTA_RAD_S", "KINDS",
    "lag_margin", "LagMargin", "margin_over_kappa", "pd_lag_margin_closed_form",
    "pd_omega0_limit_closed_form", "loop_polynomials", "controller_polynomials",
    "routh_unstable_count", "LagIntervalCertificate", "lag_interval_certificate",
    "interval_certificate_over_kappa",
    "omega0_limit_analytic", "omega0_limit_lmi", "omega0_limit_floquet",
    "omega0_limit_simulated", "simulated_instability",
    "floquet_multipliers", "FloquetResult", "reference_orbit",
    "FrozenConfiguration", "frozen_configuration", "trajectory_configurations", "kappa_range",
    "kappa_rate_bound", "frozen_loop_matrix", "normal_axis_matrix", "normal_axis_affine",
    "closed_loop_rhs", "ControllerBatch", "held_reference_params", "held_equilibrium",
    "fd_jacobian", "task_coordinates_transform", "static_response_transform",
]
