"""Content-addressed, chunked row cache with atomic writes.

Layout under the cache directory::

    rows/<chunk-id>.json     one file per completed chunk: {"schema", "salt", "rows": [...]}

Every row carries its key (hash of the scenario spec and the code salt, see ``_spec``). A
chunk file is written to a temporary name and moved into place with ``os.replace``, so a
run that is killed leaves either the complete file or none (plus perhaps a stale
``*.tmp`` that is ignored). Floats are stored by Python's ``json`` (shortest repr, exact
round trip; ``NaN``/``Infinity`` allowed), so a cached row is bit-identical to a fresh one.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
import warnings
from pathlib import Path

from rtverify._io import atomic_write_text
from rtverify.study._spec import CACHE_SCHEMA

__all__ = ["RowCache"]


class RowCache:
    """Rows keyed by content address, stored one file per chunk.

    Parameters
    ----------
    directory : path-like
        Cache root; created on first write.
    """

    def __init__(self, directory: str | os.PathLike) -> None:
        self.directory = Path(directory)
        self.rows_dir = self.directory / "rows"
        self._rows: dict[str, dict] | None = None

    def _load(self) -> dict[str, dict]:
        if self._rows is None:
            rows: dict[str, dict] = {}
            if self.rows_dir.is_dir():
                for f in sorted(self.rows_dir.glob("*.json")):
                    try:
                        doc = json.loads(f.read_text("utf-8"))
                        if doc.get("schema") != CACHE_SCHEMA:
                            continue
                        for r in doc["rows"]:
                            rows[r["key"]] = r
                    except (OSError, ValueError, KeyError, TypeError) as exc:
                        warnings.warn(f"ignoring unreadable cache file {f.name}: {exc}",
                                      RuntimeWarning, stacklevel=2)
            self._rows = rows
        return self._rows

    def __contains__(self, key: str) -> bool:
        return key in self._load()

    def __len__(self) -> int:
        return len(self._load())

    def get(self, key: str) -> dict | None:
        """The cached row for ``key`` or ``None``."""
        return self._load().get(key)

    def missing(self, keys) -> list[str]:
        """Keys (in the given order, deduplicated) that are not cached."""
        have = self._load()
        seen, out = set(), []
        for k in keys:
            if k not in have and k not in seen:
                seen.add(k)
                out.append(k)
        return out

    def put_chunk(self, rows: list[dict], salt: str) -> Path | None:
        """Store the rows of one finished chunk atomically; returns the file (or None).

        Parameters
        ----------
        rows : list of dict
            Each with a ``key``; only rows whose status is final should be passed.
        salt : str
            Code salt the keys were computed with (recorded for provenance).
        """
        if not rows:
            return None
        keys = sorted(r["key"] for r in rows)
        chunk_id = hashlib.sha256("".join(keys).encode()).hexdigest()[:24]
        text = json.dumps({"schema": CACHE_SCHEMA, "salt": salt, "rows": rows},
                          sort_keys=True)
        path = atomic_write_text(self.rows_dir / f"{chunk_id}.json", text)
        store = self._load()
        for r in rows:
            store[r["key"]] = r
        return path

    def clear_stale_temporaries(self, older_than_s: float = 600.0) -> int:
        """Remove ``*.tmp`` leftovers of killed runs older than ``older_than_s`` (s).

        Younger ones may belong to a run still writing, so they are left alone.
        Returns how many files were removed.
        """
        n = 0
        now = time.time()
        if self.rows_dir.is_dir():
            for f in self.rows_dir.glob(".*.tmp"):
                try:
                    if now - f.stat().st_mtime > older_than_s:
                        f.unlink()
                        n += 1
                except FileNotFoundError:
                    pass
        return n
