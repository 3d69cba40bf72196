"""Seed 000's sample-efficiency study (Sec. VI-B, Fig. 5 right) in simulation.

The paper: growing a single-segment training set from 100 to 500 samples cut the RSCC segment
LSTMs' validation loss by 45-50 %, growing the monolithic two-segment set from 500 to 2,000 cut
the monolithic LSTM's by only 25-30 %.

Here (``run``), on SoftPneumatic2Seg-v0 with hysteresis and crosstalk (the ``table4`` robot):

- data: a proximal-only and a distal-only log of max(seg_sizes) commands and a
  simultaneous-actuation log of max(mono_sizes)/2 commands; every training set is a prefix of
  these logs, so the sets are nested;
- RSCC segment models: ``SequenceIK`` (LSTM 2x128, U, m = 2) for segment i on n commands of the
  segment-i-only log (s1 -> p1..p3, s2 in the proximal tip frame -> p4..p6), n in seg_sizes;
- monolithic: ``MonolithicLSTM`` (3x128, [U1, U2] -> 6 pressures) on n commands in the paper's
  proportions (n/4 proximal-only, n/4 distal-only, n/2 simultaneous), n in mono_sizes;
- every model gets the same number of gradient steps (``steps``; epochs = steps / batches per
  epoch) with the trajectory-wise 90:10 split, best validation epoch kept;
- metrics: ``val_mse`` (the best validation loss, MSE of standardised pressures: the paper's
  quantity) and ``heldout_rmse_bar`` on fixed independent test logs of the same protocol
  (``n_test`` commands per log, 2 n_test simultaneous) that no model trains on; and the
  relative reductions (first -> last size) of both, beside the paper's 45-50 % / 25-30 %
  (their midpoints in the ``paper`` field).

A PNG plots both metrics against the number of training samples.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass

import numpy as np

ENV2 = "SoftPneumatic2Seg-v0"
PAPER_REDUCTION = {"RSCC segment LSTM": (45.0, 50.0), "Monolithic LSTM": (25.0, 30.0)}  # %


@dataclass
class SampleEffConfig:
    """seg_sizes / mono_sizes: training commands per segment model / of the monolithic model;
    n_test: commands per single-segment test log; steps: gradient steps per model; m: window;
    hysteresis_bar: play half-width (None: the effect default); seed: data and model seed."""

    seg_sizes: tuple = (100, 200, 300, 500)
    mono_sizes: tuple = (500, 1000, 2000)
    n_test: int = 200
    steps: int = 4000
    m: int = 2
    hysteresis_bar: float | None = None
    seed: int = 0

    @classmethod
    def quick(cls, seed: int = 0) -> "SampleEffConfig":
        return cls(seg_sizes=(100, 500), mono_sizes=(500, 2000), n_test=60, steps=200,
                   seed=seed)


def _epochs(n_windows: int, steps: int, batch: int = 32, val_fraction: float = 0.1) -> int:
    per_epoch = max(1, math.ceil(n_windows * (1 - val_fraction) / batch))
    return max(1, math.ceil(steps / per_epoch))


def _logs(cfg: SampleEffConfig):
    from softenvs.envs.base import parse_effects
    from softenvs.replay import synth
    from softenvs.robots.pneumatic.spec import RobotSpec
    from softenvs.sim.simulator import Simulator

    robot = RobotSpec()
    hyst = {} if cfg.hysteresis_bar is None else {"width_bar": [float(cfg.hysteresis_bar)] * 2}
    sim = Simulator(robot, parse_effects({"hysteresis": hyst, "crosstalk": {}}, robot))
    n_seg = max(max(cfg.seg_sizes), max(cfg.mono_sizes) // 4)
    n_both = max(cfg.mono_sizes) // 2
    s = cfg.seed
    train = (synth(sim, ENV2, n_seg, seed=s + 1, segments=[0]),
             synth(sim, ENV2, n_seg, seed=s + 2, segments=[1]),
             synth(sim, ENV2, n_both, seed=s + 3))
    test = (synth(sim, ENV2, cfg.n_test, seed=s + 101, segments=[0]),
            synth(sim, ENV2, cfg.n_test, seed=s + 102, segments=[1]),
            synth(sim, ENV2, 2 * cfg.n_test, seed=s + 103))
    return train, test


def _windows(logs, m: int):
    """Windows of settled logs: per-segment (W1, Y1, G1, I1), (W2, ...) from the first two
    logs, the monolithic (W, Y, G, n_in_log, log_index) from all of them. I / n_in_log: the
    command number of each window's target inside its own log (1 = the first command)."""
    from ..common.data import make_windows, settle
    from .cc import Geometry
    from .segments import segment_states

    g = Geometry(22.0, 22.0, 3.0)
    st1, st2 = settle(logs[0]), settle(logs[1])
    s1a, _ = segment_states(st1, g)
    _, s2b = segment_states(st2, g)
    seg1 = make_windows(s1a, st1.u[:, 0:3], st1.traj, m, "U")
    seg2 = make_windows(s2b, st2.u[:, 3:6], st2.traj, m, "U")
    st = settle(list(logs))
    s1, s2 = segment_states(st, g)
    W, Y, G, I = make_windows(np.stack([s1, s2], axis=1), st.u, st.traj, m, "U")
    first = {li: int(np.nonzero(st.log_index == li)[0][0]) for li in np.unique(st.log_index)}
    li = st.log_index[I]
    n_in = I - np.array([first[x] for x in li])
    return seg1, seg2, (W, Y, G, n_in, li)


def _heldout_rmse(est, W, Y) -> float:
    P = np.clip(est.predict(W), 0.0, est.p_max)
    return float(np.sqrt(np.mean((P - Y) ** 2)))


def run(cfg: SampleEffConfig, verbose: bool = False, plot=None, note=lambda s: None) -> dict:
    """The study; returns {"rows", "curves", "config", "elapsed_s"} and writes ``plot``."""
    import torch

    from .ik import MonolithicLSTM, SequenceIK

    torch.set_num_threads(1)
    t0 = time.time()
    train, test = _logs(cfg)
    seg_tr = _windows(train, cfg.m)
    seg_te = _windows(test, cfg.m)
    note(f"sample-efficiency: logs synthesised in {time.time() - t0:.0f} s")
    curves = {"segment 1": {}, "segment 2": {}, "monolithic": {}}
    for si, key in ((0, "segment 1"), (1, "segment 2")):
        W, Y, G, I = seg_tr[si]
        Wt, Yt, _, _ = seg_te[si]
        for n in cfg.seg_sizes:
            sel = I <= n
            est = SequenceIK(arch="lstm", input="U", m=cfg.m,
                             epochs=_epochs(int(sel.sum()), cfg.steps),
                             random_state=cfg.seed + si, verbose=verbose)
            est.fit(W[sel], Y[sel], G[sel])
            curves[key][n] = {"val_mse": float(min(est.history_["val"])),
                              "heldout_rmse_bar": _heldout_rmse(est, Wt, Yt),
                              "n_windows": int(sel.sum())}
            note(f"sample-efficiency: {key} n={n}: {curves[key][n]}")
    W, Y, G, n_in, li = seg_tr[2]
    Wt, Yt = seg_te[2][0], seg_te[2][1]
    for n in cfg.mono_sizes:
        quota = {0: n // 4, 1: n // 4, 2: n - 2 * (n // 4)}  # 500 + 500 + 1000 of 2,000
        sel = np.array([k <= quota[int(lg)] for k, lg in zip(n_in, li)])
        est = MonolithicLSTM(m=cfg.m, epochs=_epochs(int(sel.sum()), cfg.steps),
                             random_state=cfg.seed, verbose=verbose)
        est.fit(W[sel], Y[sel], G[sel])
        curves["monolithic"][n] = {"val_mse": float(min(est.history_["val"])),
                                   "heldout_rmse_bar": _heldout_rmse(est, Wt, Yt),
                                   "n_windows": int(sel.sum())}
        note(f"sample-efficiency: monolithic n={n}: {curves['monolithic'][n]}")
    rows = []
    for key, method in (("segment 1", "RSCC segment LSTM"), ("segment 2", "RSCC segment LSTM"),
                        ("monolithic", "Monolithic LSTM")):
        for n, v in curves[key].items():
            for metric in ("val_mse", "heldout_rmse_bar"):
                rows.append({"method": method, "setting": f"{key}, n={n}", "metric": metric,
                             "ours": v[metric], "paper": None})
    sizes = {"RSCC segment LSTM": cfg.seg_sizes, "Monolithic LSTM": cfg.mono_sizes}
    for method, keys in (("RSCC segment LSTM", ("segment 1", "segment 2")),
                         ("Monolithic LSTM", ("monolithic",))):
        a, b = sizes[method][0], sizes[method][-1]
        lo, hi = PAPER_REDUCTION[method]
        for metric in ("val_mse", "heldout_rmse_bar"):
            red = [100.0 * (1.0 - curves[k][b][metric] / curves[k][a][metric]) for k in keys]
            rows.append({"method": method, "setting": f"n={a} -> {b}"
                         + (" (mean of both segments)" if len(keys) > 1 else ""),
                         "metric": f"{metric}_reduction_pct", "ours": float(np.mean(red)),
                         "paper": (lo + hi) / 2 if metric == "val_mse" else None})
    if plot is not None:
        plot_curves(curves, plot)
        note(f"sample-efficiency: plot written to {plot}")
    return {"rows": rows, "curves": curves, "config": asdict(cfg),
            "elapsed_s": time.time() - t0}


def plot_curves(curves: dict, path):
    """Two panels against training samples: best validation MSE and held-out RMSE (bar)."""
    from pathlib import Path

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(8.5, 3.4))
    style = {"segment 1": ("tab:blue", "o-"), "segment 2": ("tab:green", "s-"),
             "monolithic": ("tab:red", "^-")}
    for ax, metric, label in ((axes[0], "val_mse", "best validation MSE (standardised)"),
                              (axes[1], "heldout_rmse_bar", "held-out pressure RMSE (bar)")):
        for key, (color, fmt) in style.items():
            ns = sorted(curves[key])
            ax.plot(ns, [curves[key][n][metric] for n in ns], fmt, color=color,
                    label=("RSCC " if key != "monolithic" else "") + key)
        ax.set_xscale("log")
        ax.set_xlabel("training samples (commands)")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3, which="both")
    axes[0].legend(fontsize=8)
    fig.suptitle("Seed 000 sample efficiency (SoftPneumatic2Seg-v0, hysteresis + crosstalk)",
                 fontsize=9)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def bench(cfg, verbose: bool, note=None) -> list[dict]:
    """``python -m softenvs.agents.bench sample-efficiency [--quick] [--seed S] [--hysteresis BAR]``
    (``cfg``: the bench Config; quick when its n_train is below the default; ``note``: progress
    lines, default benchkit.note)."""
    from softenvs.agents.benchkit import is_quick
    from softenvs.agents.benchkit import note as bench_note

    from .sim2real import plot_dir

    note = note or bench_note
    quick = is_quick(cfg)
    scfg = SampleEffConfig.quick(cfg.seed) if quick else SampleEffConfig(seed=cfg.seed)
    scfg.hysteresis_bar = cfg.hysteresis_bar
    out = plot_dir() / ("sample_efficiency_quick.png" if quick else "sample_efficiency.png")
    return run(scfg, verbose=verbose, plot=out, note=note)["rows"]


__all__ = ["SampleEffConfig", "run", "plot_curves", "PAPER_REDUCTION", "bench"]
