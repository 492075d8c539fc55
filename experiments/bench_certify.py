"""Benchmark of the certification routes (analytic margin in ms, LMI certificate in
seconds, whole stability table under a minute on 2 cores).

Usage: python experiments/bench_certify.py [--repeat N] [--skip-table] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time

from rtverify.certify import (kappa_range, kappa_rate_bound, lag_margin, make_controller,
                              robust_stability_lmi)
from rtverify.certify._table import stability_table


def _time(fn, repeat):
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=20)
    ap.add_argument("--skip-table", action="store_true")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    if args.repeat < 1:
        print("error: argument --repeat must be >= 1", file=sys.stderr)
        return 2
    k0, k1 = kappa_range()
    rate = kappa_rate_bound()
    out = {}
    # warm-up (imports, sympy, designs)
    for kind in ("pd", "hinf", "h2"):
        c = make_controller(kind, 400.0)
        lag_margin(c, k0)
        robust_stability_lmi(c, (1 / 800, 1 / 400), (k0, k1), kappa_rate_1_s3=rate)
    for kind in ("pd", "hinf", "h2"):
        c = make_controller(kind, 400.0)
        out[f"margin_float_ms_{kind}"] = 1e3 * _time(lambda: lag_margin(c, k0, certify=False),
                                                    args.repeat)
        out[f"margin_certified_ms_{kind}"] = 1e3 * _time(lambda: lag_margin(c, k0), args.repeat)
        out[f"lmi_certificate_s_{kind}"] = _time(
            lambda: robust_stability_lmi(c, (1 / 800, 1 / 400), (k0, k1), kappa_rate_1_s3=rate),
            max(1, args.repeat // 5))
    if not args.skip_table:
        t = time.perf_counter()
        _, timing = stability_table(workers=2)
        out["table_s"] = time.perf_counter() - t
        out.update({f"table_{k}": v for k, v in timing.items()})
    if args.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            print(f"{k:32s} {v:10.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
