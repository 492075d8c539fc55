"""Results do not depend on the executor or on how scenarios are batched."""

import pandas as pd
import pytest

from rtverify.study import evaluate_chunk, plan_chunks, run_sweep
from rtverify.study._evaluate import Chunk

from .conftest import fast_specs

SPECS = (fast_specs(omegas=(100.0, 300.0, 600.0), taus=(1 / 800, 1 / 200))
         + fast_specs(omegas=(200.0, 900.0), delta=1e3)
         + fast_specs(omegas=(400.0,), theta2_kg_m=5.0))


def test_batch_composition_does_not_change_a_row():
    specs = SPECS
    keys = [s.key() for s in specs]
    together = evaluate_chunk(Chunk(tuple(keys[:7]), tuple(specs[:7])))
    alone = [evaluate_chunk(Chunk((k,), (s,)))[0] for k, s in zip(keys[:7], specs[:7])]
    # bitwise equality, NaN == NaN
    pd.testing.assert_frame_equal(pd.DataFrame(together), pd.DataFrame(alone), check_exact=True)


def test_plan_chunks_groups_and_bounds():
    keys = [s.key() for s in SPECS]
    chunks = plan_chunks(SPECS, keys, chunk_size=3, slots=2)
    assert sorted(k for c in chunks for k in c.keys) == sorted(keys)
    assert all(len(c.specs) <= 3 for c in chunks)
    assert all(len({s.batch_group for s in c.specs}) == 1 for c in chunks)
    with pytest.raises(ValueError, match="chunk_size"):
        plan_chunks(SPECS, keys, chunk_size=0)


def test_local_process_pool_and_dask_give_identical_results(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    serial = run_sweep(SPECS, jobs=1, progress=False, chunk_size=2)
    pool = run_sweep(SPECS, jobs=2, progress=False, chunk_size=3)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        by_address = run_sweep(SPECS, scheduler=cluster.scheduler_address, progress=False,
                               chunk_size=4, cache_dir=tmp_path)
        with distributed.Client(cluster) as client:
            by_client = run_sweep(SPECS, scheduler=client, progress=False, chunk_size=5)
    pd.testing.assert_frame_equal(serial, pool, check_exact=True)
    pd.testing.assert_frame_equal(serial, by_address, check_exact=True)
    pd.testing.assert_frame_equal(serial, by_client, check_exact=True)
    # and the Dask-filled cache serves the same numbers to a local run
    cached = run_sweep(SPECS, jobs=1, progress=False, cache_dir=tmp_path)
    pd.testing.assert_frame_equal(serial, cached, check_exact=True)


def test_bad_scheduler_type():
    with pytest.raises(TypeError, match="scheduler"):
        run_sweep(SPECS[:1], scheduler=42, progress=False)
