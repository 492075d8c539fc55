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

Usage: python experiments/refute.py [--out DIR] [--jobs N] [--candidates a,b] [--json]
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
    args = ap.parse_args(argv)
    if args.jobs is not None and args.jobs < 1:
        print("argument --jobs: must be >= 1", file=sys.stderr)
        return 2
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


if __name__ == "__main__":
    sys.exit(main())
