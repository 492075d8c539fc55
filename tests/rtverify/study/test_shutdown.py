"""Clean shutdown: local workers die with their parent; a bad scheduler fails fast."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from rtverify._scheduler import SCHEDULER_TIMEOUT_S, SchedulerError, check_scheduler_address
from rtverify.study import run_sweep

from .conftest import fast_specs


def _alive(pid: int) -> bool:
    """Whether ``pid`` is a live (not zombie) process."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            state = fh.read().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state not in ("Z", "X")


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="needs /proc (Linux)")
def test_workers_die_when_the_parent_is_killed():
    code = textwrap.dedent("""
        import multiprocessing, sys, threading, time
        from multiprocessing import resource_tracker
        from rtverify.study._executors import map_unordered
        gen = map_unordered(time.sleep, [120.0, 120.0], jobs=2)
        threading.Thread(target=lambda: list(gen), daemon=True).start()
        deadline = time.time() + 240     # spawn workers import numpy/numba: slow under load
        while len(multiprocessing.active_children()) < 2 and time.time() < deadline:
            time.sleep(0.1)
        time.sleep(1.0)
        pids = [p.pid for p in multiprocessing.active_children()]
        tracker = getattr(resource_tracker._resource_tracker, "_pid", None)
        print(" ".join(map(str, pids + ([tracker] if tracker else []))), flush=True)
        time.sleep(600)
    """)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [os.getcwd()] + os.environ.get("PYTHONPATH", "").split(os.pathsep)))
    parent = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True,
                              env=env)
    try:
        line = parent.stdout.readline()
        pids = [int(p) for p in line.split()]
        assert len(pids) >= 2, line
        assert all(_alive(p) for p in pids)
        parent.send_signal(signal.SIGKILL)
        parent.wait(timeout=30)
        deadline = time.time() + 60       # generous on a loaded 2-core machine
        while any(_alive(p) for p in pids) and time.time() < deadline:
            time.sleep(0.2)
        assert not [p for p in pids if _alive(p)], "orphaned worker(s) after SIGKILL"
    finally:
        if parent.poll() is None:
            parent.kill()


@pytest.mark.parametrize("address", ["notanaddress", "tcp://", "tcp://host", "tcp://h:0",
                                     "localhost:8786", ""])
def test_malformed_scheduler_address(address):
    with pytest.raises(SchedulerError, match="scheduler"):
        check_scheduler_address(address)


def test_unreachable_scheduler_fails_fast():
    pytest.importorskip("dask.distributed")
    t0 = time.perf_counter()
    with pytest.raises(SchedulerError, match="cannot connect"):
        run_sweep(fast_specs(omegas=(100.0,)), scheduler="tcp://127.0.0.1:1", progress=False)
    assert time.perf_counter() - t0 < SCHEDULER_TIMEOUT_S + 5.0
    with pytest.raises(ValueError, match="scheduler"):      # SchedulerError is a ValueError
        run_sweep(fast_specs(omegas=(100.0,)), scheduler="notanaddress", progress=False)


@pytest.mark.parametrize("address, what", [("tcp://127.0.0.1:1", "cannot connect"),
                                           ("notanaddress", "must be a Dask scheduler")])
def test_cli_scheduler_failure_is_one_line_exit_2(tmp_path, address, what):
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "rtverify.cli", "reproduce", "--out",
                        str(tmp_path / "out"), "--scheduler", address],
                       capture_output=True, text=True, timeout=60)
    wall = time.perf_counter() - t0
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "--scheduler" in lines[0] and what in lines[0], r.stderr
    assert not (tmp_path / "out").exists()
    assert wall < 10.0, wall


def _pid_of(x):
    return os.getpid(), x * x


def test_shared_workers_reuse_one_pool_with_the_same_results():
    """Inside ``shared_workers`` two maps run on the same worker processes (started once)
    and return what separate pools return; after the block the pool is gone."""
    from rtverify.study import _executors as ex

    def run():
        return dict(ex.map_unordered(_pid_of, list(range(6)), jobs=2))
    alone = run()
    with ex.shared_workers(2):
        pool = ex._SHARED[2]
        first, second = run(), run()
        assert ex._SHARED[2] is pool
    assert 2 not in ex._SHARED
    assert {i: v[1] for i, v in first.items()} == {i: i * i for i in range(6)}
    assert {i: v[1] for i, v in second.items()} == {i: v[1] for i, v in alone.items()}
    pids = {v[0] for v in first.values()} | {v[0] for v in second.values()}
    assert os.getpid() not in pids and len(pids) <= 2          # the same two workers
    assert not ({v[0] for v in alone.values()} & pids)        # not the earlier pool's
