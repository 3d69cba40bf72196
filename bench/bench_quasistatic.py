"""Quasi-static commands per second vs naive time-stepping through the settle time.

Run by hand: ``python bench/bench_quasistatic.py [--commands N] [--naive N]``. Both paths use the
same MjModel and every effect of the robot; the naive path steps the physics for ``settle_time``
(2 s) per command. Prints both rates, their ratio and the largest tip disagreement (mm).

A second table runs every registered env through Gymnasium: ``step_mode="quasistatic"`` against
``step_mode="dynamic"`` with ``control_period = settle_time`` (naive time-stepping of the same env,
every effect of the robot on except ``dynamics``, which by definition time-steps; no measurement
noise), the same seeded actions, and the largest observation difference (in the observation's own
units: m for positions, V for sensor voltages).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from softenvs.envs.base import parse_effects
from softenvs.robots.pneumatic.spec import RobotSpec, one_segment
from softenvs.sim.simulator import Simulator


def bench(robot, n_fast: int, n_naive: int, settle: float = 2.0):
    rng = np.random.default_rng(0)
    P = rng.uniform(0, robot.p_max, (max(n_fast, n_naive), robot.n_chambers))
    fast = Simulator(robot, parse_effects("all", robot))
    naive = Simulator(robot, parse_effects("all", robot))
    t = time.perf_counter()
    yf = []
    for p in P[:n_fast]:
        fast.command(p)
        fast.advance(settle)
        yf.append(fast.measure(noise=False))
    rate_fast = n_fast / (time.perf_counter() - t)
    t = time.perf_counter()
    yn = []
    for p in P[:n_naive]:
        naive.step_dynamic(p, settle)
        yn.append(naive.tip_poses()[0])
    rate_naive = n_naive / (time.perf_counter() - t)
    err_mm = 1e3 * np.abs(np.array(yf[:n_naive]) - np.array(yn)).max()
    # the cheapest possible naive path: MuJoCo stepping alone (constant controls, no effects)
    import mujoco

    m, d = naive.model, naive.data
    nstep = int(round(settle / m.opt.timestep))
    t = time.perf_counter()
    for p in P[:n_naive]:
        d.ctrl[:] = p
        mujoco.mj_step(m, d, nstep)
    rate_bare = n_naive / (time.perf_counter() - t)
    return rate_fast, rate_naive, rate_bare, err_mm


def bench_env(env_id: str, n_fast: int, n_naive: int):
    import gymnasium as gym

    import softenvs  # noqa: F401  (registers the envs)

    from softenvs.effects import registry_for

    probe = gym.make(env_id).unwrapped
    # every effect but `dynamics`, which by definition makes the quasi-static step time-step
    effects = [n for n in registry_for(probe.robot.kind) if n != "dynamics"]
    if getattr(probe.robot, "n_segments", 2) < 2:
        effects = [n for n in effects if n != "crosstalk"]
    probe.close()
    usable = []
    for n in effects:  # an env may refuse an effect in dynamic mode (DTPM: compliance)
        try:
            gym.make(env_id, effects=[n], step_mode="dynamic").close()
            usable.append(n)
        except ValueError:
            pass
    effects = usable
    kw = {"effects": effects, "noise": False}
    fast = gym.make(env_id, **kw).unwrapped
    settle = fast.settle_time
    naive = gym.make(env_id, step_mode="dynamic", control_period=settle, **kw).unwrapped
    space = fast.action_space
    space.seed(0)
    A = [space.sample() for _ in range(max(n_fast, n_naive))]
    fast.reset(seed=1)
    t = time.perf_counter()
    of = [fast.step(a)[0] for a in A[:n_fast]]
    rate_fast = n_fast / (time.perf_counter() - t)
    naive.reset(seed=1)
    t = time.perf_counter()
    on = [naive.step(a)[0] for a in A[:n_naive]]
    rate_naive = n_naive / (time.perf_counter() - t)
    diff = np.abs(np.array(of[:n_naive]) - np.array(on)).max()
    fast.close()
    naive.close()
    return rate_fast, rate_naive, diff, effects


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--commands", type=int, default=3000)
    ap.add_argument("--naive", type=int, default=30)
    a = ap.parse_args()
    print("| robot | quasi-static cmd/s | naive cmd/s (effects per step) | ratio "
          "| bare mj_step cmd/s | ratio | max tip diff (mm) |")
    print("|---|---|---|---|---|---|---|")
    for name, robot in (("SoftPneumatic2Seg-v0", RobotSpec()), ("SoftPneumatic1Seg-v0", one_segment())):
        f, n, b, e = bench(robot, a.commands, a.naive)
        print(f"| {name} | {f:.0f} | {n:.1f} | {f / n:.0f}x | {b:.1f} | {f / b:.0f}x | {e:.5f} |")
    from softenvs.registration import ENVS

    print()
    print("| env (gym.make, all effects but dynamics) | quasi-static steps/s | dynamic steps/s "
          "(control_period = settle_time) | ratio | max obs diff | effects on |")
    print("|---|---|---|---|---|---|")
    for env_id in ENVS:
        f, n, e, eff = bench_env(env_id, max(a.commands // 10, 50), max(a.naive // 3, 5))
        print(f"| {env_id} | {f:.0f} | {n:.2f} | {f / n:.0f}x | {e:.2g} | {', '.join(eff)} |")


if __name__ == "__main__":
    main()
