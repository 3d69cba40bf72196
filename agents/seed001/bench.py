"""Benchmark ``seed001`` (``python -m softenvs.agents.bench seed001 [--quick] [--json F] [--seed S]``).

Seed 001, Section 4.1 on PaulSegment-v0 with the cords' crosstalk and nonlinearity (hysteresis,
saturation) effects, the sensor behaviour the seed reports: train the Reference Generator and
the State Estimator on a synthetic protocol log (700 points as in the seed, 250 with
``--quick``; softenvs.robots.paul_segment.synth, camera and INA noise on), then reach 40 random
reachable targets (uniform random inflation times, off the 50 ms training grid): the first 20
with a full deflation before each, the last 20 in sequence without, once open loop and once
closed loop (P on inflation times, 300 ms cap per iteration). Errors are the Euclidean 3-D
distance (mm) between the target and the noise-free tip after the last iteration; rows give the
mean and the standard deviation. The paper reports only its closed loop (mean +- std: 3.94 +-
1.25 mm with deflation, 4.59 +- 2.35 mm without, 4.27 +- 2.67 mm over all 40); its open loop
has no number. A constant guess (the training tips' mean position as the target) sets the
scale of the workspace error.
"""

from __future__ import annotations

import time

import numpy as np

PAPER = {("closed loop", "with deflation", "mean_error_mm"): 3.94,
         ("closed loop", "with deflation", "std_error_mm"): 1.25,
         ("closed loop", "without deflation", "mean_error_mm"): 4.59,
         ("closed loop", "without deflation", "std_error_mm"): 2.35,
         ("closed loop", "all 40", "mean_error_mm"): 4.27,
         ("closed loop", "all 40", "std_error_mm"): 2.67}
EFFECTS = ["crosstalk", "sensor_nonlinearity"]


def _row(method, setting, metric, ours, paper=None):
    return {"method": method, "setting": setting, "metric": metric, "ours": float(ours),
            "paper": None if paper is None else float(paper)}


def run(n_train: int = 700, n_targets: int = 40, seed: int = 0, verbose: bool = False,
        note=None) -> list[dict]:
    """The benchmark's rows (module docstring). n_train: protocol points of the training log."""
    import torch

    from softenvs.robots.paul_segment.env import PaulSegmentEnv
    from softenvs.robots.paul_segment.synth import synth

    from .control import PaulController, reachable_targets
    from .nets import ReferenceGenerator, StateEstimator

    if n_targets < 2 or n_targets % 2:
        raise ValueError(f"n_targets must be an even number >= 2, got {n_targets}")
    torch.set_num_threads(1)
    note = note or (lambda m: None)
    t0 = time.time()
    log = synth(n_train, seed=seed, effects=EFFECTS)
    ref = ReferenceGenerator(random_state=seed, verbose=verbose).fit(log)
    est = StateEstimator(random_state=seed, verbose=verbose).fit(log)
    note(f"seed001: trained on {n_train} points in {time.time() - t0:.1f} s "
         f"(reference {ref.history_['epochs_run']} epochs, estimator "
         f"{est.history_['epochs_run']})")
    targets = reachable_targets(n_targets, seed=seed + 1000, effects=EFFECTS)
    half = n_targets // 2
    env = PaulSegmentEnv(effects=EFFECTS)
    rows = []
    for name, closed in (("open loop", False), ("closed loop", True)):
        ctl = PaulController(ref, est)
        ctl.reset(env, seed=seed + 1)
        res = [ctl.reach(env, x, deflate=k < half, closed_loop=closed)
               for k, x in enumerate(targets)]
        err = np.array([r.error_mm for r in res])
        for setting, e in (("with deflation", err[:half]), ("without deflation", err[half:]),
                           ("all 40" if n_targets == 40 else f"all {n_targets}", err)):
            rows.append(_row(name, setting, "mean_error_mm", e.mean(),
                             PAPER.get((name, setting, "mean_error_mm"))))
            rows.append(_row(name, setting, "std_error_mm", e.std(ddof=1),
                             PAPER.get((name, setting, "std_error_mm"))))
        if closed:
            rows.append(_row(name, "all", "iterations_per_target",
                             np.mean([len(r.commands_ms) for r in res])))
    train_tips = log.pos["tip"][np.asarray(ref.split_index_["train"])]
    const = np.linalg.norm(targets - train_tips.mean(0), axis=1)
    rows.append(_row("constant guess (mean tip)", "all", "mean_error_mm", const.mean()))
    rows.append(_row("reference generator", "test split", "rmse_ms",
                     float(np.sqrt(np.mean(ref.test_rmse_ ** 2)))))
    rows.append(_row("state estimator", "test split", "rmse_ms",
                     float(np.sqrt(np.mean(est.test_rmse_ ** 2)))))
    return rows


def bench(cfg, verbose: bool) -> list[dict]:
    """Entry of softenvs.agents.bench: ``cfg`` is its Config; quick when its n_train is below the full
    default (Config.quick), then 250 training points instead of 700."""
    from softenvs.agents.benchkit import is_quick, note

    quick = is_quick(cfg)
    return run(n_train=250 if quick else 700, seed=cfg.seed, verbose=verbose, note=note)


__all__ = ["run", "bench", "PAPER", "EFFECTS"]
