"""Cross-check the largest certified sample periods (docs/data/sampled_limits.json) in simulation.

For every row of the certificate's results file whose upper bracket end is proved unstable
(an eigenvalue of the sampled loop certified outside the unit disk), the nonlinear closed loop
with the sampled force controller (same discretisation, prewarping and delay) is simulated at
T_s = ``below`` × the largest certified T_s and at T_s = ``above`` × the upper bracket end, for
τ_m at both ends of the certified interval (2 s, nominal stiffness, no noise). Expected: stable
just below; above, the witness's frozen loop is unstable, so the run at the witness's τ_m
should grow or diverge (the configuration varies along the circle, so it need not).

Usage: python experiments/sampled_limits_check.py [--out docs/data/sampled_limits_check.json]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BELOW, ABOVE = 0.97, 1.03


def check_row(row: dict, tau_range_s, below: float = BELOW, above: float = ABOVE) -> dict:
    """Simulations of one results row below and above its limit."""
    from rtverify.certify import make_controller
    from rtverify.model import EvaluationConditions
    from rtverify.simulate import Scenario, simulate

    K = make_controller(row["kind"], row["omega0_rad_s"])
    out = {k: row[k] for k in ("kind", "omega0_rad_s", "discretisation", "prewarp_rad_s",
                               "delay_samples", "sample_period_s")}
    out["witness_tau_m_s"] = (row.get("witness_above") or {}).get("tau_m_s")
    for side, T in (("below", below * row["sample_period_s"]),
                    ("above", above * row["bracket_s"][1])):
        cond = EvaluationConditions(sample_period_s=T, delay_samples=row["delay_samples"],
                                    discretisation=row["discretisation"],
                                    prewarp_rad_s=row["prewarp_rad_s"])
        res = simulate([Scenario(K, t, conditions=cond) for t in tau_range_s])
        out[side] = {"sample_period_s": T,
                     "runs": [{"tau_m_s": t, "status": str(res.status[i]),
                               "rms_force_N": float(res.rms_force_N[i])}
                              for i, t in enumerate(tau_range_s)]}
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
        a = ", ".join(x["status"] for x in r["above"]["runs"])
        print(f"{r['kind']:5s} {r['discretisation']:6s} d={r['delay_samples']}: "
              f"T_s {r['below']['sample_period_s'] * 1e3:.4g} ms: {b} | "
              f"{r['above']['sample_period_s'] * 1e3:.4g} ms: {a}")
    if args.out:
        from rtverify.report._docs import write_results_file

        write_results_file(args.out, {"below_factor": BELOW, "above_factor": ABOVE,
                                      "tau_m_s": list(tau), "rows": rows},
                           script="python experiments/sampled_limits_check.py --out "
                                  "docs/data/sampled_limits_check.json", modules=None)
    return 0


if __name__ == "__main__":
    sys.exit(main())
