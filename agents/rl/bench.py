"""Benchmark ``rl``: PPO and SAC vs a learned-IK FNN at the same number of robot interactions.

``python -m softenvs.agents.bench rl [--quick] [--json F] [--seed S]`` (or ``python -m softenvs.agents.rl.bench``
with ``--logdir D`` and ``--steps N``). For each env (quick: SoftPneumatic1Seg-v0 and
PaulSegment-v0; full: all six), on its quasi-static reaching task with one command per episode:

- PPO and SAC (Stable-Baselines3) are trained for N env steps, i.e. N commands to the robot;
- an FNN inverse model is trained on a log of N random commands, each from rest (the same N
  interactions, agents/rl/ik.py);
- the seed's own learned-IK pipeline where it has one (``ik.SEED_PIPELINES``: seed 000's
  SequenceIK LSTM on the pneumatic arms, seed 001's ReferenceGenerator on PAUL, seed 002's
  GRU+Conv1D inverse kinematics on the DTPM, seed 004's polynomial feedforward on FiberSPA;
  seed 003 learns proprioception, not IK, so TrunkArm-v0 has none), trained on the same N
  commands from rest (seed 004's fit needs single-chamber sweeps: its own N such commands);
- all are evaluated on the same fixed seeded reachable targets (the env's own goal sampler,
  seeds disjoint from training) on the noise-free env, one command per target, with two
  references: the mid-range command and a random command.

Rows: {"method", "setting" ("ENV N=..."), "metric", "ours", "paper": None}; metrics
``mean_err_mm``/``median_err_mm`` (``_deg`` for FiberSPA-v0, whose task is a tip direction),
``success_rate`` (the env's ``is_success``: 1 mm for the pneumatic arms, 5 mm for PAUL, the
trunk and the DTPM, 1 deg for FiberSPA) and ``train_s`` (wall time of training, this machine).
Policies (.zip), provenance (.json) and TensorBoard logs go to ``logdir`` (default: a new
temporary directory, printed on stderr).
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from dataclasses import dataclass, field  # noqa: E402

import numpy as np  # noqa: E402

from softenvs.registration import ENVS  # noqa: E402

from .tasks import TASKS  # noqa: E402

QUICK_ENVS = ("SoftPneumatic1Seg-v0", "PaulSegment-v0")
ALL_ENVS = tuple(TASKS)  # every registered env with a reaching task (softenvs.registration)


# why an env has no seed learned-IK row (its registration entry says)
NO_SEED_PIPELINE = {e: r.no_ik_pipeline for e, r in ENVS.items() if r.no_ik_pipeline}


@dataclass
class RLConfig:
    """Sizes of a run. n_steps: the budget N (commands) of every method; n_targets: evaluation
    goals (reset seeds target_seed ...); fnn_epochs: full-batch epochs of the inverse FNN;
    seed_epochs: epochs of the gradient-trained seed nets (seed 000's LSTM, seed 002's GRU);
    seed_pipelines: add the seeds' own IK rows; n_envs: env copies stepped in worker processes
    while PPO and SAC train; curve_points: evaluations along training (the learning curve, on
    curve_targets of the targets; 0: none)."""

    envs: tuple = ALL_ENVS
    n_steps: int = 2000
    n_targets: int = 100
    fnn_epochs: int = 2000
    seed_epochs: int = 100
    seed_pipelines: bool = True
    seed: int = 0
    target_seed: int = 50_000
    algos: tuple = ("ppo", "sac")
    logdir: str | None = None
    quick: bool = field(default=False)
    n_envs: int = 1
    curve_points: int = 0
    curve_targets: int = 20

    @classmethod
    def quick_cfg(cls, seed: int = 0, **kw) -> "RLConfig":
        return cls(**{**dict(envs=QUICK_ENVS, n_steps=500, n_targets=30, fnn_epochs=1000,
                             seed_epochs=40, seed=seed, quick=True), **kw})


def _row(method, setting, metric, ours):
    return {"method": method, "setting": setting, "metric": metric, "ours": float(ours),
            "paper": None}


def _note(msg: str) -> None:
    print(f"[softenvs.agents.rl {time.strftime('%H:%M:%S')}] {msg}", file=sys.stderr, flush=True)


def run(cfg: RLConfig | None = None, verbose: bool = False, note=None,
        curves: dict | None = None) -> list[dict]:
    """The benchmark's rows (module docstring). ``curves``, when given and cfg.curve_points > 0,
    receives {setting: {"PPO"/"SAC": [{"commands", "mean", "median", "success_rate", "unit"}]}}."""
    import torch

    from .ik import SEED_PIPELINES, InverseFNN, Seed004Feedforward, collect
    from .tasks import make_targets
    from .train import evaluate, train

    cfg = cfg or RLConfig()
    note = note or _note
    torch.set_num_threads(1)
    logdir = cfg.logdir or tempfile.mkdtemp(prefix="softenvs-rl-")
    note(f"rl: policies, provenance and TensorBoard logs in {logdir}")
    rows = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # SB3's and the envs' one-off notices
        for env_id in cfg.envs:
            setting = f"{env_id} N={cfg.n_steps}"
            targets = make_targets(env_id, cfg.n_targets, cfg.target_seed)
            results = {}
            every = max(1, cfg.n_steps // cfg.curve_points) if cfg.curve_points else None
            for algo in cfg.algos:
                t0 = time.time()
                model, _ = train(env_id, algo, cfg.n_steps, cfg.seed, logdir,
                                 verbose=int(verbose), n_envs=cfg.n_envs, curve_every=every,
                                 curve_targets=targets[:cfg.curve_targets])
                results[algo.upper()] = (evaluate(model, env_id, targets), time.time() - t0)
                if curves is not None and every:
                    curves.setdefault(setting, {})[algo.upper()] = model.curve_
            t0 = time.time()
            X, A, R = collect(env_id, cfg.n_steps, cfg.seed, raw=True)
            t_collect = time.time() - t0
            ik = InverseFNN(epochs=cfg.fnn_epochs, random_state=cfg.seed).fit(X, A)
            results["FNN IK"] = (evaluate(ik, env_id, targets), time.time() - t0)
            cls = SEED_PIPELINES.get(env_id) if cfg.seed_pipelines else None
            if cls is not None:
                t0 = time.time()
                pipe = cls(env_id, epochs=cfg.seed_epochs, random_state=cfg.seed)
                if isinstance(pipe, Seed004Feedforward):  # its own single-chamber sweeps
                    _, A_s, R_s = collect(env_id, cfg.n_steps, cfg.seed, raw=True,
                                          commands=pipe.commands(cfg.n_steps, cfg.seed))
                    t_s = 0.0
                else:  # the FNN's N commands and measurements
                    A_s, R_s, t_s = A, R, t_collect
                pipe.fit(R_s, A_s)
                results[pipe.name] = (evaluate(pipe, env_id, targets),
                                      time.time() - t0 + t_s)
            nu = A.shape[1]
            results["mid-range command"] = (
                evaluate(lambda obs: np.zeros(nu, np.float32), env_id, targets), None)
            rng = np.random.default_rng(cfg.seed)
            results["random command"] = (
                evaluate(lambda obs: rng.uniform(-1, 1, nu), env_id, targets), None)
            for method, (res, wall) in results.items():
                u = res["unit"]
                rows += [_row(method, setting, f"mean_err_{u}", res["mean"]),
                         _row(method, setting, f"median_err_{u}", res["median"]),
                         _row(method, setting, "success_rate", res["success_rate"])]
                if wall is not None:
                    rows.append(_row(method, setting, "train_s", wall))
            note(f"rl: {setting}: " + ", ".join(f"{m} {r['mean']:.3g} {r['unit']}"
                                                 for m, (r, _) in results.items()))
    return rows


def table(rows: list[dict]) -> str:
    """Markdown: one line per (env, method) with the metrics as columns."""
    keys = []
    for r in rows:
        if (r["setting"], r["method"]) not in keys:
            keys.append((r["setting"], r["method"]))
    val = {(r["setting"], r["method"], r["metric"].split("_err_")[0]): r for r in rows}
    lines = ["| env, budget | method | mean error | median error | success rate | train s |",
             "|---|---|---|---|---|---|"]
    from .ik import SEED_PIPELINES

    for i, (s, m) in enumerate(keys):
        mean, med = val[(s, m, "mean")], val[(s, m, "median")]
        unit = mean["metric"].split("_err_")[1]
        tr = val.get((s, m, "train_s"))
        tr = "" if tr is None else f"{tr['ours']:.1f}"
        lines.append(f"| {s} | {m} | {mean['ours']:.3f} {unit} | {med['ours']:.3f} {unit} | "
                     f"{val[(s, m, 'success_rate')]['ours']:.2f} | "
                     f"{tr} |")
        env_id = s.split(" N=")[0]
        last = i + 1 == len(keys) or keys[i + 1][0] != s
        if last and env_id in SEED_PIPELINES and SEED_PIPELINES[env_id] is None:
            lines.append(f"| {s} | no seed IK pipeline: {NO_SEED_PIPELINE[env_id]} | | | | |")
    return "\n".join(lines)


def plot_curves(curves: dict, rows: list[dict], path) -> None:
    """PNG: per env, mean error on the curve targets vs. commands sent for PPO and SAC, with
    the learned-IK pipelines' final mean error (all targets) at the same N as markers."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(curves)
    fig, axes = plt.subplots(1, n, figsize=(4.2 * n, 3.4), squeeze=False)
    for ax, (setting, algos) in zip(axes[0], curves.items()):
        unit = "mm"
        for algo, pts in algos.items():
            unit = pts[-1]["unit"]
            ax.plot([p["commands"] for p in pts], [p["mean"] for p in pts], marker=".",
                    label=f"{algo} (curve targets)")
        N = int(setting.split("N=")[1])
        for r in rows:
            if r["setting"] == setting and r["metric"].startswith("mean_err") \
                    and r["method"] not in algos and "command" not in r["method"]:
                ax.plot([N], [r["ours"]], marker="D", linestyle="none",
                        label=f"{r['method']} at N")
        ax.set_yscale("log")
        ax.set_xlabel("commands sent (env steps)")
        ax.set_ylabel(f"mean tip error ({unit})")
        ax.set_title(setting, fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def bench(cfg, verbose: bool) -> list[dict]:
    """Entry of softenvs.agents.bench: ``cfg`` is its Config (softenvs.agents.benchkit); the quick
    RLConfig when its n_train is below the full default."""
    from softenvs.agents.benchkit import is_quick, note

    rl = RLConfig.quick_cfg(cfg.seed) if is_quick(cfg) else RLConfig(seed=cfg.seed)
    return run(rl, verbose, note)


def main(argv=None) -> int:
    import json
    from pathlib import Path

    ap = argparse.ArgumentParser(prog="python -m softenvs.agents.rl.bench",
                                 description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="two envs, N=500, 30 targets")
    ap.add_argument("--steps", type=int, default=None, help="budget N (commands) per method")
    ap.add_argument("--targets", type=int, default=None, help="evaluation targets per env")
    ap.add_argument("--envs", default=None, help="comma-separated env ids")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--logdir", default=None, help="where policies and TensorBoard logs go")
    ap.add_argument("--json", type=Path, default=None, help="write the rows to this JSON file")
    ap.add_argument("--n-envs", type=int, default=1,
                    help="env copies stepped in worker processes while PPO/SAC train")
    ap.add_argument("--curve-points", type=int, default=0,
                    help="evaluations along training: the learning curve (JSON 'curves')")
    ap.add_argument("--plot", type=Path, default=None,
                    help="write the learning curves to this PNG (needs --curve-points)")
    args = ap.parse_args(argv)
    if not 1 <= args.n_envs <= 256:
        ap.error("--n-envs must be in [1, 256]")
    if args.curve_points < 0 or (args.plot is not None and args.curve_points < 1):
        ap.error("--curve-points must be >= 0, and >= 1 with --plot")

    cfg = RLConfig.quick_cfg(args.seed) if args.quick else RLConfig(seed=args.seed)
    if args.steps is not None:
        if args.steps < 1:
            ap.error("--steps must be >= 1")
        cfg.n_steps = args.steps
    if args.targets is not None:
        if args.targets < 1:
            ap.error("--targets must be >= 1")
        cfg.n_targets = args.targets
    if args.envs:
        envs = tuple(e.strip() for e in args.envs.split(",") if e.strip())
        bad = [e for e in envs if e not in ALL_ENVS]
        if bad or not envs:
            ap.error(f"unknown env(s) {bad}; choose from {', '.join(ALL_ENVS)}")
        cfg.envs = envs
    cfg.logdir = args.logdir
    cfg.n_envs, cfg.curve_points = args.n_envs, args.curve_points
    t0 = time.time()
    curves: dict = {}
    rows = run(cfg, curves=curves)
    print(table(rows))
    print(f"\n{len(rows)} rows in {time.time() - t0:.1f} s")
    for out in (args.json, args.plot):
        if out is not None:
            out.parent.mkdir(parents=True, exist_ok=True)
    if args.json is not None:
        args.json.write_text(json.dumps({"benchmark": "rl", "rows": rows, "curves": curves,
                                         "n_envs": cfg.n_envs}, indent=2))
    if args.plot is not None:
        plot_curves(curves, rows, args.plot)
    return 0


if __name__ == "__main__":
    sys.exit(main())
