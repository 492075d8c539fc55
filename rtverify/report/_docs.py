"""Numbers in README.md and docs/*.md, generated from committed results files.

A generated piece of Markdown (a *fragment*) sits between two HTML comments that name it::

    <!-- stability-table -->
    | controller | ... |
    <!-- /stability-table -->

Each name is registered here with the results file it comes from (``docs/data/*.json``, written
by an experiment script of the current code) and a function that renders the Markdown from it.
``python experiments/update_docs.py`` rewrites every fragment; the docs test re-renders every
fragment and fails when the committed text differs, and fails when a results file was written
by older code than the current one (:func:`code_version` of the modules that compute it).
"""

from __future__ import annotations

import ast
import hashlib
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from rtverify._io import atomic_write_text

__all__ = ["Fragment", "FRAGMENTS", "ROOT", "code_version", "write_results_file",
           "load_results_file", "render_fragment", "fragments_in", "update_text", "check_text",
           "doc_files", "stale_results_files"]

#: Repository root (the directory holding README.md, docs/ and rtverify/).
ROOT = Path(__file__).resolve().parents[2]

_MARK = re.compile(r"<!-- ([a-z0-9][a-z0-9-]*) -->(.*?)<!-- /\1 -->", re.S)


@dataclass(frozen=True)
class Fragment:
    """A named generated fragment: its results file and its renderer.

    Attributes
    ----------
    name : str
        Marker name (``<!-- name -->``).
    data : str or None
        Results file, relative to the repository root; None for a fragment rendered from
        the code itself (a constant or default of the current code, which cannot go stale).
    render : callable
        ``render(results: dict) -> str``, the Markdown between the markers. A fragment whose
        text starts with a newline is a block (table, list); its lines are indented like the
        opening marker.
    """

    name: str
    data: str | None
    render: Callable[[dict], str]


#: Registered fragments by name.
FRAGMENTS: dict[str, Fragment] = {}

#: Marked fragments that another test renders and checks (name -> that test).
CHECKED_ELSEWHERE = {"stiffness-margins": "tests/rtverify/certify/test_docs_conditions.py",
                     "sampled-limits": "tests/rtverify/certify/test_docs_conditions.py"}


def fragment(name: str, data: str):
    """Register ``render(results) -> str`` as fragment ``name`` of results file ``data``."""
    def deco(fn):
        if name in FRAGMENTS:
            raise ValueError(f"fragment {name!r} registered twice")
        FRAGMENTS[name] = Fragment(name, data, fn)
        return fn
    return deco


# --------------------------------------------------------------------------- code version
def _normalised_source(path: Path) -> bytes:
    """The AST of a source file without docstrings: comments and docs do not count."""
    tree = ast.parse(path.read_bytes(), filename=str(path))
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if (isinstance(body, list) and body and isinstance(body[0], ast.Expr)
                and isinstance(body[0].value, ast.Constant)
                and isinstance(body[0].value.value, str)):
            body[0] = ast.Pass()
    return ast.dump(tree, annotate_fields=False).encode()


def code_version(modules) -> str:
    """Digest (hex SHA-256) of the code that computes a results file.

    Parameters
    ----------
    modules : iterable of str
        Dotted names of the modules that compute it; every rtverify / lmi module they import
        (transitively, as for the study's cache salt) is included.

    Returns
    -------
    str
        Changes when the code of any of those modules changes (not for comments or
        docstrings).
    """
    from rtverify.study._spec import source_files

    h = hashlib.sha256()
    for f in source_files(tuple(modules)):
        h.update(f.relative_to(ROOT).as_posix().encode() + b"\0")
        h.update(_normalised_source(f) + b"\0")
    return h.hexdigest()


def write_results_file(path, results: dict, *, script: str, modules) -> Path:
    """Write a docs results file (JSON) with the code version of ``modules``.

    Parameters
    ----------
    path : path-like
        Usually ``docs/data/NAME.json``.
    results : dict
        JSON-ready results (NaN and inf are written as null and "inf").
    script : str
        The command that writes this file (relative to the repository root).
    modules : iterable of str or None
        Modules that compute the results (see :func:`code_version`): the docs test then
        fails when the file is from older code. None for a result cheap enough that the
        docs test recomputes it instead.

    Returns
    -------
    Path
    """
    from rtverify._io import to_jsonable

    def nonfinite(v):
        if isinstance(v, dict):
            return {k: nonfinite(x) for k, x in v.items()}
        if isinstance(v, list):
            return [nonfinite(x) for x in v]
        if isinstance(v, float) and not math.isfinite(v):
            return None if math.isnan(v) else ("inf" if v > 0 else "-inf")
        return v

    payload = {"script": script}
    if modules is not None:
        modules = list(modules)
        payload.update(modules=modules, code_version=code_version(modules))
    payload["results"] = nonfinite(to_jsonable(results))
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(p, json.dumps(payload, indent=1, allow_nan=False, ensure_ascii=False)
                      + "\n")
    return p.resolve()


def load_results_file(path) -> dict:
    """The ``results`` of a results file written by :func:`write_results_file` (or the whole
    JSON object of a results file without that wrapper)."""
    if str(path).endswith(".csv"):          # a table written by an experiment's --out
        import csv

        def value(x):
            if x in ("True", "False"):
                return x == "True"
            try:
                return float(x)
            except ValueError:
                return x
        with open(path, newline="") as fh:
            return {"rows": [{k: value(v) for k, v in r.items()} for r in csv.DictReader(fh)]}
    raw = json.loads(Path(path).read_text())
    return raw["results"] if "results" in raw and "script" in raw else raw


def stale_results_files(root: Path = ROOT) -> list[str]:
    """Results files of the registered fragments whose code version is not the current one."""
    out = []
    for data in sorted({f.data for f in FRAGMENTS.values()
                        if f.data is not None and f.data.endswith(".json")}):
        if not (root / data).is_file():
            out.append(f"{data} is missing; run the script that writes it (see its fragment "
                       "in rtverify/report/_docs.py)")
            continue
        raw = json.loads((root / data).read_text())
        if "code_version" in raw and raw["code_version"] != code_version(raw["modules"]):
            out.append(f"{data} was written by older code; re-run `{raw['script']}` and "
                       "`python experiments/update_docs.py`")
    return out


# --------------------------------------------------------------------------- fragments
def render_fragment(name: str, root: Path = ROOT, *, results: dict | None = None) -> str:
    """The Markdown of fragment ``name`` from its results file (or ``results``)."""
    try:
        frag = FRAGMENTS[name]
    except KeyError:
        raise ValueError(f"`name` must be a registered fragment, got {name!r} "
                         f"(registered: {', '.join(sorted(FRAGMENTS))})") from None
    if results is None:
        results = {} if frag.data is None else load_results_file(root / frag.data)
    return frag.render(results)


def fragments_in(text: str) -> list[tuple[str, str, str]]:
    """(name, committed text, indentation) of every marked fragment in ``text``."""
    out = []
    for m in _MARK.finditer(text):
        line_start = text.rfind("\n", 0, m.start()) + 1
        indent = text[line_start:m.start()]
        out.append((m.group(1), m.group(2), indent if not indent.strip() else ""))
    return out


def _indented(body: str, indent: str) -> str:
    if not body.startswith("\n"):
        return body
    lines = body.split("\n")
    return "\n".join([lines[0]] + [indent + ln if ln else ln for ln in lines[1:-1]]
                     + [indent + lines[-1] if len(lines) > 1 else ""])


def update_text(text: str, root: Path = ROOT, *, cache: dict | None = None) -> str:
    """``text`` with every marked fragment re-rendered from its results file."""
    cache = {} if cache is None else cache

    def sub(m):
        name = m.group(1)
        if name in CHECKED_ELSEWHERE:
            return m.group(0)
        if name not in cache:
            try:
                cache[name] = render_fragment(name, root)
            except OSError:                 # no results file yet: leave the text alone
                return m.group(0)
        line_start = text.rfind("\n", 0, m.start()) + 1
        indent = text[line_start:m.start()]
        body = _indented(cache[name], indent if not indent.strip() else "")
        return f"<!-- {name} -->{body}<!-- /{name} -->"
    return _MARK.sub(sub, text)


def check_text(text: str, root: Path = ROOT) -> list[str]:
    """Mismatches between the committed fragments of ``text`` and their rendering."""
    problems = []
    for name, body, indent in fragments_in(text):
        if name in CHECKED_ELSEWHERE:
            continue
        if name not in FRAGMENTS:
            problems.append(f"fragment {name!r} is not registered")
            continue
        try:
            want = _indented(render_fragment(name, root), indent)
        except OSError as exc:
            problems.append(f"fragment {name!r}: results file unreadable ({exc})")
            continue
        if want != body:
            problems.append(f"fragment {name!r} differs from its results file:\n"
                            f"--- committed\n{body}\n--- generated\n{want}")
    return problems


def doc_files(root: Path = ROOT) -> list[Path]:
    """README.md and docs/*.md."""
    return [root / "README.md", *sorted((root / "docs").glob("*.md"))]


# --------------------------------------------------------------------------- formatting
def _num(x, nd: int = 0) -> str:
    """Fixed-point with ``nd`` decimals; — for a missing value, ∞ for infinity."""
    if x is None or x == "nan" or (isinstance(x, float) and math.isnan(x)):
        return "—"
    if x in ("inf", math.inf):
        return "∞"
    return f"{float(x):.{nd}f}"


def _frac(tau_s: float) -> str:
    return f"1/{1 / tau_s:.0f}"


_LABEL = {"pd": "PD", "hinf": "H∞", "h2": "H2"}

# ----------------------------------------------------------------- stability table fragments
#: The stability table's results files (``experiments/stability_table.py --out docs/data``).
_STAB = "docs/data/stability_table.csv"
_DELTA = "docs/data/delta.csv"


def _stab_row(r, first_only_tau=True):
    return (f"| {_LABEL[r['controller']]} | {_frac(r['tau_m_s'])} | "
            f"{_num(r['omega0_max_analytic_rad_s'])} | {_num(r['omega0_max_lmi_rad_s'])} | "
            f"{_num(r['omega0_max_floquet_rad_s'])} | {_num(r['omega0_max_simulated_rad_s'])} | "
            f"{_num(r['omega0_max_no_lagged_compensation_rad_s'])} | ")


@fragment("stability-table", _STAB)
def _stability_table(res: dict) -> str:
    lines = ["| controller | τ_m (s) | analytic | LMI | Floquet | simulated | w/o lagged comp. "
             "| τ_max @ 400 (ms) |", "|---|---|---:|---:|---:|---:|---:|---:|"]
    seen = set()
    for r in res["rows"]:
        tau = "|" if r["controller"] in seen else \
            f"{_num(1e3 * r['tau_max_at_omega0_400_s'], 3)} |"
        seen.add(r["controller"])
        lines.append(_stab_row(r) + tau)
    return "\n" + "\n".join(lines) + "\n"


def _agreement(res: dict) -> tuple[float, float]:
    """Range (%) of simulated / Floquet − 1 over the table."""
    d = [100 * (r["omega0_max_simulated_rad_s"] / r["omega0_max_floquet_rad_s"] - 1)
         for r in res["rows"]]
    return min(d), max(d)


@fragment("stability-sim-vs-floquet", _STAB)
def _stability_agreement(res: dict) -> str:
    lo, hi = _agreement(res)
    return f"{lo:+.1f} … {hi:+.1f} %".replace("-", "−")


def _row(res, kind, tau_s):
    return next(r for r in res["rows"]
                if r["controller"] == kind and math.isclose(r["tau_m_s"], tau_s))


@fragment("pd-limits-400", _STAB)
def _pd_limits_400(res: dict) -> str:
    r = _row(res, "pd", 1 / 400)
    return (f"PD limit at τ_m = 1/400 s is {_num(r['omega0_max_analytic_rad_s'])} rad/s (worst "
            f"frozen configuration, certified), {_num(r['omega0_max_lmi_rad_s'])} rad/s "
            "(Lyapunov certificate, all configurations and τ_m ∈ [1/800, 1/400]), "
            f"{_num(r['omega0_max_floquet_rad_s'], 1)} rad/s (Floquet multipliers of the "
            f"nonlinear periodic orbit) and {_num(r['omega0_max_simulated_rad_s'], 1)} rad/s "
            "(simulation, whole-period growth test)")


@fragment("h2-limits-400", _STAB)
def _h2_limits_400(res: dict) -> str:
    r = _row(res, "h2", 1 / 400)
    return (f"{_num(r['omega0_max_analytic_rad_s'])} certified, "
            f"{_num(r['omega0_max_floquet_rad_s'])} Floquet")


@fragment("stability-table-full", _STAB)
def _stability_table_full(res: dict) -> str:
    lines = ["| controller | τ_m (s) | ω0 analytic | ω0 LMI | ω0 Floquet | ω0 simulated "
             "| ω0 w/o lagged comp. | τ_max @ ω0=400 (ms) |",
             "|---|---|---:|---:|---:|---:|---:|---:|"]
    for r in res["rows"]:
        lines.append(_stab_row(r) + f"{_num(1e3 * r['tau_max_at_omega0_400_s'], 3)} |")
    return "\n" + "\n".join(lines) + "\n"


@fragment("delta-readings", _DELTA)
def _delta_readings(res: dict) -> str:
    lines = ["| δ reading | τ_max @ ω0=400 (ms) | τ_max @ ω0=800 (ms) | ω0 analytic "
             "| ω0 Floquet |",
             "|---|---:|---:|---:|---:|"]
    for r in res["rows"]:
        lines.append(f"| {r['reading']} | {_num(1e3 * r['tau_max_at_400_s'], 3)} | "
                     f"{_num(1e3 * r['tau_max_at_800_s'], 3)} | "
                     f"{_num(r['omega0_max_analytic_rad_s'])} | "
                     f"{_num(r['omega0_max_floquet_rad_s'])} |")
    return "\n" + "\n".join(lines) + "\n"


# ------------------------------------------------------------------- δ evidence (simulation)
@fragment("delta-evidence", "docs/data/delta_evidence.json")
def _delta_evidence(res: dict) -> str:
    sup = {"1000": "10³", "1000000": "10⁶"}
    lines = ["| ω0 (rad/s) | δ (rad/s) | diverged | contact lost | RMS pos. (µm) "
             "| RMS force (N) "
             "| max force (N) |", "|---:|---:|:---:|:---:|---:|---:|---:|"]
    for r in res["rows"]:
        d = sup.get(f"{r['delta_rad_s']:.0f}", f"{r['delta_rad_s']:g}")
        cl = "**yes**" if r["contact_lost"] else "no"
        lines.append(f"| {r['omega0_rad_s']:.0f} | {d} | "
                     f"{'yes' if r['status'] == 'diverged' else 'no'} | {cl} | "
                     f"{_num(1e6 * r['rms_position_m'], 3)} | {_num(r['rms_force_N'], 3)} | "
                     f"{_num(r['max_force_N'], 3)} |")
    return "\n" + "\n".join(lines) + "\n"


# ------------------------------------------------------------------------ family counts
@fragment("family-counts", "docs/data/certify_family.json")
def _family_counts(res: dict) -> str:
    c = res["counts"]
    return (f"{c['n']} members, {c['truly_stable']} truly stable and {c['traps']} traps; false "
            f"certificates: {c['false_certificates_frozen']} (frozen route) and "
            f"{c['false_certificates_decision']} (decision); truly stable certified: "
            f"{c['stable_certified_decision']} of {c['truly_stable']} (decision); traps found "
            f"unstable: {c['traps_unstable_decision']} of {c['traps']}")


# ------------------------------------------------------------------------- design table
_DESIGN_NAME = {"pd": "PD (δ = 10³ω0)", "hinf": "H∞", "h2": "H2 (γ = 10³)"}
_NORM = {"hinf_mixed_sensitivity_at_rho_hinf": "{:.3f} (mixed sens. at ρ*)",
         "hinf_mixed_sensitivity": "{:.5f}", "h2_strictly_proper_part": "‖·‖₂ = {:.5f}"}


def design_row_cells(r: dict) -> tuple:
    """The README's printed cells of one design row (everything but ω0 and time)."""
    rho = r["rho"]
    rho = "–" if rho is None or (isinstance(rho, float) and math.isnan(rho)) else f"{rho:.5f}"
    return (_DESIGN_NAME[r["kind"]], rho, str(r["order"]), str(r["dimension"]),
            f"{r['bandwidth_ratio']:.4f}", _NORM[r["norm_kind"]].format(r["achieved_norm"]))


@fragment("design-table", "docs/data/design_table.json")
def _design_table(res: dict) -> str:
    lines = ["| ω0 (rad/s) | controller | ρ | order/axis | dimension | ω_b/ω0 | verified norm "
             "| time (s) |", "|---:|---|---:|---:|---:|---:|---:|---:|"]
    for kind in ("pd", "hinf", "h2"):
        rows = [r for r in res["rows"] if r["kind"] == kind]
        cells = {design_row_cells(r) for r in rows}
        if len(cells) != 1:
            raise ValueError(f"design rows of {kind!r} differ between ω0: {sorted(cells)}")
        w = [r["omega0_rad_s"] for r in rows]
        t = [r["wall_s"] for r in rows]
        lines.append(f"| {min(w):.0f} … {max(w):.0f} | " + " | ".join(cells.pop())
                     + f" | {min(t):.2f}–{max(t):.2f} |")
    return "\n" + "\n".join(lines) + "\n"


@fragment("design-count", "docs/data/design_table.json")
def _design_count(res: dict) -> str:
    w = sorted({r["omega0_rad_s"] for r in res["rows"]})
    return (f"identical rows at each ω0 ∈ {{{', '.join(f'{x:.0f}' for x in w[:2])}, …, "
            f"{w[-1]:.0f}}}; the script prints all {len(res['rows'])}")


# "stability-table-time": the table itself is checked against docs/data/stability_table.csv by
# tests/test_docs_stability_table.py (its LMI column comes from that file's run)
def _stability_time(res: dict) -> str:
    t = res["timing_s"]
    parts = ", ".join(f"{k.removesuffix('_s').replace('_', ' ')} {v:.0f} s"
                      for k, v in t.items() if k != "total_s")
    return (f"{t['total_s']:.0f} s when its results file was written ({parts}; 2 cores shared "
            "with other jobs)")


def _reading(res: dict, name: str) -> dict:
    return next(r for r in res["rows"] if r["reading"] == name)


def _sci(x: float) -> str:
    """2 significant digits as a·10ⁿ."""
    e = int(math.floor(math.log10(abs(x))))
    sup = str(e).translate(str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹"))
    return f"{x / 10**e:.1f}·10{sup}"


@fragment("delta-literal", _DELTA)
def _delta_literal(res: dict) -> str:
    r = _reading(res, "literal 10³ rad/s")
    return (f"τ_max = {1e3 * r['tau_max_at_400_s']:.2f} ms < 2.5 ms; Floquet limit "
            f"{_num(r['omega0_max_floquet_rad_s'])} rad/s")


# "delta-min-800": not in the CSV results files; the docs quote it as text
def _delta_min_800(res: dict) -> str:
    return f"δ ≥ {_sci(res['delta']['delta_min_for_800_rad_s'])} rad/s"


@fragment("pd-400-summary", _STAB)
def _pd_400_summary(res: dict) -> str:
    r = _row(res, "pd", 1 / 400)
    return (f"**{_num(r['omega0_max_floquet_rad_s'])} rad/s** (Floquet; simulated "
            f"{_num(r['omega0_max_simulated_rad_s'])}; frozen worst "
            f"{_num(r['omega0_max_analytic_rad_s'])})")


@fragment("pd-nolag-400", _STAB)
def _pd_nolag_400(res: dict) -> str:
    return f"{_num(_row(res, 'pd', 1 / 400)['omega0_max_no_lagged_compensation_rad_s'], 1)} rad/s"


@fragment("h2-400-floquet-nolag", _STAB)
def _h2_400(res: dict) -> str:
    r = _row(res, "h2", 1 / 400)
    return (f"beyond {_num(r['omega0_max_floquet_rad_s'])} rad/s at τ_m = 1/400 even in the "
            f"evaluation model, and beyond "
            f"{_num(r['omega0_max_no_lagged_compensation_rad_s'])} rad/s")





# ----------------------------------------------------------------- ε and W2 sensitivity
_SENS = "docs/data/eps_w2_sensitivity.json"
_PARAM = {"eps_rel": "ε", "w2_rel": "W2"}


def _pow10(x: float) -> str:
    e = round(math.log10(x))
    return "10" + str(e).translate(str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹"))


def _band_name(lo: float, hi: float, first: bool, last: bool) -> str:
    def f(x):
        return f"{x:g}"
    if first:
        return f"< {f(hi)} ω0"
    if last:
        return f"> {f(lo)} ω0"
    return f"{f(lo)}–{f(hi)} ω0"


def _mag(m: float) -> str:
    """A change in %: 2 significant digits, a·10ⁿ from 1000 on, "< 0.01" below 0.01."""
    return (_sci(m) if m >= 1e3 else f"{m:.0f}" if m >= 10 else f"{m:.2g}" if m >= 0.01
            else "< 0.01")


def _deg(x: float) -> str:
    return f"{x:.0f}" if x >= 10 else f"{x:.2g}" if x >= 0.01 else "< 0.01"


def _cell(b) -> str:
    return f"{_mag(b['magnitude_pct'])} % / {_deg(b['phase_deg'])}°"


@fragment("eps-w2-table", _SENS)
def _eps_w2_table(res: dict) -> str:
    bands = res["bands_rel"]
    names = [_band_name(lo, hi, i == 0, i == len(bands) - 1) for i, (lo, hi) in
             enumerate(bands)]
    th = [f"{t:g}" for t in res["theta2s_kg_m"]]
    head = (["design", "varied", "value", "Δρ*"] + [f"K: {n}" for n in names]
            + [f"ΔRMS force θ2 = {t}" for t in th])
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * 3 + "---:|" * (len(head) - 3)]
    for r in res["rows"]:
        if r["is_default"]:
            continue
        cells = [_LABEL[r["kind"]], _PARAM[r["varied"]], _pow10(r["value_rel"])]
        if not r.get("bands"):
            cells += ["design failed"] + [""] * (len(head) - 4)
        else:
            cells.append(f"{r['rho_change_pct']:+.2f} %".replace("-", "−"))
            cells += [_cell(b) for b in r["bands"]]
            for t in th:
                s = r[f"theta2_{t}"]
                cells.append(f"{s['rms_force_change_pct']:+.2f} %".replace("-", "−")
                             if s["rms_force_change_pct"] is not None else s["status"])
            if not r["design_ok"]:
                cells[0] += " (not verified)"
        lines.append("| " + " | ".join(cells) + " |")
    return "\n" + "\n".join(lines) + "\n"


def eps_w2_summary(res: dict) -> dict:
    """The decade around the default (values 10× and 0.1× the default) per parameter:
    the largest |ΔK| (magnitude %, phase °) per band, |Δρ*| (%) and |ΔRMS force| (%) per θ2,
    over both designs."""
    d = res["defaults"]
    out = {}
    for param in ("eps_rel", "w2_rel"):
        rows = [r for r in res["rows"] if r["varied"] == param and not r["is_default"]
                and r.get("bands") and (math.isclose(r["value_rel"], 10 * d[param])
                                        or math.isclose(r["value_rel"], 0.1 * d[param]))]
        nb = len(res["bands_rel"])
        out[param] = {
            "band_magnitude_pct": [max(r["bands"][i]["magnitude_pct"] for r in rows)
                                   for i in range(nb)],
            "band_phase_deg": [max(r["bands"][i]["phase_deg"] for r in rows) for i in range(nb)],
            "rho_pct": max(abs(r["rho_change_pct"]) for r in rows),
            "rms_force_pct": {f"{t:g}": max(abs(r[f"theta2_{t:g}"]["rms_force_change_pct"] or 0)
                                            for r in rows) for t in res["theta2s_kg_m"]},
        }
    return out


@fragment("eps-w2-verdict", _SENS)
def _eps_w2_verdict(res: dict) -> str:
    s = eps_w2_summary(res)
    bands = res["bands_rel"]
    names = [_band_name(lo, hi, i == 0, i == len(bands) - 1) for i, (lo, hi) in
             enumerate(bands)]
    lines = []
    for p in ("eps_rel", "w2_rel"):
        v = s[p]
        per = "; ".join(f"{n}: {_mag(m)} % / {_deg(ph)}°"
                        for n, m, ph in zip(names, v["band_magnitude_pct"], v["band_phase_deg"]))
        rms = ", ".join(f"θ2 = {t}: {x:.2f} %" for t, x in v["rms_force_pct"].items())
        lines.append(f"- **{_PARAM[p]}** one decade either side of the default "
                     f"({_pow10(10 * res['defaults'][p])} and "
                     f"{_pow10(0.1 * res['defaults'][p])}), H∞ and H2: ρ* changes up to "
                     f"{v['rho_pct']:.2f} %; K(jω) up to {per}; RMS force error up to {rms}.")
    return "\n" + "\n".join(lines) + "\n"


@fragment("eps-w2-readme", _SENS)
def _eps_w2_readme(res: dict) -> str:
    s = eps_w2_summary(res)
    e, w = s["eps_rel"], s["w2_rel"]
    i = next(k for k, (lo, hi) in enumerate(res["bands_rel"]) if lo <= 1.0 <= hi)
    return (f"a decade of ε or W2 around the default moves ρ* by ≤ "
            f"{max(e['rho_pct'], w['rho_pct']):.1f} % and |K(jω)| in 0.1–10 ω0 by ≤ "
            f"{max(e['band_magnitude_pct'][i], w['band_magnitude_pct'][i]):.1f} %, but ε moves "
            f"the RMS force error by up to {max(e['rms_force_pct'].values()):.1f} % (θ2 = "
            f"{max(e['rms_force_pct'], key=e['rms_force_pct'].get)}; the error lives at 2πk "
            f"rad/s ≈ {2 * math.pi / res['omega0_rad_s']:.3f} ω0 at ω0 = "
            f"{res['omega0_rad_s']:.0f} rad/s, where ε shapes K), and K below "
            f"0.01 ω0 by orders of magnitude; W2 is the roll-off above 10 ω0 (up to "
            f"{w['band_magnitude_pct'][i + 1]:.1f} % / {w['band_phase_deg'][i + 1]:.0f}° in "
            f"10–100 ω0)")


# ------------------------------------------------------------------------- set-up times
@fragment("setup-times", "docs/data/setup_times.json")
def _setup_times(res: dict) -> str:
    t = dict(res["times_s"])

    def m(x):
        return f"{x / 60:.1f} min" if x >= 90 else f"{x:.0f} s"
    parts = ["virtualenv + `pip install` (downloading every package) "
             f"{m(t['venv_and_pip_install_s'])}"]
    if "reproduce_cold_s" in t:
        parts.append(f"`rtverify reproduce` cold {m(t['reproduce_cold_s'])}"
                     + (f", warm {m(t['reproduce_warm_s'])}" if "reproduce_warm_s" in t else ""))
    if "refute_cold_s" in t:
        parts.append(f"`rtverify refute` cold {m(t['refute_cold_s'])}")
    text = (", ".join(parts) + f" (measured by `python experiments/bench_setup.py` on "
            f"{res['cores']} cores, load average {res['load_avg_1min_at_end']:.0f} at the end, "
            f"Python {res['python']})")
    if "refute_cold_s" not in t:
        ref = json.loads((ROOT / _REFUTE_SUMMARY).read_text())
        text += (f"; `rtverify refute` cold {m(ref['timings_s']['total'])} in the run whose "
                 f"results are committed (`{_REFUTE_SUMMARY}`, {ref['timings_s']['certify']:.0f}"
                 " s of it the certificates)")
    return text


_REFUTE_SUMMARY = "paper/refute/refute_summary.json"


# ------------------------------------------------------------------------ start-up times
@fragment("bench-cli", "docs/data/bench_cli.json")
def _bench_cli(res: dict) -> str:
    lines = ["| command | median wall (s) | min wall (s) | minus `python -c pass` (s) "
             "| CPU (s) |", "|---|---:|---:|---:|---:|"]
    base = res["python_c_pass_s"]
    for r in res["rows"]:
        lines.append(f"| `{r['command']}` | {r['median_s']:.2f} | {r['min_s']:.2f} | "
                     f"{r['median_s'] - base:.2f} | {r['median_cpu_s']:.2f} |")
    lines.append(f"\n({res['repeat']} runs each after a warm-up, {res['cores']} cores, load "
                 f"average {res['load_avg_1min']:.1f} while measured: with other jobs on the "
                 "machine every wall time, `python -c pass` included, grows; the CPU time of "
                 "the process (user + system) much less)")
    return "\n" + "\n".join(lines) + "\n"


# ------------------------------------------------------------------ realistic refutation
#: The committed results of the realistic scenario (``experiments/refute.py --config
#: experiments/configs/realistic.toml --paper``).
_REAL = "paper/realistic/realistic_summary.json"
_REAL_BENCH = "paper/realistic/realistic_benchmark.json"


def _period(T: float) -> str:
    return f"1/{1 / float(T):.0f}"


def _yes(x) -> str:
    return "n/a" if x is None else ("**yes**" if x else "no")


def _best(b: dict | None) -> str:
    if not b:
        return "none qualified"
    return (f"`{b['member_id']}` {float(b['worst_rms_force_N']):.2f} N, "
            f"{float(b['noise_gain']):.1f} N/N")


@fragment("realistic-verdicts", _REAL)
def _realistic_verdicts(res: dict) -> str:
    lines = ["| T_s (s) | proven (screened) of designs | best PD | best dynamic | best H∞/H2 "
             "| dynamic beats PD | H∞/H2 beat PD | on screened designs |",
             "|---|---:|---|---|---|---|---|---|"]
    for blk in res["per_sample_period"]:
        v, vs = blk["verdict"], blk["verdict_screened"]
        lines.append(f"| {_period(blk['sample_period_s'])} | {blk['n_qualified']} "
                     f"({blk['n_screened']}) of {blk['n_members']} | {_best(v['best_pd'])} | "
                     f"{_best(v['best_dynamic'])} | {_best(v['best_hinf_h2'])} | "
                     f"{_yes(v['dynamic_beats_pd'])} | {_yes(v['hinf_h2_beats_pd'])} | "
                     f"{_ans(vs['dynamic_beats_pd'])} / {_ans(vs['hinf_h2_beats_pd'])} |")
    return "\n" + "\n".join(lines) + "\n"


@fragment("realistic-proof", _REAL)
def _realistic_proof(res: dict) -> str:
    c = res["certificates"]
    why: dict = {}
    for blk in res["per_sample_period"]:
        for x in blk["screened_only"]:
            r = x["reason"]
            key = ("budget probe" if "budget probe" in r else
                   "budget exhausted" if "budget exhausted" in r else
                   "unstable" if x["certificate"] == "unstable" else "other")
            why.setdefault(key, set()).add(x["member_id"])
    lead = []
    for blk in res["per_sample_period"]:
        vs = blk["verdict_screened"]
        ids = {vs[k]["member_id"] for k in ("best_pd", "best_dynamic", "best_hinf_h2")
               if vs[k] is not None}
        unproven = [x for x in blk["screened_only"] if x["member_id"] in ids]
        lead.append(f"T_s = {_period(blk['sample_period_s'])} s: " + (
            ", ".join(f"`{x['member_id']}` ({x['worst_rms_force_N']:.2f} N)" for x in unproven)
            if unproven else "none"))
    kinds = "; ".join(f"{k}: {len(v)} design(s)" for k, v in sorted(why.items())) or "none"
    return (f"{c['n']} certificates (one per design, T_s and K_e whose screen and runs passed; "
            f"each over τ_m ∈ [1/800, 1/200] s × every configuration of that surface, budget "
            f"{c['max_boxes']} sub-boxes): {c['certified']} certified, {c['not_certified']} "
            f"not certified, {c['unstable']} unstable (exact witness); {c['wall_s_total']:.0f} s "
            f"of certificate time in all (median {c['wall_s_median']:.2f} s, largest "
            f"{c['wall_s_max']:.1f} s per certificate). Designs passing the screen and the runs "
            f"without a proof, by the certificate's reason — {kinds}. Leaders of the screened "
            f"ranking without a proof: {'; '.join(lead)}")


@fragment("realistic-step", _REAL)
def _realistic_step(res: dict) -> str:
    sc = res["step_check"]
    bad = [x for x in sc["leaders"] if not x["converged"]]
    worst = max(sc["leaders"], key=lambda x: max(x["max_rel_change_rms_force"],
                                                 x["max_rel_change_noise_drive"]),
                default=None)
    txt = (f"every run of the {len(sc['leaders'])} leaders (best PD, dynamic and H∞/H2 design "
           f"per T_s, proven and screened; {sc['n_runs']} runs) re-simulated at dt/2 = "
           f"{sc['dt_half_s']:g} s: largest relative change "
           f"{max((x['max_rel_change_rms_force'] for x in sc['leaders']), default=0):.2e} in "
           f"the RMS force error and "
           f"{max((x['max_rel_change_noise_drive'] for x in sc['leaders']), default=0):.2e} in "
           f"the noise-caused drive command")
    if worst is not None:
        txt += f" (largest for `{worst['member_id']}` at T_s = {_period(worst['sample_period_s'])} s)"
    txt += (f"; all within {sc['rtol']:g} and stable" if not bad else
            f"; NOT within {sc['rtol']:g}: " + ", ".join(
                f"`{x['member_id']}` at T_s = {_period(x['sample_period_s'])} s" for x in bad))
    return txt


def _ans(x) -> str:
    return "–" if x is None else ("yes" if x else "no")


@fragment("realistic-sensitivity", _REAL)
def _realistic_sensitivity(res: dict) -> str:
    rows = res["sensitivity"]
    ratios = sorted({r["stiffness_ratio"] for r in rows})
    head = " | ".join(f"K_e = {k:g}·K_e,0" for k in ratios)
    lines = [f"| T_s (s) | σ (N) | {head} |", "|---|---:|" + "---|" * len(ratios)]
    key = {(r["sample_period_s"], r["noise_std_N"], r["stiffness_ratio"]): r for r in rows}
    for T in sorted({r["sample_period_s"] for r in rows}):
        for s in sorted({r["noise_std_N"] for r in rows}):
            cells = []
            for k in ratios:
                r = key.get((T, s, k))
                if r is None:
                    cells.append("—")
                    continue
                f = r.get("factor_dynamic")
                fac = "" if f in (None, "inf") else f" ({float(f):.2f}×)"
                cells.append(f"{_ans(r['dynamic_beats_pd'])} / {_ans(r['hinf_h2_beats_pd'])}"
                             + fac)
            lines.append(f"| {_period(T)} | {s:g} | " + " | ".join(cells) + " |")
    return "\n" + "\n".join(lines) + "\n"


_AXIS = {"sample_period_s": "T_s", "noise_std_N": "σ", "stiffness_ratio": "K_e/K_e,0"}
_STATEMENT = {"dynamic_beats_pd": "“dynamic controllers beat PD”",
              "hinf_h2_beats_pd": "“H∞/H2 beat PD”"}


def _axis_value(ax: str, v) -> str:
    return _period(v) if ax == "sample_period_s" else f"{float(v):g}"


def _at(text: str) -> str:
    """``sample_period_s=0.00025, noise_std_N=2`` in the docs' notation."""
    out = []
    for part in filter(None, (p.strip() for p in text.split(","))):
        k, _, v = part.partition("=")
        out.append(f"{_AXIS.get(k, k)} = {_axis_value(k, float(v))}")
    return ", ".join(out)


@fragment("realistic-flips", _REAL)
def _realistic_flips(res: dict) -> str:
    flips = res["flips"]
    parts = []
    for st, name in _STATEMENT.items():
        f = [x for x in flips if x["statement"] == st]
        if not f:
            parts.append(f"{name} has the same answer in every condition")
            continue
        items = [f"{_AXIS[x['axis']]} {_axis_value(x['axis'], x['from_value'])} → "
                 f"{_axis_value(x['axis'], x['to_value'])} at {_at(x['at'])} "
                 f"({x['from_answer']} → {x['to_answer']})" for x in f]
        parts.append(f"{name} flips {len(f)} times: " + "; ".join(items))
    return ". ".join(parts) + "."


@fragment("realistic-headline", _REAL)
def _realistic_headline(res: dict) -> str:
    rows = res["sensitivity"]
    n = len(rows)
    per_T = []
    for blk in res["per_sample_period"]:
        v = blk["verdict"]
        f = v.get("factor_dynamic")
        per_T.append(f"{float(f):.2f}× at T_s = {_period(blk['sample_period_s'])} s"
                     if f not in (None, "inf") else
                     f"no PD qualifies at T_s = {_period(blk['sample_period_s'])} s")
    facs = [float(r["factor_dynamic"]) for r in rows
            if r.get("factor_dynamic") not in (None, "inf")]
    no_dyn = sum(1 for r in rows if r["dynamic_beats_pd"] is False)
    no_hh = sum(1 for r in rows if r["hinf_h2_beats_pd"] is False)
    na_hh = sum(1 for r in rows if r["hinf_h2_beats_pd"] is None)
    unproven = sum(1 for r in rows if r["hinf_h2_beats_pd"] is False
                   and r.get("best_hinf_h2") is None)
    scr = [r.get("hinf_h2_beats_pd_screened") for r in rows]
    scr_no, scr_na = sum(1 for x in scr if x is False), sum(1 for x in scr if x is None)
    dscr = sum(1 for r in rows if r.get("dynamic_beats_pd_screened") is False)
    return (f"over all conditions of a sampling period, the best proven dynamic design's "
            f"worst-case force error is lower than the best proven PD's by {', '.join(per_T)}; "
            f"condition by condition the factor ranges {min(facs):.2f}–{max(facs):.2f}× "
            f"(where both qualify). “Dynamic controllers beat PD” fails in {no_dyn} of {n} "
            f"conditions, “H∞/H2 beat PD” fails in {no_hh} of {n} (no answer in {na_hh}; in "
            f"{unproven} of them only because no H∞/H2 design has a proof), against "
            "“refuted” for both in the idealised criterion above. On the screened designs "
            f"(runs and float screen, no proof) they fail in {dscr} and {scr_no} of {n} "
            f"conditions (no answer in {scr_na})")


@fragment("realistic-run", _REAL_BENCH)
def _realistic_run(res: dict) -> str:
    return (f"{res['n_members']} designs, {res['n_runs']} simulations, cold run "
            f"{res['wall_s']:.0f} s wall, {res['cpu_s']:.0f} s CPU on {res['cores']} cores "
            f"(`--jobs {res['jobs']}`), load average {res['load_average_end'][0]:.1f} at the "
            "end (`python experiments/refute.py --config experiments/configs/realistic.toml "
            "--paper`, `paper/realistic/realistic_benchmark.json`)")


# ------------------------------------------------------------------ sampled limits simulated
@fragment("sampled-limits-simulated", "docs/data/sampled_limits_check.json")
def _sampled_limits_simulated(res: dict) -> str:
    lines = ["| design | discretisation, delay | certified T_s (ms) | at 0.97 × | first not "
             "stable above | there (τ_m = 1/800, 1/400 s) |", "|---|---|---:|---|---|---|"]
    name = {"pd": "PD", "hinf": "H∞", "h2": "H2"}
    for r in res["rows"]:
        below = ", ".join(x["status"] for x in r["below"]["runs"])
        last = r["above"][-1]
        f = r["first_unstable_factor"]
        lines.append(f"| {name.get(r['kind'], r['kind'])} | {r['discretisation']}, d = "
                     f"{r['delay_samples']} | {r['sample_period_s'] * 1e3:.4g} | {below} | "
                     + (f"{f:g} × bracket = {last['sample_period_s'] * 1e3:.4g} ms" if f else
                        f"none up to {last['factor']:g} ×")
                     + f" | {', '.join(x['status'] for x in last['runs'])} |")
    return "\n" + "\n".join(lines) + "\n"


# ------------------------------------------------------------------ hand-typed numbers
#: Contexts in which a digit is not a result (a number the code computes), with the reason.
#: Everything else outside a generated fragment, a code span or a code block is a
#: hand-typed number: ``hand_typed_numbers`` finds it, and the docs test fails on one that is
#: not in the (shrinking) list of those not yet generated.
NOT_A_RESULT = (
    (r"(?:Sec(?:tion)?s?\.?|§|Figs?\.|Tables?|[Ee]qs?\.|formula|[Ee]quation|item|claim)\s*"
     r"\(?\d+(?:\.\d+)*\)?(?:\s*(?:[–-]|and|,)\s*\d+(?:\.\d+)*)*",
     "a reference to a section, figure, table, equation or list item"),
    (r"^\s*(?:#+\s*)?\d+(?:\.\d+)*\.\s", "the number of a heading or of a list item"),
    (r"(?:Python|pydantic|numba|PEP|v)\s*[≥>=]*\s*\d+(?:\.\d+)*", "a version or a PEP"),
    (r"\b[A-Z][a-zà-ÿ]+,? (?:19|20)\d\d\b", "the year of a cited publication"),
    (r"\(\d+[a-z]?\)", "an equation number of the paper"),
    (r'"[^"\n]*"|“[^”\n]*”', "a quotation (of the paper)"),
    (r"(?:ω0|τ_m|θ2|δ|ε|W2|w2|m1|m3|γ|dt|T_s|K_e|eps_rel|w2_rel)\s*(?:=|∈|≤|≥)\s*[{\[]?\s*"
     r"(?:10[⁻⁰¹²³⁴⁵⁶⁷⁸⁹]+|1/\d+|\d+(?:\.\d+)?(?:\s*·\s*10[⁻⁰¹²³⁴⁵⁶⁷⁸⁹]+)?)"
     r"(?:\s*(?:,|…)\s*(?:10[⁻⁰¹²³⁴⁵⁶⁷⁸⁹]+|1/\d+|\d+(?:\.\d+)?))*\s*[}\]]?",
     "an input: the value of a parameter at which something is evaluated"),
    (r"\b1/\d{3}\b", "a drive time constant τ_m = 1/800 … 1/200 s (an input of the paper)"),
    (r"[A-Za-zα-ωΑ-Ω_∞]+\d+|\b[A-Z]+-\d+\b", "part of a name (ω0, θ2, W2, H2, m1, x1, SHA-256)"),
    (r"\b\d+-(?:core|digit|bit|state|periodic|th)\b|\b2 s\b|\b2 cores\b",
     "a count or duration that names the set-up (the 2 s simulation, a 2-core machine)"),
    (r"\b(?:exit|status) 2\b", "the CLI's exit status for bad input (its contract)"),
)
_NOT_A_RESULT = re.compile("|".join(f"(?:{p})" for p, _ in NOT_A_RESULT), re.M)

#: Parts of the docs not scanned (file, heading the part starts with, None: the whole file;
#: the part ends at the next heading of the same or a higher level): the refutation's
#: write-up, whose table and verdict factors tests/test_readme_refute.py compares with the
#: generated refutation table, and whose other numbers are still to be generated.
NOT_SCANNED = (
    ("docs/refute.md", None),
    ("README.md", "## Refutation"),
)


def _without_code(text: str) -> str:
    """``text`` with fragments, HTML comments, code blocks, code spans and link targets
    blanked (line structure kept)."""
    def blank(m):
        return re.sub(r"[^\n]", " ", m.group(0))
    text = _MARK.sub(blank, text)
    text = re.sub(r"<!--.*?-->", blank, text, flags=re.S)
    text = re.sub(r"```.*?```", blank, text, flags=re.S)
    text = re.sub(r"`[^`\n]*`", blank, text)
    return re.sub(r"\]\([^)\s]*\)", lambda m: "]" + " " * (len(m.group(0)) - 1), text)


def _sections_checked_elsewhere(name: str, text: str) -> list[tuple[int, int]]:
    spans = []
    for f, head in NOT_SCANNED:
        if f != name:
            continue
        if head is None:
            return [(0, len(text))]
        i = text.find("\n" + head)
        if i < 0:
            continue
        level = len(head) - len(head.lstrip("#"))
        m = re.compile(r"\n#{1,%d} " % level).search(text, i + 1)
        spans.append((i, m.start() if m else len(text)))
    return spans


def hand_typed_numbers(text: str, name: str = "") -> list[str]:
    """The lines of a doc that hold a hand-typed number (one outside a generated fragment,
    code, and the contexts of :data:`NOT_A_RESULT`), whitespace-normalised.

    Parameters
    ----------
    text : str
        Markdown.
    name : str
        Its path relative to the repository root (for :data:`NOT_SCANNED`).
    """
    plain = _without_code(text)
    for a, b in _sections_checked_elsewhere(name, plain):
        plain = plain[:a] + re.sub(r"[^\n]", " ", plain[a:b]) + plain[b:]
    out = []
    for line in plain.splitlines():
        if re.search(r"\d", _NOT_A_RESULT.sub(" ", line)):
            out.append(" ".join(line.split()))
    return out


#: The lines with hand-typed numbers written before the numbers were generated
#: (``name: line``, one a line): the docs test fails on any other, and
#: ``experiments/update_docs.py`` drops the ones that are gone, so the list only shrinks.
HAND_TYPED = "docs/data/hand_typed_numbers.txt"


def hand_typed_lines(root: Path = ROOT) -> list[str]:
    """``name: line`` for every hand-typed number line of README.md and docs/*.md."""
    return [f"{p.relative_to(root).as_posix()}: {ln}" for p in doc_files(root)
            for ln in hand_typed_numbers(p.read_text(), p.relative_to(root).as_posix())]


def read_hand_typed(root: Path = ROOT) -> list[str]:
    """The entries of :data:`HAND_TYPED` (comment lines start with #)."""
    path = root / HAND_TYPED
    if not path.is_file():
        return []
    return [ln for ln in path.read_text().splitlines() if ln and not ln.startswith("#")]


def new_hand_typed(root: Path = ROOT) -> list[str]:
    """Hand-typed number lines of the docs that :data:`HAND_TYPED` does not list."""
    from collections import Counter
    extra = Counter(hand_typed_lines(root)) - Counter(read_hand_typed(root))
    return sorted(extra.elements())


def shrink_hand_typed(root: Path = ROOT) -> int:
    """Drop the entries of :data:`HAND_TYPED` whose line is gone from the docs; returns how
    many were dropped (none is ever added)."""
    from collections import Counter
    path = root / HAND_TYPED
    if not path.is_file():
        return 0
    have = Counter(hand_typed_lines(root))
    keep, dropped = [], 0
    for ln in path.read_text().splitlines():
        if not ln or ln.startswith("#"):
            keep.append(ln)
        elif have[ln] > 0:
            have[ln] -= 1
            keep.append(ln)
        else:
            dropped += 1
    if dropped:
        atomic_write_text(path, "\n".join(keep) + "\n")
    return dropped


# ------------------------------------------------------------------ stability table timing
@fragment("stability-table-timing", "docs/data/stability_table_timing.json")
def _stability_table_timing(res: dict) -> str:
    s = res["stages_s"]
    return (f"{res['table_wall_s']:.0f} s wall on {res['cores']} cores ({res['workers']} "
            f"processes, {res['script_cpu_s']:.0f} s CPU, load average "
            f"{res['load_avg_1min_start']:.1f} at the start and {res['load_avg_1min_end']:.1f} "
            f"at the end): simulation {s['simulation_s']:.0f} s, Floquet {s['floquet_s']:.0f} s, "
            f"analytic limits and margins {s['analytic_s']:.0f} s; the LMI column, in the "
            f"second process, was done {'before' if s['lmi_wait_s'] < 1 else 'after'} the "
            "simulation")


# ------------------------------------------------------------------------------ the audit
_AUDIT = "docs/data/audit.json"


@fragment("audit-table", _AUDIT)
def _audit_table(res: dict) -> str:
    s, mi = res["margins"]["summary"], res["misuse"]
    rows = [("controllers audited", s["n_controllers"]),
            ("false certificates", s["false_certificates"]),
            ("certified, finite margin", s["certified_finite"]),
            ("certified, infinite margin", s["certified_infinite"]),
            ("refused (`not_certified`)", s["refused_not_certified"]),
            ("`unstable_nominal` (design loop not Hurwitz, all true)", s["unstable_nominal"]),
            ("float margins checked", s["float_samples"]),
            ("float margins above the truth (> 10⁻⁶ relative)", s["float_over"]),
            ("float margins infinite where the truth is finite", s["float_inf_missed"]),
            ("bad-input cases (CLI / API / TOML)", mi["n_cases"]),
            ("bad-input cases handled as required", mi["as_required"])]
    return ("\n| audit (experiments/audit.py) | count |\n|---|---|\n"
            + "".join(f"| {k} | {v} |\n" for k, v in rows))


@fragment("audit-misuse-kinds", _AUDIT)
def _audit_misuse_kinds(res: dict) -> str:
    k = res["misuse"]["by_kind"]
    return f"{k['cli']} CLI, {k['api']} API and {k['toml']} TOML cases"


@fragment("audit-float-over", _AUDIT)
def _audit_float_over(res: dict) -> str:
    return f"{res['margins']['summary']['float_over_rel_max']:.1e}"


@fragment("audit-command", _AUDIT)
def _audit_command(res: dict) -> str:
    s = res["margins"]["summary"]
    return (f"`python experiments/audit.py --n {s['n_controllers']} --seed {s['seed']} "
            f"--jobs {s['jobs']}`")


# --------------------------------------------------------------- the literal δ (README item 1)
@fragment("delta-literal-tau", _DELTA)
def _delta_literal_tau(res: dict) -> str:
    return f"{1e3 * _reading(res, 'literal 10³ rad/s')['tau_max_at_400_s']:.2f} ms"


@fragment("delta-literal-sim", "docs/data/delta_evidence.json")
def _delta_literal_sim(res: dict) -> str:
    r = next(r for r in res["rows"] if r["omega0_rad_s"] == 400 and r["delta_rad_s"] == 1e3)
    return (("contact lost" if r["contact_lost"] else "contact kept")
            + f", {r['rms_force_N']:.0f} N RMS")


@fragment("delta-large-same-limits", _DELTA)
def _delta_large_same_limits(res: dict) -> str:
    ref = _reading(res, "10³·ω0")
    keys = ("omega0_max_analytic_rad_s", "omega0_max_floquet_rad_s")
    big = [r for r in res["rows"] if r["delta_rad_s"] != "" and isinstance(r["delta_rad_s"], float)
           and r["delta_rad_s"] >= 1e5]
    dev = max(abs(r[k] / ref[k] - 1) for r in big for k in keys)
    return f"any δ ≥ 10⁵ rad/s gives the same limits within {100 * dev:.1f} %"


# -------------------------------------------------------------- design constants and ρ*
_DCONST = "docs/data/design_constants.json"


@fragment("design-bandwidth-readme", _DCONST)
def _design_bandwidth_readme(res: dict) -> str:
    return (f"ω_b/ω0 = {res['omega_b_ratio']:.4f} = √(2 + (3/2)√2), α_b = √(2/3), "
            f"α3 = √(2 + √2) = {res['alpha3']['1']:.3f}")


@fragment("design-bandwidth-md", _DCONST)
def _design_bandwidth_md(res: dict) -> str:
    return (f"\n- Second definition, |T(jω_b)| = max|T|/√2 for T = (2ω0 s + ω0²)/(s + ω0)², "
            f"computed numerically:\n  ω_b/ω0 = {res['omega_b_ratio']:.7f} = √(2 + (3/2)√2) "
            f"(the paper's garbled \"√(2 + 3/2)√2\"), peak |T| = {res['peak']:.5f} = 2/√3 at\n"
            f"  ω0/√2, α_b = {res['alpha_b']:.5f} = √(2/3). First definition (α_b = 1/√2 "
            f"absolute): ω_b/ω0 = {res['omega_b_ratio_first_definition']:.4f} = √(3 + √10).\n"
            f"- α3 = α_b (1 + (ω_b/ω0)²)^(m3/2): **α3 = {res['alpha3']['1']:.5f} = √(2 + √2) "
            f"for m3 = 1** (the paper's \"≈ 2\"),\n  {res['alpha3']['2']:.4f} for m3 = 2.\n")


@fragment("pd-excess", _DCONST)
def _pd_excess(res: dict) -> str:
    return f"2/α3 = {res['pd_excess']:.3f}"


def _design_row(res: dict, kind: str) -> dict:
    return next(r for r in res["rows"] if r["kind"] == kind)


@fragment("design-bandwidths", "docs/data/design_table.json")
def _design_bandwidths(res: dict) -> str:
    b = {k: _design_row(res, k)["bandwidth_ratio"] for k in ("pd", "hinf", "h2")}
    return (f"**{b['pd']:.4f} (PD, δ = 10³ ω0), {b['hinf']:.4f} (H∞), {b['h2']:.4f} (H2, "
            "γ = 10³)**")


@fragment("pd-norm-at-rho-star", "docs/data/design_table.json")
def _pd_norm(res: dict) -> str:
    return f"{_design_row(res, 'pd')['achieved_norm']:.3f}"


@fragment("design-dimensions", "docs/data/design_table.json")
def _design_dimensions(res: dict) -> str:
    return " / ".join(str(_design_row(res, k)["dimension"]) for k in ("pd", "hinf", "h2"))


def _rho_star(res: dict) -> float:
    rhos = {round(r["rho"], 6) for r in res["rows"] if r["kind"] == "hinf"}
    if len(rhos) != 1:
        raise ValueError(f"ρ* differs between the ω0 of the design table: {sorted(rhos)}")
    return rhos.pop()


@fragment("rho-star", "docs/data/design_table.json")
def _rho_star_fragment(res: dict) -> str:
    return f"ρ* = {_rho_star(res):.6f}"


# ------------------------------------------------------------------------ simulator speed
@fragment("bench-simulate", "docs/data/bench_simulate.json")
def _bench_simulate(res: dict) -> str:
    d = res["rms_rel_diff"]
    rows = [(f"study grid: PD, {res['n_omega0']} ω0 (50–1000 rad/s) × {res['n_tau_m']} τ_m "
             f"(1/800…1/200 s), {res['n_runs']} runs × 2 s",
             f"{res['grid_wall_s']:.2f} s ({res['grid_cpu_s']:.2f} s CPU)"),
            ("time per run (batched)", f"{1e3 * res['per_run_s']:.1f} ms"),
            ("one run with `solve_ivp` (LSODA, Python RHS, rtol 10⁻⁸), PD ω0 = 400, "
             "τ_m = 1/400", f"{res['reference_wall_s']:.0f} s ({res['reference_cpu_s']:.0f} s "
             f"CPU; {_sci(res['reference_nfev'])} RHS calls)"),
            ("speed-up per run", f"≈ {_sig2(res['speed_up'])}× in wall time, ≈ "
             f"{_sig2(res['reference_cpu_s'] / (res['grid_cpu_s'] / res['n_runs']))}× in CPU "
             "time"),
            ("RMS agreement batched vs LSODA (position, force, Euclidean)",
             ", ".join(_sci(d[k]) for k in ("rms_position_m", "rms_force_N",
                                            "rms_position_euclid_m")) + " relative"),
            ("peak memory of the grid run", f"{res['peak_rss_mib']:.0f} MiB RSS (numba/LLVM "
             "included)")]
    return ("\n| quantity | value |\n|---|---|\n" + "".join(f"| {a} | {b} |\n" for a, b in rows)
            + f"\n(load average {res['load_avg_1min_start']:.1f} at the start and "
            f"{res['load_avg_1min_end']:.1f} at the end, {res['cores']} cores)\n")


def _sig2(x: float) -> str:
    """Two significant digits, thousands separated by a space (20 000)."""
    e = int(math.floor(math.log10(abs(x))))
    v = round(x, -(e - 1))
    return f"{v:,.0f}".replace(",", " ") if e >= 1 else f"{v:.2g}"


# ------------------------------------------------------------------------- LMI benchmark
_BLMI = "docs/data/bench_lmi.json"
_LMI_RUNS = ("eps=0.01,w2=0.01", "eps=0.0001,w2=0.0001")
_LMI_METHODS = (("lmi (this library), cold", "`lmi`, cold (construction included)"),
                ("lmi (this library), warm", "`lmi`, warm (`HinfWorkspace` reused)"),
                ("python-control hinfsyn (slycot)", "python-control `hinfsyn` (slycot `sb10ad`)"),
                ("dkpy HinfSynLmi (defaults)", "dkpy `HinfSynLmi`, defaults"),
                ("dkpy HinfSynLmi (strictness 1e-6)", "dkpy `HinfSynLmi`, strictness 1e−6"),
                ("dkpy HinfSynLmi (strictness 1e-4)", "dkpy `HinfSynLmi`, strictness 1e−4"),
                ("slycot sb10fd at our γ", "slycot `sb10fd` at our γ"))


def _ms(t: float) -> str:
    return f"{1e3 * t:.0f} ms" if t >= 1e-3 else f"{1e3 * t:.1f} ms"


def _lmi_row(rows, method):
    return next((r for r in rows if r["method"] == method), None)


def _lmi_status(r) -> str:
    """'certified (balanced)' from 'certified (balanced route)'."""
    return r["status"].replace(" route)", ")")


def _lmi_cells(r) -> list[str]:
    """time, γ, verified of one method (paper-plant table of docs/lmi.md)."""
    if r is None:
        return ["", "not run", ""]
    if "error" in r:
        return [_ms(r["time_s"]) if "time_s" in r else "",
                "no controller (status not optimal)" if "status" in r["error"] else r["error"],
                ""]
    g = f"{r['gamma']:.6f}" + (" (claimed)" if r["status"] == "reported" and
                                 r["method"].startswith("python-control") else "")
    if not r["stable"]:
        v = "**unstable**"
    else:
        v = f"{r['verified_norm']:.6f}"
        if r["status"].startswith(("certified", "verified")):
            v += f", {_lmi_status(r)}"
        elif r["verified_norm"] > r["gamma"] * (1 + 1e-9) and "sb10fd" in r["method"]:
            v += " (> γ)"
    return [_ms(r["time_s"]), g, v]


@fragment("bench-lmi-paper", _BLMI)
def _bench_lmi_paper(res: dict) -> str:
    a, b = (res[k] for k in _LMI_RUNS)
    lines = [f"| method | ε = w2 = 1e−2 (γ* = {a['gamma_opt_riccati']:.6f}): time | γ | verified "
             f"| ε = w2 = 1e−4 (γ* = {b['gamma_opt_riccati']:.6f}): time | γ | verified |",
             "|---|---|---|---|---|---|---|"]
    for m, label in _LMI_METHODS:
        cells = _lmi_cells(_lmi_row(a["rows"], m)) + _lmi_cells(_lmi_row(b["rows"], m))
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n" + "\n".join(lines) + "\n"


@fragment("bench-lmi-textbook", _BLMI)
def _bench_lmi_textbook(res: dict) -> str:
    t = res[_LMI_RUNS[0]]["textbook"]
    lines = [f"The textbook plant (python-control's `mixsyn` example shape), Riccati γ* = "
             f"{t['gamma_opt_riccati']:.6f}:", "", "| method | time/solve | γ | verified |",
             "|---|---|---|---|"]
    for m, label in _LMI_METHODS:
        r = _lmi_row(t["rows"], m)
        lines.append(f"| {label} | " + " | ".join(_lmi_cells(r)) + " |")
    return "\n" + "\n".join(lines) + "\n"


@fragment("bench-lmi-bisection", _BLMI)
def _bench_lmi_bisection(res: dict) -> str:
    parts = []
    for k, name in zip(_LMI_RUNS, ("ε = w2 = 1e−2", "ε = w2 = 1e−4")):
        b = res[k]["bisection"]
        parts.append(f"{name}: ρ_max = {b['rho_max_lmi']:.6f}, Riccati "
                     f"{b['rho_max_riccati']:.6f} ({100 * b['relative_difference']:+.3f} %), "
                     f"{b['solves']} solves in {b['wall_s']:.2f} s = {_ms(b['per_solve_s'])} "
                     f"per solve including construction, final controller {b['final_status']}")
    return "Bisection on ρ at γ = 1 (elimination LMIs, compiled once): " + "; ".join(parts)


def _lmi_load(res: dict) -> str:
    lo = min(res[k]["load_avg_1min_start"] for k in _LMI_RUNS)
    hi = max(max(res[k]["load_avg_1min_start"], res[k]["load_avg_1min_end"]) for k in _LMI_RUNS)
    return f"load average {lo:.1f}–{hi:.1f}"


@fragment("bench-lmi-setup", _BLMI)
def _bench_lmi_setup(res: dict) -> str:
    a = res[_LMI_RUNS[0]]
    v = a["versions"]
    return (f"One run of `python experiments/bench_lmi.py --repeats {a['repeats']}` and one with "
            f"`--eps 1e-4 --w2 1e-4` (the design defaults), dkpy {v['dkpy']} and python-control "
            f"{v['control']} / slycot {v['slycot']} in the same process, on {a['cores']} cores "
            f"({_lmi_load(res)}; CPU time of the two runs {a['cpu_s']:.0f} s and "
            f"{res[_LMI_RUNS[1]]['cpu_s']:.0f} s). Times are medians of {a['repeats']} repeats")


@fragment("bench-lmi-readme", _BLMI)
def _bench_lmi_readme(res: dict) -> str:
    a, b = (res[k] for k in _LMI_RUNS)

    def v(r):
        if r is None or "error" in r:
            return "no controller"
        return f"{r['verified_norm']:.4g}" if r["stable"] else "unstable"

    lines = [f"Benchmark (`python experiments/bench_lmi.py`, paper plant at ω0 = "
             f"{a['plant']['omega0_rad_s']:.0f} rad/s, ρ = {a['plant']['rho']:g}; ε = w2 = 10⁻² "
             f"(Riccati γ* = {a['gamma_opt_riccati']:.6f}) and the design defaults 10⁻⁴ (γ* = "
             f"{b['gamma_opt_riccati']:.6f}); medians of {a['repeats']} on {a['cores']} cores, "
             f"{_lmi_load(res)}; details in docs/lmi.md):", "",
             "| method | time per solve (10⁻² / 10⁻⁴) | verified closed-loop γ (10⁻² / 10⁻⁴) |",
             "|---|---:|---|"]
    for m, label in (_LMI_METHODS[0], _LMI_METHODS[1]):
        ra, rb = _lmi_row(a["rows"], m), _lmi_row(b["rows"], m)
        cert = ", certified" if all(r["status"].startswith("certified") for r in (ra, rb)) else ""
        lines.append(f"| {label} | {_ms(ra['time_s'])[:-3]} / {_ms(rb['time_s'])} | "
                     f"{v(ra)} / {v(rb)}{cert} |")
    ba, bb = a["bisection"], b["bisection"]
    fin = ("final controller certified" if ba["final_status"] == bb["final_status"] == "certified"
           else f"final controller {ba['final_status']} / {bb['final_status']}")
    lines.append(f"| `lmi`, one solve inside the ρ bisection | {_ms(ba['per_solve_s'])[:-3]} / "
                 f"{_ms(bb['per_solve_s'])} | {fin} |")
    for m, label in (_LMI_METHODS[2], _LMI_METHODS[3], _LMI_METHODS[5]):
        ra, rb = _lmi_row(a["rows"], m), _lmi_row(b["rows"], m)
        ta = _ms(ra["time_s"])[:-3] if ra and "time_s" in ra else "—"
        tb = _ms(rb["time_s"]) if rb and "time_s" in rb else "—"
        lines.append(f"| {label} | {ta} / {tb} | {v(ra)} / {v(rb)} |")
    return "\n" + "\n".join(lines) + "\n"


@fragment("bench-lmi-per-solve", _BLMI)
def _bench_lmi_per_solve(res: dict) -> str:
    t = sorted(res[k]["bisection"]["per_solve_s"] for k in _LMI_RUNS)
    return f"{_ms(t[0])[:-3]}–{_ms(t[1])}"


@fragment("bench-lmi-dkpy-factor", _BLMI)
def _bench_lmi_dkpy_factor(res: dict) -> str:
    f = [r["verified_norm"] / res[k]["gamma_opt_riccati"] for k in _LMI_RUNS
         for r in res[k]["rows"] if r["method"].startswith("dkpy") and "error" not in r
         and r["stable"]]
    return f"{min(f):.1f}–{max(f):.1f}×" if f else "never stable"


@fragment("lmi-below-analytic", _STAB)
def _lmi_below_analytic(res: dict) -> str:
    """The LMI limit's gap below the analytic one: its range over the rows, and the rows
    where the bisection stops at its lower end (gap ≥ 4.9 %, the 0.95 ω_an start)."""
    gap = {(r["controller"], r["tau_m_s"]): 100 * (1 - r["omega0_max_lmi_rad_s"]
                                                 / r["omega0_max_analytic_rad_s"])
           for r in res["rows"]}
    low = {k: g for k, g in gap.items() if g >= 4.9}
    rest = [g for k, g in gap.items() if k not in low]
    text = f"The LMI limit is {min(rest):.2f}–{max(rest):.1f} % below the analytic limit"
    if low:
        kinds = sorted({k for k, _ in low})
        taus = " and ".join(_frac(t) for _, t in sorted(low, key=lambda k: k[1]))
        text += (f", except {', '.join(_LABEL[k] for k in kinds)} at τ_m = {taus} s "
                 f"({max(low.values()):.1f} %")
    return text


@fragment("floquet-above-analytic", _STAB)
def _floquet_above_analytic(res: dict) -> str:
    d = [100 * (r["omega0_max_floquet_rad_s"] / r["omega0_max_analytic_rad_s"] - 1)
         for r in res["rows"]]
    return f"+{min(d):.0f} to +{max(d):.0f} %"


@fragment("h2-hsv-poles", _DCONST)
def _h2_hsv_poles(res: dict) -> str:
    h = res["h2"]
    hsv = ", ".join(f"{x:.2g}" if x < 0.1 else f"{x:.2f}" for x in h["hankel_singular_values"])
    p = h["poles_real"]
    return (f"Hankel singular values {hsv} after\n  balancing) → **dimension 8**. Poles: −ω1 "
            f"(double, {_sci(-p[-1])} ω0), ≈ −{-p[1]:.2f} ω0, {_sci(p[0]).replace('-', '−')} ω0")


@fragment("h2-vs-genuine", _DCONST)
def _h2_vs_genuine(res: dict) -> str:
    h = res["h2"]
    return (f"At γ = 10³ the two\nagree to {_sci(h['gamma_1e3_vs_d11_dropped'])} over "
            f"0.1–100 ω0 ({_sci(h['gamma_1e2_vs_d11_dropped'])} at γ = 10²)")


@fragment("h2-w1-strictly-proper", _DCONST)
def _h2_w1sp(res: dict) -> str:
    h = res["h2"]
    lo, hi = h["w1_strictly_proper_vs_d11_dropped"]
    return (f"its controller differs by {100 * lo:.0f}–{100 * hi:.0f} % in\n0.1–100 ω0, its own "
            f"cost is {h['w1_strictly_proper_cost']:.5f} (vs "
            f"{h['gamma_1e3_cost_w1_strictly_proper']:.5f} for the γ = 10³ controller), "
            f"bandwidth {h['w1_strictly_proper_bandwidth_ratio']:.3f} ω0")


@fragment("h2-vs-genuine-readme", _DCONST)
def _h2_vs_genuine_readme(res: dict) -> str:
    h = res["h2"]
    lo, hi = h["w1_strictly_proper_vs_d11_dropped"]
    return (f"to {_sci(h['gamma_1e3_vs_d11_dropped'])}; an H2 design with a strictly proper W1 "
            f"is a different problem ({100 * lo:.0f}–{100 * hi:.0f} %\n   different controller)")


@fragment("h2-cost", "docs/data/design_table.json")
def _h2_cost(res: dict) -> str:
    return f"{_design_row(res, 'h2')['achieved_norm']:.5f}"


# --------------------------------------------------------------- the LMI library's audit
_LMI_AUDIT = "experiments/audit_lmi.json"


def _e(x: float) -> str:
    """1.3e−8 style (the docs' notation for tolerances and tightness)."""
    m = f"{x:.1e}".replace("e-0", "e−").replace("e+0", "e").replace("e-", "e−")
    return "1" + m[3:] if m.startswith("1.0e") else m


@fragment("lmi-audit-family", _LMI_AUDIT)
def _lmi_audit_family(res: dict) -> str:
    return (f"The family has {res['systems']} seeded systems (seed {res['seed']}), "
            f"{res['per_class']} in each of {len(res['by_class'])} classes")


@fragment("lmi-audit-unstable-count", _LMI_AUDIT)
def _lmi_audit_unstable_count(res: dict) -> str:
    return f"{res['unstable']['systems']} further systems are unstable"


@fragment("lmi-audit-rtol", _LMI_AUDIT)
def _lmi_audit_rtol(res: dict) -> str:
    return f"`rtol` = {_e(res['rtol'])}"


def _statuses(st: dict) -> str:
    return ", ".join(f"{k} {v}" for k, v in st.items())


@fragment("lmi-audit-table", _LMI_AUDIT)
def _lmi_audit_table(res: dict) -> str:
    h, g = res["hinf"], res["h2"]
    q = ("0.5", "0.9", "0.99", "1.0")

    def tight(x):
        return " / ".join(_e(x["tightness_quantiles"][k]) for k in q)
    nh, ng = h["status"].get("certified", 0), g["status"].get("certified", 0)
    rows = [("statuses", _statuses(h["status"]), _statuses(g["status"])),
            ("false certificates", h["false_certificates"], g["false_certificates"]),
            ("uncertified results with a value", h["uncertified_with_value"],
             g["uncertified_with_value"]),
            ("certified but `verify(exact=True)` fails", h["exact_recheck_failed"],
             g["exact_recheck_failed"]),
            ("`rel_gap` understates the tightness", h["rel_gap_understated"],
             g["rel_gap_understated"]),
            ("tightness, median / 90 % / 99 % / max", tight(h), tight(g)),
            (f"certified within 10·rtol = {_e(10 * res['rtol'])}",
             f"{h['within_10_rtol']} of {nh}", f"{g['within_10_rtol']} of {ng}"),
            ("certified within 1e−3", f"{h['within_1e-3']} of {nh}",
             f"{g['within_1e-3']} of {ng}")]
    lines = ["| | H∞ (`hinf_norm`, LMI) | H2 (`h2_norm`, LMI) |", "|---|---|---|"]
    lines += [f"| {a} | {b} | {c} |" for a, b, c in rows]
    lines += ["", "Certified / not certified / solver failed (or infeasible), by class:", "",
              "| class | H∞ | H2 |", "|---|---|---|"]

    def by(x, c):
        s = x["status_by_class"].get(c, {})
        return (f"{s.get('certified', 0)} / {s.get('not_certified', 0)} / "
                f"{s.get('solver_failed', 0) + s.get('infeasible', 0)}")
    lines += [f"| {c} | {by(h, c)} | {by(g, c)} |" for c in sorted(res["by_class"])]
    m = res["ham"]
    u = res["unstable"]
    lines += ["", f"Hamiltonian routine: status `computed` for "
              f"{m['status'].get('computed', 0)} of {res['systems']}; below the rigorous lower "
              f"bound (by more than 1e−9): **{m['below_rigorous_lower_bound']}**; |value/lower − 1| "
              f"median {_e(m['rel_error_quantiles']['0.5'])}, 99 % "
              f"{_e(m['rel_error_quantiles']['0.99'])}, max {_e(m['rel_error_quantiles']['1.0'])}.",
              "", f"Unstable systems: {u['systems']} (all unstable by the enclosures: "
              f"{u['truth_unstable']}); refused (`ValueError`) by the Hamiltonian routine "
              f"{u['refused']['ham']}, by `hinf_norm` {u['refused']['hinf']}, by `h2_norm` "
              f"{u['refused']['h2']}; a number returned: "
              f"{sum(u['returned_a_number'].values())}.",
              "", f"Truth: stability undecided for {res['truth_unknown']} systems, H∞ bracket "
              f"missing for {res['hinf_bracket_missing']} (excluded from the H∞ counts). Wall "
              f"time {res['wall_s'] / 60:.0f} min on 2 shared cores."]
    return "\n" + "\n".join(lines) + "\n"


@fragment("lmi-audit-uncertified", _LMI_AUDIT)
def _lmi_audit_uncertified(res: dict) -> str:
    names = {"near_unstable": "near-unstable", "lightly_damped": "lightly damped",
             "non_normal": "non-normal", "multi_scale": "multi-time-scale",
             "random": "random", "feedthrough": "high-feedthrough"}
    n = {c: s.get("not_certified", 0) + s.get("solver_failed", 0)
         for c, s in res["hinf"]["status_by_class"].items()}
    parts = [f"{names.get(c, c)} ({k})" for c, k in sorted(n.items(), key=lambda x: -x[1]) if k]
    return ", ".join(parts[:-1]) + " and " + parts[-1] if len(parts) > 1 else "".join(parts)


@fragment("ideal-pd-limit-400", _DELTA)
def _ideal_pd_limit_400(res: dict) -> str:
    return f"{_reading(res, 'ideal (∞)')['omega0_max_analytic_rad_s']:.1f} rad/s"


@fragment("delta-literal-sim-force", "docs/data/delta_evidence.json")
def _delta_literal_sim_force(res: dict) -> str:
    r = next(r for r in res["rows"] if r["omega0_rad_s"] == 400 and r["delta_rad_s"] == 1e3)
    return (("loses contact" if r["contact_lost"] else "keeps contact")
            + f", with an RMS force error of {r['rms_force_N']:.0f} N")


@fragment("bench-simulate-speedup", "docs/data/bench_simulate.json")
def _bench_simulate_speedup(res: dict) -> str:
    return f"≈ {_sig2(res['speed_up'])}×"


# ---------------------------------------------------------------------- claims of the paper
_CLAIMS = "docs/data/claims.json"


def _verdict_of(verdict: str, part: str) -> str:
    """'reproduced' / 'contradicted' for ``part`` ('force', 'position') of a magnitudes
    verdict such as 'partly: force reproduced, position contradicted (…)'."""
    if verdict == "reproduced" or verdict == "contradicted":
        return verdict
    m = re.search(part + r" (reproduced|contradicted)", verdict)
    return m.group(1) if m else verdict


def _head(verdict: str) -> str:
    """The verdict's first word ('partly' of 'partly: …')."""
    return verdict.split(":")[0]


@fragment("claims-readme", _CLAIMS)
def _claims_readme(res: dict) -> str:
    v, a, t = res["verdicts"], res["at_400"], res["theta2_hinf_400"]
    forces = ", ".join(f"{_LABEL[k]} {a[k]['rms_force_N']:.1f} N" for k in ("pd", "hinf", "h2"))
    pos = a["hinf"]["rms_position_m"] * 1e6
    text = (f"errors of several N at ω0 = 400 rad/s — {_verdict_of(v['magnitudes'], 'force')} "
            f"({forces}); several µm — {_verdict_of(v['magnitudes'], 'position')} (≈ {pos:.0f} "
            f"µm, set by the fixed {_trajectory_loop({})[:-5]} trajectory loop, see below); "
            "PD ≈ H∞ better than H2 — "
            f"{_head(v['ranking'])}; no stabilisation beyond 800 rad/s — {_head(v['limit800'])} "
            f"(see 2.); errors growing monotonically with τ_m — {_head(v['monotone_tau'])}; "
            f"dimensions 2/6/8 — {_head(v['dimensions'])}; no perceptible influence of ε and W2 "
            f"— {_head(v['eps_w2'])}.")
    if t:
        text += (f" θ2 = 5 instead of 10 changes the RMS position error by "
                 f"{100 * t['rms_position_change']:+.0f} % and the force error by "
                 f"{100 * t['rms_force_change']:+.0f} % (H∞, ω0 = 400 rad/s)").replace("-", "−")
        text += "."
    return text


@fragment("claims-study", _CLAIMS)
def _claims_study(res: dict) -> str:
    v, a, t, r = (res["verdicts"], res["at_400"], res["theta2_hinf_400"],
                  res["force_ratios"])
    forces = ", ".join(f"{_LABEL[k]} {a[k]['rms_force_N']:.1f} N" for k in ("hinf", "pd", "h2"))
    lines = [f"- error magnitudes at ω0 = 400 ({forces}; position ≈ "
             f"{a['hinf']['rms_position_m'] * 1e6:.0f} µm): {v['magnitudes']};",
             "- PD ≈ H∞, both better than H2: " + v["ranking"]
             + (f" (median RMS force H∞/PD = {r['hinf_over_pd']:.2f}, H2/PD = "
                f"{r['h2_over_pd']:.2f} over the {r['n_omega0']} ω0 where all three are stable)"
                if r else "") + ";",
             f"- no controller stabilises beyond 800 rad/s at τ_m = 1/400 s: {v['limit800']};",
             f"- monotone growth with τ_m: {v['monotone_tau']};",
             f"- dimensions 2 / 6 / 8: {v['dimensions']};",
             f"- ε and W2 without perceptible influence: {v['eps_w2']};"]
    if t:
        lines.append("- θ2 = 5 instead of 10 (H∞, ω0 = 400 rad/s): " + (
            f"RMS position {100 * t['rms_position_change']:+.0f} %, RMS force "
            f"{100 * t['rms_force_change']:+.0f} %").replace("-", "−") + " (informational).")
    lines.append(f"\n(`docs/data/claims.json`, from the `rtverify reproduce` run of commit "
                 f"{(res['commit_of_the_run'] or 'unknown')[:12]}"
                 + (" with uncommitted changes" if res["run_had_uncommitted_changes"] else "")
                 + ", `python experiments/claims_summary.py OUT --data docs/data/claims.json`)")
    return "\n" + "\n".join(lines) + "\n"


@fragment("position-error-400", _CLAIMS)
def _position_error_400(res: dict) -> str:
    return f"≈ {res['at_400']['hinf']['rms_position_m'] * 1e6:.0f} µm"


# ------------------------------------------------------------------ reproduce timing
@fragment("bench-reproduce", "docs/data/bench_reproduce.json")
def _bench_reproduce(res: dict) -> str:
    c = res["cold"]
    st = c["stages_s"]

    def g(k):
        return st.get(k, st.get(f"  {k} (overlapped)", math.nan))
    text = (f"cold cache, {c['rows']} rows / {c['scenarios']} unique scenarios of 2 s): "
            f"{c['total_s']:.0f} s wall and {c['cpu_s']:.0f} s CPU on {c['cores']} cores at load "
            f"average {c['load_avg_1min_start']:.1f}–{c['load_avg_1min_end']:.1f}; of that the "
            f"sweeps, the certified margins, the limits and the time responses run at the same "
            f"time ({st['sweeps+certify+time_response']:.0f} s together: sweeps {g('sweeps'):.0f} "
            f"s, certified margins {g('certify'):.0f} s, limits {g('limits'):.0f} s, time "
            f"responses {g('time_response'):.0f} s, ε/W2 sensitivity {g('eps_w2'):.0f} s), then "
            f"figures {st['figures']:.0f} s, tables {st['tables']:.0f} s, LaTeX {st['latex']:.0f} s")
    w = res.get("warm")
    if w:
        text += (f". A warm re-run (cache hit) takes {w['total_s']:.0f} s ({w['cpu_s']:.0f} s CPU, "
                 f"load {w['load_avg_1min_start']:.1f})")
    return text


@fragment("bench-reproduce-readme", "docs/data/bench_reproduce.json")
def _bench_reproduce_readme(res: dict) -> str:
    c, w = res["cold"], res.get("warm")
    return (f"{c['total_s']:.0f} s cold ({c['cpu_s']:.0f} s CPU, load average "
            f"{c['load_avg_1min_start']:.0f})" + (f", {w['total_s']:.0f} s warm" if w else ""))


# ------------------------------------------------- refutation: cold run, routes, certificate speed
_REFUTE_COLD = "docs/data/refute_cold_run.json"
_BENCH_CERTIFY = "docs/data/bench_certify.json"
_REFUTE_MEMBERS = "paper/refute/refute_members.csv"


def _load_pair(res: dict) -> str:
    a, b = res.get("load_average_start"), res.get("load_average_end")
    return f"load average {a[0]:.1f} at the start, {b[0]:.1f} at the end"


@fragment("refute-cold", _REFUTE_COLD)
def _refute_cold(res: dict) -> str:
    return (f"{res['n_members']} designs; {res['wall_s']:.0f} s cold on {res['nproc']} cores "
            f"with `--jobs {res['jobs']}` ({_load_pair(res)}; {res['cpu_s']:.0f} s CPU; of the "
            f"wall time {res['stages_s']['design']:.0f} s designs, "
            f"{res['stages_s']['certify']:.0f} s certificates, "
            f"{res['stages_s']['simulate'] + res['stages_s']['convergence']:.0f} s simulations)")


def _route_list(groups: dict) -> str:
    return "; ".join(f"{g}: {v['members']} members, {v['sum_s']:.0f} s (median "
                     f"{v['median_s']:.1f} s, max {v['max_s']:.1f} s)"
                     for g, v in sorted(groups.items(), key=lambda kv: -kv[1]["sum_s"]))


@fragment("refute-cold-routes", _REFUTE_COLD)
def _refute_cold_routes(res: dict) -> str:
    same = ("the tables equal the previously committed ones apart from the route column"
            if res["identical_except_routes"] else
            "besides the route column the tables differ from the previously committed ones in: "
            + "; ".join(res["differences"][:5]))
    return (f"time per certificate in its worker, by the route that decided it: "
            f"{_route_list(res['certificate_s_by_route'])}; total "
            f"{res['certificate_s_total']:.0f} s; {same} "
            f"({len({c.split(': ')[0] for c in res['route_changes']})} members certified by "
            "another route than before)")


def _counts(rows, col, where=lambda r: True) -> dict:
    out: dict = {}
    for r in rows:
        if where(r):
            k = r.get(col)
            k = "" if k is None or (isinstance(k, float) and math.isnan(k)) else str(k)
            out[k] = out.get(k, 0) + 1
    return out


def _fmt_counts(c: dict) -> str:
    return ", ".join(f"{n} `{k}`" for k, n in sorted(c.items(), key=lambda kv: (-kv[1], kv[0])))


@fragment("refute-routes", _REFUTE_MEMBERS)
def _refute_routes(res: dict) -> str:
    rows = res["rows"]
    cert = _counts(rows, "lmi_route", lambda r: r["robust_status"] == "certified")
    hh = _counts(rows, "lmi_route", lambda r: r["robust_status"] == "certified"
                 and r["family"] in ("hinf", "h2"))
    st = _counts(rows, "robust_status")
    return (f"{st.get('certified', 0)} `certified` ({_fmt_counts(cert)}; of them the "
            f"{sum(hh.values())} H∞/H2 members: {_fmt_counts(hh)}), "
            f"{st.get('unstable', 0)} `unstable`, {st.get('not_certified', 0)} `not_certified`")


@fragment("certify-speed-hard", _BENCH_CERTIFY)
def _certify_speed_hard(res: dict) -> str:
    lines = ["| member | order | earlier route: CPU s (route) | this release: CPU s (route) | "
             "decision |", "|---|---:|---:|---:|---|"]
    for r in res["hard"]:
        e, n = r["earlier"], r["now"]
        same = n["status"] if n["status"] == e["status"] else f"{e['status']} → {n['status']}"
        lines.append(f"| `{r['member']}` | {r['order']} | {e['cpu_s']:.1f} (`{e['route']}`) | "
                     f"{n['cpu_s']:.1f} (`{n['route']}`) | {same} |")
    lines.append(f"\n(both routes run one after the other in one process, "
                 f"{_load_pair(res)})")
    return "\n" + "\n".join(lines) + "\n"


@fragment("certify-speed-refute", _BENCH_CERTIFY)
def _certify_speed_refute(res: dict) -> str:
    r = res["refute"]
    earlier = "; ".join(f"{k}: {v:.0f} s" for k, v in r["earlier_cold_s"].items())
    return (f"{r['wall_s']:.0f} s wall, {r['cpu_s']:.0f} s CPU with `--jobs {r['jobs']}` on "
            f"{r['nproc']} cores ({_load_pair(r)}); earlier: {earlier}")


@fragment("certify-speed-clarabel", _BENCH_CERTIFY)
def _certify_speed_clarabel(res: dict) -> str:
    return (f"{res['lmi_clarabel_s_pd']:.2f} s PD, {res['lmi_clarabel_s_hinf']:.2f} s H∞, "
            f"{res['lmi_clarabel_s_h2']:.2f} s H2 (paper designs at ω0 = 400 rad/s, median; "
            f"{_load_pair(res)})")


@fragment("certify-speed-margin-float", _BENCH_CERTIFY)
def _certify_speed_margin_float(res: dict) -> str:
    return ", ".join(f"{res[f'margin_float_ms_{k}']:.1f} ms {n}"
                     for k, n in (("pd", "PD"), ("hinf", "H∞"), ("h2", "H2")))


@fragment("certify-speed-margin-certified", _BENCH_CERTIFY)
def _certify_speed_margin_certified(res: dict) -> str:
    return ", ".join(f"{res[f'margin_certified_ms_{k}']:.0f} ms {n}"
                     for k, n in (("pd", "PD"), ("hinf", "H∞"), ("h2", "H2")))


@fragment("refute-cold-target", _REFUTE_COLD)
def _refute_cold_target(res: dict) -> str:
    t = res["target_s"]
    earlier = "; ".join(f"{k}: {v:.0f} s" for k, v in res["earlier_cold_s"].items())
    return (f"the {t:.0f} s target on {res['nproc']} idle cores is "
            f"{'reached' if res['wall_s'] <= t else 'not reached'} (earlier: {earlier})")


# ------------------------------------------------------------ the frozen loop along the circle
@fragment("m-n-range", _DCONST)
def _m_n_range(res: dict) -> str:
    lo = res["loop"]
    return f"{lo['m_n_min_kg']:.2f} to {lo['m_n_max_kg']:.1f} kg"


@fragment("m-n-range-readme", _DCONST)
def _m_n_range_readme(res: dict) -> str:
    lo = res["loop"]
    return f"{lo['m_n_min_kg']:.1f} to {lo['m_n_max_kg']:.0f} kg"


@fragment("worst-configuration", _DCONST)
def _worst_configuration(res: dict) -> str:
    lo = res["loop"]
    return f"m_n = {lo['m_n_max_kg']:.0f} kg (κ_min = {_sci(lo['kappa_min'])} s⁻²)"


@fragment("frozen-limit-range", _DCONST)
def _frozen_limit_range(res: dict) -> str:
    lo = res["loop"]
    return (f"{lo['ideal_pd_limit_400_worst']:.0f} rad/s (m_n = {lo['m_n_max_kg']:.0f} kg) to "
            f"{lo['ideal_pd_limit_400_best']:.0f} rad/s\n  (m_n = {lo['m_n_min_kg']:.1f} kg)")


# -------------------------------------------------- constants and defaults of the code itself
def _sci1(x: float) -> str:
    """a·10ⁿ with the mantissa's trailing zeros dropped (5·10⁷, 2·10⁻⁴), 10ⁿ for a = 1."""
    e = int(math.floor(math.log10(abs(x)) + 1e-12))
    m = x / 10**e
    sup = str(e).translate(str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹"))
    return f"10{sup}" if math.isclose(m, 1.0) else f"{m:.3g}·10{sup}"


@fragment("sim-divergence-thresholds", None)
def _sim_divergence_thresholds(res: dict) -> str:
    from rtverify.simulate import SimulationOptions

    o = SimulationOptions()
    return (f"|tangential error| > {100 * o.max_position_error_m:g} cm, |force error| > "
            f"{_sci1(o.max_force_error_N)} N")


@fragment("sim-max-steps", None)
def _sim_max_steps(res: dict) -> str:
    from rtverify.simulate._simulate import MAX_STEPS

    return f"{_sci1(MAX_STEPS)} steps"


@fragment("sim-settle", None)
def _sim_settle(res: dict) -> str:
    from rtverify.simulate import SimulationOptions

    return f"{_sci1(SimulationOptions().settle_N)} N"


@fragment("sim-default-dt", None)
def _sim_default_dt(res: dict) -> str:
    from rtverify.simulate import SimulationOptions

    return f"{_sci1(SimulationOptions().dt_s)} s"


@fragment("pd-delta-default", None)
def _pd_delta_default(res: dict) -> str:
    from rtverify.design import DEFAULT_DELTA_FACTOR

    return f"{_sci1(DEFAULT_DELTA_FACTOR)} ω0"


@fragment("bench-lmi-sb10fd", _BLMI)
def _bench_lmi_sb10fd(res: dict) -> str:
    """What the sb10fd controller at our γ does, per run: stable, and whether its verified
    closed-loop norm exceeds that γ."""
    parts = []
    for k, name in zip(_LMI_RUNS, ("1e−2", "1e−4")):
        r = _lmi_row(res[k]["rows"], "slycot sb10fd at our γ")
        if r is None or "error" in r:
            parts.append(f"at ε = {name} it gives no controller")
        elif not r["stable"]:
            parts.append(f"at ε = {name} its closed loop is unstable")
        else:
            over = r["verified_norm"] > r["gamma"] * (1 + 1e-9)
            parts.append(f"at ε = {name} it is stable with a closed-loop norm "
                         + ("above" if over else "within") + " that γ")
    return "A `sb10fd` controller at our γ: " + "; ".join(parts)


# ------------------------------------------- ε and W2: the numbers of design.md's verdict
def _sens_rows(res, param, value):
    return [r for r in res["rows"] if r["varied"] == param and r.get("bands")
            and math.isclose(r["value_rel"], value)]


@fragment("eps-phase-decade", _SENS)
def _eps_phase_decade(res: dict) -> str:
    ph = eps_w2_summary(res)["eps_rel"]["band_phase_deg"][1]
    return f"≈ {ph:.0f}°"


@fragment("error-frequency", _SENS)
def _error_frequency(res: dict) -> str:
    return (f"≈ {2 * math.pi / res['omega0_rad_s']:.3f} ω0 for k = 1 at ω0 = "
            f"{res['omega0_rad_s']:.0f} rad/s")


@fragment("eps-rms-decade", _SENS)
def _eps_rms_decade(res: dict) -> str:
    r = eps_w2_summary(res)["eps_rel"]["rms_force_pct"]
    th = [f"{t:g}" for t in res["theta2s_kg_m"]]
    return (f"by up to {r[th[-1]]:.1f} % per decade at θ2 = {th[-1]} and {r[th[0]]:.2f} % at "
            f"θ2 = {th[0]}")


@fragment("w2-rms-decade", _SENS)
def _w2_rms_decade(res: dict) -> str:
    return f"≈ {max(eps_w2_summary(res)['w2_rel']['rms_force_pct'].values()):.1f} %"


@fragment("sens-large-rows", _SENS)
def _sens_large_rows(res: dict) -> str:
    rows = _sens_rows(res, "eps_rel", 1e-2) + _sens_rows(res, "w2_rel", 1e-2)
    rho = max(abs(r["rho_change_pct"]) for r in rows)
    f = [abs(r[f"theta2_{t:g}"]["rms_force_change_pct"]) for r in rows
         for t in res["theta2s_kg_m"] if r[f"theta2_{t:g}"]["rms_force_change_pct"] is not None]
    return f"ρ* by up to {rho:.1f} % and the force error by {min(f):.0f}–{max(f):.0f} %"


@fragment("eps-below-default", _SENS)
def _eps_below_default(res: dict) -> str:
    th = f"{res['theta2s_kg_m'][-1]:g}"
    d = max(abs(r[f"theta2_{th}"]["rms_force_change_pct"])
            for r in _sens_rows(res, "eps_rel", 0.1 * res["defaults"]["eps_rel"]))
    return f"≈ {d:.1f} % (θ2 = {th})"


@fragment("penetration", None)
def _penetration(res: dict) -> str:
    from rtverify.model import StudyParams

    p = StudyParams()
    d = p.task.force_N / p.environment.stiffness_N_per_m
    return f"{1e3 * d:g} mm inside it (the penetration for {p.task.force_N:g} N)"


@fragment("structural-position-error", None)
def _structural_position_error(res: dict) -> str:
    """k_d Δ ψ̇_d / k_p of the trajectory PD (k_p = ω_x², k_d = 2 ω_x), Δ = F_d/K_e."""
    from rtverify.model import StudyParams

    p = StudyParams()
    d = p.task.force_N / p.environment.stiffness_N_per_m
    e = 2 * p.omega_x_rad_s * d * p.task.angular_rate_rad_s / p.omega_x_rad_s**2
    return f"k_d Δ ψ̇_d / k_p ≈ {1e6 * e:.0f} µm"


@fragment("floquet-resolution", None)
def _floquet_resolution(res: dict) -> str:
    import inspect

    from rtverify.certify._table import floquet_limits_batched

    d = {k: v.default for k, v in inspect.signature(floquet_limits_batched).parameters.items()}
    return (f"{d['n_grid']} points per round, {d['n_steps']} steps per period, "
            f"{d['newton_iterations']} Newton iterations")


# ------------------------------------------ which Lyapunov step certified the refutation's members
@fragment("hinf-verified-norm", "docs/data/design_table.json")
def _hinf_verified_norm(res: dict) -> str:
    return f"{_design_row(res, 'hinf')['achieved_norm']:.6f}"


@fragment("riccati-route-cells", "docs/data/design_table.json")
def _riccati_route_cells(res: dict) -> str:
    r = _design_row(res, "hinf")
    return (f"{r['rho']:.6f} | {r['achieved_norm']:.6f} | {r['order']} | "
            f"{r['bandwidth_ratio']:.4f}")


@fragment("trajectory-loop", None)
def _trajectory_loop(res: dict) -> str:
    from rtverify.model import StudyParams

    return f"{StudyParams().omega_x_rad_s:g} rad/s loop"


@fragment("trajectory-loop-stable", None)
def _trajectory_loop_stable(res: dict) -> str:
    """The fixed PD trajectory loop (k_p = ω_x², k_d = 2ω_x) with the drive lag is stable for
    τ_m < k_d/k_p = 2/ω_x."""
    from rtverify.model import StudyParams

    w = StudyParams().omega_x_rad_s
    return f"{w:g} rad/s loop, stable for τ_m < {1e3 * 2 / w:.0f} ms"


@fragment("sim-refine", None)
def _sim_refine(res: dict) -> str:
    from rtverify.simulate._simulate import REFINE_FACTOR

    return f"dt/{REFINE_FACTOR}"


@fragment("trajectory-lag-bound", None)
def _trajectory_lag_bound(res: dict) -> str:
    from rtverify.model import StudyParams

    return f"k_d/k_p = {1e3 * 2 / StudyParams().omega_x_rad_s:.0f} ms"
