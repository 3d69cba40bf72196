"""What the benchmarks of ``python -m softenvs.agents.bench`` share: the run sizes (:class:`Config`,
every bench's ``bench(cfg, verbose)`` gets one), the progress line (:func:`note`) and
:func:`is_quick`. Imports nothing heavy."""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass


@dataclass
class Config:
    """Sizes of a run. n_*: commands per synthetic log; epochs_*: training epochs; n_p2p,
    n_traj: evaluation points; seed: data/model seed; hysteresis_bar: the hysteresis effect's
    play half-width (bar, per segment), None for its default (0.12 bar)."""

    n_train: int = 500
    n_two_seg: int | None = None  # simultaneous-actuation log; default 2 x n_train
    epochs_lstm: int = 1500
    epochs_transformer: int = 400
    epochs_fnn: int = 1500
    gp_restarts: int = 2
    n_p2p: int = 20
    n_traj: int = 50
    n_p2p_2seg: int = 50
    n_circle: int = 30
    latency_reps: int = 50
    seed: int = 0
    hysteresis_bar: float | None = None  # play half-width per segment; None: the effect default

    @classmethod
    def quick(cls, seed: int = 0) -> "Config":
        return cls(n_train=80, epochs_lstm=4, epochs_transformer=2, epochs_fnn=10,
                   gp_restarts=0, n_p2p=20, n_traj=50, n_p2p_2seg=50, n_circle=30,
                   latency_reps=10, seed=seed)


def note(msg: str) -> None:
    """Progress line on stderr (the table goes to stdout)."""
    print(f"[softenvs.agents.bench {time.strftime('%H:%M:%S')}] {msg}", file=sys.stderr, flush=True)


def is_quick(cfg: Config) -> bool:
    """True for a ``--quick`` run (its n_train is below the full default, as Config.quick's)."""
    return cfg.n_train < Config().n_train


__all__ = ["Config", "note", "is_quick"]
