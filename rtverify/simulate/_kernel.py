"""Compiled time-stepping kernel of the batched simulator (numba, one thread per scenario).

Per scenario and step: classical RK4 on the mechanical state y = (r, φ, ṙ, φ̇, F, M)
(including the drive forces f, τ_m ḟ + f = τ; ``simulate`` chooses the step so that h/τ_m
stays inside RK4's stability region with a margin) and exact stepping of the LTI controller
state z under a cubic-Hermite input (see ``_integrator``).

The kernel also measures the deviation from the 1-periodic steady state,
D(t) = |e_F(t) − e_F(t − P)| (P the task period, e_F(t − P) interpolated linearly between
steps), as its maximum over each whole period (jP, (j+1)P] (see ``SimulationResult.classify``).

Evaluation conditions (``rtverify.model.EvaluationConditions``), per scenario:

* mode 0: continuous controller (Hermite stepping); mode 1: the force controller is a
  discrete system updated every ``m_s`` steps (sample instants t_j = j m_s h), its output
  held, applied ``delay`` samples later; mode 2: the whole commanded τ is computed at the
  sample instants and held (same delay);
* sensor noise: the sensor reads F_e + w, w = noise[i, k // m_n] held over m_n steps (the
  steps are aligned to the noise instants, so w is constant over every step); for a
  rate-input realisation the state jumps by A⁻¹B Δe at a noise jump (w = z + A⁻¹B e with z
  continuous);
* drive limits: the commanded τ is clipped to [−L, L] per drive (``limited``);
* the true contact stiffness is in the per-scenario parameter row P[i, 13].

A noisy scenario is integrated twice in its thread: first without noise (its *twin*, which
supplies the growth test and the noise-free drive command τ_ref on the step grid), then with
noise, accumulating Σ w (τ − τ_ref)² for the noise-induced RMS drive command.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from rtverify.closedloop._kernel import hybrid_signals, measured_signals

__all__ = ["run_batch"]

#: Largest number of floats held at once for the commands of shared noise-free twins
#: (32 MB).
_TWIN_BLOCK_VALUES = 4_000_000


@numba.njit(cache=True)
def _clip(x, L):
    if x > L:
        return L
    if x < -L:
        return -L
    return x


@numba.njit(cache=True)
def _accelerations(f1, f2, Fe1, Fe2, y0, y1, y2, y3, P):
    """(r̈, φ̈) of the RT robot under the drive forces (f1, f2) and the contact force
    (Fe1, Fe2) in the world frame, at r = y0, φ = y1, ṙ = y2, φ̇ = y3."""
    th1, th2, th3 = P[0], P[1], P[2]
    r = y0
    c = math.cos(y1)
    sn = math.sin(y1)
    hc = th1 * r - th2
    h22 = th1 * r * r - 2.0 * th2 * r + th3
    rdd = (f1 + c * Fe1 + sn * Fe2 + hc * y3 * y3) / th1
    phidd = (f2 + r * (c * Fe2 - sn * Fe1) - 2.0 * hc * y2 * y3) / h22
    return rdd, phidd


@numba.njit(cache=True)
def _derivative(tau1, tau2, Fe1, Fe2, y0, y1, y2, y3, y4, y5, P, lag, inv_tau):
    f1 = y4 if lag else tau1
    f2 = y5 if lag else tau2
    rdd, phidd = _accelerations(f1, f2, Fe1, Fe2, y0, y1, y2, y3, P)
    if lag:
        return y2, y3, rdd, phidd, (tau1 - y4) * inv_tau, (tau2 - y5) * inv_tau
    return y2, y3, rdd, phidd, 0.0, 0.0


@numba.njit(cache=True)
def _hermite(Phi, G, z, e0, de0, e1, de1, T, out, rate):
    """Exact step of ż = A z + B u over T, u = e (rate False) or u = ė (rate True), e the
    cubic Hermite polynomial through (e0, de0) at 0 and (e1, de1) at T."""
    slope = (e1 - e0) / T
    c2 = 2.0 * (3.0 * slope - 2.0 * de0 - de1) / T
    c3 = 6.0 * (de0 + de1 - 2.0 * slope) / (T * T)
    n = z.shape[0]
    for i in range(n):
        if rate:   # ė(s) = de0 + c2 s + c3 s²/2
            acc = G[0, i] * de0 + G[1, i] * c2 + G[2, i] * c3
        else:      # e(s) = e0 + de0 s + c2 s²/2 + c3 s³/6
            acc = G[0, i] * e0 + G[1, i] * de0 + G[2, i] * c2 + G[3, i] * c3
        for j in range(n):
            acc += Phi[i, j] * z[j]
        out[i] = acc


@numba.njit(cache=True)
def _output(Cc, D, Dd, z, e, de):
    v = D * e + Dd * de
    for j in range(z.shape[0]):
        v += Cc[j] * z[j]
    return v


@numba.njit(cache=True)
def _period_deviation(k, ek, ring, ring_n, q, qi, frac_q, n_steps, deviation, late_dev):
    """Push e_F(t_k) = ek into the ring of the last period and update the deviation
    D(t_k) = |e_F(t_k) − e_F(t_k − P)|: its maximum per whole period (jP, (j+1)P] in
    ``deviation`` and over the last half period of the horizon in ``late_dev[0]``."""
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
        if 1 <= jp < deviation.shape[0]:
            if math.isnan(deviation[jp]) or dv > deviation[jp]:
                deviation[jp] = dv
        if n_steps - 0.5 * q < k <= n_steps:      # last half period of the horizon
            if math.isnan(late_dev[0]) or dv > late_dev[0]:
                late_dev[0] = dv


@numba.njit(cache=True)
def _accumulate(acc, w, s1, tau1, tau2):
    """The metric sums acc = (Σw e_t², Σw e_F², Σw |e_x|², max|e_t|, max|e_F|, Σw τ_1²,
    Σw τ_2²) with one trapezoid-weighted sample added (a tuple, kept in registers)."""
    return (acc[0] + w * s1[2] * s1[2], acc[1] + w * s1[0] * s1[0],
            acc[2] + w * (s1[3] * s1[3] + s1[4] * s1[4]),
            max(acc[3], abs(s1[2])), max(acc[4], abs(s1[0])),
            acc[5] + w * tau1 * tau1, acc[6] + w * tau2 * tau2)


@numba.njit(cache=True)
def _record(j, s1, y, tau1, tau2, rec_et, rec_eF, rec_x, rec_tau):
    """Store the recorded sample j: e_t, e_F, the tool position and the drive command."""
    rec_et[j] = s1[2]
    rec_eF[j] = s1[0]
    rec_x[j, 0] = y[0] * math.cos(y[1])
    rec_x[j, 1] = y[0] * math.sin(y[1])
    rec_tau[j, 0] = tau1
    rec_tau[j, 1] = tau2


@numba.njit(cache=True)
def _in_bounds(s, max_pos, max_force):
    """Signals finite and the position / force errors inside the divergence bounds."""
    return (math.isfinite(s[0]) and math.isfinite(s[1]) and math.isfinite(s[2])
            and abs(s[2]) <= max_pos and abs(s[0]) <= max_force)


@numba.njit(cache=True)
def _store_final(final, y, z):
    """final = (y, z): the mechanical state and the controller state."""
    for m in range(6):
        final[m] = y[m]
    for m in range(z.shape[0]):
        final[6 + m] = z[m]


@numba.njit(cache=True)
def _law(ts, Y, P, cond):
    """Signals at a stage point and the measured quantities under the noise in ``cond``.

    cond = (noisy, w1, w2). Returns (s, e, ė, τ0_1, τ0_2) with the measured e, ė and τ0.
    """
    s = hybrid_signals(ts, Y[0], Y[1], Y[2], Y[3], P)
    if cond[0] != 0.0:
        em, dem, dt1, dt2 = measured_signals(s, Y[0], Y[1], cond[1], cond[2])
        return s, em, dem, s[6] + dt1, s[7] + dt2
    return s, s[0], s[1], s[6], s[7]


@numba.njit(cache=True)
def _command(tau0_1, tau0_2, s, v, mode, hold, lim):
    """Commanded drive values: τ0 + b v (modes 0, 1) or the held τ (mode 2), then the limit.

    lim = (limited, L1, L2)."""
    if mode == 2:
        tau1 = hold[1]
        tau2 = hold[2]
    else:
        tau1 = tau0_1 + s[8] * v
        tau2 = tau0_2 + s[9] * v
    if lim[0] != 0.0:
        tau1 = _clip(tau1, lim[1])
        tau2 = _clip(tau2, lim[2])
    return tau1, tau2


@numba.njit(cache=True)
def _stage(ts, Y, c, Phi, G, z, e1, de1, Cc, D, Dd, P, lag, itau, zs, kout, rate,
           mode, hold, cond, lim):
    """Derivative at the stage point (ts, Y); in mode 0 the controller state is stepped
    exactly over c with Hermite data (e1, de1) → (e, ė) at the stage point."""
    s, e, de, t01, t02 = _law(ts, Y, P, cond)
    if mode == 0:
        _hermite(Phi, G, z, e1, de1, e, de, c, zs, rate)
        v = _output(Cc, D, Dd, zs, e, de)
    else:
        v = hold[0]
    tau1, tau2 = _command(t01, t02, s, v, mode, hold, lim)
    d = _derivative(tau1, tau2, s[10], s[11], Y[0], Y[1], Y[2], Y[3], Y[4], Y[5], P, lag, itau)
    for m in range(6):
        kout[m] = d[m]


@numba.njit(cache=True)
def _step(t, h, y, z, s1, e1, de1, tau1, tau2, Phi_f, G_f, Phi_h, G_h, Cc, D, Dd, P, lag,
          itau, Y, zs, k1, k2, k3, k4, Yn, zn, rate, mode, hold, cond, lim):
    """One RK4 step from (t, y, z) with signals s1, measured error (e1, ė1) and command
    (tau1, tau2) at t; writes (Yn, zn) and returns (all finite, law at t + h)."""
    d = _derivative(tau1, tau2, s1[10], s1[11], y[0], y[1], y[2], y[3], y[4], y[5], P, lag,
                    itau)
    for m in range(6):
        k1[m] = d[m]
    for m in range(6):
        Y[m] = y[m] + 0.5 * h * k1[m]
    _stage(t + 0.5 * h, Y, 0.5 * h, Phi_h, G_h, z, e1, de1, Cc, D, Dd, P, lag, itau, zs,
           k2, rate, mode, hold, cond, lim)
    for m in range(6):
        Y[m] = y[m] + 0.5 * h * k2[m]
    _stage(t + 0.5 * h, Y, 0.5 * h, Phi_h, G_h, z, e1, de1, Cc, D, Dd, P, lag, itau, zs,
           k3, rate, mode, hold, cond, lim)
    for m in range(6):
        Y[m] = y[m] + h * k3[m]
    _stage(t + h, Y, h, Phi_f, G_f, z, e1, de1, Cc, D, Dd, P, lag, itau, zs,
           k4, rate, mode, hold, cond, lim)
    ok = True
    for m in range(6):
        Yn[m] = y[m] + (h / 6.0) * (k1[m] + 2.0 * k2[m] + 2.0 * k3[m] + k4[m])
        if not math.isfinite(Yn[m]):
            ok = False
    law = _law(t + h, Yn, P, cond)
    if ok and mode == 0:
        _hermite(Phi_f, G_f, z, e1, de1, law[1], law[2], h, zn, rate)
        for m in range(zn.shape[0]):
            if not math.isfinite(zn[m]):
                ok = False
    elif ok:
        for m in range(zn.shape[0]):
            zn[m] = z[m]
    return ok, law


@numba.njit(cache=True)
def _sample(x, xn, e, e_prev, Ad, Bd, Cd, Ddisc, Dback):
    """Discrete controller at a sample: output Cd x + Dd e + Dback (e − e_prev), and the next
    state Ad x + Bd e into ``xn``."""
    n = x.shape[0]
    v = Ddisc * e + Dback * (e - e_prev)
    for j in range(n):
        v += Cd[j] * x[j]
    for a in range(n):
        acc = Bd[a] * e
        for j in range(n):
            acc += Ad[a, j] * x[j]
        xn[a] = acc
    for a in range(n):
        x[a] = xn[a]
    return v


@numba.njit(cache=True)
def _run_one(i, P, n_steps, n_ext, h, n_metric0, q, qi, frac_q, ring_n,
             Phi_f, G_f, Phi_h, G_h, Cc, D, Dd, lag, inv_tau, rate, z_init, y_init,
             max_pos, max_force, settle_N, rec_stride, rec_et, rec_eF, rec_x, rec_tau,
             rec_eFm, metrics, deviation, late_dev, final, do_record,
             mode, m_s, delay, Ad, Bd, Cd, Ddisc, Dback, noise, m_n, lim, sat_count,
             tau_ref, ref_mode, noise_acc):
    """Integrate scenario i once; returns (divergence time or NaN, contact lost,
    diverged in the extension). ref_mode 1 writes τ on the step grid into tau_ref, ref_mode
    2 accumulates Σ w (τ − τ_ref)² over the metric window into noise_acc."""
    n = Cc.shape[0]
    y = y_init.copy()
    Y = np.empty(6)
    Yn = np.empty(6)
    z = np.zeros(n)
    zs = np.empty(n)
    zn = np.empty(n)
    ring = np.zeros(ring_n)
    k1 = np.empty(6); k2 = np.empty(6); k3 = np.empty(6); k4 = np.empty(6)
    nd = delay + 1
    vring = np.zeros(nd)
    t1ring = np.zeros(nd)
    t2ring = np.zeros(nd)
    hold = np.zeros(3)
    cond = np.zeros(3)
    e_prev = 0.0
    noisy = m_n > 0
    if noisy:
        cond[0] = 1.0
        cond[1] = noise[0, 0]
        cond[2] = noise[0, 1]
    law = _law(0.0, y, P, cond)
    s1 = law[0]
    em = law[1]
    dem = law[2]
    if mode == 0:
        for m in range(n):   # a rate-input realisation starts at its quasi-static state
            z[m] = z_init[m] * em
        v0 = _output(Cc, D, Dd, z, em, dem)
    else:
        # the loop has been running at the initial state: e_{-1} = e_0 − T_s ė_0
        v0 = _sample(z, zn, em, em - m_s * h * dem, Ad, Bd, Cd, Ddisc, Dback)
        e_prev = em
        for m in range(nd):
            vring[m] = v0
            t1ring[m] = law[3] + s1[8] * v0
            t2ring[m] = law[4] + s1[9] * v0
        hold[0] = v0
        hold[1] = t1ring[0]
        hold[2] = t2ring[0]
    tau1, tau2 = _command(law[3], law[4], s1, v0, mode, hold, lim)
    if lag:  # drives at their commanded (steady) value
        y[4] = tau1
        y[5] = tau2
    lost = s1[5] <= 0.0
    acc = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    div_t = np.nan
    ext_div = False
    k_end = n_steps
    k = 0
    j_s = 0
    while True:
        # sample at t_k = k h
        t = k * h
        if k > 0:
            if noisy and k % m_n == 0 and k // m_n < noise.shape[0]:
                wn1 = noise[k // m_n, 0]
                wn2 = noise[k // m_n, 1]
                if mode == 0 and rate:   # w = z + A⁻¹B e jumps with e, z continuous
                    em_new, dem_new, _, _ = measured_signals(s1, y[0], y[1], wn1, wn2)
                    for m in range(n):
                        z[m] += z_init[m] * (em_new - em)
                cond[1] = wn1
                cond[2] = wn2
                em, dem, dt1, dt2 = measured_signals(s1, y[0], y[1], wn1, wn2)
                law = (s1, em, dem, s1[6] + dt1, s1[7] + dt2)
            if mode > 0 and k % m_s == 0:
                j_s += 1
                v = _sample(z, zn, em, e_prev, Ad, Bd, Cd, Ddisc, Dback)
                e_prev = em
                slot = j_s % nd
                vring[slot] = v
                t1ring[slot] = law[3] + s1[8] * v
                t2ring[slot] = law[4] + s1[9] * v
                old = (j_s - delay) % nd
                hold[0] = vring[old]
                hold[1] = t1ring[old]
                hold[2] = t2ring[old]
            if mode == 0:
                v0 = _output(Cc, D, Dd, z, em, dem)
            else:
                v0 = hold[0]
            tau1, tau2 = _command(law[3], law[4], s1, v0, mode, hold, lim)
        _period_deviation(k, s1[0], ring, ring_n, q, qi, frac_q, n_steps, deviation, late_dev)
        if k <= n_steps:
            if lim[0] != 0.0:
                # the unclipped command, counted where it exceeds the limit
                if mode == 2:
                    u1 = hold[1]
                    u2 = hold[2]
                else:
                    u1 = law[3] + s1[8] * v0
                    u2 = law[4] + s1[9] * v0
                if abs(u1) > lim[1]:
                    sat_count[0] += 1
                if abs(u2) > lim[2]:
                    sat_count[1] += 1
            if ref_mode == 1:
                tau_ref[k, 0] = tau1
                tau_ref[k, 1] = tau2
            if do_record and rec_stride > 0 and k % rec_stride == 0:
                j = k // rec_stride
                _record(j, s1, y, tau1, tau2, rec_et, rec_eF, rec_x, rec_tau)
                rec_eFm[j] = em
            if k >= n_metric0:
                w = 0.5 if (k == n_metric0 or k == n_steps) else 1.0
                acc = _accumulate(acc, w, s1, tau1, tau2)
                if ref_mode == 2:
                    r1 = tau1 - tau_ref[k, 0]
                    r2 = tau2 - tau_ref[k, 1]
                    noise_acc[0] += w * r1 * r1
                    noise_acc[1] += w * r2 * r2
        if k == n_steps:
            if do_record:
                _store_final(final, y, z)
            # one more period only if bounded, in contact and not settled
            if n_ext > 0 and not lost and not late_dev[0] <= settle_N:
                k_end = n_steps + n_ext
        if k == k_end:
            break
        ok, law = _step(t, h, y, z, s1, em, dem, tau1, tau2, Phi_f, G_f, Phi_h, G_h, Cc, D,
                        Dd, P, lag, inv_tau, Y, zs, k1, k2, k3, k4, Yn, zn, rate, mode, hold,
                        cond, lim)
        s = law[0]
        if ok and not _in_bounds(s, max_pos, max_force):
            ok = False
        if not ok:
            if k < n_steps:
                div_t = t + h
            else:
                ext_div = True
            break
        for m in range(6):
            y[m] = Yn[m]
        for m in range(n):
            z[m] = zn[m]
        s1 = s
        em = law[1]
        dem = law[2]
        if k + 1 <= n_steps and s1[5] <= 0.0:
            lost = True
        k += 1
    if do_record:
        for m in range(7):
            metrics[m] = acc[m]
        if not math.isnan(div_t):
            _store_final(final, y, z)
    return div_t, lost, ext_div


@numba.njit(cache=True, parallel=True)
def run_batch(P, n_steps, n_ext, h, n_metric0, period_steps, Phi_f, G_f, Phi_h, G_h, Cc, D, Dd,
              has_lag, inv_tau, rate_in, z_init, y_init, max_pos, max_force, settle_N, rec_stride,
              rec_et, rec_eF, rec_x, rec_tau, rec_eFm, metrics, diverged_at, contact_lost, final,
              deviation, late_dev, ext_diverged,
              mode, m_s, delay, Ad, Bd, Cd, Ddisc, Dback, noise, m_n, limits, sat_count,
              noise_rms, twin_diverged_at, twin_group, twin_rep):
    """Integrate every scenario of the batch; results are written into the output arrays.

    P[i] is scenario i's parameter row (``pack_params``). metrics[:, :] = (Σw e_t², Σw e_F²,
    Σw |e_x|², max|e_t|, max|e_F|, Σw τ_1², Σw τ_2²) over the metric window (τ the
    commanded drive values after the limit). deviation[i, j] = max D over the period
    (jP, (j+1)P] (NaN where not reached / defined). late_dev[i] = max D over the last half
    period of the horizon. After n_steps, a scenario that is bounded, in contact and whose
    late_dev exceeds settle_N runs ``n_ext`` more steps (to measure one more period);
    ext_diverged[i] marks a divergence there. final, metrics and contact_lost refer to
    [0, n_steps·h].

    Conditions: mode, m_s, delay, (Ad, Bd, Cd, Ddisc, Dback) the discrete controller;
    noise[i] (n_noise, 2) held over m_n[i] steps (m_n = 0: no noise); limits[i] =
    (limited, L1, L2); sat_count[i] the number of steps in [0, t_end] whose unclipped
    command exceeded the limit, per drive. For a noisy scenario the growth-test outputs
    (deviation, late_dev, ext_diverged) and twin_diverged_at come from the noise-free twin,
    noise_rms[i] = Σw (τ − τ_twin)² over the metric window, and the other outputs from the
    noisy run.

    Shared twins: noisy scenarios whose inputs are identical except for the noise
    (``twin_group[i] = g ≥ 0``) share one twin, integrated once for the representative
    scenario ``twin_rep[g]`` (the same computation each of them would make, so every output
    is unchanged); ``twin_group[i] = −1``: the scenario integrates its own twin, if noisy.
    The shared twins are integrated in blocks so that their stored commands take at most
    ``_TWIN_BLOCK_VALUES`` floats.
    """
    N = y_init.shape[0]
    q = period_steps
    qi = int(math.floor(q + 1e-9))
    frac_q = q - qi
    if frac_q < 1e-9:
        frac_q = 0.0
    ring_n = qi + 3
    for i in numba.prange(N):
        if twin_group[i] >= 0:
            continue
        noisy = m_n[i] > 0
        n_tr = n_steps + 1 if noisy else 1
        tau_ref = np.zeros((n_tr, 2))
        dummy_dev = np.full(deviation.shape[1], np.nan)
        dummy_late = np.full(1, np.nan)
        late = np.full(1, np.nan)
        acc = np.zeros(2)
        cnt = np.zeros(2, dtype=np.int64)
        if noisy:   # the noise-free twin: growth test and the reference command
            tdiv, _, text = _run_one(
                i, P[i], n_steps, n_ext, h, n_metric0, q, qi, frac_q, ring_n,
                Phi_f[i], G_f[i], Phi_h[i], G_h[i], Cc[i], D[i], Dd[i], has_lag[i],
                inv_tau[i], rate_in[i], z_init[i], y_init[i], max_pos, max_force, settle_N,
                rec_stride, rec_et[:, i], rec_eF[:, i], rec_x[:, i], rec_tau[:, i], rec_eFm[:, i],
                metrics[i], deviation[i], late, final[i], False,
                mode[i], m_s[i], delay[i], Ad[i], Bd[i], Cd[i], Ddisc[i], Dback[i], noise[i],
                0, limits[i], cnt, tau_ref, 1, acc)
            twin_diverged_at[i] = tdiv
            ext_diverged[i] = text
            late_dev[i] = late[0]
            cnt[0] = 0
            cnt[1] = 0
            ref2 = 2 if math.isnan(tdiv) else 0
            div_t, lost, _ = _run_one(
                i, P[i], n_steps, 0, h, n_metric0, q, qi, frac_q, ring_n,
                Phi_f[i], G_f[i], Phi_h[i], G_h[i], Cc[i], D[i], Dd[i], has_lag[i],
                inv_tau[i], rate_in[i], z_init[i], y_init[i], max_pos, max_force, settle_N,
                rec_stride, rec_et[:, i], rec_eF[:, i], rec_x[:, i], rec_tau[:, i], rec_eFm[:, i],
                metrics[i], dummy_dev, dummy_late, final[i], True,
                mode[i], m_s[i], delay[i], Ad[i], Bd[i], Cd[i], Ddisc[i], Dback[i], noise[i],
                m_n[i], limits[i], cnt, tau_ref, ref2, acc)
        else:
            div_t, lost, text = _run_one(
                i, P[i], n_steps, n_ext, h, n_metric0, q, qi, frac_q, ring_n,
                Phi_f[i], G_f[i], Phi_h[i], G_h[i], Cc[i], D[i], Dd[i], has_lag[i],
                inv_tau[i], rate_in[i], z_init[i], y_init[i], max_pos, max_force, settle_N,
                rec_stride, rec_et[:, i], rec_eF[:, i], rec_x[:, i], rec_tau[:, i], rec_eFm[:, i],
                metrics[i], deviation[i], late, final[i], True,
                mode[i], m_s[i], delay[i], Ad[i], Bd[i], Cd[i], Ddisc[i], Dback[i], noise[i],
                0, limits[i], cnt, tau_ref, 0, acc)
            late_dev[i] = late[0]
            ext_diverged[i] = text
            twin_diverged_at[i] = np.nan
        diverged_at[i] = div_t
        contact_lost[i] = lost
        sat_count[i, 0] = cnt[0]
        sat_count[i, 1] = cnt[1]
        noise_rms[i, 0] = acc[0]
        noise_rms[i, 1] = acc[1]
    G = twin_rep.shape[0]
    if G == 0:
        return
    # the members of each shared-twin group, contiguous: order[off[g]:off[g + 1]]
    off = np.zeros(G + 1, dtype=np.int64)
    for i in range(N):
        if twin_group[i] >= 0:
            off[twin_group[i] + 1] += 1
    for g in range(G):
        off[g + 1] += off[g]
    order = np.empty(off[G], dtype=np.int64)
    fill = off[:G].copy()
    for i in range(N):
        g = twin_group[i]
        if g >= 0:
            order[fill[g]] = i
            fill[g] += 1
    blk = max(1, min(G, _TWIN_BLOCK_VALUES // (2 * (n_steps + 1))))
    n_per = deviation.shape[1]
    for b0 in range(0, G, blk):
        b1 = min(G, b0 + blk)
        nb = b1 - b0
        refs = np.zeros((nb, n_steps + 1, 2))
        t_div = np.full(nb, np.nan)
        t_ext = np.zeros(nb, dtype=np.bool_)
        t_late = np.full(nb, np.nan)
        t_dev = np.full((nb, n_per), np.nan)
        for gg in numba.prange(nb):
            r = twin_rep[b0 + gg]
            late = np.full(1, np.nan)
            cnt = np.zeros(2, dtype=np.int64)
            acc = np.zeros(2)
            tdiv, _, text = _run_one(
                r, P[r], n_steps, n_ext, h, n_metric0, q, qi, frac_q, ring_n,
                Phi_f[r], G_f[r], Phi_h[r], G_h[r], Cc[r], D[r], Dd[r], has_lag[r],
                inv_tau[r], rate_in[r], z_init[r], y_init[r], max_pos, max_force, settle_N,
                rec_stride, rec_et[:, r], rec_eF[:, r], rec_x[:, r], rec_tau[:, r], rec_eFm[:, r],
                metrics[r], t_dev[gg], late, final[r], False,
                mode[r], m_s[r], delay[r], Ad[r], Bd[r], Cd[r], Ddisc[r], Dback[r], noise[r],
                0, limits[r], cnt, refs[gg], 1, acc)
            t_div[gg] = tdiv
            t_ext[gg] = text
            t_late[gg] = late[0]
        for p in numba.prange(off[b1] - off[b0]):
            i = order[off[b0] + p]
            gg = twin_group[i] - b0
            twin_diverged_at[i] = t_div[gg]
            ext_diverged[i] = t_ext[gg]
            late_dev[i] = t_late[gg]
            for j in range(n_per):
                deviation[i, j] = t_dev[gg, j]
            dummy_dev = np.full(n_per, np.nan)
            dummy_late = np.full(1, np.nan)
            cnt = np.zeros(2, dtype=np.int64)
            acc = np.zeros(2)
            ref2 = 2 if math.isnan(t_div[gg]) else 0
            div_t, lost, _ = _run_one(
                i, P[i], n_steps, 0, h, n_metric0, q, qi, frac_q, ring_n,
                Phi_f[i], G_f[i], Phi_h[i], G_h[i], Cc[i], D[i], Dd[i], has_lag[i],
                inv_tau[i], rate_in[i], z_init[i], y_init[i], max_pos, max_force, settle_N,
                rec_stride, rec_et[:, i], rec_eF[:, i], rec_x[:, i], rec_tau[:, i], rec_eFm[:, i],
                metrics[i], dummy_dev, dummy_late, final[i], True,
                mode[i], m_s[i], delay[i], Ad[i], Bd[i], Cd[i], Ddisc[i], Dback[i], noise[i],
                m_n[i], limits[i], cnt, refs[gg], ref2, acc)
            diverged_at[i] = div_t
            contact_lost[i] = lost
            sat_count[i, 0] = cnt[0]
            sat_count[i, 1] = cnt[1]
            noise_rms[i, 0] = acc[0]
            noise_rms[i, 1] = acc[1]
