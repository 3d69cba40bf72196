"""Seed 000 agents: sequence IK (LSTM/Transformer), crosstalk prediction, the RSCC pipeline,
the monolithic two-segment LSTM and the GP/FNN/geometric baselines."""

from .baselines import FNN, GaussianProcess, GeometricIK
from .cc import CCRedundantIK, Geometry
from .crosstalk import CrosstalkPredictor
from .ik import MonolithicLSTM, SequenceIK
from .rscc import RSCC, CCGeometric, split_logs

__all__ = ["SequenceIK", "MonolithicLSTM", "CrosstalkPredictor", "RSCC", "CCGeometric",
           "CCRedundantIK", "Geometry", "GaussianProcess", "FNN", "GeometricIK", "split_logs"]
