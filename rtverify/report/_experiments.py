"""Shared command-line plumbing of the ``experiments/fig*.py`` scripts."""

from __future__ import annotations

import argparse
from pathlib import Path

from rtverify.study._config import load_config

__all__ = ["parse_args"]


def parse_args(description: str, argv=None) -> argparse.Namespace:
    """Parse ``--out DIR --config FILE --jobs N --scheduler ADDRESS`` for a figure script.

    Returns
    -------
    argparse.Namespace
        With ``out`` (Path), ``config`` (a loaded StudyConfig), ``cache`` (``out/cache``),
        ``figures`` (``out/figures``), ``jobs``, ``scheduler``.
    """
    p = argparse.ArgumentParser(description=(description or "").strip().splitlines()[0])
    p.add_argument("--out", type=Path, default=Path("out"),
                   help="output directory (figures/, results/, cache/); default ./out")
    p.add_argument("--config", default="paper",
                   help="study TOML (default: experiments/configs/paper.toml)")
    p.add_argument("--jobs", type=int, default=None, help="local worker processes (default: all cores)")
    p.add_argument("--scheduler", default=None, help="Dask scheduler address (tcp://host:port)")
    a = p.parse_args(argv)
    if a.jobs is not None and a.jobs < 1:
        p.error("--jobs must be >= 1")
    a.config = load_config(a.config)
    a.cache = a.out / "cache"
    a.figures = a.out / "figures"
    return a
