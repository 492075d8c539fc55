"""The hybrid force/position closed loop of SPEC §3 around the evaluation model.

Public API
----------
ForceController
    SISO LTI force controller (A, B, C, D [, D_dot]) on the normal force error.
pd_controller
    PD with the tame differentiator, k_p = ω0², k_d = 2 ω0, pole δ.
loop_signals, LoopSignals
    Errors and the commanded torque τ = τ0 + b v of the hybrid scheme for a batch.
"""

from rtverify.closedloop._controller import ForceController, pd_controller
from rtverify.closedloop._hybrid import LoopSignals, loop_signals

__all__ = ["ForceController", "pd_controller", "LoopSignals", "loop_signals"]
