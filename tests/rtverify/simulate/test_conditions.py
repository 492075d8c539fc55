"""Evaluation conditions in the batched simulator, each against an independent computation:
a piecewise solve_ivp reference with python-control's discretisation, the convergence order
of the sampled loop, the statistics of the injected noise, a direct count of saturations."""

import math

import control
import numpy as np
import pytest

from rtverify.controller import ForceController, pd_controller
from rtverify.design import design_controller
from rtverify.model import EvaluationConditions as EC
from rtverify.simulate import Scenario, SimulationOptions, simulate
from rtverify.simulate._discrete import discretise
from rtverify.simulate._reference import simulate_reference, simulate_sampled_reference

SHORT = SimulationOptions(t_end_s=0.3, t_metric_start_s=0.1)
HINF = design_controller("hinf", 400.0).force_controller
PD = design_controller("pd", 300.0).force_controller
KEYS = ("rms_position_m", "rms_force_N", "rms_position_euclid_m", "max_force_N",
        "deviation_N", "dt_used_s", "rms_drive_command", "rms_noise_drive_command",
        "saturated_samples", "final_state", "late_deviation_N", "twin_diverged_at_s")


def _assert_same(a, i, b, j, what=""):
    for key in KEYS:
        x, y = getattr(a, key)[i], getattr(b, key)[j]
        if key == "final_state":    # z padded to the batch's largest order
            k = 6 + a.scenarios[i].controller.order
            x, y = x[:k], y[:k]
        np.testing.assert_array_equal(x, y, err_msg=f"{key} {what}")
    assert a.status[i] == b.status[j]


def test_paper_conditions_are_bitwise_the_default():
    """Explicit defaults (nominal stiffness, unlimited drives) give the paper's bits."""
    base = simulate([Scenario(PD, 1 / 400)], options=SHORT)
    for c in (EC(), EC(stiffness_N_per_m=1e6), EC(torque_limit=math.inf)):
        _assert_same(base, 0, simulate([Scenario(PD, 1 / 400, conditions=c)], options=SHORT),
                     0, repr(c))


def test_mixed_conditions_batch_equals_one_by_one_bitwise():
    """A batch mixing every condition (noise included) gives every scenario the bits of its
    run alone, in either order: the noise depends on the seed only."""
    conds = [EC(), EC(stiffness_N_per_m=3e5), EC(sample_period_s=1 / 2000, delay_samples=1),
             EC(sample_period_s=1 / 4000, discretisation="zoh", sample_whole_law=True),
             EC(noise_std_N=0.5, seed=3), EC(sample_period_s=1 / 4000, noise_std_N=0.2, seed=5,
                                              torque_limit=(3000.0, 130.0)),
             EC(torque_limit=(3000.0, 130.0), stiffness_N_per_m=2e6)]
    sc = [Scenario(c_, 1 / 400, str(k), cond) for k, cond in enumerate(conds)
          for c_ in (HINF, PD)]
    batch = simulate(sc, options=SHORT)
    rev = simulate(sc[::-1], options=SHORT)
    for i, s in enumerate(sc):
        alone = simulate([s], options=SHORT)
        _assert_same(batch, i, alone, 0, f"alone {i}")
        _assert_same(batch, i, rev, len(sc) - 1 - i, f"reversed {i}")
    assert sc[8].conditions.noisy
    other = simulate([Scenario(sc[8].controller, 1 / 400, "", EC(noise_std_N=0.5, seed=4))],
                     options=SHORT)
    assert other.rms_force_N[0] != batch.rms_force_N[8]


@pytest.mark.parametrize("ctrl", [HINF, PD, ForceController(A=[[-300.0]], B=[1.0], C=[-2e4],
                                                           D=9e4)])
@pytest.mark.parametrize("method, wp", [("tustin", None), ("tustin", 700.0), ("zoh", None)])
def test_discretisation_matches_python_control(ctrl, method, wp):
    """The discrete equivalents equal python-control's ``sample_system`` (frequency response
    on the unit circle, up to the realisation), and prewarped Tustin is exact at ω_p."""
    Ts = 1 / 2000
    dc = discretise(ctrl, Ts, method, wp)
    n = ctrl.order
    sysc = control.ss(ctrl.A, ctrl.B.reshape(n, 1), ctrl.C.reshape(1, n), ctrl.D)
    kw = {"prewarp_frequency": wp} if wp else {}
    sysd = control.sample_system(sysc, Ts, method="bilinear" if method == "tustin" else "zoh",
                                 **kw)
    mine = control.ss(dc.Ad, dc.Bd.reshape(n, 1), dc.Cd.reshape(1, n), dc.Dd, Ts)
    w = np.array([10.0, 300.0, 700.0, 3000.0, 6000.0])
    a = mine(np.exp(1j * w * Ts))
    b = sysd(np.exp(1j * w * Ts))
    np.testing.assert_allclose(a, b, rtol=1e-8)
    if wp:
        np.testing.assert_allclose(mine(np.exp(1j * wp * Ts)), sysc(1j * wp), rtol=1e-8)


@pytest.mark.parametrize("ctrl, cond", [
    (HINF, EC(sample_period_s=1 / 1000, stiffness_N_per_m=5e5)),
    (PD, EC(sample_period_s=1 / 1000, stiffness_N_per_m=5e5)),
    (HINF, EC(sample_period_s=1 / 1000, sample_whole_law=True, prewarp_rad_s=400.0)),
])
def test_sampled_loop_matches_piecewise_reference(ctrl, cond):
    """e_F at the sample instants and the final state agree with one solve_ivp per sampling
    interval (DOP853, rtol 1e-10) and python-control's discretisation."""
    sc = Scenario(ctrl, 1 / 400, "", cond)
    ref = simulate_sampled_reference(sc, t_end_s=0.3)
    assert ref["success"]
    res = simulate([sc], options=SimulationOptions(t_end_s=0.3, t_metric_start_s=0.1,
                                                   record_stride=1))
    assert res.status[0] == "stable"
    m = int(round(cond.sample_period_s / res.dt_used_s[0]))
    eF = res.trajectories["e_force_N"][::m, 0][:len(ref["e_force_N"])]
    scale = np.max(np.abs(ref["e_force_N"]))
    assert np.max(np.abs(eF - ref["e_force_N"])) < 1e-5 * scale
    np.testing.assert_allclose(res.final_state[0, :4], ref["final_state"], atol=1e-8)


@pytest.mark.parametrize("ke", [3e5, 1.5e6])
def test_true_stiffness_matches_solve_ivp(ke):
    """Continuous law, surface stiffness ≠ the nominal 10⁶ N/m the law divides by: RMS errors
    agree with the adaptive reference (its contact force and initial penetration use K_e,
    its law the nominal value) to 10⁻⁵ relative."""
    ctrl = pd_controller(300.0, 1e3)     # non-stiff, so the explicit reference is cheap
    sc = Scenario(ctrl, 1 / 400, "", EC(stiffness_N_per_m=ke))
    ref = simulate_reference(sc, t_end_s=1.2, t_metric_start_s=0.2, method="DOP853",
                             rtol=1e-9, atol=1e-12)
    res = simulate([sc], options=SimulationOptions(t_end_s=1.2, t_metric_start_s=0.2))
    assert ref["success"] and res.stable[0]
    for key in ("rms_position_m", "rms_force_N", "rms_position_euclid_m"):
        assert getattr(res, key)[0] == pytest.approx(ref[key], rel=1e-5), key
    nominal = simulate([Scenario(ctrl, 1 / 400)], options=SimulationOptions(t_end_s=1.2,
                                                                           t_metric_start_s=0.2))
    assert abs(res.rms_force_N[0] / nominal.rms_force_N[0] - 1) > 5e-5   # beyond the agreement


def test_sampled_loop_converges_to_continuous_at_order_one():
    """T_s → 0: max |e_F,sampled − e_F,continuous| at common instants halves with T_s
    (zero-order hold: a delay of T_s/2, order 1); measured orders 1.09 and 1.05."""
    ctrl = pd_controller(300.0, math.inf)
    opt = SimulationOptions(t_end_s=0.25, t_metric_start_s=0.1, dt_s=1 / 16000,
                            record_stride=1)
    cont = simulate([Scenario(ctrl, 1 / 400)], options=opt)
    t_c = cont.trajectories["t_s"]
    e_c = cont.trajectories["e_force_N"][:, 0]
    errs = []
    Ts_list = [1 / 2000, 1 / 4000, 1 / 8000]   # 1/1000 s is not yet asymptotic (order 1.5)
    sampled = simulate([Scenario(ctrl, 1 / 400, "", EC(sample_period_s=T)) for T in Ts_list],
                       options=opt)
    for i, T in enumerate(Ts_list):
        t_s = sampled.trajectories["t_s"]
        t_i = t_s if t_s.ndim == 1 else t_s[:, i]
        e_i = sampled.trajectories["e_force_N"][:, i]
        step = int(round((1 / 1000) / (t_c[1] - t_c[0])))
        common = t_c[::step]
        j = np.searchsorted(t_i, common - 1e-12)
        assert np.allclose(t_i[j], common, atol=1e-12)
        errs.append(np.max(np.abs(e_i[j] - e_c[::step])))
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all((0.9 < orders) & (orders < 1.15)), (errs, orders)
    assert abs(orders[-1] - 1) < abs(orders[0] - 1)      # approaching 1


def test_injected_noise_statistics():
    """The noise the controller reads (measured − true force error = −n·w) has mean 0, std
    σ and the spectrum of a white sequence held over T_n, within the statistical error."""
    sigma, Tn = 0.5, 4e-4
    opt = SimulationOptions(t_end_s=2.0, t_metric_start_s=1.0, dt_s=1e-4, record_stride=1)
    res = simulate([Scenario(HINF, 1 / 400, "", EC(noise_std_N=sigma, noise_sample_period_s=Tn,
                                                   seed=11))], options=opt)
    tr = res.trajectories
    h = res.dt_used_s[0]
    m = int(round(Tn / h))
    x = (tr["e_force_measured_N"] - tr["e_force_N"])[:-1, 0]
    assert m == 4 and np.isfinite(x).all()
    held = x[::m]                               # one value per noise sample
    M = held.size
    # held over T_n (n turns with the contact point: |ṅ| T_n ≈ 3·10⁻³)
    assert np.allclose(x.reshape(-1, m), held[:, None], rtol=0, atol=1e-2 * sigma)
    assert abs(held.mean()) < 4 * sigma / math.sqrt(M)
    assert abs(held.std() / sigma - 1) < 4 / math.sqrt(2 * M)
    # band powers of the periodogram against σ² h (1/m) |sin(π f m h)/sin(π f h)|²
    f = np.fft.rfftfreq(x.size, h)[1:]
    pxx = (np.abs(np.fft.rfft(x)) ** 2)[1:] * 2 * h / x.size
    S = 2 * sigma**2 * h / m * (np.sin(math.pi * f * m * h) / np.sin(math.pi * f * h)) ** 2
    edges = np.array([0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0]) / Tn
    for lo, hi in zip(edges[:-1], edges[1:]):
        band = (f >= lo) & (f < hi)
        k = band.sum()
        ratio = pxx[band].sum() / S[band].sum()
        assert abs(ratio - 1) < 5 / math.sqrt(k), (lo, hi, ratio)
    assert res.rms_noise_drive_command[0, 0] > 0


def test_saturation_count_and_rms_command_are_direct_counts():
    """saturated_samples equals the recorded commands at the limit; rms_drive_command equals
    the trapezoidal RMS of the recorded commands; the first saturation is where the
    unlimited run first exceeds the limit."""
    L = (1e4, 105.0)
    opt = SimulationOptions(t_end_s=0.5, t_metric_start_s=0.2, record_stride=1)
    sc = [Scenario(HINF, 1 / 400, "", EC(torque_limit=L)), Scenario(HINF, 1 / 400)]
    res = simulate(sc, options=opt)
    tau = res.trajectories["drive_command"]
    lim = np.abs(tau[:, 0, 1]) >= L[1]
    assert res.saturated_samples[0, 1] == lim.sum() > 0
    assert res.saturated_samples[0, 0] == 0 and res.saturated_samples[1].sum() == 0
    assert np.all(np.abs(tau[:, 0, 1]) <= L[1])
    first = np.argmax(lim)
    assert np.argmax(np.abs(tau[:, 1, 1]) > L[1]) == first
    t = res.trajectories["t_s"]
    win = t >= 0.2 - 1e-12
    for i in range(2):
        for d in range(2):
            direct = math.sqrt(np.trapezoid(tau[win, i, d] ** 2, t[win]) / (0.5 - 0.2))
            assert res.rms_drive_command[i, d] == pytest.approx(direct, rel=1e-12)


def test_noise_with_the_ideal_pd_in_continuous_time_is_refused():
    with pytest.raises(ValueError, match="ideal PD"):
        simulate([Scenario(pd_controller(300.0, math.inf), 1 / 400, "",
                           EC(noise_std_N=0.1))], options=SHORT)
    # sampled, the ideal derivative is a backward difference and the noise is allowed
    res = simulate([Scenario(pd_controller(300.0, math.inf), 1 / 400, "",
                             EC(noise_std_N=0.1, sample_period_s=1 / 4000))], options=SHORT)
    assert np.isfinite(res.rms_noise_drive_command[0]).all()


def test_bad_conditions_in_a_scenario():
    with pytest.raises(TypeError, match="conditions"):
        Scenario(PD, 1 / 400, "", {"noise_std_N": 1.0})
    with pytest.raises(ValueError, match="sample_period_s"):
        simulate([Scenario(PD, 1 / 400, "", EC(sample_period_s=0.5))], options=SHORT)


def _linear_noise_rms(ctrl, params, tau_m, Ts, sigma):
    """RMS of the noise-caused drive command of the linearised sampled loop (discrete
    Lyapunov equation), whole law sampled, noise held over T_s, at the held equilibrium.

    Plant (q, q̇, f) linearised by central differences of the model functions and
    discretised exactly over T_s under the held τ; law τ = τ0(q, q̇) + b v − Jᵀ w,
    e = e_F(q, q̇) − n·w linearised from ``loop_signals``."""
    from scipy.linalg import expm, solve_discrete_lyapunov

    from rtverify.closedloop import loop_signals
    from rtverify.model import contact_force, forward_kinematics, jacobian, joint_acceleration
    from rtverify.simulate import initial_state

    q0, qd0 = initial_state(params)
    env = params.environment

    def law(X):
        s = loop_signals(0.0, X[None, 0:2], X[None, 2:4], params)
        return s.tau0[0], s.b[0], s.e_force_N[0]

    def plant(X, tau):
        q, qd, f = X[0:2], X[2:4], X[4:6]
        Fe = contact_force(forward_kinematics(q), env)
        return np.concatenate([qd, joint_acceleration(q, qd, f, Fe, params.robot),
                               (tau - f) / tau_m])

    tau0, b0, _ = law(np.concatenate([q0, qd0, [0.0, 0.0]]))
    X0 = np.concatenate([q0, qd0, tau0])
    eps = np.array([1e-9, 1e-9, 1e-7, 1e-7, 1e-4, 1e-4])
    Ac = np.zeros((6, 6)); Tx = np.zeros((2, 6)); Ex = np.zeros(6)
    for k in range(6):
        d = np.zeros(6); d[k] = eps[k]
        Ac[:, k] = (plant(X0 + d, tau0) - plant(X0 - d, tau0)) / (2 * eps[k])
        tp, _, ep = law(X0 + d)
        tm, _, em = law(X0 - d)
        Tx[:, k] = (tp - tm) / (2 * eps[k]); Ex[k] = (ep - em) / (2 * eps[k])
    Mc = np.zeros((8, 8)); Mc[:6, :6] = Ac; Mc[:6, 6:] = np.vstack([np.zeros((4, 2)),
                                                                    np.eye(2) / tau_m])
    E = expm(Mc * Ts)
    Phi, Gam = E[:6, :6], E[:6, 6:]
    sysd = control.sample_system(control.ss(ctrl.A, ctrl.B.reshape(-1, 1),
                                            ctrl.C.reshape(1, -1), ctrl.D), Ts, "bilinear")
    Ad, Bd, Cd, Dd = (np.asarray(m, float) for m in (sysd.A, sysd.B[:, 0], sysd.C[0], sysd.D))
    Dd = float(Dd.item())
    n = ctrl.order
    nrm = np.array([math.cos(params.task.phase0_rad), math.sin(params.task.phase0_rad)])
    KX = Tx + np.outer(b0, Dd * Ex)
    Kx = np.outer(b0, Cd)
    Kw = -jacobian(q0).T - np.outer(b0, Dd * nrm)
    A = np.zeros((6 + n, 6 + n))
    A[:6, :6] = Phi + Gam @ KX; A[:6, 6:] = Gam @ Kx
    A[6:, :6] = np.outer(Bd, Ex); A[6:, 6:] = Ad
    Nw = np.vstack([Gam @ Kw, -np.outer(Bd, nrm)])
    assert max(abs(np.linalg.eigvals(A))) < 1
    P = solve_discrete_lyapunov(A, sigma**2 * Nw @ Nw.T, method="bilinear")
    K = np.hstack([KX, Kx])
    return np.sqrt(np.diag(K @ P @ K.T + sigma**2 * Kw @ Kw.T))


def test_noise_induced_drive_command_matches_the_discrete_lyapunov_rms():
    """Held reference, whole law sampled at 2 kHz, σ = 0.05 N: the RMS of τ − τ_twin over
    4 s × 4 seeds equals the stationary RMS of the linearised sampled loop within 4
    standard errors of the seed-to-seed spread (observed ≈ 0.2 %, standard error ≈ 2 %)."""
    from rtverify.model import StudyParams, TaskParams

    params = StudyParams(task=TaskParams(angular_rate_rad_s=0.0, phase0_rad=-math.pi / 4))
    Ts, sigma = 1 / 2000, 0.05
    pred = _linear_noise_rms(PD, params, 1 / 400, Ts, sigma)
    sc = [Scenario(PD, 1 / 400, "", EC(sample_period_s=Ts, sample_whole_law=True,
                                       noise_std_N=sigma, seed=s)) for s in range(4)]
    res = simulate(sc, params, SimulationOptions(t_end_s=5.0, t_metric_start_s=1.0))
    assert list(res.status) == ["stable"] * 4
    ms = res.rms_noise_drive_command ** 2
    mean = ms.mean(axis=0)
    se = ms.std(axis=0, ddof=1) / math.sqrt(len(sc))
    assert np.all(np.abs(mean - pred**2) < 4 * se), (np.sqrt(mean) / pred, se / mean)
    assert np.all(se / mean < 0.05)


def test_shared_noise_free_twins_give_every_run_its_own_bits():
    """Noisy runs that differ only in the noise (σ, seed) share one noise-free twin in a
    batch; every output equals that of the run alone (which integrates its own twin), also
    when the shared twin diverges."""
    from rtverify.simulate._simulate import _twin_groups

    base = dict(sample_period_s=1 / 2000, delay_samples=1, torque_limit=(3000.0, 130.0))
    fast = design_controller("pd", 2000.0).force_controller   # unstable when sampled
    sc = [Scenario(c_, tau, f"{k}", EC(noise_std_N=s, seed=seed, **base))
          for k, (c_, tau) in enumerate([(HINF, 1 / 400), (PD, 1 / 800), (fast, 1 / 200)])
          for s in (0.2, 1.0) for seed in (1, 2)]
    sc.append(Scenario(PD, 1 / 800, "no noise", EC(**base)))
    batch = simulate(sc, options=SHORT)
    for i, s in enumerate(sc):
        _assert_same(batch, i, simulate([s], options=SHORT), 0, f"alone {i}")
    assert np.isnan(batch.twin_diverged_at_s[:8]).all()
    assert not np.isnan(batch.twin_diverged_at_s[8:12]).any()
    # the grouping itself: three groups of four, the noise-free run in none
    m_n = np.array([4] * 12 + [0])
    keys = np.repeat(np.arange(3), 4).tolist() + [0]
    g, rep = _twin_groups(m_n, np.array(keys, float)[:, None])
    assert g.tolist() == [0] * 4 + [1] * 4 + [2] * 4 + [-1]
    assert rep.tolist() == [0, 4, 8]
