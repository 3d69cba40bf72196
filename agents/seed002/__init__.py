"""Seed 002 (Liu et al., learning-based kinematic control of the deployable scissor manipulator):
``LearnedKinematics`` (GRU + Conv1D, LSTM + Conv1D, MLP; forward and inverse; load feature),
rig helpers in ``rig`` (data collection, trajectories, tracking), the benchmark in ``bench``."""

from .model import ARCHS, DIRECTIONS, LearnedKinematics, log_arrays
from .rig import (EFFECTS, analytic_pwm, collect, guided_coverage, paper_accuracy,
                  track, trajectory)

__all__ = ["LearnedKinematics", "log_arrays", "ARCHS", "DIRECTIONS", "EFFECTS", "collect",
           "track", "trajectory", "analytic_pwm", "paper_accuracy", "guided_coverage"]
