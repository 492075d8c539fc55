"""The run of the refutation study, split into stages: setup, disturbance, designs, certificates,
simulations, convergence, ranking, summary.

The criterion and the caching are described in :mod:`rtverify.refute`.
"""

from __future__ import annotations

import hashlib
import inspect
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np
import pandas as pd
from rtverify._progress import progress_bar

from lmi.bisection import bisect_boundary
from rtverify import _io
from rtverify.controller import ForceController
from rtverify.model import StudyParams
from rtverify.refute._criterion import (BEAT_RTOL, CONVERGENCE_RTOL, TAU_GRID_S,
                                        qualify_and_rank, verdict)
from rtverify.refute.candidates import (Candidate, as_force_controller, closed_loop_bandwidth,
                                        get_candidate, registry)

__all__ = ["run_refutation", "Refutation", "Member", "controller_key"]

_SCHEMA = "refute-1"


# ============================================================================ keys / cache
def _f(x) -> str:
    return float(x).hex()


def controller_key(c: ForceController) -> str:
    """Content address of a controller's matrices (exact float bits), hex SHA-256."""
    h = hashlib.sha256()
    h.update(f"{c.order};".encode())
    for M in (c.A, c.B, c.C):
        h.update(",".join(_f(x) for x in np.ravel(M)).encode() + b";")
    h.update(f"{_f(c.D)};{_f(c.D_dot)}".encode())
    return h.hexdigest()


def _salt() -> str:
    """Code salt of the refutation rows: the study's salt and every source the run imports."""
    from rtverify.study._spec import code_salt, source_digest

    h = hashlib.sha256(code_salt().encode())
    h.update(source_digest(("rtverify.refute._run",)).encode())
    return h.hexdigest()


def _key(kind: str, payload: dict, salt: str) -> str:
    txt = json.dumps({"kind": kind, "salt": salt, "p": payload}, sort_keys=True, default=repr)
    return hashlib.sha256(txt.encode()).hexdigest()


class _Cache:
    """Thin wrapper over the study's RowCache (or a dict when caching is off)."""

    def __init__(self, directory: Path | None, autoflush: bool = True):
        from rtverify.study._cache import RowCache

        self.rc = RowCache(directory) if directory is not None else None
        self.autoflush = autoflush
        self.mem: dict[str, dict] = {}
        self.pending: list[dict] = []
        self.hits = 0
        self.misses = 0

    def get(self, key):
        r = self.mem.get(key)
        if r is None and self.rc is not None:
            r = self.rc.get(key)
        if r is not None:
            self.hits += 1
        else:
            self.misses += 1
        return r

    def put(self, key, row):
        row = dict(row, key=key)
        self.mem[key] = row
        self.pending.append(row)
        if self.autoflush and len(self.pending) >= 20:
            self.flush()

    def flush(self):
        if self.rc is not None and self.pending:
            self.rc.put_chunk(self.pending, _SCHEMA)
        self.pending = []


def _fc_to_row(c: ForceController) -> dict:
    return {"A": c.A.tolist(), "B": c.B.tolist(), "C": c.C.tolist(), "D": c.D,
            "D_dot": c.D_dot, "name": c.name}


def _fc_from_row(r: dict) -> ForceController:
    n = len(r["B"])
    return ForceController(A=np.asarray(r["A"], float).reshape(n, n), B=r["B"], C=r["C"],
                           D=r["D"], D_dot=r["D_dot"], name=r["name"])


# ============================================================================ members
@dataclass(frozen=True)
class Member:
    """One evaluated design: a candidate at one parameter set.

    Attributes
    ----------
    candidate : str
    family : str
    baseline : bool
    params : dict
    member_id : str
        ``candidate[k=v,...]`` (parameters sorted by name).
    controller : ForceController or None
        None when the design failed (``error`` says why).
    error : str
    design_s : float
        Design wall time (s; 0 on a cache hit).
    """

    candidate: str
    family: str
    baseline: bool
    params: dict
    member_id: str
    controller: ForceController | None
    error: str = ""
    design_s: float = 0.0


def _fmt(v) -> str:
    if isinstance(v, float):
        return "inf" if math.isinf(v) else f"{v:.6g}"
    return str(v)


def _exact(v) -> str:
    """A design parameter as cache-key text that tells every value apart: a float by its
    exact bits (``float.hex``), anything else by ``repr`` (``_fmt`` rounds to 6 digits for
    display, and two values that round alike are different designs)."""
    if isinstance(v, float):
        return v.hex()
    if isinstance(v, (tuple, list)):
        return "(" + ",".join(_exact(x) for x in v) + ")"
    return repr(v)


def _member_id(name: str, params: dict) -> str:
    return f"{name}[" + ",".join(f"{k}={_fmt(params[k])}" for k in sorted(params)) + "]"


def _design_source(fn) -> str:
    try:
        return hashlib.sha256(inspect.getsource(fn).encode()).hexdigest()
    except (OSError, TypeError):
        return f"{getattr(fn, '__module__', '')}.{getattr(fn, '__qualname__', repr(fn))}"


def _accepts(fn, name: str) -> bool:
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        return False
    return name in sig.parameters or any(p.kind is p.VAR_KEYWORD
                                         for p in sig.parameters.values())


def _design_member(cand, params: dict, disturbance, cache: _Cache, salt: str) -> Member:
    call = dict(params)
    if disturbance is not None and "disturbance" not in call and \
            "disturbance" in inspect.signature(cand.design).parameters:
        call["disturbance"] = disturbance
    key = _key("design", {"name": cand.name, "src": _design_source(cand.design),
                          "params": {k: _exact(v) for k, v in sorted(call.items())}}, salt)
    mid = _member_id(cand.name, params)
    row = cache.get(key)
    if row is not None:
        c = _fc_from_row(row["controller"]) if row.get("controller") else None
        return Member(cand.name, cand.family, cand.baseline, dict(params), mid, c,
                      row.get("error", ""), 0.0)
    t0 = time.perf_counter()
    try:
        c = as_force_controller(cand.design(**call), name=cand.name)
        err = ""
    except Exception as exc:  # noqa: BLE001 - a failed design is reported, never fatal
        c, err = None, f"{type(exc).__name__}: {exc}"
    dt = time.perf_counter() - t0
    cache.put(key, {"controller": _fc_to_row(c) if c is not None else None, "error": err})
    return Member(cand.name, cand.family, cand.baseline, dict(params), mid, c, err, dt)


def _float_margin(c: ForceController, kappa) -> float:
    from rtverify.certify import margin_over_kappa

    m, _, _ = margin_over_kappa(c, kappa, certify=False, n_grid=9)
    return m.tau_max_s if m.status != "unstable_nominal" else 0.0


def _edge_members(cand, disturbance, cache, salt, kappa, tau_hi) -> list[Member]:
    """Bisect the candidate's knob (log scale) to τ_max = safety · τ_hi for each safety."""
    e = cand.edge
    knob, base = e["knob"], dict(e.get("base", {}))
    out = []
    for safety in e.get("safety", (1.002, 1.1)):
        target = float(safety) * tau_hi

        def ok(x):
            m = _design_member(cand, {**base, knob: float(x)}, disturbance, cache, salt)
            return m.controller is not None and _float_margin(m.controller, kappa) >= target

        lo, hi = float(e["lo"]), float(e["hi"])
        if not ok(lo):
            continue
        if ok(hi):
            x = hi
        else:
            x = bisect_boundary(ok, lo, hi, max_iter=int(e.get("iterations", 14)),
                                geometric=True).lo
        x = float(f"{x:.6g}")                 # readable, and the member is re-checked anyway
        out.append(_design_member(cand, {**base, knob: x}, disturbance, cache, salt))
    return out


# ============================================================================ certificates
def _certify_key(c: ForceController, kappa, rate, tau_lo, tau_hi, Ke, salt, lmi) -> str:
    return _key("cert", {"ctrl": controller_key(c), "kappa": [_f(k) for k in kappa],
                         "rate": _f(rate), "tau": [_f(tau_lo), _f(tau_hi)], "Ke": _f(Ke),
                         "lmi": lmi}, salt)


def _certify_row(c: ForceController, kappa, rate, tau_lo, tau_hi, Ke, lmi: bool = True,
                 hints=(), out_hint: list | None = None) -> dict:
    """The decided robust-stability answer (``certify_loop``) as a flat table row.

    ``analytic_*``: the exact frozen route on the whole (τ_m, κ') box (edge theorem);
    ``lmi_*``: the rate-bounded Lyapunov route (exactly verified); ``robust_*``: the decision.
    ``hints``: preconditioners of neighbouring members (``certify_loop(hints=...)``); the
    certificate's own preconditioner is appended to ``out_hint`` (if given and certified).
    """
    from rtverify.certify import certify_loop

    t0 = time.perf_counter()
    try:
        r = certify_loop(c, (tau_lo, tau_hi), kappa_interval_1_s2=tuple(kappa),
                         kappa_rate_1_s3=rate, stiffness_N_per_m=Ke, lyapunov=lmi,
                         hints=hints)
        if out_hint is not None and r.preconditioner is not None:
            out_hint.append(r.preconditioner)
        fr, ly = r.routes["frozen_edge"], r.routes.get("lmi_rate", {"status": "not_run"})
        row = {"tau_max_s": float(r.tau_max_s) if math.isfinite(r.tau_max_s) else 0.0,
               "margin_status": r.tau_max_status, "analytic_status": fr["status"],
               "analytic_ok": fr["status"] == "certified", "analytic_reason": fr["reason"],
               "lmi_status": ly["status"], "lmi_ok": ly["status"] == "certified",
               "lmi_route": ly.get("route") or "", "robust_status": r.status,
               "robust_reason": r.reason,
               "witness_tau_m_s": (r.witness or {}).get("tau_m_s", math.nan),
               "witness_kappa_1_s2": (r.witness or {}).get("kappa_1_s2", math.nan)}
    except Exception as exc:  # noqa: BLE001 - recorded in the row, never silent
        row = {"tau_max_s": 0.0, "margin_status": "error", "analytic_status": "error",
               "analytic_ok": False, "analytic_reason": f"{type(exc).__name__}: {exc}",
               "lmi_status": "error", "lmi_ok": False, "lmi_route": "",
               "robust_status": "not_certified",
               "robust_reason": f"error: {type(exc).__name__}: {exc}",
               "witness_tau_m_s": math.nan, "witness_kappa_1_s2": math.nan}
    try:
        bw = closed_loop_bandwidth(c)
    except Exception:  # noqa: BLE001
        bw = math.nan
    try:                                   # diagnostic only (not a certificate)
        from rtverify.certify import normal_axis_matrix
        eig_max = max(float(np.max(np.linalg.eigvals(normal_axis_matrix(c, t, k)).real))
                      for t in np.linspace(tau_lo, tau_hi, 9) for k in np.linspace(*kappa, 5))
    except Exception:  # noqa: BLE001
        eig_max = math.nan
    row.update(bandwidth_rad_s=bw, eig_sweep_max_re_1_s=eig_max,
               cert_s=time.perf_counter() - t0)
    return row


def _certify_worker(item, kappa, rate, tau_lo, tau_hi, Ke, lmi):
    """Worker: certificate rows for a chain of neighbouring members (controller rows).

    The members are certified in order; each Lyapunov certificate preconditions the next
    members (the two most recent are tried first, Clarabel only; ``certify_loop(hints=)``).
    This changes the cost, not what a certificate proves.
    """
    hints: list = []
    rows = []
    for cr in item:
        rows.append(_certify_row(_fc_from_row(cr), kappa, rate, tau_lo, tau_hi, Ke, lmi,
                                 hints=hints[-2:][::-1], out_hint=hints))
    return rows


def _certify(c: ForceController, kappa, rate, tau_lo, tau_hi, Ke, cache, salt,
             lmi: bool = True) -> dict:
    key = _certify_key(c, kappa, rate, tau_lo, tau_hi, Ke, salt, lmi)
    row = cache.get(key)
    if row is None:
        row = _certify_row(c, kappa, rate, tau_lo, tau_hi, Ke, lmi)
        cache.put(key, row)
    return row


# ============================================================================ simulation
def _conditions_of(cond):
    """``EvaluationConditions`` from None, a dict of its fields or an instance."""
    from rtverify.model import EvaluationConditions

    if cond is None or isinstance(cond, EvaluationConditions):
        return EvaluationConditions() if cond is None else cond
    kw = {k: v for k, v in dict(cond).items() if k != "noise_period_s"}
    if kw.get("torque_limit") is not None:
        kw["torque_limit"] = tuple(math.inf if v is None else float(v)
                                   for v in kw["torque_limit"])
    return EvaluationConditions(**kw)


def _sim_chunk(item, params, opt_kw):
    """Worker: simulate a list of (controller row, τ_m[, conditions dict]) as one batch."""
    from rtverify.simulate import Scenario, SimulationOptions, simulate

    scen = [Scenario(_fc_from_row(x[0]), x[1], label=str(i),
                     conditions=_conditions_of(x[2] if len(x) > 2 else None))
            for i, x in enumerate(item)]
    res = simulate(scen, params, SimulationOptions(**opt_kw))
    return [res.row(i) for i in range(len(scen))]


def sim_key(c: ForceController, tau_m_s: float, opt_kw: dict, params, salt: str,
            conditions=None) -> str:
    """Cache key of one simulation row: controller bits, τ_m, options, parameters, salt and,
    unless they are the paper's (``EvaluationConditions()``), the evaluation conditions
    (every field, ``as_dict()``), so a row is never reused across conditions."""
    payload = {"ctrl": controller_key(c), "tau": _f(tau_m_s), "opt": opt_kw,
               "params": repr(params)}
    cond = _conditions_of(conditions)
    if not cond.is_default:
        payload["cond"] = cond.as_dict()
    return _key("sim", payload, salt)


def _simulate_all(jobs_list, params, opt_kw, cache, salt, jobs, progress, desc,
                  scheduler=None):
    """Rows for (controller, τ[, conditions]) tuples, through the cache; chunked over
    ``jobs`` local workers or the Dask ``scheduler``."""
    keys = [sim_key(x[0], x[1], opt_kw, params, salt, x[2] if len(x) > 2 else None)
            for x in jobs_list]
    out: dict[str, dict] = {}
    todo = []
    queued = set()
    for k, x in zip(keys, jobs_list):
        r = cache.get(k)
        if r is not None:
            out[k] = r
        elif k not in queued:
            queued.add(k)
            item = (_fc_to_row(x[0]), float(x[1]))
            if len(x) > 2 and not _conditions_of(x[2]).is_default:
                item += (_conditions_of(x[2]).as_dict(),)
            todo.append((k, item))
    if todo:
        from rtverify.study._executors import map_unordered

        size = 40
        chunks = [todo[i:i + size] for i in range(0, len(todo), size)]
        bar = _bar(len(todo), desc, progress)
        for idx, rows in map_unordered(_sim_chunk, [[x for _, x in ch] for ch in chunks],
                                       args=(params, opt_kw), jobs=jobs, scheduler=scheduler):
            for (k, _), r in zip(chunks[idx], rows):
                r = {kk: v for kk, v in r.items() if kk != "label"}
                cache.put(k, r)
                out[k] = r
            bar.update(len(rows))
        bar.close()
        cache.flush()
    return [out[k] for k in keys]


def _bar(total, desc, progress):
    return progress_bar(total, desc, enabled=progress, unit="run")


# ============================================================================ disturbance
def _disturbance(params, opt_kw, tau_grid, cache, salt):
    """|D_k| per unit τ_m (k = 1…20) from a PD reference simulation at τ_hi (recomputed)."""
    from rtverify.certify import controller_polynomials, kappa_range
    from rtverify.controller import pd_controller
    from rtverify.simulate import Scenario, SimulationOptions, simulate

    tau = max(tau_grid)
    ref = pd_controller(400.0, 1.0e6)
    key = _key("disturbance", {"ctrl": controller_key(ref), "tau": _f(tau), "opt": opt_kw,
                               "params": repr(params)}, salt)
    row = cache.get(key)
    if row is not None:
        return tuple((int(k), float(a)) for k, a in row["spectrum"])
    kw = dict(opt_kw, record_stride=1)
    res = simulate([Scenario(ref, tau)], params, SimulationOptions(**kw))
    tr = res.trajectories
    t, e = tr["t_s"], tr["e_force_N"][:, 0]
    t_end = t[-1]
    m = t >= t_end - 1.0 - 1e-9
    n = int(m.sum()) - 1
    E = np.fft.rfft(e[m][:n]) / n
    num, den = controller_polynomials(ref)
    k0, k1 = kappa_range(params)
    kap = 0.5 * (k0 + k1)
    spec = []
    for k in range(1, 21):
        s = 1j * 2 * math.pi * k
        dk = np.polyval(den, s)
        H = abs(dk / (s * s * dk + np.polyval(num, s) + tau * (s**3 + kap * s) * dk))
        spec.append((k, float(abs(E[k]) / H / tau)))
    cache.put(key, {"spectrum": spec})
    return tuple(spec)


# ============================================================================ stages
def _resolve_candidates(candidates):
    if candidates is None:
        cands = list(registry().values())
    else:
        cands = []
        for c in candidates:
            if isinstance(c, Candidate):
                cands.append(c)
            elif isinstance(c, str):
                cands.append(get_candidate(c))
            else:
                raise TypeError("`candidates` entries must be names or Candidate objects, got "
                                f"{type(c).__name__}")
    names = [c.name for c in cands]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ValueError(f"duplicate candidate names: {dup}")
    if not cands:
        raise ValueError("`candidates` must not be empty")
    return sorted(cands, key=lambda c: c.name)


@dataclass
class _Setup:
    """Everything the stages share: the inputs, validated, and the cache."""

    params: StudyParams
    grid: tuple
    opt_kw: dict
    cands: list
    salt: str
    store: "_Cache"
    kappa: tuple
    rate: float
    Ke: float
    jobs: int | None
    progress: bool
    timings: dict = field(default_factory=dict)

    @property
    def tau_lo(self) -> float:
        return self.grid[0]

    @property
    def tau_hi(self) -> float:
        return self.grid[-1]


def _setup(cache_dir, jobs, candidates, tau_grid_s, params, sim_options, progress) -> _Setup:
    from rtverify.certify import kappa_range, kappa_rate_bound
    from rtverify.simulate import SimulationOptions

    params = StudyParams() if params is None else params
    grid = tuple(sorted(float(t) for t in tau_grid_s))
    if len(grid) < 2 or grid[0] <= 0:
        raise ValueError(f"`tau_grid_s` needs at least two positive values, got {tau_grid_s!r}")
    opt = SimulationOptions(**(sim_options or {}))
    opt_kw = {"t_end_s": opt.t_end_s, "dt_s": opt.dt_s, "t_metric_start_s": opt.t_metric_start_s,
              "max_position_error_m": opt.max_position_error_m,
              "max_force_error_N": opt.max_force_error_N}
    return _Setup(params=params, grid=grid, opt_kw=opt_kw,
                  cands=_resolve_candidates(candidates), salt=_salt(),
                  store=_Cache(Path(cache_dir) if cache_dir is not None else None),
                  kappa=tuple(float(k) for k in kappa_range(params)),
                  rate=float(kappa_rate_bound(params)),
                  Ke=float(params.environment.stiffness_N_per_m), jobs=jobs, progress=progress)


def _dedup(ms: list[Member]) -> list[Member]:
    seen, out = set(), []
    for m in ms:
        if m.member_id not in seen:
            seen.add(m.member_id)
            out.append(m)
    return out


def _candidate_members(cand, dist, store, salt, kappa, tau_hi) -> list[Member]:
    """One candidate's grid members and edge members (deduplicated by member id)."""
    ms = [_design_member(cand, p, dist, store, salt) for p in cand.grid]
    if cand.edge is not None:
        ms += _edge_members(cand, dist, store, salt, kappa, tau_hi)
    return _dedup(ms)


def _design_worker(task, dist, cache_dir, salt, kappa, tau_hi):
    """Worker: one design task of a registered candidate, with the cache rows it created.

    ``task`` is ``(name, i)``: grid member ``i`` of the candidate, or its edge members
    (bisections, in order) for ``i = None``.
    """
    name, i = task
    # reads the cache; the rows it creates go back to the caller, which writes them
    store = _Cache(Path(cache_dir) if cache_dir is not None else None, autoflush=False)
    cand = get_candidate(name)
    if i is None:
        ms = _edge_members(cand, dist, store, salt, kappa, tau_hi)
    else:
        ms = [_design_member(cand, cand.grid[i], dist, store, salt)]
    return ms, store.pending, store.hits, store.misses


def _design_tasks(cands) -> list[tuple]:
    """The design tasks ``(name, grid index or None for the edge)``, longest first: the
    surrogate-optimised candidates' grid members (higher controller order first), then the
    edge bisections, then the remaining grid members."""
    tasks = []
    for cand in cands:
        optimised = "disturbance" in inspect.signature(cand.design).parameters
        for i, p in enumerate(cand.grid):
            tasks.append(((0 if optimised else 2, -float(p.get("order", 1))), (cand.name, i)))
        if cand.edge is not None:
            tasks.append(((1, 0), (cand.name, None)))
    tasks.sort(key=lambda t: t[0])                     # stable: ties keep the candidate order
    return [t for _, t in tasks]


def _stage_designs(S: _Setup, dist) -> list[Member]:
    """Every candidate at its grid points and its edge members (deduplicated by member id).

    With more than one worker and registered candidates, the designs run in parallel: one
    task per grid member and one per candidate's edge bisections (the members are assembled
    in candidate order, grid then edge, so the result does not depend on the schedule);
    otherwise one candidate after the other.
    """
    registered = all(registry().get(c.name) is c for c in S.cands)
    if S.jobs != 1 and registered and len(S.cands) > 1:
        from rtverify.study._executors import map_unordered

        cache_dir = S.store.rc.directory if S.store.rc is not None else None
        tasks = _design_tasks(S.cands)
        bar = _bar(len(tasks), "designs", S.progress)
        per: dict[tuple, list[Member]] = {}
        for j, (ms, rows, hits, misses) in map_unordered(
                _design_worker, tasks, args=(dist, cache_dir, S.salt, S.kappa, S.tau_hi),
                jobs=S.jobs):
            per[tasks[j]] = ms
            for row in rows:
                S.store.put(row["key"], {k: v for k, v in row.items() if k != "key"})
            S.store.hits += hits
            S.store.misses += misses
            bar.update(1)
        members = []
        for cand in S.cands:
            ms = [m for i in range(len(cand.grid)) for m in per[(cand.name, i)]]
            if cand.edge is not None:
                ms += per[(cand.name, None)]
            members += _dedup(ms)
    else:
        bar = _bar(len(S.cands), "designs", S.progress)
        members = []
        for cand in S.cands:
            members += _candidate_members(cand, dist, S.store, S.salt, S.kappa, S.tau_hi)
            bar.update(1)
    bar.close()
    S.store.flush()
    return members


#: Longest chain of neighbouring members certified in one task (preconditioning each other).
CHAIN_MAX = 6


def _certificate_chains(todo, chain_max: int = CHAIN_MAX) -> list[list[int]]:
    """Indices of ``todo`` (member id, key, controller) split into chains of neighbours.

    Neighbours: consecutive members of one candidate with the same controller order (the
    grid order, then the edge members). Chains hold at most ``chain_max`` members and are
    ordered by decreasing controller order, so that the expensive multi-time-scale chains
    start first on the workers.
    """
    groups: dict = {}
    for i, (mid, _, c) in enumerate(todo):
        groups.setdefault((mid.split("[", 1)[0], c.order), []).append(i)
    chains = []
    for (_, order), idx in groups.items():
        for k in range(0, len(idx), chain_max):
            chains.append((order, idx[k:k + chain_max]))
    chains.sort(key=lambda oc: -oc[0])            # stable: ties keep the member order
    return [c for _, c in chains]


def _stage_certificates(S: _Setup, members: list[Member], lmi: bool,
                        lyapunov_hints: bool = False) -> dict:
    """The analytic and LMI certificates of every designed member, by member id.

    ``lyapunov_hints``: certify chains of neighbouring members, each certificate
    preconditioning the next (``_certify_worker``); otherwise one member per task.
    """
    from rtverify.study._executors import map_unordered

    certs, todo = {}, []
    for m in members:
        if m.controller is None:
            continue
        key = _certify_key(m.controller, S.kappa, S.rate, S.tau_lo, S.tau_hi, S.Ke, S.salt, lmi)
        row = S.store.get(key)
        if row is not None:
            certs[m.member_id] = row
        else:
            todo.append((m.member_id, key, m.controller))
    bar = _bar(len(members), "certificates", S.progress)
    bar.update(len(members) - len(todo))
    chains = _certificate_chains(todo, CHAIN_MAX if lyapunov_hints else 1)
    items = [[_fc_to_row(todo[i][2]) for i in ch] for ch in chains]
    for idx, rows in map_unordered(_certify_worker, items,
                                   args=(tuple(S.kappa), S.rate, S.tau_lo, S.tau_hi, S.Ke, lmi),
                                   jobs=S.jobs):
        for i, row in zip(chains[idx], rows):
            mid, key, _ = todo[i]
            S.store.put(key, row)
            certs[mid] = row
        bar.update(len(rows))
        S.store.flush()
    bar.close()
    S.store.flush()
    return certs


def _stage_simulations(S: _Setup, designed: list[Member]) -> pd.DataFrame:
    """Simulation rows of every designed member at every τ_m of the grid."""
    pairs = [(m.controller, t) for m in designed for t in S.grid]
    rows = _simulate_all(pairs, S.params, S.opt_kw, S.store, S.salt, S.jobs, S.progress,
                         "simulations")
    return pd.DataFrame([{"member_id": m.member_id, "tau_m_s": t, **r}
                         for (m, t), r in zip([(m, t) for m in designed for t in S.grid], rows)])


def _leaders(mdf, sims, grid) -> list[str]:
    """Best qualified member per candidate, also under the baseline's bandwidth cap."""
    mq, _ = qualify_and_rank(mdf, sims, tau_grid_s=grid)
    ids = (mq[mq["qualified"]].sort_values(["worst_rms_force_N", "member_id"], kind="mergesort")
           .groupby("candidate").head(1)["member_id"].tolist())
    base = mq[mq["qualified"] & mq["baseline"].astype(bool)]
    if not base.empty:
        cap = float(base.sort_values("worst_rms_force_N").iloc[0]["bandwidth_rad_s"])
        mb, _ = qualify_and_rank(mdf, sims, tau_grid_s=grid, bandwidth_cap_rad_s=cap * 1.01)
        ids += (mb[mb["qualified"]].sort_values(["worst_rms_force_N", "member_id"],
                                                kind="mergesort")
                .groupby("candidate").head(1)["member_id"].tolist())
    return ids


def _converged(full: pd.DataFrame, half_rows: list[dict]) -> bool:
    """The runs at dt/2 are stable and agree with those at dt to ``CONVERGENCE_RTOL``."""
    ok = all(h["stable"] and not h["contact_lost"] for h in half_rows)
    if ok:
        for (_, f), h in zip(full.iterrows(), half_rows):
            for col in ("rms_force_N", "rms_position_m"):
                a, b = float(f[col]), float(h[col])
                ok &= abs(a - b) <= CONVERGENCE_RTOL * max(abs(b), 1e-12)
    return bool(ok)


def _stage_convergence(S: _Setup, mdf: pd.DataFrame, sims: pd.DataFrame,
                       designed: list[Member]) -> None:
    """Re-simulate the leading members at half the step; sets ``mdf["converged"]`` in place.

    Up to four rounds: a member found not converged drops out of the lead, so the next
    leaders are checked in the next round.
    """
    half = dict(S.opt_kw, dt_s=S.opt_kw["dt_s"] / 2.0)
    mdf["converged"] = pd.Series([None] * len(mdf), index=mdf.index, dtype=object)
    by_id = {m.member_id: m for m in designed}
    n = len(S.grid)
    for _round in range(4):
        todo = [i for i in dict.fromkeys(_leaders(mdf, sims, S.grid))
                if pd.isna(mdf.loc[mdf["member_id"] == i, "converged"].iloc[0])]
        if not todo:
            break
        pr = [(by_id[i].controller, t) for i in todo for t in S.grid]
        hr = _simulate_all(pr, S.params, half, S.store, S.salt, S.jobs, S.progress,
                           f"convergence {_round + 1}")
        for j, i in enumerate(todo):
            full = sims[sims["member_id"] == i].sort_values("tau_m_s")
            mdf.loc[mdf["member_id"] == i, "converged"] = _converged(full, hr[j * n:(j + 1) * n])


def _stage_rank(mdf, sims, grid):
    """Final qualification, both rankings and both verdicts."""
    members_df, ranking = qualify_and_rank(mdf, sims, tau_grid_s=grid)
    base = ranking[ranking["baseline"].astype(bool)]
    cap = float(base.iloc[0]["bandwidth_rad_s"]) * 1.01 if not base.empty else None
    if cap is not None:
        _, ranking_bw = qualify_and_rank(mdf, sims, tau_grid_s=grid, bandwidth_cap_rad_s=cap)
    else:
        ranking_bw = ranking.iloc[0:0]
    v = verdict(ranking)
    v_bw = verdict(ranking_bw) if cap is not None else {"text": "no baseline"}
    return members_df, ranking, ranking_bw, v, v_bw, cap


def _summary(S: _Setup, members_df, ranking, ranking_bw, v, v_bw, cap, dist) -> dict:
    hh = members_df[members_df["family"].isin(["hinf", "h2"])]
    reasons = hh["reason"].value_counts().to_dict()
    sim_ok = hh[hh["sim_ok"].astype(bool)]
    hinf_h2 = {"n": int(len(hh)),
               "reasons": ", ".join(f"{k or 'qualified'}: {n}" for k, n in sorted(reasons.items())),
               "n_sim_stable": int(len(sim_ok)),
               "best_sim_rms_force_N": float(sim_ok["worst_rms_force_N"].min())
               if len(sim_ok) else None}
    return {
        "hinf_h2": hinf_h2,
        "criterion": {
            "tau_interval_s": [S.tau_lo, S.tau_hi], "tau_grid_s": list(S.grid),
            "kappa_interval_1_s2": list(S.kappa), "kappa_rate_1_s3": S.rate,
            "analytic": "every frozen (tau_m, kappa) of the box Hurwitz (edge theorem, exact "
                        "resultant/Sturm/Routh)",
            "lmi": "rate-bounded parameter-dependent Lyapunov certificate, every LMI "
                   "re-checked in exact arithmetic",
            "simulation": "stable, contact kept, converged at dt/2 within "
                          f"{CONVERGENCE_RTOL:g} relative",
            "rank_on": "worst-case RMS normal force error over the tau grid",
            "beat_rtol": BEAT_RTOL, "bandwidth_cap_rad_s": cap,
            "dt_s": S.opt_kw["dt_s"], "t_end_s": S.opt_kw["t_end_s"]},
        "ranking": _records(ranking), "ranking_bandwidth": _records(ranking_bw),
        "verdict": v, "verdict_bandwidth": v_bw,
        "n_members": int(len(members_df)), "n_qualified": int(members_df["qualified"].sum()),
        "timings_s": S.timings, "cache": {"hits": S.store.hits, "misses": S.store.misses},
        "disturbance_per_tau": [list(x) for x in dist], "files": {},
    }


@dataclass(frozen=True)
class Refutation:
    """The computed refutation study (nothing written yet).

    Attributes
    ----------
    members : DataFrame
        Every design with its certificates, worst-case simulation values, ``qualified`` and
        ``reason``.
    ranking, ranking_bandwidth : DataFrame
        Best qualified member per candidate; the second under the baseline's bandwidth cap.
    simulations : DataFrame
        One row per (member, τ_m).
    summary : dict
        JSON-ready summary (criterion, rankings, verdicts, counts, timings, cache statistics).
    """

    members: pd.DataFrame
    ranking: pd.DataFrame
    ranking_bandwidth: pd.DataFrame
    simulations: pd.DataFrame
    summary: dict


def run_refutation(cache_dir=None, *, jobs: int | None = None, candidates=None,
                   tau_grid_s: Sequence[float] = TAU_GRID_S, params: StudyParams | None = None,
                   sim_options: dict | None = None, lmi: bool = True,
                   convergence_check: bool = True, progress: bool = True,
                   lyapunov_hints: bool = False) -> Refutation:
    """Run the refutation study: design, certify, simulate, check convergence, qualify, rank.

    Parameters
    ----------
    cache_dir : path-like, optional
        Directory of the content-addressed row cache (None: no persistent cache).
    jobs : int, optional
        Worker processes for the certificates and simulations (default: all usable cores).
    candidates : sequence of str or Candidate, optional
        Default: every registered candidate. The order does not matter.
    tau_grid_s : sequence of float
        τ_m grid of the simulations (s); its min and max are the certified interval.
    params : StudyParams, optional
    sim_options : dict, optional
        Keyword arguments of ``SimulationOptions`` (default: the study defaults, 2 s).
    lmi : bool
        Run the rate-bounded Lyapunov route of ``certify_loop`` (False: nobody qualifies;
        for quick looks only).
    convergence_check : bool
        Re-simulate each candidate's leading members at half the step.
    progress : bool
        tqdm progress bars on stderr.
    lyapunov_hints : bool
        Certify chains of neighbouring members (same candidate and controller order), each
        Lyapunov certificate preconditioning the next (``certify_loop(hints=)``, Clarabel
        first). It changes the cost, never what ``certified`` proves; off by default until a
        complete cold run has shown it leaves the study's tables unchanged.

    Returns
    -------
    Refutation
    """
    t_start = time.perf_counter()
    S = _setup(cache_dir, jobs, candidates, tau_grid_s, params, sim_options, progress)
    t = S.timings

    def timed(name, fn, *args):
        t0 = time.perf_counter()
        out = fn(*args)
        t[name] = time.perf_counter() - t0
        return out

    from rtverify.study._executors import shared_workers

    # disturbance model for the surrogate-based designs (recomputed, cached)
    dist = timed("disturbance", _disturbance, S.params, S.opt_kw, S.grid, S.store, S.salt)
    with shared_workers(S.jobs):           # one pool of workers for every stage
        members = timed("design", _stage_designs, S, dist)
        certs = timed("certify", _stage_certificates, S, members, lmi, lyapunov_hints)
        designed = [m for m in members if m.controller is not None]
        sims = timed("simulate", _stage_simulations, S, designed)
        mdf = pd.DataFrame([_member_row(m, certs.get(m.member_id)) for m in members])
        t0 = time.perf_counter()
        if convergence_check:
            _stage_convergence(S, mdf, sims, designed)
        t["convergence"] = time.perf_counter() - t0
    members_df, ranking, ranking_bw, v, v_bw, cap = _stage_rank(mdf, sims, S.grid)
    S.store.flush()
    t["total"] = time.perf_counter() - t_start
    summary = _summary(S, members_df, ranking, ranking_bw, v, v_bw, cap, dist)
    return Refutation(members_df, ranking, ranking_bw, sims, summary)


def _member_row(m: Member, cert: dict | None) -> dict:
    c = cert or {}
    return {"member_id": m.member_id, "candidate": m.candidate, "family": m.family,
            "baseline": m.baseline, "params": json.dumps({k: _fmt(v) for k, v in
                                                         sorted(m.params.items())}),
            "order": m.controller.order if m.controller is not None else -1,
            "design_error": m.error, "design_s": m.design_s,
            "tau_max_s": c.get("tau_max_s", 0.0), "analytic_status": c.get("analytic_status",
                                                                            "no design"),
            "analytic_ok": bool(c.get("analytic_ok", False)),
            "analytic_interval_ok": bool(c.get("analytic_ok", False)),
            "analytic_reason": c.get("analytic_reason", ""),
            "margin_status": c.get("margin_status", ""),
            "lmi_status": c.get("lmi_status", "not_run"), "lmi_ok": bool(c.get("lmi_ok", False)),
            "lmi_route": c.get("lmi_route", ""),
            "robust_status": c.get("robust_status", "not_run"),
            "robust_reason": c.get("robust_reason", ""),
            "witness_tau_m_s": c.get("witness_tau_m_s", math.nan),
            "witness_kappa_1_s2": c.get("witness_kappa_1_s2", math.nan),
            "bandwidth_rad_s": c.get("bandwidth_rad_s", math.nan),
            "eig_sweep_max_re_1_s": c.get("eig_sweep_max_re_1_s", math.nan)}


def _records(df: pd.DataFrame) -> list:
    cols = ["rank", "candidate", "family", "member_id", "order", "worst_rms_force_N",
            "worst_rms_position_m", "tau_max_s", "bandwidth_rad_s", "baseline"]
    recs = []
    for _, r in df.iterrows():
        d = {}
        for c in cols:
            d[c] = _io.to_jsonable(r[c], nonfinite_to_none=True)
        recs.append(d)
    return recs
