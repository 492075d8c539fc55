"""Generalized plants: mixed-sensitivity construction, partitioning and the lower LFT.

Conventions (the same as python-control's ``augw`` / ``mixsyn``): the generalized plant
``P`` has inputs ``[w; u]`` and outputs ``[z; y]``, the measurement ``y`` and the control
``u`` being the *last* ``nmeas`` outputs and ``ncon`` inputs.  For mixed sensitivity the
error ``e = w - G u`` is measured, ``y = e``, and

    z1 = W1 e,   z2 = W2 u,   z3 = W3 G u,

so that with ``u = K y`` the closed loop ``w -> z`` is ``[W1 S; W2 K S; W3 T]`` with
``S = (1 + G K)^-1`` and ``T = G K S``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import control
import numpy as np

__all__ = [
    "GeneralizedPlant",
    "PlantBlocks",
    "mixsyn_plant",
    "partition",
    "lft_lower",
    "scale_frequency",
    "as_statespace",
]


@dataclass(frozen=True, eq=False)
class GeneralizedPlant:
    """A generalized plant with its partition sizes.

    Attributes
    ----------
    P : control.StateSpace
        Continuous-time plant with inputs ``[w; u]`` and outputs ``[z; y]``.
    nmeas : int
        Number of measurements ``y`` (the last outputs of ``P``).
    ncon : int
        Number of controls ``u`` (the last inputs of ``P``).
    omega : float or None
        Optional characteristic frequency (rad/s) of the problem, used by the synthesis
        routines as a frequency scale (``s -> s / omega``).  ``None``: chosen from the data.
    known_states : tuple of int
        Indices of states the controller can reconstruct *exactly* from ``y`` and ``u``
        through a stable filter (e.g. the states of a weight driven by the measured error).
        The synthesis treats them as measured, which removes directions in which the LMI
        variables would otherwise have to grow without bound.
    """

    P: control.StateSpace
    nmeas: int
    ncon: int
    omega: float | None = None
    known_states: tuple = ()

    def __post_init__(self):
        if not isinstance(self.P, control.StateSpace):
            raise TypeError(f"`P` must be a control.StateSpace, got {type(self.P).__name__}")
        _check_sizes(self.P, self.nmeas, self.ncon)
        if self.omega is not None and not (np.isfinite(self.omega) and self.omega > 0):
            raise ValueError(f"`omega` must be a positive finite frequency or None, got {self.omega}")
        ks = tuple(int(i) for i in self.known_states)
        if any(i < 0 or i >= self.P.nstates for i in ks) or len(set(ks)) != len(ks):
            raise ValueError(f"`known_states` must be distinct state indices in "
                             f"[0, {self.P.nstates - 1}], got {self.known_states}")
        object.__setattr__(self, "known_states", ks)

    @property
    def nstates(self) -> int:
        """Number of states of ``P``."""
        return self.P.nstates

    @property
    def nw(self) -> int:
        """Number of exogenous inputs ``w``."""
        return self.P.ninputs - self.ncon

    @property
    def nz(self) -> int:
        """Number of performance outputs ``z``."""
        return self.P.noutputs - self.nmeas

    def blocks(self) -> "PlantBlocks":
        """The nine blocks of ``P`` (see :func:`partition`)."""
        return partition(self.P, self.nmeas, self.ncon)


class PlantBlocks(NamedTuple):
    """The nine blocks ``A, B1, B2, C1, C2, D11, D12, D21, D22`` of a generalized plant."""

    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray
    C2: np.ndarray
    D11: np.ndarray
    D12: np.ndarray
    D21: np.ndarray
    D22: np.ndarray


def _check_sizes(P, nmeas, ncon):
    for name, val, top in (("nmeas", nmeas, P.noutputs), ("ncon", ncon, P.ninputs)):
        if isinstance(val, bool) or not isinstance(val, (int, np.integer)):
            raise TypeError(f"`{name}` must be an int, got {type(val).__name__}")
        if not 1 <= val < top:
            raise ValueError(f"`{name}` must be in [1, {top - 1}] for this plant, got {val}")


def as_statespace(sys, name: str = "sys") -> control.StateSpace:
    """Convert a continuous-time LTI object (or a scalar/array gain) to ``control.StateSpace``.

    Parameters
    ----------
    sys : control.StateSpace, control.TransferFunction, float or array_like
        The system.  Scalars and arrays are static gains.
    name : str
        Parameter name used in error messages.

    Returns
    -------
    control.StateSpace
    """
    if isinstance(sys, control.StateSpace):
        out = sys
    elif isinstance(sys, control.TransferFunction):
        if not _tf_is_proper(sys):
            raise ValueError(f"`{name}` must be proper (deg num <= deg den)")
        out = control.ss(sys)
    elif isinstance(sys, (int, float, np.integer, np.floating, np.ndarray, list)):
        arr = np.atleast_2d(np.asarray(sys, dtype=float))
        out = control.ss(np.zeros((0, 0)), np.zeros((0, arr.shape[1])),
                         np.zeros((arr.shape[0], 0)), arr)
    else:
        raise TypeError(f"`{name}` must be a control.StateSpace, control.TransferFunction or a "
                        f"gain, got {type(sys).__name__}")
    if not control.isctime(out, strict=False) or (out.dt not in (0, None)):
        raise ValueError(f"`{name}` must be continuous-time (dt = 0), got dt = {out.dt}")
    return out


def _tf_is_proper(tf) -> bool:
    for i in range(tf.noutputs):
        for j in range(tf.ninputs):
            num = np.trim_zeros(np.atleast_1d(tf.num[i][j]), "f")
            den = np.trim_zeros(np.atleast_1d(tf.den[i][j]), "f")
            if len(num) > len(den):
                return False
    return True


def _siso_tf_coeffs(sys, name):
    """(num, den) coefficient arrays (highest power first) of a SISO system."""
    if isinstance(sys, (int, float, np.integer, np.floating)):
        return np.array([float(sys)]), np.array([1.0])
    if isinstance(sys, control.StateSpace):
        sys = control.tf(sys)
    if not isinstance(sys, control.TransferFunction):
        raise TypeError(f"`{name}` must be a SISO control.TransferFunction, control.StateSpace "
                        f"or a scalar, got {type(sys).__name__}")
    if sys.ninputs != 1 or sys.noutputs != 1:
        raise ValueError(f"`{name}` must be SISO, got {sys.noutputs}x{sys.ninputs}")
    num = np.trim_zeros(np.atleast_1d(np.asarray(sys.num[0][0], dtype=float)), "f")
    den = np.trim_zeros(np.atleast_1d(np.asarray(sys.den[0][0], dtype=float)), "f")
    if num.size == 0:
        num = np.array([0.0])
    if den.size == 0:
        raise ValueError(f"`{name}` has a zero denominator")
    return num, den


def _check_siso(sys, name):
    if sys.ninputs != 1 or sys.noutputs != 1:
        raise ValueError(f"`{name}` must be SISO, got {sys.noutputs}x{sys.ninputs}")


def mixsyn_plant(G, W1, W2, W3=None, *, omega: float | None = None) -> GeneralizedPlant:
    """Mixed-sensitivity generalized plant ``[W1 S; W2 K S; W3 T]``, W3 possibly improper.

    Parameters
    ----------
    G : control.TransferFunction or control.StateSpace
        Proper SISO plant.
    W1 : control.TransferFunction, control.StateSpace or float
        Proper SISO weight on the error ``e = w - G u`` (sensitivity weight).
    W2 : control.TransferFunction, control.StateSpace or float
        Proper SISO weight on the control ``u``.  Keep it nonzero (``D12`` full rank).
    W3 : control.TransferFunction, control.StateSpace, float or None
        SISO weight on ``G u`` (complementary-sensitivity weight).  May be improper as long
        as ``W3 G`` is proper; its polynomial part is realised on G's states (no extra
        states), the strictly proper remainder on states of its own.  ``None``: no ``z3``.
    omega : float, optional
        Characteristic frequency (rad/s) stored on the result as a scaling hint for the
        synthesis routines.

    Returns
    -------
    GeneralizedPlant
        ``P`` with inputs ``[w; u]``, outputs ``[z1; z2; z3; y]``; ``nmeas = ncon = 1``.
        States are ordered ``[G, W1, W2, W3 remainder]``.

    Raises
    ------
    ValueError
        If a system is not SISO/continuous-time, ``G``, ``W1`` or ``W2`` is improper, or
        ``W3 G`` is improper.
    """
    Gs = as_statespace(G, "G")
    _check_siso(Gs, "G")
    W1s = as_statespace(W1, "W1")
    _check_siso(W1s, "W1")
    W2s = as_statespace(W2, "W2")
    _check_siso(W2s, "W2")

    Ag, Bg, Cg, Dg = (np.asarray(m, dtype=float) for m in (Gs.A, Gs.B, Gs.C, Gs.D))
    A1, B1w, C1w, D1w = (np.asarray(m, dtype=float) for m in (W1s.A, W1s.B, W1s.C, W1s.D))
    A2, B2w, C2w, D2w = (np.asarray(m, dtype=float) for m in (W2s.A, W2s.B, W2s.C, W2s.D))
    ng, n1, n2 = Ag.shape[0], A1.shape[0], A2.shape[0]

    # z3 = W3 G u: polynomial part q(s) of W3 on G's states, remainder r(s)/d(s) separately.
    rows_z3 = []
    if W3 is not None:
        num3, den3 = _siso_tf_coeffs(W3, "W3")
        q, r = np.polydiv(num3, den3)
        q = np.atleast_1d(q)
        k = len(num3) - len(den3)  # degree of the polynomial part (if >= 0)
        # s^j G(s) = Cg Ag^j (sI-Ag)^-1 Bg + sum_{i<j} s^(j-1-i) Cg Ag^i Bg + s^j Dg
        Cq = np.zeros((1, ng))
        Dq = np.zeros((1, 1))
        if k >= 0:
            deg = len(q) - 1
            for idx, coef in enumerate(q):
                j = deg - idx  # power of s
                if coef == 0.0:
                    continue
                Cq += coef * (Cg @ np.linalg.matrix_power(Ag, j))
                if j == 0:
                    Dq += coef * Dg
                else:
                    # properness of s^j G: Dg = 0 and Cg Ag^i Bg = 0 for i < j-1
                    scale = max(1.0, float(np.abs(Cg).max(initial=0) * np.abs(Bg).max(initial=0)))
                    bad = abs(float(Dg[0, 0])) > 0
                    for i in range(j - 1):
                        v = float((Cg @ np.linalg.matrix_power(Ag, i) @ Bg)[0, 0])
                        bad = bad or abs(v) > 1e-12 * scale * max(1.0, np.linalg.norm(Ag)) ** i
                    if bad:
                        raise ValueError("`W3` times `G` must be proper: the degree excess of W3 "
                                         "exceeds the relative degree of G")
                    Dq += coef * (Cg @ np.linalg.matrix_power(Ag, j - 1) @ Bg)
            r = np.atleast_1d(r)
        else:
            r = num3
        r = np.trim_zeros(np.atleast_1d(r), "f")
        if r.size and np.any(r != 0) and len(den3) > 1:
            Wr = control.ss(control.tf(r, den3))
            Ar, Br, Cr, Dr = (np.asarray(m, dtype=float) for m in (Wr.A, Wr.B, Wr.C, Wr.D))
        else:
            Ar, Br, Cr, Dr = np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.zeros((1, 1))
        rows_z3.append((Cq, Dq, Ar, Br, Cr, Dr))
    nr = rows_z3[0][2].shape[0] if rows_z3 else 0

    n = ng + n1 + n2 + nr
    ig = slice(0, ng)
    i1 = slice(ng, ng + n1)
    i2 = slice(ng + n1, ng + n1 + n2)
    ir = slice(ng + n1 + n2, n)
    nz = 2 + (1 if rows_z3 else 0)
    A = np.zeros((n, n))
    B = np.zeros((n, 2))  # [w, u]
    C = np.zeros((nz + 1, n))
    D = np.zeros((nz + 1, 2))

    # G: xg' = Ag xg + Bg u ; yg = Cg xg + Dg u ; e = w - yg
    A[ig, ig] = Ag
    B[ig, 1:2] = Bg
    # W1 driven by e
    A[i1, i1] = A1
    A[i1, ig] = -B1w @ Cg
    B[i1, 0:1] = B1w
    B[i1, 1:2] = -B1w @ Dg
    # W2 driven by u
    A[i2, i2] = A2
    B[i2, 1:2] = B2w
    # z1 = W1 e
    C[0:1, i1] = C1w
    C[0:1, ig] = -D1w @ Cg
    D[0:1, 0:1] = D1w
    D[0:1, 1:2] = -D1w @ Dg
    # z2 = W2 u
    C[1:2, i2] = C2w
    D[1:2, 1:2] = D2w
    # z3 = q(s) G u + r(s)/d(s) yg
    if rows_z3:
        Cq, Dq, Ar, Br, Cr, Dr = rows_z3[0]
        A[ir, ir] = Ar
        A[ir, ig] = Br @ Cg
        B[ir, 1:2] = Br @ Dg
        C[2:3, ig] = Cq + Dr @ Cg
        C[2:3, ir] = Cr
        D[2:3, 1:2] = Dq + Dr @ Dg
    # y = e
    C[nz:, ig] = -Cg
    D[nz:, 0:1] = 1.0
    D[nz:, 1:2] = -Dg

    names_out = ["z1", "z2"] + (["z3"] if rows_z3 else []) + ["y"]
    P = control.ss(A, B, C, D, inputs=["w", "u"], outputs=names_out)
    # W1 is driven by e = y and W2 by u: with stable weights their states are exact
    # functions of (y, u) that the controller can reproduce.
    known = []
    if n1 and np.all(np.linalg.eigvals(A1).real < 0):
        known += list(range(ng, ng + n1))
    if n2 and np.all(np.linalg.eigvals(A2).real < 0):
        known += list(range(ng + n1, ng + n1 + n2))
    return GeneralizedPlant(P=P, nmeas=1, ncon=1, omega=omega, known_states=tuple(known))


def partition(P, nmeas: int, ncon: int) -> PlantBlocks:
    """Split a generalized plant into its nine blocks.

    Parameters
    ----------
    P : control.StateSpace
        Plant with inputs ``[w; u]`` and outputs ``[z; y]``.
    nmeas : int
        Number of measurements (last outputs), ``1 <= nmeas < P.noutputs``.
    ncon : int
        Number of controls (last inputs), ``1 <= ncon < P.ninputs``.

    Returns
    -------
    PlantBlocks
        Named tuple ``(A, B1, B2, C1, C2, D11, D12, D21, D22)`` of float arrays.
    """
    if not isinstance(P, control.StateSpace):
        raise TypeError(f"`P` must be a control.StateSpace, got {type(P).__name__}")
    _check_sizes(P, nmeas, ncon)
    A, B, C, D = (np.array(m, dtype=float) for m in (P.A, P.B, P.C, P.D))
    nw = P.ninputs - ncon
    nz = P.noutputs - nmeas
    return PlantBlocks(A, B[:, :nw], B[:, nw:], C[:nz], C[nz:], D[:nz, :nw], D[:nz, nw:],
                       D[nz:, :nw], D[nz:, nw:])


def lft_lower(P, K, nmeas: int, ncon: int) -> control.StateSpace:
    """Lower linear fractional transformation ``F_l(P, K)`` (the closed loop ``w -> z``).

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant, inputs ``[w; u]``, outputs ``[z; y]``.
    K : control.StateSpace or control.TransferFunction
        Controller ``u = K y`` with ``nmeas`` inputs and ``ncon`` outputs.
    nmeas, ncon : int
        Partition sizes.

    Returns
    -------
    control.StateSpace
        Closed loop with states ``[x_P; x_K]``.

    Raises
    ------
    ValueError
        If sizes do not match or the loop is ill-posed (``I - D22 D_K`` singular).
    """
    A, B1, B2, C1, C2, D11, D12, D21, D22 = partition(P, nmeas, ncon)
    Ks = as_statespace(K, "K")
    if Ks.ninputs != nmeas or Ks.noutputs != ncon:
        raise ValueError(f"`K` must have {nmeas} inputs and {ncon} outputs, "
                         f"got {Ks.ninputs} inputs and {Ks.noutputs} outputs")
    Ak, Bk, Ck, Dk = (np.asarray(m, dtype=float) for m in (Ks.A, Ks.B, Ks.C, Ks.D))
    nk = Ak.shape[0]
    # u = Ck xk + Dk y, y = C2 x + D21 w + D22 u  =>  u = Q (Ck xk + Dk C2 x + Dk D21 w)
    R = np.eye(ncon) - Dk @ D22
    if np.linalg.cond(R) > 1e12:
        raise ValueError("closed loop is ill-posed: I - D_K D22 is singular")
    Q = np.linalg.inv(R)
    Uu = np.hstack([Q @ Dk @ C2, Q @ Ck])          # u = Uu [x; xk] + Uw w
    Uw = Q @ Dk @ D21
    Yx = np.hstack([C2, np.zeros((nmeas, nk))]) + D22 @ Uu  # y = Yx [x;xk] + Yw w
    Yw = D21 + D22 @ Uw
    n = A.shape[0]
    Acl = np.block([[A + B2 @ Uu[:, :n], B2 @ Uu[:, n:]],
                    [Bk @ Yx[:, :n], Ak + Bk @ Yx[:, n:]]])
    Bcl = np.vstack([B1 + B2 @ Uw, Bk @ Yw])
    Ccl = np.hstack([C1, np.zeros((C1.shape[0], nk))]) + D12 @ Uu
    Dcl = D11 + D12 @ Uw
    return control.ss(Acl, Bcl, Ccl, Dcl)


def scale_frequency(sys, omega: float) -> control.StateSpace:
    """Frequency scaling ``H(s) = sys(omega * s)``: features at ``omega`` move to 1 rad/s.

    The realisation is ``(A / omega, B / omega, C, D)``; H∞ norms are unchanged and
    ``sys = H(s / omega)`` is recovered with ``scale_frequency(H, 1 / omega)``.  With
    ``omega`` a power of two the scaling is exact in floating point.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Continuous-time system.
    omega : float
        Positive finite frequency scale (rad/s).

    Returns
    -------
    control.StateSpace
    """
    if isinstance(omega, bool) or not isinstance(omega, (int, float, np.integer, np.floating)):
        raise TypeError(f"`omega` must be a positive float, got {type(omega).__name__}")
    if not (np.isfinite(omega) and omega > 0):
        raise ValueError(f"`omega` must be a positive finite frequency, got {omega}")
    S = as_statespace(sys, "sys")
    return control.ss(np.asarray(S.A) / omega, np.asarray(S.B) / omega, S.C, S.D)
