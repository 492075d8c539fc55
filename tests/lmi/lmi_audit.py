"""The audit family of random systems and its high-precision ground truth.

Six seeded classes of stable continuous-time systems (orders 1–6, 1–3 inputs and outputs):

* ``random``          — moderately conditioned random systems;
* ``lightly_damped``  — complex pole pairs with damping ratio 1e-4 … 1e-2;
* ``multi_scale``     — pole magnitudes spread over 1e-6 … 1e6 rad/s;
* ``near_unstable``   — least stable pole at Re = -1e-9 … -1e-5 (relative to ||A||);
* ``feedthrough``     — ||D|| 10 … 10⁴ times the dynamic gain;
* ``non_normal``      — similarity transforms with condition number 1e2 … 1e6.

The ground truth is computed from the float64 matrices as stored (every float is an exact
dyadic rational) in Arb ball arithmetic (python-flint) at 170 bits (about 51 significant
digits), so every bound it returns is rigorous:

* stability: all eigenvalue enclosures of ``A`` in the open left half-plane;
* H∞: a lower bound ``σ̄(G(jω))`` at frequencies found by a float search, and an upper bound
  ``γ`` for which the Hamiltonian ``H(γ)`` has provably no eigenvalue on the imaginary axis
  (for ``γ > σ̄(D)`` and stable ``A``, ``jω ∈ spec H(γ)`` iff ``γ`` is a singular value of
  ``G(jω)``; Boyd, Balakrishnan & Kabamba, Math. Control Signals Systems 2, 1989), refined
  by the Bruinsma–Steinbuch iteration in ball arithmetic;
* H2: ``tr(C W Cᵀ)`` with ``A W + W Aᵀ + B Bᵀ = 0`` solved as a Kronecker linear system.
"""

from __future__ import annotations

import math

import control
import numpy as np

CLASSES = ("random", "lightly_damped", "multi_scale", "near_unstable", "feedthrough",
           "non_normal")
PREC_BITS = 170
#: Largest order and largest number of inputs and of outputs of a family member.
MAX_ORDER, MAX_IO = 6, 3
#: log10 ranges of each class's defining quantity (drawn uniformly in the exponent):
#: damping ratio, pole magnitude (rad/s), least stable pole's distance to the axis relative
#: to ||A||, ||D|| over the dynamic gain, condition number of the similarity.
CLASS_LOG10_RANGES = {"lightly_damped": (-4, -2), "multi_scale": (-6, 6),
                      "near_unstable": (-9, -5), "feedthrough": (1, 4), "non_normal": (2, 6)}


# --------------------------------------------------------------------------- the family
def _dims(rng):
    return (int(rng.integers(1, MAX_ORDER + 1)), int(rng.integers(1, MAX_IO + 1)),
            int(rng.integers(1, MAX_IO + 1)))


def _schur_stable(rng, n, spread=3.0, margin=0.1):
    lam = -(margin + spread * rng.random(n))
    A = np.diag(lam)
    for i in range(0, n - 1, 2):
        if rng.random() < 0.5:
            w = spread * rng.random()
            A[i, i + 1], A[i + 1, i] = w, -w
    return A + np.triu(rng.normal(scale=0.5, size=(n, n)), 1)


def _rotate(rng, A):
    n = A.shape[0]
    Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    return Q @ A @ Q.T


def make_system(cls, rng):
    """One random system of class ``cls`` (a :class:`control.StateSpace`)."""
    n, m, p = _dims(rng)
    D = rng.normal(scale=0.5, size=(p, m))
    if cls == "random":
        A = _rotate(rng, _schur_stable(rng, n))
    elif cls == "lightly_damped":
        k = max(1, n // 2)
        blocks = []
        for _ in range(k):
            z = 10 ** rng.uniform(*CLASS_LOG10_RANGES["lightly_damped"])
            w = 10 ** rng.uniform(-1, 1)
            wd = w * math.sqrt(1 - z * z)
            blocks.append(np.array([[-z * w, wd], [-wd, -z * w]]))
        if n % 2 and n > 1:
            blocks.append(np.array([[-rng.uniform(0.1, 3)]]))
        if n == 1:
            blocks = [np.array([[-10 ** rng.uniform(*CLASS_LOG10_RANGES["lightly_damped"])]])]
        A = _rotate(rng, np.block([[blocks[i] if i == j else np.zeros((blocks[i].shape[0],
                                   blocks[j].shape[0])) for j in range(len(blocks))]
                                   for i in range(len(blocks))]))
        n = A.shape[0]
    elif cls == "multi_scale":
        mag = 10 ** rng.uniform(*CLASS_LOG10_RANGES["multi_scale"], size=n)
        A = np.diag(-mag)
        for i in range(n):
            for j in range(i + 1, n):
                A[i, j] = 0.3 * rng.normal() * math.sqrt(mag[i] * mag[j])
        P = rng.permutation(n)
        A = A[np.ix_(P, P)]
    elif cls == "near_unstable":
        A = _rotate(rng, _schur_stable(rng, n))
        ev = np.linalg.eigvals(A)
        A = A - (ev.real.max() + 10 ** rng.uniform(*CLASS_LOG10_RANGES["near_unstable"])
                 * np.linalg.norm(A, 2)) * np.eye(n)
    elif cls == "feedthrough":
        A = _rotate(rng, _schur_stable(rng, n))
        D = D * 10 ** rng.uniform(*CLASS_LOG10_RANGES["feedthrough"]) / max(np.linalg.norm(D, 2),
                                                                             1e-3)
    elif cls == "non_normal":
        A0 = _schur_stable(rng, n)
        U, _ = np.linalg.qr(rng.normal(size=(n, n)))
        V, _ = np.linalg.qr(rng.normal(size=(n, n)))
        s = np.logspace(0, rng.uniform(*CLASS_LOG10_RANGES["non_normal"]), n)
        T = U @ np.diag(s) @ V.T
        Ti = V @ np.diag(1 / s) @ U.T
        B0, C0 = rng.normal(size=(n, m)), rng.normal(size=(p, n))
        return control.ss(T @ A0 @ Ti, T @ B0, C0 @ Ti, D)
    else:
        raise ValueError(f"unknown class {cls!r}")
    B = rng.normal(size=(n, m))
    C = rng.normal(size=(p, n))
    return control.ss(A, B, C, D)


def family(seed, per_class, classes=CLASSES):
    """``[(class, index, system)]``: ``per_class`` systems of each class, seeded."""
    out = []
    for ci, cls in enumerate(classes):
        rng = np.random.default_rng([seed, ci])
        for k in range(per_class):
            out.append((cls, k, make_system(cls, rng)))
    return out


def unstable_family(seed, count):
    """Unstable systems, some barely (Re λ = +1e-9 … +1e-5 ·||A||) and non-normal."""
    rng = np.random.default_rng([seed, 99])
    out = []
    for k in range(count):
        n, m, p = _dims(rng)
        A = _rotate(rng, _schur_stable(rng, n))
        ev = np.linalg.eigvals(A)
        A = A + (-ev.real.max() + 10 ** rng.uniform(-9, -1) * np.linalg.norm(A, 2)) * np.eye(n)
        if k % 2:
            s = np.logspace(0, rng.uniform(1, 4), n)
            U, _ = np.linalg.qr(rng.normal(size=(n, n)))
            A = (U * s) @ A @ (U / s).T
        out.append(control.ss(A, rng.normal(size=(n, m)), rng.normal(size=(p, n)),
                              rng.normal(scale=0.5, size=(p, m))))
    return out


# --------------------------------------------------------------------------- ground truth
def _flint():
    import flint
    flint.ctx.prec = PREC_BITS
    return flint


def _mats(sys):
    return tuple(np.asarray(M, dtype=float) for M in (sys.A, sys.B, sys.C, sys.D))


def stability_truth(A):
    """``"stable"``, ``"unstable"`` or ``"unknown"`` (eigenvalue enclosures of ``A``)."""
    flint = _flint()
    A = np.asarray(A, dtype=float)
    if A.size == 0:
        return "stable"
    try:
        ev = flint.acb_mat(A.tolist()).eig()
    except (ValueError, ArithmeticError):
        return "unknown"
    if all(e.real < 0 for e in ev):
        return "stable"
    if any(e.real > 0 for e in ev):
        return "unstable"
    return "unknown"


def _sigma_lower(flint, A, B, C, D, w):
    """A rigorous lower bound on ``σ̄(G(jω))`` (float, rounded down)."""
    n = A.shape[0]
    Aa = flint.acb_mat(A.tolist())
    M = flint.acb_mat(n, n)
    for i in range(n):
        for j in range(n):
            M[i, j] = (flint.acb(0, w) if i == j else 0) - Aa[i, j]
    G = flint.acb_mat(C.tolist()) * M.solve(flint.acb_mat(B.tolist())) + flint.acb_mat(D.tolist())
    p, m = G.nrows(), G.ncols()
    if p <= m:
        H = G * G.conjugate().transpose()
    else:
        H = G.conjugate().transpose() * G
    k = H.nrows()
    if k == 1:
        lo = H[0, 0].real.lower()
    else:
        # σ̄² = λ_max(H) >= the Rayleigh quotient vᴴHv / vᴴv of any v; v is the float64
        # top eigenvector of the midpoint matrix, so the bound is tight to second order
        Hm = np.array([[complex(float(H[i, j].real.mid()), float(H[i, j].imag.mid()))
                        for j in range(k)] for i in range(k)])
        vec = np.linalg.eigh(0.5 * (Hm + Hm.conj().T))[1][:, -1]
        v = flint.acb_mat([[flint.acb(float(x.real), float(x.imag))] for x in vec])
        vh = v.conjugate().transpose()
        lo = ((vh * H * v)[0, 0].real / (vh * v)[0, 0].real).lower()
    lo = float(lo)
    return math.sqrt(lo) * (1 - 1e-15) if lo > 0 else 0.0


def _float_sigma(A, B, C, D, ws):
    n = A.shape[0]
    out = np.empty(len(ws))
    for k, w in enumerate(ws):
        try:
            G = C @ np.linalg.solve(1j * w * np.eye(n) - A, B) + D
            out[k] = np.linalg.svd(G, compute_uv=False)[0]
        except np.linalg.LinAlgError:
            out[k] = np.inf
    return out


def _peak_candidates(A, B, C, D, extra=()):
    """Frequencies near local maxima of the float gain (grid + golden-section refinement)."""
    lam = np.linalg.eigvals(A)
    mags = np.abs(lam[np.abs(lam) > 0])
    lo = max(mags.min() if mags.size else 1.0, 1e-300) / 100
    hi = (mags.max() if mags.size else 1.0) * 100
    grid = np.concatenate([[0.0], np.logspace(np.log10(lo), np.log10(hi), 400),
                           np.abs(lam.imag), mags, np.asarray(extra, dtype=float)])
    grid = np.unique(grid[np.isfinite(grid) & (grid >= 0)])
    s = _float_sigma(A, B, C, D, grid)
    order = np.argsort(-s)[:6]
    cands = [float(grid[i]) for i in order]
    for i in order:
        a = grid[max(i - 1, 0)]
        b = grid[min(i + 1, len(grid) - 1)]
        g = (math.sqrt(5) - 1) / 2
        x1, x2 = b - g * (b - a), a + g * (b - a)
        f1, f2 = _float_sigma(A, B, C, D, [x1, x2])
        for _ in range(80):
            if f1 > f2:
                b, x2, f2 = x2, x1, f1
                x1 = b - g * (b - a)
                f1 = _float_sigma(A, B, C, D, [x1])[0]
            else:
                a, x1, f1 = x1, x2, f2
                x2 = a + g * (b - a)
                f2 = _float_sigma(A, B, C, D, [x2])[0]
        cands.append(float(0.5 * (a + b)))
    return cands


def _hamiltonian_imag(flint, A, B, C, D, gamma):
    """Imaginary parts (≥ 0) of the eigenvalues of ``H(γ)`` whose enclosure meets the
    imaginary axis; ``None`` if the enclosures could not be isolated."""
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    g = flint.arb(gamma)
    A_, B_, C_, D_ = (flint.arb_mat(M.tolist()) for M in (A, B, C, D))
    K = flint.arb_mat(p + m, p + m)
    for i in range(p):
        K[i, i] = g
    for i in range(m):
        K[p + i, p + i] = g
    for i in range(p):
        for j in range(m):
            K[i, p + j] = -D_[i, j]
            K[p + j, i] = -D_[i, j]
    Lm = flint.arb_mat(2 * n, p + m)
    Rt = flint.arb_mat(p + m, 2 * n)
    Z = flint.arb_mat(2 * n, 2 * n)
    for i in range(n):
        for j in range(n):
            Z[i, j] = A_[i, j]
            Z[n + i, n + j] = -A_[j, i]
    for i in range(n):
        for j in range(m):
            Lm[i, p + j] = B_[i, j]
            Rt[p + j, n + i] = B_[i, j]
        for j in range(p):
            Lm[n + i, j] = -C_[j, i]
            Rt[j, i] = C_[j, i]
    H = Z + Lm * K.solve(Rt)
    try:
        ev = flint.acb_mat(H).eig()
    except (ValueError, ArithmeticError):
        # clustered eigenvalues: isolate them at a higher working precision
        try:
            flint.ctx.prec = 4 * PREC_BITS
            ev = flint.acb_mat(H).eig()
        except (ValueError, ArithmeticError):
            return None
        finally:
            flint.ctx.prec = PREC_BITS
    return sorted(abs(float(e.imag.mid())) for e in ev if e.real.contains(0))


def hinf_truth(sys, extra_frequencies=()):
    """Rigorous bracket ``(lower, upper)`` of ``||G||∞`` (floats), or ``None``.

    Requires ``A`` provably stable.  ``extra_frequencies`` (rad/s) are tried for the lower
    bound in addition to a float search.
    """
    flint = _flint()
    A, B, C, D = _mats(sys)
    n = A.shape[0]
    sD = float(np.linalg.svd(D, compute_uv=False)[0]) if D.size else 0.0
    if n == 0 or not np.any(B) or not np.any(C):
        return (sD * (1 - 1e-15), sD * (1 + 1e-15))
    ws = _peak_candidates(A, B, C, D, extra_frequencies)
    lower = 0.0
    for w in ws:
        lower = max(lower, _sigma_lower(flint, A, B, C, D, w))
    # σ̄(D) is the limit ω → ∞; a lower bound too (rounded down)
    lower = max(lower, sD * (1 - 1e-14))
    rel = 1e-12
    for _ in range(40):
        if lower == 0.0:
            return None
        gamma = lower * (1 + rel)
        if gamma <= sD * (1 + 1e-13):
            gamma = sD * (1 + 1e-12)
        im = _hamiltonian_imag(flint, A, B, C, D, gamma)
        if im is None:
            rel *= 100
            if rel > 1e-4:
                return None
            continue
        if not im:
            return (lower, gamma * (1 + 1e-15))
        mids = list(im) + [0.5 * (im[i] + im[i + 1]) for i in range(len(im) - 1)]
        new = max(_sigma_lower(flint, A, B, C, D, w) for w in mids)
        if new > lower * (1 + 1e-14):
            lower = new
        else:
            rel *= 10
            if rel > 1e-4:
                return None
    return None


def h2_truth(sys):
    """Rigorous bracket ``(lower, upper)`` of ``||G||₂`` for ``D = 0`` (floats), or ``None``."""
    flint = _flint()
    A, B, C, _ = _mats(sys)
    n = A.shape[0]
    if n == 0:
        return (0.0, 0.0)
    A_ = flint.arb_mat(A.tolist())
    K = flint.arb_mat(n * n, n * n)
    # vec(A W + W Aᵀ) = (I ⊗ A + A ⊗ I) vec(W), column-major vec
    for i in range(n):
        for j in range(n):
            r = i + n * j
            for k in range(n):
                K[r, k + n * j] += A_[i, k]
                K[r, i + n * k] += A_[j, k]
    BB = flint.arb_mat(B.tolist()) * flint.arb_mat(B.T.tolist())
    rhs = flint.arb_mat(n * n, 1)
    for i in range(n):
        for j in range(n):
            rhs[i + n * j, 0] = -BB[i, j]
    try:
        w = K.solve(rhs)
    except (ValueError, ZeroDivisionError, ArithmeticError):
        return None
    W = flint.arb_mat(n, n)
    for i in range(n):
        for j in range(n):
            W[i, j] = w[i + n * j, 0]
    T = flint.arb_mat(C.tolist()) * W * flint.arb_mat(C.T.tolist())
    tr = sum((T[i, i] for i in range(T.nrows())), flint.arb(0))
    lo, hi = float(tr.lower()), float(tr.upper())
    return (math.sqrt(max(lo, 0.0)) * (1 - 1e-15), math.sqrt(max(hi, 0.0)) * (1 + 1e-15))


# --------------------------------------------------------------------------- one audit record
def evaluate(cls, sys, *, rtol=1e-7, lmi=True, exact=True):
    """Run the library on ``sys`` and compare with the ground truth; a flat record (dict).

    Keys: ``cls``, ``n``, ``truth`` (stability), ``hinf_lo``/``hinf_hi`` and
    ``h2_lo``/``h2_hi`` (rigorous brackets or ``None``); for each routine ``ham``,
    ``hinf``, ``h2``: ``*_status`` (or ``"refused"`` for a ValueError), ``*_value``,
    ``*_estimate``, ``*_rel_gap``, and for the LMI routines ``*_exact`` (exact re-check).
    """
    from lmi.norms import h2_norm, hinf_norm, hinf_norm_hamiltonian
    A, B, C, D = _mats(sys)
    rec = {"cls": cls, "n": int(A.shape[0]), "truth": stability_truth(A)}
    sys0 = control.ss(A, B, C, np.zeros_like(D))
    hb = hinf_truth(sys) if rec["truth"] == "stable" else None
    h2b = h2_truth(sys0) if rec["truth"] == "stable" else None
    rec["hinf_lo"], rec["hinf_hi"] = (hb if hb else (None, None))
    rec["h2_lo"], rec["h2_hi"] = (h2b if h2b else (None, None))
    calls = [("ham", lambda: hinf_norm_hamiltonian(sys))]
    if lmi:
        calls += [("hinf", lambda: hinf_norm(sys, rtol=rtol)),
                  ("h2", lambda: h2_norm(sys0, method="lmi", rtol=rtol))]
    for key, f in calls:
        try:
            r = f()
        except ValueError as err:
            rec[f"{key}_status"] = "refused"
            rec[f"{key}_message"] = str(err)
            continue
        rec[f"{key}_status"] = r.status
        rec[f"{key}_value"] = r.value
        rec[f"{key}_estimate"] = r.estimate
        rec[f"{key}_rel_gap"] = r.rel_gap
        if key != "ham" and r.status == "certified" and exact:
            rec[f"{key}_exact"] = bool(r.certificate.verify(exact=True))
    return rec


def summarize(records, *, rtol=1e-7):
    """Counts over audit records: false certificates, refusals, tightness, exact re-checks."""
    out = {"systems": len(records), "by_class": {}}
    for cls in sorted({r["cls"] for r in records}):
        out["by_class"][cls] = sum(r["cls"] == cls for r in records)
    out["truth_unknown"] = sum(r["truth"] != "stable" for r in records)
    out["hinf_bracket_missing"] = sum(r["truth"] == "stable" and r["hinf_lo"] is None
                                      for r in records)
    for key, lo, hi in (("hinf", "hinf_lo", "hinf_hi"), ("h2", "h2_lo", "h2_hi")):
        rs = [r for r in records if f"{key}_status" in r]
        if not rs:
            continue
        st = {}
        for r in rs:
            st[r[f"{key}_status"]] = st.get(r[f"{key}_status"], 0) + 1
        cert = [r for r in rs if r[f"{key}_status"] == "certified" and r[lo] is not None]
        false = [r for r in cert if r[f"{key}_value"] < r[lo]]
        tight = np.array([r[f"{key}_value"] / r[hi] - 1 for r in cert]) if cert else np.zeros(0)
        # reported tightness must not understate the true one (beyond estimate rounding)
        under = [r for r in cert
                 if r[f"{key}_value"] / r[hi] - 1 > r[f"{key}_rel_gap"] + 1e-6]
        per_class = {}
        for r in rs:
            d = per_class.setdefault(r["cls"], {})
            d[r[f"{key}_status"]] = d.get(r[f"{key}_status"], 0) + 1
        out[key] = {
            "status": st,
            "status_by_class": per_class,
            "false_certificates": len(false),
            "uncertified_with_value": sum(r[f"{key}_status"] != "certified"
                                          and r.get(f"{key}_value") is not None for r in rs),
            "exact_recheck_failed": sum(r.get(f"{key}_exact") is False for r in cert),
            "rel_gap_understated": len(under),
            "tightness_quantiles": ({q: float(np.quantile(tight, q))
                                     for q in (0.5, 0.9, 0.99, 1.0)} if tight.size else {}),
            "within_10_rtol": int(np.sum(tight <= 10 * rtol)),
            "within_1e-3": int(np.sum(tight <= 1e-3)),
        }
    hs = [r for r in records if r.get("ham_status") == "computed" and r["hinf_lo"] is not None]
    below = [r for r in hs if r["ham_value"] < r["hinf_lo"] * (1 - 1e-9)]
    rel = np.array([abs(r["ham_value"] / r["hinf_lo"] - 1) for r in hs]) if hs else np.zeros(0)
    out["ham"] = {
        "status": {s: sum(r.get("ham_status") == s for r in records)
                   for s in sorted({r.get("ham_status") for r in records})},
        "below_rigorous_lower_bound": len(below),
        "rel_error_quantiles": ({q: float(np.quantile(rel, q)) for q in (0.5, 0.9, 0.99, 1.0)}
                                if rel.size else {}),
    }
    return out
