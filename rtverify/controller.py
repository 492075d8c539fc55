"""SISO LTI force controllers acting on the normal force error (paper Sec. 3, eq. 10).

:class:`ForceController` is the one controller type of the package; :func:`as_force_controller`
coerces whatever a user brings — a python-control ``StateSpace`` or ``TransferFunction``, an
``(A, B, C, D)`` tuple, a design result — at the edge, with a clear error for a MIMO, improper
or discrete-time system.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass

import numpy as np

from rtverify._validate import check_positive

__all__ = ["ForceController", "pd_controller", "as_force_controller", "ControllerLike"]


@dataclass(frozen=True)
class ForceController:
    """Per-axis (SISO) force controller v = K(s) e_F, in state-space form.

        ż = A z + B e_F,    v = C z + D e_F + D_dot ė_F

    ``D_dot`` is non-zero only for the ideal PD (δ = ∞), whose derivative is taken from the
    exact time derivative of the measured force error; every proper controller has D_dot = 0.

    Parameters
    ----------
    A : array_like, shape (n, n)
        Controller dynamics (1/s). n may be 0.
    B : array_like, shape (n, 1) or (n,)
    C : array_like, shape (1, n) or (n,)
    D : float
        Feedthrough (1/s² per N of error, in the units of the design loop ë = −v).
    D_dot : float
        Gain on ė_F (1/s per N/s), default 0.
    name : str
        Label (e.g. ``"pd"``, ``"hinf"``).

    Notes
    -----
    The error enters as e_F (N); v is an acceleration-like signal (N/s²) that the hybrid
    scheme scales by −K_e⁻¹ in the normal direction. Per the paper the same controller runs
    on both task axes, but only the normal one is used, so the reported paper *dimension*
    is 2 × the order here.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: float = 0.0
    D_dot: float = 0.0
    name: str = "lti"

    def __post_init__(self) -> None:
        A = np.atleast_2d(np.asarray(self.A, dtype=float)) if np.size(self.A) else np.zeros((0, 0))
        n = A.shape[0]
        if A.shape != (n, n):
            raise ValueError(f"`A` must be square, got shape {A.shape}")
        B = np.asarray(self.B, dtype=float).reshape(-1)
        C = np.asarray(self.C, dtype=float).reshape(-1)
        if B.shape != (n,):
            raise ValueError(f"`B` must have {n} entries (one input), got shape {np.shape(self.B)}")
        if C.shape != (n,):
            raise ValueError(f"`C` must have {n} entries (one output), got shape {np.shape(self.C)}")
        D = float(np.asarray(self.D, dtype=float).reshape(-1)[0]) if np.size(self.D) == 1 else None
        if D is None:
            raise ValueError(f"`D` must be a scalar (SISO controller), got shape {np.shape(self.D)}")
        for name, arr in (("A", A), ("B", B), ("C", C), ("D", D), ("D_dot", self.D_dot)):
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"`{name}` must contain only finite values")
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "B", B)
        object.__setattr__(self, "C", C)
        object.__setattr__(self, "D", D)
        object.__setattr__(self, "D_dot", float(self.D_dot))

    @property
    def order(self) -> int:
        """Number of controller states per axis."""
        return self.A.shape[0]

    @classmethod
    def from_statespace(cls, sys, name: str = "lti") -> "ForceController":
        """Wrap a SISO ``control.StateSpace`` (input e_F in N, output v)."""
        try:
            A, B, C, D = (np.asarray(sys.A), np.asarray(sys.B), np.asarray(sys.C), np.asarray(sys.D))
        except AttributeError as exc:
            raise TypeError("`sys` must be a control.StateSpace (with A, B, C, D)") from exc
        if B.ndim == 2 and B.shape[1] != 1 or C.ndim == 2 and C.shape[0] != 1:
            raise ValueError("`sys` must be SISO (one input e_F, one output v)")
        if getattr(sys, "dt", 0) not in (0, None):
            raise ValueError("`sys` must be a continuous-time system (dt = 0)")
        return cls(A=A, B=B, C=C, D=D.reshape(-1)[0] if D.size else 0.0, name=name)

    def to_statespace(self, *, name: str | None = None) -> "control.StateSpace":  # noqa: F821
        """The controller as a ``control.StateSpace`` with input ``e_F`` and output ``v``.

        Raises
        ------
        ValueError
            For the ideal PD (``D_dot != 0``), which is improper and has no state-space form.
        """
        if self.D_dot != 0:
            raise ValueError("the ideal PD (D_dot != 0, delta = inf) is improper and has no "
                             "state-space realisation; use a finite `delta_rad_s`")
        import control

        n = self.order
        return control.ss(self.A, self.B.reshape(n, 1), self.C.reshape(1, n),
                          [[self.D]], inputs=["e_F"], outputs=["v"],
                          states=[f"z{i}" for i in range(n)], name=name or self.name)

    def frequency_response(self, omega_rad_s) -> np.ndarray:
        """K(jω) as a complex array (ideal derivative term included)."""
        w = np.atleast_1d(np.asarray(omega_rad_s, float))
        s = 1j * w
        out = self.D + self.D_dot * s
        if self.order:
            I = np.eye(self.order)
            out = out + np.array([self.C @ np.linalg.solve(si * I - self.A, self.B) for si in s])
        return out


def pd_controller(omega0_rad_s: float, delta_rad_s: float = math.inf) -> ForceController:
    """PD force controller k_p + k_d δ s/(s + δ) with k_p = ω0², k_d = 2 ω0 (paper eq. 10).

    Parameters
    ----------
    omega0_rad_s : float
        Design frequency ω0 (rad/s), > 0.
    delta_rad_s : float
        Pole δ of the tame differentiator (rad/s), > 0; ``math.inf`` gives the ideal PD
        k_p + k_d s (derivative of the exact force-error rate).

    Returns
    -------
    ForceController
        Order 1 (tame, realised as ż = −δ z + δ e, v = (k_p + k_d δ) e − k_d δ z) or 0 (ideal).
    """
    w0 = check_positive("omega0_rad_s", omega0_rad_s)
    delta = check_positive("delta_rad_s", delta_rad_s, allow_inf=True)
    kp, kd = w0**2, 2.0 * w0
    if math.isinf(delta):
        return ForceController(A=np.zeros((0, 0)), B=np.zeros(0), C=np.zeros(0), D=kp,
                               D_dot=kd, name="pd")
    return ForceController(A=[[-delta]], B=[delta], C=[-kd * delta], D=kp + kd * delta, name="pd")


#: What the public functions accept as a controller (coerced by :func:`as_force_controller`).
ControllerLike = "ForceController | control.StateSpace | control.TransferFunction | (A, B, C, D)"


def as_force_controller(controller, *, name: str | None = None) -> ForceController:
    """Coerce a controller given in any supported form to a :class:`ForceController`.

    Parameters
    ----------
    controller : ForceController, control.StateSpace, control.TransferFunction, tuple or result
        A SISO, proper, continuous-time LTI controller ``v = K(s) e_F`` (input: normal force
        error in N; output in N/s², the units of the design loop): a ``ForceController``; a
        python-control ``StateSpace`` or ``TransferFunction``; a tuple ``(A, B, C, D)``; or an
        object with a ``force_controller`` attribute (a design result).
    name : str, optional
        Label of the returned controller (default: the system's name, or ``"lti"``).

    Returns
    -------
    ForceController

    Raises
    ------
    TypeError
        If ``controller`` is none of the supported forms.
    ValueError
        If the system is MIMO, improper or discrete-time.
    """
    if isinstance(controller, ForceController):
        return controller if name is None else ForceController(
            controller.A, controller.B, controller.C, controller.D, controller.D_dot, name)
    fc = getattr(controller, "force_controller", None)
    if isinstance(fc, ForceController):
        return as_force_controller(fc, name=name)
    # python-control is imported only where it is used: a python-control object can only
    # exist once the package has been imported, so look it up instead of importing it
    control = sys.modules.get("control")
    if control is not None and isinstance(controller, control.TransferFunction):
        _check_siso_ct(controller)
        num = np.trim_zeros(np.atleast_1d(np.asarray(controller.num[0][0], float)), "f")
        den = np.trim_zeros(np.atleast_1d(np.asarray(controller.den[0][0], float)), "f")
        if num.size > den.size:
            raise ValueError(f"`controller` must be proper (numerator degree {num.size - 1} > "
                             f"denominator degree {den.size - 1})")
        label = name or _sys_name(controller)
        return ForceController.from_statespace(control.ss(controller), name=label)
    if control is not None and isinstance(controller, control.StateSpace):
        _check_siso_ct(controller)
        return ForceController.from_statespace(controller, name=name or _sys_name(controller))
    if isinstance(controller, (tuple, list)) and len(controller) == 4:
        A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float)) if np.size(m) else
                      np.zeros((0, 0)) for m in controller)
        if np.size(D) != 1:
            raise ValueError(f"`controller` must be SISO: D has shape {np.shape(controller[3])}")
        n = A.shape[0] if A.size else 0
        return ForceController(A=A if n else np.zeros((0, 0)), B=np.reshape(B, -1)[:n],
                               C=np.reshape(C, -1)[:n], D=float(np.reshape(D, -1)[0]),
                               name=name or "lti")
    raise TypeError("`controller` must be a ForceController, a control.StateSpace or "
                    "TransferFunction, an (A, B, C, D) tuple or a design result "
                    f"(DesignResult), got {type(controller).__name__}")


def _check_siso_ct(lti) -> None:
    import control

    if lti.ninputs != 1 or lti.noutputs != 1:
        raise ValueError(f"`controller` must be SISO (input e_F, output v), got "
                         f"{lti.ninputs} inputs and {lti.noutputs} outputs")
    if not control.isctime(lti, strict=False) or (lti.dt not in (0, None)):
        raise ValueError(f"`controller` must be continuous-time (dt = 0), got dt = {lti.dt!r}")


def _sys_name(sys) -> str:
    nm = getattr(sys, "name", None)
    return "lti" if not nm or str(nm).startswith("sys[") else str(nm)
