"""Running a list of scenario specs: cache lookup, chunking, execution, result table."""

from __future__ import annotations

import io
import math
import os
from pathlib import Path
from typing import Callable, Sequence

import numpy as np
import pandas as pd

from rtverify._io import atomic_write_bytes
from rtverify._progress import progress_bar
from rtverify.study._cache import RowCache
from rtverify.study._evaluate import (CACHEABLE, RESULT_COLUMNS, Chunk, evaluate_chunk,
                                      factory_salt)
from rtverify.study._executors import executor_slots, map_unordered
from rtverify.study._spec import ScenarioSpec, code_salt

__all__ = ["run_sweep", "plan_chunks", "write_table", "SPEC_COLUMNS"]

#: Spec columns of a result table, in order.
SPEC_COLUMNS = ("label", "controller", "omega0_rad_s", "tau_m_s", "delta_rad_s",
                "theta2_kg_m", "options", "t_end_s", "dt_s")

#: Default largest number of scenarios simulated in one batch.
DEFAULT_CHUNK_SIZE = 256


def _order_key(spec: ScenarioSpec):
    tau = -1.0 if spec.tau_m_s is None else spec.tau_m_s
    return (spec.controller, repr(spec.options), spec.omega0_rad_s, tau)


def plan_chunks(specs: Sequence[ScenarioSpec], keys: Sequence[str], *, chunk_size: int,
                slots: int = 1) -> list[Chunk]:
    """Split specs into simulation batches.

    Specs are grouped by ``batch_group`` (θ2 and simulation options must be shared by a
    batch), sorted by controller / options / ω0 / τ_m (so a design is built in as few
    chunks as possible), and each group is split evenly into
    ``max(ceil(n / chunk_size), min(slots, n))`` chunks.

    Parameters
    ----------
    specs, keys : sequences of equal length
    chunk_size : int
        Largest batch, >= 1.
    slots : int
        Chunks that can run at once (spread small groups over them).

    Returns
    -------
    list of Chunk
    """
    if chunk_size < 1:
        raise ValueError(f"`chunk_size` must be >= 1, got {chunk_size}")
    groups: dict = {}
    for s, k in zip(specs, keys):
        groups.setdefault(s.batch_group, []).append((s, k))
    chunks = []
    for g in sorted(groups, key=repr):
        members = sorted(groups[g], key=lambda sk: _order_key(sk[0]))
        n = len(members)
        n_chunks = max(math.ceil(n / chunk_size), min(max(1, slots), n))
        for part in np.array_split(np.arange(n), n_chunks):
            if len(part):
                sel = [members[i] for i in part]
                chunks.append(Chunk(keys=tuple(k for _, k in sel),
                                    specs=tuple(s for s, _ in sel)))
    return chunks


def run_sweep(specs: Sequence[ScenarioSpec], *, cache_dir: str | os.PathLike | None = None,
              jobs: int | None = None, scheduler=None, chunk_size: int = DEFAULT_CHUNK_SIZE,
              progress: bool = True, description: str = "sweep",
              controller_factory: Callable | None = None) -> pd.DataFrame:
    """Simulate every spec (or take it from the cache) and return the result table.

    Parameters
    ----------
    specs : sequence of ScenarioSpec
    cache_dir : path-like, optional
        Row cache (content-addressed); ``None`` computes everything and caches nothing.
        Each finished chunk is stored atomically, so an interrupted run resumes from there.
    jobs : int, optional
        Local worker processes (default: all cores; 1 = in this process).
    scheduler : str or dask.distributed.Client, optional
        Run the chunks on this Dask cluster instead of locally.
    chunk_size : int
        Largest number of scenarios per simulation batch (default 256: a batch's cost is
        mostly per step, nearly independent of its size up to a few hundred).
    progress : bool
        Show a tqdm progress bar on stderr.
    description : str
        Progress-bar label.
    controller_factory : callable, optional
        ``(kind, omega0_rad_s, options) -> ForceController`` (picklable); default builds
        with ``rtverify.design`` when present, PD only otherwise.

    Returns
    -------
    pandas.DataFrame
        One row per input spec, in input order: ``SPEC_COLUMNS`` + ``RESULT_COLUMNS`` +
        ``key``. Units are in the column names (m, N, s, rad/s, kg·m). Unstable runs have
        NaN metrics; rows whose controller is unavailable have status ``"unavailable"``.
        ``df.attrs``: ``n_distinct`` (distinct scenarios) and ``n_computed`` (of those,
        simulated in this call rather than read from the cache).
    """
    specs = list(specs)
    for i, s in enumerate(specs):
        if not isinstance(s, ScenarioSpec):
            raise TypeError(f"`specs[{i}]` must be a ScenarioSpec, got {type(s).__name__}")
    salt = factory_salt(controller_factory, code_salt())
    keys = [s.key(salt) for s in specs]
    cache = RowCache(cache_dir) if cache_dir is not None else None
    if cache is not None:
        cache.clear_stale_temporaries()
    first = {}
    for s, k in zip(specs, keys):
        first.setdefault(k, s)
    todo = [k for k in first if cache is None or k not in cache]
    fresh: dict[str, dict] = {}
    if todo:
        slots = executor_slots(jobs, scheduler)
        chunks = plan_chunks([first[k] for k in todo], todo, chunk_size=chunk_size, slots=slots)
        bar = _progress(len(todo), description, progress)
        try:
            for _, rows in map_unordered(evaluate_chunk, chunks, args=(controller_factory,),
                                         jobs=jobs, scheduler=scheduler):
                keep = [r for r in rows if r["status"] in CACHEABLE]
                if cache is not None:
                    cache.put_chunk(keep, salt)
                for r in rows:
                    fresh[r["key"]] = r
                bar.update(len(rows))
        finally:
            bar.close()
    out = []
    for s, k in zip(specs, keys):
        r = fresh.get(k) or (cache.get(k) if cache is not None else None)
        row = s.columns()
        row.update({c: r[c] for c in RESULT_COLUMNS})
        row["key"] = k
        out.append(row)
    df = pd.DataFrame(out, columns=[*SPEC_COLUMNS, *RESULT_COLUMNS, "key"])
    for c in ("stable", "contact_lost"):
        df[c] = df[c].astype(bool)
    df["controller_order"] = df["controller_order"].astype(int)
    df.attrs["n_distinct"] = len(first)       # distinct scenarios of the specs
    df.attrs["n_computed"] = len(todo)        # of those, simulated in this call (not cached)
    return df


def _progress(total: int, desc: str, enabled: bool):
    return progress_bar(total, desc, enabled=enabled, unit="scenario")


def write_table(df: pd.DataFrame, path: str | os.PathLike, *, parquet: bool = True) -> list[Path]:
    """Write a result table atomically as CSV (and Parquet when pyarrow is installed).

    Parameters
    ----------
    df : pandas.DataFrame
    path : path-like
        Target; the suffix is replaced by ``.csv`` / ``.parquet``.
    parquet : bool
        Also write Parquet if possible.

    Returns
    -------
    list of Path
        The files written.
    """
    path = Path(path)
    written = [atomic_write_bytes(path.with_suffix(".csv"),
                                  df.to_csv(index=False).encode("utf-8"))]
    if parquet:
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            return written
        buf = io.BytesIO()
        df.to_parquet(buf, index=False)
        written.append(atomic_write_bytes(path.with_suffix(".parquet"), buf.getvalue()))
    return written
