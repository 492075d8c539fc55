"""LMI H∞ synthesis at small ε and W2: certified level and closed-loop γ against Riccati.

For the paper's mixed-sensitivity problem (G = 1/(s − ε)², weights of §4, synthesised at
ω0 = 1 after exact frequency scaling) at ε = W2 = 1e-4 (the design defaults) and 1e-3
(relative to ω0), and ρ = 0.9 ρ* and 0.99 ρ* (ρ* from the Riccati existence test), prints
for ``lmi.synthesis.hinf_synthesis(backoff=5e-4)``: γ* of the Riccati bisection, γ* of the
LMIs, the certified level, the closed-loop H∞ norm (Hamiltonian, recomputed), their
relative distance to the Riccati γ*, the status, the reconstruction route and the wall time.
Two realisations of the plant: rtverify's design plant (W1 as cascaded first-order
sections) and ``lmi.plant.mixsyn_plant`` (W1 from its transfer function, at ω0 = 400 rad/s).

Then the paper's H∞ design by both routes of ``rtverify.design.design_hinf`` (``route="lmi"``
and ``"riccati"``) at ω0 = 200, 400, 800 rad/s: ρ, the weighted closed-loop norm, the order,
the bandwidth and the largest relative difference of K(jω) in three bands.

Run: ``python experiments/lmi_small_eps.py [--json] [--no-designs] [--data PATH]``;
``--data docs/data/lmi_small_eps.json`` writes the results file of the tables in docs/lmi.md and
docs/design.md.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import sys
import time
import warnings

import control

from lmi.norms import hinf_norm_hamiltonian
from lmi.plant import GeneralizedPlant, lft_lower, mixsyn_plant
from lmi.riccati import riccati_optimal_gamma
from lmi.synthesis import hinf_synthesis
import numpy as np

from rtverify.design import (MixedSensitivityWeights, alpha3_for, design_hinf, hinf_exists,
                             max_rho)
from rtverify.design._verify import freqresp_siso

#: The modules that compute this script's results (their code version is recorded).
MODULES = ("lmi.synthesis", "lmi.norms", "lmi.riccati", "lmi.plant", "rtverify.design")


def riccati_gamma(P, lo=0.3, hi=1.5, rtol=1e-9):
    """γ* of the Glover–Doyle existence test (bisection)."""
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if hinf_exists(P, 1, 1, mid).feasible else (mid, hi)
    return hi


def design_plant(rel, rho):
    W = MixedSensitivityWeights(1.0, eps_rel=rel, w2_rel=rel, rho=rho)
    return GeneralizedPlant(W.plant(), 1, 1, omega=1.0, known_states=(2, 3))


def mixsyn_paper_plant(rel, rho, omega0=400.0, m1=2, m3=1):
    s = control.tf("s")
    w1 = omega0 / (10.0 ** (3 + m1)) ** (1.0 / m1)
    W1 = rho * (omega0 / w1) ** m1 * (s / (2 * omega0) + 1) ** m1 / (s / w1 + 1) ** m1
    W3 = (s / omega0 + 1) ** m3 / alpha3_for(m3)
    e = rel * omega0
    G = control.tf([1.0], [1.0, -2 * e, e * e])
    return mixsyn_plant(G, W1, control.tf([rel / omega0**2], [1]), W3, omega=omega0)


def _cpu_s():
    """CPU seconds (user + system) of this process, all its threads."""
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def row(name, gp, g_ric, backoff):
    t0, c0 = time.perf_counter(), _cpu_s()
    res = hinf_synthesis(gp, backoff=backoff)
    wall, cpu = time.perf_counter() - t0, _cpu_s() - c0
    g_cl = None
    if res.controller is not None:
        CL = lft_lower(gp.P, res.controller, 1, 1)
        g_cl = hinf_norm_hamiltonian(CL).value if res.closed_loop_stable else None
    exact = bool(res.certificate.verify(exact=True, margin=0.0)) if res.certificate else False
    bal = res.info.get("balanced") or {}
    sig = bal.get("sigma") or [math.nan]
    cert_info = res.certificate.info if res.certificate is not None else {}
    W = cert_info.get("W")
    return {"sigma_min": min(sig), "sigma_max": max(sig), "cond_T": bal.get("cond_T"),
            "cov_margin": bal.get("cov_margin"),
            "cond_W": None if W is None else float(np.linalg.cond(W)),
            "certificate_source": cert_info.get("source"),
            "plant": name, "gamma_riccati": g_ric, "gamma_opt_lmi": res.gamma_opt,
            "gamma_certified": res.gamma_lmi, "gamma_closed_loop": g_cl,
            "certified_over_riccati": (res.gamma_lmi / g_ric - 1) if res.gamma_lmi else None,
            "closed_loop_over_riccati": (g_cl / g_ric - 1) if g_cl else None,
            "status": res.status, "exact_recheck": exact, "route": res.info.get("route"),
            "wall_s": wall, "cpu_s": cpu}


BANDS = ((0.01, 0.1), (0.1, 10.0), (10.0, 100.0))


def compare_designs(w0):
    t0, c0 = time.perf_counter(), _cpu_s()
    d_lmi = design_hinf(w0, route="lmi")
    t_lmi, c_lmi = time.perf_counter() - t0, _cpu_s() - c0
    t0, c0 = time.perf_counter(), _cpu_s()
    d_ric = design_hinf(w0)
    t_ric, c_ric = time.perf_counter() - t0, _cpu_s() - c0
    diffs = {}
    for lo, hi in BANDS:
        w = np.geomspace(lo * w0, hi * w0, 41)
        kl, kr = freqresp_siso(d_lmi.controller, w), freqresp_siso(d_ric.controller, w)
        diffs[f"{lo:g}-{hi:g}"] = float(np.max(np.abs(kl / kr - 1)))
    out = {"omega0_rad_s": w0, "K_rel_diff_by_band_omega0": diffs}
    for name, d, t, c in (("lmi", d_lmi, t_lmi, c_lmi), ("riccati", d_ric, t_ric, c_ric)):
        out[name] = {"rho": d.rho, "norm": d.achieved_norm, "order": d.order,
                     "bandwidth_over_omega0": d.bandwidth_rad_s / w0, "verified": d.verified,
                     "method": d.method, "wall_s": t, "cpu_s": c,
                     "lmi_status": d.details.get("lmi_status")}
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--backoff", type=float, default=5e-4)
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--no-designs", action="store_true", help="skip the route comparison")
    ap.add_argument("--data", metavar="PATH",
                    help="also write the results file of the docs' tables (with the code "
                         "version, the load average and the CPU time), e.g. "
                         "docs/data/lmi_small_eps.json")
    args = ap.parse_args(argv)
    if not 0 < args.backoff < 0.1:
        ap.error("--backoff must be in (0, 0.1)")
    warnings.simplefilter("ignore")
    load_start = os.getloadavg()[0]
    rows = []
    for rel in (1e-4, 1e-3):
        rho_star = max_rho(MixedSensitivityWeights(1.0, eps_rel=rel, w2_rel=rel)).rho
        for frac in (0.9, 0.99):
            rho = frac * rho_star
            gp = design_plant(rel, rho)
            r = row("design", gp, riccati_gamma(gp.P), args.backoff)
            gm = mixsyn_paper_plant(rel, rho)
            rm = row("mixsyn", gm, riccati_optimal_gamma(gm, rtol=1e-8), args.backoff)
            for x in (r, rm):
                x.update(eps_rel=rel, w2_rel=rel, rho=rho, rho_over_rho_star=frac)
                rows.append(x)
    designs = [] if args.no_designs else [compare_designs(w0) for w0 in (200.0, 400.0, 800.0)]
    if args.data:
        from rtverify.report._docs import write_results_file

        write_results_file(
            args.data, {"backoff": args.backoff, "rows": rows, "designs": designs,
                        "cores": os.cpu_count(), "load_avg_1min_start": load_start,
                        "load_avg_1min_end": os.getloadavg()[0]},
            script="python experiments/lmi_small_eps.py --data docs/data/lmi_small_eps.json",
            modules=MODULES)
    if args.json:
        print(json.dumps({"backoff": args.backoff, "rows": rows, "designs": designs},
                         default=float))
        return 0
    print(f"hinf_synthesis(backoff={args.backoff:g}); relative distances to the Riccati γ*")
    print(f"{'eps=w2':>7s} {'rho/rho*':>8s} {'plant':>7s} {'gamma* Ric':>11s} {'gamma* LMI':>11s} "
          f"{'certified':>10s} {'closed loop':>11s} {'cert':>8s} {'cl':>8s} {'status':>10s} "
          f"{'exact':>5s} {'route':>8s} {'wall':>6s}")
    for x in rows:
        def f(v, fmt):
            return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else fmt % v
        print(f"{x['eps_rel']:7.0e} {x['rho_over_rho_star']:8.2f} {x['plant']:>7s} "
              f"{x['gamma_riccati']:11.7f} {f(x['gamma_opt_lmi'], '%11.7f')} "
              f"{f(x['gamma_certified'], '%10.7f')} {f(x['gamma_closed_loop'], '%11.7f')} "
              f"{f(x['certified_over_riccati'], '%8.1e')} {f(x['closed_loop_over_riccati'], '%8.1e')} "
              f"{x['status']:>10s} {str(x['exact_recheck']):>5s} {str(x['route']):>8s} "
              f"{x['wall_s']:5.2f}s")
    print("\nbalanced coordinates: sigma range, cond T, change-of-variables margin, cond W of the "
          "certificate coordinates, source of P")
    for x in rows:
        def g(v):
            return "-" if v is None else f"{v:.3g}"
        print(f"{x['eps_rel']:7.0e} {x['rho_over_rho_star']:8.2f} {x['plant']:>7s} "
              f"sigma {g(x['sigma_min'])}..{g(x['sigma_max'])}  cond T {g(x['cond_T'])}  "
              f"margin {g(x['cov_margin'])}  cond W {g(x['cond_W'])}  "
              f"P from {x['certificate_source']}")
    if designs:
        print("\ndesign_hinf by both routes (design defaults eps_rel = w2_rel = 1e-4)")
        for d in designs:
            print(f"omega0 = {d['omega0_rad_s']:g} rad/s; max |K_lmi/K_riccati - 1| by band "
                  f"(units of omega0): "
                  + ", ".join(f"{k}: {v:.2e}" for k, v in d["K_rel_diff_by_band_omega0"].items()))
            for name in ("lmi", "riccati"):
                r = d[name]
                print(f"  {name:8s} rho = {r['rho']:.6f}  norm = {r['norm']:.6f}  order = "
                      f"{r['order']}  omega_b/omega0 = {r['bandwidth_over_omega0']:.4f}  "
                      f"verified = {r['verified']}  {r['method']}  ({r['wall_s']:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
