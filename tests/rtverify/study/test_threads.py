"""Worker thread limits (threadpoolctl for BLAS/OpenMP, numba's own setting)."""

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]

_CHECK = """
from rtverify.study._executors import _limit_threads
_limit_threads(1)
import numba
from threadpoolctl import threadpool_info
pools = threadpool_info()
print(numba.get_num_threads(), len(pools), max(p["num_threads"] for p in pools))
"""


def test_worker_initializer_limits_every_pool():
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
        env.pop(var, None)
    out = subprocess.run([sys.executable, "-c", _CHECK], env=env, capture_output=True,
                         text=True, check=True, timeout=300).stdout.split()
    n_numba, n_pools, max_threads = map(int, out)
    assert n_numba == 1
    assert n_pools >= 1 and max_threads == 1       # numpy's BLAS at least, each capped to 1
