"""Audit of the verifier's guarantees: false certificates, refusals and the bad-input table.

1. Lag margins: the seeded family ``rtverify.certify.family.random_controllers(N, seed)``
   (orders 1-6, tame PD times lead/lag and low-pass sections, random similarity bases), each
   on a κ' interval (the whole range, a sub-interval or one configuration), checked by
   ``audit_margin`` against 50-digit mpmath roots: false certificates (0 required),
   refusals (``not_certified``), ``unstable_nominal`` verdicts, and the float route's
   overestimates.
2. The bad-input table of ``experiments/misuse_cases.py`` (the cases ``tests/test_misuse.py``
   runs).

Writes ``docs/data/audit.json`` (the README's "What is guaranteed" numbers come from it and
``tests/test_readme_audit.py`` checks them) and prints both tables::

    python experiments/audit.py --n 2000 --seed 2026 --jobs 2
"""

from __future__ import annotations

import argparse
import collections
import importlib.util
import json
import math
import os
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "docs" / "data" / "audit.json"


def _misuse():
    spec = importlib.util.spec_from_file_location("misuse_cases", ROOT / "experiments" /
                                                  "misuse_cases.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules["misuse_cases"] = mod
    spec.loader.exec_module(mod)
    return mod


def margins(n: int, seed: int, jobs: int, compute: bool = True) -> dict:
    """Run the margin audit on ``n`` members; returns the summary and the compact rows.

    With ``compute=False`` only the members already in the checkpoint file are summarised
    (an audit cut short: ``n_controllers`` then says how many of the ``n_planned`` ran)."""
    t0 = time.perf_counter()
    # checkpoint: one JSON line per finished member, so an interrupted audit resumes
    part = OUT.with_name(f"audit_margins_{seed}.partial.jsonl")
    done = {}
    if part.is_file():
        for line in part.read_text().splitlines():
            try:
                r = json.loads(line)
            except json.JSONDecodeError:      # a line cut by a kill
                continue
            done[r["index"]] = r
    todo = [(seed, i) for i in range(n) if i not in done] if compute else []
    with open(part, "a") as fh:
        if jobs > 1:
            with ProcessPoolExecutor(jobs) as pool:
                for r in pool.map(_audit_index, todo, chunksize=4):
                    done[r["index"]] = r
                    fh.write(json.dumps(r) + "\n")
                    fh.flush()
        else:
            for a in todo:
                r = _audit_index(a)
                done[r["index"]] = r
                fh.write(json.dumps(r) + "\n")
                fh.flush()
    recs = [done[i] for i in range(n) if i in done]
    wall = time.perf_counter() - t0
    status = collections.Counter(r["status"] for r in recs)
    by_order = {str(k): dict(collections.Counter(r["status"] for r in recs if r["order"] == k))
                for k in range(1, 7)}
    cert = [r for r in recs if r["status"] == "certified"]
    summary = {
        "n_controllers": len(recs), "n_planned": n, "seed": seed,
        "indices": "all" if len(recs) == n else f"{len(recs)} of 0..{n - 1}",
        "false_certificates": sum(r["false_certificate"] for r in recs),
        "certified": status.get("certified", 0),
        "certified_finite": sum(math.isfinite(r["tau_max_s"]) for r in cert),
        "certified_infinite": sum(math.isinf(r["tau_max_s"]) for r in cert),
        "refused_not_certified": status.get("not_certified", 0),
        "unstable_nominal": status.get("unstable_nominal", 0),
        "by_order": by_order,
        "float_samples": sum(r["float_samples"] for r in recs),
        "float_over": sum(r["float_over"] for r in recs),
        "float_inf_missed": sum(r["float_inf_missed"] for r in recs),
        "float_over_rel_max": max((r["float_over_rel"] for r in recs), default=0.0),
        "wall_s": wall, "jobs": jobs,
        "false": [r for r in recs if r["false_certificate"]],
    }
    rows = [[r["index"], r["order"], r["status"], int(r["false_certificate"]),
             r["float_over"], r["float_inf_missed"], r["float_samples"]] for r in recs]
    return {"summary": summary, "rows": rows,
            "row_columns": ["index", "order", "status", "false_certificate", "float_over",
                            "float_inf_missed", "float_samples"]}


def _audit_index(args):
    seed, i = args
    from rtverify.certify.family import audit_margin, random_controller
    return audit_margin(random_controller(seed, i), seed)


def misuse_table() -> dict:
    mod = _misuse()
    with tempfile.TemporaryDirectory() as d:
        rows = [mod.run_case(c, Path(d) / c.id) for c in mod.CASES]
    for r in rows:
        r.pop("wall_s", None)
    kinds = collections.Counter(r["kind"] for r in rows)
    return {"n_cases": len(rows), "by_kind": dict(kinds), "as_required": sum(r["ok"] for r in rows),
            "rows": rows}


def readme_table(data: dict) -> str:
    """The README's "What is guaranteed" table: its docs fragment ``audit-table``
    (tests/test_readme_audit.py checks it)."""
    from rtverify.report._docs import render_fragment

    return render_fragment("audit-table", results=data).strip()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=2000, help="controllers in the margin audit")
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--out", default=str(OUT))
    ap.add_argument("--no-compute", action="store_true",
                    help="summarise the checkpointed members only (an audit cut short)")
    ap.add_argument("--markdown", action="store_true",
                    help="only print the README table from --out")
    ap.add_argument("--skip-margins", action="store_true",
                    help="only the bad-input table (keeps the margin part of --out)")
    a = ap.parse_args(argv)
    out = Path(a.out)
    data = json.loads(out.read_text()) if out.is_file() else {}
    if a.markdown:
        print(readme_table(data))
        return 0
    if not a.skip_margins:
        data["margins"] = margins(a.n, a.seed, a.jobs, compute=not a.no_compute)
    data["misuse"] = misuse_table()
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".tmp")
    tmp.write_text(json.dumps(data, indent=1, allow_nan=True) + "\n")
    os.replace(tmp, out)
    if not a.skip_margins and data["margins"]["summary"]["n_controllers"] == a.n:
        OUT.with_name(f"audit_margins_{a.seed}.partial.jsonl").unlink(missing_ok=True)
    s = data["margins"]["summary"]
    print(f"lag margins over kappa intervals: {s['n_controllers']} controllers (seed {s['seed']})")
    print(f"  false certificates {s['false_certificates']}; certified {s['certified']} "
          f"({s['certified_finite']} finite, {s['certified_infinite']} infinite); refused "
          f"(not_certified) {s['refused_not_certified']}; unstable_nominal "
          f"{s['unstable_nominal']}")
    for k, v in s["by_order"].items():
        print(f"  order {k}: {v}")
    print(f"  float route: {s['float_over']} of {s['float_samples']} samples above the truth "
          f"(largest {s['float_over_rel_max']:.2g} relative), {s['float_inf_missed']} infinite "
          f"where finite")
    m = data["misuse"]
    print(f"bad-input table: {m['as_required']}/{m['n_cases']} as required ({m['by_kind']})")
    for r in m["rows"]:
        print(f"  {'ok ' if r['ok'] else 'BAD'} {r['kind']:4s} {r['what'][:46]:46s} "
              f"{r['outcome']:12s} {r['message'][:100]}")
    return 0 if s["false_certificates"] == 0 and m["as_required"] == m["n_cases"] else 1


if __name__ == "__main__":
    sys.exit(main())
