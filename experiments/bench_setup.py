"""Time the README's set-up as a new user runs it: a fresh clone, a fresh virtualenv, the
install command, `rtverify reproduce` cold and warm, and optionally `rtverify refute` cold.

Usage: python experiments/bench_setup.py WORKDIR [--refute] [--data FILE]

WORKDIR must not exist; the clone of this repository's HEAD, its ``.venv`` and its ``out/``
are created there. ``pip`` runs with ``--no-cache-dir``, so it downloads every package from
the registry as a first install does. ``--data docs/data/setup_times.json`` writes the
results file of the README's expected times.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _run(cmd, cwd, env, log):
    t0 = time.perf_counter()
    with open(log, "w") as fh:
        subprocess.run(cmd, cwd=cwd, env=env, check=True, stdout=fh, stderr=subprocess.STDOUT,
                       shell=isinstance(cmd, str))
    return time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("workdir", help="a directory that does not exist yet")
    ap.add_argument("--refute", action="store_true", help="also time `rtverify refute` cold")
    ap.add_argument("--data", default=None, metavar="FILE", help="write the results file")
    args = ap.parse_args(argv)
    work = Path(args.workdir).resolve()
    if work.exists():
        print(f"error: argument workdir: {work} exists", file=sys.stderr)
        return 2
    work.mkdir(parents=True)
    clone = work / "rtverify"
    subprocess.run(["git", "clone", "-q", str(ROOT), str(clone)], check=True)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["RTVERIFY_CACHE_DIR"] = str(work / "user-cache")      # a first-time user's cache
    times = {}

    def record():        # after every step, so an interrupted run keeps what it measured
        res = {"times_s": times, "cores": os.cpu_count(),
               "load_avg_1min_at_end": os.getloadavg()[0], "python": platform.python_version()}
        if args.data:
            sys.path.insert(0, str(ROOT))
            from rtverify.report._docs import write_results_file
            write_results_file(args.data, res, script="experiments/bench_setup.py WORKDIR "
                               "--data docs/data/setup_times.json", modules=None)
        return res

    times["venv_and_pip_install_s"] = _run(
        "python3 -m venv .venv && . .venv/bin/activate && "
        "python -m pip install --no-cache-dir -e '.[study]'", clone, env, work / "pip.log")
    act = ". .venv/bin/activate && "
    record()
    times["reproduce_cold_s"] = _run(act + "rtverify reproduce --out out", clone, env,
                                     work / "reproduce_cold.log")
    record()
    times["reproduce_warm_s"] = _run(act + "rtverify reproduce --out out", clone, env,
                                     work / "reproduce_warm.log")
    record()
    if args.refute:
        times["refute_cold_s"] = _run(act + "rtverify refute --out out/refute --jobs 2", clone,
                                      env, work / "refute_cold.log")
        record()
    for k, v in times.items():
        print(f"{k:<26} {v:8.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
