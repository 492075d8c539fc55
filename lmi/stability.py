"""Stability certificates: Lyapunov, polytopic quadratic, affine parameter-dependent.

* :func:`lyapunov_stability` — ``P > 0``, ``AᵀP + PA + 2αP < 0`` (decay rate ``α ≥ 0``);
  from an SDP (``method="lmi"``) or from the Lyapunov equation (``method="equation"``).
* :func:`quadratic_stability` — one ``P`` for every vertex ``A_i`` of a polytope; certifies
  the convex hull, including arbitrarily fast time variation inside it.
* :func:`parameter_dependent_stability` — ``A(θ) = A0 + θ A1`` for θ in ``[lo, hi]``, with
  ``P(θ) = P0 + θ P1`` (Gahinet, Apkarian & Chilali, IEEE TAC 41(3), 1996): ``P(lo) > 0``,
  ``P(hi) > 0``, ``L(θ) = A(θ)ᵀP(θ) + P(θ)A(θ) + 2αP(θ) < 0`` at both ends and the
  multiconvexity condition ``A1ᵀP1 + P1A1 >= 0`` (``L`` convex in θ, so negative on the whole
  interval).  The certificate re-checks the equivalent Bernstein form: with ``h = hi - lo``,
  ``L(lo + h τ) = (1-τ)² L(lo) + 2τ(1-τ) B1 + τ² L(hi)`` for ``τ ∈ [0, 1]``, where
  ``B1 = L(lo) + (h/2) L'(lo)``; ``L(lo), B1, L(hi) < 0`` is implied by the multiconvex
  conditions and is itself sufficient (a nonnegative combination of negative definite
  matrices), and it is strict, so it can be verified exactly.  ``method="bernstein"``
  imposes the (less conservative) Bernstein conditions directly.

All results are :class:`~lmi.certificate.Certificate` objects; unstable data are never
certified (the LMIs are then infeasible; any returned values fail the re-check).
"""

from __future__ import annotations


import cvxpy as cp
import numpy as np
import scipy.linalg

from .certificate import DEFAULT_MARGIN, Certificate, LmiConstraint, make_certificate
from ._solver import solve as _solve

__all__ = ["lyapunov_stability", "quadratic_stability", "parameter_dependent_stability",
           "box_parameter_stability", "box_parameter_stability_refined"]



def _check_square(A, name):
    if isinstance(A, (str, bytes)) or A is None:
        raise TypeError(f"`{name}` must be a square real matrix")
    A = np.asarray(A, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1] or A.shape[0] == 0:
        raise ValueError(f"`{name}` must be a non-empty square matrix, got shape {A.shape}")
    if not np.all(np.isfinite(A)):
        raise ValueError(f"`{name}` must have finite entries")
    return A


def _check_rate(decay_rate):
    if isinstance(decay_rate, bool) or not isinstance(decay_rate, (int, float, np.floating)):
        raise TypeError(f"`decay_rate` must be a float, got {type(decay_rate).__name__}")
    if not (np.isfinite(decay_rate) and decay_rate >= 0):
        raise ValueError(f"`decay_rate` must be finite and >= 0, got {decay_rate}")
    return float(decay_rate)


def _pos(name):
    def build(data, var, xp):
        return var[name]
    return build


def _lyap_builder(Aname, Pname):
    def build(data, var, xp):
        A, P, a = data[Aname], var[Pname], data["alpha2"]
        return -(xp.sym(A.T @ P) + a * P)
    return build




def _normalise(A_list):
    """Power-of-two time scaling so that the vertices are O(1) (exact)."""
    nrm = max(np.linalg.norm(A, 2) for A in A_list)
    k = int(np.round(np.log2(nrm))) if nrm > 0 else 0
    return 2.0 ** -k


def lyapunov_stability(A, *, decay_rate: float = 0.0, method: str = "lmi",
                       solver_options=None, margin: float = DEFAULT_MARGIN) -> Certificate:
    """Certificate that ``A`` is Hurwitz with decay rate ``α``: ``P > 0``, ``AᵀP+PA+2αP < 0``.

    Parameters
    ----------
    A : array_like
        Square matrix.
    decay_rate : float
        ``α >= 0``: all eigenvalues have real part ``< -α``.
    method : {"lmi", "equation"}
        ``"lmi"``: SDP (CLARABEL); ``"equation"``: ``P`` from
        ``(A + αI)ᵀP + P(A + αI) = -I`` (no solver), then re-checked.
    solver_options : dict, optional
        Keyword arguments for ``cvxpy.Problem.solve``.
    margin : float
        Verification margin.

    Returns
    -------
    Certificate
        ``kind="lyapunov"``, variables ``P``.
    """
    A = _check_square(A, "A")
    alpha = _check_rate(decay_rate)
    if method not in ("lmi", "equation"):
        raise ValueError(f"`method` must be 'lmi' or 'equation', got {method!r}")
    n = A.shape[0]
    data = {"A": A, "alpha2": 2 * alpha}
    cons = (LmiConstraint("P_pos", _pos("P"), "P > 0"),
            LmiConstraint("lyapunov", _lyap_builder("A", "P"), "-(A'P + PA + 2αP) > 0"))
    if method == "equation":
        Aa = A + alpha * np.eye(n)
        try:
            P = scipy.linalg.solve_continuous_lyapunov(Aa.T, -np.eye(n))
            P = 0.5 * (P + P.T)
            st = "optimal" if np.all(np.isfinite(P)) else "equation_failed"
        except (np.linalg.LinAlgError, ValueError):
            P, st = None, "equation_failed"
        return make_certificate(kind="lyapunov", solver_status=st, solver="lyapunov equation",
                                data=data, variables={"P": P}, constraints=cons,
                                value=alpha if P is not None else None, margin=margin)
    s = _normalise([A])
    As = A * s
    P = cp.Variable((n, n), symmetric=True)
    L = As.T @ P + P @ As + 2 * alpha * s * P
    # normalisation P >= I removes the homogeneity; minimising tr P keeps it central
    prob = cp.Problem(cp.Minimize(cp.trace(P)), [P >> np.eye(n), 0.5 * (L + L.T) << -np.eye(n)])
    status, t, solver = _solve(prob, solver_options)
    Pv = None if P.value is None else 0.5 * (P.value + P.value.T)
    return make_certificate(kind="lyapunov", solver_status=status, solver=solver, data=data,
                            variables={"P": Pv}, constraints=cons,
                            value=alpha if Pv is not None else None, margin=margin,
                            info={"solve_s": t, "time_scale": s})


def quadratic_stability(vertices, *, decay_rate: float = 0.0, solver_options=None,
                        margin: float = DEFAULT_MARGIN) -> Certificate:
    """Common quadratic Lyapunov function for a list of matrices (polytopic stability).

    Parameters
    ----------
    vertices : sequence of array_like
        Square matrices ``A_1 .. A_N`` of one size.
    decay_rate : float
        ``α >= 0``.
    solver_options : dict, optional
    margin : float

    Returns
    -------
    Certificate
        ``kind="quadratic_stability"``; variables ``P``; data ``A0, A1, ...``.
        Certified ⇒ every matrix in the convex hull (and any time-varying selection in
        it) is stable with decay rate α.
    """
    if isinstance(vertices, np.ndarray) and vertices.ndim == 2:
        vertices = [vertices]
    try:
        verts = [_check_square(A, f"vertices[{i}]") for i, A in enumerate(vertices)]
    except TypeError:
        raise
    if not verts:
        raise ValueError("`vertices` must contain at least one matrix")
    n = verts[0].shape[0]
    if any(A.shape != (n, n) for A in verts):
        raise ValueError("all `vertices` must have the same shape")
    alpha = _check_rate(decay_rate)
    s = _normalise(verts)
    P = cp.Variable((n, n), symmetric=True)
    cons_cp = [P >> np.eye(n)]
    for A in verts:
        L = (A * s).T @ P + P @ (A * s) + 2 * alpha * s * P
        cons_cp.append(0.5 * (L + L.T) << -np.eye(n))
    prob = cp.Problem(cp.Minimize(cp.trace(P)), cons_cp)
    status, t, solver = _solve(prob, solver_options)
    data = {f"A{i}": A for i, A in enumerate(verts)}
    data["alpha2"] = 2 * alpha
    cons = [LmiConstraint("P_pos", _pos("P"), "P > 0")]
    cons += [LmiConstraint(f"vertex_{i}", _lyap_builder(f"A{i}", "P"),
                           f"-(A{i}'P + PA{i} + 2αP) > 0") for i in range(len(verts))]
    Pv = None if P.value is None else 0.5 * (P.value + P.value.T)
    return make_certificate(kind="quadratic_stability", solver_status=status, solver=solver,
                            data=data, variables={"P": Pv}, constraints=cons,
                            value=alpha if Pv is not None else None, margin=margin,
                            info={"solve_s": t, "time_scale": s, "vertices": len(verts)})


def _Ltheta(data, var, xp, theta):
    A0, A1, a = data["A0"], data["A1"], data["alpha2"]
    P0, P1 = var["P0"], var["P1"]
    A = A0 + theta * A1
    P = P0 + theta * P1
    return xp.sym(A.T @ P) + a * P


def _dL(data, var, xp, theta):
    """dL/dθ at θ."""
    A0, A1, a = data["A0"], data["A1"], data["alpha2"]
    P0, P1 = var["P0"], var["P1"]
    A = A0 + theta * A1
    P = P0 + theta * P1
    return xp.sym(A1.T @ P) + xp.sym(A.T @ P1) + a * P1


def _pdl_builders():
    def p_lo(data, var, xp):
        return var["P0"] + data["lo"] * var["P1"]

    def p_hi(data, var, xp):
        return var["P0"] + data["hi"] * var["P1"]

    def l_lo(data, var, xp):
        return -_Ltheta(data, var, xp, data["lo"])

    def l_hi(data, var, xp):
        return -_Ltheta(data, var, xp, data["hi"])

    def b_mid(data, var, xp):
        h = data["hi"] - data["lo"]
        return -(_Ltheta(data, var, xp, data["lo"]) + (h / 2) * _dL(data, var, xp, data["lo"]))

    return (LmiConstraint("P_lo", p_lo, "P(lo) > 0"),
            LmiConstraint("P_hi", p_hi, "P(hi) > 0"),
            LmiConstraint("L_lo", l_lo, "-L(lo) > 0"),
            LmiConstraint("L_hi", l_hi, "-L(hi) > 0"),
            LmiConstraint("bernstein_mid", b_mid, "-(L(lo) + (h/2) L'(lo)) > 0"))


def parameter_dependent_stability(A0, A1, interval, *, decay_rate: float = 0.0,
                                  method: str = "multiconvex", solver_options=None,
                                  margin: float = DEFAULT_MARGIN) -> Certificate:
    """Robust stability of ``A(θ) = A0 + θ A1`` on an interval, affine ``P(θ) = P0 + θ P1``.

    Parameters
    ----------
    A0, A1 : array_like
        Square matrices of one size.
    interval : tuple of float
        ``(lo, hi)`` with ``lo < hi`` (finite).
    decay_rate : float
        ``α >= 0``.
    method : {"multiconvex", "bernstein"}
        Conditions imposed in the SDP (see the module docstring).  The certificate always
        re-checks the Bernstein form, which the multiconvex conditions imply.
    solver_options : dict, optional
    margin : float

    Returns
    -------
    Certificate
        ``kind="parameter_dependent_stability"``, variables ``P0, P1``.  Certified ⇒
        ``A(θ)`` is Hurwitz with decay rate α for every θ in ``[lo, hi]`` (frozen θ).
    """
    A0 = _check_square(A0, "A0")
    A1 = _check_square(A1, "A1")
    if A0.shape != A1.shape:
        raise ValueError(f"`A0` and `A1` must have the same shape, got {A0.shape}, {A1.shape}")
    try:
        lo, hi = (float(v) for v in interval)
    except (TypeError, ValueError):
        raise TypeError("`interval` must be a pair (lo, hi) of floats") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
        raise ValueError(f"`interval` must satisfy lo < hi (finite), got {interval}")
    if method not in ("multiconvex", "bernstein"):
        raise ValueError(f"`method` must be 'multiconvex' or 'bernstein', got {method!r}")
    alpha = _check_rate(decay_rate)
    n = A0.shape[0]
    s = _normalise([A0 + lo * A1, A0 + hi * A1])
    P0 = cp.Variable((n, n), symmetric=True)
    P1 = cp.Variable((n, n), symmetric=True)
    A0s, A1s = A0 * s, A1 * s

    def L(th):
        A = A0s + th * A1s
        P = P0 + th * P1
        M = A.T @ P + P @ A + 2 * alpha * s * P
        return 0.5 * (M + M.T)

    I = np.eye(n)
    cons = [P0 + lo * P1 >> I, P0 + hi * P1 >> I, L(lo) << -I, L(hi) << -I]
    if method == "multiconvex":
        C2 = A1s.T @ P1 + P1 @ A1s
        cons.append(0.5 * (C2 + C2.T) >> 0)
    else:
        h = hi - lo
        dL = A1s.T @ (P0 + lo * P1) + (P0 + lo * P1) @ A1s + (A0s + lo * A1s).T @ P1 + \
            P1 @ (A0s + lo * A1s) + 2 * alpha * s * P1
        B1 = L(lo) + (h / 2) * 0.5 * (dL + dL.T)
        cons.append(B1 << -I)
    prob = cp.Problem(cp.Minimize(cp.trace(P0 + lo * P1) + cp.trace(P0 + hi * P1)), cons)
    status, t, solver = _solve(prob, solver_options)
    data = {"A0": A0, "A1": A1, "lo": lo, "hi": hi, "alpha2": 2 * alpha}
    if P0.value is None or P1.value is None:
        var = {"P0": None, "P1": None}
    else:
        var = {"P0": 0.5 * (P0.value + P0.value.T), "P1": 0.5 * (P1.value + P1.value.T)}
    info = {"solve_s": t, "time_scale": s, "method": method}
    if var["P1"] is not None:
        C2v = A1.T @ var["P1"] + var["P1"] @ A1
        info["multiconvexity_min_eig"] = float(np.linalg.eigvalsh(0.5 * (C2v + C2v.T))[0])
    return make_certificate(kind="parameter_dependent_stability", solver_status=status,
                            solver=solver, data=data, variables=var,
                            constraints=_pdl_builders(),
                            value=alpha if var["P0"] is not None else None, margin=margin,
                            info=info)


# --------------------------------------------------------------------- two parameters, one rate
# A(θ, κ) = A0 + θ A1 + κ A2 on a box, P(θ, κ) = P0 + θ P1 + κ P2, κ possibly time-varying with
# |κ̇| <= rate (then Ṗ = κ̇ P2), θ constant.  On the unit box (θ̂, κ̂) the Lyapunov expression
# L = AᵀP + PA ± rate P2 is a polynomial of degree 2 in each variable; its tensor Bernstein
# coefficients B_ij (i, j = 0, 1, 2) are linear in the P's, and L = Σ b_i(θ̂) b_j(κ̂) B_ij with
# nonnegative weights, so -B_ij > 0 for all i, j (strict, exactly checkable) proves L < 0 on the
# whole box.  It is implied by the usual vertex + multiconvexity conditions (Gahinet, Apkarian &
# Chilali, IEEE TAC 41(3), 1996) and is strictly feasible where they are degenerate: for the
# rank-one parameter matrices of a lag / configuration parameter, A_iᵀP_i + P_iA_i >= 0 forces a
# singular matrix and interior-point solvers stall on it.

_M_BERN = ((1, 0, 0), (1, 0.5, 0), (1, 1, 1))   # monomial -> Bernstein, degree 2 on [0, 1]


def _box_poly(data, var, xp, sign):
    """Monomial coefficients a[k][l] (θ̂^k κ̂^l) of L(θ̂, κ̂) = AᵀP + PA + sign·rate·Q2."""
    A0, A1, A2 = data["A0"], data["A1"], data["A2"]
    Q0, Q1, Q2 = var["P0"], var["P1"], var["P2"]
    sym = xp.sym
    a = [[None] * 3 for _ in range(3)]
    rate = data["rate"]
    a[0][0] = sym(A0.T @ Q0) + (Q2 * rate if sign > 0 else Q2 * (-rate))
    a[1][0] = sym(A1.T @ Q0) + sym(A0.T @ Q1)
    a[0][1] = sym(A2.T @ Q0) + sym(A0.T @ Q2)
    a[2][0] = sym(A1.T @ Q1)
    a[0][2] = sym(A2.T @ Q2)
    a[1][1] = sym(A1.T @ Q2) + sym(A2.T @ Q1)
    return a


def _bern_builder(i, j, sign):
    def build(data, var, xp):
        a = _box_poly(data, var, xp, sign)
        n = data["A0"].shape[0]
        acc = xp.zeros(n, n)
        for k in range(3):
            for m in range(3):
                w = _M_BERN[i][k] * _M_BERN[j][m]
                if w == 0 or a[k][m] is None:
                    continue
                if w == 1:
                    acc = acc + a[k][m]
                elif w == 0.5:
                    acc = acc + a[k][m] / 2
                else:                     # 0.25
                    acc = acc + a[k][m] / 4
        return -acc
    return build


def _pvert_builder(t, k):
    def build(data, var, xp):
        P = var["P0"]
        if t:
            P = P + var["P1"]
        if k:
            P = P + var["P2"]
        return P
    return build


def _box_builders(with_rate):
    cons = [LmiConstraint(f"P_{t}{k}", _pvert_builder(t, k), f"P at vertex ({t}, {k}) > 0")
            for t in (0, 1) for k in (0, 1)]
    for sign in ((1, -1) if with_rate else (1,)):
        for i in range(3):
            for j in range(3):
                cons.append(LmiConstraint(f"B{i}{j}{'+' if sign > 0 else '-'}",
                                          _bern_builder(i, j, sign),
                                          f"-B_{i}{j}(L {'+' if sign > 0 else '-'} rate P2) > 0"))
    return tuple(cons)


def box_parameter_stability(A0, A1, A2, theta_interval, kappa_interval, *,
                            kappa_rate: float | None = None, solver_options=None,
                            margin: float = DEFAULT_MARGIN, p_bound: float = 1e8,
                            kappa_dependent: bool = True) -> Certificate:
    """Robust stability of ``A(θ, κ) = A0 + θ A1 + κ A2`` on a box, κ possibly time-varying.

    Parameters
    ----------
    A0, A1, A2 : array_like
        Square matrices of one size.
    theta_interval, kappa_interval : (float, float)
        Finite intervals, lo <= hi.  θ is constant in time (unknown); κ may vary in time.
    kappa_rate : float or None
        ``None``: κ constant (frozen; ``P2`` still free).  A number ``r >= 0``: κ(t) any C¹
        signal in the interval with ``|κ̇| <= r`` (units of κ per unit time of ``A``).
    solver_options : dict, optional
        ``{"solver": "SDPA", ...}`` selects cvxpy's SDPA interface (e.g. the GMP build from
        ``sdpa-multiprecision``, with ``mpfPrecision``); default Clarabel.
    margin : float
        Verification margin (see :class:`~lmi.certificate.Certificate`).
    p_bound : float
        ``P <= p_bound·I`` at the vertices in the normalised data (keeps the SDP bounded).
    kappa_dependent : bool
        False: ``P2 = 0``, a Lyapunov function P(θ) common to every κ (the rate term then
        vanishes, L is affine in κ and only the Bernstein coefficients at κ̂ = 0 and 1 are
        imposed: 2 + 6 + 2 LMI blocks and two matrix variables instead of 4 + 18 + 4 and
        three). A smaller SDP, more conservative; the certificate (with ``P2 = 0``) is
        checked against the same full set of LMIs, and then also holds for any time
        variation of κ in its interval.

    Returns
    -------
    Certificate
        ``kind="box_parameter_stability"``, variables ``P0, P1, P2`` for the *normalised*
        problem stored in ``data`` (unit box, time scaled by ``info["time_scale"]``).
        Certified ⇒ for every constant θ in the interval and every admissible κ(t),
        ``V = xᵀP(θ, κ)x`` decreases strictly: the linear time-varying system is exponentially
        stable.  The 4 + 9 (or 18) strict LMIs are re-checkable in exact arithmetic.
    """
    A0 = _check_square(A0, "A0")
    A1 = _check_square(A1, "A1")
    A2 = _check_square(A2, "A2")
    if not (A0.shape == A1.shape == A2.shape):
        raise ValueError(f"`A0`, `A1`, `A2` must have one shape, got {A0.shape}, {A1.shape}, "
                         f"{A2.shape}")
    ivs = []
    for name, iv in (("theta_interval", theta_interval), ("kappa_interval", kappa_interval)):
        try:
            lo, hi = (float(v) for v in iv)
        except (TypeError, ValueError):
            raise TypeError(f"`{name}` must be a pair (lo, hi) of floats") from None
        if not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
            raise ValueError(f"`{name}` must satisfy lo <= hi (finite), got {iv}")
        ivs.append((lo, hi))
    (tl, th), (kl, kh) = ivs
    if kappa_rate is not None and not (np.isfinite(kappa_rate) and kappa_rate >= 0):
        raise ValueError(f"`kappa_rate` must be None or finite and >= 0, got {kappa_rate}")
    n = A0.shape[0]
    verts = [A0 + t * A1 + k * A2 for t in (tl, th) for k in (kl, kh)]
    # power-of-two time scale from the spectral radius (exact; the 2-norm of these
    # non-normal loops is orders of magnitude larger and would make the LMIs stiff)
    rad = max(float(np.max(np.abs(np.linalg.eigvals(V)))) for V in verts)
    s = 2.0 ** -int(np.round(np.log2(rad))) if rad > 0 else _normalise(verts)
    hk = kh - kl
    data = {"A0": (A0 + tl * A1 + kl * A2) * s, "A1": (th - tl) * A1 * s,
            "A2": hk * A2 * s,
            "rate": 0.0 if (kappa_rate is None or hk == 0) else
            # rounded up (sound): a certificate for a larger rate holds for every smaller one
            float(np.nextafter(float(kappa_rate) * s / hk * (1 + 1e-12), np.inf))}
    with_rate = data["rate"] > 0
    Q = [cp.Variable((n, n), symmetric=True) for _ in range(3 if kappa_dependent else 2)]
    var = dict(zip(("P0", "P1", "P2"), Q))
    if not kappa_dependent:
        var["P2"] = np.zeros((n, n))
    cons = []
    I = np.eye(n)

    class _CvxXp:            # the builders' algebra on cvxpy expressions
        @staticmethod
        def sym(M):
            return M + M.T

        @staticmethod
        def zeros(m, k):
            return np.zeros((m, k))

    slack = cp.Variable()
    # with P2 = 0 the κ̂ = 1/2 coefficients are the means of those at 0 and 1, the two rate
    # signs coincide and the vertices k = 0, 1 carry the same P: those LMIs are implied
    keep = (lambda name: True) if kappa_dependent else (
        lambda name: name[0] == "P" and name[-1] == "0"
        or name[0] == "B" and name[2] in "02" and name[-1] == "+")
    for c in _box_builders(with_rate):
        if not keep(c.name):
            continue
        F = c.builder(data, var, _CvxXp)
        cons.append(0.5 * (F + F.T) >> slack * I if c.name.startswith("B") else F >> I)
    cons += [_pvert_builder(t, k)(data, var, None) << p_bound * I for t in (0, 1)
             for k in ((0, 1) if kappa_dependent else (0,))]
    cons.append(slack <= 1)
    # the largest strictness the bounded P allows: well centred, and > 0 iff certifiable here
    prob = cp.Problem(cp.Maximize(slack), cons)
    status, wall, solver = _solve(prob, solver_options)
    if any(v.value is None for v in Q):
        vals = {"P0": None, "P1": None, "P2": None}
    else:
        vals = {k: 0.5 * (v.value + v.value.T) for k, v in zip(("P0", "P1", "P2"), Q)}
        if not kappa_dependent:
            vals["P2"] = np.zeros((n, n))
    info = {"solve_s": wall, "time_scale": s, "theta_interval": (tl, th),
            "slack": None if slack.value is None else float(slack.value),
            "kappa_interval": (kl, kh), "kappa_rate": kappa_rate,
            "kappa_dependent": bool(kappa_dependent)}
    return make_certificate(kind="box_parameter_stability", solver_status=status, solver=solver,
                            data=data, variables=vals, constraints=_box_builders(with_rate),
                            value=0.0 if vals["P0"] is not None else None, margin=margin,
                            info=info)


def _exact_box_data(E0, E1, E2, cert):
    """The normalised data of ``cert`` recomputed exactly from exact matrices E0, E1, E2."""
    from fractions import Fraction

    sc = Fraction(cert.info["time_scale"])
    tl, th = (Fraction(x) for x in cert.info["theta_interval"])
    kl, kh = (Fraction(x) for x in cert.info["kappa_interval"])
    return {"A0": (E0 + E1 * tl + E2 * kl) * sc, "A1": E1 * ((th - tl) * sc),
            "A2": E2 * ((kh - kl) * sc), "rate": float(cert.data["rate"])}


def _exact_similar(mats, M):
    """M A M⁻¹ for each A, exactly (object arrays of Fractions), and M, M⁻¹."""
    from .exact import fraction_array, rational_inverse

    Mf = np.asarray(M, dtype=object) if np.asarray(M).dtype == object else fraction_array(M)
    Mi = rational_inverse(Mf)
    if Mi is None:
        raise ValueError("`transform` must be invertible")
    Mi = np.array(Mi, dtype=object)
    out = []
    for A in mats:
        Ae = A if A.dtype == object else fraction_array(A)
        out.append(Mf.dot(Ae).dot(Mi))
    return out, Mf, Mi


def box_parameter_stability_refined(A0, A1, A2, theta_interval, kappa_interval, *,
                                    kappa_rate: float | None = None, transform=None,
                                    sdpa_options: dict | None = None,
                                    alternatives=(), common_kappa_first: bool = False,
                                    congruence_from_common: bool = False) -> Certificate:
    """:func:`box_parameter_stability` for multi-time-scale data, verified in exact arithmetic.

    Loops whose modes span many decades (10⁻⁶ … 10⁶ rad/s) need Lyapunov matrices with
    condition numbers of 10¹²–10¹⁴, beyond what a double-precision interior-point solver
    resolves and beyond what a double-precision P can carry. The route:

    1. the data (optionally after an exact similarity ``transform``) are tried with
       Clarabel;
    2. otherwise the SDP is solved by SDPA in multiprecision (``sdpa-multiprecision``, GMP;
       only the *preconditioner* needs it) with a large bound on P, giving P̂;
    3. the congruence y = R x with P̂_mid = RᵀR (R rounded to a rational matrix) is applied
       *exactly* — M A M⁻¹ in rational arithmetic — so that P ≈ I solves the new problem,
       which is solved again (Clarabel, then SDPA);
    4. a candidate counts only if every strict LMI holds in exact rational arithmetic for the
       exactly transformed data (``Certificate.verify(exact=True)``).

    Parameters
    ----------
    A0, A1, A2, theta_interval, kappa_interval, kappa_rate
        As :func:`box_parameter_stability`.
    transform : array_like, optional
        Invertible matrix T (floats, exact as rationals); the problem is posed for T A T⁻¹.
    sdpa_options : dict, optional
        Options for cvxpy's SDPA interface (default: 80-bit GMP precision); ``{}`` disables
        step 2 when SDPA is not installed.
    alternatives : sequence of (str, array_like)
        Further invertible similarities ``(label, H)``, each tried with Clarabel between
        step 1 and step 2 on H A H⁻¹ (formed exactly from the original data; route
        ``label + "+clarabel"``). They only change the cost: a singular or non-finite H is
        skipped, and a result counts only after the same exact check.
    common_kappa_first : bool
        Before step 2, solve the smaller SDP with P independent of κ
        (``box_parameter_stability(kappa_dependent=False)``, SDPA in multiprecision; route
        ``common_kappa+sdpa_gmp``); a certificate from it is checked against the full set of
        LMIs like any other.
    congruence_from_common : bool
        With ``common_kappa_first``: steps 3-4 from that smaller SDP's P̂ (the full
        κ-dependent problem re-solved in the congruence y = R x, P̂_mid = RᵀR; routes
        ``common_kappa+congruence+clarabel`` / ``…+sdpa_gmp``). When that re-solve returned a
        solution (a measured strictness), step 2 and its congruence are skipped: they would
        search the same affine P(θ, κ) family, only in other coordinates (recorded as a
        ``skipped`` attempt); otherwise they run as before. Cost only: whatever certifies is
        checked exactly like any other candidate.

    Returns
    -------
    Certificate
        ``data`` hold the exact (object-array) normalised matrices of the similar system
        M A M⁻¹; ``info["transform"]`` is M (exact), ``info["route"]`` says which step
        certified, ``info["attempts"]`` lists every solve. Certified ⇒ the original system
        A(θ, κ) is exponentially stable for every constant θ in the interval and every C¹
        κ(t) in its interval with |κ̇| ≤ ``kappa_rate``.
    """
    import dataclasses

    mats = [np.asarray(_check_square(X, nm), dtype=float) for X, nm in
            ((A0, "A0"), (A1, "A1"), (A2, "A2"))]
    n = mats[0].shape[0]
    T = np.eye(n) if transform is None else np.asarray(transform, dtype=float)
    if T.shape != (n, n) or not np.all(np.isfinite(T)):
        raise ValueError(f"`transform` must be a finite ({n}, {n}) matrix")
    exact, M, _ = _exact_similar(mats, T)
    attempts = []

    def attempt(ex, Mcur, label, opts, p_bound=1e8, kappa_dependent=True):
        flo = [np.array(E, dtype=float) for E in ex]
        c = box_parameter_stability(*flo, theta_interval, kappa_interval, kappa_rate=kappa_rate,
                                    solver_options=opts, p_bound=p_bound,
                                    kappa_dependent=kappa_dependent)
        rec = {"step": label, "status": c.status, "solver_status": str(c.solver_status),
               "slack": c.info.get("slack"), "solve_s": c.info.get("solve_s")}
        out = None
        if c.variables.get("P0") is not None and (c.info.get("slack") or -1) > 0:
            ce = dataclasses.replace(c, data=_exact_box_data(*ex, c))
            try:
                v = ce.verify(exact=True)
            except ValueError as err:           # too large for the exact check
                v, rec["exact_error"] = None, str(err)
            rec["exact_verified"] = bool(v) if v is not None else None
            if v:
                info = dict(c.info, transform=Mcur, route=label, attempts=attempts,
                            exact_verified=True)
                out = dataclasses.replace(ce, status="certified", info=info,
                                          message="certified: every strict LMI holds in exact "
                                                  "arithmetic for the exactly similar system")
        attempts.append(rec)
        return c, out

    c0, ok = attempt(exact, M, "clarabel", None)
    if ok is not None:
        return ok
    for label, H in alternatives:
        H = np.asarray(H, dtype=float)
        if H.shape != (n, n) or not np.all(np.isfinite(H)):
            continue
        try:
            exH, MH, _ = _exact_similar(mats, H)
        except ValueError:                       # singular: skip it
            continue
        _, ok = attempt(exH, MH, f"{label}+clarabel", None)
        if ok is not None:
            return ok
    sd = {"solver": "SDPA", "mpfPrecision": 80, "lambdaStar": 1e16, "print": "no",
          "epsilonStar": 1e-6, "epsilonDash": 1e-6}
    if sdpa_options is not None:
        if not sdpa_options:
            sd = None
        else:
            sd.update(sdpa_options)
    if sd is not None:
        try:
            import sdpap  # noqa: F401 - availability probe (sdpa-multiprecision)
        except ImportError:
            attempts.append({"step": "sdpa_gmp", "status": "unavailable"})
            sd = None
    best = c0
    full = True

    def congruence(ch, prefix):
        """Steps 3-4 from the solution of ``ch``: (best, certificate or None)."""
        Q = ch.variables
        if Q.get("P0") is None:
            return None, None
        Pm = np.asarray(Q["P0"]) + 0.5 * np.asarray(Q["P1"]) + 0.5 * np.asarray(Q["P2"])
        w, V = np.linalg.eigh(0.5 * (Pm + Pm.T))
        if not w[0] > 0:
            return None, None
        R = np.diag(np.sqrt(w)) @ V.T               # P̂_mid = RᵀR, y = R x
        ex2, MR, _ = _exact_similar(exact, R)
        M2 = MR.dot(M)
        _, ok = attempt(ex2, M2, prefix + "congruence+clarabel", None)
        if ok is not None:
            return None, ok
        c2, ok = attempt(ex2, M2, prefix + "congruence+sdpa_gmp", dict(sd, lambdaStar=1e10))
        return (c2 if c2.variables.get("P0") is not None else None), ok

    if sd is not None and common_kappa_first:
        # the smaller SDP first (P independent of κ: 10 LMI blocks, two matrix variables)
        cc, ok = attempt(exact, M, "common_kappa+sdpa_gmp", sd, p_bound=1e14,
                         kappa_dependent=False)
        if ok is not None:
            return ok
        if congruence_from_common:
            b, ok = congruence(cc, "common_kappa+")
            if ok is not None:
                return ok
            if b is not None:
                # the κ-dependent family was searched (steps 3-4) in the coordinates of the
                # common-κ P̂; the full solve would only supply another preconditioner
                best = b
                attempts.append({"step": "sdpa_gmp", "status": "skipped",
                                 "reason": "the affine P(theta, kappa) family was solved in "
                                           "the congruence of the common-kappa solution"})
                full = False
    if sd is not None and full:
        ch, ok = attempt(exact, M, "sdpa_gmp", sd, p_bound=1e14)
        if ok is not None:
            return ok
        b, ok = congruence(ch, "")
        if ok is not None:
            return ok
        best = b if b is not None else best
    status = best.status if best.status != "certified" else "not_certified"
    return dataclasses.replace(best, status=status,
                               info=dict(best.info, attempts=attempts, route=None,
                                         exact_verified=False),
                               message="not certified: " + "; ".join(
                                   f"{a['step']}={a['status']}" +
                                   (f" (slack {a['slack']:.3g})" if a.get("slack") is not None
                                    else "") for a in attempts))
