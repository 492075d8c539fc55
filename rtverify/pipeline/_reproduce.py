"""``reproduce``: the whole study, figures, tables and the compiled report in one call."""

from __future__ import annotations

import json
import math
import os
import shutil
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from rtverify.report._compile import PAPER_DIR, ReportBuild, compile_report
from rtverify.report._latex import latex_escape, latex_tt
from rtverify.report._paper import (design_summary, make_fig05, make_fig06_07_08, make_fig09_10,
                                    make_fig11_12, make_fig_stability, make_tables)
from rtverify.report._refute import load_refutation, write_refutation
from rtverify._io import atomic_write_text
from rtverify.pipeline._provenance import command_line, provenance
from rtverify.study._claims import check_claims
from rtverify.study._sensitivity import cached_eps_w2_sensitivity
from rtverify.study._config import StudyConfig, load_config
from rtverify.study._spec import ScenarioSpec, code_salt
from rtverify.study._study import certified_margins, run_study, stability_limits
from rtverify.study._sweep import write_table
from rtverify.study._timeresponse import time_response

__all__ = ["reproduce", "ReproduceResult", "time_response_specs", "REFUTE_DIR",
           "REALISTIC_DIR"]

#: The committed results of ``rtverify refute`` (written by ``experiments/refute.py --paper``),
#: re-rendered into the report when the output directory has no ``refute/`` of its own.
REFUTE_DIR = PAPER_DIR / "refute"
#: The committed results of ``rtverify refute --config experiments/configs/realistic.toml``
#: (``experiments/refute.py --config ... --paper``), re-rendered likewise.
REALISTIC_DIR = PAPER_DIR / "realistic"


@dataclass
class ReproduceResult:
    """What :func:`reproduce` produced.

    Attributes
    ----------
    out_dir : Path
    stage_times_s : dict of str -> float
        Wall-clock seconds per stage, in execution order; keys starting with spaces are the
        parts of an overlapped stage (not added to the total).
    results : DataFrame
        All sweep rows (``sweep`` and ``variant`` columns).
    sensitivity : dict
        The ε / W2 sensitivity (``rtverify.study._sensitivity``), for the ``eps_w2`` claim.
    claims : DataFrame
        ``claim_id``, ``claim``, ``evidence``, ``verdict``.
    limits : DataFrame
        LMI and Floquet ω0 limits (:func:`rtverify.study.stability_limits`).
    provenance : dict
        Command, git commit, dirty flag, package versions, date of this run.
    sources : dict
        Per part of the report (``designs``, ``sweeps``, ``time_response``, ``certify``,
        ``limits``, ``refute``): whether it was computed in this run or taken from the cache
        (and from which run), as one sentence.
    report : ReportBuild
        ``compiled`` / ``skipped`` (no latexmk; message says what to install) / ``failed``.
    figures, tables : list of Path
    """

    out_dir: Path
    stage_times_s: dict = field(default_factory=dict)
    results: pd.DataFrame | None = None
    designs: pd.DataFrame | None = None
    certified: pd.DataFrame | None = None
    sensitivity: dict | None = None
    claims: pd.DataFrame | None = None
    limits: pd.DataFrame | None = None
    provenance: dict = field(default_factory=dict)
    sources: dict = field(default_factory=dict)
    report: ReportBuild | None = None
    figures: list = field(default_factory=list)
    tables: list = field(default_factory=list)

    @property
    def pdf(self) -> Path | None:
        return self.report.pdf if self.report is not None else None

    def summary(self) -> dict:
        """JSON-ready summary (paths relative to ``out_dir``)."""
        rel = lambda p: os.path.relpath(p, self.out_dir)  # noqa: E731
        return {"out_dir": str(self.out_dir),
                "stage_times_s": {k: round(v, 3) for k, v in self.stage_times_s.items()},
                "total_s": round(sum(v for k, v in self.stage_times_s.items()
                                     if not k.startswith(" ")), 3),
                "report": None if self.report is None else
                {"status": self.report.status, "message": self.report.message,
                 "pdf": None if self.report.pdf is None else rel(self.report.pdf)},
                "claims": [] if self.claims is None else
                [{"claim_id": r.claim_id, "verdict": r.verdict} for r in self.claims.itertuples()],
                "n_scenarios": 0 if self.results is None else int(len(self.results)),
                "provenance": self.provenance, "sources": self.sources,
                "figures": [rel(p) for p in self.figures if str(p).endswith(".png")]}


def time_response_specs(cfg: StudyConfig) -> list[ScenarioSpec]:
    """Specs of the ``[time_response]`` section (first = the paper's H∞ response)."""
    tr = cfg.time_response
    if tr is None:
        return []
    out = []
    for name in tr["controllers"]:
        c = cfg.controllers[name]
        out.append(ScenarioSpec(controller=c.kind, omega0_rad_s=tr["omega0_rad_s"],
                                tau_m_s=tr["tau_m_s"], options=c.options, label=c.label,
                                **cfg.simulation))
    return out


def _count_files(d: Path) -> int:
    return sum(1 for _ in d.glob("*")) if d.is_dir() else 0


def _runs_log(cache: Path) -> list[dict]:
    f = cache / "runs.jsonl"
    if not f.is_file():
        return []
    out = []
    for line in f.read_text("utf-8").splitlines():
        try:
            out.append(json.loads(line))
        except ValueError:
            continue
    return out


def _filled_by(runs: list[dict], part: str, salt: str) -> str:
    """Which earlier run of this cache computed ``part`` with the same code (a phrase)."""
    for r in reversed(runs):
        if r.get("salt") == salt and r.get("computed", {}).get(part):
            commit = (r.get("commit") or "")[:12]
            return (f"written by the run of {r.get('date_utc', '?')}"
                    + (f" at commit {commit}" if commit else "")
                    + (" with uncommitted changes" if r.get("dirty") else ""))
    return "written by an earlier run with the same code (not recorded)"


def _source_phrase(part: str, computed, total, runs, salt) -> str:
    """Plain-text sentence: computed in this run, or from the cache and by which run."""
    if total is not None:
        if computed == total:
            return f"all {total} distinct scenarios computed in this run"
        cached = f"from the cache of this output directory, {_filled_by(runs, part, salt)}"
        if computed == 0:
            return f"all {total} distinct scenarios taken {cached}"
        return f"{computed} of {total} distinct scenarios computed in this run, the rest {cached}"
    if computed:
        return "computed in this run"
    return f"taken from the cache of this output directory, {_filled_by(runs, part, salt)}"


def _delta_tex(v) -> str:
    v = float(v)
    if math.isinf(v):
        return r"$\delta=\infty$"
    k = math.log10(v)
    num = f"10^{{{round(k)}}}" if abs(k - round(k)) < 1e-9 else f"{v:g}"
    return rf"$\delta={num}$\,\unit{{\radian\per\second}}"


def _meta_tex(cfg: StudyConfig, R: "ReproduceResult", responses) -> str:
    """``\\gen...`` macros used by ``paper/main.tex`` (all LaTeX)."""
    sim = cfg.simulation
    tr = cfg.time_response or {}
    specs = time_response_specs(cfg)
    pds = [(c.label, dict(c.options).get("delta_rad_s")) for c in cfg.controllers.values()
           if c.kind == "pd"]
    deltas = [d for _, d in pds if d is not None]
    try:
        from rtverify.design import DEFAULT_EPS_REL as eps
        eps_tex = f"10^{{{round(math.log10(eps))}}}"
    except ImportError:
        eps_tex = r"\mathrm{?}"
    prov = R.provenance
    macros = {
        "config": latex_escape(Path(cfg.source).name),
        "nscenarios": str(int(len(R.results))),
        "date": latex_escape(prov.get("date_utc", "")[:10]),
        "tend": f"{sim.get('t_end_s', 2.0):g}", "dt": f"{sim.get('dt_s', 1e-4):g}",
        "tmetric": f"{sim.get('t_metric_start_s', 1.0):g}",
        "trwzero": f"{tr.get('omega0_rad_s', 400.0):g}",
        "trtau": f"{tr.get('tau_m_s', 0.0025) * 1e3:g}",
        "thetatwo": f"{specs[0].theta2_kg_m:g}" if specs else "10",
        "trmain": latex_escape(specs[0].label) if specs else "--",
        "deltas": (" and ".join(_delta_tex(d) for d in dict.fromkeys(deltas))
                   if deltas else "the design default $\\delta$"),
        "deltamain": _delta_tex(deltas[0]) if deltas else "the design default $\\delta$",
        "eps": eps_tex,
    }
    for part in ("designs", "sweeps", "time_response", "certify", "limits", "refute"):
        macros["src" + part.replace("_", "")] = latex_escape(R.sources.get(part, "not computed"))
    return "% generated by rtverify reproduce -- do not edit\n" + "\n".join(
        rf"\newcommand{{\gen{k}}}{{{v}}}" for k, v in macros.items()) + "\n"


def _provenance_tex(R: "ReproduceResult", cfg: StudyConfig) -> str:
    p = R.provenance
    commit = p.get("commit")
    code = ("not a git checkout" if not commit else
            f"git commit {latex_tt(commit)}"
            + (", \\textbf{with uncommitted changes}" if p.get("dirty") else
               ", clean" if p.get("dirty") is False else ""))
    soft = ", ".join([f"Python {latex_escape(p.get('python', '?'))}"]
                     + [f"{latex_escape(k)} {latex_escape(v)}"
                        for k, v in p.get("packages", {}).items()])
    parts = {"designs": "designs", "sweeps": "sweeps", "time_response": "time responses",
             "certify": "lag margins", "limits": "LMI and Floquet limits",
             "refute": "refutation", "realistic": "realistic scenario"}
    src = "; ".join(f"{name}: {latex_escape(R.sources[k])}" for k, name in parts.items()
                    if k in R.sources)
    rows = [("command", latex_tt(p.get("command", "?"))),
            ("code", code), ("date", latex_escape(p.get("date_utc", "?"))),
            ("configuration", f"{latex_tt(Path(cfg.source).name)}, "
                              f"{int(len(R.results))} scenarios"),
            ("software", soft), ("sources", src)]
    return ("\\begin{tabular}{@{}>{\\bfseries}l>{\\raggedright\\arraybackslash}"
            "p{0.83\\linewidth}@{}}\n"
            + "\n".join(f"{k} & {v}\\\\" for k, v in rows) + "\n\\end{tabular}\n")


def _provenance_phrase(prov: dict | None) -> str:
    """Plain text: the command, commit and date of a provenance record."""
    if not prov:
        return "no provenance recorded"
    commit = prov.get("commit")
    code = ("code outside a git checkout" if not commit else f"commit {commit[:12]}"
            + (" with uncommitted changes" if prov.get("dirty") else
               " (clean)" if prov.get("dirty") is False else ""))
    return f"{prov.get('command', '?')}, {code}, {prov.get('date_utc', '?')}"


def _committed_section(out: Path, rep_dir: Path, log, *, name: str, committed: Path,
                       command: str, files: tuple, load, write) -> str:
    """Re-render a section computed by another command (``refute``, ``refute --config``)
    into ``rep_dir``: from ``out/<name>/`` when that command wrote there, else from the
    results committed with the code; returns the source sentence (plain text)."""
    own = out / name
    summary = f"{name}_summary.json"
    if (own / summary).is_file():
        src_dir, where = own, (f"computed by {command} into this output directory "
                               f"({name}/), not in this run")
    elif (committed / summary).is_file():
        src_dir, where = committed, (f"taken from the results of {command} committed with "
                                     f"the code (paper/{committed.name}/), not recomputed in "
                                     "this run")
    else:
        for file in files:
            (rep_dir / file).unlink(missing_ok=True)
        return f"not available (no results of {command})"
    try:
        result = load(src_dir)
        write(rep_dir, result, source=latex_escape(where), data=False)
    except Exception as exc:  # noqa: BLE001 - the report must still compile without it
        log(f"[reproduce] {name} section not rendered: {type(exc).__name__}: {exc}")
        for file in files:
            (rep_dir / file).unlink(missing_ok=True)
        return "not available (its results could not be read)"
    return f"{where}; that run: {_provenance_phrase(result.summary.get('provenance'))}"


def _refutation(out: Path, rep_dir: Path, log) -> str:
    """Re-render the refutation section into ``rep_dir``; the source sentence (plain text)."""
    return _committed_section(out, rep_dir, log, name="refute", committed=REFUTE_DIR,
                              command="rtverify refute",
                              files=("refute_section.tex", "refute_tau_max.pdf"),
                              load=load_refutation, write=write_refutation)


_REALISTIC_FILES = ("realistic_section.tex", "realistic_pareto.pdf", "realistic_pareto.png",
                    "realistic_sensitivity.pdf", "realistic_sensitivity.png")


def _realistic(out: Path, rep_dir: Path, log) -> str:
    """Re-render the realistic scenario's section into ``rep_dir``; the source (plain text)."""
    from rtverify.report import load_realistic, write_realistic

    return _committed_section(out, rep_dir, log, name="realistic", committed=REALISTIC_DIR,
                              command="rtverify refute --config", files=_REALISTIC_FILES,
                              load=load_realistic, write=write_realistic)


def reproduce(out_dir: str | os.PathLike = "out", *, jobs: int | None = None, scheduler=None,
              config: str | os.PathLike | StudyConfig = "paper",
              cache_dir: str | os.PathLike | None = None, compile_pdf: bool = True,
              progress: bool = True, log=None, command: str | None = None) -> ReproduceResult:
    """Run the paper study end to end: sweeps, certified margins, figures, tables, PDF.

    Parameters
    ----------
    out_dir : path-like
        Output root: ``results/`` (CSV/Parquet tables), ``figures/`` (PNG + PDF),
        ``report/`` (``main.tex``, ``generated/`` and ``main.pdf``), ``cache/`` (rows, and
        ``runs.jsonl``: which run computed what), ``timings.json``.
    jobs : int, optional
        Local worker processes (default: all cores).
    scheduler : str or dask.distributed.Client, optional
        Dask scheduler address; the sweeps run there instead of locally.
    config : str, path-like or StudyConfig
        Study configuration (default ``experiments/configs/paper.toml``).
    cache_dir : path-like, optional
        Row cache (default ``out_dir/cache``); a re-run only computes what is missing.
    compile_pdf : bool
        Run latexmk (skipped with a clear message when it is not installed).
    progress : bool
        Progress bars on stderr.
    log : callable, optional
        ``log(str)`` for stage messages (default: print to stderr).
    command : str, optional
        The command recorded in the report's provenance (default: the equivalent
        ``rtverify reproduce --out ...`` command line).

    Returns
    -------
    ReproduceResult
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    cache = out / "cache" if cache_dir is None else Path(cache_dir)
    fig_dir, res_dir, rep_dir = out / "figures", out / "results", out / "report"
    log = log or (lambda s: print(s, file=sys.stderr, flush=True))
    cfg = config if isinstance(config, StudyConfig) else load_config(config)
    R = ReproduceResult(out_dir=out)
    if command is None:
        command = command_line("reproduce", {
            "out": out, "config": None if config == "paper" else
            (cfg.source if isinstance(config, StudyConfig) else config),
            "jobs": jobs, "scheduler": scheduler if isinstance(scheduler, str) else None})
    R.provenance = provenance(command)
    runs = _runs_log(cache)
    salt = code_salt()

    @contextmanager
    def stage(name):
        t0 = time.perf_counter()
        log(f"[reproduce] {name} ...")
        yield
        R.stage_times_s[name] = time.perf_counter() - t0
        log(f"[reproduce] {name}: {R.stage_times_s[name]:.1f} s")

    with stage("designs"):
        w0 = cfg.time_response["omega0_rad_s"] if cfg.time_response else 400.0
        R.designs, ctrls = design_summary(cfg, w0)
        write_table(R.designs, res_dir / "designs")
    R.sources["designs"] = "computed in this run"
    # The sweeps run in worker processes; the certified margins, the LMI/Floquet limits and
    # the recorded time responses are computed meanwhile in this process (threads), so all
    # cores stay busy.
    side_times: dict = {}

    def timed(name, fn, *a, **k):
        t0 = time.perf_counter()
        try:
            return fn(*a, **k)
        finally:
            side_times[name] = time.perf_counter() - t0

    n_cert, n_traj = _count_files(cache / "certify"), _count_files(cache / "traj")
    with stage("sweeps+certify+time_response"):
        with ThreadPoolExecutor(max_workers=4) as side:
            f_cert = side.submit(timed, "certify", certified_margins, cfg, cache_dir=cache)
            f_lim = side.submit(timed, "limits", stability_limits, cfg, cache_dir=cache)
            f_sens = side.submit(timed, "eps_w2", cached_eps_w2_sensitivity, cache)
            f_tr = side.submit(timed, "time_response", time_response, time_response_specs(cfg),
                               record_stride=(cfg.time_response or {}).get("record_stride", 10),
                               cache_dir=cache)
            t0 = time.perf_counter()
            R.results = run_study(cfg, cache_dir=cache, jobs=jobs, scheduler=scheduler,
                                  progress=progress)
            side_times["sweeps"] = time.perf_counter() - t0
            R.certified = f_cert.result()
            R.limits = f_lim.result()
            responses = f_tr.result()
            R.sensitivity = f_sens.result()
        write_table(R.results, res_dir / "sweeps")
        for name, g in R.results.groupby("sweep", sort=False):
            write_table(g, res_dir / f"sweep_{name}", parquet=False)
        write_table(R.certified, res_dir / "certified_margins")
        if len(R.limits):
            write_table(R.limits, res_dir / "stability_limits", parquet=False)
    for k in ("sweeps", "certify", "limits", "time_response", "eps_w2"):
        R.stage_times_s[f"  {k} (overlapped)"] = side_times.get(k, float("nan"))
        log(f"[reproduce]   {k}: {side_times.get(k, float('nan')):.1f} s (overlapped)")
    computed = {
        "sweeps": int(R.results.attrs.get("n_computed", 0)),
        "certify": bool(len(R.certified)) and _count_files(cache / "certify") > n_cert,
        "limits": bool(R.limits.attrs.get("computed", False)),
        "time_response": bool(responses) and _count_files(cache / "traj") > n_traj,
    }
    R.sources["sweeps"] = _source_phrase("sweeps", computed["sweeps"],
                                         int(R.results.attrs.get("n_distinct", 0)), runs, salt)
    for part in ("certify", "limits", "time_response"):
        R.sources[part] = _source_phrase(part, computed[part], None, runs, salt)
    if not len(R.limits):
        R.sources["limits"] = "not requested by the configuration"
    if not len(R.certified):
        R.sources["certify"] = "not available"
    with stage("claims"):
        R.claims = check_claims(R.results, R.designs, R.certified, R.sensitivity)
        write_table(R.claims, res_dir / "claims", parquet=False)
    with stage("figures"):
        R.figures += make_fig05(ctrls, fig_dir, w0)
        R.figures += make_fig06_07_08(responses, fig_dir)
        R.figures += make_fig09_10(R.results, fig_dir)
        R.figures += make_fig11_12(R.results, fig_dir)
        R.figures += make_fig_stability(R.results, R.certified, fig_dir)
    with stage("tables"):
        gen = rep_dir / "generated"
        R.tables = make_tables(R.results, R.designs, R.certified, R.claims, gen / "tables",
                               limits=R.limits)
        (gen / "figures").mkdir(parents=True, exist_ok=True)
        for p in R.figures:
            if p.suffix == ".pdf":
                shutil.copyfile(p, gen / "figures" / p.name)
        shutil.copyfile(PAPER_DIR / "main.tex", rep_dir / "main.tex")
        # The refutation section: re-rendered from `rtverify refute --out OUT/refute` when it
        # has been run into this output directory, else from the committed results.
        R.sources["refute"] = _refutation(out, rep_dir, log)
        R.sources["realistic"] = _realistic(out, rep_dir, log)
        atomic_write_text(gen / "meta.tex", _meta_tex(cfg, R, responses))
        atomic_write_text(gen / "provenance.tex", _provenance_tex(R, cfg))
    record = {k: R.provenance.get(k) for k in ("date_utc", "commit", "dirty", "command")}
    record.update(salt=salt, computed=computed)
    cache.mkdir(parents=True, exist_ok=True)
    with open(cache / "runs.jsonl", "a", encoding="utf-8") as fh:
        fh.write(json.dumps(record) + "\n")
    if compile_pdf:
        with stage("latex"):
            R.report = compile_report(rep_dir)
            log(f"[reproduce] report: {R.report.status}: {R.report.message}")
            if R.report.status == "failed":
                log(R.report.log_tail)
    else:
        R.report = ReportBuild("skipped", None, "compilation not requested")
    atomic_write_text(out / "timings.json", json.dumps(R.summary(), indent=2))
    return R
