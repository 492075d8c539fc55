"""Certificates over τ_m × K_e × configuration: an uncertain environment stiffness (beyond the paper).

How the true stiffness enters the loop
--------------------------------------
The hybrid law divides the force command by the *nominal* stiffness K_e,nom (u_n = −v/K_e,nom,
paper eq. 10), while the force error the controller sees is produced by the *true* surface:
δe_F = K_e δx_n. With r = K_e / K_e,nom the frozen normal-axis loop (``_linear``) is the
loop of the controller r·K(s), and the configuration parameter is the true
κ' = −(Λ⁻¹G_x)_nn = K_e/m_n + g(ψ), where g collects the force-dependent (geometric and
curvature) terms of G_x, which do not scale with K_e (the equilibrium force is F_n). So

    p(s; r, τ, κ') = s² d_K + r n_K + τ s³ d_K + τ κ' s d_K,     K = n_K/d_K.

Writing κ' = r k (k = κ'/r ≈ K_e,nom/m_n, nearly independent of K_e) the dependence on
(r, τ, k) is multilinear: p is affine in (r, τ, ν) with ν = τ r k.

What is proved
--------------
The box [r_a, r_b] × [τ_a, τ_b] × [k_a, k_b] maps into the polytope Π with the 8 vertices
(r_i, τ_j, τ_j r_i k_l) of the (r, τ, ν) space: a multilinear map sends a box into the
convex hull of its vertex images. Π is a polytope of polynomials of constant degree
(leading coefficient τ·lead(d_K) > 0 for τ_a > 0). By the zero exclusion principle (the
value set of Π at s = jω is a convex polygon whose boundary lies in the images of the
edges of Π, every edge being a segment between two vertices), every polynomial in Π is
Hurwitz iff one is and no *segment between two vertices* has a root on the imaginary axis
(Bartlett, Hollot & Lin's edge theorem, applied to a superset of the edges: all 28 vertex
pairs). Each segment is decided exactly (``_edge.segment_crossing_free``: resultant, Sturm
count, constant term). This is rigorous but conservative: Π is larger than the image of the
box; the K_e range is therefore split (in the geometric mean) until Π certifies each piece
or the depth is exhausted. With τ_a = 0 (a lag margin) the four τ = 0 vertices collapse to
two, p drops one degree there, and the argument still holds: for large ω the value set lies
in a half plane not containing 0 (the τ = 0 values ≈ lead(d_K)(jω)^{N−1}, the others add
jωτ times that), so no member has an imaginary-axis root, and the τ > 0 and τ = 0 parts are
each connected with constant degree.

The range [k_a, k_b] of κ'/r over the configurations and the K_e piece is computed in
floating point, as ``kappa_range`` is (a dense grid of the circle with a refinement, on a
grid of K_e in the piece); the certificate is exact *given* that range. It proves frozen
stability: every constant (τ_m, K_e, configuration); a time-varying configuration is not
covered (the rate-bounded Lyapunov route of ``_decide`` is affine in (1/τ_m, κ') and does
not take a K_e range).
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, field, replace
from fractions import Fraction

import numpy as np

from lmi.exact import routh_unstable_count
from rtverify.certify._edge import _segment_resultant, loop_parameter_polynomials
from rtverify.certify._linear import kappa_range
from rtverify.controller import ForceController, as_force_controller
from rtverify.model import StudyParams

__all__ = ["StiffnessBoxCertificate", "frozen_stiffness_certificate", "margin_over_stiffness",
           "kappa_range_at_stiffness", "hull_hurwitz", "stiffness_ratio"]


def _params_at(params: StudyParams, stiffness_N_per_m: float) -> StudyParams:
    return replace(params, environment=replace(params.environment,
                                               stiffness_N_per_m=float(stiffness_N_per_m)))


def kappa_range_at_stiffness(stiffness_N_per_m: float,
                             params: StudyParams | None = None) -> tuple[float, float]:
    """Range of the true κ' over the circle when the surface has stiffness K_e (1/s²).

    The configuration is the one at the equilibrium penetration F_n / K_e of that surface.
    """
    params = StudyParams() if params is None else params
    K = _check_positive_float("stiffness_N_per_m", stiffness_N_per_m)
    return kappa_range(_params_at(params, K))


def stiffness_ratio(stiffness_N_per_m: float, nominal_stiffness_N_per_m: float) -> Fraction:
    """Exact r = K_e / K_e,nom of two floats."""
    return Fraction(float(stiffness_N_per_m)) / Fraction(float(nominal_stiffness_N_per_m))


def _check_positive_float(name, x) -> float:
    try:
        v = float(x)
    except (TypeError, ValueError):
        raise TypeError(f"`{name}` must be a real number, got {x!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"`{name}` must be finite and > 0, got {x!r}")
    return v


def _check_tau_interval(tau_interval_s) -> tuple[float, float]:
    """(τ_lo, τ_hi) (s) with 0 < τ_lo ≤ τ_hi < ∞, or a TypeError/ValueError naming the argument."""
    try:
        ta, tb = (float(x) for x in tau_interval_s)
    except (TypeError, ValueError):
        raise TypeError("`tau_interval_s` must be a pair (lo, hi) of floats (s)") from None
    if not (math.isfinite(ta) and math.isfinite(tb) and 0 < ta <= tb):
        raise ValueError(f"`tau_interval_s` must satisfy 0 < lo <= hi < inf (s), "
                         f"got {tau_interval_s!r}")
    return ta, tb


def _check_stiffness_range(stiffness_range_N_per_m) -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in stiffness_range_N_per_m)
    except (TypeError, ValueError):
        raise TypeError("`stiffness_range_N_per_m` must be a pair (lo, hi) of floats (N/m)") \
            from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo <= hi):
        raise ValueError(f"`stiffness_range_N_per_m` must satisfy 0 < lo <= hi < inf (N/m), "
                         f"got {stiffness_range_N_per_m!r}")
    return lo, hi


# ----------------------------------------------------------------------------- polynomials
def stiffness_polynomial_basis(controller: ForceController, *,
                               lag_on_force_compensation: bool = True):
    """Exact coefficient lists (highest power first) of s²d_K, n_K, s³d_K, s d_K.

    p(s; r, τ, ν) = s²d_K + r n_K + τ s³d_K + ν s d_K with ν = τκ' (``s d_K`` is zero
    without the lagged force compensation).
    """
    c0, c1, c2 = loop_parameter_polynomials(controller, lag_on_force_compensation=True)
    s2d = [Fraction(0)] + list(c1[:-1])                # s³d / s
    n = [a - b for a, b in zip(c0, s2d)]
    if not lag_on_force_compensation:
        c2 = [Fraction(0)] * len(c2)
    return s2d, n, c1, c2


def _poly_at(basis, r, tau, nu):
    s2d, n, c1, c2 = basis
    return [a + r * b + tau * c + nu * d for a, b, c, d in zip(s2d, n, c1, c2)]


def _segment_free(qa, qb, ha, hb) -> dict:
    """No imaginary-axis root of (1 − λ) qa + λ qb for λ ∈ [0, 1] (exact).

    ``ha``/``hb``: the end is proved Hurwitz (Routh), so a resultant zero exactly at that end
    is not a crossing.
    """
    d = [y - x for x, y in zip(qa, qb)]
    if not any(d):
        return {"free": bool(ha), "resultant_roots": 0}
    c0a, c0b = qa[-1], qb[-1]
    const_ok = c0a != 0 and c0b != 0 and (c0a > 0) == (c0b > 0)
    res = _segment_resultant(qa, d)
    if res is None or res.is_zero:
        return {"free": None, "resultant_roots": None, "constant_term_ok": bool(const_ok)}
    cnt = int(res.count_roots(0, 1))
    if ha and res.eval(0) == 0:
        cnt -= 1
    if hb and res.eval(1) == 0:
        cnt -= 1
    return {"free": bool(const_ok and cnt == 0), "resultant_roots": cnt,
            "constant_term_ok": bool(const_ok)}


def hull_hurwitz(vertices) -> dict:
    """Exact test that every polynomial in the convex hull of ``vertices`` is Hurwitz.

    Sufficient conditions checked: every vertex Hurwitz (exact Routh) and every segment
    between two vertices free of imaginary-axis roots (exact resultant / Sturm / constant
    term). The segments include every edge of the hull, so by zero exclusion the whole hull
    is Hurwitz when the degree is constant on it (or drops by one only on a face where the
    next coefficient keeps its sign, as at τ = 0 here; see the module docstring).

    Parameters
    ----------
    vertices : sequence of list of Fraction
        Coefficient lists, highest power first, all of the same length.

    Returns
    -------
    dict
        ``hurwitz`` (True: proved; False: a vertex is not Hurwitz; None: a segment may cross
        or is degenerate), ``unstable_vertex`` (index or None), ``segments_checked``,
        ``failed_segments`` (index pairs).
    """
    uniq = []
    for v in vertices:
        if v not in uniq:
            uniq.append(v)
    counts = [routh_unstable_count(v) for v in uniq]
    for i, c in enumerate(counts):
        if c is not None and c > 0:
            return {"hurwitz": False, "unstable_vertex": i, "segments_checked": 0,
                    "failed_segments": [], "n_vertices": len(uniq)}
    hur = [c == 0 for c in counts]
    failed = []
    n_seg = 0
    for i, j in itertools.combinations(range(len(uniq)), 2):
        n_seg += 1
        if not _segment_free(uniq[i], uniq[j], hur[i], hur[j])["free"]:
            failed.append((i, j))
    ok = all(hur) and not failed
    return {"hurwitz": True if ok else None, "unstable_vertex": None, "segments_checked": n_seg,
            "failed_segments": failed, "n_vertices": len(uniq)}


# ----------------------------------------------------------------------------- certificate
@dataclass(frozen=True)
class StiffnessBoxCertificate:
    """Exact frozen stability over τ_m × K_e × all configurations.

    Attributes
    ----------
    status : str
        ``certified`` (every frozen loop with τ_m, K_e in the ranges and any configuration
        is Hurwitz), ``unstable`` (exact Routh count > 0 at ``witness``), ``not_certified``.
    tau_interval_s : (float, float)
    stiffness_range_N_per_m : (float, float)
    nominal_stiffness_N_per_m : float
    pieces : list of dict
        Per K_e piece: its range, the κ'/r range used and the hull test result.
    witness : dict or None
        ``{"tau_m_s", "stiffness_N_per_m", "kappa_1_s2", "rhp_roots"}``.
    reason : str
    wall_s : float
    """

    status: str
    tau_interval_s: tuple
    stiffness_range_N_per_m: tuple
    nominal_stiffness_N_per_m: float
    pieces: list = field(default_factory=list)
    witness: dict | None = None
    reason: str = ""
    wall_s: float = 0.0

    @property
    def certified(self) -> bool:
        """True when frozen stability on the whole box is proved."""
        return self.status == "certified"


def _k_range(K_lo, K_hi, K_nom, params, n=5):
    """Range of κ'/r over the circle and a geometric grid of K_e in [K_lo, K_hi] (float)."""
    Ks = np.geomspace(K_lo, K_hi, n) if K_hi > K_lo else np.array([K_lo])
    lo, hi = math.inf, -math.inf
    per_K = []
    for K in Ks:
        k0, k1 = kappa_range_at_stiffness(float(K), params)
        r = float(K) / K_nom
        lo, hi = min(lo, k0 / r), max(hi, k1 / r)
        per_K.append((float(K), k0, k1))
    return lo, hi, per_K


def _witness(basis, tau_points, per_K, K_nom):
    """Exact Routh at real members: K_e grid × the extreme configurations × τ points."""
    for K, k0, k1 in per_K:
        r = stiffness_ratio(K, K_nom)
        for kap in (k0, k1):
            for t in tau_points:
                T = Fraction(t)
                cnt = routh_unstable_count(_poly_at(basis, r, T, T * Fraction(kap)))
                if cnt is not None and cnt > 0:
                    return {"tau_m_s": float(t), "stiffness_N_per_m": float(K),
                            "kappa_1_s2": float(kap), "rhp_roots": int(cnt)}
    return None


def _piece_vertices(basis, r_a, r_b, taus, k_a, k_b):
    out = []
    for r in (r_a, r_b):
        for t in taus:
            for k in (k_a, k_b):
                out.append(_poly_at(basis, r, t, t * r * k))
    return out


def frozen_stiffness_certificate(controller, tau_interval_s: tuple[float, float],
                                 stiffness_range_N_per_m: tuple[float, float], *,
                                 nominal_stiffness_N_per_m: float | None = None,
                                 params: StudyParams | None = None,
                                 lag_on_force_compensation: bool = True,
                                 max_depth: int = 4) -> StiffnessBoxCertificate:
    """Prove every frozen loop on τ_m × K_e × configuration Hurwitz, or find an exact witness.

    Parameters
    ----------
    controller : ForceController or python-control LTI object
        SISO force controller designed for the nominal stiffness (e_F in N → v).
    tau_interval_s : (float, float)
        [τ_a, τ_b] (s), 0 < τ_a ≤ τ_b.
    stiffness_range_N_per_m : (float, float)
        True surface stiffness range [K_lo, K_hi] (N/m), e.g. (3e5, 3e6).
    nominal_stiffness_N_per_m : float, optional
        The K_e the law divides by (default ``params.environment.stiffness_N_per_m``, 10⁶).
    params : StudyParams, optional
        Robot, task and surface geometry (the surface stiffness is replaced by each K_e).
    lag_on_force_compensation : bool
        Evaluation model (True) or the counterfactual without the lagged compensation.
    max_depth : int
        Largest number of halvings (geometric) of the K_e range.

    Returns
    -------
    StiffnessBoxCertificate
    """
    t0 = time.perf_counter()
    c = as_force_controller(controller)
    params = StudyParams() if params is None else params
    ta, tb = _check_tau_interval(tau_interval_s)
    K_lo, K_hi = _check_stiffness_range(stiffness_range_N_per_m)
    K_nom = (params.environment.stiffness_N_per_m if nominal_stiffness_N_per_m is None
             else _check_positive_float("nominal_stiffness_N_per_m", nominal_stiffness_N_per_m))
    if not isinstance(max_depth, int) or max_depth < 0:
        raise ValueError(f"`max_depth` must be an int >= 0, got {max_depth!r}")
    basis = stiffness_polynomial_basis(c, lag_on_force_compensation=lag_on_force_compensation)
    taus = (Fraction(ta), Fraction(tb))
    tau_pts = [ta, tb] if tb == ta else [ta, math.sqrt(ta * tb), tb]

    def done(status, reason="", witness=None, pieces=()):
        return StiffnessBoxCertificate(status, (ta, tb), (K_lo, K_hi), float(K_nom),
                                       list(pieces), witness, reason, time.perf_counter() - t0)

    stack = [(K_lo, K_hi, 0)]
    pieces = []
    failed = []
    while stack:
        a, b, depth = stack.pop()
        k_a, k_b, per_K = _k_range(a, b, K_nom, params)
        w = _witness(basis, tau_pts, per_K, K_nom)
        if w is not None:
            return done("unstable", f"{w['rhp_roots']} right-half-plane root(s) at tau_m = "
                        f"{w['tau_m_s']:.6g} s, K_e = {w['stiffness_N_per_m']:.6g} N/m, "
                        f"kappa = {w['kappa_1_s2']:.6g} 1/s^2 (exact Routh)", w, pieces)
        r_a, r_b = stiffness_ratio(a, K_nom), stiffness_ratio(b, K_nom)
        hull = hull_hurwitz(_piece_vertices(basis, r_a, r_b, taus, Fraction(k_a),
                                            Fraction(k_b)))
        piece = {"stiffness_N_per_m": (a, b), "kappa_over_ratio_1_s2": (k_a, k_b),
                 "hurwitz": hull["hurwitz"], "segments_checked": hull["segments_checked"],
                 "depth": depth}
        if hull["hurwitz"]:
            pieces.append(piece)
            continue
        if depth < max_depth and b > a:
            m = math.sqrt(a * b)
            stack.extend([(m, b, depth + 1), (a, m, depth + 1)])
            continue
        pieces.append(piece)
        failed.append(piece)
    pieces.sort(key=lambda p: p["stiffness_N_per_m"][0])
    if not failed:
        return done("certified", pieces=pieces)
    # a float search over the failed pieces for an exact witness inside the real family
    for p in failed:
        a, b = p["stiffness_N_per_m"]
        _, _, per_K = _k_range(a, b, K_nom, params, n=9)
        w = _witness(basis, list(np.geomspace(ta, tb, 9)) if tb > ta else [ta], per_K, K_nom)
        if w is not None:
            return done("unstable", f"{w['rhp_roots']} right-half-plane root(s) at tau_m = "
                        f"{w['tau_m_s']:.6g} s, K_e = {w['stiffness_N_per_m']:.6g} N/m, "
                        f"kappa = {w['kappa_1_s2']:.6g} 1/s^2 (exact Routh)", w, pieces)
    spans = ", ".join(f"[{p['stiffness_N_per_m'][0]:.4g}, {p['stiffness_N_per_m'][1]:.4g}]"
                      for p in failed)
    return done("not_certified", f"the vertex-hull test fails on K_e piece(s) {spans} N/m "
                "after the allowed splits; no unstable member found", None, pieces)


# ----------------------------------------------------------------------------- lag margin
def margin_over_stiffness(controller, stiffness_range_N_per_m: tuple[float, float], *,
                          nominal_stiffness_N_per_m: float | None = None,
                          params: StudyParams | None = None,
                          lag_on_force_compensation: bool = True, n_stiffness: int = 7,
                          certify: bool = True, max_depth: int = 4):
    """Smallest lag margin over every configuration and every true stiffness in a range.

    For each K_e of a geometric grid (refined around the grid minimum) the margin over the
    configurations at that K_e (``margin_over_kappa`` with the exact ratio r) is computed;
    the smallest is then certified on the whole K_e × κ' continuum: the exact per-point
    checks of :func:`lag_margin` at the worst (K_e, κ') (stable just below τ_max, unstable
    just above) and the vertex-hull test of the module docstring on
    [0, τ_lo] × [r_a, r_b] × [k_a, k_b], the K_e range split up to ``max_depth`` times.

    Parameters
    ----------
    controller : ForceController or python-control LTI object
    stiffness_range_N_per_m : (float, float)
        [K_lo, K_hi] (N/m).
    nominal_stiffness_N_per_m : float, optional
        Default ``params.environment.stiffness_N_per_m``.
    params : StudyParams, optional
    lag_on_force_compensation : bool
    n_stiffness : int
        Grid size in K_e (≥ 1).
    certify : bool
        Run the exact checks.
    max_depth : int

    Returns
    -------
    worst : LagMargin
        ``checks`` gains ``stiffness_N_per_m`` (the worst K_e) and, when certified,
        ``stiffness_range_certified``.
    stiffness_grid_N_per_m, taus : ndarray
        The K_e grid and its float margins (s).
    """
    from scipy.optimize import minimize_scalar

    from rtverify.certify._margin import margin_over_kappa

    c = as_force_controller(controller)
    params = StudyParams() if params is None else params
    K_lo, K_hi = _check_stiffness_range(stiffness_range_N_per_m)
    K_nom = (params.environment.stiffness_N_per_m if nominal_stiffness_N_per_m is None
             else _check_positive_float("nominal_stiffness_N_per_m", nominal_stiffness_N_per_m))
    if not isinstance(n_stiffness, int) or n_stiffness < 1:
        raise ValueError(f"`n_stiffness` must be an int >= 1, got {n_stiffness!r}")
    lag = lag_on_force_compensation

    def at(K, cert):
        kap = kappa_range_at_stiffness(K, params)
        return margin_over_kappa(c, kap, lag_on_force_compensation=lag, certify=cert,
                                 stiffness_ratio=stiffness_ratio(K, K_nom))[0]

    Ks = np.geomspace(K_lo, K_hi, n_stiffness) if K_hi > K_lo else np.array([K_lo])
    ms = [at(float(K), False) for K in Ks]
    taus = np.array([m.tau_max_s if m.status != "unstable_nominal" else 0.0 for m in ms])
    i = int(np.argmin(taus))
    K_best = float(Ks[i])
    if 0 < i < Ks.size - 1 and 0 < taus[i] < math.inf:
        res = minimize_scalar(lambda lk: at(math.exp(lk), False).tau_max_s,
                              bounds=(math.log(Ks[i - 1]), math.log(Ks[i + 1])),
                              method="bounded", options={"xatol": 1e-4})
        if res.fun < taus[i]:
            K_best = float(math.exp(res.x))
    worst = at(K_best, certify)
    checks = dict(worst.checks, stiffness_N_per_m=K_best,
                  stiffness_range_N_per_m=(K_lo, K_hi))
    if not certify or worst.status != "certified" or not math.isfinite(worst.tau_max_s):
        return replace(worst, checks=checks), Ks, taus
    tri = _margin_hull(c, worst.checks["tau_lo_s"], (K_lo, K_hi), K_nom, params, lag, max_depth)
    checks.update(stiffness_range_certified=tri["certified"], stiffness_pieces=tri["pieces"])
    if not tri["certified"]:
        checks["reason"] = ("the margin at the float-worst (K_e, configuration) is not "
                            "proved on the whole K_e range (vertex-hull test)")
        return replace(worst, status="not_certified", checks=checks), Ks, taus
    return replace(worst, checks=checks), Ks, taus


def _margin_hull(controller, tau_lo_s, K_range, K_nom, params, lag, max_depth):
    """Hull test on [0, τ_lo] × K_e × configurations (module docstring), K_e split as needed."""
    basis = stiffness_polynomial_basis(controller, lag_on_force_compensation=lag)
    taus = (Fraction(0), Fraction(tau_lo_s))
    stack = [(K_range[0], K_range[1], 0)]
    pieces = []
    ok = True
    while stack:
        a, b, depth = stack.pop()
        k_a, k_b, _ = _k_range(a, b, K_nom, params)
        hull = hull_hurwitz(_piece_vertices(basis, stiffness_ratio(a, K_nom),
                                            stiffness_ratio(b, K_nom), taus, Fraction(k_a),
                                            Fraction(k_b)))
        if hull["hurwitz"]:
            pieces.append((a, b))
        elif depth < max_depth and b > a:
            m = math.sqrt(a * b)
            stack.extend([(m, b, depth + 1), (a, m, depth + 1)])
        else:
            ok = False
            pieces.append((a, b))
    return {"certified": ok, "pieces": sorted(pieces)}
