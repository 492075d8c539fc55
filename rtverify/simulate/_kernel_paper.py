"""Compiled time-stepping kernel of the paper's evaluation model (numba, one thread per scenario).

This is the kernel of scenarios without evaluation conditions (``EvaluationConditions()``):
``_kernel.run_batch`` handles every condition and reproduces it bit for bit, but carries the
per-step work of the conditions; keeping this path separate leaves the paper's study at its
original speed.

The integration scheme (RK4 on the mechanical state, exact Hermite stepping of the
controller state) and the periodic-deviation measurement are those of ``_kernel``, whose
building blocks (dynamics, deviation ring, metric sums, recording, bounds) this kernel
calls.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from rtverify.closedloop._kernel import hybrid_signals
from rtverify.simulate._kernel import (_accelerations, _accumulate, _hermite, _in_bounds,
                                        _output, _period_deviation, _record, _store_final)

__all__ = ["run_batch_paper"]


@numba.njit(cache=True)
def _derivative(s, v, y0, y1, y2, y3, y4, y5, P, lag, inv_tau):
    tau1 = s[6] + s[8] * v
    tau2 = s[7] + s[9] * v
    f1 = y4 if lag else tau1
    f2 = y5 if lag else tau2
    rdd, phidd = _accelerations(f1, f2, s[10], s[11], y0, y1, y2, y3, P)
    if lag:
        return y2, y3, rdd, phidd, (tau1 - y4) * inv_tau, (tau2 - y5) * inv_tau
    return y2, y3, rdd, phidd, 0.0, 0.0


@numba.njit(cache=True)
def _stage(ts, Y, c, Phi, G, z, e1, de1, Cc, D, Dd, P, lag, itau, zs, kout, rate):
    """Derivative at the stage point (ts, Y); the controller state is stepped exactly over c
    with Hermite data (e1, de1) → (e, ė) at the stage point."""
    s = hybrid_signals(ts, Y[0], Y[1], Y[2], Y[3], P)
    _hermite(Phi, G, z, e1, de1, s[0], s[1], c, zs, rate)
    d = _derivative(s, _output(Cc, D, Dd, zs, s[0], s[1]), Y[0], Y[1], Y[2], Y[3], Y[4], Y[5], P, lag,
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
    d = _derivative(s1, _output(Cc, D, Dd, z, s1[0], s1[1]), y[0], y[1], y[2], y[3], y[4], y[5], P, lag,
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
            v0 = _output(Cc[i], D[i], Dd[i], z, s1[0], s1[1])
            y[4] = s1[6] + s1[8] * v0
            y[5] = s1[7] + s1[9] * v0
        lost = s1[5] <= 0.0
        acc = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        dev_i = deviation[i]
        late_i = late_dev[i:i + 1]
        rec_i = (rec_et[:, i], rec_eF[:, i], rec_x[:, i], rec_tau[:, i])
        div_t = np.nan
        k_end = n_steps
        k = 0
        while True:
            # sample at t_k = k h
            t = k * h
            _period_deviation(k, s1[0], ring, ring_n, q, qi, frac_q, n_steps, dev_i, late_i)
            if k <= n_steps:
                if rec_stride > 0 and k % rec_stride == 0:
                    vk = _output(Cc[i], D[i], Dd[i], z, s1[0], s1[1])
                    _record(k // rec_stride, s1, y, s1[6] + s1[8] * vk, s1[7] + s1[9] * vk,
                            rec_i[0], rec_i[1], rec_i[2], rec_i[3])
                if k >= n_metric0:
                    w = 0.5 if (k == n_metric0 or k == n_steps) else 1.0
                    vk = _output(Cc[i], D[i], Dd[i], z, s1[0], s1[1])
                    acc = _accumulate(acc, w, s1, s1[6] + s1[8] * vk, s1[7] + s1[9] * vk)
            if k == n_steps:
                _store_final(final[i], y, z)
                # one more period only if bounded, in contact and not settled
                if n_ext > 0 and not lost and not late_dev[i] <= settle_N:
                    k_end = n_steps + n_ext
            if k == k_end:
                break
            ok, s = _step(t, h, y, z, s1, Phi_f[i], G_f[i], Phi_h[i], G_h[i], Cc[i], D[i],
                          Dd[i], P, lag, inv_tau[i], Y, zs, k1, k2, k3, k4, Yn, zn,
                          rate_in[i])
            if ok and not _in_bounds(s, max_pos, max_force):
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
        for m in range(7):
            metrics[i, m] = acc[m]
        diverged_at[i] = div_t
        contact_lost[i] = lost
        if not math.isnan(div_t):
            _store_final(final[i], y, z)
