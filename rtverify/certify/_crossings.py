"""Float imaginary-axis crossings of the frozen normal-axis loop p(s, τ) = p0(s) + τ p1(s).

Two routes find the candidate crossings (ω, τ) behind the lag margin of :mod:`._margin`:
the polynomial route (roots of Q(u) = O0 E1 − E0 O1, u = ω²) and the state-space route (the
Kronecker-sum pencil of A0 + τ A1, polished on τ(jω)). Both are floating point; the exact
checks are in :mod:`._exact_margin`.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg as sla

from rtverify.controller import ForceController, as_force_controller

__all__ = ["controller_polynomials", "loop_polynomials"]


# ----------------------------------------------------------------------------- polynomials
def controller_polynomials(controller: ForceController) -> tuple[np.ndarray, np.ndarray]:
    """Numerator and denominator of K(s) = n_K/d_K (descending powers, float).

    Uses the SISO identity C adj(sI − A) B = det(sI − A + B C) − det(sI − A).
    """
    controller = as_force_controller(controller)
    if not isinstance(controller, ForceController):
        raise TypeError(f"`controller` must be a ForceController, got {type(controller).__name__}")
    A, B, C = controller.A, controller.B, controller.C
    if controller.order:
        den = np.real(np.poly(A))
        num = np.real(np.poly(A - np.outer(B, C))) - den
    else:
        den = np.array([1.0])
        num = np.array([0.0])
    num = np.polyadd(num, controller.D * den)
    if controller.D_dot:
        num = np.polyadd(num, controller.D_dot * np.polymul([1.0, 0.0], den))
    return np.trim_zeros(num, "f") if np.any(num) else np.array([0.0]), den


def loop_polynomials(controller: ForceController, kappa_1_s2: float, *,
                     lag_on_force_compensation: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """p0, p1 (descending, equal length) with p(s, τ) = p0(s) + τ p1(s).

    p0 = s² d_K + n_K,  p1 = (s³ + κ' s) d_K  (κ' → 0 without lag on the compensation).
    """
    controller = as_force_controller(controller)
    num, den = controller_polynomials(controller)
    p0 = np.polyadd(np.polymul([1.0, 0.0, 0.0], den), num)
    kap = float(kappa_1_s2) if lag_on_force_compensation else 0.0
    p1 = np.polymul([1.0, 0.0, kap, 0.0], den)
    m = max(p0.size, p1.size)
    return np.pad(p0, (m - p0.size, 0)), np.pad(p1, (m - p1.size, 0))


def _even_odd(c_asc):
    """E(u), O(u) (ascending in u) of p(jω) = E(ω²) + jω O(ω²) for ascending coefficients."""
    E = [c_asc[k] * (-1) ** (k // 2) for k in range(0, len(c_asc), 2)]
    O = [c_asc[k] * (-1) ** ((k - 1) // 2) for k in range(1, len(c_asc), 2)]
    return E, O


def _crossings_float(p0: np.ndarray, p1: np.ndarray) -> list[tuple[float, float]]:
    """All (τ > 0, ω > 0) imaginary-axis crossings of p0 + τ p1, in floating point."""
    roots0 = np.roots(p0)
    mags = np.abs(roots0[np.abs(roots0) > 0])
    ws = float(np.exp(np.mean(np.log(mags)))) if mags.size else 1.0
    k = np.arange(p0.size)[::-1]
    a0 = p0 * ws**k
    a1 = p1 * ws**k
    sc = np.max(np.abs(a0))
    a0, a1 = a0 / sc, a1 / sc
    E0, O0 = (np.array(v, float) for v in _even_odd(a0[::-1]))
    E1, O1 = (np.array(v, float) for v in _even_odd(a1[::-1]))
    P = np.polynomial.polynomial
    Q = P.polysub(P.polymul(O0, E1), P.polymul(E0, O1))
    Q = np.trim_zeros(Q, "b")
    out = []
    if Q.size < 2:
        return out
    dQ = P.polyder(Q)
    for r in P.polyroots(Q):
        if abs(r.imag) > 1e-7 * max(1.0, abs(r.real)) or r.real <= 0:
            continue
        u = r.real
        for _ in range(3):                      # Newton polish
            d = P.polyval(u, dQ)
            if d == 0:
                break
            u = u - P.polyval(u, Q) / d
        if u <= 0:
            continue
        e0, o0 = P.polyval(u, E0), P.polyval(u, O0)
        e1, o1 = P.polyval(u, E1), P.polyval(u, O1)
        den = e1 * e1 + u * o1 * o1
        if den == 0:
            continue
        tau_scaled = -(e0 * e1 + u * o0 * o1) / den
        if tau_scaled > 0:
            # residual check: |p0 + τ p1| small at s = jω
            s = 1j * math.sqrt(u)
            res = abs(np.polyval(a0, s) + tau_scaled * np.polyval(a1, s))
            ref = np.sum(np.abs(a0) * abs(s) ** np.arange(a0.size)[::-1]) + 1e-300
            if res <= 1e-6 * ref:
                out.append((float(tau_scaled), float(math.sqrt(u) * ws)))
    return sorted(out)


# ----------------------------------------------------------------------------- state space
def _loop_affine(controller: ForceController, kappa: float, lag: bool):
    """A0, A1 of A(θ) = A0 + θ A1 (normal axis, K_e = 1 so no 10⁶ factors appear)."""
    from rtverify.certify._linear import normal_axis_affine

    return normal_axis_affine(controller, kappa, stiffness_N_per_m=1.0,
                              lag_on_force_compensation=lag)


def _nominal_matrix(controller: ForceController) -> np.ndarray:
    """State matrix of the design loop (τ_m = 0), states ``[x_n, ẋ_n, z]``; char. poly = p0."""
    c = controller
    n = c.order
    A = np.zeros((2 + n, 2 + n))
    A[0, 1] = 1.0
    A[1, 0] = -c.D
    A[1, 1] = -c.D_dot
    if n:
        A[1, 2:] = -c.C
        A[2:, 2:] = c.A
        A[2:, 0] = c.B
    return A


def _balance(A: np.ndarray) -> np.ndarray:
    """``scipy.linalg.matrix_balance(A, permute=False)[0]`` for a finite square float matrix:
    the same LAPACK call (xGEBAL, scaling only, powers of 2), without the wrapper's
    per-call overhead (it runs ~10⁵ times in an optimiser's margin scans)."""
    A = np.asarray(A)
    if A.dtype != np.float64 or A.ndim != 2 or A.shape[0] != A.shape[1] or A.size == 0:
        return sla.matrix_balance(A, permute=False)[0]
    if not np.isfinite(A).all():
        raise ValueError("array must not contain infs or NaNs")
    B, _, _, _, info = _DGEBAL(A, scale=1, permute=0)
    if info < 0:                          # pragma: no cover - LAPACK argument error
        raise ValueError(f"xGEBAL: illegal value in argument {-info}")
    return B


_DGEBAL = sla.get_lapack_funcs("gebal", (np.zeros((1, 1)),))


def _balanced_eigvals(A: np.ndarray) -> np.ndarray:
    """Eigenvalues after a diagonal (power-of-2, exact) balancing."""
    if A.size == 0:
        return np.zeros(0, complex)
    return np.linalg.eigvals(_balance(A))


def _max_re(A0, A1, tau):
    return float(np.max(_balanced_eigvals(A0 + A1 / tau).real))


def _max_re_many(A0, A1, taus) -> tuple[np.ndarray, np.ndarray]:
    """``[_max_re(A0, A1, t) for t in taus]`` with the eigenvalue problems in one batch
    (the same LAPACK computations, so the same numbers), and a mask that is False where
    ``_max_re`` raises (non-finite matrix, no convergence; the value is then ``nan``)."""
    taus = np.asarray(taus, dtype=float)
    out = np.full(taus.size, np.nan)
    done = np.zeros(taus.size, dtype=bool)
    if taus.size == 0:
        return out, done
    mats = A0[None, :, :] + A1[None, :, :] / taus[:, None, None]
    bal, idx = [], []
    for i, M in enumerate(mats):
        try:
            bal.append(_balance(M))
            idx.append(i)
        except (ValueError, np.linalg.LinAlgError):
            continue
    if not bal:
        return out, done
    try:
        out[idx] = np.max(np.linalg.eigvals(np.stack(bal)).real, axis=1)
        done[idx] = True
    except np.linalg.LinAlgError:         # one matrix did not converge: one at a time
        for i, B in zip(idx, bal):
            try:
                out[i] = float(np.max(np.linalg.eigvals(B).real))
                done[i] = True
            except np.linalg.LinAlgError:
                pass
    return out, done


def _polish_crossing(A0, A1, tau0, iters=8):
    """Newton on Re λ(θ) for the eigenvalue nearest the positive imaginary axis.

    Returns (τ, ω) when it converges to |Re λ| ≤ 1e-10 |λ| with θ > 0, else None.
    """
    th = 1.0 / tau0
    for _ in range(iters):
        A = A0 + th * A1
        Ab, (sc, _) = sla.matrix_balance(A, permute=False, separate=True)
        w, vl, vr = sla.eig(Ab, left=True, right=True)
        mask = w.imag > 1e-12 * np.max(np.abs(w))
        if not np.any(mask):
            return None
        idx = np.flatnonzero(mask)
        k = idx[np.argmin(np.abs(w[idx].real) / np.abs(w[idx]))]
        lam = w[k]
        x, y = vr[:, k], vl[:, k]
        A1b = (A1 / sc[None, :]) * sc[:, None]          # D⁻¹ A1 D, as Ab = D⁻¹ A D
        dl = (y.conj() @ A1b @ x) / (y.conj() @ x)
        if abs(lam.real) <= 1e-13 * abs(lam):
            break
        if dl.real == 0:
            return None
        step = lam.real / dl.real
        th_new = th - step
        if not (th_new > 0 and math.isfinite(th_new)) or not 0.1 * th <= th_new <= 10 * th:
            return None
        th = th_new
        if abs(step) <= 1e-15 * th:
            break
    A = A0 + th * A1
    w = _balanced_eigvals(A)
    up = w[w.imag > 0]
    if up.size == 0:
        return None
    k = int(np.argmin(np.abs(up.real) / np.abs(up)))
    if abs(up[k].real) > 1e-9 * abs(up[k]):
        return None
    return 1.0 / th, float(up[k].imag)


def _loop_tau_of_s(controller: ForceController, kappa: float, lag: bool):
    """τ(s) = −(s² + K(s)) / (s³ + κ' s): p(s, τ) = 0 ⇔ τ = τ(s) (K from the state space)."""
    c = controller
    n = c.order
    if n:
        Ab, (sc, _) = sla.matrix_balance(c.A, permute=False, separate=True)
        Bb, Cb = c.B / sc, c.C * sc
    kap = float(kappa) if lag else 0.0

    def tau_of(s):
        K = c.D + c.D_dot * s
        if n:
            K = K + Cb @ np.linalg.solve(s * np.eye(n) - Ab, Bb)
        return -(s * s + K) / (s**3 + kap * s)
    return tau_of


def _refine_crossing(controller, kappa, lag, tau0, w0):
    """Polish a crossing (τ, ω) on Im τ(jω) = 0, a scalar root in ω (well conditioned)."""
    from scipy.optimize import brentq

    tau_of = _loop_tau_of_s(controller, kappa, lag)

    def h(w):
        t = tau_of(1j * w)
        return t.imag / abs(t)
    try:
        h0 = h(w0)
        if h0 == 0:
            return tau0, w0
        for d in (1e-9, 1e-7, 1e-5, 1e-3):
            lo, hi = w0 * (1 - d), w0 * (1 + d)
            hl, hh = h(lo), h(hi)
            if (hl < 0) != (hh < 0):
                w = brentq(h, lo, hi, xtol=1e-16 * w0, rtol=4 * np.finfo(float).eps)
                t = tau_of(1j * w).real
                if t > 0 and abs(t - tau0) <= 1e-3 * tau0:
                    return float(t), float(w)
                break
    except (np.linalg.LinAlgError, ZeroDivisionError, ValueError, FloatingPointError):
        pass
    return tau0, w0


def _crossings_ss(A0: np.ndarray, A1: np.ndarray, tau_max_search: float = 10.0,
                  _scan: bool = False):
    """Imaginary-axis crossings (τ > 0, ω > 0) of A(τ) = A0 + A1/τ from the state space.

    A root pair λ_i + λ_j = 0 of A(τ) makes the Kronecker sum τ(A0⊕A0) + (A1⊕A1) singular,
    a generalised eigenvalue problem in τ (after diagonal balancing); its real positive
    eigenvalues are the candidates (they include real pairs ±σ, which are discarded). Only if
    none survives, a scan of max Re λ on a logarithmic τ grid adds a bracket for every sign
    change (safety net for a singular pencil). Each candidate is polished by Newton's method on Re λ(θ)
    and kept only if an eigenvalue of A(τ) then lies on the imaginary axis to 1e-9.
    """
    N = A0.shape[0]
    th_ref = 400.0
    _, (sc, _) = sla.matrix_balance(np.abs(A0) + th_ref * np.abs(A1), permute=False,
                                    separate=True)
    B0 = (A0 / sc[None, :]) * sc[:, None]
    B1 = (A1 / sc[None, :]) * sc[:, None]
    I = np.eye(N)
    K0 = np.kron(B0, I) + np.kron(I, B0)
    K1 = np.kron(B1, I) + np.kron(I, B1)
    cands = []
    scanned = _scan
    if _scan:
        grid = np.logspace(-6, math.log10(tau_max_search), 80)
        f, computed = _max_re_many(A0, A1, grid)          # one batch, the same numbers
        if not computed.all():                            # raise what one at a time raises
            f = np.array([_max_re(A0, A1, t) for t in grid])
        for i in range(grid.size - 1):
            if (f[i] < 0) != (f[i + 1] < 0):
                from scipy.optimize import brentq
                try:
                    cands.append(float(brentq(lambda t: _max_re(A0, A1, t), grid[i], grid[i + 1],
                                              xtol=1e-14, rtol=1e-12)))
                except ValueError:
                    cands.append(float(math.sqrt(grid[i] * grid[i + 1])))
    try:
        ab = sla.eig(K1, -K0, right=False, homogeneous_eigvals=True)
        al, be = ab[0], ab[1]
        ok = np.abs(be) > 1e-14 * np.abs(al)
        tau = al[ok] / be[ok]
        for t in tau:
            if t.real > 0 and abs(t.imag) <= 1e-6 * abs(t) and t.real < tau_max_search:
                cands.append(float(t.real))
    except (np.linalg.LinAlgError, ValueError):
        pass
    out = []
    for t in sorted(set(cands)):
        try:
            r = _polish_crossing(A0, A1, t)
        except (np.linalg.LinAlgError, ValueError):
            r = None
        if r is not None and not any(abs(r[0] - o[0]) <= 1e-9 * o[0] and
                                     abs(r[1] - o[1]) <= 1e-7 * max(o[1], 1.0) for o in out):
            out.append(r)
    if not out and not scanned:
        return _crossings_ss(A0, A1, tau_max_search, _scan=True)
    return sorted(out)
