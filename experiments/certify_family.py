"""Run the decided robust-stability certificate on the seeded multi-time-scale family.

Prints the counts (false certificates, truly stable certified, traps refuted) per route and
writes them to ``--out`` (JSON, written atomically) for the docs; the truth is 50-digit
roots on a (τ_m, κ') grid (``rtverify.certify.family.truth_unstable``).

Usage: python experiments/certify_family.py [--n 30] [--seed 11] [--out FILE]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time

from rtverify.certify import certify_loop, frozen_box_certificate, kappa_range
from rtverify.certify.family import family, truth_unstable

BOX = (1 / 800, 1 / 200)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=30, help="family size (>= 3)")
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--out", default=None, help="JSON results file")
    args = ap.parse_args(argv)
    if args.n < 3:
        print("error: argument --n must be >= 3", file=sys.stderr)
        return 2
    kap = kappa_range()
    rows = []
    for i, m in enumerate(family(args.n, seed=args.seed)):
        t0 = time.perf_counter()
        truth = truth_unstable(m.controller, BOX, kap)
        fr = frozen_box_certificate(m.controller, BOX, kap)
        full = certify_loop(m.controller, BOX)
        rows.append({"kind": m.kind, "order": m.controller.order, "truth_unstable": truth,
                     "frozen": fr.status, "decision": full.status,
                     "lmi": full.routes.get("lmi_rate", {}).get("status"),
                     "lmi_route": full.routes.get("lmi_rate", {}).get("route"),
                     "wall_s": time.perf_counter() - t0})
        print(f"[{i + 1}/{args.n}] {m.kind:20s} order {m.controller.order} truth "
              f"{'unstable' if truth else 'stable':8s} frozen {fr.status:13s} decision "
              f"{full.status:13s} ({rows[-1]['wall_s']:.1f} s)", flush=True)
    stable = [r for r in rows if not r["truth_unstable"]]
    traps = [r for r in rows if r["truth_unstable"]]
    counts = {
        "n": len(rows), "seed": args.seed, "truly_stable": len(stable), "traps": len(traps),
        "false_certificates_frozen": sum(r["frozen"] == "certified" for r in traps),
        "false_certificates_decision": sum(r["decision"] == "certified" for r in traps),
        "stable_certified_frozen": sum(r["frozen"] == "certified" for r in stable),
        "stable_certified_decision": sum(r["decision"] == "certified" for r in stable),
        "traps_unstable_decision": sum(r["decision"] == "unstable" for r in traps),
        "not_certified_decision": sum(r["decision"] == "not_certified" for r in rows),
        "median_wall_s": sorted(r["wall_s"] for r in rows)[len(rows) // 2],
    }
    print(json.dumps(counts, indent=1))
    if args.out:
        d = os.path.dirname(os.path.abspath(args.out))
        fd, tmp = tempfile.mkstemp(dir=d, suffix=".tmp")
        with os.fdopen(fd, "w") as fh:
            json.dump({"counts": counts, "rows": rows}, fh, indent=1)
        os.replace(tmp, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
