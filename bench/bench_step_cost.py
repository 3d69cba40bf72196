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
in forwards are comparable across machines and loads; steps/s are not.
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


def _fwd_time(m, d, n: int) -> float:
    t = time.perf_counter()
    for _ in range(n):
        mujoco.mj_forward(m, d)
    return (time.perf_counter() - t) / n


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
            t = time.perf_counter()
            for a in acts:
                env.step(a)
            ts = (time.perf_counter() - t) / len(acts)
            f1 = _fwd_time(m, d, n_fwd)
            t = time.perf_counter()
            for a in acts:
                raw._advance_backend(np.asarray(a, float))
            tr = (time.perf_counter() - t) / len(acts)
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
    a = ap.parse_args()
    rows = []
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
    if a.json:
        meta = {"load_average": os.getloadavg(), "cpus": os.cpu_count(),
                "machine": platform.platform(), "mujoco": mujoco.__version__,
                "argv": vars(a)}
        with open(a.json, "w") as f:
            json.dump({"meta": meta, "results": rows}, f, indent=1)


if __name__ == "__main__":
    main()
