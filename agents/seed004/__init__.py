"""Seed 004 agents (FiberSPA-v0): the sixth-order characterisation fits u_i = f_i(q_i) used
as feedforward, and the adaptive gain-scheduled PID of eqs. (17)-(20) in actuator space."""

from .control import AdaptivePID, config_to_q, square_trajectory, track, wrap_deg
from .poly import CharacterisationFit, single_chamber_samples

__all__ = ["CharacterisationFit", "single_chamber_samples", "AdaptivePID", "square_trajectory",
           "track", "wrap_deg", "config_to_q"]
