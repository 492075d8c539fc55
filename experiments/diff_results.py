"""Diff the result tables of two output directories (of ``rtverify reproduce`` / ``refute``).

Compares every result table present in either directory — ``*.csv``, ``*.parquet``,
``*.json`` and the generated LaTeX tables (``*.tex``) — cell by cell, exactly by default or
within ``--rtol`` for floats. Columns and keys that record *how* a row was computed rather than
*what* (wall times, cache keys and cache statistics) are ignored; figures (PDF/PNG), LaTeX
build products and the row cache are not tables and are skipped.

Usage::

    python experiments/diff_results.py OLD_DIR NEW_DIR [--rtol 0] [--json]

Exit status 0 if the tables agree, 1 if they differ, 2 on bad input.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

#: Columns / JSON keys that are not results (timings, cache bookkeeping, cache keys).
IGNORED_FIELDS = frozenset({"key", "design_s", "wall_s", "wall_time_s", "elapsed_s", "cache",
                            "timings", "timings_s", "solve_s", "cache_hits", "cache_misses", "cert_s"})
#: Files that are not result tables.
IGNORED_NAMES = frozenset({"timings.json", "main.tex", "meta.tex"})
TABLE_SUFFIXES = (".csv", ".parquet", ".json", ".tex")
SKIPPED_DIRS = ("cache",)


def table_files(root: Path) -> set[str]:
    """Relative paths of the result tables under ``root``."""
    out = set()
    for p in root.rglob("*"):
        rel = p.relative_to(root)
        if not p.is_file() or p.suffix not in TABLE_SUFFIXES or p.name in IGNORED_NAMES:
            continue
        if any(part in SKIPPED_DIRS for part in rel.parts[:-1]):
            continue
        out.add(rel.as_posix())
    return out


def _num_equal(a, b, rtol: float) -> bool:
    if isinstance(a, bool) or isinstance(b, bool):
        return a == b
    fa, fb = float(a), float(b)
    if math.isnan(fa) and math.isnan(fb):
        return True
    if fa == fb:
        return True
    return rtol > 0 and math.isfinite(fa) and math.isfinite(fb) and \
        abs(fa - fb) <= rtol * max(abs(fa), abs(fb))


def _frame(path: Path) -> pd.DataFrame:
    if path.suffix == ".parquet":
        return pd.read_parquet(path)
    return pd.read_csv(path, keep_default_na=True)


def diff_frames(a: pd.DataFrame, b: pd.DataFrame, rtol: float) -> list[str]:
    """Human-readable differences between two tables (empty if they agree)."""
    msgs = []
    ca = [c for c in a.columns if c not in IGNORED_FIELDS]
    cb = [c for c in b.columns if c not in IGNORED_FIELDS]
    if ca != cb:
        msgs.append(f"columns differ: only old {sorted(set(ca) - set(cb))}, "
                    f"only new {sorted(set(cb) - set(ca))}")
    if len(a) != len(b):
        msgs.append(f"row count {len(a)} != {len(b)}")
        return msgs
    for c in [c for c in ca if c in cb]:
        for i, (x, y) in enumerate(zip(a[c].tolist(), b[c].tolist())):
            if _cell_equal(x, y, rtol):
                continue
            msgs.append(f"row {i} column {c!r}: {x!r} != {y!r}")
            if len(msgs) > 40:
                msgs.append("... (more)")
                return msgs
    return msgs


def _cell_equal(x, y, rtol) -> bool:
    num = (int, float, np.integer, np.floating)
    if isinstance(x, num) and isinstance(y, num):
        return _num_equal(x, y, rtol)
    if isinstance(x, float) and math.isnan(x) and isinstance(y, float) and math.isnan(y):
        return True
    if isinstance(x, (list, tuple, np.ndarray)) and isinstance(y, (list, tuple, np.ndarray)):
        return len(x) == len(y) and all(_cell_equal(u, v, rtol) for u, v in zip(x, y))
    return x == y


def diff_json(a, b, rtol: float, where: str = "") -> list[str]:
    """Differences between two JSON documents, ignoring :data:`IGNORED_FIELDS` keys."""
    if isinstance(a, dict) and isinstance(b, dict):
        msgs = []
        for k in sorted(set(a) | set(b)):
            if k in IGNORED_FIELDS:
                continue
            if k not in a or k not in b:
                msgs.append(f"{where}/{k}: present only in {'new' if k in b else 'old'}")
            else:
                msgs += diff_json(a[k], b[k], rtol, f"{where}/{k}")
        return msgs
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{where}: length {len(a)} != {len(b)}"]
        return [m for i, (x, y) in enumerate(zip(a, b)) for m in diff_json(x, y, rtol, f"{where}[{i}]")]
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        return [] if _num_equal(a, b, rtol) else [f"{where}: {a!r} != {b!r}"]
    return [] if a == b else [f"{where}: {a!r} != {b!r}"]


def diff_dirs(old: Path, new: Path, rtol: float = 0.0) -> dict[str, list[str]]:
    """Per-file differences between the result tables of two output directories."""
    fa, fb = table_files(old), table_files(new)
    out: dict[str, list[str]] = {}
    for rel in sorted(fa | fb):
        if rel not in fa or rel not in fb:
            out[rel] = [f"present only in {'new' if rel in fb else 'old'}"]
            continue
        pa, pb = old / rel, new / rel
        if pa.suffix in (".csv", ".parquet"):
            msgs = diff_frames(_frame(pa), _frame(pb), rtol)
        elif pa.suffix == ".json":
            msgs = diff_json(json.loads(pa.read_text()), json.loads(pb.read_text()), rtol)
        else:
            la, lb = pa.read_text().splitlines(), pb.read_text().splitlines()
            msgs = [f"line {i + 1}: {x!r} != {y!r}" for i, (x, y) in enumerate(zip(la, lb))
                    if x != y]
            if len(la) != len(lb):
                msgs.append(f"line count {len(la)} != {len(lb)}")
        if msgs:
            out[rel] = msgs
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old", type=Path)
    ap.add_argument("new", type=Path)
    ap.add_argument("--rtol", type=float, default=0.0, help="relative tolerance for floats")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args(argv)
    for p in (args.old, args.new):
        if not p.is_dir():
            print(f"error: {p} is not a directory", file=sys.stderr)
            return 2
    if not (args.rtol >= 0):
        print(f"error: --rtol must be >= 0, got {args.rtol}", file=sys.stderr)
        return 2
    diffs = diff_dirs(args.old, args.new, args.rtol)
    n_files = len(table_files(args.old) | table_files(args.new))
    if args.json:
        print(json.dumps({"files_compared": n_files, "identical": not diffs, "diffs": diffs},
                         indent=1))
    else:
        print(f"{n_files} result tables compared: "
              f"{'identical' if not diffs else f'{len(diffs)} differ'}")
        for rel, msgs in diffs.items():
            print(f"  {rel}:")
            for m in msgs[:20]:
                print(f"    {m}")
    return 0 if not diffs else 1


if __name__ == "__main__":
    raise SystemExit(main())
