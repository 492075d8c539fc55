"""One decided answer for a force controller over τ_m ∈ [τ_lo, τ_hi] × all configurations.

Routes (each reports its own status; the decision combines them):

``frozen_edge``
    Exact, frozen configurations: every constant (τ_m, κ') in the box is Hurwitz
    (``_edge.frozen_box_certificate``, edge theorem + exact resultant/Sturm/Routh), or an
    exact witness of instability.
``lmi_rate``
    Time-varying configuration with the rate bound |κ̇| ≤ r along the trajectory, every
    constant τ_m: a parameter-dependent Lyapunov function P(θ, κ) (θ = 1/τ_m) from
    ``lmi.box_parameter_stability`` (tensor-Bernstein conditions, strict), solved by
    Clarabel and, if that does not certify, by SDPA in multiprecision (GMP) when installed;
    a certificate counts only after ``Certificate.verify(exact=True)``.

Decision: ``unstable`` if the frozen route has an exact witness; ``certified`` if the
rate-bounded Lyapunov route proves stability (it covers constant configurations too; the
frozen route is then a second, independent exact check of the frozen part); otherwise
``not_certified`` with the measured reason (e.g. frozen-stable on the whole box, the
Lyapunov LMI's best strictness negative). A solver failure is never the final answer: it
is reported inside the route, and the decision says what was and was not proved.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from rtverify.certify._edge import frozen_box_certificate
from rtverify.certify._linear import (kappa_range, kappa_rate_bound, normal_axis_affine,
                                      static_response_transform)
from rtverify.certify._margin import margin_over_kappa
from rtverify._io import to_jsonable
from rtverify.controller import as_force_controller

__all__ = ["LoopCertificate", "certify_loop", "DEFAULT_TAU_RANGE_S", "preconditioner_of",
           "modal_preconditioner"]

DEFAULT_TAU_RANGE_S = (1.0 / 800.0, 1.0 / 200.0)

#: SDPA-GMP options of the multiprecision step (merged into lmi's defaults): one thread —
#: the study runs one certificate per core, and more threads than cores only slow it down.
_SDPA_OPTIONS = {"numThreads": 1}


@dataclass(frozen=True)
class LoopCertificate:
    """Decided robust-stability answer for one controller.

    Attributes
    ----------
    status : str
        ``certified`` | ``unstable`` | ``not_certified``.
    tau_m_range_s : (float, float)
    kappa_range_1_s2 : (float, float)
    kappa_rate_1_s3 : float
    tau_max_s : float
        Frozen worst-configuration lag margin (s); ``nan`` if unstable at τ → 0.
    tau_max_status : str
        Status of that margin (``certified`` = proved on the κ continuum).
    routes : dict
        Per route: ``status`` and details.
    witness : dict or None
        For ``unstable``: ``tau_m_s``, ``kappa_1_s2``, ``rhp_roots`` (exact Routh count) and,
        with a stiffness range, ``stiffness_N_per_m``.
    reason : str
    wall_s : float
    preconditioner : ndarray or None
        For a certificate from the Lyapunov route: a similarity in which its Lyapunov
        function is ≈ yᵀy (``preconditioner_of``), to pass as a ``hints`` entry when
        certifying a neighbouring loop. Not part of ``as_dict``.
    stiffness_range_N_per_m : (float, float) or None
        True-stiffness range covered (None: the nominal K_e only).
    """

    status: str
    tau_m_range_s: tuple
    kappa_range_1_s2: tuple
    kappa_rate_1_s3: float
    tau_max_s: float
    tau_max_status: str
    routes: dict = field(default_factory=dict)
    witness: dict | None = None
    reason: str = ""
    wall_s: float = 0.0
    preconditioner: np.ndarray | None = field(default=None, repr=False, compare=False)
    stiffness_range_N_per_m: tuple | None = None

    @property
    def certified(self) -> bool:
        """True when stability over the whole set is proved."""
        return self.status == "certified"

    def as_dict(self) -> dict:
        """JSON-ready dictionary (floats in SI units, non-finite as None)."""
        return to_jsonable({"status": self.status, "tau_m_range_s": self.tau_m_range_s,
                            "kappa_range_1_s2": self.kappa_range_1_s2,
                            "kappa_rate_1_s3": self.kappa_rate_1_s3, "tau_max_s": self.tau_max_s,
                            "tau_max_status": self.tau_max_status, "routes": self.routes,
                            "witness": self.witness, "reason": self.reason,
                            "wall_s": self.wall_s,
                            "stiffness_range_N_per_m": self.stiffness_range_N_per_m},
                           nonfinite_to_none=True)


def _lyapunov_data(controller, kappa_interval, theta_mid, Ke):
    """The model A(θ, κ) = A00 + θ A1 + κ A2 and a preconditioning similarity M.

    A00, A1 come from ``normal_axis_affine`` at κ = 0 (the float data of the realisation
    that is simulated), A2 = ∂A/∂κ = −e₃e₂ᵀ exactly. M = D⁻¹ T_z: the change of controller
    state z' = z − z_ss(e) that removes the static response (``static_response_transform``)
    and a power-of-two balancing D of the centre vertex. The Lyapunov route applies M exactly.
    """
    A00, A1 = normal_axis_affine(controller, 0.0, stiffness_N_per_m=Ke)
    A2 = np.zeros_like(A00)
    A2[2, 1] = -1.0
    Tz = static_response_transform(controller, Ke)
    if Tz is None:
        Tz = np.eye(A00.shape[0])
    k0, k1 = kappa_interval
    mid = Tz @ (A00 + theta_mid * A1 + 0.5 * (k0 + k1) * A2) @ np.linalg.inv(Tz)
    _, (d, _) = sla.matrix_balance(mid, permute=False, separate=True)
    return A00, A1, A2, np.diag(1.0 / d) @ Tz


def preconditioner_of(cert) -> np.ndarray | None:
    """A float similarity in which an exactly verified Lyapunov certificate has P ≈ I.

    For a certificate of ``lmi.box_parameter_stability_refined`` with transform M and
    normalised P(θ̂, κ̂), returns R M (R = Λ^½ Vᵀ from the eigendecomposition of the centre
    value P(½, ½)), rounded to floats: in y = R M x that Lyapunov function is ≈ yᵀy. Used as
    a ``hint`` for a neighbouring loop (another ω0, another design parameter), where it is
    only a preconditioner: any invertible matrix is admissible, because the route applies
    it in exact arithmetic and re-checks the result exactly. None if not certified.
    """
    if cert is None or cert.status != "certified":
        return None
    V = cert.variables
    Pm = (np.asarray(V["P0"], dtype=float) + 0.5 * np.asarray(V["P1"], dtype=float)
          + 0.5 * np.asarray(V["P2"], dtype=float))
    w, Q = np.linalg.eigh(0.5 * (Pm + Pm.T))
    if not w[0] > 0:
        return None
    H = (np.sqrt(w)[:, None] * Q.T) @ np.asarray(cert.info["transform"], dtype=float)
    return H if np.all(np.isfinite(H)) else None


#: Largest condition number of the centre's real modal basis for which the modal route is
#: tried (above it the basis distorts the problem more than it helps; cost only).
MODAL_MAX_COND = 1.0e4


def modal_preconditioner(controller, tau_range, kappa_interval, Ke=1.0e6):
    """The real modal basis of the centre loop as a similarity, or None.

    With ``A_c = M A(θ_c, κ_c) M⁻¹`` (``M`` the default similarity of the Lyapunov route,
    θ_c and κ_c the interval centres) and its real modal decomposition ``A_c = T Λ T⁻¹``
    (``Λ`` real block diagonal, columns of ``T`` of unit length), returns ``T⁻¹ M``: in
    y = T⁻¹ M x the centre loop is block diagonal, so P ≈ diag is a Lyapunov function
    there and the box LMI is well scaled for a double-precision solver when the loop's
    modes do not span many decades. Only a preconditioner: the route applies it in exact
    arithmetic and re-checks the result exactly. None when ``cond(T)`` exceeds
    :data:`MODAL_MAX_COND` or the decomposition fails.

    Parameters
    ----------
    controller : ForceController
    tau_range : (float, float)
        τ_m interval (s).
    kappa_interval : (float, float)
        κ' interval (1/s²).
    Ke : float
        Environment stiffness (N/m).

    Returns
    -------
    ndarray or None
    """
    th = (1.0 / tau_range[1], 1.0 / tau_range[0])
    thc = 0.5 * (th[0] + th[1])
    A00, A1, A2, M = _lyapunov_data(controller, kappa_interval, thc, Ke)
    try:
        Ac = M @ (A00 + thc * A1 + 0.5 * (kappa_interval[0] + kappa_interval[1]) * A2) \
            @ np.linalg.inv(M)
        w, V = np.linalg.eig(Ac)
        order = np.argsort(np.abs(w), kind="stable")
        w, V = w[order], V[:, order]
        cols, used = [], np.zeros(len(w), dtype=bool)
        for i in range(len(w)):
            if used[i]:
                continue
            used[i] = True
            if w[i].imag == 0.0:
                cols.append(V[:, i].real)
                continue
            j = [k for k in range(len(w)) if not used[k]
                 and abs(w[k] - np.conj(w[i])) <= 1e-8 * abs(w[i])]
            if not j:
                return None
            used[j[0]] = True
            cols += [V[:, i].real, V[:, i].imag]
        T = np.column_stack(cols)
        T = T / np.linalg.norm(T, axis=0)
        if not np.all(np.isfinite(T)) or np.linalg.cond(T) > MODAL_MAX_COND:
            return None
        H = np.linalg.solve(T, M)
    except np.linalg.LinAlgError:
        return None
    return H if np.all(np.isfinite(H)) else None


def _lyapunov_certificate(controller, tau_range, kappa_interval, rate, Ke, use_sdpa,
                          hints=(), modal=True, common_kappa=True):
    """The rate-bounded Lyapunov certificate (``lmi.Certificate``, exactly verified or not).

    ``lmi.box_parameter_stability_refined`` on the model of ``_lyapunov_data``. Each matrix
    of ``hints`` (a preconditioner from a neighbouring loop, ``preconditioner_of``; shape
    must match) is tried first as the similarity, Clarabel only; then the default similarity
    with the full route (with ``use_sdpa=False`` only its Clarabel steps). With
    ``modal=True`` the centre loop's real modal basis (``modal_preconditioner``) is that
    route's alternative similarity: tried with Clarabel after the default similarity and
    before the multiprecision step (route ``modal+clarabel``). With ``common_kappa=True`` the
    multiprecision step first solves the SDP with P independent of κ (route
    ``common_kappa+sdpa_gmp``) and re-solves the full problem in the congruence of its
    solution (``common_kappa+congruence+…``) before the full multiprecision SDP, which is
    then skipped (``lmi.box_parameter_stability_refined(congruence_from_common=True)``).
    Whatever route certifies,
    the certificate counts only after ``Certificate.verify(exact=True)``.
    """
    from lmi import box_parameter_stability_refined

    # θ = 1/τ_m, rounded outwards so that the certified interval contains the asked one
    th = (float(np.nextafter(1.0 / tau_range[1], 0.0)), float(np.nextafter(1.0 / tau_range[0],
                                                                             np.inf)))
    A00, A1, A2, M = _lyapunov_data(controller, kappa_interval, 0.5 * (th[0] + th[1]), Ke)
    tried = []
    for H in hints:
        H = np.asarray(H, dtype=float)
        if H.shape != M.shape or not np.all(np.isfinite(H)):
            continue
        try:
            c = box_parameter_stability_refined(A00, A1, A2, th, kappa_interval,
                                                kappa_rate=rate, transform=H, sdpa_options={})
        except ValueError:                   # a singular hint: skip it
            continue
        tried += [dict(a, step="hint+" + a["step"]) for a in c.info.get("attempts", [])]
        if c.status == "certified":
            return dataclasses.replace(c, info=dict(c.info, route="hint+clarabel",
                                                    attempts=tried))
    Hm = modal_preconditioner(controller, tau_range, kappa_interval, Ke) if modal else None
    cert = box_parameter_stability_refined(A00, A1, A2, th, kappa_interval, kappa_rate=rate,
                                           transform=M,
                                           sdpa_options=_SDPA_OPTIONS if use_sdpa else {},
                                           alternatives=() if Hm is None else (("modal", Hm),),
                                           common_kappa_first=common_kappa,
                                           congruence_from_common=common_kappa)
    if tried:
        cert = dataclasses.replace(cert, info=dict(cert.info, attempts=tried + list(
            cert.info.get("attempts", []))))
    return cert


def _lmi_route(controller, tau_range, kappa_interval, rate, Ke, use_sdpa, hints=(),
               modal=True, common_kappa=True):
    t0 = time.perf_counter()
    cert = _lyapunov_certificate(controller, tau_range, kappa_interval, rate, Ke, use_sdpa,
                                 hints, modal=modal, common_kappa=common_kappa)
    attempts = [{k: v for k, v in a.items()} for a in cert.info.get("attempts", [])]
    out = {"status": "certified" if cert.status == "certified" else "not_certified",
           "route": cert.info.get("route"), "attempts": attempts,
           "wall_s": time.perf_counter() - t0}
    if cert.status == "certified":
        out["proves"] = ("time-varying kappa with |dkappa/dt| <= rate, every constant tau_m "
                         "in the range: parameter-dependent Lyapunov function of an exactly "
                         "similar system, every strict LMI checked in exact arithmetic")
    else:
        # the strictness of the affine P(θ, κ) problem in the route's own coordinates (a
        # hint's or the modal basis' problem is normalised differently, the common-κ SDP is
        # a smaller family); the re-solves in a congruence count
        slacks = [a["slack"] for a in attempts if a.get("slack") is not None
                  and not a["step"].startswith(("hint+", "modal+"))
                  and a["step"] != "common_kappa+sdpa_gmp"]
        out["best_slack"] = max(slacks) if slacks else None
    return out, cert


def certify_loop(controller, tau_m_range_s: tuple[float, float] = DEFAULT_TAU_RANGE_S, *,
                 kappa_interval_1_s2: tuple[float, float] | None = None,
                 kappa_rate_1_s3: float | None = None, stiffness_N_per_m: float = 1.0e6,
                 use_sdpa: bool = True, lyapunov: bool = True,
                 hints=(),
                 stiffness_range_N_per_m: tuple[float, float] | None = None,
                 modal: bool = True, common_kappa: bool = True) -> LoopCertificate:
    """Decide robust stability of a force controller's loop over τ_m and all configurations.

    Parameters
    ----------
    controller : ForceController or python-control LTI object
        SISO force controller, e_F (N) → v.
    tau_m_range_s : (float, float)
        [τ_lo, τ_hi] (s), 0 < τ_lo ≤ τ_hi; default [1/800, 1/200].
    kappa_interval_1_s2 : (float, float), optional
        κ' = K_e/m_n range (1/s²); default: the whole range along the task circle.
    kappa_rate_1_s3 : float, optional
        Bound on |κ̇| (1/s³); default: the task's own (``kappa_rate_bound``).
    stiffness_N_per_m : float
        K_e (N/m).
    use_sdpa : bool
        Try SDPA-GMP (``sdpa-multiprecision``) when Clarabel does not certify.
    lyapunov : bool
        Run the rate-bounded Lyapunov route (False: frozen route only; the answer is then
        at best ``not_certified``, since time variation is not covered).
    hints : sequence of ndarray
        Preconditioners from neighbouring loops (``LoopCertificate.preconditioner``), tried
        first with Clarabel before the full route; they change the cost, never what a
        ``certified`` answer proves (each is applied exactly and the result re-checked
        exactly).
    modal : bool
        Try the centre loop's real modal basis (``modal_preconditioner``) with Clarabel
        before the multiprecision step (cost only; False: the earlier route).
    common_kappa : bool
        Solve the smaller multiprecision SDP with P independent of κ' first
        (``lmi.box_parameter_stability(kappa_dependent=False)``), then the full problem in
        the congruence of its solution instead of the full multiprecision SDP (cost only, a
        certificate is checked against the full LMI set; False: the earlier route).
    stiffness_range_N_per_m : (float, float), optional
        True surface stiffness range [K_lo, K_hi] (N/m); the law keeps dividing by the
        nominal ``stiffness_N_per_m``. The frozen route becomes
        ``frozen_stiffness_certificate`` (exact, τ_m × K_e × κ'), the margin
        ``margin_over_stiffness``; κ' ranges are those of each true K_e. The rate-bounded
        Lyapunov route is affine in (1/τ_m, κ') and runs only for a single K_e
        (lo = hi, the controller scaled by K_e/K_e,nom in floating point); for a proper range
        the answer is at best ``not_certified`` (time variation of κ' not covered).

    Returns
    -------
    LoopCertificate
    """
    t0 = time.perf_counter()
    controller = as_force_controller(controller)
    try:
        lo, hi = (float(x) for x in tau_m_range_s)
    except (TypeError, ValueError):
        raise TypeError("`tau_m_range_s` must be a pair (lo, hi) of floats (s)") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo <= hi):
        raise ValueError(f"`tau_m_range_s` must satisfy 0 < lo <= hi < inf (s), got "
                         f"{tau_m_range_s!r}")
    kap = tuple(kappa_range()) if kappa_interval_1_s2 is None else \
        tuple(float(x) for x in kappa_interval_1_s2)
    rate = kappa_rate_bound() if kappa_rate_1_s3 is None else float(kappa_rate_1_s3)
    if not (math.isfinite(rate) and rate >= 0):
        raise ValueError(f"`kappa_rate_1_s3` must be finite and >= 0 (1/s^3), got {rate!r}")
    if stiffness_range_N_per_m is not None:
        return _certify_stiffness_range(controller, (lo, hi), stiffness_range_N_per_m,
                                        kappa_interval_1_s2, rate, stiffness_N_per_m,
                                        use_sdpa, lyapunov, t0, modal)
    frozen = frozen_box_certificate(controller, (lo, hi), kap)
    routes = {"frozen_edge": {"status": frozen.status, "reason": frozen.reason,
                              "proves": "every frozen (tau_m, kappa) in the box (exact)",
                              "wall_s": frozen.wall_s}}
    worst, _, _ = margin_over_kappa(controller, kap, certify=True)
    tau_max = worst.tau_max_s if worst.status != "unstable_nominal" else math.nan
    common = dict(tau_m_range_s=(lo, hi), kappa_range_1_s2=kap, kappa_rate_1_s3=rate,
                  tau_max_s=float(tau_max), tau_max_status=worst.status)
    if frozen.status == "unstable":
        return LoopCertificate("unstable", routes=routes, witness=frozen.witness,
                               reason=frozen.reason, wall_s=time.perf_counter() - t0, **common)
    if not lyapunov:
        routes["lmi_rate"] = {"status": "not_run"}
        return LoopCertificate("not_certified", routes=routes,
                               reason="frozen route: " + (frozen.status if frozen.certified
                                                          else frozen.reason)
                               + "; rate-bounded Lyapunov route not run",
                               wall_s=time.perf_counter() - t0, **common)
    lmi_r, cert = _lmi_route(controller, (lo, hi), kap, rate, stiffness_N_per_m, use_sdpa,
                             hints, modal=modal, common_kappa=common_kappa)
    routes["lmi_rate"] = lmi_r
    if lmi_r["status"] == "certified":
        # the rate-bounded certificate covers constant κ too, so it alone proves stability
        return LoopCertificate("certified", routes=routes, wall_s=time.perf_counter() - t0,
                               preconditioner=preconditioner_of(cert), **common)
    if frozen.certified:
        bs = lmi_r.get("best_slack")
        reason = ("frozen-stable on the whole (tau_m, kappa) box (exact edge theorem); the "
                  "rate-bounded Lyapunov LMI is not feasible in the affine P(theta, kappa) "
                  "family" + (f" (best normalised strictness {bs:.3g} < 0)" if bs is not None
                              and bs < 0 else " (solvers: " + ", ".join(
                                  f"{a['step']}={a['status']}" for a in lmi_r["attempts"])
                              + ")"))
    else:
        reason = "frozen route undecided: " + frozen.reason
    return LoopCertificate("not_certified", routes=routes, reason=reason,
                           wall_s=time.perf_counter() - t0, **common)


def _certify_stiffness_range(controller, tau_range, stiffness_range, kappa_interval, rate, K_nom,
                             use_sdpa, lyapunov, t0, modal=True):
    """``certify_loop`` over τ_m × K_e × configurations (see its ``stiffness_range_N_per_m``)."""
    from rtverify.certify._margin import scaled_controller
    from rtverify.certify._stiffness import (_check_stiffness_range, frozen_stiffness_certificate,
                                             kappa_range_at_stiffness, margin_over_stiffness,
                                             stiffness_ratio)

    K_lo, K_hi = _check_stiffness_range(stiffness_range)
    if kappa_interval is not None:
        raise ValueError("`kappa_interval_1_s2` cannot be combined with "
                         "`stiffness_range_N_per_m` (the kappa range follows from each K_e)")
    k_lo = kappa_range_at_stiffness(K_lo)
    k_hi = kappa_range_at_stiffness(K_hi)
    kap = (min(k_lo[0], k_hi[0]), max(k_lo[1], k_hi[1]))
    frozen = frozen_stiffness_certificate(controller, tau_range, (K_lo, K_hi),
                                          nominal_stiffness_N_per_m=K_nom)
    routes = {"frozen_edge": {"status": frozen.status, "reason": frozen.reason,
                              "proves": "every frozen (tau_m, K_e, kappa) in the box (exact, "
                                        "vertex hull of the multilinear family)",
                              "pieces": len(frozen.pieces), "wall_s": frozen.wall_s}}
    worst, _, _ = margin_over_stiffness(controller, (K_lo, K_hi), nominal_stiffness_N_per_m=K_nom)
    tau_max = worst.tau_max_s if worst.status != "unstable_nominal" else math.nan
    common = dict(tau_m_range_s=tuple(tau_range), kappa_range_1_s2=kap, kappa_rate_1_s3=rate,
                  tau_max_s=float(tau_max), tau_max_status=worst.status,
                  stiffness_range_N_per_m=(K_lo, K_hi))
    if frozen.status == "unstable":
        return LoopCertificate("unstable", routes=routes, witness=frozen.witness,
                               reason=frozen.reason, wall_s=time.perf_counter() - t0, **common)
    frozen_txt = ("frozen-stable on the whole (tau_m, K_e, kappa) box (exact)" if frozen.certified
                  else "frozen route undecided: " + frozen.reason)
    if not lyapunov or K_hi > K_lo:
        why = ("rate-bounded Lyapunov route not run" if not lyapunov else
               "the rate-bounded Lyapunov route does not cover a K_e range (the loop is "
               "multilinear in 1/tau_m and K_e), so time-varying configurations are not "
               "covered")
        routes["lmi_rate"] = {"status": "not_run", "reason": why}
        return LoopCertificate("not_certified", routes=routes, reason=f"{frozen_txt}; {why}",
                               wall_s=time.perf_counter() - t0, **common)
    scaled = scaled_controller(controller, stiffness_ratio(K_lo, K_nom))
    lmi_r, _ = _lmi_route(scaled, tau_range, k_lo, rate, K_nom, use_sdpa, modal=modal)
    lmi_r["note"] = "controller scaled by K_e/K_e,nom in floating point"
    routes["lmi_rate"] = lmi_r
    if lmi_r["status"] == "certified":
        return LoopCertificate("certified", routes=routes, wall_s=time.perf_counter() - t0,
                               **common)
    return LoopCertificate("not_certified", routes=routes,
                           reason=f"{frozen_txt}; the rate-bounded Lyapunov LMI did not certify",
                           wall_s=time.perf_counter() - t0, **common)
