"""Largest certified sample period T_s of the paper's PD / H-inf / H2 designs (sampled-data loop).

For each design at omega0 and each discretisation (Tustin prewarped at omega0, exact ZOH) and
computation delay d, a geometric bisection on "the sampled-data certificate is certified
over tau_m x all configurations" (rtverify.certify.largest_certified_sample_period). Each row
also carries the upper bracket end's status and witness (an eigenvalue of the sampled loop of
one member proved outside the unit disk) and the float limit of the member survey.

Usage: python experiments/sampled_limits.py [--omega0 400] [--tau-range 0.00125 0.0025]
       [--rtol 0.02] [--out docs/data/sampled_limits.json]
"""

from __future__ import annotations

import argparse
import json
import sys
import time

from rtverify._io import atomic_write_text
from rtverify.certify import frozen_box_certificate, kappa_range, make_controller
from rtverify.certify import largest_certified_sample_period

CASES = (("tustin", 0), ("zoh", 0), ("tustin", 1))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--omega0", type=float, default=400.0)
    ap.add_argument("--tau-range", nargs=2, type=float, default=(1 / 800, 1 / 400))
    ap.add_argument("--rtol", type=float, default=0.02)
    ap.add_argument("--kinds", nargs="+", default=["pd", "hinf", "h2"])
    ap.add_argument("--out", default=None, help="JSON results file")
    args = ap.parse_args(argv)
    tau = tuple(args.tau_range)
    if not 0 < tau[0] <= tau[1]:
        print("error: argument --tau-range: need 0 < LO <= HI", file=sys.stderr)
        return 2
    kap = kappa_range()
    rows = []
    t_all = time.perf_counter()
    for kind in args.kinds:
        K = make_controller(kind, args.omega0)
        cont = frozen_box_certificate(K, tau, kap).status
        for method, d in CASES:
            wp = args.omega0 if method == "tustin" else None
            lim = largest_certified_sample_period(K, tau, delay_samples=d, discretisation=method,
                                                  prewarp_rad_s=wp, rtol=args.rtol)
            row = {"kind": kind, "order": K.order, "omega0_rad_s": args.omega0,
                   "continuous_frozen": cont, "discretisation": method,
                   "prewarp_rad_s": wp, "delay_samples": d, **lim.as_dict()}
            rows.append(row)
            print(f"{kind:5s} {method:6s} d={d}: largest certified T_s = "
                  f"{lim.sample_period_s * 1e3:.4g} ms (1/T_s = {1 / lim.sample_period_s:.0f} Hz)"
                  f", above: {lim.status_above}, float limit "
                  f"{lim.float_limit_s * 1e3:.4g} ms ({lim.wall_s:.0f} s)", flush=True)
    out = {"tau_m_range_s": list(tau), "kappa_range_1_s2": list(kap), "rtol": args.rtol,
           "rows": rows, "wall_s": time.perf_counter() - t_all}
    print(f"total {out['wall_s']:.0f} s")
    if args.out:
        atomic_write_text(args.out, json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
