"""Diagnosis on hidden-effect logs (ours and the foreign simulator's) and on the real logs.

Run by hand: ``python bench/bench_diagnosis.py [--commands 150] [--real] [--timing 500]``.
Prints markdown tables of held-out RMSE (mm) before and after adding the top-ranked effect, the
rank of the hidden effect, and the wall time of each diagnose (2 processes).

``--timing N [--json F]``: one diagnose of an N-command log (hidden creep, all candidates, 2
processes), its wall time and the same time in flagship ``mj_forward`` calls (the flagship's own
model, timed in blocks before and after the diagnose in the same run, medians: machine load
cancels), the CPU time of the main process and of the candidate workers, and the ranking.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import foreign_sim  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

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


def forward_s(sim, blocks: int = 15, per_block: int = 2000) -> list[float]:
    """Seconds per ``mj_forward`` of the flagship's model at a bent pose, one value per block."""
    m, d = sim.model, mujoco.MjData(sim.model)
    d.qpos[:] = sim.data.qpos
    out = []
    for _ in range(blocks):
        t = time.perf_counter()
        for _ in range(per_block):
            mujoco.mj_forward(m, d)
        out.append((time.perf_counter() - t) / per_block)
    return out


def timing(n_commands: int, processes: int = 2, out: str | None = None) -> dict:
    """Wall time of one diagnose in seconds and in flagship forwards (module docstring)."""
    robot = RobotSpec()
    sim = Simulator(robot, parse_effects(["creep"], robot))
    log = synth(sim, ENV, n_commands, 3)
    f0 = forward_s(sim)
    c0, w0 = time.process_time(), time.perf_counter()
    doc, ex = diagnose(log, ENV, robot, processes=processes)
    wall, cpu_main = time.perf_counter() - w0, time.process_time() - c0
    f1 = forward_s(sim)
    t_fwd = 0.5 * (float(np.median(f0)) + float(np.median(f1)))
    cpu_workers = float(sum(getattr(f, "cpu_s", 0.0) for f in ex["fits"].values()))
    res = {"commands": n_commands, "samples": len(log), "candidates": len(doc["ranking"]),
           "processes": processes, "wall_s": wall, "forward_us": 1e6 * t_fwd,
           "forward_us_before": 1e6 * float(np.median(f0)),
           "forward_us_after": 1e6 * float(np.median(f1)),
           "wall_forwards": wall / t_fwd, "cpu_main_s": cpu_main,
           "cpu_workers_s": cpu_workers,
           "cpu_s": {n: f.cpu_s for n, f in ex["fits"].items()},
           "baseline_heldout_rmse_mm": doc["baseline"]["heldout_rmse_mm"],
           "ranking": [[r["effect"], r["heldout_rmse_mm"]] for r in doc["ranking"]],
           "n_evals": {"base": ex["base"].n_evals,
                       **{n: f.n_evals for n, f in ex["fits"].items()}},
           "load_average": os.getloadavg(), "cpus": os.cpu_count(),
           "machine": platform.platform(), "mujoco": mujoco.__version__}
    print(f"diagnose of {n_commands} commands, {len(log)} samples, {res['candidates']} "
          f"candidates, {processes} processes: {wall:.1f} s wall = {res['wall_forwards'] / 1e6:.2f} "
          f"million flagship forwards ({res['forward_us']:.2f} us each); CPU main {cpu_main:.1f} s, "
          f"workers {cpu_workers:.1f} s; top {doc['ranking'][0]['effect']} "
          f"({doc['baseline']['heldout_rmse_mm']:.3f} -> "
          f"{doc['ranking'][0]['heldout_rmse_mm']:.3f} mm); load {os.getloadavg()[0]:.1f}")
    if out:
        with open(out, "w") as f:
            json.dump(res, f, indent=1)
    return res


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--commands", type=int, default=150)
    ap.add_argument("--real", action="store_true", help="also the korn2026 logs (slow)")
    ap.add_argument("--only", default=None, help="comma-separated effects")
    ap.add_argument("--timing", type=int, default=0, metavar="N",
                    help="only time one diagnose of an N-command log (hidden creep), all "
                         "candidates, 2 processes; wall time also in flagship forwards")
    ap.add_argument("--processes", type=int, default=2, help="with --timing")
    ap.add_argument("--json", default=None, help="with --timing: write the result here")
    a = ap.parse_args()
    if a.timing:
        timing(a.timing, a.processes, a.json)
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
