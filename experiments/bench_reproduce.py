"""Benchmark of ``reproduce``: wall-clock time per stage from a cold (or warm) cache.

Usage: ``python experiments/bench_reproduce.py [--out DIR] [--jobs N] [--warm] [--no-pdf]
[--data FILE]``.
Prints one line per stage and the total; ``--warm`` keeps the cache of a previous run (the
re-run then only re-draws and re-compiles). Target: < 3 min on 2 cores, cold.
``--data docs/data/bench_reproduce.json`` records the run (cold or warm, with the load average
and the CPU time of all processes) in the results file of docs/study.md's timing; a cold and
a warm run into the same ``--out`` fill both entries.
"""

import argparse
import json
import os
import resource
import shutil
import sys
import time
from pathlib import Path

from rtverify.pipeline import reproduce


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    p.add_argument("--out", type=Path, default=Path("out/bench"))
    p.add_argument("--jobs", type=int, default=None)
    p.add_argument("--scheduler", default=None)
    p.add_argument("--warm", action="store_true", help="keep the cache (default: cold start)")
    p.add_argument("--no-pdf", action="store_true", help="skip latexmk")
    p.add_argument("--data", default=None, metavar="FILE",
                   help="record this run in the results file (JSON)")
    a = p.parse_args(argv)
    if not a.warm and a.out.exists():
        shutil.rmtree(a.out)
    load0 = os.getloadavg()[0]
    t0 = time.perf_counter()
    res = reproduce(a.out, jobs=a.jobs, scheduler=a.scheduler, compile_pdf=not a.no_pdf,
                    progress=False, log=lambda s: None)
    total = time.perf_counter() - t0
    print(f"{'stage':<34} {'wall [s]':>9}")
    for k, v in res.stage_times_s.items():
        print(f"{k:<34} {v:9.1f}")
    print(f"{'total':<34} {total:9.1f}")
    print(f"scenarios: {len(res.results)}; report: {res.report.status} ({res.report.message})")
    print(json.dumps({c.claim_id: c.verdict for c in res.claims.itertuples()}, indent=1,
                     ensure_ascii=False))
    if a.data:
        sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        from rtverify.report._docs import load_results_file, write_results_file
        cpu = sum(getattr(resource.getrusage(w), f) for w in (resource.RUSAGE_SELF,
                                                             resource.RUSAGE_CHILDREN)
                  for f in ("ru_utime", "ru_stime"))
        runs = load_results_file(a.data) if os.path.exists(a.data) else {}
        runs["warm" if a.warm else "cold"] = {
            "total_s": total, "cpu_s": cpu, "stages_s": dict(res.stage_times_s),
            "rows": len(res.results), "scenarios": int(res.results["key"].nunique())
            if "key" in res.results else None,
            "jobs": a.jobs, "cores": os.cpu_count(), "load_avg_1min_start": load0,
            "load_avg_1min_end": os.getloadavg()[0], "pdf": not a.no_pdf}
        write_results_file(a.data, runs, script="experiments/bench_reproduce.py --jobs 2 "
                           "--data docs/data/bench_reproduce.json (cold, then --warm)",
                           modules=None)


if __name__ == "__main__":
    main()
