"""Constants of the paper's weights (§4): the PD loop's bandwidth point and α3.

T = (2ω0 s + ω0²)/(s + ω0)² is the ideal PD loop (10); its bandwidth by the paper's second
definition, |T(jω_b)| = max|T|/√2, is computed numerically (``rtverify.design.pd_bandwidth``),
and α3 = α_b (1 + (ω_b/ω0)²)^(m3/2) (``alpha3_for``). The closed forms they are compared with
in the tests: ω_b/ω0 = √(2 + (3/2)√2), max|T| = 2/√3, α_b = √(2/3), α3 = √(2 + √2) (m3 = 1).

Usage: python experiments/design_constants.py [--data docs/data/design_constants.json]
"""

from __future__ import annotations

import argparse
import json
import os
import sys


def compute() -> dict:
    """The constants (dimensionless): ``omega_b_ratio``, ``peak``, ``alpha_b``,
    ``omega_b_ratio_first_definition`` (|T(jω_b)| = 1/√2), ``alpha3`` per m3, and ``pd_excess`` = 2/α3 for m3 = 1 (|T| ω/ω0 → 2 against |W3⁻¹| ω/ω0 → α3)."""
    import math

    from rtverify.design import bandwidth, pd_bandwidth, pd_closed_loop
    from rtverify.design._weights import alpha3_for

    r = pd_bandwidth(1.0)
    # the first definition: |T(jω_b)| = 1/√2 absolute
    r1 = bandwidth(pd_closed_loop(1.0), level=(1 / math.sqrt(2)) / r.peak)
    a3 = {str(m): alpha3_for(m) for m in (1, 2)}
    return {"omega_b_ratio": r.omega_b_rad_s, "peak": r.peak, "alpha_b": r.alpha_b,
            "omega_b_ratio_first_definition": r1.omega_b_rad_s,
            "alpha3": a3, "pd_excess": 2.0 / a3["1"], "h2": h2_comparison(),
            "loop": loop_constants()}


def loop_constants() -> dict:
    """The frozen normal loop along the circle (docs/certify.md §1): the range of
    κ = K_e/m_n (1/s²) and of the effective normal mass m_n (kg), and the ideal-PD limit
    1/τ + √(1/τ² + κ) (rad/s) at τ_m = 1/400 s at both ends."""
    from rtverify.certify import kappa_range, pd_omega0_limit_closed_form
    from rtverify.model import StudyParams

    k_e = StudyParams().environment.stiffness_N_per_m
    k0, k1 = kappa_range()
    return {"kappa_min": k0, "kappa_max": k1, "m_n_max_kg": k_e / k0, "m_n_min_kg": k_e / k1,
            "ideal_pd_limit_400_worst": pd_omega0_limit_closed_form(1 / 400, k0),
            "ideal_pd_limit_400_best": pd_omega0_limit_closed_form(1 / 400, k1)}


def h2_comparison() -> dict:
    """The paper's H2 controller (central H∞ at γ = 10³) against genuine H2 syntheses, at
    ω0 = 1 (the designs scale exactly): the largest relative difference of K(jω) over
    0.1–100 ω0 from the genuine H2 controller of the strictly proper part (D11 := 0), at
    γ = 10³ and 10²; the range of the difference of the genuine H2 design with W1 − W1(∞);
    that design's own cost, the γ = 10³ controller's cost of the same problem, and its
    bandwidth; the Hankel singular values and poles of the γ = 10³ controller."""
    import numpy as np

    from rtverify.design import design_h2
    from rtverify.design._reduce import hankel_singular_values
    from rtverify.design._verify import freqresp_siso

    a = design_h2(1.0)
    a2 = design_h2(1.0, gamma=1e2)
    b = design_h2(1.0, method="h2_d11_dropped")
    c = design_h2(1.0, method="h2_w1_strictly_proper")
    w = np.geomspace(0.1, 100.0, 241)
    ka, ka2, kb, kc = (freqresp_siso(x.controller, w) for x in (a, a2, b, c))
    dc = np.abs(kc / kb - 1)
    poles = np.sort(np.linalg.eigvals(np.asarray(a.controller.A, float)).real)
    return {"gamma_1e3_vs_d11_dropped": float(np.max(np.abs(ka / kb - 1))),
            "gamma_1e2_vs_d11_dropped": float(np.max(np.abs(ka2 / kb - 1))),
            "w1_strictly_proper_vs_d11_dropped": [float(dc.min()), float(dc.max())],
            "w1_strictly_proper_cost": float(c.achieved_norm),
            "gamma_1e3_cost_w1_strictly_proper": float(a.details["h2_w1_strictly_proper"]),
            "w1_strictly_proper_bandwidth_ratio": float(c.bandwidth_rad_s),
            "hankel_singular_values": [float(x) for x in hankel_singular_values(a.controller)],
            "poles_real": [float(x) for x in poles]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default=None, metavar="FILE", help="write the results file")
    args = ap.parse_args(argv)
    res = compute()
    print(json.dumps(res, indent=1))
    if args.data:
        sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        from rtverify.report._docs import write_results_file
        write_results_file(args.data, res, script="experiments/design_constants.py --data "
                           "docs/data/design_constants.json", modules=None)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
