"""Benchmark of the certification routes: analytic margin (ms), the rate-bounded Lyapunov
certificate (Clarabel route, s), the decided answer on the hardest (multi-time-scale) members
by each route next to the earlier route, the refutation's cold wall time, and the stability
table on 2 cores.

Routes timed on the hardest members (the refutation's H∞/H2 designs, modes 1e-6 … 1e5 rad/s):

``earlier``
    ``certify_loop`` as in the previous release: Clarabel, then SDPA-GMP with the solver's
    default thread count (all cores), congruence, re-solve.
``cold``
    ``certify_loop`` now, without a neighbour: the same route, SDPA-GMP on one thread.
``hinted``
    ``certify_loop(hints=[...])`` with the preconditioner of a neighbouring member's
    certificate (same design at a neighbouring parameter), Clarabel only if it certifies —
    what the refutation does along each chain of neighbours with ``lyapunov_hints=True``
    (timed next to the default run).

Every certificate counts only after the exact re-check, in every route.

Usage: python experiments/bench_certify.py [--repeat N] [--skip-table] [--skip-hard]
       [--skip-refute] [--jobs N] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time

from rtverify.certify import (certify_loop, kappa_range, kappa_rate_bound, lag_margin,
                              make_controller)
from rtverify.certify._decide import _lyapunov_certificate
from rtverify.certify._table import stability_table

#: Earlier measurements of the refutation's cold run (s) quoted next to this run's.
EARLIER_REFUTE_COLD_S = {"2 idle cores, previous release": 237.0,
                         "2 cores, before the multi-time-scale certificates": "128-200"}


def _time(fn, repeat):
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def _load():
    try:
        return list(os.getloadavg())
    except OSError:                    # pragma: no cover - not on every platform
        return None


def _hard_members():
    """(name, member, neighbour) controllers: the hardest refutation members."""
    from rtverify.refute.candidates import (as_force_controller, design_h2_lag_cover,
                                            design_hinf_lag_cover, design_hinf_nominal_lag)

    def fc(d, name):
        return as_force_controller(d, name)
    return [("hinf_lag_cover", fc(design_hinf_lag_cover(400.0, m1=2), "a"),
             fc(design_hinf_lag_cover(300.0, m1=2), "a_nb")),
            ("hinf_nominal_lag", fc(design_hinf_nominal_lag(400.0, tau_design_s=1 / 200), "b"),
             fc(design_hinf_nominal_lag(300.0, tau_design_s=1 / 200), "b_nb")),
            ("h2_lag_cover", fc(design_h2_lag_cover(400.0, rho=0.3), "c"),
             fc(design_h2_lag_cover(300.0, rho=0.3), "c_nb"))]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=20)
    ap.add_argument("--skip-table", action="store_true")
    ap.add_argument("--skip-hard", action="store_true",
                    help="skip the multi-time-scale refutation members (minutes)")
    ap.add_argument("--skip-refute", action="store_true",
                    help="skip the cold refutation run (minutes)")
    ap.add_argument("--jobs", type=int, default=2, help="workers of the refutation run")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    if args.repeat < 1:
        print("error: argument --repeat must be >= 1", file=sys.stderr)
        return 2
    if args.jobs < 1:
        print("error: argument --jobs must be >= 1", file=sys.stderr)
        return 2
    k0, k1 = kappa_range()
    rate = kappa_rate_bound()
    out = {"nproc": os.cpu_count(), "load_average_start": _load()}

    def lmi(c):
        return _lyapunov_certificate(c, (1 / 800, 1 / 400), (k0, k1), rate, 1.0e6, False)

    # warm-up (imports, sympy, designs)
    for kind in ("pd", "hinf", "h2"):
        c = make_controller(kind, 400.0)
        lag_margin(c, k0)
        lmi(c)
    for kind in ("pd", "hinf", "h2"):
        c = make_controller(kind, 400.0)
        out[f"margin_float_ms_{kind}"] = 1e3 * _time(lambda: lag_margin(c, k0, certify=False),
                                                    args.repeat)
        out[f"margin_certified_ms_{kind}"] = 1e3 * _time(lambda: lag_margin(c, k0), args.repeat)
        out[f"lmi_clarabel_s_{kind}"] = _time(lambda: lmi(c), max(1, args.repeat // 5))
    if not args.skip_hard:
        from rtverify.certify import _decide

        for name, c, nb in _hard_members():
            saved = _decide._SDPA_OPTIONS
            try:
                # the earlier route: SDPA's default thread count (all cores); an empty dict
                # would disable the multiprecision step
                _decide._SDPA_OPTIONS = {"numThreads": os.cpu_count() or 1}
                t = time.perf_counter()
                old = certify_loop(c)
                out[f"earlier_s_{name}"] = time.perf_counter() - t
            finally:
                _decide._SDPA_OPTIONS = saved
            out[f"earlier_status_{name}"] = old.status
            t = time.perf_counter()
            cold = certify_loop(c)
            out[f"cold_s_{name}"] = time.perf_counter() - t
            out[f"cold_status_{name}"] = cold.status
            seed = certify_loop(nb)
            t = time.perf_counter()
            hinted = certify_loop(c, hints=[seed.preconditioner]
                                  if seed.preconditioner is not None else [])
            out[f"hinted_s_{name}"] = time.perf_counter() - t
            out[f"hinted_status_{name}"] = hinted.status
            out[f"hinted_route_{name}"] = hinted.routes["lmi_rate"].get("route")
    if not args.skip_refute:
        from rtverify.pipeline import refute

        for label, hints in (("", False), ("_hints", True)):
            out[f"load_average_before_refute{label}"] = _load()
            with tempfile.TemporaryDirectory() as d:
                t = time.perf_counter()
                s = refute(d, jobs=args.jobs, progress=False, write=False,
                           lyapunov_hints=hints)
                out[f"refute_cold_s{label}"] = time.perf_counter() - t
            out[f"refute_stage_s{label}"] = {k: round(v, 1) for k, v in s["timings_s"].items()}
            out[f"refute_ranking{label}"] = [r["member_id"] for r in s["ranking"]]
        out["refute_same_ranking_with_hints"] = (out["refute_ranking"]
                                                 == out["refute_ranking_hints"])
        out["refute_jobs"] = args.jobs
        out["refute_earlier_cold_s"] = EARLIER_REFUTE_COLD_S
        out["load_average_after_refute"] = _load()
    if not args.skip_table:
        t = time.perf_counter()
        _, timing = stability_table(workers=2)
        out["table_s"] = time.perf_counter() - t
        out.update({f"table_{k}": v for k, v in timing.items()})
    out["load_average_end"] = _load()
    if args.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            print(f"{k:36s} {v:10.3f}" if isinstance(v, float) else f"{k:36s} {v}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
