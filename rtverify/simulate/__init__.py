"""Batched time integration of the hybrid closed loop and the RMS metrics of paper Sec. 5.

Public API
----------
Scenario, SimulationOptions, SimulationResult, simulate, initial_state
"""

from rtverify.simulate._simulate import (Scenario, SimulationOptions, SimulationResult,
                                         initial_state, simulate)

__all__ = ["Scenario", "SimulationOptions", "SimulationResult", "simulate", "initial_state"]
