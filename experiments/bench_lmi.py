"""Benchmark: H∞ synthesis of the paper's mixed-sensitivity plant (paper §4, G = 1/s²).

Times, on one plant and in one run,

* ``lmi.synthesis.hinf_synthesis`` (this repository: elimination LMI for γ*, change-of-
  variables LMI for the controller — plain, or in balanced coordinates of the elimination
  solution when the plain one fails —, cvxpy + Clarabel), cold (problem construction
  included) and warm (compiled problems reused), and the amortised cost per solve of the
  bisection on the weight parameter ρ (``maximize_parameter``);
* python-control's ``hinfsyn`` (slycot ``sb10ad``, Riccati γ-iteration);
* dkpy's ``HinfSynLmi`` (change-of-variables LMI in cvxpy + Clarabel, its default settings),

and verifies every controller the same way: closed-loop eigenvalues and the H∞ norm of
``lft_lower(P, K)`` by the Hamiltonian routine.  The optimal γ from the Riccati existence
test (``lmi.riccati``) is printed as the reference.

Peers (dkpy, slycot) are in the ``bench`` extra.  Run: ``python experiments/bench_lmi.py``
(ε = w2 = 1e-2) and ``python experiments/bench_lmi.py --eps 1e-4 --w2 1e-4`` (the design
defaults); with ``--data docs/data/bench_lmi.json`` each run is recorded (under its ε, w2, with
the package versions, the load average and the CPU time) in the results file of the
benchmark tables of README.md and docs/lmi.md.
References: Gahinet & Apkarian (1994); Scherer, Gahinet & Chilali (1997); Doyle, Glover,
Khargonekar & Francis (1989).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import statistics
import sys
import time
import warnings

import control
import numpy as np
import scipy.optimize

from lmi.bisection import bisect_boundary
from lmi.norms import hinf_norm_hamiltonian, is_hurwitz
from lmi.plant import lft_lower, mixsyn_plant
from lmi.riccati import hinf_riccati_test, riccati_optimal_gamma
from lmi.synthesis import HinfWorkspace, hinf_synthesis, maximize_parameter


def bandwidth(omega0):
    """ω_b with |T(jω_b)| = max|T|/√2, T = (2ω0 s + ω0²)/(s² + 2ω0 s + ω0²)."""
    def mag(w):
        s = 1j * w
        return abs((2 * omega0 * s + omega0**2) / (s**2 + 2 * omega0 * s + omega0**2))
    res = scipy.optimize.minimize_scalar(lambda lw: -mag(math.exp(lw)),
                                         bounds=(math.log(omega0) - 3, math.log(omega0) + 3),
                                         method="bounded")
    wpk = math.exp(res.x)
    tmax = mag(wpk)
    wb = scipy.optimize.brentq(lambda w: mag(w) - tmax / math.sqrt(2), wpk, 100 * omega0)
    return wb, mag(wb)


def paper_plant(omega0, rho, *, eps, w2, m1=2, m3=1):
    """The paper's §4 weights; G = 1/(s - eps ω0)²; W2 = w2/ω0²."""
    s = control.tf("s")
    w1 = omega0 / (10.0 ** (3 + m1)) ** (1.0 / m1)
    W1 = rho * (omega0 / w1) ** m1 * (s / (2 * omega0) + 1) ** m1 / (s / w1 + 1) ** m1
    wb, ab = bandwidth(omega0)
    alpha3 = ab * (1 + (wb / omega0) ** 2) ** (m3 / 2)
    W3 = (s / omega0 + 1) ** m3 / alpha3
    e = eps * omega0
    G = control.tf([1.0], [1.0, -2 * e, e * e])
    return mixsyn_plant(G, W1, control.tf([w2 / omega0**2], [1]), W3, omega=omega0)


def textbook_plant():
    """python-control's mixed-sensitivity example shape (a well-conditioned second plant)."""
    s = control.tf("s")
    G = 200 / ((10 * s + 1) * (0.05 * s + 1) ** 2)
    W1 = (s / 2 + 1.5) / (s + 0.015) * 0.5
    return mixsyn_plant(G, W1, 0.1, None)


def verify(P, K):
    """(stable, closed-loop H∞ norm or None)."""
    CL = lft_lower(P, K, 1, 1)
    if not is_hurwitz(CL.A):
        return False, None
    return True, hinf_norm_hamiltonian(CL).value


def timed(fn, repeats):
    out, ts = None, []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return out, statistics.median(ts), min(ts)


def compare(gp, repeats):
    """Rows of (method, time per solve, γ, verified norm, ...) for one plant."""
    P = gp.P
    rows = []

    # this library, cold: every call builds and compiles its cvxpy problems
    res, t_med, t_min = timed(lambda: hinf_synthesis(gp), repeats)
    st, gcl = verify(P, res.controller)
    rows.append({"method": "lmi (this library), cold", "time_s": t_med, "gamma": res.gamma_lmi,
                 "gamma_opt": res.gamma_opt, "verified_norm": gcl, "stable": st,
                 "status": f"{res.status} ({res.info.get('route')} route)",
                 "order": res.controller.nstates})
    # warm: compiled problems reused (as in a bisection)
    ws = HinfWorkspace()
    hinf_synthesis(gp, workspace=ws)
    res, t_med, t_min = timed(lambda: hinf_synthesis(gp, workspace=ws), repeats)
    st, gcl = verify(P, res.controller)
    rows.append({"method": "lmi (this library), warm", "time_s": t_med, "gamma": res.gamma_lmi,
                 "gamma_opt": res.gamma_opt, "verified_norm": gcl, "stable": st,
                 "status": f"{res.status} ({res.info.get('route')} route)",
                 "order": res.controller.nstates})
    gamma_target = res.gamma_lmi

    # python-control hinfsyn (slycot sb10ad, Riccati)
    try:
        (K, CL, gam, _), t_med, t_min = timed(lambda: control.hinfsyn(P, 1, 1), repeats)
        st, gcl = verify(P, K)
        rows.append({"method": "python-control hinfsyn (slycot)", "time_s": t_med,
                     "gamma": float(gam), "gamma_opt": float(gam), "verified_norm": gcl,
                     "stable": st, "status": "reported", "order": K.nstates})
    except Exception as err:  # noqa: BLE001 - report any failure of the peer
        rows.append({"method": "python-control hinfsyn (slycot)", "error": str(err)[:200]})

    # dkpy LMI synthesis: its defaults (CLARABEL, tolerances 1e-9, automatic strictness)
    # and two looser LMI strictness settings (CLARABEL defaults) that sometimes succeed
    try:
        import dkpy
        configs = [("defaults", {}),
                   ("strictness 1e-6", dict(lmi_strictness=1e-6,
                                            solver_params=dict(solver="CLARABEL"))),
                   ("strictness 1e-4", dict(lmi_strictness=1e-4,
                                            solver_params=dict(solver="CLARABEL")))]
        for label, kw in configs:
            syn = dkpy.HinfSynLmi(**kw)
            (K, N, gam, info), t_med, t_min = timed(lambda: syn.synthesize(P, 1, 1), repeats)
            name = f"dkpy HinfSynLmi ({label})"
            if K is None:
                rows.append({"method": name, "time_s": t_med,
                             "error": "no controller (problem status not 'optimal')"})
                continue
            st, gcl = verify(P, K)
            rows.append({"method": name, "time_s": t_med, "gamma": float(gam),
                         "gamma_opt": float(gam), "verified_norm": gcl, "stable": st,
                         "status": "optimal", "order": K.nstates})
    except ImportError:
        rows.append({"method": "dkpy HinfSynLmi", "error": "dkpy not installed (bench extra)"})

    # slycot sb10fd at the same γ target as ours (a fixed-γ Riccati solve)
    try:
        import slycot
        n, m, p = P.nstates, P.ninputs, P.noutputs

        def fd():
            return slycot.sb10fd(n, m, p, 1, 1, gamma_target, np.array(P.A), np.array(P.B),
                                 np.array(P.C), np.array(P.D))
        (Ak, Bk, Ck, Dk, _), t_med, t_min = timed(fd, repeats)
        K = control.ss(Ak, Bk, Ck, Dk)
        st, gcl = verify(P, K)
        rows.append({"method": "slycot sb10fd at our γ", "time_s": t_med,
                     "gamma": gamma_target, "gamma_opt": None, "verified_norm": gcl,
                     "stable": st, "status": "reported", "order": K.nstates})
    except Exception as err:  # noqa: BLE001
        rows.append({"method": "slycot sb10fd at our γ", "error": str(err)[:200]})

    return rows


def print_rows(rows):
    print(f"{'method':36s} {'time/solve':>11s} {'gamma':>10s} {'verified':>10s} "
          f"{'stable':>6s} {'order':>5s}  status")
    for r in rows:
        if "error" in r:
            t = f"{1e3 * r['time_s']:9.1f}ms " if "time_s" in r else ""
            print(f"{r['method']:36s} {t}error: {r['error']}")
            continue
        vn = "-" if r["verified_norm"] is None else f"{r['verified_norm']:.6f}"
        print(f"{r['method']:36s} {1e3 * r['time_s']:9.1f}ms {r['gamma']:10.6f} {vn:>10s} "
              f"{str(r['stable']):>6s} {r['order']:5d}  {r['status']}")


def _record(args, summary, load0):
    """Add this run to the results file ``args.data`` under ``eps=…,w2=…``."""
    from importlib.metadata import PackageNotFoundError, version

    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    from rtverify.report._docs import load_results_file, write_results_file

    def ver(name):
        try:
            return version(name)
        except PackageNotFoundError:
            return None
    r = resource.getrusage(resource.RUSAGE_SELF)
    runs = load_results_file(args.data) if os.path.exists(args.data) else {}
    runs[f"eps={args.eps:g},w2={args.w2:g}"] = dict(
        summary, repeats=args.repeats, cores=os.cpu_count(), load_avg_1min_start=load0,
        load_avg_1min_end=os.getloadavg()[0], cpu_s=r.ru_utime + r.ru_stime,
        versions={k: ver(k) for k in ("dkpy", "control", "slycot", "cvxpy", "clarabel")})
    write_results_file(args.data, runs, script="experiments/bench_lmi.py --repeats 7 --data "
                       "docs/data/bench_lmi.json (and with --eps 1e-4 --w2 1e-4)", modules=None)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--omega0", type=float, default=400.0)
    ap.add_argument("--rho", type=float, default=0.6, help="weight parameter of W1")
    ap.add_argument("--eps", type=float, default=1e-2, help="RHP pole shift / omega0")
    ap.add_argument("--w2", type=float, default=1e-2, help="|W2| * omega0^2")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--data", default=None, metavar="FILE",
                    help="record this run in the results file (JSON)")
    args = ap.parse_args(argv)
    for name in ("omega0", "rho", "eps", "w2"):
        if not getattr(args, name) > 0:
            ap.error(f"--{name.replace('_', '-')} must be > 0")
    if args.repeats < 1:
        ap.error("--repeats must be >= 1")
    warnings.simplefilter("ignore")
    load0 = os.getloadavg()[0]

    gp = paper_plant(args.omega0, args.rho, eps=args.eps, w2=args.w2)
    P = gp.P
    g_ref = riccati_optimal_gamma(gp, rtol=1e-7)
    rows = compare(gp, args.repeats)
    gp_tb = textbook_plant()
    g_ref_tb = riccati_optimal_gamma(gp_tb, rtol=1e-7)
    rows_tb = compare(gp_tb, args.repeats)

    # bisection on ρ (γ = 1): amortised cost per LMI solve, construction included
    t0 = time.perf_counter()
    bis = maximize_parameter(lambda r: paper_plant(args.omega0, r, eps=args.eps, w2=args.w2),
                             0.05, 5.0, gamma=1.0, rtol=1e-4)
    t_bis = time.perf_counter() - t0
    t0 = time.perf_counter()
    br = bisect_boundary(lambda r: bool(hinf_riccati_test(paper_plant(args.omega0, r, eps=args.eps,
                                                                      w2=args.w2), gamma=1.0)),
                         0.05, 5.0, rtol=1e-4, geometric=True, ratio_stop=True)
    lo, n_ric = br.lo, br.iterations
    t_ric = time.perf_counter() - t0
    summary = {
        "plant": {"omega0_rad_s": args.omega0, "rho": args.rho, "eps": args.eps, "w2": args.w2,
                  "states": P.nstates},
        "gamma_opt_riccati": g_ref,
        "rows": rows,
        "textbook": {"gamma_opt_riccati": g_ref_tb, "rows": rows_tb},
        "bisection": {"rho_max_lmi": bis.value, "rho_max_riccati": lo,
                      "relative_difference": bis.value / lo - 1, "solves": bis.solves,
                      "wall_s": t_bis, "per_solve_s": t_bis / bis.solves,
                      "final_status": bis.status,
                      "riccati_tests": n_ric, "riccati_wall_s": t_ric},
    }
    if args.data:
        _record(args, summary, load0)
    if args.json:
        print(json.dumps(summary, default=float))
        return 0
    print(f"plant: omega0 = {args.omega0:g} rad/s, rho = {args.rho:g}, eps = {args.eps:g}, "
          f"w2 = {args.w2:g}, {P.nstates} states; Riccati gamma* = {g_ref:.6f}")
    print_rows(rows)
    print(f"\ntextbook plant (python-control mixsyn example shape): Riccati gamma* = "
          f"{g_ref_tb:.6f}")
    print_rows(rows_tb)
    print()
    b = summary["bisection"]
    print(f"bisection on rho (gamma = 1): rho_max = {b['rho_max_lmi']:.6f} (Riccati "
          f"{b['rho_max_riccati']:.6f}, diff {100 * b['relative_difference']:+.3f} %), "
          f"{b['solves']} solves in {b['wall_s']:.3f} s = {1e3 * b['per_solve_s']:.1f} ms per "
          f"solve incl. construction; final controller {b['final_status']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
