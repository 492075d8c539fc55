"""Fig. 5 of the paper: |K(jω)| of the PD, H∞ and H2 force controllers at ω0 = 400 rad/s.

Reproduces "Robust control of mechanical systems: a computational design study", §5, Fig. 5
(transfer-function amplitude of the H∞, H2 and PD controllers).  Writes
``fig05_controllers.png`` and ``fig05_controllers.pdf`` into ``--out``.

Usage: python experiments/fig05_controllers.py --out DIR [--omega0 400]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from rtverify.design import design_controller  # noqa: E402
from rtverify.design._verify import freqresp_siso  # noqa: E402


def _save_atomic(fig, path):
    d = os.path.dirname(path) or "."
    fd, tmp = tempfile.mkstemp(dir=d, suffix=os.path.splitext(path)[1])
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=150)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, help="output directory")
    ap.add_argument("--omega0", type=float, default=400.0, help="design frequency (rad/s)")
    args = ap.parse_args(argv)
    if not (np.isfinite(args.omega0) and args.omega0 > 0):
        print("--omega0 must be a finite positive number", file=sys.stderr)
        return 2
    os.makedirs(args.out, exist_ok=True)
    w0 = args.omega0
    w = np.geomspace(1e-3 * w0, 1e4 * w0, 800)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    styles = {"pd": ("PD (δ = 10³ ω0)", "k-"), "hinf": ("H∞", "C0-"), "h2": ("H2 (γ = 10³)", "C3--")}
    for kind, (label, st) in styles.items():
        r = design_controller(kind, w0)
        mag = np.abs(freqresp_siso(r.controller, w))
        ax.loglog(w, mag, st, label=f"{label}, {r.dimension} states")
    ax.axvline(w0, color="0.7", lw=0.8, ls=":")
    ax.set_xlabel("ω (rad/s)")
    ax.set_ylabel("|K(jω)| (1/s²)")
    ax.set_title(f"Force controllers at ω0 = {w0:g} rad/s (paper Fig. 5)")
    ax.grid(True, which="both", lw=0.3)
    ax.legend()
    fig.tight_layout()
    for ext in ("png", "pdf"):
        _save_atomic(fig, os.path.join(args.out, f"fig05_controllers.{ext}"))
    plt.close(fig)
    return 0


if __name__ == "__main__":
    sys.exit(main())
