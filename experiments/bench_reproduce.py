"""Benchmark of ``reproduce``: wall-clock time per stage from a cold (or warm) cache.

Usage: ``python experiments/bench_reproduce.py [--out DIR] [--jobs N] [--warm] [--no-pdf]``.
Prints one line per stage and the total; ``--warm`` keeps the cache of a previous run (the
re-run then only re-draws and re-compiles). Target: < 3 min on 2 cores, cold.
"""

import argparse
import json
import shutil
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
    a = p.parse_args(argv)
    if not a.warm and a.out.exists():
        shutil.rmtree(a.out)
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


if __name__ == "__main__":
    main()
