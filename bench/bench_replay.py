"""Cost of one fit evaluation: a warm-started static replay of a flagship log.

Run by hand: ``python bench/bench_replay.py [--effects creep,hysteresis] [--commands 100]
[--reps 20]``. Every evaluation of a fit (softenvs.fit.Calibrator) replays the whole log with
``replay_static`` from the previous replay's equilibria; this times that replay (a new
Simulator, the solves warm-started at equilibria perturbed by 1e-4, ``FIT_TOL``) in CPU ms and
in flagship ``mj_forward`` calls timed in the same run (blocks before and after, medians), so that
machine load cancels. To compare two checkouts, run it with each one first on ``PYTHONPATH``,
alternating.
"""

from __future__ import annotations

import argparse
import statistics
import time

import mujoco

import softenvs
from softenvs.envs.base import parse_effects
from softenvs.fit import FIT_TOL
from softenvs.replay import replay_static, synth
from softenvs.robots.pneumatic.spec import RobotSpec
from softenvs.sim.simulator import Simulator

ENV = "SoftPneumatic2Seg-v0"


def forward_ms(sim, n: int = 2000) -> float:
    """CPU ms of one mj_forward of the flagship's model."""
    c = time.process_time()
    for _ in range(n):
        mujoco.mj_forward(sim.model, sim.data)
    return (time.process_time() - c) / n * 1e3


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--effects", default="creep,hysteresis")
    ap.add_argument("--commands", type=int, default=100)
    ap.add_argument("--reps", type=int, default=20)
    a = ap.parse_args(argv)
    robot = RobotSpec()
    names = [n for n in a.effects.split(",") if n]
    effects = parse_effects(names, robot)
    log = synth(Simulator(robot, effects), ENV, a.commands, 1)
    _, Q = replay_static(Simulator(robot, effects), log.t, log.u, None, FIT_TOL)
    warm = Q * (1 + 1e-4)
    ref = Simulator(robot, [])
    fwd, rep = [], []
    for _ in range(5):
        fwd.append(forward_ms(ref))
        c = time.process_time()
        for _ in range(a.reps):
            replay_static(Simulator(robot, effects), log.t, log.u, warm, FIT_TOL)
        rep.append((time.process_time() - c) / a.reps * 1e3)
    fwd.append(forward_ms(ref))
    f, r = statistics.median(fwd), statistics.median(rep)
    print(f"softenvs {softenvs.__file__}: {len(log)} samples, effects {'+'.join(names) or 'none'}:"
          f" replay {r:.1f} ms CPU = {r / f:.0f} forwards ({r / f / len(log):.2f} per sample); "
          f"one forward {1e3 * f:.1f} us")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
