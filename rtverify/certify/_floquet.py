"""Floquet multipliers of the periodic steady state of the nonlinear evaluation model.

The task is 1-periodic (ψ_d = 2π t − π/4), so the closed loop ẏ = F(t, y), y = (q, q̇, f, z),
has a T = 1 s periodic steady state y*(t) whose local stability is decided exactly by the
eigenvalues (Floquet multipliers) of the monodromy matrix M = Y(T), Ẏ = ∂F/∂y(t, y*(t)) Y,
Y(0) = I: stable iff every |μ| < 1 (no trivial multiplier: the system is not autonomous).

Method (batched over scenarios, stiffness-proof)
------------------------------------------------
1. Reference orbit y_ref(t): the ideal motion on the circle of radius r_e − F_n/K_e at ψ_d(t)
   with the drive force that makes the plant follow it exactly, z = 0. It is an exact
   solution without the drive lag; with the lag the residual ẏ_ref − F(t, y_ref) is small.
2. Periodic deviation η = y* − y_ref by Newton's method on the whole orbit: on a grid of
   ``n_steps`` steps, each step is propagated by the exponential midpoint rule (Magnus order
   2) of the affine linearisation at the midpoint, η_{j+1} = e^{hA_j} η_j + h φ1(hA_j) g_j,
   which is exact for stiff linear parts (tame-differentiator poles at 10⁶ rad/s cost
   nothing). The periodicity condition η_N = η_0 is solved directly, so unstable orbits are
   found as well as stable ones.
3. M = Π e^{hA_j} along the converged orbit; the Jacobians A_j are central finite
   differences of ``closed_loop_rhs`` (affine in f and z, so only q, q̇ columns carry a
   truncation error).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from rtverify.certify._linear import ControllerBatch, closed_loop_rhs
from rtverify.model import (StudyParams, coriolis, inertia, inverse_kinematics, jacobian,
                            jacobian_dot)

__all__ = ["FloquetResult", "floquet_multipliers", "reference_orbit"]


@dataclass(frozen=True)
class FloquetResult:
    """Floquet analysis of a batch of scenarios (arrays over scenarios, axis 0).

    Attributes
    ----------
    multipliers : ndarray, shape (S, n)
        Floquet multipliers μ (complex), sorted by decreasing modulus.
    spectral_radius : ndarray, shape (S,)
        max |μ|; the periodic orbit is locally exponentially stable iff < 1.
    stable : ndarray of bool, shape (S,)
    converged : ndarray of bool, shape (S,)
        Newton on the periodic orbit converged (step below ``tol`` in scaled units).
    newton_step : ndarray, shape (S,)
        Last Newton step (scaled max-norm).
    max_force_error_N : ndarray, shape (S,)
        max_t |F_n − K_e d| on the periodic orbit (N), a sanity figure.
    period_s : float
    n_steps : int
    wall_s : float
    """

    multipliers: np.ndarray
    spectral_radius: np.ndarray
    stable: np.ndarray
    converged: np.ndarray
    newton_step: np.ndarray
    max_force_error_N: np.ndarray
    period_s: float
    n_steps: int
    wall_s: float
    orbit: np.ndarray | None = field(default=None, repr=False)


def reference_orbit(t: np.ndarray, params: StudyParams, n_ctrl: int) -> tuple[np.ndarray, np.ndarray]:
    """Ideal orbit y_ref(t) and its time derivative (exact, but ḟ_ref by 4th-order differences).

    Parameters
    ----------
    t : ndarray, shape (N,)
        Times (s).
    params : StudyParams
    n_ctrl : int
        Number of controller states (set to zero).

    Returns
    -------
    y, ydot : ndarray, shape (N, 6 + n_ctrl)
    """
    t = np.asarray(t, float)

    def motion(tt):
        env, task = params.environment, params.task
        rho0 = env.radius_m - task.force_N / env.stiffness_N_per_m
        w = task.angular_rate_rad_s
        psi = w * tt + task.phase0_rad
        n = np.stack([np.cos(psi), np.sin(psi)], -1)
        tg = np.stack([-np.sin(psi), np.cos(psi)], -1)
        x = np.asarray(env.center_m) + rho0 * n
        xd = rho0 * w * tg
        xdd = -rho0 * w * w * n
        q = inverse_kinematics(x)
        J = jacobian(q)
        qd = np.linalg.solve(J, xd[..., None])[..., 0]
        Jd = jacobian_dot(q, qd)
        qdd = np.linalg.solve(J, (xdd - np.einsum("...ij,...j->...i", Jd, qd))[..., None])[..., 0]
        H = inertia(q, params.robot)
        Cm = coriolis(q, qd, params.robot)
        Fe = task.force_N * n
        f = (np.einsum("...ij,...j->...i", H, qdd) + np.einsum("...ij,...j->...i", Cm, qd)
             - np.einsum("...ji,...j->...i", J, Fe))
        return q, qd, qdd, f

    q, qd, qdd, f = motion(t)
    h = 1e-3
    fp1, fm1 = motion(t + h)[3], motion(t - h)[3]
    fp2, fm2 = motion(t + 2 * h)[3], motion(t - 2 * h)[3]
    fdot = (8.0 * (fp1 - fm1) - (fp2 - fm2)) / (12.0 * h)
    N = t.size
    y = np.concatenate([q, qd, f, np.zeros((N, n_ctrl))], axis=1)
    ydot = np.concatenate([qd, qdd, fdot, np.zeros((N, n_ctrl))], axis=1)
    return y, ydot


def _expm_batch(A: np.ndarray) -> np.ndarray:
    """Matrix exponentials of a stack (M, n, n): scaling and squaring with a degree-14 Taylor
    polynomial (truncation < 1e-16 for ‖X‖₁ ≤ 1/2), vectorised over the stack; rows are
    grouped by their scaling exponent so that each is squared only as often as it needs."""
    M, n, _ = A.shape
    out = np.empty_like(A)
    norms = np.abs(A).sum(axis=1).max(axis=1)
    with np.errstate(divide="ignore"):
        s_all = np.maximum(0, np.ceil(np.log2(np.maximum(norms, 1e-300) / 0.5))).astype(int)
    eye = np.eye(n)
    for s in np.unique(s_all):
        idx = np.nonzero(s_all == s)[0]
        X = A[idx] / (2.0 ** s)
        E = np.broadcast_to(eye, X.shape).copy()
        term = E.copy()
        for k in range(1, 15):
            term = term @ X / k
            E += term
        for _ in range(s):
            E = E @ E
        out[idx] = E
    return out


def _jacobians(t, Y, batch_rows: ControllerBatch, params, steps, lag):
    """F(t, Y) and central-difference Jacobians for M rows at once: (M, n), (M, n, n)."""
    M, n = Y.shape
    P = np.repeat(Y[:, None, :], 2 * n + 1, axis=1)            # (M, 2n+1, n)
    idx = np.arange(n)
    P[:, 1 + idx, idx] += steps
    P[:, 1 + n + idx, idx] -= steps
    tt = np.repeat(t, 2 * n + 1)
    rows = batch_rows.take(np.repeat(np.arange(M), 2 * n + 1))
    F = closed_loop_rhs(tt, P.reshape(-1, n), rows, params,
                        lag_on_force_compensation=lag).reshape(M, 2 * n + 1, n)
    Jac = (F[:, 1:1 + n, :] - F[:, 1 + n:, :]) / (2.0 * steps[None, :, None])
    return F[:, 0, :], np.swapaxes(Jac, 1, 2)


def floquet_multipliers(controllers, tau_m_s, params: StudyParams | None = None, *,
                        n_steps: int = 500, newton_iterations: int = 4, tol: float = 1e-6,
                        lag_on_force_compensation: bool = True, residualize: bool = True,
                        keep_orbit: bool = False) -> FloquetResult:
    """Floquet multipliers of the periodic steady state for a batch of scenarios.

    Parameters
    ----------
    controllers : sequence of ForceController
    tau_m_s : float or sequence of float
        Drive time constants (s), > 0, broadcast against ``controllers``.
    params : StudyParams, optional
    n_steps : int
        Steps per period of the exponential-midpoint discretisation (default 500, h = 2 ms;
        the multipliers change by < 1e-6 when it is doubled, see the tests).
    newton_iterations : int
        Maximum Newton iterations on the periodic orbit.
    tol : float
        Convergence threshold on the scaled Newton step.
    lag_on_force_compensation : bool
        False evaluates the counterfactual model (compensation bypasses the lag).
    residualize : bool
        Realise each controller with its static response removed (``ControllerBatch.build``)
        — a similarity transform of the closed loop (same multipliers) that keeps far
        controller poles well conditioned. The orbit's z is then in those coordinates.
    keep_orbit : bool
        Keep y*(t_j) (S, n_steps + 1, n) in the result.

    Returns
    -------
    FloquetResult
    """
    t0 = time.perf_counter()
    params = StudyParams() if params is None else params
    controllers = list(controllers)
    if not controllers:
        raise ValueError("`controllers` must contain at least one ForceController")
    if not isinstance(n_steps, int) or n_steps < 10:
        raise ValueError(f"`n_steps` must be an int >= 10, got {n_steps!r}")
    batch = ControllerBatch.build(controllers, tau_m_s, residualize=residualize)
    S = len(controllers)
    n = batch.n_states
    nc = n - 6
    w = params.task.angular_rate_rad_s
    if w == 0:
        raise ValueError("the task must be periodic (`angular_rate_rad_s` != 0)")
    T = 2.0 * math.pi / abs(w)
    h = T / n_steps
    tm = (np.arange(n_steps) + 0.5) * h                      # midpoints
    y_ref_mid, yd_ref_mid = reference_orbit(tm, params, nc)
    y_ref_grid, _ = reference_orbit(np.arange(n_steps + 1) * h, params, nc)
    if not lag_on_force_compensation:
        # the drive state holds τ + Jᵀ F_e in the counterfactual model
        def shift(yr, tt):
            J = jacobian(yr[:, 0:2])
            Fe = params.task.force_N * np.stack([np.cos(w * tt + params.task.phase0_rad),
                                                 np.sin(w * tt + params.task.phase0_rad)], -1)
            return np.einsum("bji,bj->bi", J, Fe)
        y_ref_mid = y_ref_mid.copy(); y_ref_grid = y_ref_grid.copy()
        y_ref_mid[:, 4:6] += shift(y_ref_mid, tm)
        y_ref_grid[:, 4:6] += shift(y_ref_grid, np.arange(n_steps + 1) * h)
        # its derivative: finite differences of the shifted reference
        yp, _ = reference_orbit(tm + 1e-4, params, nc)
        ym, _ = reference_orbit(tm - 1e-4, params, nc)
        yp[:, 4:6] += shift(yp, tm + 1e-4); ym[:, 4:6] += shift(ym, tm - 1e-4)
        yd_ref_mid = yd_ref_mid.copy()
        yd_ref_mid[:, 4:6] = (yp[:, 4:6] - ym[:, 4:6]) / 2e-4
    scale = np.r_[1e-3, 1e-3, 1e-2, 1e-2, np.abs(y_ref_grid[:, 4:6]).max(axis=0) + 1.0,
                  np.ones(nc)]
    steps = np.r_[1e-8, 1e-8, 1e-6, 1e-6, 1e-3, 1e-3, np.full(nc, 1e-3)]
    eta = np.zeros((S, n_steps + 1, n))
    rows = batch.take(np.repeat(np.arange(S), n_steps))
    t_rows = np.tile(tm, S)
    converged = np.zeros(S, bool)
    last_step = np.full(S, np.inf)
    Mono = np.repeat(np.eye(n)[None], S, axis=0)
    with np.errstate(all="ignore"):
        for it in range(max(1, newton_iterations)):
            eta_mid = 0.5 * (eta[:, :-1] + eta[:, 1:])                   # (S, N, n)
            Y = (y_ref_mid[None] + eta_mid).reshape(-1, n)
            F, Jac = _jacobians(t_rows, Y, rows, params, steps, lag_on_force_compensation)
            g = F - np.tile(yd_ref_mid, (S, 1)) - np.einsum("mij,mj->mi", Jac, eta_mid.reshape(-1, n))
            Aug = np.zeros((S * n_steps, n + 1, n + 1))
            Aug[:, :n, :n] = Jac * h
            Aug[:, :n, n] = g * h
            E = _expm_batch(Aug).reshape(S, n_steps, n + 1, n + 1)
            Phi = E[:, :, :n, :n]
            wv = E[:, :, :n, n]
            # η_N = M η_0 + c
            Mono = np.repeat(np.eye(n)[None], S, axis=0)
            c = np.zeros((S, n))
            for j in range(n_steps):
                Mono = np.einsum("sij,sjk->sik", Phi[:, j], Mono)
                c = np.einsum("sij,sj->si", Phi[:, j], c) + wv[:, j]
            new = np.empty_like(eta)
            for s_ in range(S):
                try:
                    new[s_, 0] = np.linalg.solve(np.eye(n) - Mono[s_], c[s_])
                except np.linalg.LinAlgError:
                    new[s_, 0] = np.nan
            for j in range(n_steps):
                new[:, j + 1] = np.einsum("sij,sj->si", Phi[:, j], new[:, j]) + wv[:, j]
            dstep = np.abs(new - eta) / scale
            last_step = np.where(np.isfinite(dstep).all(axis=(1, 2)),
                                 np.where(np.isfinite(dstep), dstep, 0).max(axis=(1, 2)), np.inf)
            eta = new
            converged = last_step < tol
            if converged.all():
                break
        # monodromy along the converged orbit (Jacobians at the final midpoints)
        eta_mid = 0.5 * (eta[:, :-1] + eta[:, 1:])
        Y = (y_ref_mid[None] + eta_mid).reshape(-1, n)
        _, Jac = _jacobians(t_rows, Y, rows, params, steps, lag_on_force_compensation)
        Phi = _expm_batch(Jac * h).reshape(S, n_steps, n, n)
        Mono = np.repeat(np.eye(n)[None], S, axis=0)
        for j in range(n_steps):
            Mono = np.einsum("sij,sjk->sik", Phi[:, j], Mono)
    mults = np.full((S, n), np.nan + 0j)
    for s_ in range(S):
        k = 6 + batch.orders[s_]            # drop the padding states of lower-order rows
        if np.all(np.isfinite(Mono[s_, :k, :k])):
            mu = np.linalg.eigvals(Mono[s_, :k, :k])
            mults[s_, :k] = mu[np.argsort(-np.abs(mu))]
    rad = np.full(S, np.inf)
    for s_ in range(S):
        k = 6 + batch.orders[s_]
        if np.all(np.isfinite(mults[s_, :k])):
            rad[s_] = float(np.max(np.abs(mults[s_, :k])))
    orbit = y_ref_grid[None] + eta
    env = params.environment
    x1 = orbit[..., 0] * np.cos(orbit[..., 1]) - env.center_m[0]
    x2 = orbit[..., 0] * np.sin(orbit[..., 1]) - env.center_m[1]
    force = env.stiffness_N_per_m * (env.radius_m - np.hypot(x1, x2))
    err = np.abs(params.task.force_N - force)
    ferr = np.where(np.isfinite(err).all(axis=1), np.where(np.isfinite(err), err, 0).max(axis=1),
                    np.nan)
    return FloquetResult(multipliers=mults, spectral_radius=rad, stable=rad < 1.0,
                         converged=converged, newton_step=last_step, max_force_error_N=ferr,
                         period_s=T, n_steps=n_steps, wall_s=time.perf_counter() - t0,
                         orbit=orbit if keep_orbit else None)
