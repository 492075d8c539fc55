"""Lag margins and frozen certificates of the paper's designs under an uncertain stiffness K_e.

For PD / H-inf / H2 at omega0: the certified frozen lag margin over every configuration at
the nominal K_e and over a K_e range (the law keeps dividing by the nominal 1e6 N/m;
rtverify.certify.margin_over_stiffness), and the exact frozen certificate over
tau_m x K_e x configuration (rtverify.certify.frozen_stiffness_certificate).

Usage: python experiments/stiffness_margins.py [--omega0 400] [--stiffness-range 3e5 3e6]
       [--tau-range 0.00125 0.0025] [--out docs/data/stiffness_margins.json]
"""

from __future__ import annotations

import argparse
import json
import sys
import time

from rtverify._io import atomic_write_text
from rtverify.certify import (frozen_stiffness_certificate, make_controller,
                              margin_over_stiffness)

NOMINAL = 1.0e6


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--omega0", type=float, default=400.0)
    ap.add_argument("--stiffness-range", nargs=2, type=float, default=(3e5, 3e6))
    ap.add_argument("--tau-range", nargs=2, type=float, default=(1 / 800, 1 / 400))
    ap.add_argument("--kinds", nargs="+", default=["pd", "hinf", "h2"])
    ap.add_argument("--out", default=None, help="JSON results file")
    args = ap.parse_args(argv)
    srange, tau = tuple(args.stiffness_range), tuple(args.tau_range)
    if not (0 < srange[0] <= srange[1] and 0 < tau[0] <= tau[1]):
        print("error: need 0 < LO <= HI for --stiffness-range and --tau-range", file=sys.stderr)
        return 2
    rows = []
    for kind in args.kinds:
        t0 = time.perf_counter()
        K = make_controller(kind, args.omega0)
        nom, _, _ = margin_over_stiffness(K, (NOMINAL, NOMINAL))
        rng, _, _ = margin_over_stiffness(K, srange)
        box_nom = frozen_stiffness_certificate(K, tau, (NOMINAL, NOMINAL))
        box = frozen_stiffness_certificate(K, tau, srange)
        rows.append({"kind": kind, "omega0_rad_s": args.omega0,
                     "tau_max_nominal_s": nom.tau_max_s, "status_nominal": nom.status,
                     "tau_max_range_s": rng.tau_max_s, "status_range": rng.status,
                     "worst_stiffness_N_per_m": rng.checks.get("stiffness_N_per_m"),
                     "box_nominal": box_nom.status, "box_range": box.status,
                     "box_range_witness": box.witness, "box_range_pieces": len(box.pieces),
                     "wall_s": time.perf_counter() - t0})
        r = rows[-1]
        print(f"{kind:5s} tau_max nominal {r['tau_max_nominal_s'] * 1e3:.4g} ms "
              f"({r['status_nominal']}), over K_e {r['tau_max_range_s'] * 1e3:.4g} ms "
              f"({r['status_range']}, worst K_e {r['worst_stiffness_N_per_m']:.3g} N/m); box "
              f"nominal {r['box_nominal']}, over K_e {r['box_range']} ({r['wall_s']:.0f} s)",
              flush=True)
    out = {"stiffness_range_N_per_m": list(srange), "nominal_stiffness_N_per_m": NOMINAL,
           "tau_m_range_s": list(tau), "rows": rows}
    if args.out:
        atomic_write_text(args.out, json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
