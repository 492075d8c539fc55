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
    data : str
        Results file, relative to the repository root.
    render : callable
        ``render(results: dict) -> str``, the Markdown between the markers. A fragment whose
        text starts with a newline is a block (table, list); its lines are indented like the
        opening marker.
    """

    name: str
    data: str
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
    for data in sorted({f.data for f in FRAGMENTS.values() if f.data.endswith(".json")}):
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
        results = load_results_file(root / frag.data)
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


# "stability-table": the table itself is checked against docs/data/stability_table.csv by
# tests/test_docs_stability_table.py (its LMI column comes from that file's run)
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


# "pd-limits-400": the table itself is checked against docs/data/stability_table.csv by
# tests/test_docs_stability_table.py (its LMI column comes from that file's run)
def _pd_limits_400(res: dict) -> str:
    r = _row(res, "pd", 1 / 400)
    return (f"PD limit at τ_m = 1/400 s is {_num(r['omega0_max_analytic_rad_s'])} rad/s (worst "
            f"frozen configuration, certified), {_num(r['omega0_max_lmi_rad_s'])} rad/s (LMI, "
            f"all configurations and τ_m ∈ [1/800, 1/400]), "
            f"{_num(r['omega0_max_floquet_rad_s'], 1)} rad/s (Floquet multipliers of the "
            f"nonlinear periodic orbit) and {_num(r['omega0_max_simulated_rad_s'], 1)} rad/s "
            "(simulation, whole-period growth test)")


@fragment("h2-limits-400", _STAB)
def _h2_limits_400(res: dict) -> str:
    r = _row(res, "h2", 1 / 400)
    return (f"{_num(r['omega0_max_analytic_rad_s'])} certified, "
            f"{_num(r['omega0_max_floquet_rad_s'])} Floquet")


# "stability-table-full": the table itself is checked against docs/data/stability_table.csv by
# tests/test_docs_stability_table.py (its LMI column comes from that file's run)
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


@fragment("certified-limits-400", _STAB)
def _certified_400(res: dict) -> str:
    return (f"{_num(_row(res, 'pd', 1 / 400)['omega0_max_analytic_rad_s'])} (PD, δ = 10³ ω0) "
            f"and {_num(_row(res, 'hinf', 1 / 400)['omega0_max_analytic_rad_s'])} rad/s (H∞)")


@fragment("h2-analytic-400", _STAB)
def _h2_analytic_400(res: dict) -> str:
    return f"{_num(_row(res, 'h2', 1 / 400)['omega0_max_analytic_rad_s'])} rad/s"


@fragment("delta-literal-analytic", _DELTA)
def _delta_literal_analytic(res: dict) -> str:
    return f"{_num(_reading(res, 'literal 10³ rad/s')['omega0_max_analytic_rad_s'])} rad/s"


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
    lines = ["| command | median wall (s) | minus `python -c pass` (s) | CPU (s) |",
             "|---|---:|---:|---:|"]
    base = res["python_c_pass_s"]
    for r in res["rows"]:
        lines.append(f"| `{r['command']}` | {r['median_s']:.2f} | {r['median_s'] - base:.2f} | "
                     f"{r['median_cpu_s']:.2f} |")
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
    lines = ["| T_s (s) | qualified | best PD | best dynamic | best H∞/H2 | dynamic beats PD "
             "| H∞/H2 beat PD |", "|---|---:|---|---|---|---|---|"]
    for blk in res["per_sample_period"]:
        v = blk["verdict"]
        lines.append(f"| {_period(blk['sample_period_s'])} | {blk['n_qualified']} of "
                     f"{blk['n_members']} | {_best(v['best_pd'])} | {_best(v['best_dynamic'])} | "
                     f"{_best(v['best_hinf_h2'])} | {_yes(v['dynamic_beats_pd'])} | "
                     f"{_yes(v['hinf_h2_beats_pd'])} |")
    return "\n" + "\n".join(lines) + "\n"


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
    return (f"over all conditions of a sampling period, the best dynamic design's worst-case "
            f"force error is lower than the best PD's by {', '.join(per_T)}; condition by "
            f"condition the factor ranges {min(facs):.2f}–{max(facs):.2f}× (where both "
            f"qualify). “Dynamic controllers beat PD” fails in {no_dyn} of {n} conditions, "
            f"“H∞/H2 beat PD” fails in {no_hh} of {n} (no answer in {na_hh}), against "
            "“refuted” for both in the idealised criterion above")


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
