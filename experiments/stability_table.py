"""Stability table and the δ evidence (paper Sec. 6.1: "for ω0 > 800 rad/s no
RMS results", τ_m = 1/400 s).

Table 1: for PD (δ = 10³ ω0), H∞ and H2 (paper weights) at τ_m ∈ {1/800, 1/600, 1/400,
1/300, 1/200} s, the largest stable ω0 by four routes — analytic (exact crossings, worst frozen
configuration), LMI (parameter-dependent Lyapunov over [min(1/800, τ_m), τ_m] and the
rate-bounded configuration variation), Floquet (periodic orbit of the nonlinear evaluation
model) and simulation (2 s, instability criterion of ``simulated_instability``) — plus the
analytic limit without lag on the −Jᵀ F_e compensation, and the certified τ_max at ω0 = 400.

Table 2: the δ readings of the PD at τ_m = 1/400 s: τ_max at ω0 = 400 and 800, the analytic
and Floquet ω0 limits.

Usage: python experiments/stability_table.py [--out DIR] [--data FILE] [--workers N]
[--no-simulation] [--timing FILE]

``--data docs/data/stability_table.json`` writes the results file from which the README's and
docs/certify.md's tables are generated (``python experiments/update_docs.py``); it records the
code version of the modules that compute it, so the docs test notices a file from older code.
``--timing docs/data/stability_table_timing.json`` records the wall time of each stage, the CPU
time of the processes and the load average (docs/certify.md §8).
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import resource
import sys
import tempfile
import time

from lmi.bisection import bisect_boundary
from rtverify.certify import (certify_margin, kappa_range, omega0_limit_analytic,
                              pd_omega0_limit_closed_form)
from rtverify.certify._table import floquet_limits_batched, stability_table

#: The modules that compute the tables; their code version is recorded in the --timing and
#: --data files, so the docs test fails when stability_table.csv / delta.csv are from older
#: code.
MODULES = ("rtverify.certify._table", "rtverify.certify")


def _fmt(x, nd=0):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "—" if x is None or math.isnan(x) else "∞"
    return f"{x:.{nd}f}"


def _write_csv_atomic(path: str, header: list[str], rows: list[list]) -> None:
    d = os.path.dirname(os.path.abspath(path))
    os.makedirs(d, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=".csv", dir=d)
    try:
        with os.fdopen(fd, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(header)
            w.writerows(rows)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def delta_study(tau_m_s: float = 1 / 400):
    """PD δ readings at τ_m: margins and limits (analytic + Floquet)."""
    readings = [("literal 10³ rad/s", 1e3), ("3·10³ rad/s", 3e3), ("10⁴ rad/s", 1e4),
                ("10⁵ rad/s", 1e5), ("10³·ω0", None), ("10⁶ rad/s", 1e6), ("ideal (∞)", math.inf)]
    rows = []
    an = []
    for name, d in readings:
        m400 = certify_margin("pd", 400.0, d)
        m800 = certify_margin("pd", 800.0, d)
        a = omega0_limit_analytic("pd", tau_m_s, d, rel_tol=1e-5)
        an.append(a)
        rows.append([name, d, m400.tau_max_s, m400.certified, m800.tau_max_s, a])
    fl = floquet_limits_batched([{"kind": "pd", "tau_m_s": tau_m_s, "delta_rad_s": d,
                                  "bracket": (0.5 * a, 1.3 * a)} for (_, d), a in zip(readings, an)])
    for r, f in zip(rows, fl):
        r.append(f)
    # smallest δ with the worst frozen configuration stable at ω0 = 800 (bisection in log δ)
    k0, _ = kappa_range()
    # pred: log10 δ still too small (unstable); the boundary's upper end is the smallest good δ
    br = bisect_boundary(lambda x: not certify_margin("pd", 800.0, 10**x,
                                                      certify=False).tau_max_s > tau_m_s,
                         3.0, 7.0, max_iter=40)
    return rows, 10**br.hi, pd_omega0_limit_closed_form(tau_m_s, k0)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None, help="directory for stability_table.csv, delta.csv")
    ap.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    ap.add_argument("--no-simulation", action="store_true", help="skip the simulated column")
    ap.add_argument("--no-delta", action="store_true", help="skip the δ table")
    ap.add_argument("--data", default=None, metavar="FILE",
                    help="write the results file (JSON) the docs' tables are generated from")
    ap.add_argument("--timing", default=None, metavar="FILE",
                    help="write the stage timings, CPU time and load average (JSON)")
    args = ap.parse_args(argv)
    if args.workers < 1:
        print("error: argument --workers must be >= 1", file=sys.stderr)
        return 2
    if args.data and (args.no_simulation or args.no_delta):
        print("error: argument --data: needs every column (drop --no-simulation/--no-delta)",
              file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    load_start = os.getloadavg()[0]
    rows, timing = stability_table(simulate=not args.no_simulation, workers=args.workers)
    head = ["controller", "tau_m_s", "omega0_max_analytic_rad_s", "omega0_max_lmi_rad_s",
            "omega0_max_floquet_rad_s", "omega0_max_simulated_rad_s",
            "omega0_max_no_lagged_compensation_rad_s", "tau_max_at_omega0_400_s",
            "tau_max_certified"]
    print("| controller | τ_m (s) | ω0 analytic | ω0 LMI | ω0 Floquet | ω0 simulated "
          "| ω0 w/o lagged comp. | τ_max @ ω0=400 (ms) |")
    print("|---|---|---:|---:|---:|---:|---:|---:|")
    data = []
    for r in rows:
        print(f"| {r.kind} | 1/{1 / r.tau_m_s:.0f} | {_fmt(r.omega0_max_analytic_rad_s)} | "
              f"{_fmt(r.omega0_max_lmi_rad_s)} | {_fmt(r.omega0_max_floquet_rad_s)} | "
              f"{_fmt(r.omega0_max_simulated_rad_s)} | "
              f"{_fmt(r.omega0_max_no_lagged_compensation_rad_s)} | "
              f"{_fmt(1e3 * r.tau_max_at_400_s, 3)}{'' if r.tau_max_at_400_certified else ' (nc)'} |")
        data.append([r.kind, r.tau_m_s, r.omega0_max_analytic_rad_s, r.omega0_max_lmi_rad_s,
                     r.omega0_max_floquet_rad_s, r.omega0_max_simulated_rad_s,
                     r.omega0_max_no_lagged_compensation_rad_s, r.tau_max_at_400_s,
                     r.tau_max_at_400_certified])
    print(f"\n(ω0 in rad/s; table {timing['total_s']:.1f} s wall, stages "
          + ", ".join(f"{k}={v:.1f}" for k, v in timing.items() if k != "total_s") + ")")
    if args.out:
        _write_csv_atomic(os.path.join(args.out, "stability_table.csv"), head, data)
    payload = {"rows": [dict(zip(head, r)) for r in data], "timing_s": timing}
    if not args.no_delta:
        drows, dmin, ideal = delta_study()
        payload["delta"] = {"rows": [dict(zip(["reading", "delta_rad_s", "tau_max_at_400_s",
                                               "certified_400", "tau_max_at_800_s",
                                               "omega0_max_analytic_rad_s",
                                               "omega0_max_floquet_rad_s"], r)) for r in drows],
                            "delta_min_for_800_rad_s": dmin,
                            "ideal_pd_closed_form_rad_s": ideal}
        print("\nPD δ readings at τ_m = 1/400 s (worst frozen configuration, m_n = 25 kg):\n")
        print("| δ reading | τ_max @ ω0=400 (ms) | τ_max @ ω0=800 (ms) | ω0 analytic | ω0 Floquet |")
        print("|---|---:|---:|---:|---:|")
        for name, d, t4, c4, t8, a, f in drows:
            print(f"| {name} | {_fmt(1e3 * t4, 3)} | {_fmt(1e3 * t8, 3)} | {_fmt(a)} | {_fmt(f)} |")
        print(f"\nsmallest δ with ω0 = 800 stable at the worst frozen configuration: {dmin:.4g} rad/s;"
              f" ideal-PD closed form 1/τ + √(1/τ² + κ_min) = {ideal:.1f} rad/s;"
              " without lag on the compensation: 2/τ_m = 800 rad/s")
        if args.out:
            _write_csv_atomic(os.path.join(args.out, "delta.csv"),
                              ["reading", "delta_rad_s", "tau_max_at_400_s", "certified_400",
                               "tau_max_at_800_s", "omega0_max_analytic_rad_s",
                               "omega0_max_floquet_rad_s"], drows)
    if args.data:
        from rtverify.report._docs import write_results_file
        path = write_results_file(args.data, payload, script="experiments/stability_table.py",
                                  modules=MODULES)
        print(f"results file: {path}", file=sys.stderr)
    total = time.perf_counter() - t0
    print(f"\ntotal wall time {total:.1f} s", file=sys.stderr)
    if args.timing:
        from rtverify.report._docs import write_results_file
        cpu = sum(getattr(resource.getrusage(w), f) for w in (resource.RUSAGE_SELF,
                                                             resource.RUSAGE_CHILDREN)
                  for f in ("ru_utime", "ru_stime"))
        write_results_file(args.timing, {
            "cores": os.cpu_count(), "workers": args.workers, "load_avg_1min_start": load_start,
            "load_avg_1min_end": os.getloadavg()[0], "table_wall_s": timing["total_s"],
            "stages_s": {k: v for k, v in timing.items() if k != "total_s"},
            "script_wall_s": total, "script_cpu_s": cpu},
            script="experiments/stability_table.py --out docs/data --timing "
                   "docs/data/stability_table_timing.json", modules=MODULES)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
