"""Seed 000 benchmarks on the simulator: ``python -m softenvs.agents.bench NAME [--quick] [--json F]``
(NAME: table3, table4, latency; softenvs.agents.bench runs them).

- ``table3``: single segment (SoftPneumatic1Seg-v0 with hysteresis). Train on a synthetic log
  (seed-000 protocol), then command each model's predicted pressures to the env and measure the
  tip error on 20 point-to-point targets and 50 trajectory points (CW and CCW circles and a
  rectangle, the paper's shapes scaled to this workspace, random origins). LSTM/Transformer for
  m = 0 with X and m = 0..3 with U; GP, FNN and CC + geometric mapping with X, m = 0.
- ``table4``: two segments (SoftPneumatic2Seg-v0 with hysteresis and crosstalk). RSCC (m = 2,
  H = 4, trained on a proximal-only and a distal-only log) vs the monolithic 3-layer LSTM (the
  same two logs plus a simultaneous-actuation log, 4x the commands of one) vs CC + geometric
  mapping, on 50 random point-to-point distal targets (no S-shape; all methods get the same
  optimiser output) and on two S-shaped circles of 30 points; paired t-test RSCC vs LSTM.
- ``latency``: ms per command of each IK pipeline on one CPU thread (RSCC with H = 4, the CC
  optimisation included for the two-segment pipelines).

Prints a markdown table (ours, the paper's number from its Table III/IV text, and ours/paper)
and with ``--json F`` writes {"benchmark", "rows": [{"method", "setting", "metric", "ours",
"paper"}], "config", "elapsed_s"}. ``--quick`` (small data, few epochs) is a smoke run whose
numbers are not comparable with the paper; full runs take tens of minutes on a CPU.
``--hysteresis BAR`` sets the simulated hysteresis width (default 0.12 bar, which the simulated
robot's static maps already follow to ~0.2 mm), ``--n-train``/``--epochs-*`` the sizes.

Errors are planar (the task space of eq. 1), in mm; "rmse_mm" is the root mean square of the
per-point Euclidean errors, with a bootstrap 95 % CI in the printed table. The simulated
workspaces (single segment and proximal tip ~8 x 8 mm, distal tip ~30 x 30 mm) differ from the
paper's (proximal ~6 x 6 mm, distal ~20 x 25 mm; its single-segment tests read the distal tip
while actuating the proximal segment), so absolute errors are compared with that in mind.
"""

from __future__ import annotations

import os

# one BLAS/OpenMP thread (set before numpy loads): the latency rows are single-core by
# definition, and these small problems run slower, not faster, with more threads on a busy host
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import time  # noqa: E402

import numpy as np  # noqa: E402

from softenvs.agents.benchkit import Config, note  # noqa: E402

# paper numbers (seed 000): Table III (Euclidean RMSE, mm) and Table IV, latency in Sec. VI-C
PAPER_T3 = {
    ("LSTM", "P2P", "0 (X)"): 1.23, ("LSTM", "P2P", "0 (U)"): 0.96,
    ("LSTM", "P2P", "1 (U)"): 1.08, ("LSTM", "P2P", "2 (U)"): 0.93,
    ("LSTM", "P2P", "3 (U)"): 0.95,
    ("Transformer", "P2P", "0 (X)"): 1.51, ("Transformer", "P2P", "0 (U)"): 1.34,
    ("Transformer", "P2P", "1 (U)"): 1.35, ("Transformer", "P2P", "2 (U)"): 1.37,
    ("Transformer", "P2P", "3 (U)"): 1.34,
    ("LSTM", "Trajectory", "0 (X)"): 1.92, ("LSTM", "Trajectory", "0 (U)"): 1.43,
    ("LSTM", "Trajectory", "1 (U)"): 1.17, ("LSTM", "Trajectory", "2 (U)"): 0.80,
    ("LSTM", "Trajectory", "3 (U)"): 1.03,
    ("Transformer", "Trajectory", "0 (X)"): 1.98, ("Transformer", "Trajectory", "0 (U)"): 1.42,
    ("Transformer", "Trajectory", "1 (U)"): 1.39, ("Transformer", "Trajectory", "2 (U)"): 1.28,
    ("Transformer", "Trajectory", "3 (U)"): 1.92,
    # "Models (m=0) [Ref.]" column: trajectory results of the baselines (Fig. 7b)
    ("Geometric", "Trajectory", "0 (X)"): 2.41, ("GP", "Trajectory", "0 (X)"): 2.01,
    ("FNN", "Trajectory", "0 (X)"): 2.12,
}
PAPER_T4 = {
    ("RSCC", "P2P proximal (i=1)"): 0.40, ("LSTM", "P2P proximal (i=1)"): 0.93,
    ("CC+", "P2P proximal (i=1)"): 1.53,
    ("RSCC", "P2P distal (i=2)"): 1.20, ("LSTM", "P2P distal (i=2)"): 1.88,
    ("CC+", "P2P distal (i=2)"): 4.98,
    ("RSCC", "Circle S proximal (i=1)"): 0.47, ("LSTM", "Circle S proximal (i=1)"): 0.65,
    ("RSCC", "Circle S distal (i=2)"): 1.10, ("LSTM", "Circle S distal (i=2)"): 1.62,
}
PAPER_T4_P = {"P2P proximal (i=1)": 1e-4, "P2P distal (i=2)": 1e-3,
              "Circle S proximal (i=1)": 1e-5, "Circle S distal (i=2)": 1e-5}  # "p <" bounds
PAPER_LATENCY = {"RSCC (H=4)": 28.0, "Monolithic LSTM": 48.0}  # ms, RTX 4070 (Sec. VI-C)

ENV1, ENV2 = "SoftPneumatic1Seg-v0", "SoftPneumatic2Seg-v0"


# ------------------------------------------------------------------------- simulation
def effects_for(cfg: "Config", n_segments: int, crosstalk: bool):
    """The benchmark's effects: hysteresis (width from the config) and, for two segments,
    crosstalk with its defaults."""
    hyst = ({} if cfg.hysteresis_bar is None
            else {"width_bar": [float(cfg.hysteresis_bar)] * n_segments})
    return {"hysteresis": hyst, **({"crosstalk": {}} if crosstalk else {})}


def make_sim(n_segments: int, effects):
    from softenvs.envs.base import parse_effects
    from softenvs.robots.pneumatic.spec import RobotSpec, one_segment
    from softenvs.sim.simulator import Simulator

    robot = RobotSpec() if n_segments == 2 else one_segment()
    return Simulator(robot, parse_effects(effects, robot))


def make_env(env_id: str, effects):
    import gymnasium as gym

    import softenvs  # noqa: F401  (registers the envs)

    return gym.make(env_id, effects=effects, max_episode_steps=10 ** 9)


def reachable_targets(sim, n: int, seed: int, segments=None) -> np.ndarray:
    """(n, n_tips, 3) mm: tips reached by n protocol commands applied in sequence from rest."""
    from softenvs.replay import protocol_commands

    rng = np.random.default_rng(seed)
    U = protocol_commands(sim.robot.n_segments, n, sim.robot.p_max, rng, segments)
    sim.reset(np.random.default_rng(seed))
    out = []
    for u in U:
        sim.command(u)
        sim.advance(2.0)
        out.append(sim.measure(noise=False) * 1e3)
    return np.array(out)


def execute(env, Q: np.ndarray, seed: int = 0) -> np.ndarray:
    """Reset to rest, send the commands Q (T, nu) bar one quasi-static step each; returns the
    measured tip positions (T, n_tips, 3) mm."""
    env.reset(seed=seed)
    n_tips = env.unwrapped.robot.n_segments
    out = []
    for q in Q:
        obs, *_ = env.step(np.clip(q, 0.0, env.unwrapped.robot.p_max).astype(np.float32))
        out.append(np.stack([obs[7 * i:7 * i + 3] for i in range(n_tips)]) * 1e3)
    return np.array(out)


def workspace_radius(xy: np.ndarray, sectors: int = 12) -> float:
    """Inscribed radius (mm) of a set of planar points about the origin: the smallest, over
    angular sectors, of the 95th-percentile radius in the sector."""
    ang = np.arctan2(xy[:, 1], xy[:, 0])
    rad = np.linalg.norm(xy, axis=1)
    idx = ((ang + np.pi) / (2 * np.pi) * sectors).astype(int) % sectors
    return float(min(np.percentile(rad[idx == s], 95) if np.any(idx == s) else 0.0
                     for s in range(sectors)))


def trajectory_shapes(radius_ws: float, n_total: int, rng) -> list[np.ndarray]:
    """Circles (CW, CCW) and a rectangle, the paper's 8 mm circle and 10 x 4 mm rectangle scaled
    so the circle radius is 0.55 of the workspace's inscribed radius, each at a random origin
    inside the workspace; n_total points in all."""
    r = 0.55 * radius_ws
    n_c = n_total // 3
    n_r = n_total - 2 * n_c
    room = max(radius_ws - r, 0.0) * 0.8

    def origin():
        a, d = rng.uniform(0, 2 * np.pi), room * np.sqrt(rng.uniform())
        return d * np.array([np.cos(a), np.sin(a)])

    shapes = []
    for direction in (-1.0, 1.0):  # clockwise, anticlockwise
        t = direction * 2 * np.pi * np.arange(n_c) / n_c
        shapes.append(origin() + r * np.stack([np.cos(t), np.sin(t)], axis=1))
    w, h = 1.25 * r, 0.5 * r  # the paper's 10 x 4 mm for an 8 mm circle
    corners = np.array([[-w, -h], [w, -h], [w, h], [-w, h], [-w, -h]]) / 2
    per = np.r_[0, np.cumsum(np.linalg.norm(np.diff(corners, axis=0), axis=1))]
    s = np.linspace(0, per[-1], n_r, endpoint=False)
    rect = np.stack([np.interp(s, per, corners[:, 0]), np.interp(s, per, corners[:, 1])], axis=1)
    shapes.append(origin() * 0.5 + rect)
    return shapes


# ------------------------------------------------------------------------------ rows
def _row(method, setting, metric, ours, paper=None, ci=None):
    return {"method": method, "setting": setting, "metric": metric,
            "ours": None if ours is None else float(ours),
            "paper": None if paper is None else float(paper),
            **({"_ci": [float(ci[0]), float(ci[1])]} if ci is not None else {})}


def _err_row(method, setting, err, paper=None):
    from softenvs.agents.common.metrics import rmse_ci

    r, lo, hi = rmse_ci(err)
    return _row(method, setting, "rmse_mm", r, paper, (lo, hi))


# ------------------------------------------------------------------------------ table3
def table3(cfg: Config, verbose: bool) -> list[dict]:
    from softenvs.agents.common.metrics import euclidean
    from softenvs.agents.seed000 import FNN, GaussianProcess, GeometricIK, SequenceIK
    from softenvs.replay import synth

    effects = effects_for(cfg, 1, crosstalk=False)
    sim = make_sim(1, effects)
    log = synth(sim, ENV1, cfg.n_train, seed=cfg.seed)
    env = make_env(ENV1, effects)
    # evaluation targets (absolute mm): P2P from other random commands, shapes in the workspace
    p2p_abs = reachable_targets(make_sim(1, effects), cfg.n_p2p, seed=cfg.seed + 1000)[:, 0]
    models = []
    for arch, ep in (("lstm", cfg.epochs_lstm), ("transformer", cfg.epochs_transformer)):
        for inp, m in (("X", 0), ("U", 0), ("U", 1), ("U", 2), ("U", 3)):
            name = "LSTM" if arch == "lstm" else "Transformer"
            models.append((name, f"{m} ({inp})",
                           SequenceIK(arch=arch, input=inp, m=m, epochs=ep,
                                      random_state=cfg.seed, verbose=verbose)))
    models += [("GP", "0 (X)", GaussianProcess(n_restarts=cfg.gp_restarts, random_state=cfg.seed)),
               ("FNN", "0 (X)", FNN(epochs=cfg.epochs_fnn, random_state=cfg.seed,
                                    verbose=verbose)),
               ("Geometric", "0 (X)", GeometricIK(random_state=cfg.seed))]
    rows = []
    shapes = None
    for name, setting, est in models:
        t0 = time.time()
        est.fit(log)
        note(f"table3: fitted {name} m={setting} in {time.time() - t0:.0f} s")
        rest = est.rest_[est.role_][:2]
        if shapes is None:
            train_xy = log.pos[est.role_][:, :2] - rest
            shapes = trajectory_shapes(workspace_radius(train_xy), cfg.n_traj,
                                       np.random.default_rng(cfg.seed + 2000))
        p2p = est.to_rel(p2p_abs)
        P = execute(env, est.predict_path(p2p))[:, 0, :2] - rest
        rows.append(_err_row(name, f"P2P m={setting}", euclidean(P, p2p),
                             PAPER_T3.get((name, "P2P", setting))))
        errs = []
        for shape in shapes:
            P = execute(env, est.predict_path(shape))[:, 0, :2] - rest
            errs.append(euclidean(P, shape))
        rows.append(_err_row(name, f"Trajectory m={setting}", np.concatenate(errs),
                             PAPER_T3.get((name, "Trajectory", setting))))
    return rows


# ------------------------------------------------------------------------------ table4
def two_segment_logs(cfg: Config):
    from softenvs.replay import synth

    sim = make_sim(2, effects_for(cfg, 2, crosstalk=True))
    lp = synth(sim, ENV2, cfg.n_train, seed=cfg.seed + 1, segments=[0])
    ld = synth(sim, ENV2, cfg.n_train, seed=cfg.seed + 2, segments=[1])
    lb = synth(sim, ENV2, cfg.n_two_seg or 2 * cfg.n_train, seed=cfg.seed + 3)
    return lp, ld, lb


def table4(cfg: Config, verbose: bool) -> list[dict]:
    from softenvs.agents.common.metrics import euclidean, paired_t
    from softenvs.agents.seed000 import RSCC, CCGeometric, CCRedundantIK, Geometry, MonolithicLSTM
    from softenvs.agents.seed000.cc import bend_angle

    effects = effects_for(cfg, 2, crosstalk=True)
    lp, ld, lb = two_segment_logs(cfg)
    rscc = RSCC(m=2, H=4, epochs=cfg.epochs_lstm, random_state=cfg.seed, verbose=verbose)
    t0 = time.time()
    rscc.fit([lp, ld])
    note(f"table4: fitted RSCC (4 models) in {time.time() - t0:.0f} s")
    mono = MonolithicLSTM(m=2, epochs=cfg.epochs_lstm, random_state=cfg.seed, verbose=verbose)
    t0 = time.time()
    mono.fit([lp, ld, lb])
    note(f"table4: fitted the monolithic LSTM in {time.time() - t0:.0f} s")
    ccg = CCGeometric(random_state=cfg.seed).fit([lp, ld])
    env = make_env(ENV2, effects)
    rest1, rest2 = rscc.rest_["proximal_tip"][:2], rscc.rest_["distal_tip"][:2]

    def run(Q, Z, targets):
        P = execute(env, Q)
        return euclidean(P[:, 0, :2] - rest1, Z[:, :2]), euclidean(P[:, 1, :2] - rest2, targets)

    rows = []
    # point-to-point: reachable random distal targets, one optimiser output shared by all
    tg_abs = reachable_targets(make_sim(2, effects), cfg.n_p2p_2seg, seed=cfg.seed + 1000)
    targets = rscc.to_rel(tg_abs[:, 1])
    Z = rscc.segment_targets(targets)
    # S-shaped circles: distal radius R, proximal radius r set through theta_1,max (eq. 6)
    g = Geometry(*rscc.geometry)
    circles = []
    for r_prox, R in ((2.0, 4.5), (2.5, 4.5)):
        t = 2 * np.pi * np.arange(cfg.n_circle) / cfg.n_circle
        tgt = R * np.stack([np.cos(t), np.sin(t)], axis=1)
        ik = CCRedundantIK((float(bend_angle(r_prox, g.L1)), rscc.theta_max_[1]), s_shape=True,
                           geometry=g)
        circles.append((tgt, ik.solve_path(tgt)))
    settings = [("P2P", [(targets, Z)]), ("Circle S", circles)]
    for label, cases in settings:
        errs = {}
        for method, fn in (("RSCC", lambda z: rscc.predict_path(z=z)),
                           ("LSTM", lambda z: mono.predict_path(z)),
                           ("CC+", lambda z: ccg.predict_path(z=z))):
            e1, e2 = [], []
            for tgt, z in cases:
                a, b = run(fn(z), z, tgt)
                e1.append(a)
                e2.append(b)
            errs[method] = (np.concatenate(e1), np.concatenate(e2))
        for i, seg in ((0, "proximal (i=1)"), (1, "distal (i=2)")):
            setting = f"{label} {seg}"
            for method in ("RSCC", "LSTM", "CC+"):
                rows.append(_err_row(method, setting, errs[method][i],
                                     PAPER_T4.get((method, setting))))
            _, p = paired_t(errs["RSCC"][i], errs["LSTM"][i])
            rows.append(_row("RSCC vs LSTM", setting, "p_value (paired t)", p,
                             PAPER_T4_P.get(setting)))
    return rows


# ----------------------------------------------------------------------------- latency
def _per_command_ms(fn, n_cmd: int, reps: int) -> float:
    """Median over reps of the mean time (ms) per command of fn(k) for k in range(n_cmd)."""
    times = []
    for _ in range(max(1, reps)):
        t0 = time.perf_counter()
        for k in range(n_cmd):
            fn(k)
        times.append((time.perf_counter() - t0) / n_cmd * 1e3)
    return float(np.median(times))


def latency(cfg: Config, verbose: bool) -> list[dict]:
    import torch

    from softenvs.agents.seed000 import (FNN, RSCC, CCGeometric, GaussianProcess, GeometricIK,
                                MonolithicLSTM, SequenceIK)
    from softenvs.replay import synth

    torch.set_num_threads(1)
    # timing does not depend on the weights: every net is trained for one epoch
    log1 = synth(make_sim(1, effects_for(cfg, 1, False)), ENV1, cfg.n_train, seed=cfg.seed)
    lp, ld, lb = two_segment_logs(cfg)
    rng = np.random.default_rng(cfg.seed)
    n_cmd = 20
    path1 = rng.uniform(-2, 2, (n_cmd, 2))
    path2 = rng.uniform(-6, 6, (n_cmd, 2))
    rows = []
    single = [("LSTM m=2 (U)", SequenceIK(arch="lstm", m=2, epochs=1, verbose=verbose)),
              ("Transformer m=2 (U)", SequenceIK(arch="transformer", m=2, epochs=1,
                                                 verbose=verbose)),
              ("GP m=0 (X)", GaussianProcess(n_restarts=0, max_iter=20)),
              ("FNN m=0 (X)", FNN(epochs=1, verbose=verbose)),
              ("Geometric m=0 (X)", GeometricIK())]
    for name, est in single:
        est.fit(log1)

        def step(k, est=est):
            est.predict_path(path1[k:k + 1], history=path1[max(0, k - 4):k])

        rows.append(_row(name, "single segment, per command", "latency_ms",
                         _per_command_ms(step, n_cmd, cfg.latency_reps)))
    rscc = RSCC(m=2, H=4, epochs=1, verbose=verbose).fit([lp, ld])
    mono = MonolithicLSTM(m=2, epochs=1, verbose=verbose).fit([lp, ld, lb])
    ccg = CCGeometric().fit([lp, ld])
    cc = rscc.cc_solver()
    Z = rscc.segment_targets(path2)

    def streaming(make_step):
        """ms per command of a fresh online controller fed path2 one target at a time."""
        times = []
        for _ in range(max(1, cfg.latency_reps // 5)):
            step = make_step()
            t0 = time.perf_counter()
            for k in range(n_cmd):
                step(k)
            times.append((time.perf_counter() - t0) / n_cmd * 1e3)
        return float(np.median(times))

    def rscc_step(use_z):
        st = rscc.stream()
        return (lambda k: st.command(z=Z[k])) if use_z else (lambda k: st.command(path2[k]))

    def solver_step(then):
        prev = {"z": None, "hist": []}

        def step(k):
            z = cc.solve(path2[k], z0=prev["z"]).Z
            prev["z"] = z
            then(z, prev["hist"])
            prev["hist"].append(z)
        return step

    def mono_then(z, hist):
        mono.predict_path(z[None], history=np.array(hist[-3:]) if hist else None)

    rows.append(_row("RSCC (H=4)", "two segments, CC optimisation included", "latency_ms",
                     streaming(lambda: rscc_step(False)), PAPER_LATENCY["RSCC (H=4)"]))
    rows.append(_row("RSCC (H=4)", "two segments, models only", "latency_ms",
                     streaming(lambda: rscc_step(True))))
    rows.append(_row("Monolithic LSTM", "two segments, CC optimisation included", "latency_ms",
                     streaming(lambda: solver_step(mono_then)),
                     PAPER_LATENCY["Monolithic LSTM"]))
    rows.append(_row("CC+", "two segments, CC optimisation included", "latency_ms",
                     streaming(lambda: solver_step(lambda z, h: ccg.predict_path(z=z[None])))))
    rows.append(_row("CC optimisation (eq. 6)", "two segments", "latency_ms",
                     streaming(lambda: solver_step(lambda z, h: None))))
    return rows


__all__ = ["table3", "table4", "latency", "effects_for", "make_sim", "make_env", "reachable_targets",
           "execute", "workspace_radius", "trajectory_shapes", "two_segment_logs", "PAPER_T3",
           "PAPER_T4", "PAPER_T4_P", "PAPER_LATENCY", "ENV1", "ENV2"]
