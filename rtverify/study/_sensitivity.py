"""Sensitivity of the H∞ / H2 designs to the paper's small regularisation weights ε and W2.

The paper (§4) shifts the plant's double integrator by ε and adds a small control weight W2,
and states that both have "no perceptible influence". Here each of them is varied on its own
(the other at its default) over relative values ``eps_rel`` = ε/ω0 and ``w2_rel`` = W2·ω0², and
three things are compared with the default design:

- ρ*, the maximal weight parameter of the H∞ problem (shared by the H2 design);
- K(jω) per frequency band (relative to ω0): the largest magnitude change (%) and the largest
  phase change (degrees) in the band;
- the RMS normal force error of the 2 s simulation at θ2 = 5 and 10 kg·m (ω0 = 400 rad/s,
  τ_m = 1/400 s), and whether the run is stable.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["BANDS_REL", "VALUES_REL", "eps_w2_sensitivity"]

#: Frequency bands ω/ω0 (lower, upper); the first and last are open-ended on the grid.
BANDS_REL = ((1e-5, 1e-2), (1e-2, 1e-1), (1e-1, 1e1), (1e1, 1e2), (1e2, 1e5))
#: Relative values of ε and W2 that are tried (the default of each is in the set).
VALUES_REL = (1e-5, 1e-4, 1e-3, 1e-2)


def _band_changes(K, K0, w_rel):
    """Per band: max |(|K|/|K0| − 1)| (%) and max |∠K − ∠K0| (deg)."""
    mag = 100 * np.abs(np.abs(K) / np.abs(K0) - 1)
    ph = np.degrees(np.abs(np.angle(K / K0)))
    out = []
    for lo, hi in BANDS_REL:
        sel = (w_rel >= lo) & (w_rel <= hi)
        out.append({"band_rel": [lo, hi], "magnitude_pct": float(mag[sel].max()),
                    "phase_deg": float(ph[sel].max())})
    return out


def eps_w2_sensitivity(kinds=("hinf", "h2"), values_rel=VALUES_REL, *, omega0_rad_s=400.0,
                       tau_m_s=1 / 400, theta2s_kg_m=(5.0, 10.0), n_freq: int = 401) -> dict:
    """ρ*, K(jω) per band and the RMS force error over ε and W2, one varied at a time.

    Parameters
    ----------
    kinds : sequence of {"hinf", "h2"}
    values_rel : sequence of float
        Relative values tried for ``eps_rel`` and for ``w2_rel`` (each > 0).
    omega0_rad_s : float
        Design frequency of the compared designs and simulations (rad/s). K(jω0 x)/ω0² does
        not depend on it (the designs scale exactly), the RMS errors do.
    tau_m_s : float
        Drive time constant of the simulations (s).
    theta2s_kg_m : sequence of float
        θ2 values of the simulations (kg·m).
    n_freq : int
        Points of the log-spaced frequency grid over ``BANDS_REL``.

    Returns
    -------
    dict
        ``defaults`` (eps_rel, w2_rel), ``omega0_rad_s``, ``tau_m_s``, ``bands_rel`` and
        ``rows``: one per (kind, varied parameter, value) with ``rho``, ``rho_change_pct``,
        ``design_ok`` (stable and verified design), ``bands`` (see :func:`_band_changes`),
        ``rms_force_N`` / ``status`` / ``rms_force_change_pct`` per θ2 (keys "5", "10").
    """
    from rtverify.design import DEFAULT_EPS_REL, DEFAULT_W2_REL, design_controller
    from rtverify.model import RobotParams, StudyParams
    from rtverify.simulate import Scenario, simulate

    vals = [float(v) for v in values_rel]
    if any(not (math.isfinite(v) and v > 0) for v in vals):
        raise ValueError(f"`values_rel` must be finite and > 0, got {values_rel!r}")
    w_rel = np.logspace(math.log10(BANDS_REL[0][0]), math.log10(BANDS_REL[-1][1]), n_freq)
    cases = []
    for kind in kinds:
        for param in ("eps_rel", "w2_rel"):
            for v in vals:
                opts = {"eps_rel": DEFAULT_EPS_REL, "w2_rel": DEFAULT_W2_REL, param: v}
                cases.append((kind, param, v, opts))
    designs = {}
    for kind, param, v, opts in cases:
        key = (kind, opts["eps_rel"], opts["w2_rel"])
        if key not in designs:
            try:
                designs[key] = design_controller(kind, omega0_rad_s, **opts)
            except (RuntimeError, ValueError, np.linalg.LinAlgError) as exc:
                designs[key] = exc
    ok = {k: d for k, d in designs.items() if not isinstance(d, Exception)}
    keys = list(ok)
    sims = {}
    for th in theta2s_kg_m:
        params = StudyParams(robot=RobotParams(theta2_kg_m=th))
        res = simulate([Scenario(ok[k].force_controller, tau_m_s) for k in keys], params)
        for i, k in enumerate(keys):
            sims[(k, th)] = res.row(i)
    rows = []
    for kind, param, v, opts in cases:
        key = (kind, opts["eps_rel"], opts["w2_rel"])
        ref = (kind, DEFAULT_EPS_REL, DEFAULT_W2_REL)
        d, d0 = designs[key], designs[ref]
        row = {"kind": kind, "varied": param, "value_rel": v,
               "is_default": key == ref}
        if isinstance(d, Exception):
            row.update(design_ok=False, error=f"{type(d).__name__}: {d}")
            rows.append(row)
            continue
        K = d.force_controller.frequency_response(w_rel * omega0_rad_s)
        K0 = d0.force_controller.frequency_response(w_rel * omega0_rad_s)
        row.update(rho=float(d.rho), rho_change_pct=float(100 * (d.rho / d0.rho - 1)),
                   design_ok=bool(d.stable and d.verified), order=int(d.order),
                   bands=_band_changes(K, K0, w_rel))
        for th in theta2s_kg_m:
            s, s0 = sims[(key, th)], sims[(ref, th)]
            stable = s["status"] == "stable" and s0["status"] == "stable"
            row[f"theta2_{th:g}"] = {
                "status": s["status"], "rms_force_N": float(s["rms_force_N"]),
                "rms_force_change_pct": float(100 * (s["rms_force_N"] / s0["rms_force_N"] - 1))
                if stable else None}
        rows.append(row)
    return {"defaults": {"eps_rel": DEFAULT_EPS_REL, "w2_rel": DEFAULT_W2_REL},
            "omega0_rad_s": omega0_rad_s, "tau_m_s": tau_m_s, "values_rel": vals,
            "theta2s_kg_m": list(theta2s_kg_m), "bands_rel": [list(b) for b in BANDS_REL],
            "rows": rows}


def cached_eps_w2_sensitivity(cache_dir=None, **kwargs) -> dict:
    """:func:`eps_w2_sensitivity`, stored in ``cache_dir`` under the code's salt.

    Parameters
    ----------
    cache_dir : path-like, optional
        Directory of the study's row cache; None computes without caching.
    **kwargs
        Passed to :func:`eps_w2_sensitivity` (part of the cache key).

    Returns
    -------
    dict
    """
    import hashlib
    import json
    from pathlib import Path

    from rtverify._io import atomic_write_text, to_jsonable
    from rtverify.study._spec import code_salt, source_digest

    if cache_dir is None:
        return eps_w2_sensitivity(**kwargs)
    h = hashlib.sha256(code_salt().encode())
    h.update(source_digest(("rtverify.study._sensitivity",)).encode())
    h.update(json.dumps(kwargs, sort_keys=True, default=repr).encode())
    path = Path(cache_dir) / f"eps_w2_sensitivity-{h.hexdigest()[:24]}.json"
    if path.is_file():
        return json.loads(path.read_text())
    res = eps_w2_sensitivity(**kwargs)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, json.dumps(to_jsonable(res, nonfinite_to_none=True)))
    return res
