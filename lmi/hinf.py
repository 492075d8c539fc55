"""Output-feedback H∞ synthesis by LMIs, verified.

γ* comes from the elimination LMIs of Gahinet & Apkarian (IJRNC 4(4), 1994, Thm 4.3); the
controller from the change-of-variables LMIs of Scherer, Gahinet & Chilali (IEEE TAC 42(7),
1997), for ``D22 = 0``: with symmetric ``X, Y`` and ``Â, B̂, Ĉ, D̂``,

    [[AX + XAᵀ + B2Ĉ + (B2Ĉ)ᵀ,        *,                          *,     *  ],
     [Â + (A + B2D̂C2)ᵀ,             AᵀY + YA + B̂C2 + (B̂C2)ᵀ,    *,     *  ],
     [(B1 + B2D̂D21)ᵀ,               (YB1 + B̂D21)ᵀ,              -γI,   *  ],
     [C1X + D12Ĉ,                   C1 + D12D̂C2,                D11 + D12D̂D21, -γI]] < 0,
    [[X, I], [I, Y]] > 0.

It is the bounded real lemma of the closed loop after the congruence with
``Π1 = [[X, I], [Mᵀ, 0]]`` where the closed-loop Lyapunov matrix is ``P = [[Y, N], [Nᵀ, *]]``,
``P⁻¹ = [[X, M], [Mᵀ, *]]``, ``M Nᵀ = I - XY``.

Numerics: the data are scaled exactly (powers of two) before the SDP; γ is minimised, then the
problem is re-solved at ``(1 + backoff) γ*``; when the plain change-of-variables SDP gives no
certified controller, it is solved in balanced coordinates of the elimination solution
(:mod:`lmi._balanced`).  Every result is re-checked: the certificate's LMIs without the solver,
and the reconstructed controller by an independent closed-loop computation (eigenvalues and
the Hamiltonian H∞ norm).
"""

from __future__ import annotations

import time
import types
from dataclasses import dataclass
from typing import Any, Mapping

import control
import cvxpy as cp
import numpy as np
import scipy.linalg

from . import _scaling
from ._solver import solve as _solve
from ._synthesis_common import (CLOSED_LOOP_RTOL, SDP_STRICTNESS, XY_BOUND, FeasibilityResult,
                                SynthesisResult, _augment, _balance_controller, _check_backoff,
                                _check_gamma, _check_solver_options, _choose_scaling,
                                _apply_scaling, _d22_controller, _fold_controller,
                                _known_filter, _reconstruct, _Scaling, _ss, _unpack_plant,
                                _unscale_controller)
from ._balanced import (balanced_change_of_variables, closed_loop_lyapunov,
                        exact_brl_certificate, refine_gamma)
from .certificate import DEFAULT_MARGIN, LmiConstraint, make_certificate
from .norms import brl_certificate, hinf_norm_hamiltonian, is_hurwitz
from .plant import GeneralizedPlant, lft_lower

_OK = ("optimal", "optimal_inaccurate")
#: Ways of solving the change-of-variables LMIs (see :func:`hinf_synthesis`).
RECONSTRUCTIONS = ("auto", "plain", "balanced")
#: Bound on the normalised elimination variables in the centring problem.
CENTRE_BOUND = 1e3

__all__ = ["HinfLmiProblem", "EliminationProblem", "HinfWorkspace", "hinf_synthesis",
           "hinf_feasible", "HINF_CONSTRAINTS"]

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
        # centring at a fixed γ: the largest common margin t of the three LMIs (normalised
        # variables), for the balanced change of variables (lmi._balanced)
        self.gamma_fixed = cp.Parameter(nonneg=True, name="gamma_fixed")
        self.centre_margin = cp.Variable(name="margin")
        tm = self.centre_margin
        self.centre_prob = cp.Problem(cp.Maximize(tm), [
            0.5 * (L1 + L1.T) << -tm * np.eye(k12 + nw),
            0.5 * (L2 + L2.T) << -tm * np.eye(k21 + nz),
            0.5 * (Cp + Cp.T) >> tm * np.eye(n + nu),
            Rt << CENTRE_BOUND * np.eye(n), St << CENTRE_BOUND * np.eye(nu),
            tm <= 1, g == self.gamma_fixed])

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

    def centre(self, gamma, solver_options=None):
        """Most interior ``(R, S_uu)`` at fixed ``gamma`` (in the current normalisation).

        Maximises the common margin ``t`` of the three LMIs in the normalised variables,
        with ``Rt, St ⪯ CENTRE_BOUND·I``.

        Returns
        -------
        status : str
        margin : float or None
        R, S_uu : numpy.ndarray or None
            In the coordinates of the data (``R = T1 Rt T1ᵀ``, ``S_uu = T2 St T2ᵀ``).
        wall_s : float
        """
        self.gamma_fixed.value = float(gamma)
        status, t, _ = _solve(self.centre_prob, solver_options)
        tm = self.centre_margin.value
        if status not in _OK or tm is None or self.Rt.value is None or self.St.value is None:
            return status, None, None, None, t
        R = self.T1 @ (0.5 * (self.Rt.value + self.Rt.value.T)) @ self.T1.T
        S = self.T2 @ (0.5 * (self.St.value + self.St.value.T)) @ self.T2.T
        return status, float(tm), 0.5 * (R + R.T), 0.5 * (S + S.T), t

    def minimise(self, solver_options=None):
        """``(status, γ*, wall_s)``; γ* is None unless the solver returned a solution."""
        status, t, _ = _solve(self.prob, solver_options)
        g = self.gamma.value
        if status not in ("optimal", "optimal_inaccurate"):
            g = None     # cvxpy keeps the previous solve's values after a solver error
        return status, (None if g is None else float(g)), t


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
                   certificate_slack: float = 1e-3,
                   reconstruction: str = "auto") -> SynthesisResult:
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
    reconstruction : {"auto", "plain", "balanced"}
        How the change-of-variables LMIs are solved: ``"plain"`` in the scaled plant's
        coordinates with ``X, Y ⪯ 10⁶ I`` and ``I - XY`` pushed away from singular;
        ``"balanced"`` in the balanced coordinates of the centred elimination solution
        (:mod:`lmi._balanced`; for plants whose modes span many decades, where the plain
        SDP has no solution within its bounds); ``"auto"`` (default) tries plain, then
        balanced, at each level.

    Returns
    -------
    SynthesisResult
        ``info["route"]`` says which reconstruction delivered it, ``info["attempts"]`` what
        was tried before.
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
    if reconstruction not in RECONSTRUCTIONS:
        raise ValueError(f"`reconstruction` must be one of {RECONSTRUCTIONS}, "
                         f"got {reconstruction!r}")
    gamma_opt = None
    lazy = {"normalisers": None, "RS": None, "ready": False}
    if gamma is None:
        st1, g1, t1, lazy["normalisers"] = _elimination_gamma(pp, ws, solver_options,
                                                              return_normalisers=True)
        info.update(stage1_status=st1, stage1_s=t1)
        if g1 is None or st1 not in ("optimal", "optimal_inaccurate"):
            st = "infeasible" if st1 in ("infeasible", "infeasible_inaccurate") else \
                "solver_failed"
            info["wall_s"] = time.perf_counter() - t0
            return SynthesisResult(controller=None, status=st,
                                   message=f"γ minimisation: solver status {st1!r}",
                                   info=types.MappingProxyType(info))
        gamma_opt = g1
        info["gamma_opt_elimination"] = g1

    def prepare_balanced():
        """Once, before the first balanced attempt: the elimination normalisers (γ given)
        and, with γ minimised, γ* refined in balanced coordinates."""
        nonlocal gamma_opt
        if lazy["ready"]:
            return
        lazy["ready"] = True
        if lazy["normalisers"] is None:
            st1, g1, t1, lazy["normalisers"] = _elimination_gamma(pp, ws, solver_options,
                                                                  return_normalisers=True)
            info.update(stage1_status=st1, stage1_s=t1, gamma_opt_elimination=g1)
        if gamma is None:
            # the elimination γ* can be conservative on badly scaled realisations; minimise
            # γ once more in balanced coordinates of its (centred) solution
            g1 = info["gamma_opt_elimination"]
            g2, rlog, lazy["RS"] = refine_gamma(pp, ws, g1, _scaling.pow2(g1), solver_options,
                                                lazy["normalisers"])
            info["refine_log"] = tuple(rlog)
            gamma_opt = min(g1, g2)

    routes = {"auto": ("plain", "balanced"), "plain": ("plain",),
              "balanced": ("balanced",)}[reconstruction]
    res = None
    tried = []
    for k in range(max_backoff_steps + 1 if gamma is None else 1):
        slack = (0.5 * backoff * 2 ** k) if gamma is None else certificate_slack
        for route in routes:
            if route == "balanced":
                prepare_balanced()
            gamma_b = gamma if gamma is not None else (1 + backoff * 2 ** k) * gamma_opt
            res = _finish_hinf(ws, pp, gamma_b, gamma_opt, solver_options, margin,
                               dict(info, attempts=tuple(tried)), t0, slack=slack, route=route,
                               normalisers=lazy["normalisers"], RS=lazy["RS"],
                               gamma_low=(gamma_opt if gamma_opt is not None
                                          else info.get("gamma_opt_elimination")))
            tried.append({"gamma": gamma_b, "route": route, "status": res.status})
            if res.status == "certified":
                return res
    return res
    return res


def _finish_hinf(ws, pp: _Prepared, gamma_b, gamma_opt, solver_options, margin, info, t0,
                 slack=1e-3, route="plain", normalisers=None, RS=None, gamma_low=None):
    b = pp.blk_a0
    # uniform output scaling z -> z / cz (exact, cz = 2^k ~ γ) so that the SDP sees γ ~ 1;
    # the controller does not depend on it
    cz = _scaling.pow2(gamma_b)
    bz = b._replace(C1=b.C1 / cz, D11=b.D11 / cz, D12=b.D12 / cz)
    # design slightly below the level to be certified, so that the certificate has slack
    gamma_d = gamma_b / (1 + slack)
    info["scale_z"] = cz
    info.update(route=route, gamma_tried=gamma_b, gamma_design=gamma_d)
    W_cert = None
    if route == "plain":
        problem = ws.change_of_variables(_dims(pp))
        problem.set_data(bz)
        status2, t2 = problem.fixed(gamma_d / cz, solver_options)
        info.update(stage2_status=status2, stage2_s=t2)
        v = problem.values()
        b_rec = bz
    else:
        gamma_c = gamma_b / (1 + 1.5 * slack)
        status2, v, b_rec, binfo = balanced_change_of_variables(
            pp, ws, gamma_c, gamma_d, cz, solver_options, normalisers, RS=RS,
            gamma_low=None if gamma_low is None else gamma_low * (1 + 1e-4))
        info.update(stage2_status=status2, balanced=types.MappingProxyType(
            {k: val for k, val in binfo.items() if k != "T"}))
        if v is None:
            v = {k: None for k in ("X", "Y", "Ah", "Bh", "Ch", "Dh")}
            b_rec = bz
        else:
            T = binfo["T"]
            W_cert = np.linalg.inv(T)
    variables = dict(v, gamma=gamma_d / cz)
    if any(x is None for x in v.values()):
        variables = {k: None for k in variables}
    lmi_cert = make_certificate(
        kind="hinf_synthesis", solver_status=status2, solver="CLARABEL", data=_cert_data(b_rec),
        variables=variables, constraints=HINF_CONSTRAINTS,
        value=gamma_d / cz if variables["X"] is not None else None, margin=margin,
        info={"scaling": dict(info)},
        message=f"H∞ synthesis LMIs at γ = {gamma_d:.9g} (scaled, augmented plant, "
                f"z scaled by 1/{cz:g}"
                + (", balanced coordinates)" if route != "plain" else ")"))
    if variables["X"] is None:
        info["wall_s"] = time.perf_counter() - t0
        return SynthesisResult(controller=None, gamma_lmi=gamma_b, gamma_opt=gamma_opt,
                               status=lmi_cert.status, lmi_certificate=lmi_cert,
                               message=lmi_cert.message, info=types.MappingProxyType(info))
    (Ak, Bk, Ck, Dk), M, N, cond_xy = _reconstruct(b_rec, v)
    Ak, Bk, Ck, Dk = _d22_controller(Ak, Bk, Ck, Dk, pp.D22_a)
    if W_cert is not None:
        # keep the reconstruction's controller coordinates, in which the LMIs' closed-loop
        # Lyapunov matrix is known
        Ab, Bb, Cb, Db = Ak, Bk, Ck, Dk
        P_lmi = (gamma_d / cz) * cz * cz * closed_loop_lyapunov(v, M, N)
    else:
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
            if not cl_cert.certified and W_cert is not None:
                # ill-conditioned closed-loop P: build it in coordinates where the LMIs'
                # closed-loop Lyapunov matrix is I (Riccati equation, else the BRL SDP, there)
                # and prove P = WᵀP̂W exactly on these data (strict, margin 0)
                c2 = exact_brl_certificate(CLa, gamma_b, _lyapunov_coordinates(
                    scipy.linalg.block_diag(W_cert, np.eye(Ab.shape[0])), P_lmi))
                cl_cert = c2 if c2.certified else cl_cert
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
    elif gcl is None:
        reasons.append("closed-loop H-infinity norm could not be computed (Hamiltonian "
                       "route failed)")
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
    return SynthesisResult(controller=K, gamma_lmi=gamma_b, gamma_opt=gamma_opt,
                           gamma_closed_loop=gcl, status=status, certificate=cl_cert,
                           lmi_certificate=lmi_cert, closed_loop_stable=bool(stable),
                           cond_XY=cond_xy, cond_M=float(np.linalg.cond(M)),
                           cond_N=float(np.linalg.cond(N)), message=msg,
                           info=types.MappingProxyType(info))


def _lyapunov_coordinates(W_bal, P_bal):
    """``W = Lᵀ W_bal`` with ``P_bal = L Lᵀ``: coordinates in which the LMIs' closed-loop
    Lyapunov matrix is the identity (eigenvalues floored at 1e-14 of the largest)."""
    lam, V = np.linalg.eigh(0.5 * (P_bal + P_bal.T))
    lam = np.maximum(lam, 1e-14 * max(float(lam[-1]), 1e-300))
    return (V * np.sqrt(lam)[None, :]).T @ W_bal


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

