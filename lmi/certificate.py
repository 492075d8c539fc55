"""Certificates: frozen results of an LMI solve that can be re-checked without the solver.

A :class:`Certificate` stores the data matrices, the solver's variable values, and the list
of LMIs as *builders* — functions ``F(data, variables, xp)`` returning a symmetric matrix that
must be positive definite.  :meth:`Certificate.verify` re-evaluates every builder

* in float64 (``exact=False``): ``lambda_min(D F D) >= margin`` with ``D`` the diagonal
  power-of-two congruence that brings ``diag(F)`` to ``[1/2, 2)`` (an exact congruence, so
  the inertia is unchanged), and
* in exact rational arithmetic (``exact=True``): the data and variable values are converted
  to :class:`fractions.Fraction` (floats are dyadic rationals, so this is exact), ``F`` is
  rebuilt exactly, and ``F`` (or ``D F D - margin I`` for an explicit margin) is shown
  positive definite by fraction-free Gaussian elimination (Bareiss): all leading principal
  minors are positive (Sylvester).  The exact result decides.  By default it proves the
  strict inequality ``F > 0`` the theorems need: the float64 margin only absorbs rounding in
  evaluating ``F``, so every certificate that passes the float check passes the exact one
  unless that rounding exceeded the margin (then the float check was wrong, and the exact
  one says so).

Status values: ``"certified"`` (solver reported ``optimal`` *and* the float re-check passed),
``"not_certified"`` (values present but the re-check failed, or the solve was only
``optimal_inaccurate``), ``"infeasible"`` (the solver reported primal infeasibility),
``"solver_failed"`` (any other outcome, e.g. a ``None`` value).
"""

from __future__ import annotations

import types
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any, Callable, Mapping

import numpy as np

from .exact import fraction_array as _to_fraction_array
from .exact import is_positive_definite_exact

__all__ = [
    "Certificate",
    "LmiConstraint",
    "Verification",
    "STATUSES",
    "DEFAULT_MARGIN",
    "EXACT_MAX_SIZE",
    "make_certificate",
    "is_positive_definite_exact",
    "float_xp",
    "exact_xp",
]

#: The four statuses a result can carry.
STATUSES = ("certified", "not_certified", "solver_failed", "infeasible")
#: Default verification margin on ``lambda_min(D F D)`` (``diag(D F D)`` is in ``[1/2, 2)``).
DEFAULT_MARGIN = 1e-10
#: Largest LMI size for which ``verify(exact=True)`` is attempted.
EXACT_MAX_SIZE = 60

_INFEASIBLE = ("infeasible", "infeasible_inaccurate")


class _Xp:
    """Minimal array namespace so that one builder serves float64 and exact arithmetic."""

    def __init__(self, exact: bool):
        self.exact = exact

    def asarray(self, a):
        a = np.asarray(a)
        if not self.exact:
            return np.asarray(a, dtype=float)
        if a.dtype == object:
            return a
        return _to_fraction_array(a)

    def scalar(self, x):
        return Fraction(float(x)) if self.exact else float(x)

    def eye(self, n):
        if not self.exact:
            return np.eye(n)
        out = np.full((n, n), Fraction(0), dtype=object)
        for i in range(n):
            out[i, i] = Fraction(1)
        return out

    def zeros(self, m, n):
        if not self.exact:
            return np.zeros((m, n))
        return np.full((m, n), Fraction(0), dtype=object)

    @staticmethod
    def block(rows):
        return np.block(rows)

    @staticmethod
    def sym(M):
        """``M + M.T`` (the symmetric part times two), exactly symmetric."""
        return M + M.T


float_xp = _Xp(False)
exact_xp = _Xp(True)


@dataclass(frozen=True, eq=False)
class LmiConstraint:
    """One strict LMI ``F(data, variables) > 0`` (positive definite).

    Attributes
    ----------
    name : str
        Human-readable name (e.g. ``"bounded_real"``).
    builder : callable
        ``builder(data, variables, xp) -> F`` with ``xp`` one of :data:`float_xp`,
        :data:`exact_xp`; must be written with ``xp``'s helpers and integer constants only so
        that exact evaluation never falls back to floats.
    description : str
        The inequality in words, e.g. ``"-(A'P + PA ...) > 0"``.
    """

    name: str
    builder: Callable[[Mapping[str, Any], Mapping[str, Any], _Xp], np.ndarray]
    description: str = ""


@dataclass(frozen=True)
class Verification:
    """Outcome of :meth:`Certificate.verify`; truthy iff every LMI passed.

    Attributes
    ----------
    ok : bool
        All LMIs hold with the margin.
    exact : bool
        Whether exact rational arithmetic was used.
    margin : float
        Margin on ``lambda_min(D F D)``.
    min_eigenvalues : Mapping[str, float]
        Float64 ``lambda_min(D F D)`` for each LMI (also reported in exact mode).
    failed : tuple of str
        Names of LMIs that failed.
    message : str
        Summary.
    """

    ok: bool
    exact: bool
    margin: float
    min_eigenvalues: Mapping[str, float]
    failed: tuple
    message: str = ""

    def __bool__(self) -> bool:
        return bool(self.ok)


def _readonly(mapping):
    out = {}
    for k, v in mapping.items():
        if isinstance(v, np.ndarray):
            v = np.array(v, copy=True)
            v.setflags(write=False)
        out[k] = v
    return types.MappingProxyType(out)


def _pow2_scaling(F):
    """Exponents e_i so that D = diag(2**e_i) brings |diag(D F D)| into [1/2, 2)."""
    d = np.abs(np.diag(np.asarray(F, dtype=float)))
    e = np.zeros(d.shape, dtype=int)
    pos = d > 0
    e[pos] = -np.round(np.log2(d[pos]) / 2).astype(int)
    return e


def _apply_pow2(F, e, exact):
    if exact:
        out = F.copy()
        n = F.shape[0]
        for i in range(n):
            for j in range(n):
                s = int(e[i] + e[j])
                out[i, j] = F[i, j] * (Fraction(2) ** s)
        return out
    return np.ldexp(F, e[:, None] + e[None, :])


@dataclass(frozen=True, eq=False)
class Certificate:
    """A frozen, re-checkable LMI certificate.

    Attributes
    ----------
    kind : str
        What is certified (e.g. ``"hinf_norm"``, ``"hinf_synthesis"``, ``"lyapunov"``).
    status : str
        One of :data:`STATUSES`.
    value : float or None
        The certified bound (e.g. γ), or ``None``.
    margin : float
        Verification margin used for the status (see :meth:`verify`).
    solver_status : str or None
        The solver's raw status string (cvxpy's ``problem.status``).
    solver : str
        Solver name.
    data : Mapping[str, numpy.ndarray]
        Problem data (read-only arrays) the LMIs are built from.
    variables : Mapping[str, numpy.ndarray]
        Variable values returned by the solver (read-only arrays), possibly mapped back to
        the original coordinates.
    constraints : tuple of LmiConstraint
        The LMIs, each ``F(data, variables) > 0``.
    verification : Verification or None
        The float64 re-check done when the certificate was made (``None`` if no values).
    message : str
        Explanation of the status.
    info : Mapping[str, Any]
        Extra information (solve time, scaling, ...).
    """

    kind: str
    status: str
    value: float | None
    margin: float
    solver_status: str | None
    solver: str
    data: Mapping[str, Any]
    variables: Mapping[str, Any]
    constraints: tuple
    verification: Verification | None = None
    message: str = ""
    info: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        if self.status not in STATUSES:
            raise ValueError(f"`status` must be one of {STATUSES}, got {self.status!r}")

    @property
    def certified(self) -> bool:
        """``status == "certified"``."""
        return self.status == "certified"

    def replace_variables(self, **variables) -> "Certificate":
        """A copy with some variable values replaced, status left to be re-checked.

        The copy keeps this certificate's status; call :meth:`verify` on it.  Meant for tests
        and for what-if analysis (perturbing a certificate).
        """
        new = dict(self.variables)
        new.update(variables)
        return Certificate(self.kind, self.status, self.value, self.margin, self.solver_status,
                           self.solver, self.data, _readonly(new), self.constraints,
                           self.verification, self.message, self.info)

    def matrices(self, exact: bool = False) -> dict:
        """Evaluate every LMI matrix ``F`` (float64 or exact) by name."""
        xp = exact_xp if exact else float_xp
        data = {k: _conv(v, xp) for k, v in self.data.items()}
        var = {k: _conv(v, xp) for k, v in self.variables.items()}
        return {c.name: np.asarray(c.builder(data, var, xp)) for c in self.constraints}

    def verify(self, *, exact: bool = False, margin: float | None = None) -> Verification:
        """Re-check every LMI without the solver.

        Parameters
        ----------
        exact : bool
            If True, prove ``D F D - margin I > 0`` in exact rational arithmetic (only for
            LMIs of size up to :data:`EXACT_MAX_SIZE`; larger ones raise ``ValueError``);
            the exact result then decides, also where the float64 check failed (a badly
            conditioned but valid certificate).
        margin : float, optional
            Margin on ``lambda_min(D F D)``.  Default: the certificate's ``margin`` for the
            float64 check, and 0 for the exact one, which then proves the strict
            inequality ``F > 0`` itself — what the theorems need.  The float64 margin only
            absorbs rounding in evaluating ``F``, so the exact check accepts every
            certificate the float64 check accepts unless that rounding exceeded the margin
            (then the float64 check was wrong).  An explicit ``margin`` is imposed exactly.

        Returns
        -------
        Verification
            Truthy iff all LMIs passed.
        """
        explicit = margin is not None
        margin = self.margin if margin is None else float(margin)
        if not (np.isfinite(margin) and margin >= 0):
            raise ValueError(f"`margin` must be a finite non-negative float, got {margin}")
        if self.variables is None or any(v is None for v in self.variables.values()):
            return Verification(False, exact, margin, {}, ("<no values>",), "no variable values")
        try:
            Ff = self.matrices(exact=False)
        except (ValueError, FloatingPointError) as err:
            return Verification(False, exact, margin, {}, ("<evaluation>",), str(err))
        mins, failed = {}, []
        exps = {}
        for name, F in Ff.items():
            if not np.all(np.isfinite(F)):
                mins[name] = float("nan")
                failed.append(name)
                continue
            e = _pow2_scaling(F)
            exps[name] = e
            Fs = _apply_pow2(F, e, False)
            Fs = 0.5 * (Fs + Fs.T)
            try:
                lam = float(np.linalg.eigvalsh(Fs)[0]) if Fs.size else float("inf")
            except np.linalg.LinAlgError:
                lam = float("nan")
            mins[name] = lam
            if not lam >= margin:
                failed.append(name)
        if exact and all(name in exps for name in Ff):
            # the exact test decides: a float64 failure of a badly conditioned but valid
            # certificate (e.g. P with condition number 1e13) is overruled by the proof
            big = [n for n, F in Ff.items() if F.shape[0] > EXACT_MAX_SIZE]
            if big:
                raise ValueError(f"exact verification limited to size {EXACT_MAX_SIZE}; "
                                 f"LMIs {big} are larger")
            margin = margin if explicit else 0.0
            failed = []
            Fe = self.matrices(exact=True)
            m = Fraction(margin)
            for name, F in Fe.items():
                if m:
                    Fs = _apply_pow2(F, exps[name], True)
                    F = Fs - m * exact_xp.eye(Fs.shape[0])
                try:
                    ok, _ = is_positive_definite_exact(F)
                except ValueError:
                    ok = False
                if not ok:
                    failed.append(name)
        ok = not failed
        msg = ("all LMIs hold" if ok else f"failed: {', '.join(failed)}") + (
            f" (margin {margin:g}, {'exact' if exact else 'float64'})")
        return Verification(ok, exact, margin, types.MappingProxyType(mins), tuple(failed), msg)


def _conv(v, xp):
    if isinstance(v, np.ndarray):
        return xp.asarray(v)
    if isinstance(v, (int, float, np.floating, np.integer)):
        return xp.scalar(v)
    return v


def make_certificate(*, kind, solver_status, solver, data, variables, constraints, value,
                     margin=DEFAULT_MARGIN, info=None, message="") -> Certificate:
    """Build a :class:`Certificate` and decide its status by re-checking it.

    Parameters
    ----------
    kind : str
        What is certified.
    solver_status : str or None
        cvxpy status string.
    solver : str
        Solver name.
    data, variables : Mapping[str, Any]
        Problem data and variable values (``None`` values allowed: they mean "no solution").
    constraints : sequence of LmiConstraint
        The LMIs.
    value : float or None
        The bound being certified.
    margin : float
        Verification margin.
    info : Mapping, optional
        Extra information.
    message : str
        Extra text prepended to the status explanation.

    Returns
    -------
    Certificate
    """
    info = dict(info or {})
    variables = dict(variables)
    have_values = all(v is not None for v in variables.values()) and value is not None
    verification = None
    if solver_status in _INFEASIBLE:
        status = "infeasible"
        why = f"solver reported {solver_status}"
    elif not have_values:
        status = "solver_failed"
        why = f"solver status {solver_status!r} and no solution values"
    else:
        cert0 = Certificate(kind, "not_certified", value, margin, solver_status, solver,
                            _readonly(data), _readonly(variables), tuple(constraints))
        verification = cert0.verify()
        if solver_status != "optimal":
            status = "not_certified"
            why = (f"solver status {solver_status!r} is not 'optimal' (re-check "
                   f"{'passed' if verification.ok else 'failed'})")
        elif verification.ok:
            status = "certified"
            why = verification.message
        else:
            status = "not_certified"
            why = "re-check " + verification.message
    if message:
        why = f"{message}; {why}"
    return Certificate(kind, status, None if value is None else float(value), margin,
                       solver_status, solver, _readonly(data),
                       _readonly({k: v for k, v in variables.items()}), tuple(constraints),
                       verification, why, types.MappingProxyType(info))
