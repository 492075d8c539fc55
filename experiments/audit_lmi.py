"""Audit of the ``lmi`` norm routines on the seeded six-class family, against rigorous truth.

For each system of :func:`family` (random, lightly damped, multi-time-scale 1e-6…1e6,
near-unstable, high feedthrough, non-normal; orders 1–6, 1–3 inputs/outputs) the ground
truth — stability, an H∞ bracket from the Hamiltonian in Arb ball arithmetic at 170 bits,
and the H2 norm from the Kronecker Lyapunov system, both rigorous — is compared with

* ``hinf_norm_hamiltonian`` (never below the rigorous lower bound),
* ``hinf_norm(method="lmi")`` and ``h2_norm(method="lmi")`` (no false certificate, no value
  without a certificate, tightness of the certified bounds against the reported
  ``rel_gap``, every certificate re-checked with ``verify(exact=True)``),

and unstable systems (some barely, some non-normal) must be refused by every routine.

Run: ``python experiments/audit_lmi.py [--per-class 170] [--seed 2026] [--out FILE]``.
It prints the counts as JSON (written to ``--out`` too, default ``experiments/audit_lmi.json``).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import pathlib
import sys
import time
import warnings

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _load_audit():
    spec = importlib.util.spec_from_file_location("lmi_audit", ROOT / "tests" / "lmi" / "lmi_audit.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--per-class", type=int, default=170)
    ap.add_argument("--unstable", type=int, default=200)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--rtol", type=float, default=1e-7)
    ap.add_argument("--out", default=str(ROOT / "experiments" / "audit_lmi.json"))
    args = ap.parse_args(argv)
    if args.per_class < 1 or args.unstable < 0:
        print("audit_lmi: --per-class must be >= 1 and --unstable >= 0", file=sys.stderr)
        return 2
    sys.path.insert(0, str(ROOT))
    au = _load_audit()
    from lmi.norms import h2_norm, hinf_norm, hinf_norm_hamiltonian
    import control
    import numpy as np
    warnings.simplefilter("ignore")
    t0 = time.perf_counter()
    records = [au.evaluate(cls, s, rtol=args.rtol)
               for cls, _, s in au.family(args.seed, args.per_class)]
    summary = au.summarize(records, rtol=args.rtol)
    # unstable systems: every routine must refuse (ValueError), none may return a number
    uns = au.unstable_family(args.seed, args.unstable)
    refused = {"ham": 0, "hinf": 0, "h2": 0}
    finite = {"ham": 0, "hinf": 0, "h2": 0}
    truth_unstable = 0
    for s in uns:
        truth_unstable += au.stability_truth(s.A) == "unstable"
        s0 = control.ss(s.A, s.B, s.C, 0 * s.D)
        for key, f in (("ham", lambda: hinf_norm_hamiltonian(s)), ("hinf", lambda: hinf_norm(s)),
                       ("h2", lambda: h2_norm(s0, method="lmi"))):
            try:
                r = f()
            except ValueError:
                refused[key] += 1
                continue
            finite[key] += r.value is not None and bool(np.isfinite(r.value))
    summary["unstable"] = {"systems": len(uns), "truth_unstable": truth_unstable,
                           "refused": refused, "returned_a_number": finite}
    summary["seed"], summary["per_class"], summary["rtol"] = args.seed, args.per_class, args.rtol
    summary["wall_s"] = time.perf_counter() - t0
    text = json.dumps(summary, indent=1, default=float)
    print(text)
    pathlib.Path(args.out).write_text(text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
