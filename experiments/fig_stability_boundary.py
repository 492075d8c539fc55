"""Certified vs simulated stability boundary in the (ω0, τ_m) plane (beyond the paper, SPEC §6).

The certified lag margin τ_max(ω0) comes from ``rtverify.certify`` (``[certify]`` of the
config); the simulated points are the ``stability_map`` sweep of the nonlinear evaluation
model. Usage: ``python experiments/fig_stability_boundary.py [--out DIR] [--scheduler ADDR]``.
"""

from rtverify.report._experiments import parse_args
from rtverify.report._paper import make_fig_stability
from rtverify.study import certified_margins, run_study, write_table


def main(argv=None):
    a = parse_args(__doc__, argv)
    df = run_study(a.config, sweeps=["stability_map"], cache_dir=a.cache, jobs=a.jobs,
                   scheduler=a.scheduler)
    cert = certified_margins(a.config)
    write_table(df, a.out / "results" / "sweep_stability_map")
    write_table(cert, a.out / "results" / "certified_margins")
    if cert.empty:
        print(f"certified boundary not drawn: {cert.attrs.get('note', '')}")
    for p in make_fig_stability(df, cert, a.figures):
        print(p)


if __name__ == "__main__":
    main()
