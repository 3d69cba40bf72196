"""Seed 003 benchmark (``python -m softenvs.agents.bench seed003 [--quick] [--json F]``).

Data (TrunkArm-v0 with all its effects: sensor non-linearity/hysteresis/relaxation and the
arm's dynamics; ``softenvs.robots.trunk_arm.synth``, samples every 0.5 s): a training log of
concatenated motifs (``motif="mixed"``: the order drawn from the seed, like the seed's
concatenated training sequence of RAs, ISt, Ext, ISw, SwI) and a validation set of three logs
RAs, ISw, ISt (the seed's validation sequence), which is also the test set, as in the seed.

Rows: validation RMSE (mm, over the 9 configuration parameters) for Arch. 1 over
h1 x h2 in {8, 16, 24, 32}^2 (Table I) and Arch. 2 over dropout {0.1, 0.2, 0.5} x hidden
{10, 100, 200} (Table II), and the mean predictor (training mean). ``--quick``: shorter logs,
2 + 2 grid cells, fewer epochs. The seed's Tables I and II bodies are not in the seed text;
the only number it gives is the best network, Arch. 2 with dropout 0.1 and 200 hidden states,
1.27 mm: that is the "paper" value of that row.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass

import numpy as np

from softenvs.robots.trunk_arm.synth import synth

from .model import Arch1, Arch2, log_arrays, rmse_mm

PAPER_BEST = {("Arch. 2", 0.1, 200): 1.27}
GRID1 = tuple(itertools.product((8, 16, 24, 32), (8, 16, 24, 32)))
GRID2 = tuple(itertools.product((0.1, 0.2, 0.5), (10, 100, 200)))


@dataclass
class Config003:
    n_train: int = 400            # held commands of the training log
    n_val: int = 40               # held commands of each validation motif log
    epochs1: int = 300
    epochs2: int = 120
    grid1: tuple = GRID1
    grid2: tuple = GRID2
    seed: int = 0

    @classmethod
    def quick(cls, seed: int = 0) -> "Config003":
        return cls(n_train=100, n_val=12, epochs1=150, epochs2=60,
                   grid1=((8, 8), (32, 32)), grid2=((0.1, 10), (0.1, 200)), seed=seed)


def robust_synth(n: int, seed: int, **kw):
    """``synth`` with the next seeds (seed + 10007 k) tried when the simulator finds no static
    equilibrium for a drawn command."""
    for k in range(5):
        try:
            return synth(n, seed + 10007 * k, **kw)
        except RuntimeError:
            continue
    raise RuntimeError(f"synth failed for 5 seeds from {seed}")


def datasets(cfg: Config003):
    train = robust_synth(cfg.n_train, cfg.seed, effects="all", motif="mixed")
    val = [robust_synth(cfg.n_val, cfg.seed + 50 + i, effects="all", motif=m)
           for i, m in enumerate(("random", "sweep", "step"))]
    return train, val


def _row(method, setting, metric, ours, paper=None):
    return {"method": method, "setting": setting, "metric": metric,
            "ours": None if ours is None else float(ours),
            "paper": None if paper is None else float(paper)}


def run(quick: bool = False, seed: int = 0, verbose: bool = False, note=print,
        cfg: Config003 | None = None) -> list[dict]:
    if cfg is None:
        cfg = Config003.quick(seed) if quick else Config003(seed=seed)
    t0 = time.time()
    train, val = datasets(cfg)
    Qv = [log_arrays(v)[1] for v in val]
    _, Qt, _ = log_arrays(train)
    note(f"seed003: data ({len(train.t)} training, {sum(len(q) for q in Qv)} validation "
         f"samples) in {time.time() - t0:.0f} s")
    rows = [_row("mean predictor", "training mean", "rmse_mm",
                 rmse_mm(Qv, [np.broadcast_to(Qt.mean(0), q.shape) for q in Qv]))]
    for h1, h2 in cfg.grid1:
        est = Arch1(h1=h1, h2=h2, epochs=cfg.epochs1, random_state=cfg.seed,
                    verbose=verbose).fit(train, val=val)
        rows.append(_row("Arch. 1 (MLP + LPF)", f"h1={h1}, h2={h2}", "rmse_mm",
                         rmse_mm(Qv, est.predict(val))))
    note(f"seed003: Arch. 1 grid in {time.time() - t0:.0f} s")
    for dr, hid in cfg.grid2:
        est = Arch2(hidden=hid, dropout=dr, epochs=cfg.epochs2, random_state=cfg.seed,
                    verbose=verbose).fit(train, val=val)
        rows.append(_row("Arch. 2 (LSTM + DL + FC)", f"dropout={dr}, hidden={hid}", "rmse_mm",
                         rmse_mm(Qv, est.predict(val)), PAPER_BEST.get(("Arch. 2", dr, hid))))
    note(f"seed003: Arch. 2 grid in {time.time() - t0:.0f} s")
    return rows


def bench(cfg, verbose: bool) -> list[dict]:
    """Entry of softenvs.agents.bench: ``cfg`` is its Config (softenvs.agents.benchkit); quick when its
    n_train is below the full default."""
    from softenvs.agents.benchkit import is_quick, note

    return run(quick=is_quick(cfg), seed=cfg.seed, verbose=verbose, note=note)


__all__ = ["bench", "run", "Config003", "datasets", "robust_synth", "GRID1", "GRID2"]
