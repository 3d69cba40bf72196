"""Cost of ``env.step`` in ``mj_forward`` calls of the env's own model, every effect on.

Run by hand: ``python bench/bench_step_cost.py [--steps N] [--dyn-steps N] [--envs ID ...]
[--json FILE]``. For every registered env and both step modes it makes the env through
``gym.make`` with ``effects="all"`` (in dynamic mode without the effects the env refuses there)
and times, interleaved in blocks so that machine load hits both alike:

- ``mujoco.mj_forward`` on the env's own model (a separate MjData at the env's current pose);
- ``env.step`` with seeded random actions (wrappers, observation and info included);
- the raw simulator: the env's ``_advance_backend`` alone (command, settle, solve; no action
  check, observation or info).

Each block gives a ratio (step time / forward time); the table shows medians over blocks. Costs
in forwards are comparable across machines and loads; steps/s are not. ``--clock cpu`` times
with the process's CPU time instead of the wall clock (on a machine shared with other jobs the
wall clock also counts the time the process waits for a core). ``--breakdown`` adds, for the
pneumatic envs (the flagship's ``SoftPneumaticEnv.step``), the cost of each stage of the
quasi-static step in forwards, timed stage by stage on the same steps.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time

import gymnasium as gym
import mujoco
import numpy as np

import softenvs  # noqa: F401  (registers the envs)
from softenvs.registration import ENVS


def _effects_for(env_id: str, mode: str):
    """effects="all" where the env takes it in this mode, else every effect it accepts alone."""
    try:
        gym.make(env_id, effects="all", step_mode=mode).close()
        return "all", None
    except ValueError:
        pass
    from softenvs.effects import registry_for

    probe = gym.make(env_id).unwrapped
    names = list(registry_for(probe.robot.kind))
    probe.close()
    ok = []
    for n in names:
        try:
            gym.make(env_id, effects=[n], step_mode=mode).close()
            ok.append(n)
        except ValueError:
            pass
    return ok, [n for n in names if n not in ok]


CLOCK = time.perf_counter  # --clock cpu: time.process_time


def _fwd_time(m, d, n: int) -> float:
    t = CLOCK()
    for _ in range(n):
        mujoco.mj_forward(m, d)
    return (CLOCK() - t) / n


STAGES = ("action check", "command", "advance (delay, hysteresis, creep)", "effective pressures",
          "plant (stiffening, drift)", "static solve", "observation", "reward", "info")


def breakdown(env_id: str, n_steps: int, seed: int = 0) -> dict:
    """Cost of each stage of a quasi-static ``SoftPneumaticEnv.step`` (its code, stage by stage,
    on seeded random actions, effects="all"), in forwards of the env's model timed in blocks
    between the steps; medians over 10-step blocks. Only for the pneumatic envs."""
    env = gym.make(env_id, effects="all").unwrapped
    sim = env.sim
    space = env.action_space
    space.seed(seed)
    actions = [space.sample() for _ in range(n_steps)]
    env.reset(seed=seed)
    m = env.model
    d = mujoco.MjData(m)
    d.qpos[:] = env.data.qpos
    mujoco.mj_forward(m, d)
    n_fwd = max(20, int(0.01 / max(_fwd_time(m, d, 20), 1e-7)))
    per_block, since_reset = [], 0
    for i0 in range(0, n_steps, 10):
        acts = actions[i0:i0 + 10]
        if since_reset + len(acts) > 50:
            env.reset(seed=seed + i0)
            since_reset = 0
        f0 = _fwd_time(m, d, n_fwd)
        acc = np.zeros(len(STAGES))
        for a in acts:
            t = [CLOCK()]
            x = env._check_action(a)
            t.append(CLOCK())
            sim.command(x)
            t.append(CLOCK())
            sim.advance(env.settle_time)
            t.append(CLOCK())
            ctrl = sim.effective()
            t.append(CLOCK())
            sim._update_plant()
            t.append(CLOCK())
            # the rest of Simulator.solve_static (the skip key, the controls, the solver)
            key = (ctrl.tobytes(), sim.model.jnt_stiffness.tobytes())
            sim.data.ctrl[:] = ctrl
            sim.q = sim.solver.solve(sim.q)
            sim._last_key = key
            t.append(CLOCK())
            env._get_obs()
            t.append(CLOCK())
            _, terms = env._reward()
            t.append(CLOCK())
            _ = {**terms, **env._info()}
            t.append(CLOCK())
            acc += np.diff(t)
        since_reset += len(acts)
        f1 = _fwd_time(m, d, n_fwd)
        per_block.append(acc / len(acts) / (0.5 * (f0 + f1)))
    # untimed: the same steps again, counting the solver's MuJoCo residual passes (one mj_rne
    # each, finite-difference columns included) and its linearisations
    rne, calls = mujoco.mj_rne, [0]

    def counted(*args):
        calls[0] += 1
        return rne(*args)

    env.reset(seed=seed)
    lin, since_reset = 0, 0
    mujoco.mj_rne = counted
    try:
        for a in actions:
            if since_reset == 50:
                env.reset(seed=seed)
                since_reset = 0
            env.step(a)
            lin += sim.solver.linearisations
            since_reset += 1
    finally:
        mujoco.mj_rne = rne
    env.close()
    med = np.median(per_block, axis=0)
    return {"env": env_id, "steps": n_steps,
            "stages_forwards": {k: float(v) for k, v in zip(STAGES, med)},
            "sum_forwards": float(med.sum()),
            "residual_passes_per_step": calls[0] / n_steps,
            "linearisations_per_step": lin / n_steps}


def bench_env(env_id: str, mode: str, n_steps: int, block: int, seed: int = 0,
              without=()) -> dict:
    effects, refused = _effects_for(env_id, mode)
    if without:
        if effects == "all":
            probe = gym.make(env_id, effects="all").unwrapped
            effects = [e.name for e in probe.sim.effects]
            probe.close()
        effects = [n for n in effects if n not in without]
    env = gym.make(env_id, effects=effects, step_mode=mode)
    raw = gym.make(env_id, effects=effects, step_mode=mode).unwrapped
    u = env.unwrapped
    names = [e.name for e in u.sim.effects]
    space = env.action_space
    space.seed(seed)
    actions = [space.sample() for _ in range(n_steps)]
    env.reset(seed=seed)
    raw.reset(seed=seed)
    m = u.model
    d = mujoco.MjData(m)
    d.qpos[:] = u.data.qpos
    mujoco.mj_forward(m, d)
    n_fwd = max(20, int(0.01 / max(_fwd_time(m, d, 20), 1e-7)))  # ~10 ms of forwards a block
    ratios, raw_ratios, step_s, fwd_s = [], [], [], []
    since_reset = failed = 0
    for i0 in range(0, n_steps, block):
        acts = actions[i0:i0 + block]
        if since_reset + len(acts) > 50:  # episodes: reset outside the timed blocks
            env.reset(seed=seed + i0)
            raw.reset(seed=seed + i0)
            since_reset = 0
        try:
            f0 = _fwd_time(m, d, n_fwd)
            t = CLOCK()
            for a in acts:
                env.step(a)
            ts = (CLOCK() - t) / len(acts)
            f1 = _fwd_time(m, d, n_fwd)
            t = CLOCK()
            for a in acts:
                raw._advance_backend(np.asarray(a, float))
            tr = (CLOCK() - t) / len(acts)
            f2 = _fwd_time(m, d, n_fwd)
        except RuntimeError:  # a command the solver cannot reach (DTPM singularities): not timed
            failed += 1
            since_reset = 51
            continue
        since_reset += len(acts)
        ratios.append(ts / (0.5 * (f0 + f1)))
        raw_ratios.append(tr / (0.5 * (f1 + f2)))
        step_s.append(ts)
        fwd_s.append(f1)
    env.close()
    raw.close()
    return {"env": env_id, "mode": mode, "effects": names, "refused": refused or [],
            "steps": n_steps, "failed_blocks": failed, "forward_us": 1e6 * float(np.median(fwd_s)),
            "steps_per_s": 1.0 / float(np.median(step_s)),
            "step_forwards": float(np.median(ratios)),
            "raw_sim_forwards": float(np.median(raw_ratios))}


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=200, help="quasi-static steps per env")
    ap.add_argument("--dyn-steps", type=int, default=20, help="dynamic steps per env")
    ap.add_argument("--block", type=int, default=10, help="steps per timed block")
    ap.add_argument("--envs", nargs="*", default=list(ENVS))
    ap.add_argument("--modes", nargs="*", default=["quasistatic", "dynamic"])
    ap.add_argument("--json", default=None, help="write the results here")
    ap.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                    help="wall: time.perf_counter (default); cpu: time.process_time")
    ap.add_argument("--breakdown", action="store_true",
                    help="also the cost of each stage of the pneumatic envs' quasi-static step")
    a = ap.parse_args()
    global CLOCK
    CLOCK = time.process_time if a.clock == "cpu" else time.perf_counter
    rows, parts = [], []
    print("| env | step mode | env.step cost (forwards) | raw sim cost (forwards) | steps/s "
          "| mj_forward (us) | effects |")
    print("|---|---|---|---|---|---|---|")
    for env_id in a.envs:
        for mode in a.modes:
            n = a.steps if mode == "quasistatic" else a.dyn_steps
            r = bench_env(env_id, mode, n, min(a.block, n))
            runs = [(r, "")]
            if mode == "quasistatic" and "dynamics" in r["effects"]:
                # `dynamics` makes the quasi-static step time-step the settle (its physics):
                # also the static solve's cost with every other effect
                runs.append((bench_env(env_id, mode, n, min(a.block, n), without=("dynamics",)),
                             " but dynamics"))
            for r, but in runs:
                rows.append(r)
                eff = f"all {len(r['effects'])}{but}" + (f" (not {', '.join(r['refused'])})"
                                                         if r["refused"] else "")
                if r["failed_blocks"]:
                    eff += f"; {r['failed_blocks']} block(s) untimed: solver raised"
                print(f"| {env_id} | {mode} | {r['step_forwards']:.1f} "
                      f"| {r['raw_sim_forwards']:.1f} | {r['steps_per_s']:.1f} "
                      f"| {r['forward_us']:.1f} | {eff} |", flush=True)
    if a.breakdown:
        for env_id in a.envs:
            if "SoftPneumatic" not in env_id or "quasistatic" not in a.modes:
                continue
            b = breakdown(env_id, a.steps)
            parts.append(b)
            print(f"\n{env_id} quasi-static step by stage (forwards, medians of 10-step blocks):")
            for k, v in b["stages_forwards"].items():
                print(f"  {k:36s} {v:5.1f}")
            print(f"  {'sum':36s} {b['sum_forwards']:5.1f}")
            print(f"  solver: {b['residual_passes_per_step']:.2f} MuJoCo residual passes and "
                  f"{b['linearisations_per_step']:.2f} linearisations per step (resets "
                  "included)", flush=True)
    if a.json:
        meta = {"load_average": os.getloadavg(), "cpus": os.cpu_count(),
                "machine": platform.platform(), "mujoco": mujoco.__version__,
                "argv": vars(a)}
        with open(a.json, "w") as f:
            json.dump({"meta": meta, "results": rows, "breakdown": parts}, f, indent=1)


if __name__ == "__main__":
    main()
