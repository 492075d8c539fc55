"""Refutation candidates: designs that might beat the paper's PD, in a registry users can extend.

Each candidate is a design function ``design(**params) -> ForceController | DesignResult``
plus the parameter sets at which the refutation study evaluates it, registered under a name
so that users can add their own::

    from rtverify.refute import Candidate, register_candidate
    register_candidate(Candidate("my_design", "my design", "classical", my_design,
                                 grid=({"omega0_rad_s": 300.0},)))

The study (:func:`rtverify.refute.run_refutation`) designs every member, certifies it (analytic lag
margin and LMI) and simulates it; nothing a candidate says about itself is trusted.

Families and what they know about the drive lag 1/(τ_m s + 1), τ_m ∈ [1/800, 1/200] s:

``pd`` (baseline)
    The paper's PD, k_p = ω0², k_d = 2 ω0, tame differentiator pole δ.
``pd_free`` (baseline, stronger)
    PD with free gains (k_p, k_d), tuned by Nelder–Mead on the surrogate below.
``hinf_lag_cover``
    H∞ mixed sensitivity on 1/s² with W3 = c τ_c s/(τ_c s + 1), the multiplicative cover of
    the lag for every τ ∈ [0, τ_c] (|1/(τ s + 1) − 1| ≤ |W3(jω)| for all ω); W1 the paper's.
``hinf_nominal_lag``
    H∞ with the paper's weights on the design plant 1/(s²(τ_d s + 1) + τ_d κ s) that contains
    the lag (and the lagged force compensation, κ = K_e/m_n) at a design τ_d.
``h2_lag_cover``
    Genuine H2 (slycot sb10hd) with a strictly proper W1 (well posed, D11 = 0) and the lag
    cover as W3.
``pd_lag``
    PD times a lag (low-frequency boost β, or an integrator for β = ∞): classical loop
    shaping.
``fixed_order_opt``
    A 2nd/3rd-order controller PD·Π (s + z_i)/(s + p_i) whose gains are tuned by
    Nelder–Mead to minimise the surrogate worst-case RMS force error subject to the
    certified lag margin τ_max ≥ safety / 200 s.

The surrogate: the normal force error is, to a very good approximation (checked against the
simulation, harmonic by harmonic), the response of the frozen linear normal-axis loop to a
1-periodic disturbance that does not depend on the force controller:
E_k = D_k(τ) H_K(j k 2π), H_K = d_K / (s² d_K + n_K + τ (s³ + κ s) d_K) with K = n_K/d_K,
so RMS² ≈ 2 Σ_k |D_k|² |H_K(j 2π k)|². ``DEFAULT_DISTURBANCE`` holds |D_k| per unit τ_m
(N/s² per s, see ``DEFAULT_DISTURBANCE``), extracted from a PD simulation; the study recomputes it
and passes it to the designs that take a ``disturbance`` argument.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Callable

import control
import numpy as np

from lmi.bisection import bisect_boundary
from rtverify.certify import controller_polynomials, kappa_range, lag_margin
from rtverify.controller import ForceController, pd_controller
from rtverify.controller import as_force_controller as _coerce_controller

__all__ = ["Candidate", "register_candidate", "unregister_candidate", "get_candidate",
           "candidate_names", "registry", "as_force_controller",
           "design_pd_paper", "design_pd_free", "design_pd_lag", "design_hinf_lag_cover",
           "design_hinf_nominal_lag", "design_h2_lag_cover", "design_fixed_order_opt",
           "surrogate_rms_force", "closed_loop_bandwidth", "pd_controller_free", "DEFAULT_DISTURBANCE", "TAU_RANGE_S", "BANDWIDTH_CAP_RAD_S", "DYNAMIC_DELTA_RAD_S",
           "pd_lag_controller", "fixed_order_controller"]

#: The drive time-constant interval of the criterion (s).
TAU_RANGE_S = (1.0 / 800.0, 1.0 / 200.0)
#: (k, |D_k|/τ_m) for harmonics k = 1…20 of the 1 Hz task: the equivalent disturbance of the
#: normal axis (N/s² per s of τ_m; E_k = D_k H_K in N), extracted from the simulated PD
#: ω0 = 400 rad/s, δ = 10⁶ rad/s, τ_m = 1/200 s. D_k/τ_m agrees to < 3 % for k ≤ 10 across
#: ω0 ∈ {300, 400, 480} and τ_m ∈ {1/800, 1/200}; the study recomputes it.
DEFAULT_DISTURBANCE = (
    (1, 6.01e+07), (2, 6.73e+07), (3, 5.82e+07), (4, 2.53e+07), (5, 1.24e+07), (6,
    8.02e+06), (7, 5.47e+06), (8, 3.79e+06), (9, 2.64e+06), (10, 1.81e+06), (11, 1.22e+06),
    (12, 7.98e+05), (13, 5.11e+05), (14, 3.19e+05), (15, 1.95e+05), (16, 1.17e+05), (17,
    6.86e+04), (18, 3.95e+04), (19, 2.23e+04), (20, 1.24e+04),
)


#: Tame-differentiator pole (rad/s) of the PD-based dynamic candidates. 3·10⁴ rather than the
#: paper PD's 10⁶: with a slow lag pole (~1–10 rad/s) beside δ = 10⁵…10⁶ rad/s the LMI
#: certificate's solver fails (time scales spread over > 10⁵); at 3·10⁴ it certifies. The PD
#: baseline is offered the same δ in its grid, so no family gains from the choice.
DYNAMIC_DELTA_RAD_S = 3.0e4

#: Bandwidth cap (rad/s) of the bandwidth-limited members of the optimised families: about
#: the bandwidth 2.03 ω0 of the best certified paper PD (ω0 ≈ 480 rad/s).
BANDWIDTH_CAP_RAD_S = 1000.0


# ============================================================================ registry
@dataclass(frozen=True)
class Candidate:
    """A refutation candidate: a design function and the parameter sets to evaluate.

    Parameters
    ----------
    name : str
        Registry key (also used in tables); letters, digits and ``_``.
    label : str
        Human-readable name shown in the report's tables and figures (plain Unicode text,
        e.g. ``"H∞, W₃ = lag cover"``; the LaTeX writer maps the symbols to math).
    family : str
        ``"pd"``, ``"hinf"``, ``"h2"``, ``"classical"`` or ``"optimised"`` (free text).
    design : callable
        ``design(**params) -> ForceController | DesignResult``.
    grid : tuple of dict
        Parameter sets (keyword arguments of ``design``) evaluated by the study.
    edge : dict or None
        Optional search for the most aggressive member: ``{"knob": name, "lo": a, "hi": b,
        "base": {...}, "safety": (1.002, 1.1)}`` — the study bisects ``knob`` (log scale) for
        the value at which the certified margin equals safety × τ_hi, for each safety.
    baseline : bool
        The PD of the paper (the baseline of the verdict).
    description : str
        One sentence: what the design knows about the lag.
    """

    name: str
    label: str
    family: str
    design: Callable
    grid: tuple = ()
    edge: dict | None = None
    baseline: bool = False
    description: str = ""

    def __post_init__(self) -> None:
        if not self.name or not all(c.isalnum() or c == "_" for c in self.name):
            raise ValueError(f"`name` must be non-empty and contain only letters, digits and "
                             f"'_', got {self.name!r}")
        if not callable(self.design):
            raise TypeError("`design` must be callable: design(**params) -> ForceController")
        grid = tuple(dict(g) for g in self.grid)
        for i, g in enumerate(grid):
            if not all(isinstance(k, str) for k in g):
                raise TypeError(f"`grid[{i}]` must have string keys")
        if not grid and self.edge is None:
            raise ValueError(f"candidate {self.name!r} needs a non-empty `grid` or an `edge`")
        if self.edge is not None:
            missing = {"knob", "lo", "hi"} - set(self.edge)
            if missing:
                raise ValueError(f"`edge` is missing {sorted(missing)}")
            if not 0 < float(self.edge["lo"]) < float(self.edge["hi"]):
                raise ValueError("`edge` must satisfy 0 < lo < hi")
        object.__setattr__(self, "grid", grid)


_REGISTRY: dict[str, Candidate] = {}


def register_candidate(candidate: Candidate, *, replace: bool = False) -> Candidate:
    """Add a candidate to the registry (``replace=True`` to overwrite a name)."""
    if not isinstance(candidate, Candidate):
        raise TypeError(f"`candidate` must be a Candidate, got {type(candidate).__name__}")
    if candidate.name in _REGISTRY and not replace:
        raise ValueError(f"candidate {candidate.name!r} is already registered "
                         "(pass replace=True)")
    _REGISTRY[candidate.name] = candidate
    return candidate


def unregister_candidate(name: str) -> None:
    """Remove a candidate from the registry (KeyError if absent)."""
    del _REGISTRY[name]


def get_candidate(name: str) -> Candidate:
    """The registered candidate ``name``."""
    try:
        return _REGISTRY[name]
    except KeyError:
        raise KeyError(f"unknown candidate {name!r}; registered: {sorted(_REGISTRY)}") from None


def candidate_names() -> list[str]:
    """Registered names, sorted."""
    return sorted(_REGISTRY)


def registry() -> dict[str, Candidate]:
    """A copy of the registry."""
    return dict(_REGISTRY)


def as_force_controller(result, name: str = "candidate") -> ForceController:
    """ForceController from what a design returned.

    A ``ForceController`` or a design result (``force_controller`` attribute) is taken as it
    is; a ``control.StateSpace`` / ``TransferFunction`` or an ``(A, B, C, D)`` tuple is
    coerced by :func:`rtverify.controller.as_force_controller` under ``name``.

    Raises
    ------
    TypeError, ValueError
        As :func:`rtverify.controller.as_force_controller` (unsupported type; MIMO, improper
        or discrete-time system).
    """
    if isinstance(result, ForceController):
        return result
    fc = getattr(result, "force_controller", None)
    if isinstance(fc, ForceController):
        return fc
    return _coerce_controller(result, name=name)


# ============================================================================ helpers
def _check_pos(name, x, allow_inf=False):
    x = float(x)
    if not (x > 0 and (math.isfinite(x) or (allow_inf and x == math.inf))):
        raise ValueError(f"`{name}` must be {'> 0' if allow_inf else 'finite and > 0'}, "
                         f"got {x!r}")
    return x


def _fc_from_tf(num, den, name) -> ForceController:
    """ForceController of a proper SISO K = num/den (descending coefficients)."""
    num = np.trim_zeros(np.atleast_1d(np.asarray(num, float)), "f")
    den = np.trim_zeros(np.atleast_1d(np.asarray(den, float)), "f")
    if num.size > den.size:
        raise ValueError("controller must be proper")
    sys = control.ss(control.tf(num, den))
    if sys.nstates:
        A, B, C = np.asarray(sys.A), np.asarray(sys.B), np.asarray(sys.C)
        # power-of-two diagonal balancing for a well-scaled realisation
        from scipy.linalg import matrix_balance
        _, (d, _) = matrix_balance(A, permute=False, separate=True)
        A = A * d[None, :] / d[:, None]
        B = B / d[:, None]
        C = C * d[None, :]
        sys = control.ss(A, B, C, sys.D)
    return ForceController.from_statespace(sys, name=name)


def _pd_tf(kp, kd, delta):
    """num, den of k_p + k_d δ s/(s + δ) (δ = ∞: k_p + k_d s is not proper; use 1e9)."""
    d = 1e9 if math.isinf(delta) else delta
    return np.array([kp + kd * d, kp * d]), np.array([1.0, d])


def pd_lag_controller(kp: float, kd: float, delta_rad_s: float, zeros_rad_s=(), poles_rad_s=(),
                      name: str = "pd_lag") -> ForceController:
    """K(s) = (k_p + k_d δ s/(s + δ)) · Π (s + z_i)/(s + p_i), p_i ≥ 0 (p_i = 0: integrator).

    Parameters
    ----------
    kp : float
        Proportional gain (1/s²), > 0.
    kd : float
        Derivative gain (1/s), ≥ 0.
    delta_rad_s : float
        Tame-differentiator pole δ (rad/s).
    zeros_rad_s, poles_rad_s : sequence of float
        Lag factors (rad/s); same length; z_i > 0, p_i ≥ 0.

    Returns
    -------
    ForceController
        Order 1 + len(zeros).
    """
    if len(zeros_rad_s) != len(poles_rad_s):
        raise ValueError("`zeros_rad_s` and `poles_rad_s` must have the same length")
    num, den = _pd_tf(float(kp), float(kd), float(delta_rad_s))
    for z, p in zip(zeros_rad_s, poles_rad_s):
        if not (z > 0 and p >= 0):
            raise ValueError(f"lag factor needs z > 0, p >= 0, got z={z!r}, p={p!r}")
        num = np.polymul(num, [1.0, float(z)])
        den = np.polymul(den, [1.0, float(p)])
    return _fc_from_tf(num, den, name)


fixed_order_controller = pd_lag_controller


# ============================================================================ surrogate
@functools.lru_cache(maxsize=1)
def _kappa_interval():
    """κ' = K_e/m_n over the circle (1/s²) of the default study (the one definition)."""
    return tuple(kappa_range())


def surrogate_rms_force(controller: ForceController, disturbance=DEFAULT_DISTURBANCE, *,
                        taus_s=(TAU_RANGE_S[0], 0.5 * sum(TAU_RANGE_S), TAU_RANGE_S[1]),
                        kappa_1_s2: float | None = None) -> float:
    """Worst-case (over τ_m) predicted RMS normal force error (N) of the linear loop.

    Parameters
    ----------
    controller : ForceController
    disturbance : sequence of (k, |D_k| per unit τ_m) or dict τ_m -> sequence
        Harmonic amplitudes of the equivalent disturbance (see module docstring). A dict
        gives one spectrum per τ_m (its keys are then the τ grid).
    taus_s : sequence of float
        τ_m values (s) used when ``disturbance`` is a single spectrum scaled by τ_m.
    kappa_1_s2 : float, optional
        κ' of the lagged compensation term (1/s²); default the middle of the range.

    Returns
    -------
    float
        max over τ_m of sqrt(2 Σ_k |D_k|² |H_K(j 2πk)|²) (N); inf if the nominal loop is
        not stable.
    """

    num, den = controller_polynomials(controller)
    kap = 0.5 * sum(_kappa_interval()) if kappa_1_s2 is None else float(kappa_1_s2)
    if isinstance(disturbance, dict):
        spectra = [(float(t), [(int(k), float(a)) for k, a in d]) for t, d in disturbance.items()]
    else:
        spec = [(int(k), float(a)) for k, a in disturbance]
        spectra = [(float(t), [(k, a * t) for k, a in spec]) for t in taus_s]
    worst = 0.0
    for tau, spec in spectra:
        ks = np.array([k for k, _ in spec], float)
        amp = np.array([a for _, a in spec], float)
        s = 1j * 2.0 * math.pi * ks
        dk = np.polyval(den, s)
        p = s * s * dk + np.polyval(num, s) + tau * (s**3 + kap * s) * dk
        H = np.abs(dk / p)
        worst = max(worst, float(np.sqrt(2.0 * np.sum((amp * H) ** 2))))
    return worst


def closed_loop_bandwidth(controller: ForceController) -> float:
    """Bandwidth ω_b (rad/s) of the design loop T = K/(s² + K), the paper's definition.

    The largest ω with |T(jω)| ≥ max |T| / √2, on a log grid 10⁻¹…10⁷ rad/s refined by
    bisection. inf if |T| has not dropped below the level at 10⁷ rad/s.
    """

    num, den = controller_polynomials(controller)

    def mag(w):
        s = 1j * np.asarray(w, float)
        n = np.polyval(num, s)
        return np.abs(n / (s * s * np.polyval(den, s) + n))

    w = np.logspace(-1, 7, 1601)
    m = mag(w)
    level = m.max() / math.sqrt(2.0)
    above = np.nonzero(m >= level)[0]
    i = int(above[-1])
    if i == w.size - 1:
        return math.inf
    br = bisect_boundary(lambda x: mag(x) >= level, w[i], w[i + 1], max_iter=50, geometric=True)
    return float(br.lo)


def _margin(controller: ForceController, n_kappa: int = 5) -> float:
    """Float lag margin (s), minimum over ``n_kappa`` configurations (optimiser use only)."""

    worst = math.inf
    for kap in np.linspace(*_kappa_interval(), n_kappa):
        m = lag_margin(controller, float(kap), certify=False)
        if m.status == "unstable_nominal":
            return 0.0
        worst = min(worst, m.tau_max_s)
    return worst


# ============================================================================ PD family
def design_pd_paper(omega0_rad_s: float, delta_rad_s: float = 1.0e6) -> ForceController:
    """The paper's PD: k_p = ω0², k_d = 2 ω0, tame differentiator pole δ (rad/s; inf ideal)."""
    return pd_controller(_check_pos("omega0_rad_s", omega0_rad_s),
                         _check_pos("delta_rad_s", delta_rad_s, allow_inf=True))


def _nelder_mead(fun, x0, *, max_iter=400, xatol=1e-3, fatol=1e-4):
    from scipy.optimize import minimize

    res = minimize(fun, np.asarray(x0, float), method="Nelder-Mead",
                   options={"maxiter": max_iter, "xatol": xatol, "fatol": fatol,
                            "adaptive": True})
    return res


def _penalised(controller_of, disturbance, tau_target, bandwidth_max=None):
    def cost(x):
        try:
            c = controller_of(x)
        except (ValueError, np.linalg.LinAlgError):
            return 1e6
        pen = 0.0
        if bandwidth_max is not None:
            bw = closed_loop_bandwidth(c)
            if bw > bandwidth_max:
                pen = 1e3 + 200.0 * math.log(bw / bandwidth_max)
        tm = _margin(c)
        if not math.isfinite(tm):
            tm = 1.0
        j = surrogate_rms_force(c, disturbance)
        if not math.isfinite(j):
            return 1e6
        short = max(0.0, math.log(tau_target / max(tm, 1e-12)))
        return math.log(j) + 200.0 * short + (1e3 if short > 0 else 0.0) + pen
    return cost


def design_pd_free(safety: float = 1.1, delta_rad_s: float = DYNAMIC_DELTA_RAD_S,
                   disturbance=DEFAULT_DISTURBANCE, max_iter: int = 300,
                   bandwidth_max_rad_s: float | None = None) -> ForceController:
    """PD k_p + k_d δ s/(s + δ) with free (k_p, k_d), tuned on the surrogate.

    Nelder–Mead on (log k_p, log k_d) minimising the surrogate worst-case RMS force error
    subject to the (float) lag margin τ_max ≥ ``safety`` · 1/200 s (penalty).

    Parameters
    ----------
    safety : float
        Required τ_max / τ_hi (≥ 1).
    delta_rad_s : float
        Tame-differentiator pole (rad/s).
    disturbance : see :func:`surrogate_rms_force`
    max_iter : int
    bandwidth_max_rad_s : float, optional
        Upper bound on :func:`closed_loop_bandwidth` (rad/s), as a penalty.

    Returns
    -------
    ForceController
    """
    target = _check_pos("safety", safety) * TAU_RANGE_S[1]
    d = _check_pos("delta_rad_s", delta_rad_s)

    def ctrl(x):
        return pd_controller_free(math.exp(x[0]), math.exp(x[1]), d)

    res = _nelder_mead(_penalised(ctrl, disturbance, target, bandwidth_max_rad_s),
                       [math.log(400.0**2), math.log(800.0)], max_iter=max_iter)
    return ctrl(res.x)


def pd_controller_free(kp: float, kd: float, delta_rad_s: float) -> ForceController:
    """PD with free gains, k_p + k_d δ s/(s + δ) (order 1)."""
    c = pd_lag_controller(kp, kd, delta_rad_s, name="pd_free")
    return c


def design_pd_lag(omega0_rad_s: float, zero_ratio: float = 0.1, boost: float = 10.0,
                  delta_rad_s: float = DYNAMIC_DELTA_RAD_S) -> ForceController:
    """Lag-augmented paper PD: PD(ω0, δ) · (s + z)/(s + z/β), z = zero_ratio · ω0.

    Parameters
    ----------
    omega0_rad_s : float
        Design frequency of the PD core (rad/s).
    zero_ratio : float
        z / ω0 of the lag zero.
    boost : float
        Low-frequency gain boost β ≥ 1; ``inf`` gives a PID (integrator, p = 0).
    delta_rad_s : float
        Tame-differentiator pole (rad/s).

    Returns
    -------
    ForceController
        Order 2.
    """
    w0 = _check_pos("omega0_rad_s", omega0_rad_s)
    b = _check_pos("boost", boost, allow_inf=True)
    if b < 1:
        raise ValueError(f"`boost` must be >= 1, got {boost!r}")
    z = _check_pos("zero_ratio", zero_ratio) * w0
    p = 0.0 if math.isinf(b) else z / b
    return pd_lag_controller(w0 * w0, 2.0 * w0, _check_pos("delta_rad_s", delta_rad_s),
                             (z,), (p,), name="pd_lag")


# ============================================================================ H∞ / H2
_EPS_REL = 1e-4        # plant pole shift ε/ω0 for the synthesis (as rtverify.design)
_W2_REL = 1e-4         # W2 · ω0²


def _paper_w1(m1: int, rho: float, decades: float | None = None):
    """Scaled (ω0 = 1) paper W1 = ρ (s/2 + 1)^m1 / (ω1^m1 (s/ω1 + 1)^m1).

    ω1 = (10^decades)^(−1/m1), paper: decades = 3 + m1 (the low-frequency weight ρ 10^decades).
    """
    w1 = 1.0 / (10.0 ** (3 + m1 if decades is None else decades)) ** (1.0 / m1)
    s = control.tf("s")
    return rho * (s / 2 + 1) ** m1 / (w1**m1 * (s / w1 + 1) ** m1)


def _paper_w1_strictly_proper(m1: int, rho: float, decades: float | None = None):
    """W1 with one zero fewer (same low-frequency weight, −1 roll-off): D11 = 0 for H2."""
    w1 = 1.0 / (10.0 ** (3 + m1 if decades is None else decades)) ** (1.0 / m1)
    s = control.tf("s")
    return rho * (s / 2 + 1) ** (m1 - 1) / (w1**m1 * (s / w1 + 1) ** m1)


def _lag_cover(tau_scaled: float, gain: float):
    s = control.tf("s")
    return gain * tau_scaled * s / (tau_scaled * s + 1)


def _design_plant(tau_scaled: float, kappa_scaled: float):
    """1/((s−ε)²(τ s + 1) + τ κ s) at ω0 = 1 (ε shift for the synthesis)."""
    e = _EPS_REL
    s = control.tf("s")
    base = (s - e) ** 2
    if tau_scaled == 0:
        return 1 / base
    return 1 / (base * (tau_scaled * s + 1) + tau_scaled * kappa_scaled * s)


def _hinf_max_rho(make_plant, rho_hi, *, backoff=1e-3, rtol=1e-4):
    """Bisection on ρ with the DGKF existence test; central controllers at two back-offs."""
    from rtverify.design import hinf_exists
    from rtverify.design._riccati import central_hinf_controller

    def ok(r):
        try:
            return hinf_exists(make_plant(r), 1, 1, 1.0).feasible
        except Exception:  # noqa: BLE001 - a failing Riccati solve is "not feasible"
            return False

    lo, hi = 1e-4, rho_hi
    if not ok(lo):
        raise RuntimeError("H-infinity problem infeasible even for rho = 1e-4")
    if ok(hi):
        lo = hi
    else:
        lo = bisect_boundary(ok, lo, hi, rtol=rtol, geometric=True, ratio_stop=True).lo
    r1 = lo * (1 - backoff)
    K1 = central_hinf_controller(make_plant(r1), 1, 1, 1.0)
    K2 = central_hinf_controller(make_plant(lo * (1 - 2 * backoff)), 1, 1, 1.0)
    return lo, K1, K2


def _finish_scaled(K1, K2, omega0, name, *, reduce=True) -> ForceController:
    """Remove the vanishing pole, minimal realisation, scale to ω0, wrap."""
    from rtverify.design import remove_pole_factor, minimal_realization, scale_controller
    from rtverify.design._reduce import identify_vanishing_pole

    K = K1
    if reduce and np.all(np.asarray(K1.D) == 0):
        try:
            pv = identify_vanishing_pole(K1, K2, 2.0)
            if pv is not None and pv < -50.0:
                K = remove_pole_factor(K1, pv)
        except Exception:  # noqa: BLE001 - keep the full-order controller
            K = K1
    if np.all(np.real(np.linalg.eigvals(np.asarray(K.A, float))) < 0):
        K, _ = minimal_realization(K, rtol=1e-9)
    return ForceController.from_statespace(scale_controller(K, omega0), name=name)


def design_hinf_lag_cover(omega0_rad_s: float, tau_cover_s: float = TAU_RANGE_S[1],
                          cover_gain: float = 1.0, m1: int = 2,
                          backoff: float = 1e-3) -> ForceController:
    """H∞ mixed sensitivity on 1/s² with W3 covering the drive lag (maximal ρ).

    ‖[W1 S; W2 K S; W3 T]‖∞ ≤ 1 with the paper's W1 (slope m1, design frequency ω0),
    W2 = 10⁻⁴/ω0² and W3 = g τ_c s/(τ_c s + 1), which bounds the multiplicative error
    1/(τ s + 1) − 1 for every τ ∈ [0, τ_c] (g ≥ 1 adds margin).

    Parameters
    ----------
    omega0_rad_s : float
        Design frequency of W1 (rad/s).
    tau_cover_s : float
        τ_c of the cover (s), default 1/200.
    cover_gain : float
        g (dimensionless).
    m1 : {1, 2, 3}
        Slope of W1⁻¹.
    backoff : float
        Relative back-off of ρ.

    Returns
    -------
    ForceController
    """
    w0 = _check_pos("omega0_rad_s", omega0_rad_s)
    tc = _check_pos("tau_cover_s", tau_cover_s) * w0
    g = _check_pos("cover_gain", cover_gain)
    if int(m1) not in (1, 2, 3):
        raise ValueError(f"`m1` must be 1, 2 or 3, got {m1!r}")
    from lmi.plant import mixsyn_plant

    G = _design_plant(0.0, 0.0)
    W3 = _lag_cover(tc, g)

    def plant(r):
        return mixsyn_plant(G, _paper_w1(int(m1), r), _W2_REL, W3).P

    _, K1, K2 = _hinf_max_rho(plant, 2.0 ** int(m1) * (1 - 1e-9), backoff=backoff)
    return _finish_scaled(K1, K2, w0, "hinf_lag_cover")


def design_hinf_nominal_lag(omega0_rad_s: float, tau_design_s: float = 1.0 / 400.0,
                            with_compensation: bool = True, m1: int = 2, m3: int = 1,
                            backoff: float = 1e-3) -> ForceController:
    """H∞ with the paper's weights on a design plant that contains the drive lag.

    G = 1/(s²(τ_d s + 1) + τ_d κ_min s): the evaluation model's normal axis at τ_d, with the
    lagged measured-force compensation at the smallest κ' = K_e/m_n (``with_compensation``),
    or 1/(s²(τ_d s + 1)) without it. W1, W2, W3 as in the paper (W3 improper, W3·G proper).

    Parameters
    ----------
    omega0_rad_s : float
        Design frequency (rad/s).
    tau_design_s : float
        τ_d (s), default the nominal 1/400.
    with_compensation : bool
    m1 : {1, 2, 3}
    m3 : {1, 2}
    backoff : float

    Returns
    -------
    ForceController
    """
    w0 = _check_pos("omega0_rad_s", omega0_rad_s)
    td = _check_pos("tau_design_s", tau_design_s) * w0
    from lmi.plant import mixsyn_plant
    from rtverify.design import alpha3_for

    kap = _kappa_interval()[0] / w0**2 if with_compensation else 0.0
    G = _design_plant(td, kap)
    s = control.tf("s")
    W3 = (s + 1) ** int(m3) / alpha3_for(int(m3))

    def plant(r):
        return mixsyn_plant(G, _paper_w1(int(m1), r), _W2_REL, W3).P

    _, K1, K2 = _hinf_max_rho(plant, 2.0 ** int(m1) * (1 - 1e-9), backoff=backoff)
    return _finish_scaled(K1, K2, w0, "hinf_nominal_lag")


def design_h2_lag_cover(omega0_rad_s: float, rho: float = 1.0,
                        tau_cover_s: float = TAU_RANGE_S[1], m1: int = 2) -> ForceController:
    """Genuine H2 design (slycot sb10hd) with a strictly proper W1 and the lag cover as W3.

    Minimises ‖[W1 S; W2 K S; W3 T]‖₂ with W1 = ρ (s/2ω0 + 1)^(m1−1) (ω0/ω1)^m1 /
    (s/ω1 + 1)^m1 (the paper's W1 with one zero fewer, so D11 = 0 and the problem is well
    posed), W2 = 10⁻⁴/ω0², W3 = τ_c s/(τ_c s + 1).

    Parameters
    ----------
    omega0_rad_s : float
        Design frequency (rad/s).
    rho : float
        Scale of W1 (trade-off against W3).
    tau_cover_s : float
        τ_c (s).
    m1 : {1, 2, 3}

    Returns
    -------
    ForceController
    """
    w0 = _check_pos("omega0_rad_s", omega0_rad_s)
    r = _check_pos("rho", rho)
    tc = _check_pos("tau_cover_s", tau_cover_s) * w0
    from lmi.plant import mixsyn_plant
    from rtverify.design import minimal_realization, scale_controller
    from rtverify.design._riccati import h2_controller_slycot

    P = mixsyn_plant(_design_plant(0.0, 0.0), _paper_w1_strictly_proper(int(m1), r), _W2_REL,
                     _lag_cover(tc, 1.0)).P
    K = h2_controller_slycot(P, 1, 1)
    if np.all(np.real(np.linalg.eigvals(np.asarray(K.A, float))) < 0):
        K, _ = minimal_realization(K, rtol=1e-9)
    return ForceController.from_statespace(scale_controller(K, w0), name="h2_lag_cover")


# ============================================================================ optimised
def design_fixed_order_opt(order: int = 3, safety: float = 1.1,
                           delta_rad_s: float = DYNAMIC_DELTA_RAD_S,
                           disturbance=DEFAULT_DISTURBANCE, max_iter: int = 600,
                           integrator: bool = False,
                           bandwidth_max_rad_s: float | None = None) -> ForceController:
    """Fixed-order controller tuned by Nelder–Mead on the surrogate, margin-constrained.

    K(s) = (k_p + k_d δ s/(s + δ)) Π_{i<order} (s + z_i)/(s + p_i), parameters
    (log k_p, log k_d, log z_i, log(z_i/p_i)), minimising the surrogate worst-case RMS force
    error (:func:`surrogate_rms_force`) subject to τ_max ≥ ``safety``/200 s (float lag
    margin over every configuration; a large penalty otherwise). The study then certifies and
    simulates the result like any other design.

    Parameters
    ----------
    order : {1, 2, 3}
        Controller order (1 is the free-gain PD).
    safety : float
        Required τ_max · 200 (≥ 1).
    delta_rad_s : float
        Tame-differentiator pole (rad/s), fixed.
    disturbance : see :func:`surrogate_rms_force`
    max_iter : int
        Nelder–Mead iterations (per restart; two restarts).
    integrator : bool
        Make the first lag factor an integrator (p_1 = 0).
    bandwidth_max_rad_s : float, optional
        Upper bound on :func:`closed_loop_bandwidth` (rad/s), as a penalty.

    Returns
    -------
    ForceController
    """
    order = int(order)
    if order not in (1, 2, 3):
        raise ValueError(f"`order` must be 1, 2 or 3, got {order!r}")
    target = _check_pos("safety", safety) * TAU_RANGE_S[1]
    d = _check_pos("delta_rad_s", delta_rad_s)
    nf = order - 1

    def ctrl(x):
        kp, kd = math.exp(x[0]), math.exp(x[1])
        zs, ps = [], []
        for i in range(nf):
            z = math.exp(x[2 + 2 * i])
            if integrator and i == 0:
                p = 0.0
            else:
                p = z / math.exp(abs(x[3 + 2 * i]))
            zs.append(z)
            ps.append(p)
        return pd_lag_controller(kp, kd, d, zs, ps, name=f"fixed_order_{order}")

    x0 = [math.log(300.0**2), math.log(600.0)]
    for i in range(nf):
        x0 += [math.log(30.0 / (i + 1)), math.log(10.0)]
    cost = _penalised(ctrl, disturbance, target, bandwidth_max_rad_s)
    best = None
    for _ in range(2):                      # restart once from the optimum (NM hygiene)
        res = _nelder_mead(cost, x0 if best is None else best.x, max_iter=max_iter)
        if best is None or res.fun < best.fun:
            best = res
    return ctrl(best.x)


# ============================================================================ defaults
def _register_defaults() -> None:
    w_pd = (250.0, 300.0, 350.0, 400.0, 440.0, 460.0, 470.0, 478.0)
    register_candidate(Candidate(
        "pd", "PD (paper)", "pd", design_pd_paper,
        grid=tuple({"omega0_rad_s": w, "delta_rad_s": d} for w in w_pd
                   for d in (DYNAMIC_DELTA_RAD_S, 1.0e5, 1.0e6, math.inf)),
        edge={"knob": "omega0_rad_s", "lo": 200.0, "hi": 1000.0,
              "base": {"delta_rad_s": 1.0e6}, "safety": (1.002, 1.1)},
        baseline=True,
        description="k_p = w0^2, k_d = 2 w0; knows nothing of the lag; best w0 and delta "
                    "under the criterion"))
    register_candidate(Candidate(
        "pd_free", "PD, free gains (optimised)", "pd", design_pd_free,
        grid=tuple({"safety": sf, **bw} for sf in (1.002, 1.1)
                   for bw in ({}, {"bandwidth_max_rad_s": BANDWIDTH_CAP_RAD_S})),
        description="PD with (k_p, k_d) tuned on the surrogate under the lag-margin "
                    "constraint: a stronger PD baseline"))
    register_candidate(Candidate(
        "pd_lag", "PD × lag / PID", "classical", design_pd_lag,
        grid=tuple({"omega0_rad_s": w, "zero_ratio": z, "boost": b}
                   for w in (300.0, 350.0, 400.0) for z in (0.05, 0.1, 0.2)
                   for b in (10.0, math.inf)),
        edge={"knob": "omega0_rad_s", "lo": 100.0, "hi": 1000.0,
              "base": {"zero_ratio": 0.1, "boost": 10.0}, "safety": (1.002, 1.1)},
        description="classical loop shaping: low-frequency boost (or integrator) below "
                    "crossover; w0 set by the certified margin"))
    register_candidate(Candidate(
        "hinf_lag_cover", "H∞, W₃ = lag cover", "hinf", design_hinf_lag_cover,
        grid=tuple({"omega0_rad_s": w, "m1": m} for w in (200.0, 300.0, 400.0)
                   for m in (2, 3)),
        edge={"knob": "omega0_rad_s", "lo": 100.0, "hi": 3000.0, "base": {"m1": 2},
              "safety": (1.002, 1.1)},
        description="W3 = tau s/(tau s + 1) covers the lag for every tau <= 1/200 s as "
                    "multiplicative uncertainty; paper W1, max rho"))
    register_candidate(Candidate(
        "hinf_nominal_lag", "H∞, lag in design plant", "hinf", design_hinf_nominal_lag,
        grid=tuple({"omega0_rad_s": w, "tau_design_s": t} for w in (300.0, 400.0)
                   for t in (1.0 / 400.0, 1.0 / 200.0)),
        edge={"knob": "omega0_rad_s", "lo": 100.0, "hi": 1500.0,
              "base": {"tau_design_s": 1.0 / 200.0}, "safety": (1.002, 1.1)},
        description="paper weights on 1/(s^2 (tau_d s + 1) + tau_d kappa s): the lag and the "
                    "lagged force compensation in the design model"))
    register_candidate(Candidate(
        "h2_lag_cover", "H₂, strictly proper W₁, lag cover", "h2", design_h2_lag_cover,
        grid=tuple({"omega0_rad_s": w, "rho": r} for w in (300.0, 400.0)
                   for r in (0.3, 1.0)),
        edge={"knob": "omega0_rad_s", "lo": 50.0, "hi": 3000.0, "base": {"rho": 1.0},
              "safety": (1.002, 1.1)},
        description="genuine H2 (D11 = 0) with strictly proper W1 and the lag cover as W3"))
    register_candidate(Candidate(
        "fixed_order_opt", "fixed order, optimised", "optimised", design_fixed_order_opt,
        grid=tuple({"order": o, "safety": sf, **bw} for o in (2, 3) for sf in (1.002, 1.1)
                   for bw in ({}, {"bandwidth_max_rad_s": BANDWIDTH_CAP_RAD_S})),
        description="PD times lag factors, gains by Nelder-Mead on the linear-loop surrogate "
                    "under the certified-margin constraint"))


_register_defaults()
