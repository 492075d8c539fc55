"""The hybrid force/position closed loop around the evaluation model (paper Sec. 3).

Public API
----------
loop_signals, LoopSignals
    Errors and the commanded torque τ = τ0 + b v of the hybrid scheme for a batch.
ForceController, pd_controller
    Re-exported from :mod:`rtverify.controller` (the controller layer below this one).
"""

from rtverify.closedloop._hybrid import LoopSignals, loop_signals
from rtverify.controller import ForceController, pd_controller

__all__ = ["ForceController", "pd_controller", "LoopSignals", "loop_signals"]
