"""``refute``: run the refutation study and write its tables, LaTeX section and figure."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

from rtverify.model import StudyParams
from rtverify.pipeline._provenance import command_line, provenance
from rtverify.refute import TAU_GRID_S, run_refutation
from rtverify.report import write_realistic, write_refutation

__all__ = ["refute", "refute_realistic"]


def refute(out_dir, *, jobs: int | None = None, candidates=None,
           tau_grid_s: Sequence[float] = TAU_GRID_S, params: StudyParams | None = None,
           sim_options: dict | None = None, cache: bool = True, lmi: bool = True,
           convergence_check: bool = True, progress: bool = True,
           write: bool = True, command: str | None = None,
           lyapunov_hints: bool = False) -> dict:
    """Run the refutation study (:func:`rtverify.refute.run_refutation`) and write its outputs.

    Parameters
    ----------
    out_dir : path-like
        Output directory: ``refute_members.csv`` (every design), ``refute_ranking.csv``,
        ``refute_ranking_bandwidth.csv``, ``refute_simulations.csv``, ``refute_summary.json``,
        ``refute_table.tex``, ``refute_tau_max.{png,pdf}``, ``refute_section.tex``; the cache
        in ``cache/``.
    jobs : int, optional
        Worker processes for the certificates and simulations (default: all usable cores).
    candidates : sequence of str or Candidate, optional
        Default: every registered candidate. The order does not matter.
    tau_grid_s : sequence of float
        τ_m grid of the simulations (s); its min and max are the certified interval.
    params : StudyParams, optional
    sim_options : dict, optional
        Keyword arguments of ``SimulationOptions`` (default: the study defaults, 2 s).
    cache : bool
        Use the content-addressed cache under ``out_dir/cache``.
    lmi : bool
        Run the rate-bounded Lyapunov route of ``certify_loop`` (False: nobody qualifies;
        for quick looks only).
    convergence_check : bool
        Re-simulate each candidate's leading members at half the step.
    progress : bool
        tqdm progress bars on stderr.
    write : bool
        Write the files (False: return the summary only).
    command : str, optional
        The command recorded in the provenance (default: the equivalent
        ``rtverify refute --out ...`` command line).
    lyapunov_hints : bool
        Certify chains of neighbouring members that precondition each other (cost only;
        see :func:`rtverify.refute.run_refutation`).

    Returns
    -------
    dict
        JSON-ready summary: ``criterion``, ``ranking`` (list of rows), ``ranking_bandwidth``,
        ``verdict``, ``verdict_bandwidth``, ``n_members``, ``n_qualified``, ``timings_s``,
        ``cache`` (hits/misses), ``files``, ``provenance`` (command, git commit, dirty flag,
        package versions, date).
    """
    out = Path(out_dir)
    if command is None:
        command = command_line("refute", {"out": out, "jobs": jobs,
                                          "candidates": None if candidates is None else ",".join(
                                              getattr(c, "name", c) for c in candidates)})
    prov = provenance(command)
    result = run_refutation(out / "cache" if cache else None, jobs=jobs, candidates=candidates,
                            tau_grid_s=tau_grid_s, params=params, sim_options=sim_options,
                            lmi=lmi, convergence_check=convergence_check, progress=progress,
                            lyapunov_hints=lyapunov_hints)
    summary = result.summary
    summary["provenance"] = prov
    if write:
        summary["files"] = write_refutation(out, result)
    return summary


#: The command that writes the committed realistic results (``paper/realistic/``).
REALISTIC_SCRIPT = ("python experiments/refute.py --config experiments/configs/realistic.toml "
                    "--paper")
#: Modules whose code the realistic results depend on (with everything they import).
REALISTIC_MODULES = ("rtverify.refute._realistic", "rtverify.report._realistic")


def refute_realistic(out_dir, config, *, jobs: int | None = None, scheduler=None,
                     params: StudyParams | None = None, cache: bool = True,
                     progress: bool = True, write: bool = True,
                     command: str | None = None) -> dict:
    """Run the realistic refutation scenario (:func:`rtverify.refute.run_realistic`) and write
    its outputs.

    Parameters
    ----------
    out_dir : path-like
        Output directory: the ``realistic_*.csv`` tables, ``realistic_summary.json``, the
        figures and ``realistic_section.tex``; the cache in ``cache/`` (resumable).
    config : RealisticConfig or path-like
        The scenario, or its TOML file (``experiments/configs/realistic.toml``).
    jobs : int, optional
        Local worker processes for the simulations (default: all usable cores).
    scheduler : str or dask.distributed.Client, optional
        Run the simulations on this Dask cluster instead.
    params : StudyParams, optional
    cache : bool
        Use the content-addressed cache under ``out_dir/cache``.
    progress : bool
    write : bool
    command : str, optional
        Recorded in the provenance (default: the equivalent ``rtverify refute`` command).

    Returns
    -------
    dict
        JSON-ready summary with ``provenance`` and ``files``.
    """
    from rtverify.refute import RealisticConfig, load_realistic_config, run_realistic

    cfg = config if isinstance(config, RealisticConfig) else load_realistic_config(config)
    out = Path(out_dir)
    if command is None:
        command = command_line("refute", {"config": config if not isinstance(
            config, RealisticConfig) else cfg.source, "out": out, "jobs": jobs,
            "scheduler": scheduler if isinstance(scheduler, str) else None})
    prov = provenance(command)
    result = run_realistic(cfg, out / "cache" if cache else None, jobs=jobs,
                           scheduler=scheduler, params=params, progress=progress)
    result.summary["provenance"] = prov
    # the code version (rtverify.report.code_version: every rtverify / lmi module the
    # scenario imports, comments and docstrings excluded): the docs test fails when the
    # committed results are from older code
    from rtverify.report._docs import code_version

    result.summary["script"] = REALISTIC_SCRIPT
    result.summary["modules"] = list(REALISTIC_MODULES)
    result.summary["code_version"] = code_version(REALISTIC_MODULES)
    if write:
        result.summary["files"] = write_realistic(out, result)
    return result.summary
