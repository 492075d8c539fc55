"""Paper Figs. 11-12: RMS position and force error against the motor time constant τ_m.

Sweep ``tau`` of the config (default τ_m = 1/800 ... 1/200 s at ω0 = 400 rad/s, all
controllers; see also ``configs/tau_sweep.toml``). Usage:
``python experiments/fig11_12_rms_vs_tau.py [--out DIR] [--config tau_sweep] [--scheduler ADDR]``.
"""

from rtverify.report._experiments import parse_args
from rtverify.report._paper import make_fig11_12
from rtverify.study import run_study, write_table


def main(argv=None):
    a = parse_args(__doc__, argv)
    df = run_study(a.config, sweeps=["tau"], cache_dir=a.cache, jobs=a.jobs,
                   scheduler=a.scheduler)
    write_table(df, a.out / "results" / "sweep_tau")
    for p in make_fig11_12(df, a.figures):
        print(p)


if __name__ == "__main__":
    main()
