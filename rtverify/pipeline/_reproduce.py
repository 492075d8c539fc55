"""``reproduce``: the whole study, figures, tables and the compiled report in one call."""

from __future__ import annotations

import json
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
from rtverify.report._paper import (design_summary, make_fig05, make_fig06_07_08, make_fig09_10,
                                    make_fig11_12, make_fig_stability, make_tables)
from rtverify._io import atomic_write_text
from rtverify.study._claims import check_claims
from rtverify.study._sensitivity import cached_eps_w2_sensitivity
from rtverify.study._config import StudyConfig, load_config
from rtverify.study._spec import ScenarioSpec
from rtverify.study._study import certified_margins, run_study
from rtverify.study._sweep import write_table
from rtverify.study._timeresponse import time_response

__all__ = ["reproduce", "ReproduceResult", "time_response_specs"]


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


def reproduce(out_dir: str | os.PathLike = "out", *, jobs: int | None = None, scheduler=None,
              config: str | os.PathLike | StudyConfig = "paper",
              cache_dir: str | os.PathLike | None = None, compile_pdf: bool = True,
              progress: bool = True, log=None) -> ReproduceResult:
    """Run the paper study end to end: sweeps, certified margins, figures, tables, PDF.

    Parameters
    ----------
    out_dir : path-like
        Output root: ``results/`` (CSV/Parquet tables), ``figures/`` (PNG + PDF),
        ``report/`` (``main.tex``, ``generated/`` and ``main.pdf``), ``cache/`` (rows),
        ``timings.json``.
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
    # The sweeps run in worker processes; the certified margins and the recorded time
    # responses are computed meanwhile in this process (threads), so all cores stay busy.
    side_times: dict = {}

    def timed(name, fn, *a, **k):
        t0 = time.perf_counter()
        try:
            return fn(*a, **k)
        finally:
            side_times[name] = time.perf_counter() - t0

    with stage("sweeps+certify+time_response"):
        with ThreadPoolExecutor(max_workers=3) as side:
            f_cert = side.submit(timed, "certify", certified_margins, cfg, cache_dir=cache)
            f_sens = side.submit(timed, "eps_w2", cached_eps_w2_sensitivity, cache)
            f_tr = side.submit(timed, "time_response", time_response, time_response_specs(cfg),
                               record_stride=(cfg.time_response or {}).get("record_stride", 10),
                               cache_dir=cache)
            t0 = time.perf_counter()
            R.results = run_study(cfg, cache_dir=cache, jobs=jobs, scheduler=scheduler,
                                  progress=progress)
            side_times["sweeps"] = time.perf_counter() - t0
            R.certified = f_cert.result()
            responses = f_tr.result()
            R.sensitivity = f_sens.result()
        write_table(R.results, res_dir / "sweeps")
        for name, g in R.results.groupby("sweep", sort=False):
            write_table(g, res_dir / f"sweep_{name}", parquet=False)
        write_table(R.certified, res_dir / "certified_margins")
    for k in ("sweeps", "certify", "time_response", "eps_w2"):
        R.stage_times_s[f"  {k} (overlapped)"] = side_times.get(k, float("nan"))
        log(f"[reproduce]   {k}: {side_times.get(k, float('nan')):.1f} s (overlapped)")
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
        R.tables = make_tables(R.results, R.designs, R.certified, R.claims, gen / "tables")
        (gen / "figures").mkdir(parents=True, exist_ok=True)
        for p in R.figures:
            if p.suffix == ".pdf":
                shutil.copyfile(p, gen / "figures" / p.name)
        shutil.copyfile(PAPER_DIR / "main.tex", rep_dir / "main.tex")
        # The refutation section: from `rtverify refute --out OUT/refute` when it has
        # been run into this output directory, else the copy committed in paper/ (written by
        # `python experiments/refute.py --paper`).
        ref_src = out / "refute" if (out / "refute" / "refute_section.tex").exists() else PAPER_DIR
        for name in ("refute_section.tex", "refute_tau_max.pdf"):
            if (ref_src / name).exists():
                shutil.copyfile(ref_src / name, rep_dir / name)
        meta = {"config": cfg.source, "n_scenarios": int(len(R.results)),
                "design_available": bool(R.designs["source"].eq("rtverify.design").any())}
        atomic_write_text(gen / "meta.tex", "% generated\n" + "\n".join(
            rf"\newcommand{{\gen{k.replace('_', '')}}}{{{v}}}" for k, v in
            (("config", cfg.source.replace("_", r"\_")), ("nscenarios", meta["n_scenarios"])))
            + "\n")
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
