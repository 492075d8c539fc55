"""The certified attempt to refute the paper's conclusion (paper Sec. 6: H2/H∞ give no
advantage over PD), with a candidate registry users can extend.

Criterion (fixed before any number was computed)
------------------------------------------------
A design *qualifies* iff, for every τ_m ∈ [τ_lo, τ_hi] = [1/800, 1/200] s and every
configuration along the circle,

1. **analytic**: every frozen (τ_m, κ') of the box [τ_lo, τ_hi] × [κ_min, κ_max] is proved
   Hurwitz in exact arithmetic (``frozen_box_certificate``: edge theorem, resultant/Sturm
   counts, Routh arrays); τ_max (``margin_over_kappa``) is reported alongside;
2. **LMI**: the parameter-dependent Lyapunov certificate over θ = 1/τ_m ∈ [200, 800] 1/s and
   κ' ∈ [κ_min, κ_max] with the actual rate bound (the Lyapunov route of ``certify_loop``,
   ``lmi.box_parameter_stability``) holds in exact rational arithmetic (optionally,
   ``lyapunov_hints``, neighbouring members in chains that precondition each other: cost
   only);
3. **simulation**: the nonlinear evaluation model is simulated on a τ_m grid including both
   end points, every run is stable with contact kept, and the RMS values are converged in
   the step size (the same runs at half the step agree to ``CONVERGENCE_RTOL``) — a number
   the simulator cannot resolve is not a recomputed number.

Qualified designs are ranked by the **worst-case RMS normal force error** over the τ_m grid
(recomputed from the per-τ simulation rows; ties broken by name), with the worst-case RMS
tangential position error, τ_max and the controller order alongside. Per candidate family the
best qualified member represents it; the **baseline** is the best qualified member of the
paper's PD family (k_p = ω0², k_d = 2 ω0, best over ω0 and δ). The verdict compares the best
H∞/H2 design (the paper's claim is about those) and the best design overall against it; a
design "beats" the baseline when its worst-case RMS force error is lower by more than
``BEAT_RTOL``. A secondary ranking restricts every design to the closed-loop bandwidth of the
baseline (``closed_loop_bandwidth``), the question "at equal bandwidth, does loop shaping help?".

Everything is cached (content-addressed rows under ``out_dir/cache``): designs by candidate,
design-function source and parameters; certificates and simulation rows by the controller's
matrices, τ_m and the options; keys include ``code_salt()`` (model, closed loop, simulation,
design incl. the candidates) and the certify sources, so changing that code invalidates them.

Public API
----------
run_refutation, Refutation
    The study (stages: disturbance, designs, certificates, simulations, convergence, ranking).
qualify_and_rank, verdict, TAU_GRID_S, BEAT_RTOL, CONVERGENCE_RTOL
    The criterion, a pure function of recomputed rows.
Candidate, register_candidate, unregister_candidate, get_candidate, candidate_names, registry
    The candidate registry (designs may return a ForceController, a design result, a
    ``control.StateSpace`` / ``TransferFunction`` or ``(A, B, C, D)``).
Member, controller_key
    One evaluated design; the content address of a controller.
run_realistic, RealisticRefutation, load_realistic_config, parse_realistic_config
    The realistic scenario (true stiffness range, sampled-data control, sensor noise, drive
    limits; ``experiments/configs/realistic.toml``), ranked on force error and noise
    amplification at each sampling period, with the verdicts' sensitivity by condition.
evaluate_members, pareto_front, slice_verdict, verdict_flips
    Its criterion, pure functions of recomputed rows.

Writing the tables, the LaTeX section and the figure is :func:`rtverify.report.write_refutation`;
:func:`rtverify.pipeline.refute` runs and writes.
"""

from rtverify.refute._config import (RealisticConfig, load_realistic_config,
                                     parse_realistic_config)
from rtverify.refute._criterion import (BEAT_RTOL, CONVERGENCE_RTOL, TAU_GRID_S,
                                        qualify_and_rank, verdict)
from rtverify.refute._realistic import (RealisticRefutation, evaluate_members, pareto_front,
                                        run_realistic, slice_verdict, verdict_flips)
from rtverify.refute._run import Member, Refutation, controller_key, run_refutation
from rtverify.refute.candidates import (Candidate, as_force_controller, candidate_names,
                                        get_candidate, register_candidate, registry,
                                        unregister_candidate)

__all__ = [
    "run_refutation", "Refutation", "qualify_and_rank", "verdict", "TAU_GRID_S", "BEAT_RTOL",
    "CONVERGENCE_RTOL", "Candidate", "register_candidate", "unregister_candidate",
    "get_candidate", "candidate_names", "registry", "as_force_controller", "Member",
    "controller_key", "run_realistic", "RealisticRefutation", "RealisticConfig",
    "load_realistic_config", "parse_realistic_config", "evaluate_members", "pareto_front",
    "slice_verdict", "verdict_flips",
]
