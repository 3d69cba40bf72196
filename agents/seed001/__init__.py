"""Seed 001 agents (PAUL, PaulSegment-v0): the FFNN Reference Generator (tip -> inflation
times), the FFNN State Estimator (cord voltages -> inflation times) and the P controller on
inflation times that closes the loop through them."""

from .control import PaulController, ReachResult, reachable_targets
from .nets import InflationFFNN, ReferenceGenerator, StateEstimator, inflation_rows

__all__ = ["ReferenceGenerator", "StateEstimator", "InflationFFNN", "PaulController",
           "ReachResult", "reachable_targets", "inflation_rows"]
