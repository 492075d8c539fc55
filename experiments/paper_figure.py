"""One figure of the paper (or the stability boundary) from the study, through the row cache.

``--figure`` selects it:

5           Bode diagram (dB, phase; 10⁻² … 10⁸ rad/s) of the PD, H∞ and H2 force controllers
            at ω0 (paper Fig. 5), the ε of the H∞/H2 designs marked
6, 7, 8     the H∞ time response at ω0 = 400 rad/s, τ_m = 1/400 s: tangential position error
            against the path angle, with PD and H2 (Fig. 6), normal force error as radial
            lines (Fig. 7), normal force error against time with PD and H2 (Fig. 8)
9, 10       RMS position / force error against ω0 (sweep ``omega0``; both are drawn)
11, 12      RMS position / force error against τ_m (sweep ``tau``; both are drawn)
stability   certified τ_max(ω0) against the simulated stability grid (beyond the paper)

The numbers come from the same functions as ``rtverify reproduce`` (same configuration, same
cache), so a figure drawn here is the one in the report (print size, Type 42 fonts).

Usage::

    python experiments/paper_figure.py --figure N [--out DIR] [--config paper] [--jobs N]
                                       [--scheduler ADDR]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

FIGURES = ("5", "6", "7", "8", "9", "10", "11", "12", "stability")


def parse_args(argv=None) -> argparse.Namespace:
    """Command line: ``--figure`` plus ``--out DIR --config FILE --jobs N --scheduler ADDR``."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--figure", required=True, choices=FIGURES, help="which figure")
    p.add_argument("--out", type=Path, default=Path("out"),
                   help="output directory (figures/, results/, cache/); default ./out")
    p.add_argument("--config", default="paper",
                   help="study TOML (default: experiments/configs/paper.toml)")
    p.add_argument("--jobs", type=int, default=None,
                   help="local worker processes (default: all cores)")
    p.add_argument("--scheduler", default=None, help="Dask scheduler address (tcp://host:port)")
    a = p.parse_args(argv)
    if a.jobs is not None and a.jobs < 1:
        p.error("--jobs must be >= 1")
    return a


def make(a: argparse.Namespace) -> list[Path]:
    """Compute (through the cache) and draw the selected figure; the written files."""
    from rtverify.pipeline import time_response_specs
    from rtverify.report import _paper
    from rtverify.study import (certified_margins, load_config, run_study, time_response,
                                write_table)

    cfg = load_config(a.config)
    cache, figs, res = a.out / "cache", a.out / "figures", a.out / "results"
    if a.figure == "5":
        w0 = cfg.time_response["omega0_rad_s"] if cfg.time_response else 400.0
        _, ctrls = _paper.design_summary(cfg, w0)
        return _paper.make_fig05(ctrls, figs, w0)
    if a.figure in ("6", "7", "8"):
        specs = time_response_specs(cfg)
        stride = (cfg.time_response or {}).get("record_stride", 10)
        responses = time_response(specs, record_stride=stride, cache_dir=cache)
        out = _paper.make_fig06_07_08(responses, figs)
        stem = {"6": "fig06", "7": "fig07", "8": "fig08"}[a.figure]
        return [p for p in out if p.name.startswith(stem)]
    sweep = {"9": "omega0", "10": "omega0", "11": "tau", "12": "tau"}.get(a.figure,
                                                                         "stability_map")
    df = run_study(cfg, sweeps=[sweep], cache_dir=cache, jobs=a.jobs, scheduler=a.scheduler)
    write_table(df, res / f"sweep_{sweep}")
    if sweep == "omega0":
        return _paper.make_fig09_10(df, figs)
    if sweep == "tau":
        return _paper.make_fig11_12(df, figs)
    cert = certified_margins(cfg, cache_dir=cache)
    write_table(cert, res / "certified_margins")
    if cert.empty:
        print(f"certified boundary not drawn: {cert.attrs.get('note', '')}", file=sys.stderr)
    return _paper.make_fig_stability(df, cert, figs)


def main(argv=None) -> int:
    a = parse_args(argv)
    for p in make(a):
        print(p)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
