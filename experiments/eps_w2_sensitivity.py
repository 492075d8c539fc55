"""ε and W2: do they have "no perceptible influence" (paper §4)?

Varies ε (``eps_rel`` = ε/ω0) and W2 (``w2_rel`` = W2·ω0²) over {10⁻⁵, 10⁻⁴, 10⁻³, 10⁻²}, one
at a time around the default 10⁻⁴, for the H∞ and H2 designs, and prints the change of ρ*, of
K(jω) per frequency band (magnitude %, phase degrees) and of the RMS normal force error at
θ2 = 5 and 10 kg·m (ω0 = 400 rad/s, τ_m = 1/400 s) against the default design
(``rtverify.study._sensitivity``).

Usage: python experiments/eps_w2_sensitivity.py [--data docs/data/eps_w2_sensitivity.json]

``--data`` writes the results file of the table and verdict in docs/design.md and of the
report's claims row (``python experiments/update_docs.py`` renders the docs).
"""

from __future__ import annotations

import argparse
import time

from rtverify.report._docs import render_fragment, write_results_file
from rtverify.study._sensitivity import eps_w2_sensitivity


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default=None, metavar="FILE",
                    help="write the results file (JSON) the docs are generated from")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    res = eps_w2_sensitivity()
    res["wall_s"] = time.perf_counter() - t0
    print(render_fragment("eps-w2-table", results=res))
    print(render_fragment("eps-w2-verdict", results=res))
    if args.data:
        path = write_results_file(
            args.data, res, script="experiments/eps_w2_sensitivity.py --data "
                                   "docs/data/eps_w2_sensitivity.json",
            modules=("rtverify.study._sensitivity",))
        print(f"results file: {path}")
    print(f"wall time {res['wall_s']:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
