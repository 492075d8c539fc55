"""The README's "What is guaranteed" numbers equal docs/data/audit.json (written by
experiments/audit.py), and the file's summary equals a recount of its own rows."""

import collections
import json
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
AUDIT = json.loads((ROOT / "docs" / "data" / "audit.json").read_text())


def _readme_table():
    text = (ROOT / "README.md").read_text()
    sec = text[text.index("## What is guaranteed"):]
    sec = sec[:sec.index("\n## ", 5)]
    rows = {}
    for line in sec.splitlines():
        m = re.match(r"^\| ([^|]+?) \| ([0-9][0-9,.]*(?:e-?\d+)?) \|", line)
        if m:
            rows[m.group(1)] = float(m.group(2).replace(",", ""))
    return rows, sec


def test_summary_is_a_recount_of_the_rows():
    m = AUDIT["margins"]
    cols = m["row_columns"]
    rows = [dict(zip(cols, r)) for r in m["rows"]]
    s = m["summary"]
    st = collections.Counter(r["status"] for r in rows)
    assert s["n_controllers"] == len(rows) == len({r["index"] for r in rows})
    assert s["false_certificates"] == sum(r["false_certificate"] for r in rows) == 0
    assert s["certified"] == st["certified"]
    assert s["certified_finite"] + s["certified_infinite"] == s["certified"]
    assert s["refused_not_certified"] == st["not_certified"]
    assert s["unstable_nominal"] == st["unstable_nominal"]
    assert s["float_over"] == sum(r["float_over"] for r in rows)
    assert s["float_inf_missed"] == sum(r["float_inf_missed"] for r in rows)
    assert s["float_samples"] == sum(r["float_samples"] for r in rows)
    for k, v in s["by_order"].items():
        assert v == dict(collections.Counter(r["status"] for r in rows if r["order"] == int(k)))
    mi = AUDIT["misuse"]
    assert mi["as_required"] == sum(r["ok"] for r in mi["rows"]) == mi["n_cases"]


def test_readme_numbers_come_from_the_audit_file():
    rows, sec = _readme_table()
    s, mi = AUDIT["margins"]["summary"], AUDIT["misuse"]
    want = {
        "controllers audited": s["n_controllers"],
        "false certificates": s["false_certificates"],
        "certified, finite margin": s["certified_finite"],
        "certified, infinite margin": s["certified_infinite"],
        "refused (`not_certified`)": s["refused_not_certified"],
        "`unstable_nominal` (design loop not Hurwitz, all true)": s["unstable_nominal"],
        "float margins checked": s["float_samples"],
        "float margins above the truth (> 10⁻⁶ relative)": s["float_over"],
        "float margins infinite where the truth is finite": s["float_inf_missed"],
        "bad-input cases (CLI / API / TOML)": mi["n_cases"],
        "bad-input cases handled as required": mi["as_required"],
    }
    assert set(want) <= set(rows), sorted(set(want) - set(rows))
    for k, v in want.items():
        assert rows[k] == v, (k, rows[k], v)
    kinds = mi["by_kind"]
    assert f"{kinds['cli']} CLI, {kinds['api']} API and {kinds['toml']} TOML" in sec
    assert f"{s['float_over_rel_max']:.1e}" in sec
