"""docs/certify.md quotes the stiffness margins and the largest certified sample periods from
docs/data/stiffness_margins.json and docs/data/sampled_limits.json: the quoted tables must
equal tables rebuilt from those files, and the files must be consistent with themselves."""

import json
import math
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]
NAMES = {"pd": "PD", "hinf": "H∞", "h2": "H2"}


def _load(name):
    return json.loads((ROOT / "docs" / "data" / name).read_text())


def stiffness_table(res) -> str:
    lo, hi = res["stiffness_range_N_per_m"]
    t0, t1 = res["tau_m_range_s"]
    lines = [f"| design | τ_max at K_e = 10⁶ N/m | τ_max over K_e ∈ [{lo:.3g}, {hi:.3g}] N/m | "
             f"frozen box τ_m ∈ [{t0 * 1e3:.4g}, {t1 * 1e3:.4g}] ms × K_e range |",
             "|---|---:|---:|---|"]
    for r in res["rows"]:
        box = r["box_range"]
        if r["box_range_witness"]:
            w = r["box_range_witness"]
            box += (f" (witness τ_m = {w['tau_m_s'] * 1e3:.4g} ms, "
                    f"K_e = {w['stiffness_N_per_m']:.3g} N/m)")
        lines.append(f"| {NAMES[r['kind']]} | {r['tau_max_nominal_s'] * 1e3:.4g} ms | "
                     f"{r['tau_max_range_s'] * 1e3:.4g} ms (worst K_e = "
                     f"{r['worst_stiffness_N_per_m']:.3g} N/m) | {box} |")
    return "\n".join(lines)


CASES = (("tustin", 0), ("zoh", 0), ("tustin", 1))


def _cell(r):
    T = r["sample_period_s"]
    if T is None or (isinstance(T, float) and math.isnan(T)):
        return f"none certified ({r['status_above']} at {r['bracket_s'][1] * 1e3:.3g} ms)"
    return f"{T * 1e3:.4g} ms ({1 / T:.0f} Hz; {r['status_above']} at {r['bracket_s'][1] * 1e3:.4g} ms)"


def sampled_table(res) -> str:
    lines = ["| design | Tustin (prewarped at ω0), d = 0 | exact ZOH, d = 0 | Tustin, d = 1 |",
             "|---|---|---|---|"]
    kinds = []
    for r in res["rows"]:
        if r["kind"] not in kinds:
            kinds.append(r["kind"])
    for k in kinds:
        cells = []
        for method, d in CASES:
            row = [r for r in res["rows"] if r["kind"] == k and r["discretisation"] == method
                   and r["delay_samples"] == d][0]
            cells.append(_cell(row))
        lines.append(f"| {NAMES[k]} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _quoted(tag):
    text = (ROOT / "docs" / "certify.md").read_text()
    return re.search(rf"<!-- {tag} -->\n(.*?)\n<!-- /{tag} -->", text, re.S).group(1)


def test_docs_stiffness_table_matches_the_results_file():
    res = _load("stiffness_margins.json")
    assert _quoted("stiffness-margins") == stiffness_table(res)
    for r in res["rows"]:
        # the margin over the K_e range is never larger than the nominal one
        assert r["tau_max_range_s"] <= r["tau_max_nominal_s"] * (1 + 1e-9)
        # a frozen box is unstable iff its upper tau end exceeds the certified margin
        tau_hi = res["tau_m_range_s"][1]
        assert (r["box_range"] == "unstable") == (r["tau_max_range_s"] < tau_hi)


def test_docs_sampled_table_matches_the_results_file():
    res = _load("sampled_limits.json")
    assert _quoted("sampled-limits") == sampled_table(res)
    for r in res["rows"]:
        lo, hi = r["bracket_s"]
        if r["sample_period_s"] is not None:
            assert lo == r["sample_period_s"] and hi <= lo * (1 + 1.5 * res["rtol"])
