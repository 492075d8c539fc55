"""The compiled report, read back from the PDF: what a referee would check by eye.

Uses the PDF of the shared tiny ``reproduce`` run (conftest.py), which includes the
refutation section rendered from the committed results. Skipped only when TeX is absent
(CI installs it).
"""

import re
from pathlib import Path

import pypdf          # the `test` extra
import pytest

from rtverify.report import latexmk_available

pytestmark = pytest.mark.skipif(not latexmk_available(),
                                reason="latexmk/pdflatex not installed (CI installs them)")

NUM = r"-?\d+(?:\.\d+)?"


@pytest.fixture(scope="module")
def report(tiny_run):
    """(full text, list of page texts, report directory) of the compiled PDF."""
    out, res = tiny_run
    assert res.report.status == "compiled", res.report.message + "\n" + res.report.log_tail
    pages = [p.extract_text() for p in pypdf.PdfReader(res.report.pdf).pages]
    return "\n".join(pages), pages, out / "report"


def _section_titles(rep_dir: Path) -> list[str]:
    titles = []
    for name in ("main.tex", "refute_section.tex"):
        f = rep_dir / name
        if f.is_file():
            titles += re.findall(r"^\\section\{([^}]*)\}", f.read_text("utf-8"), re.M)
    return titles


def _sections(text: str, titles: list[str]) -> dict:
    """Section title -> its text (from its heading to the next heading)."""
    starts = []
    for i, t in enumerate(titles, 1):
        loose = r"\s*".join(re.escape(ch) for ch in t.replace(" ", ""))  # spaces may be lost
        m = re.search(rf"^{i}\s*{loose}\s*$", text, re.M)
        assert m, f"section heading {i} {t!r} not found in the PDF text"
        starts.append((m.start(), m.end(), t))
    assert [s for s, _, _ in starts] == sorted(s for s, _, _ in starts)
    out = {}
    for j, (_, end, t) in enumerate(starts):
        stop = starts[j + 1][0] if j + 1 < len(starts) else len(text)
        out[t] = text[end:stop]
    return out


def test_every_section_has_its_content(report):
    text, _, rep_dir = report
    titles = _section_titles(rep_dir)
    assert "Claims of the paper" in titles and "Refutation attempt" in titles
    secs = _sections(text, titles)
    for t, body in secs.items():
        prose = re.sub(r"(Table|Figure)\s*\d+:.*", "", body)     # captions don't count
        assert len(prose.split()) >= 15, f"section {t!r} is (nearly) empty"
    # the claims table sits in its own section, not floated into the next one
    assert re.search(r"Table\s*\d+:\s*The\s*paper.s\s*claims", secs["Claims of the paper"])
    # and every section says where its numbers come from
    for t in titles[1:]:
        if t != "Findings":
            assert "Source:" in secs[t], t


def test_no_replacement_glyphs_or_unresolved_references(report):
    text, _, rep_dir = report
    for bad in ("¿", "\ufffd", "??", "exttt"):     # exttt: a macro eaten by a tab
        assert bad not in text, f"{bad!r} in the PDF text"
    log = (rep_dir / "main.log").read_text("utf-8", errors="replace")
    assert not re.search(r"Reference `[^']*' on page \d+ undefined", log)


def test_no_issue_numbers_or_code_identifiers(report):
    text, _, _ = report
    assert not re.search(r"\bissues?\b", text, re.I)
    for pattern in (r"[A-Za-z0-9]_[A-Za-z0-9]",           # snake_case names
                    r"\b[a-z][a-z0-9]*\[\w+=",             # member ids such as pd[delta...=
                    r"\w+=\d", r"rad_s|_rad\b"):
        m = re.search(pattern, text)
        assert m is None, f"code identifier in the PDF: {text[max(0, m.start() - 40):m.end() + 40]!r}"


def _refs(text: str) -> set[tuple[str, int]]:
    """(kind, number) of every reference to this report's tables and figures."""
    out = set()
    for m in re.finditer(r"(Tables?|Figures?|Figs?\.)\s+((?:\d+[a-z]?(?:,\s*|\s+and\s+|–|-)?)+)",
                         text):
        before, after = text[max(0, m.start() - 12):m.start()], text[m.end():m.end() + 13]
        if "paper" in before or after.startswith("of the paper") or before.endswith("§"):
            continue                                     # the paper's own tables and figures
        kind = "table" if m.group(1).startswith("Table") else "figure"
        for n in re.findall(r"\d+", m.group(2)):
            out.add((kind, int(n)))
    return out


def test_every_referenced_table_and_figure_exists(report):
    text, _, _ = report
    captions = {("table", int(n)) for n in re.findall(r"^Table\s*(\d+):", text, re.M)}
    captions |= {("figure", int(n)) for n in re.findall(r"^Figure\s*(\d+):", text, re.M)}
    assert len([c for c in captions if c[0] == "table"]) >= 6
    assert len([c for c in captions if c[0] == "figure"]) >= 6
    refs = _refs(text)
    assert len(refs) >= 8
    assert refs <= captions, f"referenced but missing: {sorted(refs - captions)}"


def _table_text(text: str, caption_start: str) -> str:
    """Text of the table whose caption starts with ``caption_start``, up to the next table."""
    loose = r"\s*".join(re.escape(w) for w in caption_start.split())
    i = re.search(rf"^Table\s*\d+:\s*{loose}", text, re.M).start()
    j = text.find("\nTable ", i + 1)
    return text[i:j if j > 0 else len(text)]


def _row(table_text: str, first: str) -> list[str]:
    """Cells of the row whose first cell is ``first`` (flags stripped, 'div.' kept)."""
    m = re.search(rf"^{re.escape(first)}\s+(.*)$", table_text, re.M)
    assert m, f"no row {first!r} in {table_text[:200]!r}"
    return [re.sub(r"[a-z]$", "", c) if c != "div." else c for c in m.group(1).split()]


def _close(a: str, b: str) -> bool:
    """Equal at the printed precision of both strings."""
    def half_ulp(s):
        return 0.5 * 10 ** -(len(s.split(".")[1]) if "." in s else 0)
    return abs(float(a) - float(b)) <= half_ulp(a) + half_ulp(b) + 1e-12


def _claims_row(text: str, start: str, stop: str) -> str:
    """Text of the claims-table row from ``start`` to ``stop``."""
    claims = text[re.search(r"Table\s*\d+:\s*The\s*paper.s\s*claims", text).start():]
    i = claims.index(start)
    j = claims.find(stop, i + len(start))
    return claims[i:j if j > 0 else len(claims)]


def test_claims_numbers_equal_the_tables_they_come_from(report):
    text, _, _ = report
    # magnitudes: "X µm, Y N" per controller = the ω0 = 400 row of the RMS-against-ω0 table
    ev = _claims_row(text, "Errors of several", "PD ≈")
    pairs = re.findall(rf"({NUM}) µm, ({NUM}) N", ev)
    assert pairs, ev
    row = _row(_table_text(text, "RMS errors against the design frequency"), "400")
    table_pairs = [(row[2 * i], row[2 * i + 1]) for i in range(len(row) // 2)]
    assert len(pairs) == len(table_pairs)
    for (cp, cf), (tp, tf) in zip(pairs, table_pairs):
        assert _close(cp, tp) and _close(cf, tf), (pairs, table_pairs)
    # the analytic ω0 limits quoted in the limit claim = the analytic column of the limits table
    ev = _claims_row(text, "No controller stabilises", "RMS errors grow")
    claimed = re.findall(rf"linearised\)\s+limit\s+({NUM})", ev)
    assert claimed, ev
    limits = _table_text(text, "Stability limits")
    analytic = re.findall(rf"\b(?:yes|no)\s+({NUM})", limits)
    assert len(analytic) == len(claimed)
    for a, b in zip(claimed, analytic):
        assert _close(a, b), (claimed, analytic)
    # monotone τ_m: the end points quoted = first and last row of the RMS-against-τ_m table
    ev = _claims_row(text, "RMS errors grow", "Controller dimensions")
    ends = re.findall(rf"\(({NUM}) → ({NUM}) (µm|N)\)", ev)
    tau = _table_text(text, "RMS errors against the motor time constant")
    rows = re.findall(r"^(\d\.\d{3})\s+(.*)$", tau, re.M)
    first, last = rows[0][1].split(), rows[-1][1].split()
    assert ends and len(ends) == len(first)
    for k, (a, b, _) in enumerate(ends):
        assert _close(a, re.sub(r"[a-z]$", "", first[k])) and \
            _close(b, re.sub(r"[a-z]$", "", last[k])), (ends, first, last)
