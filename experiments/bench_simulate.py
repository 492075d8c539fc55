"""Benchmark of the batched simulator against scipy's solve_ivp.

Runs the study grid of the paper — PD at 20 values of ω0 (50–1000 rad/s) × 7 values of τ_m
(1/800 … 1/200 s), 140 two-second runs, in one batch — and, in the same run, one scenario of
the grid with ``solve_ivp`` (LSODA, Python right-hand side, rtol 1e-8). Prints the wall time
of the grid, the time per run, the speed-up per run against solve_ivp, the agreement of the
RMS errors, and the peak memory.

A second batch runs the same grid under evaluation conditions: a digital force controller
at T_s = 1/4000 s (Tustin) with force-sensor noise σ = 0.5 N (each noisy run is integrated
twice: with noise and its noise-free twin) and drive limits.

Usage: python experiments/bench_simulate.py [--dt 2e-4] [--skip-reference] [--skip-conditions]
[--data FILE]

``--data docs/data/bench_simulate.json`` writes the results file of the README's speed table
(with the load average and the CPU time of the process next to the wall times).
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import time

import numpy as np

from rtverify.controller import pd_controller
from rtverify.model import EvaluationConditions
from rtverify.simulate import Scenario, SimulationOptions, simulate
from rtverify.simulate._reference import simulate_reference


def _cpu_s() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dt", type=float, default=2e-4, help="fixed step of the batched run (s)")
    ap.add_argument("--delta-factor", type=float, default=1e3,
                    help="tame-differentiator pole δ = factor·ω0 (rad/s per rad/s)")
    ap.add_argument("--skip-reference", action="store_true", help="do not run solve_ivp")
    ap.add_argument("--skip-conditions", action="store_true",
                    help="do not run the sampled + noise batch")
    ap.add_argument("--data", default=None, metavar="FILE",
                    help="write the results file (JSON); needs the reference run")
    args = ap.parse_args()
    if args.data and args.skip_reference:
        print("error: argument --data: needs the reference run (drop --skip-reference)",
              file=sys.stderr)
        raise SystemExit(2)
    out = {"cores": os.cpu_count(), "load_avg_1min_start": os.getloadavg()[0],
           "dt_s": args.dt, "delta_factor": args.delta_factor}

    omega0 = np.linspace(50.0, 1000.0, 20)
    tau_m = 1.0 / np.linspace(800.0, 200.0, 7)
    scenarios = [Scenario(pd_controller(w, args.delta_factor * w), t, f"pd w0={w:g} tau={t:.5g}")
                 for w in omega0 for t in tau_m]
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    c0 = _cpu_s()
    res = simulate(scenarios, options=SimulationOptions(dt_s=args.dt))
    cpu_grid = _cpu_s() - c0
    rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    n = len(scenarios)
    per_run = res.wall_s / n
    out.update(n_runs=n, n_omega0=len(omega0), n_tau_m=len(tau_m), grid_wall_s=res.wall_s,
               grid_cpu_s=cpu_grid, per_run_s=per_run, stable_runs=int(res.stable.sum()),
               peak_rss_mib=rss1 / 1024)
    print(f"grid: {n} runs x 2 s, dt = {res.dt_s:g} s, delta = {args.delta_factor:g}*omega0")
    print(f"  wall time of the grid      {res.wall_s:8.2f} s")
    print(f"  time per run               {1e3 * per_run:8.2f} ms")
    print(f"  stable runs                {int(res.stable.sum()):8d} / {n}")
    print(f"  peak RSS                   {rss1 / 1024:8.1f} MiB (before the grid {rss0 / 1024:.1f} MiB)")
    if not args.skip_conditions:
        cond = EvaluationConditions(sample_period_s=1 / 4000, noise_std_N=0.5, seed=1,
                                    torque_limit=(5e3, 2e3))
        sampled = [Scenario(s.controller, s.tau_m_s, s.label, cond) for s in scenarios]
        simulate(sampled[:1], options=SimulationOptions(t_end_s=0.01, t_metric_start_s=0.0,
                                                        dt_s=args.dt))  # compile
        res_c = simulate(sampled, options=SimulationOptions(dt_s=args.dt))
        print(f"sampled + noise: T_s = 1/4000 s, sigma = 0.5 N, step {res_c.dt_used_s.min():g} s")
        print(f"  wall time of the grid      {res_c.wall_s:8.2f} s "
              f"({res_c.wall_s / res.wall_s:.1f}x the ideal grid; noisy runs twice)")
        print(f"  stable runs                {int(res_c.stable.sum()):8d} / {n}")
        out.update(conditions_grid_wall_s=res_c.wall_s)
    if args.skip_reference:
        return
    # the reference scenario: omega0 = 400 rad/s (index of the nearest grid point), tau_m = 1/400 s
    i_w = int(np.argmin(np.abs(omega0 - 400.0)))
    i_t = int(np.argmin(np.abs(tau_m - 1 / 400)))
    k = i_w * len(tau_m) + i_t
    sc = scenarios[k]
    t0, c0 = time.perf_counter(), _cpu_s()
    ref = simulate_reference(sc, method="LSODA", rtol=1e-8, atol=1e-12)
    wall_ref = time.perf_counter() - t0
    out.update(reference_wall_s=wall_ref, reference_cpu_s=_cpu_s() - c0,
               reference_nfev=int(ref["nfev"]), speed_up=wall_ref / per_run, rms_rel_diff={})
    print(f"reference: solve_ivp LSODA rtol 1e-8, {sc.label}")
    print(f"  wall time                  {wall_ref:8.2f} s ({ref['nfev']} RHS evaluations)")
    print(f"  speed-up per run           {wall_ref / per_run:8.0f} x")
    for key in ("rms_position_m", "rms_force_N", "rms_position_euclid_m"):
        a, b = getattr(res, key)[k], ref[key]
        print(f"  {key:26s} batched {a:.6e}  solve_ivp {b:.6e}  rel. diff {abs(a - b) / abs(b):.1e}")
        out["rms_rel_diff"][key] = abs(a - b) / abs(b)
    out["load_avg_1min_end"] = os.getloadavg()[0]
    if args.data:
        sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        from rtverify.report._docs import write_results_file
        write_results_file(args.data, out, script="experiments/bench_simulate.py --data "
                           "docs/data/bench_simulate.json", modules=None)


if __name__ == "__main__":
    main()
