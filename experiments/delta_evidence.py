"""First evidence on the δ ambiguity of paper Sec. 4: PD at ω0 = 300 and 400 rad/s,
τ_m = 1/400 s, with the literal δ = 10³ rad/s and with a large δ = 10⁶ rad/s.

Usage: python experiments/delta_evidence.py [--json]
"""

from __future__ import annotations

import argparse
import json

from rtverify.controller import pd_controller
from rtverify.simulate import Scenario, simulate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    cases = [(w, d) for w in (300.0, 400.0) for d in (1e3, 1e6)]
    res = simulate([Scenario(pd_controller(w, d), 1 / 400, f"{w:g}/{d:g}") for w, d in cases])
    rows = []
    for i, (w, d) in enumerate(cases):
        r = res.row(i)
        rows.append({"omega0_rad_s": w, "delta_rad_s": d, **r})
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
