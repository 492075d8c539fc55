"""Compiled time-stepping kernel of the paper's evaluation model (numba, one thread per scenario).

This is the kernel of scenarios without evaluation conditions (``EvaluationConditions()``):
``_kernel.run_batch`` handles every condition and reproduces it bit for bit, but carries the
per-step work of the conditions; keeping this path separate leaves the paper's study at its
original speed.

Per scenario and step: classical RK4 on the mechanical state y = (r, φ, ṙ, φ̇, F, M)
(including the drive forces f, τ_m ḟ + f = τ; ``simulate`` chooses the step so that h/τ_m
stays inside RK4's stability region with a margin) and exact stepping of the LTI controller
state z under a cubic-Hermite input (see ``_integrator``).

The kernel also measures the deviation from the 1-periodic steady state,
D(t) = |e_F(t) − e_F(t − P)| (P the task period, e_F(t − P) interpolated linearly between
steps), as its maximum over each whole period (jP, (j+1)P] (see ``SimulationResult.classify``).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from rtverify.closedloop._kernel import hybrid_signals
from rtverify.simulate._kernel import _hermite

__all__ = ["run_batch_paper"]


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
def _output(Cc, D, Dd, z, s):
    v = D * s[0] + Dd * s[1]
    for j in range(z.shape[0]):
        v += Cc[j] * z[j]
    return v


@numba.njit(cache=True)
def _stage(ts, Y, c, Phi, G, z, e1, de1, Cc, D, Dd, P, lag, itau, zs, kout, rate):
    """Derivative at the stage point (ts, Y); the controller state is stepped exactly over c
    with Hermite data (e1, de1) → (e, ė) at the stage point."""
    s = hybrid_signals(ts, Y[0], Y[1], Y[2], Y[3], P)
    _hermite(Phi, G, z, e1, de1, s[0], s[1], c, zs, rate)
    d = _derivative(s, _output(Cc, D, Dd, zs, s), Y[0], Y[1], Y[2], Y[3], Y[4], Y[5], P, lag,
                    itau)
    for m in range(6):
        kout[m] = d[m]


@numba.njit(cache=True)
def _step(t, h, y, z, s1, Phi_f, G_f, Phi_h, G_h, Cc, D, Dd, P, lag, itau,
          Y, zs, k1, k2, k3, k4, Yn, zn, rate):
    """One RK4 step from (t, y, z) with signals s1 at t; writes (Yn, zn) and returns
    (all finite, signals at t + h)."""
    e1 = s1[0]
    de1 = s1[1]
    d = _derivative(s1, _output(Cc, D, Dd, z, s1), y[0], y[1], y[2], y[3], y[4], y[5], P, lag,
                    itau)
    for m in range(6):
        k1[m] = d[m]
    for m in range(6):
        Y[m] = y[m] + 0.5 * h * k1[m]
    _stage(t + 0.5 * h, Y, 0.5 * h, Phi_h, G_h, z, e1, de1, Cc, D, Dd, P, lag, itau, zs,
           k2, rate)
    for m in range(6):
        Y[m] = y[m] + 0.5 * h * k2[m]
    _stage(t + 0.5 * h, Y, 0.5 * h, Phi_h, G_h, z, e1, de1, Cc, D, Dd, P, lag, itau, zs,
           k3, rate)
    for m in range(6):
        Y[m] = y[m] + h * k3[m]
    _stage(t + h, Y, h, Phi_f, G_f, z, e1, de1, Cc, D, Dd, P, lag, itau, zs,
           k4, rate)
    ok = True
    for m in range(6):
        Yn[m] = y[m] + (h / 6.0) * (k1[m] + 2.0 * k2[m] + 2.0 * k3[m] + k4[m])
        if not math.isfinite(Yn[m]):
            ok = False
    s = hybrid_signals(t + h, Yn[0], Yn[1], Yn[2], Yn[3], P)
    if ok:
        _hermite(Phi_f, G_f, z, e1, de1, s[0], s[1], h, zn, rate)
        for m in range(zn.shape[0]):
            if not math.isfinite(zn[m]):
                ok = False
    return ok, s


@numba.njit(cache=True, parallel=True)
def run_batch_paper(P, n_steps, n_ext, h, n_metric0, period_steps, Phi_f, G_f, Phi_h, G_h, Cc, D, Dd,
              has_lag, inv_tau, rate_in, z_init, y_init, max_pos, max_force, settle_N, rec_stride,
              rec_et, rec_eF,
              rec_x, rec_tau, metrics, diverged_at, contact_lost, final, deviation, late_dev,
              ext_diverged):
    """Integrate every scenario of the batch; results are written into the output arrays.

    metrics[:, :] = (Σw e_t², Σw e_F², Σw |e_x|², max|e_t|, max|e_F|, Σw τ_1², Σw τ_2²) over
    the metric window.
    deviation[i, j] = max D over the period (jP, (j+1)P] (NaN where not reached / defined).
    late_dev[i] = max D over the last half period of the horizon. After n_steps, a scenario
    that is bounded, in contact and whose late_dev exceeds settle_N runs ``n_ext`` more steps (to measure one more period); ext_diverged[i] marks a
    divergence there. final, metrics and contact_lost refer to [0, n_steps·h].
    """
    N = y_init.shape[0]
    n = Cc.shape[1]
    n_per = deviation.shape[1]
    q = period_steps
    qi = int(math.floor(q + 1e-9))
    frac_q = q - qi
    if frac_q < 1e-9:
        frac_q = 0.0
    ring_n = qi + 3
    for i in numba.prange(N):
        lag = has_lag[i]
        y = y_init[i].copy()
        Y = np.empty(6)
        Yn = np.empty(6)
        z = np.zeros(n)
        zs = np.empty(n)
        zn = np.empty(n)
        ring = np.zeros(ring_n)
        k1 = np.empty(6); k2 = np.empty(6); k3 = np.empty(6); k4 = np.empty(6)
        s1 = hybrid_signals(0.0, y[0], y[1], y[2], y[3], P)
        for m in range(n):   # a rate-input realisation starts at its quasi-static state
            z[m] = z_init[i, m] * s1[0]
        if lag:  # drives at their commanded (steady) value
            v0 = _output(Cc[i], D[i], Dd[i], z, s1)
            y[4] = s1[6] + s1[8] * v0
            y[5] = s1[7] + s1[9] * v0
        lost = s1[5] <= 0.0
        acc0 = 0.0; acc1 = 0.0; acc2 = 0.0; mx0 = 0.0; mx1 = 0.0; acc3 = 0.0; acc4 = 0.0
        div_t = np.nan
        k_end = n_steps
        k = 0
        while True:
            # sample at t_k = k h
            t = k * h
            ek = s1[0]
            ring[k % ring_n] = ek
            kb = k - q                                  # t_k − P in steps
            if kb >= 0.0:
                j0 = k - qi                             # floor(kb) when frac_q == 0
                if frac_q > 0.0:
                    j0 = k - qi - 1
                    fr = 1.0 - frac_q
                    eb = (1.0 - fr) * ring[j0 % ring_n] + fr * ring[(j0 + 1) % ring_n]
                else:
                    eb = ring[j0 % ring_n]
                dv = abs(ek - eb)
                jp = int(math.ceil(k / q - 1e-9)) - 1   # period (jP, (j+1)P] of t_k
                if 1 <= jp < n_per:
                    if math.isnan(deviation[i, jp]) or dv > deviation[i, jp]:
                        deviation[i, jp] = dv
                if n_steps - 0.5 * q < k <= n_steps:      # last half period of the horizon
                    if math.isnan(late_dev[i]) or dv > late_dev[i]:
                        late_dev[i] = dv
            if k <= n_steps:
                if rec_stride > 0 and k % rec_stride == 0:
                    j = k // rec_stride
                    rec_et[j, i] = s1[2]
                    rec_eF[j, i] = s1[0]
                    rec_x[j, i, 0] = y[0] * math.cos(y[1])
                    rec_x[j, i, 1] = y[0] * math.sin(y[1])
                    vk = _output(Cc[i], D[i], Dd[i], z, s1)
                    rec_tau[j, i, 0] = s1[6] + s1[8] * vk
                    rec_tau[j, i, 1] = s1[7] + s1[9] * vk
                if k >= n_metric0:
                    w = 0.5 if (k == n_metric0 or k == n_steps) else 1.0
                    acc0 += w * s1[2] * s1[2]
                    acc1 += w * s1[0] * s1[0]
                    acc2 += w * (s1[3] * s1[3] + s1[4] * s1[4])
                    vk = _output(Cc[i], D[i], Dd[i], z, s1)
                    tk1 = s1[6] + s1[8] * vk
                    tk2 = s1[7] + s1[9] * vk
                    acc3 += w * tk1 * tk1
                    acc4 += w * tk2 * tk2
                    mx0 = max(mx0, abs(s1[2]))
                    mx1 = max(mx1, abs(s1[0]))
            if k == n_steps:
                for m in range(6):
                    final[i, m] = y[m]
                for m in range(n):
                    final[i, 6 + m] = z[m]
                # one more period only if bounded, in contact and not settled
                if n_ext > 0 and not lost and not late_dev[i] <= settle_N:
                    k_end = n_steps + n_ext
            if k == k_end:
                break
            ok, s = _step(t, h, y, z, s1, Phi_f[i], G_f[i], Phi_h[i], G_h[i], Cc[i], D[i],
                          Dd[i], P, lag, inv_tau[i], Y, zs, k1, k2, k3, k4, Yn, zn,
                          rate_in[i])
            if ok and not (math.isfinite(s[0]) and math.isfinite(s[1])
                           and math.isfinite(s[2]) and abs(s[2]) <= max_pos
                           and abs(s[0]) <= max_force):
                ok = False
            if not ok:
                if k < n_steps:
                    div_t = t + h
                else:
                    ext_diverged[i] = True
                break
            for m in range(6):
                y[m] = Yn[m]
            for m in range(n):
                z[m] = zn[m]
            s1 = s
            if k + 1 <= n_steps and s1[5] <= 0.0:
                lost = True
            k += 1
        metrics[i, 0] = acc0; metrics[i, 1] = acc1; metrics[i, 2] = acc2
        metrics[i, 3] = mx0; metrics[i, 4] = mx1; metrics[i, 5] = acc3; metrics[i, 6] = acc4
        diverged_at[i] = div_t
        contact_lost[i] = lost
        if not math.isnan(div_t):
            for m in range(6):
                final[i, m] = y[m]
            for m in range(n):
                final[i, 6 + m] = z[m]
