"""Cross-check the largest certified sample periods (docs/data/sampled_limits.json) in simulation.

For every row of the certificate's results file whose upper bracket end is proved unstable
(an eigenvalue of the sampled loop certified outside the unit disk), the nonlinear closed loop
with the sampled force controller (same discretisation, prewarping and delay) is simulated at
T_s = ``below`` × the largest certified T_s and at T_s = f × the upper bracket end for the
factors f of ``ABOVE`` in turn (until a run is not stable), for τ_m at both ends of the
certified interval (2 s, nominal stiffness, no noise). Expected: stable just below; above,
the witness's *frozen* loop (at one configuration) is unstable, but the configuration varies
along the circle, so the run need not grow at once: the first factor at which it does is the
simulated counterpart of the certified limit.

Usage: python experiments/sampled_limits_check.py [--out docs/data/sampled_limits_check.json]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BELOW, ABOVE = 0.97, (1.03, 1.1, 1.25, 1.5, 2.0, 3.0)


def check_row(row: dict, tau_range_s, below: float = BELOW, above: float = ABOVE) -> dict:
    """Simulations of one results row below and above its limit."""
    from rtverify.certify import make_controller
    from rtverify.model import EvaluationConditions
    from rtverify.simulate import Scenario, simulate

    K = make_controller(row["kind"], row["omega0_rad_s"])
    out = {k: row[k] for k in ("kind", "omega0_rad_s", "discretisation", "prewarp_rad_s",
                               "delay_samples", "sample_period_s")}
    out["witness_tau_m_s"] = (row.get("witness_above") or {}).get("tau_m_s")
    def run(T):
        cond = EvaluationConditions(sample_period_s=T, delay_samples=row["delay_samples"],
                                    discretisation=row["discretisation"],
                                    prewarp_rad_s=row["prewarp_rad_s"]
                                    if row["prewarp_rad_s"] is None
                                    or row["prewarp_rad_s"] < math.pi / T else None)
        res = simulate([Scenario(K, t, conditions=cond) for t in tau_range_s])
        return {"sample_period_s": T, "prewarp_rad_s": cond.prewarp_rad_s,
                "runs": [{"tau_m_s": t, "status": str(res.status[i]),
                          "rms_force_N": float(res.rms_force_N[i])}
                         for i, t in enumerate(tau_range_s)]}

    out["below"] = run(below * row["sample_period_s"])
    out["above"] = []
    for f in above:
        r = run(f * row["bracket_s"][1])
        r["factor"] = f
        out["above"].append(r)
        if any(x["status"] != "stable" for x in r["runs"]):
            break
    first = next((r for r in out["above"] if any(x["status"] != "stable" for x in r["runs"])),
                 None)
    out["first_unstable_factor"] = None if first is None else first["factor"]
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default=str(ROOT / "docs" / "data" / "sampled_limits.json"))
    ap.add_argument("--out", default=None, help="JSON results file")
    args = ap.parse_args(argv)
    data = json.loads(Path(args.data).read_text())
    tau = tuple(data["tau_m_range_s"])
    rows = [check_row(r, tau) for r in data["rows"] if r["status_above"] == "unstable"]
    for r in rows:
        b = ", ".join(x["status"] for x in r["below"]["runs"])
        last = r["above"][-1]
        a = ", ".join(x["status"] for x in last["runs"])
        print(f"{r['kind']:5s} {r['discretisation']:6s} d={r['delay_samples']}: "
              f"T_s {r['below']['sample_period_s'] * 1e3:.4g} ms: {b} | first not stable at "
              f"{r['first_unstable_factor']} x bracket ({last['sample_period_s'] * 1e3:.4g} ms:"
              f" {a})")
    if args.out:
        from rtverify.report._docs import write_results_file

        write_results_file(args.out, {"below_factor": BELOW, "above_factor": ABOVE,
                                      "tau_m_s": list(tau), "rows": rows},
                           script="python experiments/sampled_limits_check.py --out "
                                  "docs/data/sampled_limits_check.json", modules=None)
    return 0


if __name__ == "__main__":
    sys.exit(main())
