"""The certified attempt to refute the paper's conclusion (paper Sec. 7 invites it).

Runs ``rtverify.study.refute``: designs every registered candidate (PD baseline, free-gain PD,
PD + lag, H∞ with a lag cover / with the lag in the design plant, H2 with a strictly proper
W1, fixed-order optimised), certifies each (exact lag margin + LMI), simulates it on the τ_m
grid, and ranks the qualified designs on the worst-case RMS normal force error.

Writes into ``--out`` (default ``results/refute``): ``refute_ranking.csv`` (atomically),
``refute_members.csv``, ``refute_table.tex`` (booktabs), ``refute_tau_max.{png,pdf}``,
``refute_section.tex`` and ``refute_summary.json``; with ``--paper`` also copies the results
(summary and CSV tables) into ``paper/refute/``, from which ``rtverify reproduce`` renders the
report's refutation section, and the table into ``paper/refute_table.tex``.

With ``--config experiments/configs/realistic.toml`` it runs the realistic scenario instead
(``rtverify.pipeline.refute_realistic``; ``--scheduler`` for a Dask cluster) into ``--out``
(default ``results/NAME``), prints the CPU seconds of this process and its workers and
the load average next to the wall time, and with ``--paper`` copies its tables, summary and
figures to ``paper/realistic/``.

Usage: python experiments/refute.py [--out DIR] [--jobs N] [--candidates a,b] [--json]
       python experiments/refute.py --config experiments/configs/realistic.toml [--paper]
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/refute", help="output directory")
    ap.add_argument("--jobs", type=int, default=None, help="worker processes")
    ap.add_argument("--candidates", default=None,
                    help="comma-separated candidate names (default: all registered)")
    ap.add_argument("--no-cache", action="store_true", help="ignore and do not write the cache")
    ap.add_argument("--paper", action="store_true",
                    help="copy the results to paper/refute/ and the table to paper/")
    ap.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    ap.add_argument("--config", default=None, help="a realistic-scenario TOML file")
    ap.add_argument("--scheduler", default=None, help="Dask scheduler address (with --config)")
    args = ap.parse_args(argv)
    if args.jobs is not None and args.jobs < 1:
        print("argument --jobs: must be >= 1", file=sys.stderr)
        return 2
    if args.config is not None:
        return _realistic(args)
    from rtverify.pipeline import refute

    cands = None if args.candidates is None else [c for c in args.candidates.split(",") if c]
    summary = refute(args.out, jobs=args.jobs, candidates=cands, cache=not args.no_cache,
                     progress=not args.json)
    if args.paper:
        root = Path(__file__).resolve().parent.parent / "paper"
        (root / "refute").mkdir(exist_ok=True)
        for f in ("refute_summary.json", "refute_members.csv", "refute_ranking.csv",
                  "refute_ranking_bandwidth.csv", "refute_simulations.csv"):
            shutil.copyfile(Path(args.out) / f, root / "refute" / f)
        shutil.copyfile(Path(args.out) / "refute_table.tex", root / "refute_table.tex")
    if args.json:
        print(json.dumps(summary, default=str))
        return 0
    print(f"{'rank':>4}  {'candidate':<18} {'order':>5} {'RMS force [N]':>14} "
          f"{'RMS pos [um]':>13} {'tau_max [ms]':>13} {'w_b [rad/s]':>12}  member")
    for title, rows in (("certified criterion", summary["ranking"]),
                        ("equal bandwidth", summary["ranking_bandwidth"])):
        print(f"-- {title}")
        for r in rows:
            print(f"{r['rank']:>4}  {r['candidate']:<18} {r['order']:>5} "
                  f"{r['worst_rms_force_N']:>14.4g} {r['worst_rms_position_m'] * 1e6:>13.2f} "
                  f"{r['tau_max_s'] * 1e3:>13.3f} {r['bandwidth_rad_s']:>12.0f}  {r['member_id']}")
    print("verdict:", summary["verdict"]["text"])
    print("equal bandwidth:", summary["verdict_bandwidth"].get("text", ""))
    t = summary["timings_s"]
    print("timings [s]: " + ", ".join(f"{k} {v:.1f}" for k, v in t.items()),
          f"| cache hits {summary['cache']['hits']}, misses {summary['cache']['misses']}")
    return 0


def _realistic(args) -> int:
    import os
    import resource
    import time

    from rtverify.pipeline import refute_realistic
    from rtverify.refute import load_realistic_config
    from rtverify.study import ConfigError

    try:
        cfg = load_realistic_config(args.config)
    except (ConfigError, OSError) as exc:
        print(f"argument --config: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out if args.out != "results/refute" else f"results/{cfg.name}")
    t0 = time.perf_counter()
    summary = refute_realistic(out, cfg, jobs=args.jobs, scheduler=args.scheduler,
                               cache=not args.no_cache, progress=not args.json)
    wall = time.perf_counter() - t0
    me, ch = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    bench = {"wall_s": wall, "cpu_s": me.ru_utime + me.ru_stime + ch.ru_utime + ch.ru_stime,
             "load_average_end": list(os.getloadavg()), "jobs": args.jobs,
             "cores": len(os.sched_getaffinity(0)), "cache": summary["cache"],
             "n_members": summary["n_members"], "n_runs": summary["n_runs"],
             "timings_s": summary["timings_s"], "provenance": summary.get("provenance")}
    (out / "realistic_benchmark.json").write_text(json.dumps(bench, indent=1) + "\n")
    if args.paper:
        dst = Path(__file__).resolve().parent.parent / "paper" / "realistic"
        dst.mkdir(exist_ok=True)
        for f in sorted(out.iterdir()):
            if f.is_file() and f.name.startswith("realistic_"):
                shutil.copyfile(f, dst / f.name)
        from rtverify.report import load_realistic, write_realistic

        # the section and figures as `rtverify reproduce` renders them from the files
        write_realistic(dst, load_realistic(dst), data=False)
    if args.json:
        print(json.dumps(dict(summary, benchmark=bench), default=str))
        return 0
    from rtverify.cli import realistic_summary_lines

    print("\n".join(realistic_summary_lines(summary)))
    print(f"benchmark: wall {wall:.1f} s, CPU {bench['cpu_s']:.1f} s (this process and its "
          f"workers), load average at the end {bench['load_average_end'][0]:.2f}, "
          f"{bench['cores']} cores")
    return 0


if __name__ == "__main__":
    sys.exit(main())
