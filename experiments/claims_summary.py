"""The paper's claims as checked by ``rtverify reproduce``, with the numbers the README and
docs/study.md quote, from the results of one reproduce run.

Reads ``OUT/results/claims.csv`` and ``OUT/results/sweeps.csv`` of ``rtverify reproduce --out
OUT`` (or ``experiments/bench_reproduce.py --out OUT``) and writes the results file of the
claims fragments: every claim's verdict, the RMS errors at ω0 = 400 rad/s, τ_m = 1/400 s per
design of the ω0 sweep, and the change for θ2 = 5 instead of 10 (H∞, ω0 = 400 rad/s).

Usage: python experiments/claims_summary.py OUT [--data docs/data/claims.json]
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path

#: The code of the reproduce run whose claims this summarises (recorded as its code version:
#: the docs test fails when claims.json is from older code).
MODULES = ("rtverify.pipeline._reproduce",)


def compute(out: Path) -> dict:
    """The claims summary of the reproduce run in ``out`` (see the module docstring)."""
    import pandas as pd

    claims = pd.read_csv(out / "results" / "claims.csv")
    sw = pd.read_csv(out / "results" / "sweeps.csv")
    om = sw[(sw["sweep"] == "omega0") & (sw["omega0_rad_s"] == 400.0)
            & ((sw["tau_m_s"] - 1 / 400).abs() < 1e-12)]
    at400 = {r["variant"]: {"controller": r["controller"], "rms_force_N": float(r["rms_force_N"]),
                            "rms_position_m": float(r["rms_position_m"]),
                            "status": r["status"], "contact_lost": bool(r["contact_lost"])}
             for _, r in om.iterrows()}
    th = sw[(sw["sweep"] == "theta2") & (sw["variant"] == "hinf") & (sw["omega0_rad_s"] == 400.0)]
    th = th.set_index("theta2_kg_m")
    theta2 = None
    if 5.0 in th.index and 10.0 in th.index:
        theta2 = {"rms_position_change": float(th.loc[5.0, "rms_position_m"]
                                               / th.loc[10.0, "rms_position_m"] - 1),
                  "rms_force_change": float(th.loc[5.0, "rms_force_N"]
                                            / th.loc[10.0, "rms_force_N"] - 1)}
    # PD ≈ H∞ better than H2: median RMS force ratios over the ω0 where all three work
    # (stable and in contact), as the claims check counts them
    o = sw[(sw["sweep"] == "omega0") & ((sw["tau_m_s"] - 1 / 400).abs() < 1e-12)
           & (sw["status"] == "stable") & ~sw["contact_lost"].astype(bool)]
    piv = o[o["variant"].isin(["pd", "hinf", "h2"])].pivot_table(
        index="omega0_rad_s", columns="variant", values="rms_force_N").dropna()
    ratios = ({"hinf_over_pd": float((piv["hinf"] / piv["pd"]).median()),
               "h2_over_pd": float((piv["h2"] / piv["pd"]).median()), "n_omega0": len(piv)}
              if len(piv) else None)
    return {"verdicts": dict(zip(claims["claim_id"], claims["verdict"])),
            "force_ratios": ratios,
            "evidence": dict(zip(claims["claim_id"], claims["evidence"])),
            "at_400": at400, "theta2_hinf_400": theta2}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path, help="output directory of the reproduce run")
    ap.add_argument("--data", default=None, metavar="FILE", help="write the results file")
    a = ap.parse_args(argv)
    if not (a.out / "results" / "claims.csv").is_file():
        print(f"error: argument out: no results/claims.csv in {a.out}", file=sys.stderr)
        return 2
    # the run must be from the current code: its cache log records the code salt of each run
    runs = a.out / "cache" / "runs.jsonl"
    last = json.loads(runs.read_text().splitlines()[-1]) if runs.is_file() else {}
    from rtverify.study._spec import code_salt
    if a.data and last.get("salt") != code_salt():
        print(f"error: argument out: the last run in {a.out} was made by other code than the "
              "current one (its cache/runs.jsonl salt differs); re-run rtverify reproduce",
              file=sys.stderr)
        return 2
    res = compute(a.out)
    root = Path(__file__).resolve().parents[1]
    # the run's commit, as its report's provenance box records it
    prov = a.out / "report" / "generated" / "provenance.tex"
    m = re.search(r"git commit \\texttt\{([0-9a-f]+)\}(,? \\textbf\{with uncommitted changes\})?",
                  prov.read_text()) if prov.is_file() else None
    res["commit_of_the_run"] = m.group(1) if m else None
    res["run_had_uncommitted_changes"] = bool(m and m.group(2))
    print(json.dumps({k: v for k, v in res.items() if k != "evidence"}, indent=1,
                     ensure_ascii=False, default=lambda x: None if isinstance(x, float)
                     and math.isnan(x) else x))
    if a.data:
        sys.path.insert(0, str(root))
        from rtverify.report._docs import write_results_file
        write_results_file(a.data, res, script="experiments/claims_summary.py OUT --data "
                           "docs/data/claims.json (OUT: the output of rtverify reproduce)",
                           modules=MODULES)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
