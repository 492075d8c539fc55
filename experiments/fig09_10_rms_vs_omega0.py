"""Paper Figs. 9-10: RMS position and force error against the design frequency ω0.

Sweep ``omega0`` of the config (default ω0 = 50 ... 1000 rad/s at τ_m = 1/400 s; see also
``configs/omega0_sweep.toml``). Usage:
``python experiments/fig09_10_rms_vs_omega0.py [--out DIR] [--config omega0_sweep] [--scheduler ADDR]``.
"""

from rtverify.report._experiments import parse_args
from rtverify.report._paper import make_fig09_10
from rtverify.study import run_study, write_table


def main(argv=None):
    a = parse_args(__doc__, argv)
    df = run_study(a.config, sweeps=["omega0"], cache_dir=a.cache, jobs=a.jobs,
                   scheduler=a.scheduler)
    write_table(df, a.out / "results" / "sweep_omega0")
    for p in make_fig09_10(df, a.figures):
        print(p)


if __name__ == "__main__":
    main()
