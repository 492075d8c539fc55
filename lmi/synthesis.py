"""Output-feedback H∞ and H2 synthesis by LMIs (change of variables), verified.

H∞ (Gahinet & Apkarian 1994; Scherer, Gahinet & Chilali 1997), for ``D22 = 0``: with
symmetric ``X, Y`` and ``Â, B̂, Ĉ, D̂``,

    [[AX + XAᵀ + B2Ĉ + (B2Ĉ)ᵀ,        *,                          *,     *  ],
     [Â + (A + B2D̂C2)ᵀ,             AᵀY + YA + B̂C2 + (B̂C2)ᵀ,    *,     *  ],
     [(B1 + B2D̂D21)ᵀ,               (YB1 + B̂D21)ᵀ,              -γI,   *  ],
     [C1X + D12Ĉ,                   C1 + D12D̂C2,                D11 + D12D̂D21, -γI]] < 0,
    [[X, I], [I, Y]] > 0.

It is the bounded real lemma of the closed loop after the congruence with
``Π1 = [[X, I], [Mᵀ, 0]]`` where the closed-loop Lyapunov matrix is ``P = [[Y, N], [Nᵀ, *]]``,
``P⁻¹ = [[X, M], [Mᵀ, *]]``, ``M Nᵀ = I - XY``.  The controller is reconstructed as
``D_K = D̂``, ``C_K = (Ĉ - D_K C2 X) M⁻ᵀ``, ``B_K = N⁻¹(B̂ - Y B2 D_K)``,
``A_K = N⁻¹(Â - N B_K C2 X - Y B2 C_K Mᵀ - Y(A + B2 D_K C2)X) M⁻ᵀ``.

H2 (Scherer, Gahinet & Chilali 1997): the first two block rows above with ``-I`` for ``-γI``,
plus ``[[X, I, (C1X + D12Ĉ)ᵀ], [I, Y, (C1 + D12D̂C2)ᵀ], [*, *, Q]] > 0``, ``tr Q < ν`` and
``D11 + D12D̂D21 = 0``.

Numerics: the data are scaled exactly (powers of two) — control and measurement signals,
states (balancing), and frequency ``s -> s/ω`` — before the SDP; γ is minimised, then the
problem is re-solved at ``(1 + backoff) γ*`` with ``X, Y`` bounded and the LMIs centred; every
result is re-checked: the certificate's LMIs without the solver, and the reconstructed
controller by an independent closed-loop computation (eigenvalues and the Hamiltonian H∞
norm / Gramian H2 norm).
"""

from __future__ import annotations

import math
import time
import types
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

import control
import cvxpy as cp
import numpy as np
import scipy.linalg

from . import _scaling
from .certificate import (DEFAULT_MARGIN, Certificate, LmiConstraint, make_certificate)
from .norms import brl_certificate, h2_certificate, h2_norm, hinf_norm_hamiltonian, is_hurwitz
from .plant import GeneralizedPlant, lft_lower, partition, scale_frequency
from ._solver import solve as _solve

__all__ = [
    "SynthesisResult",
    "H2SynthesisResult",
    "FeasibilityResult",
    "ParameterSearchResult",
    "HinfLmiProblem",
    "EliminationProblem",
    "HinfWorkspace",
    "hinf_synthesis",
    "h2_synthesis",
    "hinf_feasible",
    "maximize_parameter",
    "scale_frequency",
]

#: SDP strictness on the scaled data.
SDP_STRICTNESS = 1e-8
#: Bound on the eigenvalues of X and Y (scaled data) in the minimisation stage.
XY_BOUND = 1e6
#: Relative tolerance on the closed-loop norm versus the LMI's γ in the re-check.
CLOSED_LOOP_RTOL = 1e-6


# --------------------------------------------------------------------------------------
# results
# --------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class SynthesisResult:
    """Outcome of :func:`hinf_synthesis`.

    Attributes
    ----------
    controller : control.StateSpace or None
        ``u = K y`` in the plant's original units (``None`` if none was obtained).
    gamma_lmi : float or None
        The γ at which the final LMI was solved and certified.
    gamma_opt : float or None
        The minimised γ* (``None`` when ``gamma`` was given).
    gamma_closed_loop : float or None
        H∞ norm of ``lft_lower(P, K)`` recomputed by the Hamiltonian routine.
    status : str
        ``"certified"``: the closed loop with the delivered controller is stable, its
        Hamiltonian H∞ norm is ``<= gamma_lmi (1 + 1e-6)`` and its bounded-real certificate
        verifies; ``"not_certified"``: a controller was obtained but a check failed;
        ``"infeasible"``; ``"solver_failed"``.
    certificate : Certificate or None
        Bounded-real certificate (:func:`lmi.norms.brl_certificate`, no SDP solver) of the
        closed loop with the delivered controller, on the exactly (power-of-two) scaled plant
        with the known states measured; with ``info["filter_certificate"]`` (stability of
        the known-state filter, whose error modes are unreachable from ``w``) it proves
        ``||T_zw||∞ < gamma_lmi`` for the original loop and can be re-checked exactly.
    lmi_certificate : Certificate or None
        Certificate of the synthesis LMIs (scaled, augmented plant).  Near the optimum
        the solver often ends ``optimal_inaccurate``; the controller is judged by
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
    gamma_lmi: float | None
    gamma_opt: float | None
    gamma_closed_loop: float | None
    status: str
    certificate: Certificate | None
    lmi_certificate: Certificate | None = None
    closed_loop_stable: bool = False
    cond_XY: float = float("nan")
    cond_M: float = float("nan")
    cond_N: float = float("nan")
    message: str = ""
    info: Mapping[str, Any] = field(default_factory=dict)

    @property
    def certified(self) -> bool:
        """``status == "certified"``."""
        return self.status == "certified"


@dataclass(frozen=True, eq=False)
class H2SynthesisResult:
    """Outcome of :func:`h2_synthesis` (attributes as :class:`SynthesisResult`).

    Attributes
    ----------
    controller : control.StateSpace or None
    h2_lmi : float or None
        Certified bound ``sqrt(ν)`` of the final LMI.
    h2_opt : float or None
        Minimised H2 cost.
    h2_closed_loop : float or None
        H2 norm of the closed loop recomputed from the Gramian.
    status, certificate, closed_loop_stable, cond_XY, cond_M, cond_N, message, info
        As in :class:`SynthesisResult`.
    """

    controller: control.StateSpace | None
    h2_lmi: float | None
    h2_opt: float | None
    h2_closed_loop: float | None
    status: str
    certificate: Certificate | None
    closed_loop_stable: bool = False
    cond_XY: float = float("nan")
    cond_M: float = float("nan")
    cond_N: float = float("nan")
    message: str = ""
    info: Mapping[str, Any] = field(default_factory=dict)

    @property
    def certified(self) -> bool:
        """``status == "certified"``."""
        return self.status == "certified"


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
    """Exact power-of-two balancing of the controller realisation (pitfall 11)."""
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
# certificate builders (exact-arithmetic friendly)
# --------------------------------------------------------------------------------------


def _hinf_lmi_matrix(data, var, xp):
    A, B1, B2, C1, C2 = data["A"], data["B1"], data["B2"], data["C1"], data["C2"]
    D11, D12, D21 = data["D11"], data["D12"], data["D21"]
    X, Y, Ah, Bh, Ch, Dh, g = (var[k] for k in ("X", "Y", "Ah", "Bh", "Ch", "Dh", "gamma"))
    nw, nz = B1.shape[1], C1.shape[0]
    AD = A + B2 @ Dh @ C2
    r11 = xp.sym(A @ X + B2 @ Ch)
    r21 = Ah + AD.T
    r22 = xp.sym(Y @ A + Bh @ C2)
    r31 = (B1 + B2 @ Dh @ D21).T
    r32 = (Y @ B1 + Bh @ D21).T
    r41 = C1 @ X + D12 @ Ch
    r42 = C1 + D12 @ Dh @ C2
    r43 = D11 + D12 @ Dh @ D21
    return xp.block([[r11, r21.T, r31.T, r41.T],
                     [r21, r22, r32.T, r42.T],
                     [r31, r32, -g * xp.eye(nw), r43.T],
                     [r41, r42, r43, -g * xp.eye(nz)]])


def _hinf_builder(data, var, xp):
    return -_hinf_lmi_matrix(data, var, xp)


def _coupling_builder(data, var, xp):
    X, Y = var["X"], var["Y"]
    n = X.shape[0]
    return xp.block([[X, xp.eye(n)], [xp.eye(n), Y]])


HINF_CONSTRAINTS = (
    LmiConstraint("coupling", _coupling_builder, "[[X, I], [I, Y]] > 0"),
    LmiConstraint("hinf_performance", _hinf_builder, "-(SGC97 H∞ synthesis LMI) > 0"),
)


def _h2_lmi1(data, var, xp):
    A, B1, B2, C2, D21 = data["A"], data["B1"], data["B2"], data["C2"], data["D21"]
    X, Y, Ah, Bh, Ch, Dh = (var[k] for k in ("X", "Y", "Ah", "Bh", "Ch", "Dh"))
    nw = B1.shape[1]
    AD = A + B2 @ Dh @ C2
    r11 = xp.sym(A @ X + B2 @ Ch)
    r21 = Ah + AD.T
    r22 = xp.sym(Y @ A + Bh @ C2)
    r31 = (B1 + B2 @ Dh @ D21).T
    r32 = (Y @ B1 + Bh @ D21).T
    return -xp.block([[r11, r21.T, r31.T], [r21, r22, r32.T], [r31, r32, -xp.eye(nw)]])


def _h2_lmi2(data, var, xp):
    C1, C2, D12 = data["C1"], data["C2"], data["D12"]
    X, Y, Ch, Dh, Q = (var[k] for k in ("X", "Y", "Ch", "Dh", "Q"))
    n = X.shape[0]
    r31 = C1 @ X + D12 @ Ch
    r32 = C1 + D12 @ Dh @ C2
    return xp.block([[X, xp.eye(n), r31.T], [xp.eye(n), Y, r32.T], [r31, r32, Q]])


def _h2_trace(data, var, xp):
    Q = var["Q"]
    tr = Q[0, 0] * 0
    for i in range(Q.shape[0]):
        tr = tr + Q[i, i]
    out = xp.zeros(1, 1)
    out[0, 0] = var["nu"] - tr
    return out


def _h2_d11(data, var, xp):
    """Equality D11 + D12 D̂ D21 = 0 checked exactly as 'residual == 0'."""
    R = data["D11"] + data["D12"] @ var["Dh"] @ data["D21"]
    bad = any(v != 0 for v in np.asarray(R).ravel())
    out = xp.zeros(1, 1)
    out[0, 0] = out[0, 0] + (-1 if bad else 1)
    return out


H2_CONSTRAINTS = (
    LmiConstraint("h2_dynamics", _h2_lmi1, "-[[AX+XA'+..., *, *], [..., -I]] > 0"),
    LmiConstraint("h2_output", _h2_lmi2, "[[X, I, *], [I, Y, *], [C1X+D12Ĉ, C1+D12D̂C2, Q]] > 0"),
    LmiConstraint("h2_trace", _h2_trace, "nu - tr Q > 0"),
    LmiConstraint("h2_d11_zero", _h2_d11, "D11 + D12 D̂ D21 = 0 (exactly)"),
)


# --------------------------------------------------------------------------------------
# the parametrised problem
# --------------------------------------------------------------------------------------


def _vecmul(K, v, shape):
    """``reshape(K @ v, shape)`` in column-major order (the Kronecker form of P1 V P2)."""
    return cp.reshape(K @ v, shape, order="F")


class HinfLmiProblem:
    """Parametrised cvxpy problems of the H∞ change-of-variables LMIs for fixed dimensions.

    The plant data enter as ``cp.Parameter``s (products with ``D̂`` through Kronecker
    parameters, keeping the problem DPP), so the problems are compiled once and re-solved
    cheaply for new data — e.g. along a bisection on a weight parameter.

    Parameters
    ----------
    nx, nw, nz, ny, nu : int
        Numbers of states, exogenous inputs, performance outputs, measurements, controls.
    strictness : float
        Margin of the strict LMIs in the SDP (scaled data).
    xy_bound : float
        Bound on ``X`` and ``Y`` (scaled data).
    """

    def __init__(self, nx, nw, nz, ny, nu, *, strictness: float = SDP_STRICTNESS,
                 xy_bound: float = XY_BOUND):
        self.dims = (nx, nw, nz, ny, nu)
        self.strictness = strictness
        n = nx
        self.par = {
            "A": cp.Parameter((n, n), name="A"),
            "B1": cp.Parameter((n, nw), name="B1"),
            "B2": cp.Parameter((n, nu), name="B2"),
            "C1": cp.Parameter((nz, n), name="C1"),
            "C2": cp.Parameter((ny, n), name="C2"),
            "D11": cp.Parameter((nz, nw), name="D11"),
            "D12": cp.Parameter((nz, nu), name="D12"),
            "D21": cp.Parameter((ny, nw), name="D21"),
            "K_B2C2": cp.Parameter((n * n, nu * ny), name="K_B2C2"),
            "K_B2D21": cp.Parameter((n * nw, nu * ny), name="K_B2D21"),
            "K_D12C2": cp.Parameter((nz * n, nu * ny), name="K_D12C2"),
            "K_D12D21": cp.Parameter((nz * nw, nu * ny), name="K_D12D21"),
        }
        p = self.par
        X = cp.Variable((n, n), symmetric=True, name="X")
        Y = cp.Variable((n, n), symmetric=True, name="Y")
        Ah = cp.Variable((n, n), name="Ah")
        Bh = cp.Variable((n, ny), name="Bh")
        Ch = cp.Variable((nu, n), name="Ch")
        Dh = cp.Variable((nu, ny), name="Dh")
        self.var = {"X": X, "Y": Y, "Ah": Ah, "Bh": Bh, "Ch": Ch, "Dh": Dh}
        vd = cp.vec(Dh, order="F")
        B2DC2 = _vecmul(p["K_B2C2"], vd, (n, n))
        B2DD21 = _vecmul(p["K_B2D21"], vd, (n, nw))
        D12DC2 = _vecmul(p["K_D12C2"], vd, (nz, n))
        D12DD21 = _vecmul(p["K_D12D21"], vd, (nz, nw))
        A, B1, B2, C1, C2, D11, D12, D21 = (p[k] for k in
                                            ("A", "B1", "B2", "C1", "C2", "D11", "D12", "D21"))
        r11 = A @ X + B2 @ Ch
        r11 = r11 + r11.T
        r21 = Ah + (A + B2DC2).T
        r22 = Y @ A + Bh @ C2
        r22 = r22 + r22.T
        r31 = (B1 + B2DD21).T
        r32 = (Y @ B1 + Bh @ D21).T
        r41 = C1 @ X + D12 @ Ch
        r42 = C1 + D12DC2
        r43 = D11 + D12DD21

        def lmi(g):
            M = cp.bmat([[r11, r21.T, r31.T, r41.T],
                         [r21, r22, r32.T, r42.T],
                         [r31, r32, -g * np.eye(nw), r43.T],
                         [r41, r42, r43, -g * np.eye(nz)]])
            return 0.5 * (M + M.T)

        s = strictness
        N = 2 * n + nw + nz
        # stage 1: minimise γ with X, Y bounded
        Cpl = cp.bmat([[X, np.eye(n)], [np.eye(n), Y]])
        Cpl = 0.5 * (Cpl + Cpl.T)
        self.gamma_var = cp.Variable(name="gamma")
        self.prob_min = cp.Problem(
            cp.Minimize(self.gamma_var),
            [lmi(self.gamma_var) << -s * np.eye(N), Cpl >> s * np.eye(2 * n),
             X << xy_bound * np.eye(n), Y << xy_bound * np.eye(n)])
        # stage 2: fixed γ; keep X Y away from I (maximise κ in [[X, κI], [κI, Y]] >= 0,
        # so that eig(XY) >= κ² and I - XY is far from singular) with X, Y bounded.
        self.gamma_par = cp.Parameter(nonneg=True, name="gamma_fixed")
        self.kappa = cp.Variable(name="kappa")
        Ck = cp.bmat([[X, self.kappa * np.eye(n)], [self.kappa * np.eye(n), Y]])
        Ck = 0.5 * (Ck + Ck.T)
        self.prob_fix = cp.Problem(
            cp.Maximize(self.kappa),
            [lmi(self.gamma_par) << -s * np.eye(N), Ck >> 0, self.kappa >= 1 + 1e-3,
             X << xy_bound * np.eye(n), Y << xy_bound * np.eye(n)])

    def set_data(self, blk):
        """Assign the (scaled, ``D22 = 0``) plant blocks to the parameters."""
        A, B1, B2, C1, C2, D11, D12, D21, _ = blk
        for k, v in (("A", A), ("B1", B1), ("B2", B2), ("C1", C1), ("C2", C2), ("D11", D11),
                     ("D12", D12), ("D21", D21)):
            self.par[k].value = np.asarray(v, dtype=float)
        self.par["K_B2C2"].value = np.kron(C2.T, B2)
        self.par["K_B2D21"].value = np.kron(D21.T, B2)
        self.par["K_D12C2"].value = np.kron(C2.T, D12)
        self.par["K_D12D21"].value = np.kron(D21.T, D12)

    def values(self):
        """Current variable values (dict of arrays or ``None``)."""
        out = {}
        for k, v in self.var.items():
            out[k] = None if v.value is None else np.array(v.value, dtype=float)
        for k in ("X", "Y"):
            if out[k] is not None:
                out[k] = 0.5 * (out[k] + out[k].T)
        return out

    def minimise(self, solver_options=None):
        """Stage 1: ``(status, γ*, wall_s)``."""
        status, t, _ = _solve(self.prob_min, solver_options)
        g = self.gamma_var.value
        return status, (None if g is None else float(g)), t

    def fixed(self, gamma, solver_options=None):
        """Stage 2 at fixed γ: ``(status, wall_s)``; values via :meth:`values`."""
        self.gamma_par.value = float(gamma)
        status, t, _ = _solve(self.prob_fix, solver_options)
        return status, t


class EliminationProblem:
    """Parametrised γ-minimisation of the projected (elimination) H∞ LMIs (GA94).

    With ``N12`` a basis of ``ker [B2ᵀ D12ᵀ]`` and ``N21`` of ``ker [C2 D21]``
    (Gahinet & Apkarian 1994, Thm 4.3), a controller with ``||T_zw||∞ < γ`` exists iff
    symmetric ``R, S`` satisfy

        diag(N12, I)ᵀ [[AR + RAᵀ, RC1ᵀ, B1], [C1R, -γI, D11], [B1ᵀ, D11ᵀ, -γI]] diag(N12, I) < 0,
        diag(N21, I)ᵀ [[AᵀS + SA, SB1, C1ᵀ], [B1ᵀS, -γI, D11ᵀ], [C1, D11, -γI]] diag(N21, I) < 0,
        [[R, I], [I, S]] >= 0.

    States that are measured (``known``) drop out of the second inequality, and their block
    of ``S`` may be taken arbitrarily large; in that limit the coupling becomes
    ``[[R, E], [Eᵀ, S_uu]] >= 0`` with ``E`` selecting the unknown states.  This removes the
    unbounded directions exactly instead of approaching them with huge variables.

    Parameters
    ----------
    nx, nw, nz : int
        Dimensions.
    k12, k21 : int
        Dimensions of the two kernels.
    known : sequence of int
        Indices of measured states.
    strictness, xy_bound : float
        As in :class:`HinfLmiProblem`.
    """

    def __init__(self, nx, nw, nz, k12, k21, known=(), *, strictness=SDP_STRICTNESS,
                 xy_bound=XY_BOUND):
        n = nx
        self.key = (nx, nw, nz, k12, k21, tuple(known))
        unk = [i for i in range(n) if i not in set(known)]
        nu = len(unk)
        self.n, self.nu = n, nu
        self.Eu = np.eye(n)[:, unk]
        # Normalised variables: R = T1 Rt T1ᵀ and S_uu = T2 St T2ᵀ (T1, T2 nonsingular,
        # identity by default).  This is an exact change of variables; with T1, T2 taken
        # from an earlier solution the SDP sees Rt, St ≈ I even when R and S_uu span many
        # decades (a slow mode at +ε makes S_uu ~ 1/ε, cheap control makes R large).
        self.par = {
            "K1": cp.Parameter((k12 * k12, n * n), name="K1"),
            "G1": cp.Parameter((k12, k12), name="NbNb"),
            "Q1": cp.Parameter((k12, nw), name="Q1"),
            "K2": cp.Parameter((k21 * k21, nu * nu), name="K2"),
            "G2": cp.Parameter((k21, k21), name="NdNd"),
            "Q2": cp.Parameter((k21, nz), name="Q2"),
            "T1": cp.Parameter((n, n), name="T1"),
            "T2": cp.Parameter((nu, nu), name="T2"),
            "Ec": cp.Parameter((n, nu), name="T1inv_Eu_T2invT"),
        }
        p = self.par
        Rt = cp.Variable((n, n), symmetric=True, name="R_normalised")
        St = cp.Variable((nu, nu), symmetric=True, name="S_normalised")
        g = cp.Variable(name="gamma")
        self.Rt, self.St, self.gamma = Rt, St, g
        #: R and S in the coordinates of the data (expressions; ``.value`` after a solve).
        #: Only the unknown-state block of S enters the LMIs; the known block is 0 here.
        self.R = p["T1"] @ Rt @ p["T1"].T
        self.S = self.Eu @ (p["T2"] @ St @ p["T2"].T) @ self.Eu.T
        T1m = _vecmul(p["K1"], cp.vec(Rt, order="F"), (k12, k12))
        L1 = cp.bmat([[T1m + T1m.T - g * p["G1"], p["Q1"]], [p["Q1"].T, -g * np.eye(nw)]])
        T2m = _vecmul(p["K2"], cp.vec(St, order="F"), (k21, k21))
        L2 = cp.bmat([[T2m + T2m.T - g * p["G2"], p["Q2"]], [p["Q2"].T, -g * np.eye(nz)]])
        Cp = cp.bmat([[Rt, p["Ec"]], [p["Ec"].T, St]])
        s = strictness
        self.constraints = [0.5 * (L1 + L1.T) << -s * np.eye(k12 + nw),
                            0.5 * (L2 + L2.T) << -s * np.eye(k21 + nz),
                            0.5 * (Cp + Cp.T) >> s * np.eye(n + nu),
                            Rt << xy_bound * np.eye(n), St << xy_bound * np.eye(nu)]
        self.prob = cp.Problem(cp.Minimize(g), self.constraints)
        self.T1 = np.eye(n)
        self.T2 = np.eye(nu)

    @staticmethod
    def kernels(blk):
        """``(N12, N21)`` orthonormal kernel bases for the (augmented, scaled) plant."""
        A, B1, B2, C1, C2, D11, D12, D21, _ = blk
        N12 = scipy.linalg.null_space(np.hstack([B2.T, D12.T]))
        N21 = scipy.linalg.null_space(np.hstack([C2, D21]))
        return N12, N21

    def set_data(self, blk, N12, N21, T1=None, T2=None):
        """Assign the data; ``N12``, ``N21`` from :meth:`kernels`.

        ``T1`` (n×n) and ``T2`` (n_unknown×n_unknown), nonsingular, normalise the variables:
        ``R = T1 Rt T1ᵀ``, ``S_uu = T2 St T2ᵀ`` (default identity: the plain LMIs).  The
        feasible set in (R, S) is the same for every choice; the strictness margin and the
        bounds ``Rt, St ⪯ xy_bound·I`` act on the normalised variables.
        """
        A, B1, B2, C1, C2, D11, D12, D21, _ = blk
        n = A.shape[0]
        T1 = np.eye(n) if T1 is None else np.asarray(T1, float)
        T2 = np.eye(self.nu) if T2 is None else np.asarray(T2, float)
        self.T1, self.T2 = T1, T2
        Na, Nb = N12[:n], N12[n:]
        Nc, Nd = N21[:n], N21[n:]
        # N12ᵀ[[AR + RAᵀ, RC1ᵀ], [C1R, -γI]]N12 = sym((NaᵀA + NbᵀC1) R Na) - γ NbᵀNb
        H1 = Na.T @ A + Nb.T @ C1
        self.par["K1"].value = np.kron(Na.T, H1) @ np.kron(T1, T1)
        self.par["G1"].value = Nb.T @ Nb
        self.par["Q1"].value = Na.T @ B1 + Nb.T @ D11
        # N21ᵀ[[AᵀS + SA, SB1], [B1ᵀS, -γI]]N21 = sym(Ncᵀ S (A Nc + B1 Nd)) - γ NdᵀNd,
        # S = Eu S_uu Euᵀ (the known-state rows of Nc and of A Nc + B1 Nd vanish)
        H2 = A @ Nc + B1 @ Nd
        ET2 = self.Eu @ T2
        self.par["K2"].value = np.kron(H2.T, Nc.T) @ np.kron(ET2, ET2)
        self.par["G2"].value = Nd.T @ Nd
        self.par["Q2"].value = Nc.T @ C1.T + Nd.T @ D11.T
        self.par["T1"].value = T1
        self.par["T2"].value = T2
        self.par["Ec"].value = np.linalg.solve(T1, self.Eu) @ np.linalg.inv(T2).T

    def normalisers(self):
        """``(T1, T2)`` that make the current solution's ``R``, ``S_uu`` the identity.

        Symmetric square roots of the solution (eigenvalues floored at 1e-12 of the largest);
        ``None`` if there is no solution.
        """
        if self.Rt.value is None or self.St.value is None:
            return None

        def root(T, M):
            M = T @ (0.5 * (M + M.T)) @ T.T
            lam, V = np.linalg.eigh(0.5 * (M + M.T))
            top = max(float(lam.max(initial=0.0)), 1e-300)
            lam = np.maximum(lam, 1e-12 * top)
            return (V * np.sqrt(lam)[None, :]) @ V.T

        return root(self.T1, self.Rt.value), root(self.T2, self.St.value)

    def minimise(self, solver_options=None):
        """``(status, γ*, wall_s)``; γ* is None unless the solver returned a solution."""
        status, t, _ = _solve(self.prob, solver_options)
        g = self.gamma.value
        if status not in ("optimal", "optimal_inaccurate"):
            g = None     # cvxpy keeps the previous solve's values after a solver error
        return status, (None if g is None else float(g)), t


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
    nc = Ak.shape[0]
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


# --------------------------------------------------------------------------------------
# H∞ synthesis
# --------------------------------------------------------------------------------------


class HinfWorkspace:
    """Reusable compiled cvxpy problems for H∞ synthesis of plants of one structure.

    Pass the same workspace to repeated :func:`hinf_synthesis` / :func:`hinf_feasible` calls
    (as :func:`maximize_parameter` does) so that each cvxpy problem is canonicalised once and
    only its parameters change.

    Parameters
    ----------
    strictness, xy_bound : float
        Passed to :class:`HinfLmiProblem` and :class:`EliminationProblem`.
    """

    def __init__(self, *, strictness: float = SDP_STRICTNESS, xy_bound: float = XY_BOUND):
        self.strictness = strictness
        self.xy_bound = xy_bound
        self._cov = {}
        self._elim = {}

    def change_of_variables(self, dims) -> HinfLmiProblem:
        """The :class:`HinfLmiProblem` for ``dims = (nx, nw, nz, ny, nu)``."""
        if dims not in self._cov:
            self._cov[dims] = HinfLmiProblem(*dims, strictness=self.strictness,
                                             xy_bound=self.xy_bound)
        return self._cov[dims]

    def elimination(self, nx, nw, nz, k12, k21, known) -> EliminationProblem:
        """The :class:`EliminationProblem` for the given structure."""
        key = (nx, nw, nz, k12, k21, tuple(known))
        if key not in self._elim:
            self._elim[key] = EliminationProblem(nx, nw, nz, k12, k21, known,
                                                 strictness=self.strictness,
                                                 xy_bound=self.xy_bound)
        return self._elim[key]


@dataclass(frozen=True, eq=False)
class _Prepared:
    Pss: control.StateSpace
    nmeas: int
    ncon: int
    sc: _Scaling
    blk_a0: Any          # scaled, augmented, D22 = 0
    D22_a: np.ndarray    # scaled, augmented D22
    filt: Any            # _KnownFilter or None (scaled coordinates)
    known: tuple


def _prepare(P, nmeas, ncon, omega, known_states) -> _Prepared:
    blk, nmeas, ncon, omega_p = _unpack_plant(P, nmeas, ncon)
    Pss = P.P if isinstance(P, GeneralizedPlant) else P
    if known_states is None:
        known_states = P.known_states if isinstance(P, GeneralizedPlant) else ()
    known = tuple(int(i) for i in known_states)
    if any(i < 0 or i >= blk.A.shape[0] for i in known) or len(set(known)) != len(known):
        raise ValueError(f"`known_states` must be distinct state indices in "
                         f"[0, {blk.A.shape[0] - 1}], got {known_states}")
    sc = _choose_scaling(blk, omega if omega is not None else omega_p)
    blk_s = _apply_scaling(blk, sc)
    filt = _known_filter(blk_s, known) if known else None
    blk_a = _augment(blk_s, known)
    return _Prepared(Pss, nmeas, ncon, sc, blk_a._replace(D22=np.zeros_like(blk_a.D22)),
                     blk_a.D22, filt, known)


def _dims(pp: _Prepared):
    b = pp.blk_a0
    return (b.A.shape[0], b.B1.shape[1], b.C1.shape[0], b.C2.shape[0], b.B2.shape[1])


_OK = ("optimal", "optimal_inaccurate")
#: Re-solves of the elimination LMIs in variables normalised by the previous solution.
ELIMINATION_REFINEMENTS = 2


def _elimination_gamma(pp: _Prepared, ws: HinfWorkspace, solver_options, *,
                       normalisers=None, refinements: int = ELIMINATION_REFINEMENTS,
                       return_normalisers: bool = False):
    """γ* of the elimination LMIs.

    z is scaled by 2^k ~ γ* if γ* is far from 1.  Then the LMIs are re-solved up to
    ``refinements`` times in variables normalised by the previous solution
    (``R = T1 Rt T1ᵀ``, ``S_uu = T2 St T2ᵀ`` with ``T1 = R^½``, ``T2 = S_uu^½``), an exact change of
    variables that removes the decades between the entries of R and S (slow unstable modes,
    cheap control); a re-solve replaces the estimate only if the solver reports ``optimal``
    or the earlier one was not.  ``normalisers`` (from an earlier, similar plant) is the first
    try; if that solve fails, the identity is used.
    """
    b = pp.blk_a0
    N12, N21 = EliminationProblem.kernels(b)
    prob = ws.elimination(b.A.shape[0], b.B1.shape[1], b.C1.shape[0], N12.shape[1],
                          N21.shape[1], pp.known)
    t = 0.0
    cz = 1.0
    bz, N12z = b, N12

    def run(T):
        nonlocal t
        try:
            prob.set_data(bz, N12z, N21, *(T if T is not None else (None, None)))
        except np.linalg.LinAlgError:
            return "normaliser_singular", None, None
        st, g, dt = prob.minimise(solver_options)
        t += dt
        if g is None or st not in _OK:
            return st, None, None
        return st, g * cz, prob.normalisers()

    status, g, T = run(normalisers)
    if g is None and normalisers is not None:
        status, g, T = run(None)
    if g is not None and g > 0 and not (0.125 <= g <= 8.0):
        cz_new = _scaling.pow2(g)
        bz_new = b._replace(C1=b.C1 / cz_new, D11=b.D11 / cz_new, D12=b.D12 / cz_new)
        N12n = scipy.linalg.null_space(np.hstack([bz_new.B2.T, bz_new.D12.T]))
        if N12n.shape[1] == N12.shape[1]:
            cz, bz, N12z = cz_new, bz_new, N12n
            st2, g2, T2 = run(None)
            if g2 is not None:
                status, g, T = st2, g2, T2
            else:
                cz, bz, N12z = 1.0, b, N12
    for _ in range(refinements if g is not None else 0):
        if T is None:
            break
        st2, g2, T2 = run(T)
        if g2 is None:
            break
        if st2 == "optimal" or status != "optimal":
            status, g, T = st2, g2, T2
    if return_normalisers:
        return status, g, t, (T if cz == 1.0 else None)
    return status, g, t


def _cert_data(b):
    return {k: np.asarray(getattr(b, k)) for k in
            ("A", "B1", "B2", "C1", "C2", "D11", "D12", "D21")}


def hinf_synthesis(P, nmeas: int | None = None, ncon: int | None = None, *,
                   gamma: float | None = None, backoff: float = 0.01,
                   solver_options: Mapping | None = None, margin: float = DEFAULT_MARGIN,
                   omega: float | None = None, known_states=None,
                   workspace: HinfWorkspace | None = None, max_backoff_steps: int = 3,
                   certificate_slack: float = 1e-3) -> SynthesisResult:
    """Output-feedback H∞ synthesis by LMIs, with controller reconstruction and re-checks.

    Steps: exact power-of-two scaling (frequency ``s -> s/ω``, control and measurement
    signals, states); the ``known_states`` are appended to the measurements; if ``gamma`` is
    None, γ* is minimised with the elimination LMIs (:class:`EliminationProblem`); the
    change-of-variables LMIs are solved at ``γ_b = (1 + backoff) γ*`` (back-off doubled up to
    ``max_backoff_steps`` times if that fails) with ``X, Y`` bounded and ``I - XY`` kept away
    from singular; the controller is reconstructed, the known-state filter folded in, the
    scaling undone; finally the certificate is re-checked without the solver and the closed
    loop with the *original* plant is checked independently (eigenvalues, Hamiltonian
    H∞ norm).

    Parameters
    ----------
    P : control.StateSpace or GeneralizedPlant
        Generalized plant, inputs ``[w; u]``, outputs ``[z; y]``.
    nmeas, ncon : int
        Numbers of measurements and controls (taken from ``P`` if it is a
        :class:`~lmi.plant.GeneralizedPlant`).
    gamma : float, optional
        Performance level.  ``None``: minimise γ, then back off.
    backoff : float
        Relative back-off from the optimum, in ``[0, 1]``.
    solver_options : dict, optional
        Keyword arguments for ``cvxpy.Problem.solve`` (``solver`` defaults to CLARABEL).
    margin : float
        Certificate verification margin.
    omega : float, optional
        Frequency scale (rad/s); default: ``P.omega`` or a value from the spectrum of ``A``.
    known_states : sequence of int, optional
        States reconstructible exactly from ``(y, u)``; default ``P.known_states`` for a
        GeneralizedPlant, else none.  ``()`` disables the augmentation.
    workspace : HinfWorkspace, optional
        Compiled problems to reuse.
    max_backoff_steps : int
        How many times the back-off may be doubled when ``gamma`` is None.
    certificate_slack : float
        With ``gamma`` given, the LMIs are solved at ``gamma / (1 + certificate_slack)`` and
        the closed loop is certified at ``gamma`` (with ``gamma`` None the slack is half the
        back-off).

    Returns
    -------
    SynthesisResult
    """
    t0 = time.perf_counter()
    gamma = _check_gamma(gamma)
    backoff = _check_backoff(backoff)
    _check_solver_options(solver_options)
    pp = _prepare(P, nmeas, ncon, omega, known_states)
    ws = workspace if workspace is not None else HinfWorkspace()
    info = {"scale_omega": pp.sc.omega, "scale_state_log2": pp.sc.e.tolist(),
            "scale_u": pp.sc.su.tolist(), "scale_y": pp.sc.sy.tolist(),
            "known_states": list(pp.known), "prepare_s": time.perf_counter() - t0}
    gamma_opt = None
    if gamma is None:
        st1, g1, t1 = _elimination_gamma(pp, ws, solver_options)
        info.update(stage1_status=st1, stage1_s=t1)
        if g1 is None or st1 not in ("optimal", "optimal_inaccurate"):
            st = "infeasible" if st1 in ("infeasible", "infeasible_inaccurate") else \
                "solver_failed"
            info["wall_s"] = time.perf_counter() - t0
            return SynthesisResult(None, None, None, None, st, None,
                                   message=f"γ minimisation: solver status {st1!r}",
                                   info=types.MappingProxyType(info))
        gamma_opt = g1
        attempts = [(1 + backoff * 2 ** k) * g1 for k in range(max_backoff_steps + 1)]
    else:
        attempts = [gamma]
    res = None
    for k, gamma_b in enumerate(attempts):
        slack = (0.5 * backoff * 2 ** k) if gamma is None else certificate_slack
        res = _finish_hinf(ws, pp, gamma_b, gamma_opt, solver_options, margin, dict(info),
                           t0, slack=slack)
        if res.status == "certified":
            break
    return res


def _finish_hinf(ws, pp: _Prepared, gamma_b, gamma_opt, solver_options, margin, info, t0,
                 slack=1e-3):
    problem = ws.change_of_variables(_dims(pp))
    b = pp.blk_a0
    # uniform output scaling z -> z / cz (exact, cz = 2^k ~ γ) so that the SDP sees γ ~ 1;
    # the controller does not depend on it
    cz = _scaling.pow2(gamma_b)
    bz = b._replace(C1=b.C1 / cz, D11=b.D11 / cz, D12=b.D12 / cz)
    problem.set_data(bz)
    # design slightly below the level to be certified, so that the certificate has slack
    gamma_d = gamma_b / (1 + slack)
    status2, t2 = problem.fixed(gamma_d / cz, solver_options)
    info["scale_z"] = cz
    info.update(stage2_status=status2, stage2_s=t2, gamma_tried=gamma_b, gamma_design=gamma_d)
    v = problem.values()
    variables = dict(v, gamma=gamma_d / cz)
    if any(x is None for x in v.values()):
        variables = {k: None for k in variables}
    lmi_cert = make_certificate(
        kind="hinf_synthesis", solver_status=status2, solver="CLARABEL", data=_cert_data(bz),
        variables=variables, constraints=HINF_CONSTRAINTS,
        value=gamma_d / cz if variables["X"] is not None else None, margin=margin,
        info={"scaling": dict(info)},
        message=f"H∞ synthesis LMIs at γ = {gamma_d:.9g} (scaled, augmented plant, "
                f"z scaled by 1/{cz:g})")
    if variables["X"] is None:
        info["wall_s"] = time.perf_counter() - t0
        return SynthesisResult(None, gamma_b, gamma_opt, None, lmi_cert.status, None,
                               lmi_certificate=lmi_cert, message=lmi_cert.message,
                               info=types.MappingProxyType(info))
    (Ak, Bk, Ck, Dk), M, N, cond_xy = _reconstruct(b, v)
    Ak, Bk, Ck, Dk = _d22_controller(Ak, Bk, Ck, Dk, pp.D22_a)
    Ab, Bb, Cb, Db = _balance_controller(Ak, Bk, Ck, Dk)
    # certificate on the scaled, augmented closed loop (exactly equivalent to the original
    # one: power-of-two scalings, plus the known-state filter whose error dynamics AF do not
    # reach z from w and are certified stable separately)
    cl_cert, filt_cert = None, None
    try:
        Pa = control.ss(b.A, np.hstack([b.B1, b.B2]), np.vstack([b.C1, b.C2]),
                        np.block([[b.D11, b.D12], [b.D21, pp.D22_a]]))
        CLa = lft_lower(Pa, control.ss(Ab, Bb, Cb, Db), b.C2.shape[0], b.B2.shape[1])
        if is_hurwitz(CLa.A):
            cl_cert = brl_certificate(CLa, gamma_b, margin=margin)
    except (np.linalg.LinAlgError, ValueError):
        cl_cert = None
    if pp.filt is not None and pp.filt.AF.size:
        from .stability import lyapunov_stability
        filt_cert = lyapunov_stability(pp.filt.AF, method="equation", margin=margin)
    Ak, Bk, Ck, Dk = _fold_controller(Ak, Bk, Ck, Dk, pp.nmeas, pp.filt)
    Ak, Bk, Ck, Dk = _unscale_controller(Ak, Bk, Ck, Dk, pp.sc)
    Ak, Bk, Ck, Dk = _balance_controller(Ak, Bk, Ck, Dk)
    K = _ss(Ak, Bk, Ck, Dk)
    # independent re-checks of the delivered controller on the original plant
    gcl, stable = None, False
    limit = gamma_b * (1 + CLOSED_LOOP_RTOL)
    try:
        CL = lft_lower(pp.Pss, K, pp.nmeas, pp.ncon)
        stable = is_hurwitz(CL.A)
        if stable:
            gcl = hinf_norm_hamiltonian(CL).value
    except (np.linalg.LinAlgError, ValueError):
        stable = False
    info["filter_certificate"] = filt_cert
    reasons = []
    if not stable:
        reasons.append("reconstructed closed loop is not stable")
    elif gcl > limit:
        reasons.append(f"closed-loop norm {gcl:.6g} exceeds γ = {gamma_b:.6g}")
    elif cl_cert is None or not cl_cert.certified:
        reasons.append("closed-loop bounded-real certificate: "
                       + (cl_cert.message if cl_cert is not None else "not obtained"))
    elif cl_cert.value > limit * limit:
        reasons.append(f"certified closed-loop bound sqrt({cl_cert.value:.6g}) exceeds γ")
    elif filt_cert is not None and not filt_cert.certified:
        reasons.append("known-state filter stability: " + filt_cert.message)
    if not reasons:
        status = "certified"
        msg = (f"closed loop stable, ||T_zw||∞ = {gcl:.6g} <= γ = {gamma_b:.6g} (bounded-real "
               f"certificate verified); synthesis LMIs: {lmi_cert.status}")
    else:
        status = "not_certified"
        msg = "; ".join(reasons) + f"; synthesis LMIs: {lmi_cert.status}"
    info["wall_s"] = time.perf_counter() - t0
    return SynthesisResult(K, gamma_b, gamma_opt, gcl, status, cl_cert, lmi_cert, bool(stable),
                           cond_xy, float(np.linalg.cond(M)), float(np.linalg.cond(N)), msg,
                           types.MappingProxyType(info))


def hinf_feasible(P, nmeas: int | None = None, ncon: int | None = None,
                  gamma: float = 1.0, *, method: str = "elimination",
                  solver_options: Mapping | None = None, margin: float = DEFAULT_MARGIN,
                  omega: float | None = None, known_states=None,
                  workspace: HinfWorkspace | None = None) -> FeasibilityResult:
    """Is there a controller with ``||T_zw||∞ < gamma``?  (LMI test at fixed γ.)

    Parameters
    ----------
    P, nmeas, ncon
        As in :func:`hinf_synthesis`.
    gamma : float
        Performance level (> 0).
    method : {"elimination", "change_of_variables"}
        ``"elimination"``: γ* of the elimination LMIs is compared with ``gamma`` (accurate
        when the plant is nearly singular; ``certificate`` is None).  ``"change_of_variables"``:
        feasible iff :func:`hinf_synthesis` at ``gamma`` delivers a certified controller
        (a witness; conservative very near the optimum).
    solver_options, margin, omega, known_states, workspace
        As in :func:`hinf_synthesis`.

    Returns
    -------
    FeasibilityResult
        Truthy iff feasible.
    """
    gamma = _check_gamma(gamma)
    _check_solver_options(solver_options)
    if method not in ("elimination", "change_of_variables"):
        raise ValueError(f"`method` must be 'elimination' or 'change_of_variables', "
                         f"got {method!r}")
    pp = _prepare(P, nmeas, ncon, omega, known_states)
    ws = workspace if workspace is not None else HinfWorkspace()
    if method == "elimination":
        st, g, t = _elimination_gamma(pp, ws, solver_options)
        feas = st == "optimal" and g is not None and g < gamma
        status = ("infeasible" if st in ("infeasible", "infeasible_inaccurate") or
                  (g is not None and st == "optimal" and not feas) else
                  ("solver_failed" if g is None or st != "optimal" else "not_certified"))
        return FeasibilityResult(bool(feas), gamma, status, None,
                                 types.MappingProxyType({"gamma_opt": g, "solve_s": t,
                                                         "solver_status": st}))
    res = hinf_synthesis(P, nmeas, ncon, gamma=gamma, solver_options=solver_options,
                         margin=margin, omega=omega, known_states=known_states, workspace=ws)
    return FeasibilityResult(res.certified, gamma, res.status, res.certificate,
                             types.MappingProxyType({"synthesis": res}))


# --------------------------------------------------------------------------------------
# bisection on a weight parameter
# --------------------------------------------------------------------------------------


def maximize_parameter(make_plant: Callable[[float], GeneralizedPlant], lo: float, hi: float,
                       *, gamma: float = 1.0, rtol: float = 1e-3,
                       solver_options: Mapping | None = None, margin: float = DEFAULT_MARGIN,
                       omega: float | None = None, known_states=None, max_iter: int = 60,
                       final_backoff: float = 0.01, max_final_steps: int = 4,
                       ) -> ParameterSearchResult:
    """Largest scalar weight parameter ρ in ``[lo, hi]`` with an H∞ controller achieving γ.

    Bisection (geometric) on ρ: ρ is feasible when the minimised γ*(ρ) of the elimination
    LMIs is ``< gamma``; γ*(ρ) must be nondecreasing in ρ (true when ρ scales a weight up).
    One parametrised cvxpy problem (plant data as ``cp.Parameter``s) is compiled and
    re-solved for every ρ.  The controller is then synthesised at
    ``ρ_f = value / (1 + final_backoff)^j`` with ``gamma`` fixed, ``j = 1, 2, ...`` until it
    is certified (at most ``max_final_steps`` tries).

    Parameters
    ----------
    make_plant : callable
        ``make_plant(rho) -> GeneralizedPlant`` (same structure for every ρ).
    lo, hi : float
        Bracket, ``0 < lo < hi``.
    gamma : float
        Required closed-loop H∞ level.
    rtol : float
        Relative width of the final bracket, in ``(0, 1)``.
    solver_options, margin, omega, known_states
        As in :func:`hinf_synthesis`.
    max_iter : int
        Limit on the number of bisection steps.
    final_backoff : float
        Relative step down in ρ for the certified controller, in ``[0, 1)``.
    max_final_steps : int
        Number of steps tried.

    Returns
    -------
    ParameterSearchResult
    """
    t0 = time.perf_counter()
    for name, val in (("lo", lo), ("hi", hi)):
        if isinstance(val, bool) or not isinstance(val, (int, float, np.floating, np.integer)):
            raise TypeError(f"`{name}` must be a float, got {type(val).__name__}")
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo < hi):
        raise ValueError(f"`lo` and `hi` must satisfy 0 < lo < hi < inf, got lo={lo}, hi={hi}")
    gamma = _check_gamma(gamma)
    if not (0 < rtol < 1):
        raise ValueError(f"`rtol` must be in (0, 1), got {rtol}")
    if not (0 <= final_backoff < 1):
        raise ValueError(f"`final_backoff` must be in [0, 1), got {final_backoff}")
    if not callable(make_plant):
        raise TypeError("`make_plant` must be callable: rho -> GeneralizedPlant")
    _check_solver_options(solver_options)
    ws = HinfWorkspace()
    log = []

    def plant_of(rho):
        gp = make_plant(float(rho))
        if not isinstance(gp, GeneralizedPlant):
            raise TypeError(f"`make_plant` must return a GeneralizedPlant, got "
                            f"{type(gp).__name__}")
        return gp

    warm = {"T": None}

    def feasible(rho):
        ts = time.perf_counter()
        pp = _prepare(plant_of(rho), None, None, omega, known_states)
        status, g, _, T = _elimination_gamma(pp, ws, solver_options, normalisers=warm["T"],
                                             return_normalisers=True)
        if T is not None:
            warm["T"] = T
        # an inaccurate solve still bounds γ* well away from the threshold; near it the
        # final synthesis (re-checked) has the last word
        feas = g is not None and status in ("optimal", "optimal_inaccurate") and g < gamma
        log.append({"rho": float(rho), "gamma_opt": g, "feasible": bool(feas),
                    "status": status, "wall_s": time.perf_counter() - ts})
        return feas

    if not feasible(lo):
        return ParameterSearchResult(None, lo, "infeasible", None, tuple(log), len(log),
                                     time.perf_counter() - t0)
    upper = None
    if feasible(hi):
        lo_f = hi
    else:
        lo_f, upper = lo, hi
        it = 0
        while upper / lo_f > 1 + rtol and it < max_iter:
            mid = math.sqrt(lo_f * upper)
            if feasible(mid):
                lo_f = mid
            else:
                upper = mid
            it += 1
    syn = None
    for j in range(1, max_final_steps + 1):
        rho_f = lo_f / (1 + final_backoff) ** j
        syn = hinf_synthesis(plant_of(rho_f), gamma=gamma, solver_options=solver_options,
                             margin=margin, omega=omega, known_states=known_states,
                             workspace=ws)
        log.append({"rho": rho_f, "gamma_opt": None, "feasible": syn.certified,
                    "status": syn.status, "wall_s": syn.info.get("wall_s", float("nan")),
                    "synthesis": True})
        if syn.certified:
            break
    return ParameterSearchResult(lo_f, upper, syn.status, syn, tuple(log), len(log),
                                 time.perf_counter() - t0)


# --------------------------------------------------------------------------------------
# H2 synthesis
# --------------------------------------------------------------------------------------


def h2_synthesis(P, nmeas: int | None = None, ncon: int | None = None, *,
                 backoff: float = 0.01, drop_d11: bool = False,
                 solver_options: Mapping | None = None, margin: float = DEFAULT_MARGIN,
                 omega: float | None = None) -> H2SynthesisResult:
    """Output-feedback H2 synthesis by LMIs, with reconstruction and re-checks.

    Parameters
    ----------
    P : control.StateSpace or GeneralizedPlant
        Generalized plant with ``D22 = 0`` handled by loop transformation.
    nmeas, ncon : int
        As in :func:`hinf_synthesis`.
    backoff : float
        The final LMI is solved with ``ν = (1 + backoff)² ν*`` (in ``[0, 1]``).
    drop_d11 : bool
        Replace ``D11`` by zero explicitly (e.g. a biproper sensitivity weight whose H2 cost
        is infinite); otherwise ``D11 != 0`` raises.
    solver_options, margin, omega
        As in :func:`hinf_synthesis`.

    Returns
    -------
    H2SynthesisResult

    Raises
    ------
    ValueError
        If ``D11 != 0`` and ``drop_d11`` is False.
    """
    t0 = time.perf_counter()
    backoff = _check_backoff(backoff)
    _check_solver_options(solver_options)
    blk, nmeas, ncon, omega_p = _unpack_plant(P, nmeas, ncon)
    Pss = P.P if isinstance(P, GeneralizedPlant) else P
    if np.any(blk.D11 != 0):
        if not drop_d11:
            raise ValueError("H2 synthesis needs D11 = 0 (the H2 cost is infinite otherwise, "
                             f"max|D11| = {np.max(np.abs(blk.D11)):.3g}); pass drop_d11=True "
                             "to design for the plant with D11 removed")
        blk = blk._replace(D11=np.zeros_like(blk.D11))
        Pd = np.array(Pss.D, dtype=float)
        Pd[:blk.D11.shape[0], :blk.D11.shape[1]] = 0.0
        Pss = control.ss(Pss.A, Pss.B, Pss.C, Pd)
    sc = _choose_scaling(blk, omega if omega is not None else omega_p)
    blk_s = _apply_scaling(blk, sc)
    D22_s = blk_s.D22
    b = blk_s._replace(D22=np.zeros_like(D22_s))
    A, B1, B2, C1, C2, D11, D12, D21, _ = b
    n, nw, nz = A.shape[0], B1.shape[1], C1.shape[0]
    X = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((n, n), symmetric=True)
    Ah = cp.Variable((n, n))
    Bh = cp.Variable((n, nmeas))
    Ch = cp.Variable((ncon, n))
    Dh = cp.Variable((ncon, nmeas))
    Q = cp.Variable((nz, nz), symmetric=True)
    r11 = A @ X + B2 @ Ch
    r11 = r11 + r11.T
    r21 = Ah + (A + B2 @ Dh @ C2).T
    r22 = Y @ A + Bh @ C2
    r22 = r22 + r22.T
    r31 = (B1 + B2 @ Dh @ D21).T
    r32 = (Y @ B1 + Bh @ D21).T
    L1 = cp.bmat([[r11, r21.T, r31.T], [r21, r22, r32.T], [r31, r32, -np.eye(nw)]])
    L1 = 0.5 * (L1 + L1.T)
    q31 = C1 @ X + D12 @ Ch
    q32 = C1 + D12 @ Dh @ C2
    L2 = cp.bmat([[X, np.eye(n), q31.T], [np.eye(n), Y, q32.T], [q31, q32, Q]])
    L2 = 0.5 * (L2 + L2.T)
    s = SDP_STRICTNESS
    cons = [L1 << -s * np.eye(2 * n + nw), L2 >> s * np.eye(2 * n + nz)]
    # D11 + D12 D̂ D21 = 0: with D11 = 0, D12 of full column rank and D21 of full row rank the
    # only solution is D̂ = 0 — impose it exactly so that the certificate holds exactly.
    dh_zero = (not np.any(D11) and np.linalg.matrix_rank(D12) == ncon
               and np.linalg.matrix_rank(D21) == nmeas)
    cons.append(Dh == 0 if dh_zero else D11 + D12 @ Dh @ D21 == 0)
    info = {"scale_omega": sc.omega, "scale_state_log2": sc.e.tolist(), "drop_d11": drop_d11}
    prob1 = cp.Problem(cp.Minimize(cp.trace(Q)),
                       cons + [X << XY_BOUND * np.eye(n), Y << XY_BOUND * np.eye(n)])
    st1, t1, solver = _solve(prob1, solver_options)
    info.update(stage1_status=st1, stage1_s=t1)
    if prob1.value is None or st1 not in ("optimal", "optimal_inaccurate"):
        stt = "infeasible" if st1 in ("infeasible", "infeasible_inaccurate") else "solver_failed"
        return H2SynthesisResult(None, None, None, None, stt, None,
                                 message=f"H2 minimisation: solver status {st1!r}",
                                 info=types.MappingProxyType(info))
    # The H2 norm is invariant to the frequency scaling only up to sqrt(ω): with
    # A_s = A/ω, B1_s = B1/ω the scaled cost is ν/ω.
    nu_opt_s = float(np.trace(Q.value))
    names = ("X", "Y", "Ah", "Bh", "Ch", "Dh", "Q")
    vars_cp = (X, Y, Ah, Bh, Ch, Dh, Q)
    vals1 = {k: np.array(v.value, dtype=float) for k, v in zip(names, vars_cp)}
    # stage 2: below ν_b keep I - XY away from singular (as for H∞); back-off doubled on
    # failure
    kap = cp.Variable()
    nu_par = cp.Parameter(nonneg=True)
    Ck = cp.bmat([[X, kap * np.eye(n)], [kap * np.eye(n), Y]])
    prob2 = cp.Problem(cp.Maximize(kap), cons + [cp.trace(Q) <= nu_par,
                                                 0.5 * (Ck + Ck.T) >> 0, kap >= 1 + 1e-3,
                                                 X << XY_BOUND * np.eye(n),
                                                 Y << XY_BOUND * np.eye(n)])
    data = {k: np.asarray(getattr(b, k)) for k in
            ("A", "B1", "B2", "C1", "C2", "D11", "D12", "D21")}
    h2_opt = math.sqrt(nu_opt_s * sc.omega)
    result = None
    for k in range(4):
        bo = backoff * 2 ** k
        nu_b = (1 + bo) ** 2 * nu_opt_s
        nu_par.value = (1 + 0.5 * bo) ** 2 * nu_opt_s
        st2, t2, _ = _solve(prob2, solver_options)
        if st2 in ("optimal", "optimal_inaccurate") and all(v.value is not None
                                                            for v in vars_cp):
            vals = {kk: np.array(v.value, dtype=float) for kk, v in zip(names, vars_cp)}
            st_used = st2
        else:  # fall back on the stage-1 solution at the backed-off ν
            vals, st_used = {kk: v.copy() for kk, v in vals1.items()}, st1
        info.update(stage2_status=st2, stage2_s=t2, backoff_used=bo)
        result = _finish_h2(b, vals, st_used, nu_b, h2_opt, dh_zero, data, solver, margin,
                            sc, D22_s, Pss, nmeas, ncon, info, t0)
        if result.status == "certified":
            break
    return result


def _finish_h2(b, vals, st_used, nu_b, h2_opt, dh_zero, data, solver, margin, sc, D22_s, Pss,
               nmeas, ncon, info, t0):
    info = dict(info)
    for k in ("X", "Y", "Q"):
        vals[k] = 0.5 * (vals[k] + vals[k].T)
    if dh_zero:
        vals["Dh"] = np.zeros_like(vals["Dh"])
    vals["nu"] = nu_b
    lmi_cert = make_certificate(kind="h2_synthesis", solver_status=st_used, solver=solver,
                                data=data, variables=vals, constraints=H2_CONSTRAINTS,
                                value=nu_b, margin=margin,
                                message=f"H2 synthesis LMIs, ν = {nu_b:.9g} (scaled data)")
    h2_b = math.sqrt(nu_b * sc.omega)
    (Ak, Bk, Ck, Dk), M, N, cond_xy = _reconstruct(b, vals)
    Ab, Bb, Cb, Db = _balance_controller(Ak, Bk, Ck, Dk)
    cl_cert = None
    try:
        Pb = control.ss(b.A, np.hstack([b.B1, b.B2]), np.vstack([b.C1, b.C2]),
                        np.block([[b.D11, b.D12], [b.D21, b.D22]]))
        CLs = lft_lower(Pb, control.ss(Ab, Bb, Cb, Db), nmeas, ncon)
        if is_hurwitz(CLs.A) and not np.any(np.asarray(CLs.D)):
            cl_cert = h2_certificate(CLs, nu_b, margin=margin)
    except (np.linalg.LinAlgError, ValueError):
        cl_cert = None
    Ak, Bk, Ck, Dk = _d22_controller(Ak, Bk, Ck, Dk, D22_s)
    Ak, Bk, Ck, Dk = _unscale_controller(Ak, Bk, Ck, Dk, sc)
    Ak, Bk, Ck, Dk = _balance_controller(Ak, Bk, Ck, Dk)
    K = _ss(Ak, Bk, Ck, Dk)
    h2cl, stable = None, False
    try:
        CL = lft_lower(Pss, K, nmeas, ncon)
        stable = is_hurwitz(CL.A)
        Dcl = np.array(CL.D)
        if stable:
            CL0 = control.ss(CL.A, CL.B, CL.C, np.where(np.abs(Dcl) < 1e-12 * max(
                1.0, np.abs(Dcl).max(initial=0)), 0.0, Dcl))
            h2cl = h2_norm(CL0).value if not np.any(CL0.D) else float("inf")
    except (np.linalg.LinAlgError, ValueError):
        stable = False
    reasons = []
    if not stable:
        reasons.append("closed loop not stable")
    elif h2cl is None or h2cl > h2_b * (1 + CLOSED_LOOP_RTOL):
        reasons.append(f"closed-loop H2 norm {h2cl} exceeds {h2_b:.6g}")
    elif cl_cert is None or not cl_cert.certified:
        reasons.append("closed-loop H2 certificate: " +
                       (cl_cert.message if cl_cert is not None else "not obtained"))
    if not reasons:
        status = "certified"
        msg = (f"closed loop stable, ||T_zw||₂ = {h2cl:.6g} <= {h2_b:.6g} (H2 certificate "
               f"verified); synthesis LMIs: {lmi_cert.status}")
    else:
        status = "not_certified"
        msg = "; ".join(reasons) + f"; synthesis LMIs: {lmi_cert.status}"
    info["lmi_certificate"] = lmi_cert
    info["wall_s"] = time.perf_counter() - t0
    return H2SynthesisResult(K, h2_b, h2_opt, h2cl, status, cl_cert, bool(stable), cond_xy,
                             float(np.linalg.cond(M)), float(np.linalg.cond(N)), msg,
                             types.MappingProxyType(info))
