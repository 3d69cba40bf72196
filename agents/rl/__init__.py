"""RL baselines: Stable-Baselines3 PPO and SAC on each env's quasi-static reaching task, and
their comparison with a learned-IK FNN at the same number of robot interactions (README.md)."""

from .ik import InverseFNN, collect
from .tasks import TASKS, RLTask, make_env, make_targets
from .train import evaluate, load, train

__all__ = ["TASKS", "InverseFNN", "RLTask", "collect", "evaluate", "load", "make_env",
           "make_targets", "train"]
