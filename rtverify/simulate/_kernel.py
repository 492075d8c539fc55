"""Compiled time-stepping kernel of the batched simulator (numba, one thread per scenario).

Per scenario and step: classical RK4 on the mechanical state y = (r, φ, ṙ, φ̇, F, M) and exact
stepping of the LTI controller state z under a cubic-Hermite input (see ``_integrator``).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from rtverify.closedloop._kernel import hybrid_signals

__all__ = ["run_batch"]


@numba.njit(cache=True)
def _derivative(s, v, y0, y1, y2, y3, y4, y5, P, lag, inv_tau):
    th1, th2, th3 = P[0], P[1], P[2]
    tau1 = s[6] + s[8] * v
    tau2 = s[7] + s[9] * v
    f1 = y4 if lag else tau1
    f2 = y5 if lag else tau2
    r = y0
    c = math.cos(y1)
    sn = math.sin(y1)
    Fe1, Fe2 = s[10], s[11]
    hc = th1 * r - th2
    h22 = th1 * r * r - 2.0 * th2 * r + th3
    rdd = (f1 + c * Fe1 + sn * Fe2 + hc * y3 * y3) / th1
    phidd = (f2 + r * (c * Fe2 - sn * Fe1) - 2.0 * hc * y2 * y3) / h22
    if lag:
        return y2, y3, rdd, phidd, (tau1 - y4) * inv_tau, (tau2 - y5) * inv_tau
    return y2, y3, rdd, phidd, 0.0, 0.0


@numba.njit(cache=True)
def _hermite(Phi, G, z, e0, de0, e1, de1, T, out):
    slope = (e1 - e0) / T
    c2 = 2.0 * (3.0 * slope - 2.0 * de0 - de1) / T
    c3 = 6.0 * (de0 + de1 - 2.0 * slope) / (T * T)
    n = z.shape[0]
    for i in range(n):
        acc = G[0, i] * e0 + G[1, i] * de0 + G[2, i] * c2 + G[3, i] * c3
        for j in range(n):
            acc += Phi[i, j] * z[j]
        out[i] = acc


@numba.njit(cache=True)
def _output(Cc, D, Dd, z, s):
    v = D * s[0] + Dd * s[1]
    for j in range(z.shape[0]):
        v += Cc[j] * z[j]
    return v


@numba.njit(cache=True)
def _stage(ts, y, kprev, c, Phi, G, z, e1, de1, Cc, D, Dd, P, lag, itau, Y, zs, kout):
    """One RK4 stage at time ts from y + c·kprev; the controller state is stepped exactly
    over c with Hermite data (e1, de1) → (e, ė) at the stage point."""
    for m in range(6):
        Y[m] = y[m] + c * kprev[m]
    s = hybrid_signals(ts, Y[0], Y[1], Y[2], Y[3], P)
    _hermite(Phi, G, z, e1, de1, s[0], s[1], c, zs)
    d = _derivative(s, _output(Cc, D, Dd, zs, s), Y[0], Y[1], Y[2], Y[3], Y[4], Y[5],
                    P, lag, itau)
    for m in range(6):
        kout[m] = d[m]


@numba.njit(cache=True, parallel=True)
def run_batch(P, n_steps, h, n_metric0, Phi_f, G_f, Phi_h, G_h, Cc, D, Dd, has_lag, inv_tau,
              y_init, max_pos, max_force, rec_stride, rec_et, rec_eF, rec_x,
              metrics, diverged_at, contact_lost, final):
    """Integrate every scenario of the batch; results are written into the output arrays.

    metrics[:, :] = (Σw e_t², Σw e_F², Σw |e_x|², max|e_t|, max|e_F|) over the metric window.
    """
    N = y_init.shape[0]
    n = Cc.shape[1]
    for i in numba.prange(N):
        lag = has_lag[i]
        itau = inv_tau[i]
        y = y_init[i].copy()
        Y = np.empty(6)
        z = np.zeros(n)
        zs = np.empty(n)
        zn = np.empty(n)
        k1 = np.empty(6); k2 = np.empty(6); k3 = np.empty(6); k4 = np.empty(6)
        s1 = hybrid_signals(0.0, y[0], y[1], y[2], y[3], P)
        if lag:  # drives at their commanded (steady) value
            v0 = _output(Cc[i], D[i], Dd[i], z, s1)
            y[4] = s1[6] + s1[8] * v0
            y[5] = s1[7] + s1[9] * v0
        lost = s1[5] <= 0.0
        acc0 = 0.0; acc1 = 0.0; acc2 = 0.0; mx0 = 0.0; mx1 = 0.0
        div_t = np.nan
        for k in range(n_steps + 1):
            # sample at t_k = k h
            if rec_stride > 0 and k % rec_stride == 0:
                j = k // rec_stride
                rec_et[j, i] = s1[2]
                rec_eF[j, i] = s1[0]
                rec_x[j, i, 0] = y[0] * math.cos(y[1])
                rec_x[j, i, 1] = y[0] * math.sin(y[1])
            if k >= n_metric0:
                w = 0.5 if (k == n_metric0 or k == n_steps) else 1.0
                acc0 += w * s1[2] * s1[2]
                acc1 += w * s1[0] * s1[0]
                acc2 += w * (s1[3] * s1[3] + s1[4] * s1[4])
                mx0 = max(mx0, abs(s1[2]))
                mx1 = max(mx1, abs(s1[0]))
            if k == n_steps:
                break
            t = k * h
            e1 = s1[0]
            de1 = s1[1]
            d = _derivative(s1, _output(Cc[i], D[i], Dd[i], z, s1), y[0], y[1], y[2], y[3],
                            y[4], y[5], P, lag, itau)
            for m in range(6):
                k1[m] = d[m]
            _stage(t + 0.5 * h, y, k1, 0.5 * h, Phi_h[i], G_h[i], z, e1, de1, Cc[i], D[i], Dd[i],
                   P, lag, itau, Y, zs, k2)
            _stage(t + 0.5 * h, y, k2, 0.5 * h, Phi_h[i], G_h[i], z, e1, de1, Cc[i], D[i], Dd[i],
                   P, lag, itau, Y, zs, k3)
            _stage(t + h, y, k3, h, Phi_f[i], G_f[i], z, e1, de1, Cc[i], D[i], Dd[i],
                   P, lag, itau, Y, zs, k4)
            ok = True
            for m in range(6):
                Y[m] = y[m] + (h / 6.0) * (k1[m] + 2.0 * k2[m] + 2.0 * k3[m] + k4[m])
                if not math.isfinite(Y[m]):
                    ok = False
            if ok:
                s = hybrid_signals(t + h, Y[0], Y[1], Y[2], Y[3], P)
                _hermite(Phi_f[i], G_f[i], z, e1, de1, s[0], s[1], h, zn)
                for m in range(n):
                    if not math.isfinite(zn[m]):
                        ok = False
                if not (math.isfinite(s[0]) and math.isfinite(s[1]) and math.isfinite(s[2])
                        and abs(s[2]) <= max_pos and abs(s[0]) <= max_force):
                    ok = False
            if not ok:
                div_t = t + h
                break
            for m in range(6):
                y[m] = Y[m]
            for m in range(n):
                z[m] = zn[m]
            s1 = s
            if s1[5] <= 0.0:
                lost = True
        metrics[i, 0] = acc0; metrics[i, 1] = acc1; metrics[i, 2] = acc2
        metrics[i, 3] = mx0; metrics[i, 4] = mx1
        diverged_at[i] = div_t
        contact_lost[i] = lost
        for m in range(6):
            final[i, m] = y[m]
        for m in range(n):
            final[i, 6 + m] = z[m]
