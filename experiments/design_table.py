"""Design table for the README: PD, H∞ and H2 designs for ω0 ∈ {100, 200, …, 1000} rad/s.

Reproduces §4 of "Robust control of mechanical systems: a computational design study":
ρ, controller orders/dimensions (paper: 2, 6, 8), nominal bandwidths, verified norms and the
time per design.  Prints a markdown table on stdout and writes ``design_table.csv``
atomically into ``--out``.

Usage: python experiments/design_table.py [--out DIR] [--data FILE] [--omega0 100 200 ...]

``--data docs/data/design_table.json`` writes the results file of the README's design table
(``python experiments/update_docs.py`` renders it; the docs test recomputes the designs).
"""

from __future__ import annotations

import argparse
import csv
import io
import math
import os
import sys
import tempfile

from rtverify.design import design_controller

COLUMNS = ["omega0_rad_s", "kind", "rho", "order", "dimension", "bandwidth_rad_s",
           "bandwidth_ratio", "achieved_norm", "norm_kind", "stable", "verified",
           "closed_loop_max_real_rad_s", "wall_s", "method"]


def rows(omegas):
    out = []
    for w0 in omegas:
        for kind in ("pd", "hinf", "h2"):
            r = design_controller(kind, w0)
            out.append({"omega0_rad_s": w0, "kind": kind, "rho": r.rho, "order": r.order,
                        "dimension": r.dimension, "bandwidth_rad_s": r.bandwidth_rad_s,
                        "bandwidth_ratio": r.bandwidth_rad_s / w0,
                        "achieved_norm": r.achieved_norm, "norm_kind": r.norm_kind,
                        "stable": r.stable, "verified": r.verified,
                        "closed_loop_max_real_rad_s": r.closed_loop_max_real_rad_s,
                        "wall_s": r.wall_s, "method": r.method})
    return out


def markdown(table) -> str:
    head = ("| ω0 (rad/s) | controller | ρ | order/axis | dim. | ω_b (rad/s) | ω_b/ω0 "
            "| verified norm | norm | stable | time (s) |")
    lines = [head, "|" + "---|" * 11]
    names = {"pd": "PD", "hinf": "H∞", "h2": "H2 (γ=10³)"}
    for r in table:
        rho = "–" if math.isnan(r["rho"]) else f"{r['rho']:.5f}"
        lines.append(f"| {r['omega0_rad_s']:g} | {names[r['kind']]} | {rho} | {r['order']} "
                     f"| {r['dimension']} | {r['bandwidth_rad_s']:.1f} | {r['bandwidth_ratio']:.4f} "
                     f"| {r['achieved_norm']:.5f} | {r['norm_kind']} | {r['stable']} "
                     f"| {r['wall_s']:.2f} |")
    return "\n".join(lines)


def write_csv_atomic(table, path):
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=COLUMNS)
    w.writeheader()
    for r in table:
        w.writerow(r)
    d = os.path.dirname(path) or "."
    fd, tmp = tempfile.mkstemp(dir=d, suffix=".csv")
    try:
        with os.fdopen(fd, "w", newline="") as f:
            f.write(buf.getvalue())
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None, help="output directory for design_table.csv")
    ap.add_argument("--data", default=None, metavar="FILE",
                    help="write the results file (JSON) the README's table is generated from")
    ap.add_argument("--omega0", type=float, nargs="+",
                    default=[100.0 * k for k in range(1, 11)], help="design frequencies (rad/s)")
    args = ap.parse_args(argv)
    bad = [w for w in args.omega0 if not (math.isfinite(w) and w > 0)]
    if bad:
        print(f"--omega0 values must be finite and > 0, got {bad}", file=sys.stderr)
        return 2
    table = rows(args.omega0)
    print(markdown(table))
    if args.out:
        os.makedirs(args.out, exist_ok=True)
        write_csv_atomic(table, os.path.join(args.out, "design_table.csv"))
    if args.data:
        from rtverify.report._docs import write_results_file
        write_results_file(args.data, {"rows": table},
                           script="experiments/design_table.py --data docs/data/design_table.json",
                           modules=None)     # cheap: the docs test recomputes the designs
    return 0


if __name__ == "__main__":
    sys.exit(main())
