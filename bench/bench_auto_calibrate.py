"""Auto-calibration (``calibrate --effects auto``) on a log with hidden effects, with its cost.

Run by hand: ``python bench/bench_auto_calibrate.py --sim ours --hidden creep,hysteresis,crosstalk
--candidates creep,hysteresis,crosstalk,drift [--commands 100] [--seed 1] [--json F]``.

``--sim ours`` synthesises the log with softenvs' simulator, ``foreign`` with the independent one
of the tests (tests/foreign_sim.py, raw korn2026 EM format). Prints each round (the CLI's line),
the effects kept, and the CPU and wall time of the selection (one process); every fit's CPU time
and evaluations with ``--fits``. The tests run the pairs and the triple on both simulators
(tests/test_auto_calibrate.py ``RUNS``); this runs any case alone, with its cost.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import foreign_sim  # noqa: E402

from softenvs import fit as fitmod  # noqa: E402
from softenvs.autocal import round_line  # noqa: E402
from softenvs.diagnose import auto_calibrate, candidates_for  # noqa: E402
from softenvs.envs.base import parse_effects  # noqa: E402
from softenvs.logs import load_log  # noqa: E402
from softenvs.replay import synth  # noqa: E402
from softenvs.robots.pneumatic.spec import RobotSpec  # noqa: E402
from softenvs.sim.simulator import Simulator  # noqa: E402

ENV = "SoftPneumatic2Seg-v0"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sim", choices=["ours", "foreign"], default="ours")
    ap.add_argument("--hidden", required=True, help="comma-separated hidden effects")
    ap.add_argument("--candidates", help="comma-separated candidates (default: all nine)")
    ap.add_argument("--commands", type=int, default=100)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--fits", action="store_true", help="print every fit's cost")
    ap.add_argument("--json", type=Path, help="write rounds, kept effects and times here")
    a = ap.parse_args(argv)
    robot = RobotSpec()
    hidden = [h for h in a.hidden.split(",") if h]
    known = candidates_for(robot)
    cands = a.candidates.split(",") if a.candidates else known
    bad = [n for n in hidden + cands if n not in known]
    if bad:
        ap.error(f"unknown effect(s) {bad}; known: {known}")
    if a.sim == "ours":
        log = synth(Simulator(robot, parse_effects(hidden, robot)), ENV, a.commands, a.seed)
    else:
        log = load_log(foreign_sim.make_log(Path(tempfile.mkdtemp()) / "raw.csv", hidden,
                                            a.commands, a.seed))
    fits = []
    orig = fitmod.Calibrator.fit

    def timed(self, progress=None):  # every fit of the selection: effects, evaluations, CPU
        c = time.process_time()
        r = orig(self, progress)
        fits.append({"effects": list(self.effects_start), "fixed": sorted(self.fixed),
                     "evals": r.n_evals, "cpu_s": round(time.process_time() - c, 2)})
        if a.fits:
            print(f"  fit {fits[-1]}", flush=True)
        return r

    fitmod.Calibrator.fit = timed
    c0, w0 = time.process_time(), time.perf_counter()
    fit, rounds = auto_calibrate(log, ENV, robot, candidates=cands, processes=1)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    fitmod.Calibrator.fit = orig
    for r in rounds:
        print(round_line(r))
    kept = sorted(e.name for e in fit.effects)
    print(f"{a.sim}, hidden {'+'.join(hidden)}: final model {'+'.join(kept) or 'nominal'} "
          f"({'all hidden, nothing else' if kept == sorted(hidden) else 'NOT the hidden set'}); "
          f"{len(fits)} fits, CPU {cpu:.0f} s, wall {wall:.0f} s, {platform.machine()}")
    if a.json:
        a.json.write_text(json.dumps({
            "sim": a.sim, "hidden": hidden, "candidates": cands, "commands": a.commands,
            "seed": a.seed, "kept": kept, "rounds": rounds, "fits": fits,
            "cpu_s": round(cpu, 1), "wall_s": round(wall, 1)}, indent=1, default=float))
    return 0 if kept == sorted(hidden) else 1


if __name__ == "__main__":
    sys.exit(main())
