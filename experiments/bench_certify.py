"""Benchmark of the certification routes: analytic margin (ms), the rate-bounded Lyapunov
certificate (Clarabel route, s), the decided answer on the hardest members by the route of
this release next to the earlier route (both run here, in the same process), and the
refutation's cold wall time on 2 cores next to the earlier measurements.

Routes timed on the hardest members (``certify_loop`` on [1/800, 1/200] s, all
configurations, rate-bounded):

``earlier``
    the route of the previous release: Clarabel on the default similarity, then SDPA-GMP
    (one thread), the congruence with its solution, re-solve
    (``certify_loop(modal=False, common_kappa=False)``).
``now``
    the same, with the centre loop's real modal basis tried by Clarabel before the
    multiprecision step (route ``modal+clarabel``) and the smaller multiprecision SDP with P
    independent of the configuration before the full one (``common_kappa+sdpa_gmp``), whose
    solution preconditions the congruence re-solve of the full problem
    (``common_kappa+congruence+…``; the full multiprecision SDP is then skipped).

Every certificate counts only after the exact re-check, in both routes. CPU seconds are those
of this process (SDPA and Clarabel run in it).

The cold refutation run is ``rtverify refute --out <empty dir> --jobs N`` in a subprocess
(CPU seconds: its own and its workers', from ``getrusage(RUSAGE_CHILDREN)``); its tables are
compared with the committed ones in ``paper/refute/`` (``experiments/diff_results.py``), and
the certificate time per route is read from its row cache.

Usage: python experiments/bench_certify.py [--repeat N] [--skip-hard] [--skip-refute]
       [--jobs N] [--data docs/data/bench_certify.json]
       [--refute-data docs/data/refute_cold_run.json] [--refute-out DIR] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from rtverify.certify import (certify_loop, kappa_range, kappa_rate_bound, lag_margin,
                              make_controller)
from rtverify.certify._decide import _lyapunov_certificate

ROOT = Path(__file__).resolve().parents[1]

#: Earlier measurements of the refutation's cold run (s), quoted next to this run's.
EARLIER_REFUTE_COLD_S = {"2 idle cores, previous release": 237.0,
                         "2 cores at load up to 14, previous release (CPU of the "
                         "certificates 1660 s)": 975.1,
                         "2 cores at load 2, before the per-member designs and the "
                         "congruence of the common-kappa solution (434 s CPU)": 280.9}
#: The cold-run target (s, 2 idle cores) the run is compared with.
TARGET_COLD_S = 120.0
#: Result tables of the committed refutation run.
PAPER_REFUTE = ROOT / "paper" / "refute"
#: Columns that say *how* a member was certified (the route), not what was decided.
ROUTE_COLUMNS = ("lmi_route",)


def _time(fn, repeat):
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def _load():
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:                    # pragma: no cover - not on every platform
        return None


def hard_members():
    """(label, controller) of the hardest refutation members, each route's worst cases."""
    from rtverify.refute.candidates import (as_force_controller, design_h2_lag_cover,
                                            design_hinf_lag_cover, design_hinf_nominal_lag,
                                            design_pd_lag, design_pd_paper)

    def fc(d, name):
        return as_force_controller(d, name)
    return [("hinf_lag_cover[m1=2,omega0=400]", fc(design_hinf_lag_cover(400.0, m1=2), "a")),
            ("hinf_nominal_lag[omega0=400,tau_d=1/200]",
             fc(design_hinf_nominal_lag(400.0, tau_design_s=1 / 200), "b")),
            ("h2_lag_cover[omega0=400,rho=0.3]", fc(design_h2_lag_cover(400.0, rho=0.3), "c")),
            ("h2_lag_cover[omega0=300,rho=0.3]", fc(design_h2_lag_cover(300.0, rho=0.3), "d")),
            ("pd_lag[omega0=300,z=0.1,boost=10]",
             fc(design_pd_lag(300.0, zero_ratio=0.1, boost=10.0), "e")),
            ("pd_lag[omega0=376.588,z=0.1,boost=10]",
             fc(design_pd_lag(376.588, zero_ratio=0.1, boost=10.0), "f")),
            ("pd[omega0=478,delta=1e6]", fc(design_pd_paper(478.0, 1.0e6), "g"))]


def _route_run(c, new):
    t, tc = time.perf_counter(), time.process_time()
    r = certify_loop(c, (1 / 800, 1 / 200), modal=new, common_kappa=new)
    return {"wall_s": time.perf_counter() - t, "cpu_s": time.process_time() - tc,
            "status": r.status, "route": r.routes.get("lmi_rate", {}).get("route")}


def route_breakdown(cache_dir: Path) -> dict:
    """Certificate time (s, per member, as recorded in the run's row cache) by route."""
    from rtverify.study._cache import RowCache

    groups: dict[str, list[float]] = {}
    for row in RowCache(cache_dir)._load().values():
        if "cert_s" not in row or "robust_status" not in row:
            continue
        st = row["robust_status"]
        if st == "unstable":
            g = "unstable (frozen witness, no Lyapunov route)"
        elif st == "not_certified":
            g = "not_certified (every attempt)"
        else:
            g = row.get("lmi_route") or "certified"
        groups.setdefault(g, []).append(float(row["cert_s"]))
    return {g: {"members": len(v), "sum_s": round(sum(v), 1),
                "median_s": round(statistics.median(v), 1), "max_s": round(max(v), 1)}
            for g, v in sorted(groups.items())}


def decided_counts(members_csv: Path) -> dict:
    """Decided answers and certifying routes of a run's members table."""
    import pandas as pd

    m = pd.read_csv(members_csv)
    hh = m[m["family"].isin(["hinf", "h2"])]

    def counts(col, df):
        return {str(k): int(v) for k, v in df[col].fillna("").value_counts().sort_index().items()}
    return {"robust_status_counts": counts("robust_status", m),
            "hinf_h2_robust_status_counts": counts("robust_status", hh),
            "lmi_route_counts": counts("lmi_route", m[m["robust_status"] == "certified"]),
            "hinf_h2_lmi_route_counts": counts("lmi_route", hh[hh["robust_status"] == "certified"])}


def compare_with_paper(out: Path) -> dict:
    """Differences between the run's tables and ``paper/refute``: decided ones, and routes."""
    sys.path.insert(0, str(ROOT / "experiments"))
    import pandas as pd
    from diff_results import diff_frames, diff_json

    decided, routes = [], []
    for f in sorted(PAPER_REFUTE.iterdir()):
        new = out / f.name
        if not new.is_file():
            decided.append(f"{f.name}: missing in the run")
            continue
        if f.suffix == ".csv":
            a, b = pd.read_csv(f), pd.read_csv(new)
            rc = [c for c in ROUTE_COLUMNS if c in a.columns]
            decided += [f"{f.name}: {m}" for m in diff_frames(a.drop(columns=rc),
                                                             b.drop(columns=rc, errors="ignore"),
                                                             0.0)]
            for c in rc if f.name == "refute_members.csv" else ():
                for mid, x, y in zip(a["member_id"], a[c], b[c]):
                    if not (x == y or (pd.isna(x) and pd.isna(y))):
                        routes.append(f"{mid}: {x} -> {y}")
        elif f.suffix == ".json":
            ja, jb = json.loads(f.read_text()), json.loads(new.read_text())
            for k in ("provenance", "files"):
                ja.pop(k, None)
                jb.pop(k, None)
            decided += [f"{f.name}: {m}" for m in diff_json(ja, jb, 0.0)]
    return {"identical_except_routes": not decided, "differences": decided[:40],
            "route_changes": routes}


def refute_cold(jobs: int, keep: str | None = None) -> dict:
    """``rtverify refute --out <empty dir> --jobs N`` in a subprocess, timed (the output is
    kept in ``keep`` if given: a directory that must not exist yet)."""
    out: dict = {"jobs": jobs, "nproc": os.cpu_count(), "load_average_start": _load()}
    with tempfile.TemporaryDirectory() as tmp:
        # run from a scratch directory with the output at results/refute, so that the
        # provenance records the same command as the committed run
        base = Path(tmp)
        if keep is not None:
            if Path(keep).exists():
                raise ValueError(f"`--refute-out` must not exist yet (a cold run), got {keep}")
            base = Path(keep).resolve()
            base.mkdir(parents=True)
        d = str(base / "results" / "refute")
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t = time.perf_counter()
        proc = subprocess.run([sys.executable, "-m", "rtverify.cli", "refute", "--out",
                               "results/refute", "--jobs", str(jobs), "--json"],
                              capture_output=True, text=True, cwd=base,
                              env=dict(os.environ, PYTHONPATH=str(ROOT)))
        out["wall_s"] = round(time.perf_counter() - t, 1)
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        out["cpu_s"] = round((r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime), 1)
        out["load_average_end"] = _load()
        out["exit_status"] = proc.returncode
        if proc.returncode != 0:
            out["stderr_tail"] = proc.stderr[-2000:]
            return out
        summary = json.loads((Path(d) / "refute_summary.json").read_text())
        out["stages_s"] = {k: round(v, 1) for k, v in summary["timings_s"].items()}
        out["n_members"] = summary["n_members"]
        out["n_qualified"] = summary["n_qualified"]
        out["certificate_s_by_route"] = route_breakdown(Path(d) / "cache")
        out["certificate_s_total"] = round(sum(g["sum_s"] for g in
                                               out["certificate_s_by_route"].values()), 1)
        out.update(decided_counts(Path(d) / "refute_members.csv"))
        out.update(compare_with_paper(Path(d)))
    out["earlier_cold_s"] = EARLIER_REFUTE_COLD_S
    out["target_s"] = TARGET_COLD_S
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=20)
    ap.add_argument("--skip-hard", action="store_true",
                    help="skip the hardest refutation members (minutes)")
    ap.add_argument("--skip-refute", action="store_true",
                    help="skip the cold refutation run (minutes)")
    ap.add_argument("--jobs", type=int, default=2, help="workers of the refutation run")
    ap.add_argument("--data", help="write the results file here (docs/data/bench_certify.json)")
    ap.add_argument("--refute-data",
                    help="write the cold run's results file here (docs/data/refute_cold_run.json)")
    ap.add_argument("--refute-out",
                    help="keep the cold run here (must not exist; output in DIR/results/refute)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    if args.refute_out is not None and Path(args.refute_out).exists():
        print("error: argument --refute-out must not exist yet (a cold run)", file=sys.stderr)
        return 2
    if args.repeat < 1:
        print("error: argument --repeat must be >= 1", file=sys.stderr)
        return 2
    if args.jobs < 1:
        print("error: argument --jobs must be >= 1", file=sys.stderr)
        return 2
    k0, k1 = kappa_range()
    rate = kappa_rate_bound()
    t_all, cpu_all = time.perf_counter(), time.process_time()
    out = {"nproc": os.cpu_count(), "load_average_start": _load()}

    def lmi(c):
        return _lyapunov_certificate(c, (1 / 800, 1 / 400), (k0, k1), rate, 1.0e6, False)

    # refutation first: it is the wall-time target and wants the idle machine
    if not args.skip_refute:
        out["refute"] = refute_cold(args.jobs, args.refute_out)
    for kind in ("pd", "hinf", "h2"):              # warm-up (imports, sympy, designs)
        c = make_controller(kind, 400.0)
        lag_margin(c, k0)
        lmi(c)
    for kind in ("pd", "hinf", "h2"):
        c = make_controller(kind, 400.0)
        out[f"margin_float_ms_{kind}"] = 1e3 * _time(lambda: lag_margin(c, k0, certify=False),
                                                    args.repeat)
        out[f"margin_certified_ms_{kind}"] = 1e3 * _time(lambda: lag_margin(c, k0), args.repeat)
        out[f"lmi_clarabel_s_{kind}"] = _time(lambda: lmi(c), max(1, args.repeat // 5))
    if not args.skip_hard:
        rows = []
        for label, c in hard_members():
            row = {"member": label, "order": c.order,
                   "earlier": _route_run(c, new=False), "now": _route_run(c, new=True)}
            rows.append(row)
            print(f"{label:42s} earlier {row['earlier']['cpu_s']:6.1f} s CPU "
                  f"({row['earlier']['status']}, {row['earlier']['route']})  now "
                  f"{row['now']['cpu_s']:6.1f} s CPU ({row['now']['status']}, "
                  f"{row['now']['route']})", file=sys.stderr, flush=True)
        out["hard"] = rows
    out["load_average_end"] = _load()
    out["wall_s"] = time.perf_counter() - t_all
    out["cpu_s_this_process"] = time.process_time() - cpu_all
    if args.data or args.refute_data:
        from rtverify.report._docs import write_results_file
        cmd = "experiments/bench_certify.py" + (f" --jobs {args.jobs}" if args.jobs != 2 else "")
        if args.data:
            write_results_file(args.data, out, script=cmd + f" --data {args.data}", modules=None)
        if args.refute_data and "refute" in out:
            write_results_file(args.refute_data, out["refute"],
                               script=cmd + f" --refute-data {args.refute_data}", modules=None)
    if args.json:
        print(json.dumps(out, default=str))
    else:
        for k, v in out.items():
            if k == "refute":
                r = v
                print(f"refute cold (--jobs {r['jobs']}): {r.get('wall_s')} s wall, "
                      f"{r.get('cpu_s')} s CPU, load {r['load_average_start']} -> "
                      f"{r.get('load_average_end')}; earlier {r.get('earlier_cold_s')}")
                print(f"  stages {r.get('stages_s')}")
                print(f"  tables identical except routes: {r.get('identical_except_routes')}; "
                      f"route changes: {len(r.get('route_changes', []))}")
                for g, s in (r.get("certificate_s_by_route") or {}).items():
                    print(f"  {g:48s} {s}")
            elif k == "hard":
                print("hardest members (CPU s): earlier route -> now")
                for row in v:
                    e, n = row["earlier"], row["now"]
                    print(f"  {row['member']:42s} {e['cpu_s']:7.1f} ({e['route']}) -> "
                          f"{n['cpu_s']:7.1f} ({n['route']}), {n['status']}")
            elif isinstance(v, float):
                print(f"{k:36s} {v:10.3f}")
            else:
                print(f"{k:36s} {v}")
    if not math.isfinite(out["wall_s"]):       # pragma: no cover
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
