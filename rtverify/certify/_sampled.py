"""Sampled-data certificates: a digital force controller at period T_s (beyond the paper).

The loop
--------
The force controller K(s) runs at period T_s: its input e_F is sampled at t_j = j T_s, its
output is held (zero-order hold) and, with a computation delay of d samples, the value
computed from the sample at t_j is applied on [t_{j+d}, t_{j+d+1}). The rest of the law
(computed torque, lagged force compensation, trajectory loop) stays continuous. K is
discretised by Tustin's transform s → c (z − 1)/(z + 1) (c = 2/T_s, or ω_p / tan(ω_p T_s/2)
with prewarping at ω_p) or by its exact ZOH equivalent, with python-control's
``sample_system``; an ideal derivative (PD with δ = ∞) is the backward difference
(e_j − e_{j−1})/T_s. The discrete controller's float coefficients are exact binary numbers
and are used as such.

The frozen normal axis between samples (``_linear``, states [x_n, ẋ_n, a_n]) is

    ẋ = A_c x + B_c u,   A_c = [[0, 1, 0], [0, 0, 1], [0, −κ', −θ]],   B_c = [0, 0, θ]ᵀ,

θ = 1/τ_m, with u = −v / K_e,nom held and e_F = K_e x_n (true stiffness K_e = r K_e,nom).
It is discretised exactly: Φ = e^{A_c T_s}, Γ = ∫₀^{T_s} e^{A_c s} ds B_c. With the controller
state scaled by 1/K_e,nom and the delay line w (the last d commands) the sampled loop is
X_{j+1} = M X_j, X = [x, z, w], and it is stable iff M is Schur (spectral radius < 1).

What is proved
--------------
The parameters (θ, k = κ'/r, r) range over a box (r = 1 and k = κ' without a stiffness
range). Each sub-box is passed as arb balls, so the enclosure of e^{[[A_c, B_c],[0, 0]] T_s}
(``lmi.discrete.zoh_enclosure``) and hence of M contains the sampled loop of every member;
``lmi.discrete.schur_certificate`` then proves P ≻ 0 and P − MᵀPM ≻ 0 for the whole ball,
P from the midpoint. Sub-boxes are halved until each is certified (or the budget is used).
This proves *frozen* stability: every constant (τ_m, configuration, K_e) in the box gives a
Schur-stable sampled loop. A time-varying configuration is covered only in the weaker,
sample-wise sense reported as ``common_lyapunov``: when one P certifies every sub-box, the
loop is stable for any sequence of (τ_m, κ', K_e) in the box that is constant over each
sample period; a variation of κ' inside a period is not covered (that needs a rate
argument, not made here). An ``unstable`` answer carries an eigenvalue of the sampled loop
of one member whose arb enclosure lies wholly outside the unit disk.
"""

from __future__ import annotations

import math
import time
from collections import deque
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np
import scipy.linalg as sla

from lmi.discrete import (interval_ball, schur_certificate_taylor,
                          spectral_radius_float, unstable_eigenvalue, working_precision,
                          zoh_enclosure, zoh_enclosure_with_derivatives)
from rtverify.certify._linear import kappa_range
from rtverify.controller import as_force_controller
from rtverify.model import StudyParams

__all__ = ["DiscreteController", "discretise_controller", "sampled_loop_matrix",
           "SampledCertificate", "sampled_certificate", "DISCRETISATION_METHODS",
           "SampleLimit", "largest_certified_sample_period"]

DISCRETISATION_METHODS = ("tustin", "zoh")
_PREC = 128


@dataclass(frozen=True)
class DiscreteController:
    """z_{j+1} = A z_j + B e_j,  v_j = C z_j + D e_j (e in N, v as the continuous K's output).

    Attributes
    ----------
    A, B, C : ndarray
    D : float
    sample_period_s : float
    method : str
    prewarp_rad_s : float or None
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: float
    sample_period_s: float
    method: str
    prewarp_rad_s: float | None = None

    @property
    def order(self) -> int:
        """Number of controller states."""
        return int(self.A.shape[0])


def _check_sampling(sample_period_s, delay_samples, discretisation, prewarp_rad_s):
    try:
        T = float(sample_period_s)
    except (TypeError, ValueError):
        raise TypeError(f"`sample_period_s` must be a real number (s), got "
                        f"{sample_period_s!r}") from None
    if not (math.isfinite(T) and T > 0):
        raise ValueError(f"`sample_period_s` must be finite and > 0 (s), got {sample_period_s!r}")
    if isinstance(delay_samples, bool) or not isinstance(delay_samples, (int, np.integer)) \
            or delay_samples < 0:
        raise ValueError(f"`delay_samples` must be an int >= 0, got {delay_samples!r}")
    if discretisation not in DISCRETISATION_METHODS:
        raise ValueError(f"`discretisation` must be one of {DISCRETISATION_METHODS}, got "
                         f"{discretisation!r}")
    if prewarp_rad_s is not None:
        wp = float(prewarp_rad_s)
        if discretisation != "tustin":
            raise ValueError("`prewarp_rad_s` applies only to discretisation='tustin'")
        if not (0 < wp < math.pi / T):
            raise ValueError(f"`prewarp_rad_s` must be in (0, pi/sample_period_s = "
                             f"{math.pi / T:.6g}) rad/s, got {prewarp_rad_s!r}")
        prewarp_rad_s = wp
    return T, int(delay_samples), prewarp_rad_s


def discretise_controller(controller, sample_period_s: float, discretisation: str = "tustin",
                          prewarp_rad_s: float | None = None) -> DiscreteController:
    """Discrete equivalent of a continuous force controller at period T_s.

    Parameters
    ----------
    controller : ForceController or python-control LTI object
    sample_period_s : float
        T_s (s), > 0.
    discretisation : {'tustin', 'zoh'}
        Tustin (bilinear, optionally prewarped) or the exact zero-order-hold equivalent,
        both by ``control.sample_system``. The ideal-derivative part D_dot s (δ = ∞) becomes
        the backward difference D_dot (e_j − e_{j−1}) / T_s.
    prewarp_rad_s : float, optional
        Tustin prewarping frequency ω_p (rad/s), 0 < ω_p < π/T_s.

    Returns
    -------
    DiscreteController
    """
    import control

    c = as_force_controller(controller)
    T, _, wp = _check_sampling(sample_period_s, 0, discretisation, prewarp_rad_s)
    n = c.order
    if n:
        sysc = control.ss(c.A, c.B.reshape(-1, 1), c.C.reshape(1, -1), [[c.D]])
        kw = {"prewarp_frequency": wp} if wp is not None else {}
        sysd = control.sample_system(sysc, T, method=discretisation, **kw)
        A = np.asarray(sysd.A, float)
        B = np.asarray(sysd.B, float).reshape(-1)
        C = np.asarray(sysd.C, float).reshape(-1)
        D = float(np.asarray(sysd.D, float).reshape(-1)[0])
    else:
        A, B, C, D = np.zeros((0, 0)), np.zeros(0), np.zeros(0), float(c.D)
    if c.D_dot:
        # backward difference: extra state z = e_{j-1}
        g = c.D_dot / T
        A = sla.block_diag(A, np.zeros((1, 1)))
        B = np.concatenate([B, [1.0]])
        C = np.concatenate([C, [-g]])
        D = D + g
    return DiscreteController(A, B, C, D, T, discretisation, wp)


# ----------------------------------------------------------------------------- loop matrices
def _loop_from_blocks(Phi, Gam, kA, kB, kC, kD, r, d, zero, shift, new):
    """Assemble M from Φ (3×3), Γ (3×1) and the discrete controller (generic entries).

    M is affine in (Φ, Γ); ``kA``/``kB`` and ``shift`` (the delay line's ones) are its
    constant part, so passing zeros there (and derivatives of Φ, Γ) gives ∂M/∂p. ``new(n)``
    returns an n × n matrix of zeros; r is the stiffness ratio.
    """
    n = len(kC)
    N = 3 + n + d
    M = new(N)
    # û_j = −(C ẑ_j + D r x_n,j)  (ẑ = z / K_e,nom)
    L = [zero] * N
    L[0] = -(r * kD)
    for i in range(n):
        L[3 + i] = -kC[i]
    for i in range(3):
        for j in range(3):
            M[i, j] = Phi[i, j]
        if d == 0:
            for j in range(N):
                M[i, j] = M[i, j] + Gam[i, 0] * L[j]
        else:
            M[i, 3 + n + d - 1] = Gam[i, 0]
    for i in range(n):
        for j in range(n):
            M[3 + i, 3 + j] = kA[i][j]
        M[3 + i, 0] = kB[i] * r
    if d:
        for j in range(N):
            M[3 + n, j] = L[j]
        for k in range(1, d):
            M[3 + n + k, 3 + n + k - 1] = shift
    return M


def sampled_loop_matrix(kd: DiscreteController, tau_m_s: float, kappa_1_s2: float, *,
                        stiffness_ratio: float = 1.0, delay_samples: int = 0,
                        lag_on_force_compensation: bool = True) -> np.ndarray:
    """Float sampled-loop matrix M (states [x_n, ẋ_n, a_n, z/K_e,nom, w]) of one member.

    Φ, Γ from one ``scipy.linalg.expm`` of the augmented matrix (a diagnostic; the
    certificate uses the ball enclosure).
    """
    th = 1.0 / float(tau_m_s)
    kap = float(kappa_1_s2) if lag_on_force_compensation else 0.0
    T = kd.sample_period_s
    aug = np.zeros((4, 4))
    aug[0, 1] = aug[1, 2] = 1.0
    aug[2, 1], aug[2, 2], aug[2, 3] = -kap, -th, th
    E = sla.expm(aug * T)
    d = int(delay_samples)
    return _loop_from_blocks(E[:3, :3], E[:3, 3:4], kd.A, kd.B, kd.C, kd.D,
                             float(stiffness_ratio), d, 0.0, 1.0, lambda n: np.zeros((n, n)))


class _ArbM:
    """An arb_mat that accepts float entries (for ``_loop_from_blocks``)."""

    def __init__(self, n):
        import flint

        self.m = flint.arb_mat(n, n)

    def __getitem__(self, ij):
        return self.m[ij]

    def __setitem__(self, ij, v):
        import flint

        self.m[ij] = v if isinstance(v, flint.arb) else flint.arb(float(v))


def _arb_ctrl(kd):
    import flint

    A = [[flint.arb(float(x)) for x in row] for row in kd.A]
    return (A, [flint.arb(float(x)) for x in kd.B], [flint.arb(float(x)) for x in kd.C],
            flint.arb(float(kd.D)))


def _plant(theta_b, kappa_b):
    import flint

    A = flint.arb_mat(3, 3)
    A[0, 1] = flint.arb(1)
    A[1, 2] = flint.arb(1)
    A[2, 1] = -kappa_b
    A[2, 2] = -theta_b
    B = flint.arb_mat(3, 1)
    B[2, 0] = theta_b
    return A, B


def _ball_loop(kd, theta_b, kappa_b, r_b, d):
    """Ball enclosure of M for (θ, κ', r) in the given balls."""
    import flint

    A, B = _plant(theta_b, kappa_b)
    Phi, Gam = zoh_enclosure(A, B, kd.sample_period_s)
    kA, kB, kC, kD = _arb_ctrl(kd)
    return _loop_from_blocks(Phi, Gam, kA, kB, kC, kD, r_b, d, flint.arb(0), flint.arb(1),
                             _ArbM).m


def _taylor_loop(kd, box, d, lag):
    """Centre enclosure M0, derivative enclosures over the box and half widths (θ, k, r).

    κ' = r k; ∂M/∂k = r ∂M/∂κ', ∂M/∂r = ∂M/∂r|κ' + k ∂M/∂κ'. Parameters of zero width
    are left out.
    """
    import flint

    ta, tb, ka, kb, ra, rb = box
    c = [0.5 * (ta + tb), 0.5 * (ka + kb), 0.5 * (ra + rb)]
    balls = [interval_ball(ta, tb), interval_ball(ka, kb), interval_ball(ra, rb)]
    w = [float(b.rad().upper()) if not b.is_exact() else 0.0 for b in balls]
    # radius around the exact float centre: widen so that centre ± w covers the box
    w = [max(wi, ci - lo, hi - ci) * (1 + 2.0**-40) if hi > lo else 0.0
         for wi, ci, (lo, hi) in zip(w, c, [(ta, tb), (ka, kb), (ra, rb)])]
    th_b, k_b, r_b = balls
    zero, one = flint.arb(0), flint.arb(1)
    kA, kB, kC, kD = _arb_ctrl(kd)
    zA = [[zero] * kd.order for _ in range(kd.order)]
    zB = [zero] * kd.order
    T = kd.sample_period_s
    # centre
    kap0 = flint.arb(c[1]) * flint.arb(c[2]) if lag else zero
    A0, B0 = _plant(flint.arb(c[0]), kap0)
    Phi0, Gam0 = zoh_enclosure(A0, B0, T)
    M0 = _loop_from_blocks(Phi0, Gam0, kA, kB, kC, kD, flint.arb(c[2]), d, zero, one, _ArbM).m
    # derivatives over the box, as F + Σ u vᵀ (u: an uncertain Γ-column, v: the command row)
    kap_b = k_b * r_b if lag else zero
    A, B = _plant(th_b, kap_b)
    dA_th = [[0, 0, 0], [0, 0, 0], [0, 0, -1]]
    dB_th = [[0], [0], [1]]
    dA_k = [[0, 0, 0], [0, 0, 0], [0, -1, 0]]
    dB_k = [[0], [0], [0]]
    Phi, Gam, dPhi, dGam = zoh_enclosure_with_derivatives(A, B, T, [dA_th, dA_k], [dB_th, dB_k])
    n = kd.order
    N = 3 + n + d
    zC = [zero] * n
    zG = flint.arb_mat(3, 1)
    zPhi = flint.arb_mat(3, 3)

    def col(g):
        u = flint.arb_mat(N, 1)
        for i in range(3):
            u[i, 0] = g[i, 0]
        return u

    def row(rr, Dv, Cv):
        v = flint.arb_mat(1, N)
        v[0, 0] = -(rr * Dv)
        for i in range(n):
            v[0, 3 + i] = -Cv[i]
        return v

    def dterm(dP, dG, rr):
        if d == 0:
            F = _loop_from_blocks(dP, zG, zA, zB, zC, zero, rr, d, zero, zero, _ArbM).m
            return F, [(col(dG), row(rr, kD, kC))]
        # with a delay Γ multiplies a delay-line state: no command row in the Φ/Γ block
        F = _loop_from_blocks(dP, dG, zA, zB, zC, zero, rr, d, zero, zero, _ArbM).m
        return F, []

    def scale(term, a):
        F, pairs = term
        return F * a, [(u * a, v) for u, v in pairs]

    def add(t1, t2):
        return t1[0] + t2[0], t1[1] + t2[1]

    D_th = dterm(dPhi[0], dGam[0], r_b)
    D_kap = dterm(dPhi[1], dGam[1], r_b)
    # ∂M/∂r at fixed κ': the r in the command row (−D r) and in B_d r
    if d == 0:
        F_r = _loop_from_blocks(zPhi, zG, zA, kB, zC, zero, one, d, zero, zero, _ArbM).m
        D_r = (F_r, [(col(Gam), row(one, kD, zC))])
    else:
        F_r = _loop_from_blocks(zPhi, zG, zA, kB, zC, kD, one, d, zero, zero, _ArbM).m
        D_r = (F_r, [])
    ders, widths = [], []
    if w[0] > 0:
        ders.append(D_th); widths.append(w[0])
    if w[1] > 0 and lag:
        ders.append(scale(D_kap, r_b)); widths.append(w[1])
    if w[2] > 0:
        ders.append(add(D_r, scale(D_kap, k_b)) if lag else D_r); widths.append(w[2])
    return M0, ders, widths


# ----------------------------------------------------------------------------- certificate
@dataclass(frozen=True)
class SampledCertificate:
    """Schur stability of the sampled-data loop over τ_m × configuration (× K_e).

    Attributes
    ----------
    status : str
        ``certified`` | ``unstable`` | ``not_certified``.
    tau_interval_s, kappa_interval_1_s2 : (float, float)
    stiffness_range_N_per_m : (float, float) or None
    sample_period_s : float
    delay_samples : int
    discretisation : str
    prewarp_rad_s : float or None
    boxes : int
        Sub-boxes certified (each with its own P).
    common_lyapunov : bool
        One P certifies every sub-box (stability also for parameters switching at the
        sample instants; see the module docstring).
    max_spectral_radius : float
        Float diagnostic: largest spectral radius on a grid of members.
    witness : dict or None
        ``tau_m_s``, ``kappa_1_s2``, ``stiffness_N_per_m``, ``eigenvalue`` (midpoint),
        ``modulus_lower`` (> 1, certified).
    reason : str
    proves : str
    wall_s : float
    """

    status: str
    tau_interval_s: tuple
    kappa_interval_1_s2: tuple
    stiffness_range_N_per_m: tuple | None
    sample_period_s: float
    delay_samples: int
    discretisation: str
    prewarp_rad_s: float | None
    boxes: int = 0
    common_lyapunov: bool = False
    max_spectral_radius: float = math.nan
    witness: dict | None = None
    reason: str = ""
    proves: str = ""
    wall_s: float = 0.0
    details: dict = field(default_factory=dict)

    @property
    def certified(self) -> bool:
        """True when Schur stability on the whole box is proved."""
        return self.status == "certified"

    def as_dict(self) -> dict:
        """JSON-ready dictionary (SI units, non-finite as None)."""
        from rtverify._io import to_jsonable

        return to_jsonable({k: getattr(self, k) for k in (
            "status", "tau_interval_s", "kappa_interval_1_s2", "stiffness_range_N_per_m",
            "sample_period_s", "delay_samples", "discretisation", "prewarp_rad_s", "boxes",
            "common_lyapunov", "max_spectral_radius", "witness", "reason", "proves",
            "wall_s")}, nonfinite_to_none=True)


def _members(tau_pts, kap_fn, K_pts, K_nom):
    """Real members (τ, r, κ', K) for witness searches."""
    out = []
    for K in K_pts:
        for kap in kap_fn(K):
            for t in tau_pts:
                out.append((t, float(K) / K_nom, float(kap), float(K)))
    return out


def sampled_certificate(controller, tau_interval_s: tuple[float, float],
                        sample_period_s: float, *, delay_samples: int = 0,
                        discretisation: str = "tustin", prewarp_rad_s: float | None = None,
                        kappa_interval_1_s2: tuple[float, float] | None = None,
                        stiffness_range_N_per_m: tuple[float, float] | None = None,
                        nominal_stiffness_N_per_m: float | None = None,
                        params: StudyParams | None = None,
                        lag_on_force_compensation: bool = True, max_boxes: int = 400,
                        common: bool = True, probe: bool = False, vertex_sdp: bool = True,
                        _survey_only: bool = False) -> SampledCertificate:
    """Prove the sampled-data loop Schur stable over τ_m × configurations, or find a witness.

    Parameters
    ----------
    controller : ForceController or python-control LTI object
        The continuous force controller (discretised here).
    tau_interval_s : (float, float)
        [τ_a, τ_b] (s), 0 < τ_a ≤ τ_b.
    sample_period_s : float
        T_s (s).
    delay_samples : int
        Computation delay d ≥ 0 (samples).
    discretisation : {'tustin', 'zoh'}
    prewarp_rad_s : float, optional
        Tustin prewarping frequency (rad/s).
    kappa_interval_1_s2 : (float, float), optional
        κ' range (1/s²); default ``kappa_range()`` (not with a stiffness range).
    stiffness_range_N_per_m : (float, float), optional
        True K_e range (N/m); the law keeps the nominal K_e.
    nominal_stiffness_N_per_m : float, optional
        Default ``params.environment.stiffness_N_per_m``.
    params : StudyParams, optional
    lag_on_force_compensation : bool
    max_boxes : int
        Budget of sub-box tests.
    common : bool
        Also test one common P on all sub-boxes.
    probe : bool
        First test one sub-box of 1/``max_boxes`` of each parameter range around the centre
        and answer ``not_certified`` at once when it fails (a budget test: the subdivision
        could not reach such sizes; it decides nothing about stability).
    vertex_sdp : bool
        When the Stein candidate P of a sub-box fails, also try the float vertex SDP
        candidate (``lmi.discrete.schur_certificate_taylor(robust_fallback=)``): fewer
        sub-boxes, but each failed one costs a Clarabel solve (tens of ms to seconds), so
        without it a larger ``max_boxes`` is usually cheaper. What is proved is the same.

    Returns
    -------
    SampledCertificate
    """
    from rtverify.certify._stiffness import (_check_stiffness_range, _check_tau_interval,
                                             _k_range, kappa_range_at_stiffness)

    t0 = time.perf_counter()
    c = as_force_controller(controller)
    T, d, wp = _check_sampling(sample_period_s, delay_samples, discretisation, prewarp_rad_s)
    params = StudyParams() if params is None else params
    ta, tb = _check_tau_interval(tau_interval_s)
    if not isinstance(max_boxes, int) or max_boxes < 1:
        raise ValueError(f"`max_boxes` must be an int >= 1, got {max_boxes!r}")
    K_nom = float(params.environment.stiffness_N_per_m if nominal_stiffness_N_per_m is None
                  else nominal_stiffness_N_per_m)
    kd = discretise_controller(c, T, discretisation, wp)
    lag = lag_on_force_compensation
    if stiffness_range_N_per_m is not None:
        if kappa_interval_1_s2 is not None:
            raise ValueError("`kappa_interval_1_s2` cannot be combined with "
                             "`stiffness_range_N_per_m` (the kappa range follows from K_e)")
        K_lo, K_hi = _check_stiffness_range(stiffness_range_N_per_m)
        k_a, k_b, per_K = _k_range(K_lo, K_hi, K_nom, params)
        r_a, r_b = K_lo / K_nom, K_hi / K_nom
        kap_true = (min(p[1] for p in per_K), max(p[2] for p in per_K))
        members = _members(np.geomspace(ta, tb, 5), lambda K: np.linspace(
            *kappa_range_at_stiffness(K, params), 3), [p[0] for p in per_K], K_nom)
        srange = (K_lo, K_hi)
    else:
        kap_true = tuple(float(x) for x in (kappa_range(params) if kappa_interval_1_s2 is None
                                            else kappa_interval_1_s2))
        if not (0 <= kap_true[0] <= kap_true[1] and math.isfinite(kap_true[1])):
            raise ValueError(f"`kappa_interval_1_s2` must satisfy 0 <= lo <= hi < inf, got "
                             f"{kappa_interval_1_s2!r}")
        k_a, k_b = kap_true
        r_a = r_b = 1.0
        members = _members(np.geomspace(ta, tb, 5), lambda K: np.linspace(k_a, k_b, 5),
                           [K_nom], K_nom)
        srange = None
    if not lag:
        k_a = k_b = 0.0
    common_kw = dict(tau_interval_s=(ta, tb), kappa_interval_1_s2=tuple(kap_true),
                     stiffness_range_N_per_m=srange, sample_period_s=T, delay_samples=d,
                     discretisation=discretisation, prewarp_rad_s=wp)

    def done(status, reason="", **kw):
        return SampledCertificate(status, reason=reason, wall_s=time.perf_counter() - t0,
                                  **common_kw, **kw)

    def witness_at(t, r, kap, K):
        M = sampled_loop_matrix(kd, t, kap, stiffness_ratio=r, delay_samples=d,
                                lag_on_force_compensation=lag)
        if spectral_radius_float(M) <= 1.0:
            return None
        import flint
        with working_precision(_PREC):
            q = Fraction(float(K)) / Fraction(K_nom)
            Mb = _ball_loop(kd, flint.arb(1.0) / flint.arb(float(t)),
                            flint.arb(float(kap)) if lag else flint.arb(0),
                            flint.arb(flint.fmpq(q.numerator, q.denominator)), d)
            ev = unstable_eigenvalue(Mb, prec=_PREC)
        if ev is None:
            return None
        return {"tau_m_s": float(t), "kappa_1_s2": float(kap), "stiffness_N_per_m": float(K),
                "eigenvalue_re": ev["eigenvalue"].real, "eigenvalue_im": ev["eigenvalue"].imag,
                "modulus_lower": ev["modulus_lower"]}

    # float survey of real members; exact witness at the worst ones
    rhos = []
    for t, r, kap, K in members:
        M = sampled_loop_matrix(kd, t, kap, stiffness_ratio=r, delay_samples=d,
                                lag_on_force_compensation=lag)
        rhos.append((spectral_radius_float(M), t, r, kap, K))
    rhos.sort(reverse=True)
    rho_max = rhos[0][0]
    if _survey_only:
        return done("not_certified", "float survey only", max_spectral_radius=rho_max)
    for rho, t, r, kap, K in rhos[:3]:
        if rho <= 1.0:
            break
        w = witness_at(t, r, kap, K)
        if w is not None:
            return done("unstable", _witness_text(w), witness=w, max_spectral_radius=rho_max)

    th_a, th_b = 1.0 / tb, 1.0 / ta          # float; the balls below are widened to cover
    box0 = (th_a * (1 - 2.0**-50), th_b * (1 + 2.0**-50), k_a, k_b, r_a, r_b)
    queue = deque([box0])
    done_boxes = []
    tested = 0
    with working_precision(_PREC):
        if probe and max_boxes > 1:
            # budget probe: a box of 1/max_boxes of every parameter range around the centre;
            # when even that is not certified, subdivision within the budget is hopeless
            # (near-defective eigenvalues close to 1 need boxes far smaller)
            pb = []
            for k in range(3):
                lo, hi = box0[2 * k], box0[2 * k + 1]
                m, h = 0.5 * (lo + hi), 0.5 * (hi - lo) / max_boxes
                pb += [m - h, m + h] if hi > lo else [lo, hi]
            tested += 1
            pc = schur_certificate_taylor(*_taylor_loop(kd, tuple(pb), d, lag), prec=_PREC,
                                          robust_fallback=vertex_sdp)
            if not pc.certified and not pc.reason.startswith("midpoint not Schur"):
                return done("not_certified", "budget probe: the sub-box of 1/"
                            f"{max_boxes} of each parameter range around the centre is not "
                            f"certified ({pc.reason}); subdivision within max_boxes = "
                            f"{max_boxes} cannot reach the sizes needed (no unstable member "
                            "found)", max_spectral_radius=rho_max)
        while queue:
            if tested >= max_boxes:
                return done("not_certified", f"subdivision budget exhausted: {len(done_boxes)} "
                            f"sub-boxes certified, {len(queue)} left after {tested} tests "
                            "(no unstable member found)", boxes=len(done_boxes),
                            max_spectral_radius=rho_max)
            box = queue.popleft()
            tested += 1
            M0, ders, widths = _taylor_loop(kd, box, d, lag)
            cert = schur_certificate_taylor(M0, ders, widths, prec=_PREC,
                                            robust_fallback=vertex_sdp)
            if cert.certified:
                done_boxes.append(box)
                continue
            mid = (0.5 * (box[0] + box[1]), 0.5 * (box[2] + box[3]), 0.5 * (box[4] + box[5]))
            if cert.reason.startswith("midpoint not Schur"):
                t, k, r = 1.0 / mid[0], mid[1], mid[2]
                if srange is None:   # (θ, κ') at the midpoint is a real member
                    w = witness_at(t, 1.0, k, K_nom)
                    if w is not None:
                        return done("unstable", _witness_text(w), witness=w,
                                    boxes=len(done_boxes), max_spectral_radius=rho_max)
            widths = [(box[1] - box[0]) / max(box[1], 1e-300),
                      (box[3] - box[2]) / max(abs(box[3]), 1e-300),
                      (box[5] - box[4]) / max(box[5], 1e-300)]
            # split the parameter with the largest first-order effect ‖w_k ∂M/∂p_k‖
            active = [k for k in range(3) if box[2 * k + 1] > box[2 * k] and (k != 1 or lag)]
            if len(cert.first_order_sizes) == len(active) and active:
                i = active[int(np.argmax(cert.first_order_sizes))]
            else:
                i = int(np.argmax(widths))
            if max(widths) <= 1e-9:
                return done("not_certified", f"a sub-box of relative width {widths[i]:.1e} is "
                            f"not certified ({cert.reason}); no unstable member found",
                            boxes=len(done_boxes), max_spectral_radius=rho_max)
            lo, hi = box[2 * i], box[2 * i + 1]
            m = 0.5 * (lo + hi)
            b1, b2 = list(box), list(box)
            b1[2 * i + 1] = m
            b2[2 * i] = m
            queue.extend([tuple(b1), tuple(b2)])
        common_ok = False
        if common and len(done_boxes) > 1:
            M0, ders, widths = _taylor_loop(kd, box0, d, lag)
            g = schur_certificate_taylor(M0, [], [], prec=_PREC)
            if g.P is not None and g.certified:
                common_ok = all(schur_certificate_taylor(
                    *_taylor_loop(kd, b, d, lag), P=g.P, transform=g.transform,
                    scaling=g.scaling, prec=_PREC, robust_fallback=False).certified
                    for b in done_boxes)
        elif common:
            common_ok = True
    proves = ("every frozen (tau_m, configuration" + (", K_e" if srange else "") +
              ") in the box: the sampled loop is Schur stable (ball-arithmetic discrete "
              "Lyapunov certificate per sub-box)")
    if common_ok:
        proves += ("; one common P: also for parameters switching at the sample instants "
                   "(constant within each sample period)")
    return done("certified", boxes=len(done_boxes), common_lyapunov=common_ok,
                max_spectral_radius=rho_max, proves=proves)


def _witness_text(w):
    return (f"sampled loop eigenvalue {complex(w['eigenvalue_re'], w['eigenvalue_im']):.6g} "
            f"with |lambda| >= {w['modulus_lower']:.6g} > 1 (arb enclosure) at tau_m = "
            f"{w['tau_m_s']:.6g} s, kappa = {w['kappa_1_s2']:.6g} 1/s^2, K_e = "
            f"{w['stiffness_N_per_m']:.6g} N/m")


@dataclass(frozen=True)
class SampleLimit:
    """Largest certified sample period of a design (see :func:`largest_certified_sample_period`).

    Attributes
    ----------
    sample_period_s : float
        Largest T_s found with a ``certified`` sampled loop (s); NaN if none.
    bracket_s : (float, float)
        (certified T_s, not certified T_s) at the end of the bisection.
    status_above : str
        Status at the upper bracket end (``unstable`` or ``not_certified``).
    witness_above : dict or None
        Its witness, if unstable.
    float_limit_s : float
        Float diagnostic: the T_s where the largest spectral radius over the member grid
        crosses 1 (bisection on the float grid), NaN if not bracketed.
    iterations : int
    wall_s : float
    """

    sample_period_s: float
    bracket_s: tuple
    status_above: str
    witness_above: dict | None
    float_limit_s: float
    iterations: int
    wall_s: float

    def as_dict(self) -> dict:
        """JSON-ready dictionary."""
        from rtverify._io import to_jsonable

        return to_jsonable({k: getattr(self, k) for k in (
            "sample_period_s", "bracket_s", "status_above", "witness_above", "float_limit_s",
            "iterations", "wall_s")}, nonfinite_to_none=True)


def largest_certified_sample_period(controller, tau_interval_s: tuple[float, float], *,
                                    delay_samples: int = 0, discretisation: str = "tustin",
                                    prewarp_rad_s: float | None = None,
                                    period_bracket_s: tuple[float, float] = (1e-5, 1e-2),
                                    rtol: float = 0.02, **options) -> SampleLimit:
    """Largest sample period T_s whose sampled loop is certified over τ_m × configurations.

    A geometric bisection (``lmi.bisection.bisect_boundary``) on the predicate "the
    sampled-data certificate is ``certified``" between the ends of ``period_bracket_s``
    (a lower end that is only ``not_certified`` is doubled until it certifies; an
    ``unstable`` lower end ends the search with NaN). The returned T_s is certified; certification is not
    proved monotone in T_s, so "no larger T_s certifies" is not claimed — the upper end
    of the bracket is reported with its own status (an exact witness when ``unstable``).

    Parameters
    ----------
    controller : ForceController or python-control LTI object
    tau_interval_s : (float, float)
    delay_samples, discretisation, prewarp_rad_s
        As in :func:`sampled_certificate`. A prewarping frequency above the Nyquist
        frequency π/T_s of a tested T_s is dropped for that T_s (plain Tustin).
    period_bracket_s : (float, float)
        Search interval (s), 0 < lo < hi.
    rtol : float
        Relative width of the final bracket.
    **options
        Passed to :func:`sampled_certificate` (e.g. ``kappa_interval_1_s2``,
        ``stiffness_range_N_per_m``, ``max_boxes``).

    Returns
    -------
    SampleLimit
    """
    from lmi.bisection import bisect_boundary

    t0 = time.perf_counter()
    lo, hi = (float(x) for x in period_bracket_s)
    if not (0 < lo < hi and math.isfinite(hi)):
        raise ValueError(f"`period_bracket_s` must satisfy 0 < lo < hi < inf (s), got "
                         f"{period_bracket_s!r}")
    if not 0 < rtol < 1:
        raise ValueError(f"`rtol` must be in (0, 1), got {rtol!r}")
    c = as_force_controller(controller)
    options = dict(options, common=False)
    results = {}

    def cert(T):
        if T not in results:
            wp = prewarp_rad_s if (prewarp_rad_s is None or prewarp_rad_s < math.pi / T) else None
            results[T] = sampled_certificate(c, tau_interval_s, T, delay_samples=delay_samples,
                                             discretisation=discretisation, prewarp_rad_s=wp,
                                             **options)
        return results[T]

    def rho_max(T):
        wp = prewarp_rad_s if (prewarp_rad_s is None or prewarp_rad_s < math.pi / T) else None
        return sampled_certificate(c, tau_interval_s, T, delay_samples=delay_samples,
                                   discretisation=discretisation, prewarp_rad_s=wp,
                                   _survey_only=True, **options).max_spectral_radius

    # the lower end: as T_s → 0 every eigenvalue tends to 1 and slow modes make the boxes
    # harder, so a not_certified lower end is moved up (doubling) until one certifies
    n_up = 0
    while not cert(lo).certified:
        r = cert(lo)
        if r.status == "unstable" or 2 * lo >= hi:
            return SampleLimit(math.nan, (math.nan, lo), r.status, r.witness, math.nan,
                               n_up + 1, time.perf_counter() - t0)
        lo *= 2
        n_up += 1
    if cert(hi).certified:
        return SampleLimit(hi, (hi, math.nan), "certified", None, math.nan, 2,
                           time.perf_counter() - t0)
    br = bisect_boundary(lambda T: cert(T).certified, lo, hi, rtol=rtol, geometric=True,
                         ratio_stop=True)
    above = cert(br.hi)
    # float diagnostic: where the survey's spectral radius reaches 1
    f_lo, f_hi = lo, hi
    float_limit = math.nan
    if rho_max(f_hi) > 1.0 > rho_max(f_lo):
        fb = bisect_boundary(lambda T: rho_max(T) < 1.0, f_lo, f_hi, rtol=rtol, geometric=True,
                             ratio_stop=True)
        float_limit = math.sqrt(fb.lo * fb.hi)
    return SampleLimit(br.lo, (br.lo, br.hi), above.status, above.witness, float_limit,
                       br.iterations + 2, time.perf_counter() - t0)
