"""The paper's force-controller designs (§4): PD, H∞ mixed sensitivity, H2.

All H∞/H2 syntheses run at ω0 = 1 rad/s and are rescaled, K(s) = ω0² K̃(s/ω0), which is
exact (see ``_weights``); ρ is therefore independent of ω0 and every SDP / Riccati problem
is solved on the same well-scaled data.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import control
import numpy as np

from lmi.bisection import bisect_boundary
from rtverify._validate import check_positive
from rtverify.controller import ForceController, pd_controller
from rtverify.design._bandwidth import bandwidth
from rtverify.design._reduce import (identify_vanishing_pole, minimal_realization,
                                     remove_pole_factor, balance_controller)
from rtverify.design._riccati import central_hinf_controller, h2_controller_slycot, hinf_exists
from rtverify.design._verify import (closed_loop_max_real, complementary_sensitivity,
                                     h2_norm_strictly_proper, weighted_hinf_norm)
from rtverify.design._weights import DEFAULT_EPS_REL, DEFAULT_W2_REL, MixedSensitivityWeights

__all__ = ["DesignResult", "RhoSearch", "design_controller", "design_pd", "design_hinf",
           "design_h2", "max_rho", "scale_controller", "DEFAULT_DELTA_FACTOR",
           "DEFAULT_BACKOFF", "H2_GAMMA", "NORM_TOL"]

#: Default tame-differentiator pole of the PD: δ = DEFAULT_DELTA_FACTOR · ω0 (rad/s).  The
#: reading "δ 10³ times larger than the design frequency" (paper Sec. 4); the literal δ = 10³ rad/s
#: loses contact in simulation at ω0 = 400.  Change the default here only.
DEFAULT_DELTA_FACTOR = 1e3
#: Relative back-off of ρ below the bisection maximum ρ* for the delivered H∞ controller.
DEFAULT_BACKOFF = 1e-3
#: γ of the paper's "H2" construction: the central H∞ controller at γ = 10³.
H2_GAMMA = 1e3
#: A design counts as verified if its closed loop is stable and its norm ≤ bound·(1 + NORM_TOL).
NORM_TOL = 1e-3
_KINDS = ("pd", "hinf", "h2")
_H2_METHODS = ("central_gamma", "h2_d11_dropped", "h2_w1_strictly_proper", "lmi")


@dataclass(frozen=True)
class DesignResult:
    """A designed per-axis force controller and its verified properties.

    Attributes
    ----------
    controller : control.StateSpace
        SISO controller v = K(s) e_F, signals named ``e_F`` (input) and ``v`` (output), system
        named after the kind (input normal force error e_F in N, output v in N/s²,
        i.e. K in 1/s²), the ordinary negative-feedback controller of G = 1/s² (ë_F = −v).
    force_controller : rtverify.controller.ForceController
        The same controller for the simulation.
    kind : str
        ``"pd"``, ``"hinf"`` or ``"h2"``.
    omega0_rad_s : float
        Design frequency ω0 (rad/s).
    rho : float
        H∞: the maximal ρ of W1 (bisection, γ = 1).  H2: the ρ of the weights used (the H∞
        maximum, "the same weights").  PD: nan (no ρ exists, see ``details``).
    order : int
        Minimal number of controller states per axis.
    dimension : int
        2 · order, both task axes (the paper's count: 2, 6, 8).
    achieved_norm : float
        Verified norm (re-evaluated on G = 1/s², independently of the synthesis):
        H∞ and PD: ‖[W1 S; W2 K S; W3 T]‖∞; H2: the H2 norm it minimises (``norm_kind``).
    norm_kind : str
        What ``achieved_norm`` is.
    bandwidth_rad_s : float
        ω_b of the nominal closed loop T = GK/(1 + GK), paper's second definition (rad/s).
    weights : dict
        The weights used (``MixedSensitivityWeights.as_dict``); empty-ish for PD.
    wall_s : float
        Wall-clock time of the design (s).
    stable : bool
        Nominal closed loop (1/s², no lag) stable.
    closed_loop_max_real_rad_s : float
        Largest real part of its poles (rad/s); the slowest poles are ≈ −ε.
    verified : bool
        ``stable`` and (for H∞) achieved_norm ≤ 1 + NORM_TOL.
    method : str
        How the controller was computed.
    details : dict
        Everything else (full-order data, the removed pole, both norms, …).
    """

    controller: control.StateSpace
    force_controller: ForceController
    kind: str
    omega0_rad_s: float
    rho: float
    order: int
    dimension: int
    achieved_norm: float
    norm_kind: str
    bandwidth_rad_s: float
    weights: dict
    wall_s: float
    stable: bool
    closed_loop_max_real_rad_s: float
    verified: bool
    method: str
    details: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        """JSON-friendly summary (floats in SI units, matrices as nested lists)."""
        K = self.controller
        return {
            "kind": self.kind, "omega0_rad_s": self.omega0_rad_s, "rho": self.rho,
            "order": self.order, "dimension": self.dimension,
            "achieved_norm": self.achieved_norm, "norm_kind": self.norm_kind,
            "bandwidth_rad_s": self.bandwidth_rad_s,
            "bandwidth_ratio": self.bandwidth_rad_s / self.omega0_rad_s,
            "stable": self.stable, "verified": self.verified,
            "closed_loop_max_real_rad_s": self.closed_loop_max_real_rad_s,
            "method": self.method, "wall_s": self.wall_s, "weights": dict(self.weights),
            "A": np.asarray(K.A, float).tolist(), "B": np.asarray(K.B, float).tolist(),
            "C": np.asarray(K.C, float).tolist(), "D": np.asarray(K.D, float).tolist(),
        }


@dataclass(frozen=True)
class RhoSearch:
    """Result of the bisection for the maximal ρ.

    Attributes
    ----------
    rho : float
        Largest ρ certified feasible (the lower bisection end).
    rho_upper : float
        Smallest ρ found infeasible.
    iterations : int
    route : str
        ``"riccati"`` (DGKF existence test) or ``"lmi"``.
    scaled : bool
        Whether the search ran at ω0 = 1.
    """

    rho: float
    rho_upper: float
    iterations: int
    route: str
    scaled: bool


# --------------------------------------------------------------------------------------------
def scale_controller(K: control.StateSpace, omega0_rad_s: float) -> control.StateSpace:
    """K(s) = ω0² K̃(s/ω0) from a controller designed at ω0 = 1 (exact).

    Parameters
    ----------
    K : control.StateSpace
        Controller K̃ of the scaled problem.
    omega0_rad_s : float
        Design frequency ω0 (rad/s).

    Returns
    -------
    control.StateSpace
        Realisation (ω0 A, ω0^1.5 B, ω0^1.5 C, ω0² D).
    """
    w = float(omega0_rad_s)
    A, B, C, D = (np.atleast_2d(np.asarray(M, float)) for M in (K.A, K.B, K.C, K.D))
    if not np.size(K.A):
        return control.ss([], [], [], D * w * w)
    return control.ss(w * A, w**1.5 * B, w**1.5 * C, w * w * D)


def _weights_from_options(omega0_rad_s, *, m1=2, m3=1, alpha3=None, w2_rel=DEFAULT_W2_REL,
                          eps_rel=DEFAULT_EPS_REL, rho=1.0) -> MixedSensitivityWeights:
    return MixedSensitivityWeights(omega0_rad_s, rho=rho, m1=m1, m3=m3, alpha3=alpha3,
                                   w2_rel=w2_rel, eps_rel=eps_rel)


def max_rho(weights: MixedSensitivityWeights, *, route: str = "riccati", scaled: bool = True,
            rtol: float = 1e-9, solver_options=None) -> RhoSearch:
    """Maximal ρ such that a controller with ‖[W1 S; W2 K S; W3 T]‖∞ < 1 exists (bisection).

    Parameters
    ----------
    weights : MixedSensitivityWeights
        Weights; their ``rho`` is ignored.
    route : {"riccati", "lmi"}
        ``"riccati"``: the full DGKF existence test (X∞ ≥ 0, Y∞ ≥ 0, ρ(X∞Y∞) < 1) at each
        step; ``"lmi"``: ``lmi.synthesis.maximize_parameter`` (SDP feasibility, Clarabel).
    scaled : bool
        Search at ω0 = 1 (default) or on the unscaled plant at the actual ω0.
    rtol : float
        Relative width of the final bracket (Riccati route).
    solver_options : dict, optional
        Passed to the LMI solver.

    Returns
    -------
    RhoSearch
    """
    W = weights.scaled() if scaled else weights
    hi = 2.0**W.m1  # condition (i): γ = 1 > W1(∞) = ρ / 2^m1
    if route == "lmi":
        from lmi.plant import GeneralizedPlant
        from lmi.synthesis import maximize_parameter

        kw = {"solver_options": solver_options} if solver_options else {}
        # W1's states are driven by e = y alone, so they are known to the controller; telling
        # the LMI so keeps its optimum attained (see docs/lmi.md, "Known states").
        known = tuple(range(2, 2 + W.m1))
        res = maximize_parameter(lambda r: GeneralizedPlant(W.with_(rho=r).plant(), 1, 1, omega=1.0,
                                                            known_states=known),
                                 1e-2, hi * (1 - 1e-6), gamma=1.0, rtol=max(rtol, 1e-4), **kw)
        if res.value is None:
            raise RuntimeError(f"LMI rho search failed: {res.status}")
        if res.status != "certified":
            # the bisection value is only an LMI-feasibility estimate; without a certified
            # controller near it the LMI route has not verified any rho
            raise RuntimeError(f"LMI rho search: bisection gives rho = {float(res.value):.6g}, "
                               f"but no certified controller was found below it (status "
                               f"{res.status!r}); known limitation for small eps_rel/w2_rel, "
                               f"see docs/design.md")
        return RhoSearch(rho=float(res.value),
                         rho_upper=math.nan if res.upper is None else float(res.upper),
                         iterations=int(res.solves), route="lmi", scaled=scaled)
    if route != "riccati":
        raise ValueError(f"`route` must be 'riccati' or 'lmi', got {route!r}")

    def ok(r):
        return hinf_exists(W.with_(rho=r).plant(), 1, 1, 1.0).feasible

    lo = 1e-3
    if not ok(lo):
        raise RuntimeError("no feasible rho even at rho = 1e-3 (synthesis assumptions violated?)")
    hi = hi * (1 - 1e-12)
    br = bisect_boundary(ok, lo, hi, rtol=rtol)
    return RhoSearch(rho=br.lo, rho_upper=br.hi, iterations=br.iterations, route="riccati",
                     scaled=scaled)


def _finish(kind, Ks, W, *, rho, achieved, norm_kind, verified_norm_ok, method, details, t0):
    """Common tail: rescale, minimal realisation, bandwidth, stability, result object."""
    Ws = W.scaled()
    Kmin, hsv = minimal_realization(Ks)
    if Kmin.nstates:
        Kmin = balance_controller(Kmin)
    maxre = closed_loop_max_real(Ws, Kmin)
    stable = maxre < 0
    T = complementary_sensitivity(Kmin)
    bw = bandwidth(T, omega_range_rad_s=(1e-3, 1e3)).omega_b_rad_s * W.omega0_rad_s
    K = scale_controller(Kmin, W.omega0_rad_s)
    # named signals: input the normal force error e_F (N), output v (N/s²)
    K = control.ss(K.A, K.B, K.C, K.D, inputs=["e_F"], outputs=["v"],
                   states=[f"z{i}" for i in range(K.nstates)], name=kind)
    fc = ForceController.from_statespace(K, name=kind)
    details = dict(details)
    details["hankel_singular_values"] = [float(x) for x in hsv]
    order = int(Kmin.nstates)
    return DesignResult(
        controller=K, force_controller=fc, kind=kind, omega0_rad_s=W.omega0_rad_s, rho=rho,
        order=order, dimension=2 * order, achieved_norm=float(achieved), norm_kind=norm_kind,
        bandwidth_rad_s=float(bw), weights=W.with_(rho=rho if math.isfinite(rho) else 1.0).as_dict(),
        wall_s=time.perf_counter() - t0, stable=bool(stable),
        closed_loop_max_real_rad_s=float(maxre * W.omega0_rad_s),
        verified=bool(stable and verified_norm_ok), method=method, details=details)


# --------------------------------------------------------------------------------------------
def design_pd(omega0_rad_s: float, *, delta_rad_s: float | None = None, m1: int = 2, m3: int = 1,
              w2_rel: float = DEFAULT_W2_REL, eps_rel: float = DEFAULT_EPS_REL) -> DesignResult:
    """PD force controller k_p + k_d δ s/(s + δ), k_p = ω0², k_d = 2 ω0 (paper eq. 10).

    Parameters
    ----------
    omega0_rad_s : float
        Design frequency ω0 (rad/s), finite and > 0.
    delta_rad_s : float, optional
        Tame-differentiator pole δ (rad/s), finite and > 0. Default
        ``DEFAULT_DELTA_FACTOR`` · ω0.
    m1, m3, w2_rel, eps_rel
        Weights in which the PD loop's mixed-sensitivity norm is reported (at the H∞ design's
        maximal ρ), for comparison only.

    Returns
    -------
    DesignResult
        order 1, dimension 2; ``rho`` is nan because |T| of the PD loop exceeds |W3⁻¹| by
        2/α3 ≈ 1.08 at high frequency for every ρ; ``achieved_norm`` is the norm at ρ*_H∞.
    """
    t0 = time.perf_counter()
    w0 = check_positive("omega0_rad_s", omega0_rad_s)
    delta = DEFAULT_DELTA_FACTOR * w0 if delta_rad_s is None else check_positive(
        "delta_rad_s", delta_rad_s)
    W = _weights_from_options(w0, m1=m1, m3=m3, w2_rel=w2_rel, eps_rel=eps_rel)
    fc = pd_controller(1.0, delta / w0)            # the scaled PD: k_p = 1, k_d = 2
    Ks = control.ss(fc.A, fc.B.reshape(-1, 1), fc.C.reshape(1, -1), [[fc.D]])
    rs = max_rho(W)
    Wr = W.scaled().with_(rho=rs.rho)
    nrm, wpk = weighted_hinf_norm(Wr, Ks)
    w3t = float(np.max(weighted_hinf_norm(Wr.with_(rho=1e-12), Ks)[0]))
    details = {"delta_rad_s": delta, "kp": w0 * w0, "kd": 2 * w0, "rho_hinf": rs.rho,
               "norm_peak_omega_rad_s": wpk * w0, "norm_without_W1": w3t,
               "high_frequency_T_over_W3inv": 2.0 / W.alpha3}
    res = _finish("pd", Ks, W, rho=math.nan, achieved=nrm,
                  norm_kind="hinf_mixed_sensitivity_at_rho_hinf", verified_norm_ok=True,
                  method="pd_tame_differentiator", details=details, t0=t0)
    return res


def _central(Wrho: MixedSensitivityWeights, gamma: float = 1.0) -> control.StateSpace:
    return central_hinf_controller(Wrho.plant(shifted=True), 1, 1, gamma)


def design_hinf(omega0_rad_s: float, *, m1: int = 2, m3: int = 1, alpha3: float | None = None,
                w2_rel: float = DEFAULT_W2_REL, eps_rel: float = DEFAULT_EPS_REL,
                backoff: float = DEFAULT_BACKOFF, route: str = "riccati", reduce: bool = True,
                solver_options=None) -> DesignResult:
    """H∞ mixed-sensitivity design (11) with maximal ρ (the paper's γ-iteration).

    Parameters
    ----------
    omega0_rad_s : float
        Design frequency ω0 (rad/s).
    m1 : {1, 2, 3}
        Slope of W1⁻¹ (default 2).
    m3 : {1, 2}
        Slope of W3⁻¹ (default 1).
    alpha3 : float, optional
        Gain of W3⁻¹; default from the PD bandwidth point (≈ 1.848 for m3 = 1).
    w2_rel : float
        W2 · ω0² (dimensionless).
    eps_rel : float
        Plant pole shift ε/ω0 used in synthesis.
    backoff : float
        The controller is the central one at ρ = ρ*(1 − backoff), 0 < backoff < 0.5.
    route : {"riccati", "lmi"}
        Synthesis route: DGKF existence test + slycot central controller, or the
        ``lmi`` package (SDP).
    reduce : bool
        Remove the pole that runs to −∞ at the optimum (order n → n − 1).
    solver_options : dict, optional
        Per-call options of the LMI solver.

    Returns
    -------
    DesignResult
    """
    t0 = time.perf_counter()
    w0 = check_positive("omega0_rad_s", omega0_rad_s)
    if not (0.0 < float(backoff) < 0.5):
        raise ValueError(f"`backoff` must be in (0, 0.5), got {backoff!r}")
    W = _weights_from_options(w0, m1=m1, m3=m3, alpha3=alpha3, w2_rel=w2_rel, eps_rel=eps_rel)
    Ws = W.scaled()
    rs = max_rho(W, route=route, solver_options=solver_options)
    rho_d = rs.rho * (1.0 - backoff)
    Wd = Ws.with_(rho=rho_d)
    details: dict = {"rho_design": rho_d, "backoff": backoff, "rho_search": rs.__dict__}
    if route == "lmi":
        from lmi.plant import GeneralizedPlant
        from lmi.synthesis import hinf_synthesis

        kw = {"solver_options": solver_options} if solver_options else {}
        known = tuple(range(2, 2 + W.m1))      # W1's states, driven by e = y (see max_rho)

        def lmi_controller(rho):
            # certified at γ = 1, designed at 1/(1 + 1e-4): the margin of ρ below the
            # maximum (backoff) leaves γ*(ρ) only about 0.4·backoff below 1
            return hinf_synthesis(GeneralizedPlant(Ws.with_(rho=rho).plant(), 1, 1, omega=1.0,
                                                   known_states=known),
                                  gamma=1.0, certificate_slack=0.1 * backoff, **kw)

        syn = lmi_controller(rho_d)
        details.update(lmi_status=str(syn.status), lmi_message=syn.message,
                       lmi_gamma_closed_loop=syn.gamma_closed_loop,
                       lmi_route=syn.info.get("route"))
        if not syn.certified:
            raise RuntimeError(f"LMI H-infinity synthesis gave no certified controller: "
                               f"{syn.status} {syn.message}")
        Kfull = control.ss(syn.controller)
        syn2 = lmi_controller(rs.rho * (1 - 2 * backoff))
        Kfull2 = control.ss(syn2.controller) if syn2.controller is not None else Kfull
        method = "lmi_hinf_synthesis"
    else:
        Kfull = _central(Wd)
        Kfull2 = _central(Ws.with_(rho=rs.rho * (1 - 2 * backoff)))
        method = "riccati_central_sb10fd"
    nfull, _ = weighted_hinf_norm(Wd, Kfull)
    details.update(full_order=int(Kfull.nstates), full_norm=nfull,
                   full_stable=bool(closed_loop_max_real(Wd, Kfull) < 0),
                   full_poles_scaled=[complex(p) for p in np.linalg.eigvals(np.asarray(Kfull.A))])
    K = Kfull
    if reduce:
        pv = identify_vanishing_pole(Kfull, Kfull2, 2.0) if np.all(np.asarray(Kfull.D) == 0) else None
        details["vanishing_pole_scaled"] = pv
        if pv is not None:
            Kr = remove_pole_factor(Kfull, pv)
            nr, _ = weighted_hinf_norm(Wd, Kr)
            st = closed_loop_max_real(Wd, Kr) < 0
            details.update(reduced_norm=nr, reduced_stable=bool(st))
            if st and nr <= 1.0 + NORM_TOL:
                K = Kr
                method += "+vanishing_pole_removed"
            else:
                details["reduction_rejected"] = "reduced controller not verified"
    nrm, wpk = weighted_hinf_norm(Wd, K)
    details.update(norm_peak_omega_rad_s=wpk * w0,
                   norm_at_rho_star=weighted_hinf_norm(Ws.with_(rho=rs.rho), K)[0])
    return _finish("hinf", K, W, rho=rs.rho, achieved=nrm, norm_kind="hinf_mixed_sensitivity",
                   verified_norm_ok=nrm <= 1.0 + NORM_TOL, method=method, details=details, t0=t0)


def design_h2(omega0_rad_s: float, *, method: str = "central_gamma", gamma: float = H2_GAMMA,
              m1: int = 2, m3: int = 1, alpha3: float | None = None,
              w2_rel: float = DEFAULT_W2_REL, eps_rel: float = DEFAULT_EPS_REL,
              rho: float | None = None, solver_options=None) -> DesignResult:
    """H2 design with the H∞ design's weights.

    Parameters
    ----------
    omega0_rad_s : float
        Design frequency ω0 (rad/s).
    method : str
        ``"central_gamma"`` (default, the paper): central H∞ controller at γ = ``gamma``;
        ``"h2_d11_dropped"``: genuine H2 synthesis (slycot sb10hd) of the strictly proper part
        of the same closed-loop map, i.e. with D11 := 0 — the γ → ∞ limit of the paper's
        construction; ``"h2_w1_strictly_proper"``: genuine H2 with W1 replaced by W1 − W1(∞);
        ``"lmi"``: ``lmi.synthesis.h2_synthesis`` on the D11 := 0 plant.
    gamma : float
        γ of ``"central_gamma"`` (default 10³).
    m1, m3, alpha3, w2_rel, eps_rel
        Weights, as for :func:`design_hinf`.
    rho : float, optional
        ρ of W1; default: the H∞ maximum ρ* ("the same weights").
    solver_options : dict, optional
        Per-call LMI solver options.

    Returns
    -------
    DesignResult
        ``achieved_norm`` is the H2 norm of the closed loop's strictly proper part
        (``norm_kind`` says which W1 was used).
    """
    t0 = time.perf_counter()
    w0 = check_positive("omega0_rad_s", omega0_rad_s)
    if method not in _H2_METHODS:
        raise ValueError(f"`method` must be one of {_H2_METHODS}, got {method!r}")
    g = check_positive("gamma", gamma)
    W = _weights_from_options(w0, m1=m1, m3=m3, alpha3=alpha3, w2_rel=w2_rel, eps_rel=eps_rel)
    Ws = W.scaled()
    r = max_rho(W).rho if rho is None else check_positive("rho", rho)
    Wr = Ws.with_(rho=r)
    sp_w1 = method == "h2_w1_strictly_proper"
    details: dict = {"gamma": g if method == "central_gamma" else None}
    if method == "central_gamma":
        K = _central(Wr, g)
        how = f"riccati_central_sb10fd_gamma={g:g}"
    else:
        P = Wr.plant(shifted=True, strictly_proper_w1=sp_w1)
        if not sp_w1:
            D = np.asarray(P.D, float).copy()
            D[0, 0] = 0.0
            P = control.ss(P.A, P.B, P.C, D)
        if method == "lmi":
            from lmi.synthesis import h2_synthesis

            syn = h2_synthesis(P, 1, 1, **({"solver_options": solver_options}
                                           if solver_options else {}))
            K = control.ss(syn.controller)
            details["lmi_status"] = str(syn.status)
            how = "lmi_h2_synthesis_d11_dropped"
        else:
            K = h2_controller_slycot(P, 1, 1)
            how = "h2_sb10hd_" + ("w1_strictly_proper" if sp_w1 else "d11_dropped")
    h2 = h2_norm_strictly_proper(Wr, K, strictly_proper_w1=sp_w1)
    details.update(hinf_mixed_sensitivity=weighted_hinf_norm(Wr, K)[0],
                   h2_strictly_proper_part=h2_norm_strictly_proper(Wr, K, strictly_proper_w1=False),
                   h2_w1_strictly_proper=h2_norm_strictly_proper(Wr, K, strictly_proper_w1=True))
    kind_norm = "h2_w1_minus_w1inf" if sp_w1 else "h2_strictly_proper_part"
    return _finish("h2", K, W, rho=r, achieved=h2, norm_kind=kind_norm,
                   verified_norm_ok=math.isfinite(h2), method=how, details=details, t0=t0)


def design_controller(kind: str, omega0_rad_s: float, **options) -> DesignResult:
    """Design the force controller of the given kind at ω0 (the CLI entry point).

    Parameters
    ----------
    kind : {"pd", "hinf", "h2"}
        Controller type.
    omega0_rad_s : float
        Design frequency ω0 (rad/s), finite and > 0.
    **options
        Keyword options of :func:`design_pd`, :func:`design_hinf` or :func:`design_h2`;
        an unknown keyword raises TypeError naming it.

    Returns
    -------
    DesignResult
    """
    funcs = {"pd": design_pd, "hinf": design_hinf, "h2": design_h2}
    if kind not in funcs:
        raise ValueError(f"`kind` must be one of {list(funcs)}, got {kind!r}")
    import inspect

    allowed = set(inspect.signature(funcs[kind]).parameters) - {"omega0_rad_s"}
    bad = sorted(set(options) - allowed)
    if bad:
        raise TypeError(f"unknown option(s) for kind={kind!r}: {', '.join(bad)}; "
                        f"allowed: {', '.join(sorted(allowed))}")
    return funcs[kind](omega0_rad_s, **options)
