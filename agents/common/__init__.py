"""Shared machinery of the agents: datasets from logs, the estimator base, training, metrics."""

from .base import BaseEstimator, NotFittedError, clone, load, module_weights, seeded
from .data import (Settled, make_windows, path_windows, settle, split_groups, state_features,
                   step_features, u_features)
from .estimator import WindowRegressor
from .metrics import euclidean, paired_t, rmse, rmse_ci
from .training import progress_bar, train_regressor

__all__ = ["BaseEstimator", "NotFittedError", "clone", "load", "module_weights", "seeded",
           "Settled", "make_windows", "path_windows", "settle", "split_groups", "state_features",
           "step_features", "u_features", "WindowRegressor", "euclidean", "paired_t", "rmse",
           "rmse_ci", "progress_bar", "train_regressor"]
