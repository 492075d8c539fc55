"""Running a whole configuration: all sweeps through one executor, one tidy table."""

from __future__ import annotations

import hashlib
import json
import math
import os
from pathlib import Path
from typing import Callable

import pandas as pd

from rtverify.study._config import StudyConfig, load_config
from rtverify.study._sweep import run_sweep

__all__ = ["run_study", "certified_margins", "stability_limits"]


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


def _certify_key(config: StudyConfig, exact_at_rad_s, limit_tau_m_s) -> str:
    from rtverify.study._spec import _canonical, code_salt, source_digest
    h = hashlib.sha256(code_salt().encode())
    h.update(source_digest(("rtverify.certify", "rtverify.study._study")).encode())
    ctrls = {n: [config.controllers[n].kind, dict(config.controllers[n].options)]
             for n in config.certify["controllers"]}
    h.update(json.dumps(_canonical({"grid": list(config.certify["omega0_rad_s"]),
                                    "ctrls": ctrls, "exact": list(exact_at_rad_s),
                                    "tau": limit_tau_m_s}), sort_keys=True).encode())
    return h.hexdigest()[:32]


def certified_margins(config: StudyConfig, *, exact_at_rad_s=(400.0,),
                      limit_tau_m_s: float = 1.0 / 400.0,
                      cache_dir: str | os.PathLike | None = None) -> pd.DataFrame:
    """Lag margins τ_max(ω0) from ``rtverify.certify`` for the ``[certify]`` grid.

    The curve uses the float imaginary-axis-crossing computation (fast); at the ω0 values in
    ``exact_at_rad_s`` the exact rational checks are run as well (``exact`` = True, and
    ``certified`` is their verdict). The analytic ω0 limit at ``limit_tau_m_s`` is attached
    to every row of a variant (``omega0_limit_analytic_rad_s``).

    Parameters
    ----------
    config : StudyConfig
        Uses ``config.certify`` (controllers and ω0 axis) and the controllers' options.
    exact_at_rad_s : sequence of float
        Design frequencies (rad/s) with the exact certification.
    limit_tau_m_s : float
        Drive time constant (s) of the analytic ω0 limit.
    cache_dir : path-like, optional
        Reuse / store the table under ``cache_dir/certify/<key>.json`` (key: the code salt,
        the certify sources, the controllers and the grid).

    Returns
    -------
    pandas.DataFrame
        ``variant``, ``label``, ``controller``, ``omega0_rad_s``, ``delta_rad_s``,
        ``tau_max_s``, ``exact``, ``certified``, ``omega0_limit_analytic_rad_s``, ``note``;
        empty with ``df.attrs["note"]`` saying why when the certify module is unavailable.
    """
    cols = ["variant", "label", "controller", "omega0_rad_s", "delta_rad_s", "tau_max_s",
            "exact", "certified", "omega0_limit_analytic_rad_s", "note"]
    if config.certify is None:
        df = pd.DataFrame(columns=cols)
        df.attrs["note"] = "no [certify] section in the configuration"
        return df
    try:
        from rtverify.certify import certify_margin, omega0_limit_analytic
    except ImportError as exc:
        df = pd.DataFrame(columns=cols)
        df.attrs["note"] = f"rtverify.certify is not available ({exc})"
        return df
    path = None
    if cache_dir is not None:
        key = _certify_key(config, exact_at_rad_s, limit_tau_m_s)
        path = Path(cache_dir) / "certify" / f"{key}.json"
        if path.is_file():
            try:
                df = pd.DataFrame(json.loads(path.read_text("utf-8")), columns=cols)
                df.attrs["note"] = ""
                return df
            except (ValueError, TypeError):
                pass
    grid = sorted(set(config.certify["omega0_rad_s"]) | set(exact_at_rad_s))
    rows = []
    for name in config.certify["controllers"]:
        c = config.controllers[name]
        opts = dict(c.options)
        delta = opts.pop("delta_rad_s", None) if c.kind == "pd" else None
        base = {"variant": name, "label": c.label, "controller": c.kind,
                "delta_rad_s": math.nan if delta is None else float(delta)}
        try:
            w_lim = float(omega0_limit_analytic(c.kind, limit_tau_m_s, delta, **opts))
        except Exception:
            w_lim = math.nan
        for w in grid:
            exact = any(math.isclose(w, x) for x in exact_at_rad_s)
            row = dict(base, omega0_rad_s=w, exact=exact, omega0_limit_analytic_rad_s=w_lim)
            try:
                r = certify_margin(c.kind, w, delta, certify=exact, **opts)
                row.update(tau_max_s=float(r.tau_max_s),
                           certified=bool(r.certified) if exact else False, note="")
            except Exception as exc:  # record, don't abort the study
                row.update(tau_max_s=math.nan, certified=False,
                           note=f"{type(exc).__name__}: {exc}"[:200])
            rows.append(row)
    df = pd.DataFrame(rows, columns=cols)
    df.attrs["note"] = ""
    if path is not None and not df["note"].astype(bool).any():
        from rtverify._io import atomic_write_text
        atomic_write_text(path, json.dumps(rows))   # repr floats: exact round trip
    return df


def stability_limits(config: StudyConfig, *, tau_m_s: float = 1.0 / 400.0,
                     cache_dir: str | os.PathLike | None = None) -> pd.DataFrame:
    """ω0 limits at one τ_m by the LMI and Floquet routes of ``config.certify["limit_routes"]``.

    LMI: the largest ω0 with a parameter-dependent Lyapunov certificate over
    τ ∈ [min(1/800, τ_m), τ_m] and the rate-bounded configuration variation
    (:func:`rtverify.certify.omega0_limit_lmi`). Floquet: the largest ω0 whose periodic orbit
    of the nonlinear evaluation model is locally stable
    (:func:`rtverify.certify.omega0_limit_floquet`). The analytic limit is a column of
    :func:`certified_margins`.

    Parameters
    ----------
    config : StudyConfig
        Uses ``config.certify`` (controllers, ``limit_routes``).
    tau_m_s : float
        Drive time constant (s).
    cache_dir : path-like, optional
        Reuse / store the table under ``cache_dir/limits/<key>.json``.

    Returns
    -------
    pandas.DataFrame
        ``variant``, ``label``, ``controller``, ``tau_m_s``, ``omega0_limit_lmi_rad_s``,
        ``omega0_limit_floquet_rad_s`` (NaN when the route is not configured or failed),
        ``note``; ``df.attrs["computed"]`` says whether it was computed (False: from the cache).
    """
    cols = ["variant", "label", "controller", "tau_m_s", "omega0_limit_lmi_rad_s",
            "omega0_limit_floquet_rad_s", "note"]
    routes = () if config.certify is None else config.certify.get("limit_routes", ())
    wanted = [r for r in ("lmi", "floquet") if r in routes]
    if config.certify is None or not wanted:
        df = pd.DataFrame(columns=cols)
        df.attrs["computed"] = False
        return df
    path = None
    if cache_dir is not None:
        from rtverify.study._spec import _canonical, code_salt, source_digest
        h = hashlib.sha256(code_salt().encode())
        h.update(source_digest(("rtverify.certify", "rtverify.study._study")).encode())
        ctrls = {n: [config.controllers[n].kind, dict(config.controllers[n].options)]
                 for n in config.certify["controllers"]}
        h.update(json.dumps(_canonical({"limits": wanted, "ctrls": ctrls, "tau": tau_m_s}),
                            sort_keys=True).encode())
        path = Path(cache_dir) / "limits" / f"{h.hexdigest()[:32]}.json"
        if path.is_file():
            try:
                df = pd.DataFrame(json.loads(path.read_text("utf-8")), columns=cols)
                df.attrs["computed"] = False
                return df
            except (ValueError, TypeError):
                pass
    from rtverify.certify import omega0_limit_analytic, omega0_limit_floquet, omega0_limit_lmi
    rows = []
    for name in config.certify["controllers"]:
        c = config.controllers[name]
        opts = dict(c.options)
        delta = opts.pop("delta_rad_s", None) if c.kind == "pd" else None
        row = {"variant": name, "label": c.label, "controller": c.kind, "tau_m_s": tau_m_s,
               "omega0_limit_lmi_rad_s": math.nan, "omega0_limit_floquet_rad_s": math.nan,
               "note": ""}
        notes = []
        try:   # the analytic limit bounds the LMI one and brackets the Floquet one
            an = float(omega0_limit_analytic(c.kind, tau_m_s, delta, rel_tol=1e-4, **opts))
        except Exception:
            an = math.nan
        ok_an = math.isfinite(an) and an > 0
        if "lmi" in wanted:
            try:
                row["omega0_limit_lmi_rad_s"] = float(omega0_limit_lmi(
                    c.kind, tau_m_s, delta, omega0_upper_rad_s=an if ok_an else None, **opts))
            except Exception as exc:  # record, don't abort the study
                notes.append(f"LMI: {type(exc).__name__}: {exc}"[:120])
        if "floquet" in wanted:
            try:
                row["omega0_limit_floquet_rad_s"] = float(omega0_limit_floquet(
                    c.kind, tau_m_s, delta, bracket=(0.8 * an, 1.3 * an) if ok_an else None,
                    **opts)[0])
            except Exception as exc:
                notes.append(f"Floquet: {type(exc).__name__}: {exc}"[:120])
        row["note"] = "; ".join(notes)
        rows.append(row)
    df = pd.DataFrame(rows, columns=cols)
    df.attrs["computed"] = True
    if path is not None and not df["note"].astype(bool).any():
        from rtverify._io import atomic_write_text
        atomic_write_text(path, json.dumps(rows))
    return df
