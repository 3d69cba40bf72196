"""Sim-to-real for seed-000 sequence IK on the real korn2026 proximal-actuation log.

Protocol (``run``), all on ``realtime_log_*P.csv`` of ``../shared/data/korn2026`` (proximal
chambers actuated, the proximal tip is the IK target):

1. The last ``test_fraction`` (20 %) of the log's commands are the **test** commands. The
   simulator is calibrated (``softenvs.fit``, the same split: residuals only on the earlier
   commands, so it never sees a test measurement), written as a ``softenvs-model/1`` file and
   loaded back with ``gym.make(SoftPneumatic2Seg-v0, model=FILE)``.
2. A large proximal-only log is synthesised from the calibrated model (seed-000 protocol) and a
   ``SequenceIK`` (LSTM, U input, m = 2, proximal tip -> p1..p3) is pretrained on it: **sim-only**.
3. For each k in ``ks`` and each of ``n_blocks`` disjoint blocks of k consecutive real commands
   taken from the calibration part (never from the test part), the pretrained net is
   **fine-tuned** on the block's windows, and a net of the same architecture is trained on them
   from scratch (**real-only**). Only windows whose whole history lies inside the block are used,
   so the k commands and their measured positions are all a model sees. Both use the same
   early stopping: 20 % of the block's 10-command chunks are validation.
4. Every model predicts the commanded pressures of the test windows (inputs: the measured,
   rest-relative proximal tip positions, eq. 2); metric ``rmse_bar`` = RMS over test windows and
   the three chambers of predicted - commanded pressure (bar, predictions clipped to
   [0, p_max]). Offline, because the real robot is not here to execute the pressures; the
   calibrated simulator's own held-out tip error (mm) on the same test commands is reported
   beside it.

Rows {"method", "setting", "metric", "ours", "paper"} (the seed paper has no sim-to-real study:
paper is None) and a PNG of rmse_bar against k (sim-only flat, real-only and fine-tuned with
min-max bands over the blocks).
"""

from __future__ import annotations

import copy
import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

ENV2 = "SoftPneumatic2Seg-v0"
DATA = Path(__file__).resolve().parents[3] / "shared" / "data" / "korn2026"
ROLE = "proximal_tip"
CHAMBERS = (0, 1, 2)


@dataclass
class Sim2RealConfig:
    """Sizes of a run. ks: real commands for fine-tuning / real-only; n_blocks: disjoint blocks
    per k (results averaged); test_fraction: last share of the real commands held out;
    calib_effects/calib_max_nfev/calib_free: the calibration (effects, least-squares evaluations,
    nominal parameters refitted: None = all); n_sim: commands of the synthetic pretraining log;
    epochs_*: training epochs (best validation epoch kept); lr_ft: fine-tuning learning rate;
    chunk: commands per validation chunk of a block."""

    ks: tuple = (25, 50, 100)
    n_blocks: int = 3
    test_fraction: float = 0.2
    calib_effects: dict = field(default_factory=lambda: {
        "creep": {}, "delay": {}, "hysteresis": {}, "crosstalk": {}})
    calib_max_nfev: int = 25
    calib_free: tuple | None = None
    n_sim: int = 2000
    m: int = 2
    epochs_sim: int = 300
    epochs_ft: int = 300
    epochs_real: int = 1000
    lr_ft: float = 1e-4
    chunk: int = 10
    seed: int = 0

    @classmethod
    def quick(cls, seed: int = 0) -> "Sim2RealConfig":
        """A CI-sized run: nominal-only calibration of segment 1 and the mounting roll with a
        few evaluations, a 300-command sim log, few epochs."""
        return cls(ks=(25, 100), n_blocks=2, calib_effects={}, calib_max_nfev=3,
                   calib_free=("EI_scale_1", "gain_scale_1", "mount_roll"), n_sim=300,
                   epochs_sim=25, epochs_ft=40, epochs_real=60, seed=seed)


def find_log(data_dir=None, tag: str = "P") -> Path | None:
    """The korn2026 raw log ending in ``tag``.csv, or None where the data are absent."""
    d = Path(data_dir) if data_dir is not None else DATA
    files = sorted(d.glob(f"*{tag}.csv")) if d.is_dir() else []
    return files[0] if files else None


def _settled_raw_index(log, st) -> np.ndarray:
    """Raw sample index of each settled sample (settle keeps the last sample of each hold; the
    positions identify it)."""
    P = log.pos[ROLE]
    out = np.empty(len(st), int)
    start = 0
    for i, p in enumerate(st.pos[ROLE]):
        hit = np.nonzero(np.all(P[start:] == p, axis=1))[0]
        if not len(hit):
            raise ValueError("settled sample not found in the log")
        out[i] = start + hit[0]
        start = out[i]
    return out


def _ik(cfg: Sim2RealConfig, epochs: int, verbose: bool, val_fraction: float = 0.1,
        traj_len: int = 50):
    from .ik import SequenceIK

    return SequenceIK(arch="lstm", input="U", m=cfg.m, epochs=epochs, role=ROLE,
                      chambers=CHAMBERS, val_fraction=val_fraction, traj_len=traj_len,
                      random_state=cfg.seed, verbose=verbose)


def fine_tune(est, W, Y, groups, epochs: int, lr: float, val_fraction: float, seed: int,
              verbose: bool = False):
    """A copy of the fitted ``est`` trained further on windows W (n, m+1, d) -> Y (n, 3) bar,
    keeping its standardisation (the pretrained input/output statistics) and architecture;
    trajectory-wise validation split over ``groups``, best validation epoch kept."""
    from ..common.base import seeded
    from ..common.data import split_groups
    from ..common.training import train_regressor

    ft = copy.deepcopy(est)
    with seeded(seed) as rng:
        tr, va = split_groups(np.asarray(groups), val_fraction, rng)
        Ws, Ys = ft._scale_x(W), (Y - ft.y_mean_) / ft.y_std_
        ft.history_ = train_regressor(
            ft.net_, Ws[tr], Ys[tr], Ws[va] if va.any() else None, Ys[va] if va.any() else None,
            epochs=epochs, batch_size=ft.batch_size, lr=lr, weight_decay=ft.weight_decay,
            rng=rng, verbose=verbose, desc="fine-tune")
    ft.n_train_ = int(tr.sum())
    ft.n_val_ = int(va.sum())
    return ft


def _rmse_bar(est, W, Y, p_max: float) -> float:
    P = np.clip(est.predict(W), 0.0, p_max)
    return float(np.sqrt(np.mean((P - Y) ** 2)))


def calibrated_model(log, cfg: Sim2RealConfig, out_dir: Path):
    """Calibrate on the first 1 - test_fraction of the commands, write the model file; returns
    (path, FitResult)."""
    from softenvs.fit import fit_model
    from softenvs.modelfile import save_model
    from softenvs.robots.pneumatic.spec import RobotSpec

    fit = fit_model(log, ENV2, RobotSpec(), {k: dict(v) for k, v in cfg.calib_effects.items()},
                    train_fraction=1.0 - cfg.test_fraction, max_nfev=cfg.calib_max_nfev,
                    free_nominal=cfg.calib_free)
    path = save_model(Path(out_dir) / "korn2026_P_calibrated.yaml", ENV2, fit.robot,
                      fit.measurement, fit.effects,
                      {"log": str(log.meta.get("source", "korn2026 P")),
                       "heldout_rmse_mm": fit.heldout_rmse_mm, "nominal": fit.nominal,
                       "train_fraction": 1.0 - cfg.test_fraction})
    return path, fit


def real_windows(log, cfg: Sim2RealConfig):
    """Windows of the real log: (W, Y, index, is_test) with index the settled sample each
    window predicts and is_test whether that sample is a test command (in the calibration's
    held-out part)."""
    from softenvs.fit import split_mask

    from ..common.data import make_windows, settle

    st = settle(log)
    raw = _settled_raw_index(log, st)
    test = ~split_mask(log, 1.0 - cfg.test_fraction)[raw]
    states = st.rel(ROLE)[:, None, :2]
    W, Y, _, idx = make_windows(states, st.u[:, list(CHAMBERS)], st.traj, cfg.m, "U")
    return W, Y, idx, test[idx], st


def blocks_for(idx, is_test, k: int, n_blocks: int, m: int):
    """Disjoint blocks of k consecutive non-test commands, spread over the calibration part:
    a list of (first command, window mask). A window belongs to a block when its whole history
    (states k-m-1..k) lies inside it."""
    pool = idx[~is_test]
    lo, hi = int(pool.min()) - m - 1, int(pool.max()) + 1  # commands lo..hi-1 are usable
    lo = max(lo, 0)
    span = hi - lo
    if n_blocks * k > span:
        raise ValueError(f"{n_blocks} blocks of {k} commands do not fit in {span}")
    starts = [lo + int(round(j * (span - k) / max(1, n_blocks - 1))) if n_blocks > 1 else lo
              for j in range(n_blocks)]
    out = []
    for a in starts:
        mask = (idx - m - 1 >= a) & (idx < a + k) & ~is_test
        out.append((a, mask))
    return out


def run(cfg: Sim2RealConfig, data_dir=None, verbose: bool = False, plot: Path | None = None,
        note=lambda s: None) -> dict:
    """The study; returns {"rows", "curves", "calibration", "elapsed_s"}; writes ``plot``."""
    import gymnasium as gym
    import torch

    import softenvs  # noqa: F401  (registers the envs)
    from softenvs.logs import load_log
    from softenvs.replay import synth

    torch.set_num_threads(1)
    t0 = time.time()
    path = find_log(data_dir, "P")
    if path is None:
        raise FileNotFoundError("korn2026 P log not found (expected ../shared/data/korn2026)")
    log = load_log(path)
    W, Y, idx, is_test, st = real_windows(log, cfg)
    p_max = 1.8
    with tempfile.TemporaryDirectory() as tmp:
        mfile, fit = calibrated_model(log, cfg, Path(tmp))
        note(f"sim2real: calibrated in {time.time() - t0:.0f} s, held-out "
             f"{fit.per_sensor_heldout_rmse_mm[ROLE]:.3f} mm at the proximal tip")
        env = gym.make(ENV2, model=str(mfile))
        sim = env.unwrapped.sim
        sim_log = synth(sim, ENV2, cfg.n_sim, seed=cfg.seed + 7, segments=[0])
        env.close()
    Wte, Yte = W[is_test], Y[is_test]
    t1 = time.time()
    sim_ik = _ik(cfg, cfg.epochs_sim, verbose).fit(sim_log)
    note(f"sim2real: pretrained on {cfg.n_sim} simulated commands in {time.time() - t1:.0f} s")
    sim_only = _rmse_bar(sim_ik, Wte, Yte, p_max)
    curves = {"sim-only": {}, "real-only": {}, "fine-tuned": {}}
    for k in cfg.ks:
        real, ft = [], []
        for j, (a, mask) in enumerate(blocks_for(idx, is_test, k, cfg.n_blocks, cfg.m)):
            groups = (idx[mask] - a) // cfg.chunk
            ro = _ik(cfg, cfg.epochs_real, verbose, val_fraction=0.2).fit(W[mask], Y[mask],
                                                                         groups)
            real.append(_rmse_bar(ro, Wte, Yte, p_max))
            f = fine_tune(sim_ik, W[mask], Y[mask], groups, cfg.epochs_ft, cfg.lr_ft, 0.2,
                          cfg.seed, verbose)
            ft.append(_rmse_bar(f, Wte, Yte, p_max))
        curves["sim-only"][k] = [sim_only]
        curves["real-only"][k] = real
        curves["fine-tuned"][k] = ft
        note(f"sim2real: k={k}: real-only {np.mean(real):.3f}, fine-tuned {np.mean(ft):.3f}, "
             f"sim-only {sim_only:.3f} bar")
    rows = []
    n_test = int(is_test.sum())
    for method in ("sim-only", "real-only", "fine-tuned"):
        for k in cfg.ks:
            v = curves[method][k]
            setting = (f"k={k} real commands, {n_test} held-out real commands"
                       if method != "sim-only" else
                       f"{cfg.n_sim} sim commands, {n_test} held-out real commands")
            if method == "sim-only" and k != cfg.ks[0]:
                continue
            rows.append({"method": method, "setting": setting, "metric": "rmse_bar",
                         "ours": float(np.mean(v)), "paper": None,
                         **({"_ci": [float(np.min(v)), float(np.max(v))]} if len(v) > 1 else {})})
    rows.append({"method": "calibrated simulator", "setting": "held-out real commands, "
                 "proximal tip", "metric": "rmse_mm",
                 "ours": float(fit.per_sensor_heldout_rmse_mm[ROLE]), "paper": None})
    if plot is not None:
        plot_curves(curves, cfg, Path(plot), n_test)
        note(f"sim2real: plot written to {plot}")
    return {"rows": rows, "curves": curves, "config": asdict(cfg),
            "calibration": {"heldout_rmse_mm": fit.per_sensor_heldout_rmse_mm,
                            "nominal": fit.nominal},
            "elapsed_s": time.time() - t0}


def plot_curves(curves: dict, cfg: Sim2RealConfig, path: Path, n_test: int) -> Path:
    """rmse_bar against k: sim-only (line), real-only and fine-tuned (mean, min-max band)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ks = list(cfg.ks)
    fig, ax = plt.subplots(figsize=(5, 3.6))
    ax.axhline(curves["sim-only"][ks[0]][0], color="0.4", ls="--",
               label=f"sim-only ({cfg.n_sim} sim commands)")
    for name, color in (("real-only", "tab:orange"), ("fine-tuned", "tab:blue")):
        v = [np.asarray(curves[name][k]) for k in ks]
        mean = [x.mean() for x in v]
        ax.plot(ks, mean, "o-", color=color, label=name)
        ax.fill_between(ks, [x.min() for x in v], [x.max() for x in v], color=color, alpha=0.2)
    ax.set_xlabel("real commands used (k)")
    ax.set_ylabel("pressure RMSE, held-out real (bar)")
    ax.set_title(f"Sim-to-real, korn2026 P log ({n_test} test commands)", fontsize=9)
    ax.set_xticks(ks)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_dir() -> Path:
    """Where the benchmarks write their PNGs: $AGENTS_PLOT_DIR, else <tmp>/agents_bench."""
    import os

    return Path(os.environ.get("AGENTS_PLOT_DIR") or Path(tempfile.gettempdir()) / "agents_bench")


def bench(cfg, verbose: bool, note=None) -> list[dict]:
    """``python -m softenvs.agents.bench sim2real [--quick] [--seed S]`` (``cfg``: the bench Config; quick
    when its n_train is below the default; ``note``: progress lines, default benchkit.note). Exits
    with status 2 and one line where the korn2026 data are absent."""
    import sys

    from softenvs.agents.benchkit import is_quick
    from softenvs.agents.benchkit import note as bench_note

    note = note or bench_note
    quick = is_quick(cfg)
    if find_log() is None:
        print(f"softenvs.agents.bench sim2real: the korn2026 P log is not under {DATA}", file=sys.stderr)
        raise SystemExit(2)
    scfg = Sim2RealConfig.quick(cfg.seed) if quick else Sim2RealConfig(seed=cfg.seed)
    out = plot_dir() / ("sim2real_quick.png" if quick else "sim2real.png")
    return run(scfg, verbose=verbose, plot=out, note=note)["rows"]


__all__ = ["Sim2RealConfig", "run", "fine_tune", "find_log", "blocks_for", "real_windows",
           "calibrated_model", "plot_curves", "bench", "plot_dir"]
