"""Diagnosis on hidden-effect logs (ours and the foreign simulator's) and on the real logs.

Run by hand: ``python bench/bench_diagnosis.py [--commands 150] [--real] [--timing 500]``.
Prints markdown tables of held-out RMSE (mm) before and after adding the top-ranked effect, the
rank of the hidden effect, and the wall time of each diagnose (2 processes).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import foreign_sim  # noqa: E402

from softenvs.diagnose import candidates_for, diagnose  # noqa: E402
from softenvs.envs.base import parse_effects  # noqa: E402
from softenvs.fit import fit_model  # noqa: E402
from softenvs.logs import load_log  # noqa: E402
from softenvs.replay import synth  # noqa: E402
from softenvs.robots.pneumatic.spec import RobotSpec  # noqa: E402
from softenvs.sim.simulator import Simulator  # noqa: E402

ENV = "SoftPneumatic2Seg-v0"
REAL = Path(__file__).resolve().parents[2] / "shared" / "data" / "korn2026"


def row(log, hidden):
    t = time.perf_counter()
    doc, _ = diagnose(log, ENV, RobotSpec())
    dt = time.perf_counter() - t
    names = [r["effect"] for r in doc["ranking"]]
    top = doc["ranking"][0]
    rank = names.index(hidden) + 1 if hidden in names else "-"
    return (f"{doc['baseline']['heldout_rmse_mm']:.3f} -> {top['heldout_rmse_mm']:.3f} "
            f"({top['effect']}, {100 * top['improvement']:.0f} %)", rank, dt, doc)


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--commands", type=int, default=150)
    ap.add_argument("--real", action="store_true", help="also the korn2026 logs (slow)")
    ap.add_argument("--only", default=None, help="comma-separated effects")
    ap.add_argument("--timing", type=int, default=0, metavar="N",
                    help="only time one diagnose of an N-command log (hidden creep), all "
                         "candidates, 2 processes")
    a = ap.parse_args()
    if a.timing:
        robot = RobotSpec()
        log = synth(Simulator(robot, parse_effects(["creep"], robot)), ENV, a.timing, 3)
        t = time.perf_counter()
        doc, _ = diagnose(log, ENV, robot)
        print(f"diagnose of {a.timing} commands, {len(log)} samples, "
              f"{len(doc['ranking'])} candidates: {time.perf_counter() - t:.0f} s; top "
              f"{doc['ranking'][0]['effect']} ({doc['baseline']['heldout_rmse_mm']:.3f} -> "
              f"{doc['ranking'][0]['heldout_rmse_mm']:.3f} mm)")
        return
    robot = RobotSpec()
    effects = a.only.split(",") if a.only else candidates_for(robot)
    print("| hidden | ours: nominal -> top (mm) | rank | s | foreign: nominal -> top (mm) "
          "| rank | s | noise floor (mm) |")
    print("|---|---|---|---|---|---|---|---|")
    tmp = Path(tempfile.mkdtemp())
    for e in effects:
        own = synth(Simulator(robot, parse_effects([e], robot)), ENV, a.commands, 1)
        r1, k1, t1, d1 = row(own, e)
        flog = load_log(foreign_sim.make_log(tmp / f"{e}.csv", [e], a.commands, 2))
        r2, k2, t2, d2 = row(flog, e)
        print(f"| {e} | {r1} | {k1} | {t1:.0f} | {r2} | {k2} | {t2:.0f} | "
              f"{d1['noise_floor_mm']:.3f} / {d2['noise_floor_mm']:.3f} |", flush=True)
    if not a.real:
        return
    print("\n| log | samples | diagnose s | ranking | tip | nominal | calibrated (mm) |")
    print("|---|---|---|---|---|---|---|")
    for tag in ("D", "P"):
        f = sorted(REAL.glob(f"*{tag}.csv"))[0]
        log = load_log(f)
        t = time.perf_counter()
        doc, ex = diagnose(log, ENV, robot)
        dt = time.perf_counter() - t
        rank = ", ".join(r["effect"] for r in doc["ranking"][:3])
        cal = fit_model(log, ENV, robot, {"creep": {}, "delay": {}, "hysteresis": {},
                                          "crosstalk": {}})
        for tip in ("distal_tip", "proximal_tip"):
            print(f"| {tag} | {len(log)} | {dt:.0f} | {rank} | {tip} | "
                  f"{ex['base'].per_sensor_heldout_rmse_mm[tip]:.3f} | "
                  f"{cal.per_sensor_heldout_rmse_mm[tip]:.3f} |", flush=True)


if __name__ == "__main__":
    main()
