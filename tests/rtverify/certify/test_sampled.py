"""Sampled-data certificates: discretisation closed forms, the sampled loop matrix against an
ODE integration of the hybrid sampled loop and against the continuous loop as T_s -> 0,
certificates against 50-digit eigenvalues of the exact discretisation, exact witnesses."""

import math

import mpmath
import numpy as np
import pytest
from scipy.integrate import solve_ivp

pytest.importorskip("flint")

from rtverify.certify import (discretise_controller, kappa_range,  # noqa: E402
                              largest_certified_sample_period, make_controller,
                              normal_axis_matrix, sampled_certificate, sampled_loop_matrix)
from rtverify.controller import ForceController, pd_controller  # noqa: E402

KAP = kappa_range()
TAU = (1 / 800, 1 / 400)


def test_tustin_prewarp_and_zoh_poles():
    # K(s) = 2 + 5/(s + 10): Tustin pole (c - 10)/(c + 10), c = w/tan(w T/2); ZOH pole e^{-10 T}
    K = ForceController([[-10.0]], [1.0], [5.0], 2.0)
    T, w = 1e-3, 400.0
    c = w / math.tan(w * T / 2)
    kt = discretise_controller(K, T, "tustin", prewarp_rad_s=w)
    assert kt.A[0, 0] == pytest.approx((c - 10) / (c + 10), rel=1e-12)
    kz = discretise_controller(K, T, "zoh")
    assert kz.A[0, 0] == pytest.approx(math.exp(-10 * T), rel=1e-12)
    # ZOH DC gain equals the continuous one: D + C (1 - A)^-1 B = 2 + 5/10
    assert kz.D + kz.C[0] * kz.B[0] / (1 - kz.A[0, 0]) == pytest.approx(2.5, rel=1e-10)


def test_ideal_pd_is_the_backward_difference():
    T = 1e-3
    kd = discretise_controller(pd_controller(400.0), T)
    # v_j = kp e_j + kd (e_j - e_{j-1}) / T
    z, e_prev = 0.0, 0.0
    for e in (1.0, 0.5, -2.0):
        v = kd.C @ np.array([z]) + kd.D * e
        assert v == pytest.approx(400.0**2 * e + 800.0 * (e - e_prev) / T)
        z = kd.A[0, 0] * z + kd.B[0] * e
        e_prev = e


def _simulate_sampled(kd, tau, kappa, r, d, x0, n_steps):
    """Integrate the continuous plant + lag between samples (RK45), discrete law at samples."""
    T = kd.sample_period_s
    th = 1.0 / tau
    x = np.array(x0[:3], float)
    z = np.array(x0[3:3 + kd.order], float)
    w = list(x0[3 + kd.order:])                  # delay line, newest first
    for _ in range(n_steps):
        u_new = -(kd.C @ z + kd.D * r * x[0])
        if d == 0:
            u = u_new
        else:
            u = w[-1]
            w = [u_new] + w[:-1]
        z = kd.A @ z + kd.B * r * x[0]
        sol = solve_ivp(lambda t, y: [y[1], y[2], -kappa * y[1] + th * (u - y[2])], (0, T), x,
                        rtol=1e-12, atol=1e-14, method="DOP853")
        x = sol.y[:, -1]
    return np.concatenate([x, z, w])


@pytest.mark.parametrize("kind, method, d", [("hinf", "tustin", 0), ("pd", "zoh", 1),
                                             ("h2", "tustin", 2)])
def test_sampled_loop_matrix_matches_ode_integration(kind, method, d):
    K = make_controller(kind, 400.0)
    kd = discretise_controller(K, 5e-4, method, prewarp_rad_s=400.0 if method == "tustin" else None)
    tau, kappa, r = 1 / 500, 9.0e4, 1.7
    M = sampled_loop_matrix(kd, tau, kappa, stiffness_ratio=r, delay_samples=d)
    rng = np.random.default_rng(1)
    x0 = rng.normal(size=M.shape[0]) * np.concatenate(
        [[1e-6, 1e-4, 1e-1], np.full(kd.order, 1e-6), np.full(d, 1e-1)])
    X = _simulate_sampled(kd, tau, kappa, r, d, x0, 6)
    Y = np.linalg.matrix_power(M, 6) @ x0
    scale = np.abs(Y) + np.max(np.abs(Y)) * 1e-9
    assert np.all(np.abs(X - Y) <= 1e-7 * scale)


def test_sampled_loop_converges_to_continuous_loop():
    # ln(rho(M)) / T -> max Re(eig) of the continuous frozen loop as T -> 0, at first order
    # (the hold adds an effective delay of T/2): halving T halves the error
    K = pd_controller(400.0, 4.0e3)
    tau, kappa = 1 / 500, 8.0e4
    Ac = normal_axis_matrix(K, tau, kappa, stiffness_N_per_m=1.0)
    lam = np.max(np.linalg.eigvals(Ac).real)
    errs = []
    for T in (1e-4, 5e-5, 2.5e-5):
        M = sampled_loop_matrix(discretise_controller(K, T, "tustin"), tau, kappa)
        errs.append(abs(math.log(np.max(np.abs(np.linalg.eigvals(M)))) / T - lam))
    assert errs[-1] < 0.05 * abs(lam)
    assert errs[1] / errs[0] == pytest.approx(0.5, rel=0.1)
    assert errs[2] / errs[1] == pytest.approx(0.5, rel=0.1)


def _mp_rho(M, dps=50):
    with mpmath.workdps(dps):
        return max(abs(x) for x in mpmath.eig(mpmath.matrix(M.tolist()))[0])


def _mp_sampled_loop(kd, tau, kappa, r, d, dps=50):
    """The sampled loop with Φ, Γ from mpmath's 50-digit exponential (independent of arb)."""
    with mpmath.workdps(dps):
        th = mpmath.mpf(1) / mpmath.mpf(tau)
        aug = mpmath.zeros(4, 4)
        aug[0, 1] = aug[1, 2] = 1
        aug[2, 1], aug[2, 2], aug[2, 3] = -mpmath.mpf(kappa), -th, th
        E = mpmath.expm(aug * mpmath.mpf(kd.sample_period_s))
        M = sampled_loop_matrix(kd, tau, kappa, stiffness_ratio=r, delay_samples=d)
        Mm = mpmath.matrix(M.tolist())
        n = kd.order
        for i in range(3):
            for j in range(3):
                Mm[i, j] = E[i, j]
            g = E[i, 3]
            if d == 0:
                Mm[i, 0] += g * (-r * kd.D)
                for k in range(n):
                    Mm[i, 3 + k] = g * (-kd.C[k])
            else:
                Mm[i, 3 + n + d - 1] = g
        return Mm


@pytest.mark.parametrize("kind", ["pd", "hinf"])
def test_certified_box_members_have_mp_spectral_radius_below_one(kind):
    K = make_controller(kind, 400.0)
    c = sampled_certificate(K, TAU, 5e-4, prewarp_rad_s=400.0)
    assert c.status == "certified", c.reason
    kd = discretise_controller(K, 5e-4, "tustin", prewarp_rad_s=400.0)
    rng = np.random.default_rng(5)
    for _ in range(6):
        tau, kap = rng.uniform(*TAU), rng.uniform(*KAP)
        with mpmath.workdps(50):
            ev = mpmath.eig(_mp_sampled_loop(kd, tau, kap, 1.0, 0))[0]
            assert max(abs(x) for x in ev) < 1


def test_unstable_with_witness_checked_in_50_digits():
    K = make_controller("pd", 400.0)
    c = sampled_certificate(K, (1 / 800, 1 / 200), 1e-3, prewarp_rad_s=400.0)
    assert c.status == "unstable"
    w = c.witness
    assert w["modulus_lower"] > 1
    kd = discretise_controller(K, 1e-3, "tustin", prewarp_rad_s=400.0)
    with mpmath.workdps(50):
        ev = mpmath.eig(_mp_sampled_loop(kd, w["tau_m_s"], w["kappa_1_s2"], 1.0, 0))[0]
        rho = max(abs(x) for x in ev)
    assert rho >= w["modulus_lower"]


def test_limit_bracket_is_certified_below_and_unstable_above():
    K = make_controller("pd", 400.0)
    lim = largest_certified_sample_period(K, TAU, rtol=0.05, period_bracket_s=(1e-3, 1.6e-3))
    assert lim.status_above == "unstable"
    lo, hi = lim.bracket_s
    assert lo == lim.sample_period_s and hi <= lo * 1.06
    # independent float check: the survey's largest spectral radius crosses 1 in the bracket
    kd_hi = discretise_controller(K, hi, "tustin")
    w = lim.witness_above
    assert np.max(np.abs(np.linalg.eigvals(sampled_loop_matrix(
        kd_hi, w["tau_m_s"], w["kappa_1_s2"])))) > 1
    assert sampled_certificate(K, TAU, lo).certified


def test_exact_zoh_of_a_fast_tame_differentiator_is_unstable():
    # the step-invariant equivalent of k_d s/(1 + s/delta) with delta T >> 1 is about
    # k_d delta (1 - 1/z): a difference with gain k_d delta instead of k_d / T
    K = make_controller("pd", 400.0)                       # delta = 1000 omega0
    c = sampled_certificate(K, TAU, 2e-4, discretisation="zoh")
    assert c.status == "unstable" and c.witness["modulus_lower"] > 1
    assert sampled_certificate(K, TAU, 2e-4, discretisation="tustin").certified


def test_delay_lowers_the_limit():
    K = make_controller("hinf", 400.0)
    T = 1.0e-3
    assert sampled_certificate(K, TAU, T, prewarp_rad_s=400.0).certified
    assert sampled_certificate(K, TAU, T, prewarp_rad_s=400.0, delay_samples=1).status == \
        "unstable"


def test_stiffness_range_in_the_sampled_certificate():
    # the loop gain scales with K_e: a narrow range certifies (wide ones need many boxes)
    K = make_controller("pd", 400.0)
    rng = (0.995e6, 1.005e6)
    c = sampled_certificate(K, TAU, 5e-4, prewarp_rad_s=400.0, stiffness_range_N_per_m=rng)
    assert c.status == "certified", c.reason
    assert c.stiffness_range_N_per_m == rng
    # and a K_e that destabilises the sampled loop is found: gain x3 at 1.2 ms
    u = sampled_certificate(K, TAU, 1.2e-3, prewarp_rad_s=400.0,
                            stiffness_range_N_per_m=(1e6, 3e6))
    assert u.status == "unstable"
    assert u.witness["stiffness_N_per_m"] > 1e6


@pytest.mark.parametrize("kw, match", [({"sample_period_s": 0.0}, "sample_period_s"),
                                       ({"delay_samples": -1}, "delay_samples"),
                                       ({"discretisation": "euler"}, "discretisation"),
                                       ({"prewarp_rad_s": 1e5}, "prewarp_rad_s")])
def test_bad_sampling_inputs(kw, match):
    args = dict(sample_period_s=1e-3)
    args.update(kw)
    T = args.pop("sample_period_s")
    with pytest.raises(ValueError, match=match):
        sampled_certificate(pd_controller(400.0, 4e5), TAU, T, **args)


def test_budget_probe_stops_early_without_a_stability_claim():
    """The H2 lag-cover design at T_s = 1/4000 s has a near-defective pair of slow
    eigenvalues (|λ| ≈ 1 − 4·10⁻⁶): the probe box of 1/400 of each range is not certified,
    so the certificate answers not_certified at once (no witness, no claim), while the float
    spectral radius stays below 1; a PD with the same budget is certified through the probe."""
    from rtverify.certify import kappa_range_at_stiffness
    from rtverify.refute.candidates import design_h2_lag_cover, design_pd_paper

    h2 = design_h2_lag_cover(200.0)
    args = dict(delay_samples=1, prewarp_rad_s=1000.0, stiffness_range_N_per_m=(1e6, 1e6),
                common=False, probe=True)
    c = sampled_certificate(h2, (1 / 800, 1 / 200), 2.5e-4, **args)
    assert c.status == "not_certified" and c.witness is None
    assert c.reason.startswith("budget probe") and c.boxes == 0
    assert 0.999 < c.max_spectral_radius < 1.0
    k0, k1 = kappa_range_at_stiffness(1e6)
    kd = discretise_controller(h2, 2.5e-4, "tustin", 1000.0)
    for tau in (1 / 800, 1 / 200):
        for kap in (k0, k1):
            M = sampled_loop_matrix(kd, tau, kap, delay_samples=1)
            assert max(abs(np.linalg.eigvals(M))) > 1 - 1e-5
    pd_ = sampled_certificate(design_pd_paper(200.0, 3.0e4), (1 / 800, 1 / 200), 2.5e-4,
                              **args)
    assert pd_.certified and pd_.boxes >= 1
