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


def test_mixed_controller_orders_are_batch_independent_bitwise():
    """PD (order 1), H∞ and H2 (higher orders) in one batch, alone, and in chunks of other
    sizes: every row has the same bits (padding to the largest order is an exact no-op)."""
    pytest.importorskip("rtverify.design")
    from rtverify.study import ScenarioSpec
    opts = dict(t_end_s=2.0, dt_s=2e-4, t_metric_start_s=1.0)     # the paper's horizon
    specs = [ScenarioSpec(kind, w, t, **opts) for kind in ("pd", "hinf", "h2")
             for w in (400.0, 800.0) for t in (1 / 800, 1 / 400)]
    specs.append(ScenarioSpec("pd", 400.0, 1 / 400, options=(("delta_rad_s", 4e5),), **opts))
    keys = [s.key() for s in specs]
    together = pd.DataFrame(evaluate_chunk(Chunk(tuple(keys), tuple(specs))))
    alone = pd.DataFrame([evaluate_chunk(Chunk((k,), (s,)))[0] for k, s in zip(keys, specs)])
    assert set(together["controller_order"]) >= {1, 3}     # orders really differ
    pd.testing.assert_frame_equal(together, alone, check_exact=True)
    reversed_ = pd.DataFrame(evaluate_chunk(Chunk(tuple(keys[::-1]), tuple(specs[::-1]))))
    pd.testing.assert_frame_equal(together, reversed_.iloc[::-1].reset_index(drop=True),
                                  check_exact=True)
    a = run_sweep(specs, jobs=1, progress=False, chunk_size=5)
    b = run_sweep(specs, jobs=1, progress=False, chunk_size=12)
    pd.testing.assert_frame_equal(a, b, check_exact=True)


def test_sweep_rows_use_the_status_vocabulary():
    """A contact-lost run (the literal δ = 10³ rad/s at ω0 = 400 rad/s) is not called stable
    in the sweep table; its bounded RMS values are kept."""
    from rtverify.study import ScenarioSpec
    specs = [ScenarioSpec("pd", 400.0, 1 / 400, options=(("delta_rad_s", d),))
             for d in (1e3, 1e5)]
    df = run_sweep(specs, jobs=1, progress=False)
    assert list(df["status"]) == ["contact_lost", "stable"]
    assert list(df["stable"]) == [False, True]
    assert df["rms_force_N"].notna().all()
