"""Shared pieces of the LMI syntheses: result types, input checks, exact scaling,
known-state filters and the change-of-variables controller reconstruction.

The reconstruction follows Scherer, Gahinet & Chilali (IEEE TAC 42(7), 1997): with
``M Nᵀ = I - XY``, ``D_K = D̂``, ``C_K = (Ĉ - D_K C2 X) M⁻ᵀ``, ``B_K = N⁻¹(B̂ - Y B2 D_K)``,
``A_K = N⁻¹(Â - N B_K C2 X - Y B2 C_K Mᵀ - Y(A + B2 D_K C2)X) M⁻ᵀ`` (for ``D22 = 0``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

import control
import numpy as np

from . import _scaling
from .certificate import STATUSES, Certificate
from .plant import GeneralizedPlant, partition

#: SDP strictness on the scaled data.
SDP_STRICTNESS = 1e-8
#: Bound on the eigenvalues of X and Y (scaled data) in the minimisation stage.
XY_BOUND = 1e6
#: Relative tolerance on the closed-loop norm versus the LMI's γ in the re-check.
CLOSED_LOOP_RTOL = 1e-6


# --------------------------------------------------------------------------------------
# results
# --------------------------------------------------------------------------------------


def _check_status(status):
    if status not in STATUSES:
        raise ValueError(f"`status` must be one of {STATUSES}, got {status!r}")


@dataclass(frozen=True, eq=False, kw_only=True)
class SynthesisResultBase:
    """What every LMI synthesis returns (H∞: :class:`SynthesisResult`, H2:
    :class:`H2SynthesisResult`).

    Attributes
    ----------
    controller : control.StateSpace or None
        ``u = K y`` in the plant's original units (``None`` if none was obtained).
    status : str
        One of :data:`lmi.certificate.STATUSES`: ``"certified"`` (the closed loop with the
        delivered controller is stable, its independently recomputed norm is within the
        certified bound and the closed-loop certificate verifies), ``"not_certified"`` (a
        controller was obtained but a check failed), ``"infeasible"``, ``"solver_failed"``.
    certificate : Certificate or None
        Certificate of the closed loop with the delivered controller (built without an SDP
        solver); the one that decides ``certified``.
    lmi_certificate : Certificate or None
        Certificate of the synthesis LMIs (scaled, augmented plant).  Near the optimum the
        solver often ends ``optimal_inaccurate``; the controller is judged by
        ``certificate`` and the independent closed-loop checks, not by this one.
    closed_loop_stable : bool
        All closed-loop eigenvalues in the open left half plane.
    cond_XY : float
        Condition number of ``I - XY``.
    cond_M, cond_N : float
        Condition numbers of the reconstruction factors.
    message : str
        Explanation of the status.
    info : Mapping[str, Any]
        Scaling, timings, solver statuses.
    """

    controller: control.StateSpace | None
    status: str
    certificate: Certificate | None = None
    lmi_certificate: Certificate | None = None
    closed_loop_stable: bool = False
    cond_XY: float = float("nan")
    cond_M: float = float("nan")
    cond_N: float = float("nan")
    message: str = ""
    info: Mapping[str, Any] = field(default_factory=dict)

    #: ``"hinf"`` or ``"h2"`` (set by the subclasses).
    norm_kind = ""

    def __post_init__(self):
        _check_status(self.status)

    @property
    def certified(self) -> bool:
        """``status == "certified"``."""
        return self.status == "certified"

    @property
    def bound(self) -> float | None:
        """The certified level (γ for H∞, the H2 bound for H2)."""
        raise NotImplementedError

    @property
    def optimum(self) -> float | None:
        """The minimised level of the synthesis LMIs (γ* or the H2 optimum)."""
        raise NotImplementedError

    @property
    def closed_loop_norm(self) -> float | None:
        """The closed-loop norm recomputed independently of the solver."""
        raise NotImplementedError


@dataclass(frozen=True, eq=False, kw_only=True)
class SynthesisResult(SynthesisResultBase):
    """Outcome of :func:`lmi.hinf.hinf_synthesis` (attributes of
    :class:`SynthesisResultBase` plus the following).

    Attributes
    ----------
    gamma_lmi : float or None
        The γ at which the closed loop was certified (``||T_zw||∞ < gamma_lmi``).
    gamma_opt : float or None
        The minimised γ* (``None`` when ``gamma`` was given).
    gamma_closed_loop : float or None
        H∞ norm of ``lft_lower(P, K)`` recomputed by the Hamiltonian routine.

    Notes
    -----
    ``certificate`` is the bounded-real certificate of the closed loop on the exactly
    (power-of-two) scaled plant with the known states measured; with
    ``info["filter_certificate"]`` (stability of the known-state filter, whose error modes are
    unreachable from ``w``) it proves ``||T_zw||∞ < gamma_lmi`` for the original loop.
    """

    gamma_lmi: float | None = None
    gamma_opt: float | None = None
    gamma_closed_loop: float | None = None

    norm_kind = "hinf"

    @property
    def bound(self):
        return self.gamma_lmi

    @property
    def optimum(self):
        return self.gamma_opt

    @property
    def closed_loop_norm(self):
        return self.gamma_closed_loop


@dataclass(frozen=True, eq=False, kw_only=True)
class H2SynthesisResult(SynthesisResultBase):
    """Outcome of :func:`lmi.h2.h2_synthesis` (attributes of :class:`SynthesisResultBase`
    plus the following).

    Attributes
    ----------
    h2_lmi : float or None
        Certified bound ``sqrt(ν)`` of the final LMI.
    h2_opt : float or None
        Minimised H2 cost.
    h2_closed_loop : float or None
        H2 norm of the closed loop recomputed from the Gramian.
    """

    h2_lmi: float | None = None
    h2_opt: float | None = None
    h2_closed_loop: float | None = None

    norm_kind = "h2"

    @property
    def bound(self):
        return self.h2_lmi

    @property
    def optimum(self):
        return self.h2_opt

    @property
    def closed_loop_norm(self):
        return self.h2_closed_loop


@dataclass(frozen=True, eq=False)
class FeasibilityResult:
    """Outcome of :func:`hinf_feasible`; truthy iff feasibility was certified.

    Attributes
    ----------
    feasible : bool
        The synthesis LMIs at ``gamma`` were solved and their certificate verified.
    gamma : float
    status : str
    certificate : Certificate or None
    info : Mapping[str, Any]
    """

    feasible: bool
    gamma: float
    status: str
    certificate: Certificate | None
    info: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        _check_status(self.status)

    def __bool__(self) -> bool:
        return bool(self.feasible)


@dataclass(frozen=True, eq=False)
class ParameterSearchResult:
    """Outcome of :func:`maximize_parameter`.

    Attributes
    ----------
    value : float or None
        Largest parameter found feasible (lower end of the final bracket).
    upper : float or None
        Smallest parameter found infeasible (``None`` if ``hi`` itself is feasible).
    status : str
        ``"certified"`` when the final synthesis at ``value`` is certified; otherwise the
        final synthesis status, or ``"infeasible"`` when even ``lo`` fails.
    synthesis : SynthesisResult or None
        Synthesis at ``value`` with ``gamma`` fixed.
    log : tuple of dict
        One entry per solve: ``rho``, ``gamma_opt``, ``feasible``, ``status``, ``wall_s``.
    solves : int
    wall_s : float
        Total time, including problem construction.
    """

    value: float | None
    upper: float | None
    status: str
    synthesis: SynthesisResult | None
    log: tuple
    solves: int
    wall_s: float

    def __post_init__(self):
        _check_status(self.status)

    @property
    def certified(self) -> bool:
        """``status == "certified"``."""
        return self.status == "certified"


# --------------------------------------------------------------------------------------
# input handling and scaling
# --------------------------------------------------------------------------------------


def _unpack_plant(P, nmeas, ncon):
    if isinstance(P, GeneralizedPlant):
        omega = P.omega
        if nmeas is None:
            nmeas = P.nmeas
        if ncon is None:
            ncon = P.ncon
        P = P.P
    else:
        omega = None
    if not isinstance(P, control.StateSpace):
        raise TypeError(f"`P` must be a control.StateSpace or GeneralizedPlant, "
                        f"got {type(P).__name__}")
    if P.dt not in (0, None):
        raise ValueError(f"`P` must be continuous-time (dt = 0), got dt = {P.dt}")
    if nmeas is None or ncon is None:
        raise TypeError("`nmeas` and `ncon` are required unless `P` is a GeneralizedPlant")
    blocks = partition(P, nmeas, ncon)
    if P.nstates == 0:
        raise ValueError("`P` must have at least one state")
    return blocks, int(nmeas), int(ncon), omega


@dataclass(frozen=True)
class _Scaling:
    """Exact scaling of a plant: x = T x_s (T = diag 2^e), u = su u_s, y = sy y_s, s = ω s_s."""

    e: np.ndarray
    su: np.ndarray
    sy: np.ndarray
    omega: float


def _choose_scaling(blk, omega_hint):
    """Frequency scale, then control/measurement scales, then state balancing (all 2^k)."""
    A, B1, B2, C1, C2, D11, D12, D21, D22 = blk
    n = A.shape[0]
    if omega_hint is not None:
        w = _scaling.pow2(float(omega_hint))
    else:
        e0 = _scaling.balance_states(A, np.hstack([B1, B2]), np.vstack([C1, C2]))
        As, _, _ = _scaling.apply_state_scaling(e0, A, B1, C1)
        w = _scaling.pow2(_scaling.characteristic_frequency(As))
    Aw, B1w, B2w = A / w, B1 / w, B2 / w
    # gains at the (scaled) design frequency s = j, off the imaginary-axis poles
    s0 = 1j
    try:
        Rs = np.linalg.solve(s0 * np.eye(n) - Aw, np.hstack([B1w, B2w]))
    except np.linalg.LinAlgError:
        s0 = 1.0 + 1j
        Rs = np.linalg.solve(s0 * np.eye(n) - Aw, np.hstack([B1w, B2w]))
    nw = B1.shape[1]
    Pu = np.vstack([C1, C2]) @ Rs[:, nw:] + np.vstack([D12, D22])     # z, y <- u
    Py = C2 @ Rs + np.hstack([D21, D22])                              # y <- w, u
    su = np.array([_scaling.pow2(1.0 / max(np.linalg.norm(Pu[:, j]), 1e-300))
                   for j in range(B2.shape[1])])
    sy = np.array([_scaling.pow2(max(np.linalg.norm(Py[i, :nw]), 1e-300))
                   for i in range(C2.shape[0])])
    e = _scaling.balance_states(Aw, np.hstack([B1w, B2w * su[None, :]]),
                                np.vstack([C1, C2 / sy[:, None]]))
    return _Scaling(e, su, sy, w)


def _apply_scaling(blk, sc: _Scaling):
    A, B1, B2, C1, C2, D11, D12, D21, D22 = blk
    e, w = sc.e, sc.omega
    A_s = np.ldexp(A, e[None, :] - e[:, None]) / w
    B1_s = np.ldexp(B1, -e[:, None] + np.zeros((1, B1.shape[1]), int)) / w
    B2_s = np.ldexp(B2, -e[:, None] + np.zeros((1, B2.shape[1]), int)) / w * sc.su[None, :]
    C1_s = np.ldexp(C1, e[None, :] + np.zeros((C1.shape[0], 1), int))
    C2_s = np.ldexp(C2, e[None, :] + np.zeros((C2.shape[0], 1), int)) / sc.sy[:, None]
    D12_s = D12 * sc.su[None, :]
    D21_s = D21 / sc.sy[:, None]
    D22_s = D22 * sc.su[None, :] / sc.sy[:, None]
    return type(blk)(A_s, B1_s, B2_s, C1_s, C2_s, D11.copy(), D12_s, D21_s, D22_s)


def _unscale_controller(Ak, Bk, Ck, Dk, sc: _Scaling):
    """K(s) = S_u K_s(s/ω) S_y^-1 (exact)."""
    w = sc.omega
    return (Ak * w, Bk * w / sc.sy[None, :], Ck * sc.su[:, None],
            Dk * sc.su[:, None] / sc.sy[None, :])


def _balance_controller(Ak, Bk, Ck, Dk):
    """Exact power-of-two balancing of the controller realisation (near the optimum its
    entries grow large; a balanced realisation keeps it well conditioned)."""
    if Ak.shape[0] == 0:
        return Ak, Bk, Ck, Dk
    e = _scaling.balance_states(Ak, Bk, Ck)
    Ab, Bb, Cb = _scaling.apply_state_scaling(e, Ak, Bk, Ck)
    return Ab, Bb, Cb, Dk


def _check_gamma(gamma, name="gamma"):
    if gamma is None:
        return None
    if isinstance(gamma, bool) or not isinstance(gamma, (int, float, np.floating, np.integer)):
        raise TypeError(f"`{name}` must be a positive float or None, got {type(gamma).__name__}")
    if not (np.isfinite(gamma) and gamma > 0):
        raise ValueError(f"`{name}` must be a positive finite float, got {gamma}")
    return float(gamma)


def _check_backoff(backoff):
    if isinstance(backoff, bool) or not isinstance(backoff, (int, float, np.floating)):
        raise TypeError(f"`backoff` must be a float, got {type(backoff).__name__}")
    if not (0 <= backoff <= 1):
        raise ValueError(f"`backoff` must be in [0, 1], got {backoff}")
    return float(backoff)




# --------------------------------------------------------------------------------------
# known (exactly reconstructible) states
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _KnownFilter:
    """x_K' = AF x_K + BFy y + BFu u reproduces the known states exactly."""

    idx: tuple
    AF: np.ndarray
    BFy: np.ndarray
    BFu: np.ndarray


def _known_filter(blk, known, tol=1e-9):
    A, B1, B2, C1, C2, D11, D12, D21, D22 = blk
    n = A.shape[0]
    K = list(known)
    U = [i for i in range(n) if i not in set(K)]
    lhs = np.hstack([A[np.ix_(K, U)], B1[K]])
    rhs = np.hstack([C2[:, U], D21])
    M = np.linalg.lstsq(rhs.T, lhs.T, rcond=None)[0].T
    res = np.linalg.norm(lhs - M @ rhs)
    if res > tol * max(1.0, np.linalg.norm(lhs)):
        raise ValueError("`known_states` are not exact functions of (y, u): their dynamics "
                         f"depend on other states or on w beyond y (residual {res:.3g})")
    AF = A[np.ix_(K, K)] - M @ C2[:, K]
    if AF.size and not np.all(np.linalg.eigvals(AF).real < 0):
        raise ValueError("the filter reproducing `known_states` is not stable")
    return _KnownFilter(tuple(K), AF, M, B2[K] - M @ D22)


def _augment(blk, known):
    """Plant with the known states appended to the measurements."""
    if not known:
        return blk
    n = blk.A.shape[0]
    E = np.eye(n)[list(known)]
    k = len(known)
    return blk._replace(C2=np.vstack([blk.C2, E]),
                        D21=np.vstack([blk.D21, np.zeros((k, blk.D21.shape[1]))]),
                        D22=np.vstack([blk.D22, np.zeros((k, blk.D22.shape[1]))]))


def _fold_controller(Ak, Bk, Ck, Dk, ny, filt: _KnownFilter | None):
    """Controller on [y; x_K] -> controller on y, with the x_K filter inside."""
    if filt is None:
        return Ak, Bk, Ck, Dk
    Bcy, Bcx = Bk[:, :ny], Bk[:, ny:]
    Dcy, Dcx = Dk[:, :ny], Dk[:, ny:]
    AF, BFy, BFu = filt.AF, filt.BFy, filt.BFu
    A = np.block([[Ak, Bcx], [BFu @ Ck, AF + BFu @ Dcx]])
    B = np.vstack([Bcy, BFy + BFu @ Dcy])
    C = np.hstack([Ck, Dcx])
    return A, B, C, Dcy


# --------------------------------------------------------------------------------------
# reconstruction and checks
# --------------------------------------------------------------------------------------


def _reconstruct(blk, v):
    """Controller (A_K, B_K, C_K, D_K) and factors from the LMI variables (D22 = 0)."""
    A, B1, B2, C1, C2 = blk[:5]
    X, Y, Ah, Bh, Ch, Dh = (v[k] for k in ("X", "Y", "Ah", "Bh", "Ch", "Dh"))
    n = A.shape[0]
    R = np.eye(n) - X @ Y
    U, sv, Vt = np.linalg.svd(R)
    rs = np.sqrt(sv)
    M = U * rs[None, :]
    N = Vt.T * rs[None, :]
    Dk = Dh
    MinvT = np.linalg.inv(M).T
    Ninv = np.linalg.inv(N)
    Ck = (Ch - Dk @ C2 @ X) @ MinvT
    Bk = Ninv @ (Bh - Y @ B2 @ Dk)
    Ak = Ninv @ (Ah - N @ Bk @ C2 @ X - Y @ B2 @ Ck @ M.T - Y @ (A + B2 @ Dk @ C2) @ X) @ MinvT
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else float("inf")
    return (Ak, Bk, Ck, Dk), M, N, cond


def _d22_controller(Ak, Bk, Ck, Dk, D22):
    """Controller for the plant with D22 from the one designed for y - D22 u."""
    if not np.any(D22):
        return Ak, Bk, Ck, Dk
    Q = np.linalg.inv(np.eye(Dk.shape[0]) + Dk @ D22)
    return (Ak - Bk @ D22 @ Q @ Ck, Bk - Bk @ D22 @ Q @ Dk, Q @ Ck, Q @ Dk)


def _ss(Ak, Bk, Ck, Dk):
    return control.ss(Ak, Bk, Ck, Dk)


def _check_solver_options(solver_options):
    if solver_options is not None and not isinstance(solver_options, Mapping):
        raise TypeError(f"`solver_options` must be a dict or None, "
                        f"got {type(solver_options).__name__}")

