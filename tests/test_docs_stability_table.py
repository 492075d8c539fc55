"""The stability tables of README.md and docs/certify.md equal the results file written by
`python experiments/stability_table.py --out docs/data` (docs/data/stability_table.csv and
docs/data/delta.csv), at the printed precision."""

import csv
import math
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "docs" / "data"
LABEL = {"pd": ("PD", "pd"), "hinf": ("H∞", "hinf"), "h2": ("H2", "h2")}
COLS = ("omega0_max_analytic_rad_s", "omega0_max_lmi_rad_s", "omega0_max_floquet_rad_s",
        "omega0_max_simulated_rad_s", "omega0_max_no_lagged_compensation_rad_s")


def _fmt(x: str, nd: int = 0) -> str:
    v = float(x)
    if math.isnan(v):
        return "—"
    return "∞" if math.isinf(v) else f"{v:.{nd}f}"


def _csv(name):
    with open(DATA / name, newline="") as fh:
        return list(csv.DictReader(fh))


def _table_rows(text: str, header_start: str) -> dict:
    block = text[text.index(header_start):]
    rows = {}
    for line in block.splitlines()[2:]:
        line = line.strip()
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in line.strip("|").split("|")]
        rows[(cells[0], cells[1])] = cells[2:]
    return rows


@pytest.mark.parametrize("doc, header, label_index", [
    ("README.md", "| controller | τ_m (s) | analytic | LMI |", 0),
    ("docs/certify.md", "| controller | τ_m (s) | ω0 analytic | ω0 LMI |", 0),
])
def test_stability_table_matches_results_file(doc, header, label_index):
    rows = _table_rows((ROOT / doc).read_text(), header)
    data = _csv("stability_table.csv")
    assert len(data) == 15 and len(rows) == 15
    for r in data:
        key = (LABEL[r["controller"]][label_index], f"1/{1 / float(r['tau_m_s']):.0f}")
        cells = rows[key]
        assert cells[:5] == [_fmt(r[c]) for c in COLS], key
        tm = _fmt(str(1e3 * float(r["tau_max_at_omega0_400_s"])), 3)
        assert cells[5] in (tm, ""), key          # the README prints it once per controller
    # the certified limit never exceeds the frozen (analytic) one
    for r in data:
        lmi, an = float(r["omega0_max_lmi_rad_s"]), float(r["omega0_max_analytic_rad_s"])
        assert math.isnan(lmi) or lmi <= an * (1 + 1e-12)


def test_delta_table_matches_results_file():
    rows = _table_rows((ROOT / "docs" / "certify.md").read_text(),
                       "| δ reading | τ_max @ ω0=400 (ms) |")
    for r in _csv("delta.csv"):
        cells = rows[(r["reading"], _fmt(str(1e3 * float(r["tau_max_at_400_s"])), 3))]
        assert cells == [_fmt(str(1e3 * float(r["tau_max_at_800_s"])), 3),
                         _fmt(r["omega0_max_analytic_rad_s"]),
                         _fmt(r["omega0_max_floquet_rad_s"])], r["reading"]


def test_refutation_cold_run_numbers_match_results_file():
    """The cold-run figures quoted in README.md and docs/refute.md are those of
    docs/data/refute_cold_run.json, and its per-route CPU times add up."""
    import json

    d = json.loads((DATA / "refute_cold_run.json").read_text())
    readme = (ROOT / "README.md").read_text()
    refute_md = (ROOT / "docs" / "refute.md").read_text()
    for text in (readme, refute_md):
        assert f"{d['wall_s']:.0f} s" in text and f"{d['stages_s']['certify']:.0f} s" in text
    routes = d["certificate_cpu_s_by_route"]
    assert sum(r["members"] for r in routes.values()) == 84
    assert abs(sum(r["sum_s"] for r in routes.values()) - d["certificate_cpu_s_total"]) < 1.0
    nc = routes["not_certified (all four attempts)"]
    assert nc["members"] == 9 and f"{nc['sum_s']:.0f} s" in refute_md
    assert f"{routes['sdpa_gmp']['sum_s']:.0f} s" in refute_md


def test_certify_speed_rows_match_bench_results_file():
    """docs/certify.md §8 quotes this release's benchmark results file."""
    import json

    d = json.loads((DATA / "bench_certify.json").read_text())
    text = (ROOT / "docs" / "certify.md").read_text()
    names = ("hinf_lag_cover", "hinf_nominal_lag", "h2_lag_cover")
    cold = " / ".join(f"{d[f'cold_s_{n}']:.0f}" for n in names)
    hinted = " / ".join(f"{d[f'hinted_s_{n}']:.0f}" for n in names)
    assert f"{cold} s at load" in text and f"{hinted} s at load" in text
    assert all(d[f"cold_status_{n}"] == "certified" for n in names)
    assert all(d[f"hinted_route_{n}"] == "sdpa_gmp" for n in names)     # "no gain"
    assert f"{d['lmi_clarabel_s_pd']:.1f} s PD" in text


def test_floquet_column_agrees_with_the_limit_command():
    """The table's batched Floquet column (one batch for all rows, brackets from the analytic
    limit) against `omega0_limit_floquet`, the route of the `limit` command (its own bracket),
    at PD, τ_m = 1/800 s, where the two once differed by 6 rad/s."""
    from rtverify.certify import omega0_limit_floquet

    row = next(r for r in _csv("stability_table.csv")
               if r["controller"] == "pd" and math.isclose(float(r["tau_m_s"]), 1 / 800))
    w, _ = omega0_limit_floquet("pd", 1 / 800)
    assert abs(float(row["omega0_max_floquet_rad_s"]) - w) < 0.1, (row, w)
