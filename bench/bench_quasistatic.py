"""Quasi-static commands per second vs naive time-stepping through the settle time.

Run by hand: ``python bench/bench_quasistatic.py [--commands N] [--naive N]``. Both paths use the
same MjModel and every effect of the robot; the naive path steps the physics for ``settle_time``
(2 s) per command. Prints both rates, their ratio and the largest tip disagreement (mm).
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


if __name__ == "__main__":
    main()
