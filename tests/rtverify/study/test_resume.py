"""A sweep killed mid-run resumes from its completed chunks without recomputing them."""

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pandas as pd

from rtverify.study import RowCache, run_sweep

from .conftest import counting_factory, fast_specs

N = 12
OMEGAS = tuple(100.0 + 50.0 * i for i in range(N))

SCRIPT = textwrap.dedent("""
    import sys, time, math
    from rtverify.controller import pd_controller
    from rtverify.study import ScenarioSpec, run_sweep
    FAST = dict(t_end_s=0.06, dt_s=5e-4, t_metric_start_s=0.02)
    def slow_factory(kind, w, opts):
        time.sleep(0.4)            # make each chunk take long enough to be interrupted
        return pd_controller(w, float(opts["delta_rad_s"]))
    slow_factory.cache_token = "closedloop.pd_controller"   # builds what counting_factory builds
    specs = [ScenarioSpec("pd", 100.0 + 50.0 * i, 1 / 400, options=(("delta_rad_s", 1e6),),
                          **FAST) for i in range(%d)]
    run_sweep(specs, cache_dir=sys.argv[1], jobs=1, chunk_size=1, progress=False,
              controller_factory=slow_factory)
    print("finished", flush=True)
    """ % N)


def test_killed_run_resumes_and_matches_uninterrupted(tmp_path, calls):
    cache = tmp_path / "cache"
    proc = subprocess.Popen([sys.executable, "-c", SCRIPT, str(cache)], start_new_session=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    rows = cache / "rows"
    deadline = time.monotonic() + 120
    try:
        while time.monotonic() < deadline:
            if rows.is_dir() and len(list(rows.glob("*.json"))) >= 3:
                break
            assert proc.poll() is None, proc.communicate()
            time.sleep(0.02)
        os.killpg(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    done = len(RowCache(cache))
    assert 3 <= done < N, "the run should have been interrupted mid-sweep"

    specs = fast_specs(omegas=OMEGAS)
    resumed = run_sweep(specs, cache_dir=cache, jobs=1, progress=False,
                        controller_factory=counting_factory)
    assert len(calls) == N - done            # only the missing rows were computed
    fresh = run_sweep(specs, cache_dir=tmp_path / "fresh", jobs=1, progress=False, chunk_size=5,
                      controller_factory=counting_factory)
    pd.testing.assert_frame_equal(resumed, fresh, check_exact=True)
    assert len(RowCache(cache)) == N
    assert not [p for p in Path(rows).iterdir() if not p.name.endswith(".json")
                and not p.name.endswith(".tmp")]
