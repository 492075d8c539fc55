"""Start-up and end-to-end time of one-case `rtverify` commands, next to `python -c pass`.

Each command runs in a fresh interpreter (as a user types it), ``--repeat`` times after one
warm-up run (which fills numba's cache if it is cold); the table gives the median and the
minimum wall time, and the time of ``python -c pass`` measured in the same run, so that
the numbers can be compared across machines and loads.

Usage: python experiments/bench_cli.py [--repeat N] [--json] [--data FILE]

``--data docs/data/bench_cli.json`` writes the results file of the README's start-up table.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time

COMMANDS = [
    ["-c", "pass"],
    ["-c", "import rtverify.cli"],
    *[["-m", "rtverify.cli", "simulate", "--controller", k, "--omega0", "400", "--tau-m",
       "0.0025", "--json"] for k in ("pd", "hinf", "h2")],
    *[["-m", "rtverify.cli", "design", "--controller", k, "--omega0", "400", "--json"]
      for k in ("pd", "hinf", "h2")],
    *[["-m", "rtverify.cli", "certify", "--controller", k, "--omega0", "400", "--json"]
      for k in ("pd", "hinf", "h2")],
]


def _time(args, env) -> tuple[float, float]:
    """(wall, CPU) seconds of one run; CPU (user + system of the child) depends far less on
    other jobs sharing the machine than the wall time does."""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, *args], capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(args)} failed: {proc.stderr.strip()[-300:]}")
    return wall, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="timed runs per command (default 5)")
    ap.add_argument("--json", action="store_true", help="print the results as one JSON object")
    ap.add_argument("--data", default=None, metavar="FILE", help="write the results file")
    args = ap.parse_args(argv)
    if args.repeat < 1:
        print("error: argument --repeat must be >= 1", file=sys.stderr)
        return 2
    env = dict(os.environ)
    rows = []
    for cmd in COMMANDS:
        _time(cmd, env)                                  # warm-up: numba cache, OS file cache
        runs = [_time(cmd, env) for _ in range(args.repeat)]
        t = [w for w, _ in runs]
        name = " ".join(cmd[2:] if cmd[0] == "-m" else cmd).replace(" --json", "")
        rows.append({"command": name, "median_s": statistics.median(t), "min_s": min(t),
                     "median_cpu_s": statistics.median(c for _, c in runs)})
    base = rows[0]["median_s"]
    if args.data:
        sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        from rtverify.report._docs import write_results_file
        write_results_file(args.data, {"python_c_pass_s": base, "rows": rows,
                                       "repeat": args.repeat, "cores": os.cpu_count(),
                                       "load_avg_1min": os.getloadavg()[0]},
                           script="experiments/bench_cli.py --data docs/data/bench_cli.json",
                           modules=None)
    if args.json:
        print(json.dumps({"python_c_pass_s": base, "rows": rows, "load_avg": os.getloadavg()}))
        return 0
    print(f"load average {os.getloadavg()[0]:.1f}; {args.repeat} runs each after a warm-up\n")
    print("| command | median wall (s) | min wall (s) | minus `python -c pass` (s) | CPU (s) |")
    print("|---|---:|---:|---:|---:|")
    for r in rows:
        print(f"| `{r['command']}` | {r['median_s']:.2f} | {r['min_s']:.2f} | "
              f"{r['median_s'] - base:.2f} | {r['median_cpu_s']:.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
