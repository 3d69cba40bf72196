"""Sweeps at scale on Ray: the seed-000 hyperparameter grid (Ray Tune) and parallel dataset
synthesis (Ray tasks), on a local Ray instance or an existing cluster (``--address``), one code
path for both. ``python -m softenvs.agents.sweeps seed000-grid|datasets ...``; see README.md."""

from .data import DataSpec, Prepared, heldout_rmse, prepare, synth_log
from .grid import GRIDS, LSTM_GRID, N_SEEDS, TRANSFORMER_GRID, SweepSettings, configs, run_sweep
from .runtime import ray_session

__all__ = ["DataSpec", "Prepared", "heldout_rmse", "prepare", "synth_log", "GRIDS", "LSTM_GRID",
           "TRANSFORMER_GRID", "N_SEEDS", "SweepSettings", "configs", "run_sweep", "ray_session"]
