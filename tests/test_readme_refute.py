"""The README's refutation table and verdict factors equal the generated refutation table
(paper/refute_table.tex, written by `rtverify refute` with the current code), at the README's
printed precision."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _tex_rows():
    """(order, RMS force, RMS pos, tau_max, omega_b) per rank, both groups of the table."""
    groups, cur = [], None
    for line in (ROOT / "paper" / "refute_table.tex").read_text().splitlines():
        if line.startswith("\\multicolumn"):
            cur = []
            groups.append(cur)
        num = r"(?:\\num\{)?([-+.\deE]+)\}?"       # siunitx S cell (or \num{})
        m = re.match(rf"^(\d+) & .* & (\d+) & {num} & {num} & {num} & {num} \\\\$", line)
        if m and cur is not None:
            cur.append([int(m.group(2))] + [float(m.group(i)) for i in range(3, 7)])
    return groups


def _readme_rows():
    """(label, [order, RMS force, RMS pos, tau_max, omega_b]) per README row, and the text."""
    text = (ROOT / "README.md").read_text()
    block = text[text.index("| rank | design | order | worst RMS force (N)"):]
    rows = []
    for line in block.splitlines()[2:]:
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in line.strip("|").split("|")]
        rows.append((cells[1], [int(cells[2])] + [float(c) for c in cells[3:7]]))
    return rows, text


def _close(a, b, rel):
    return abs(a - b) <= rel * max(abs(a), abs(b))


def test_readme_refutation_table_matches_the_generated_table():
    (main, capped), (readme, text) = _tex_rows(), _readme_rows()
    assert len(readme) == len(main)
    for (_, r), t in zip(readme, main):
        assert r[0] == t[0]
        # each table rounds to 3-4 significant digits; agree within that
        for a, b in zip(r[1:], t[1:]):
            assert _close(a, b, 6e-3), (r, t)
    pd = next(t[1] for (label, _), t in zip(readme, main) if "baseline" in label)
    best_hinf = min(t[1] for (label, _), t in zip(readme, main) if "H∞" in label)
    factor = float(re.search(r"error ([\d.]+)×\s*lower than the best certified paper PD",
                             text).group(1))
    factor_bw = float(re.search(r"paper PD, and ([\d.]+)× lower at equal", text).group(1))
    assert _close(factor, pd / best_hinf, 1e-2)
    assert _close(factor_bw, pd / capped[0][1], 1e-2)
