"""First evidence on the δ ambiguity of paper Sec. 4: PD at ω0 = 300 and 400 rad/s,
τ_m = 1/400 s, with the literal δ = 10³ rad/s and with a large δ = 10⁶ rad/s.

Usage: python experiments/delta_evidence.py [--json] [--data FILE]

``--data docs/data/delta_evidence.json`` writes the results file of the README's table
(``python experiments/update_docs.py`` renders it; the docs test recomputes it).
"""

from __future__ import annotations

import argparse
import json

from rtverify.controller import pd_controller
from rtverify.simulate import Scenario, simulate


#: (ω0 rad/s, δ rad/s) of the table, at τ_m = 1/400 s.
CASES = [(w, d) for w in (300.0, 400.0) for d in (1e3, 1e6)]
KEYS = ("status", "contact_lost", "rms_position_m", "rms_force_N", "max_force_N")


def compute() -> list[dict]:
    """One row per case: ω0, δ and the simulation row's status and metrics."""
    res = simulate([Scenario(pd_controller(w, d), 1 / 400, f"{w:g}/{d:g}") for w, d in CASES])
    return [{"omega0_rad_s": w, "delta_rad_s": d, **res.row(i)} for i, (w, d) in enumerate(CASES)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print the rows as JSON")
    ap.add_argument("--data", default=None, metavar="FILE", help="write the results file")
    args = ap.parse_args()
    rows = compute()
    if args.data:
        from rtverify.report._docs import write_results_file
        write_results_file(args.data, {"tau_m_s": 1 / 400, "rows": [
            {"omega0_rad_s": r["omega0_rad_s"], "delta_rad_s": r["delta_rad_s"],
             **{k: r[k] for k in KEYS}} for r in rows]},
            script="experiments/delta_evidence.py --data docs/data/delta_evidence.json",
            modules=None)     # cheap: the docs test recomputes it
    if args.json:
        print(json.dumps(rows))
        return
    print("| ω0 (rad/s) | δ (rad/s) | stable | contact lost | RMS pos. (µm) | RMS force (N) | max force (N) |")
    print("|---:|---:|:---:|:---:|---:|---:|---:|")
    for r in rows:
        f = (lambda x, s=1.0: "—" if x is None else f"{x * s:.3f}")
        print(f"| {r['omega0_rad_s']:g} | {r['delta_rad_s']:.0e} | {'yes' if r['stable'] else 'no'} | "
              f"{'yes' if r['contact_lost'] else 'no'} | {f(r['rms_position_m'], 1e6)} | "
              f"{f(r['rms_force_N'])} | {f(r['max_force_N'])} |")


if __name__ == "__main__":
    main()
