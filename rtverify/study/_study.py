"""Running a whole configuration: all sweeps through one executor, one tidy table."""

from __future__ import annotations

import math
import os
from typing import Callable

import pandas as pd

from rtverify.study._config import StudyConfig, load_config
from rtverify.study._sweep import run_sweep

__all__ = ["run_study", "certified_margins"]


def run_study(config: StudyConfig | str | os.PathLike, *, cache_dir=None, jobs: int | None = None,
              scheduler=None, progress: bool = True, sweeps=None,
              controller_factory: Callable | None = None) -> pd.DataFrame:
    """Run every sweep of a configuration (shared scenarios are simulated once).

    Parameters
    ----------
    config : StudyConfig or path-like
        A configuration or a TOML file (bare names are looked up in ``CONFIG_DIR``).
    cache_dir : path-like, optional
        Row cache directory (see :func:`run_sweep`).
    jobs, scheduler, progress, controller_factory
        As in :func:`run_sweep`.
    sweeps : sequence of str, optional
        Only these sweeps (default all).

    Returns
    -------
    pandas.DataFrame
        The :func:`run_sweep` columns plus ``sweep`` and ``variant`` (controller name in the
        configuration), one row per scenario of each sweep.
    """
    cfg = config if isinstance(config, StudyConfig) else load_config(config)
    chosen = [s for s in cfg.sweeps if sweeps is None or s.name in sweeps]
    pairs, names = [], []
    for sw in chosen:
        for variant, spec in cfg.variant_specs(sw):
            pairs.append((variant, spec))
            names.append(sw.name)
    df = run_sweep([s for _, s in pairs], cache_dir=cache_dir, jobs=jobs, scheduler=scheduler,
                   chunk_size=cfg.chunk_size, progress=progress, description=cfg.name,
                   controller_factory=controller_factory)
    df.insert(0, "variant", [v for v, _ in pairs])
    df.insert(0, "sweep", names)
    return df


def certified_margins(config: StudyConfig) -> pd.DataFrame:
    """Certified lag margins τ_max(ω0) from ``rtverify.certify`` for the ``[certify]`` grid.

    Parameters
    ----------
    config : StudyConfig
        Uses ``config.certify`` (controllers and ω0 axis).

    Returns
    -------
    pandas.DataFrame
        ``variant``, ``label``, ``controller``, ``omega0_rad_s``, ``delta_rad_s``,
        ``tau_max_s``, ``certified``, ``note``; empty (with a ``note`` attribute in
        ``df.attrs["note"]``) when the certify module is not available.
    """
    cols = ["variant", "label", "controller", "omega0_rad_s", "delta_rad_s", "tau_max_s",
            "certified", "note"]
    if config.certify is None:
        df = pd.DataFrame(columns=cols)
        df.attrs["note"] = "no [certify] section in the configuration"
        return df
    try:
        from rtverify.certify import certify_margin
    except ImportError as exc:
        df = pd.DataFrame(columns=cols)
        df.attrs["note"] = f"rtverify.certify.certify_margin not available ({exc})"
        return df
    rows = []
    for name in config.certify["controllers"]:
        c = config.controllers[name]
        opts = dict(c.options)
        delta = opts.get("delta_rad_s") if c.kind == "pd" else None
        for w in config.certify["omega0_rad_s"]:
            try:
                r = certify_margin(c.kind, w, delta_rad_s=delta)
                rows.append({"variant": name, "label": c.label, "controller": c.kind,
                             "omega0_rad_s": w,
                             "delta_rad_s": math.nan if delta is None else float(delta),
                             "tau_max_s": float(r.tau_max_s), "certified": bool(r.certified),
                             "note": ""})
            except Exception as exc:  # record, don't abort the study
                rows.append({"variant": name, "label": c.label, "controller": c.kind,
                             "omega0_rad_s": w,
                             "delta_rad_s": math.nan if delta is None else float(delta),
                             "tau_max_s": math.nan, "certified": False,
                             "note": f"{type(exc).__name__}: {exc}"[:200]})
    df = pd.DataFrame(rows, columns=cols)
    df.attrs["note"] = ""
    return df
