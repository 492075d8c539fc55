"""Rewrite every generated fragment of README.md and docs/*.md from its results file.

A fragment is the Markdown between ``<!-- name -->`` and ``<!-- /name -->``; the names, their
results files (docs/data/*.json) and renderers are registered in ``rtverify.report._docs``.
Re-run the experiment that writes a results file first (the file names its command), then
this script; ``tests/test_docs_fragments.py`` fails while a fragment differs from its
rendering or a results file is from older code. It also drops the lines of
docs/data/hand_typed_numbers.txt (numbers written by hand before they were generated) that are
no longer in the docs; ``tests/test_docs_numbers.py`` fails on a hand-typed number that file
does not list.

Usage: python experiments/update_docs.py [--check]
"""

from __future__ import annotations

import argparse
import sys

from rtverify._io import atomic_write_text
from rtverify.report._docs import (HAND_TYPED, check_text, doc_files, new_hand_typed,
                                   shrink_hand_typed, stale_results_files, update_text)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true",
                    help="only report differences and stale results files (exit 1 if any)")
    args = ap.parse_args(argv)
    problems = list(stale_results_files())
    cache: dict = {}
    for path in doc_files():
        text = path.read_text()
        if args.check:
            problems += [f"{path.name}: {p}" for p in check_text(text)]
            continue
        new = update_text(text, cache=cache)
        if new != text:
            atomic_write_text(path, new)
            print(f"updated {path}")
    if args.check:
        problems += [f"hand-typed number (not in {HAND_TYPED}): {ln}" for ln in new_hand_typed()]
    else:
        dropped = shrink_hand_typed()
        if dropped:
            print(f"{HAND_TYPED}: dropped {dropped} line(s) no longer in the docs")
    for p in problems:
        print(p, file=sys.stderr)
    return 1 if problems and args.check else 0


if __name__ == "__main__":
    raise SystemExit(main())
