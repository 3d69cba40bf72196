"""A whole rig emulated on pseudo-terminals, its poses computed by a softenvs Simulator.

:class:`EmulatedRig` starts a :class:`~softenvs.hw.emulators.RegulatorEmulator` and an
:class:`~softenvs.hw.emulators.AuroraEmulator` for a rig file. Every TX frame the Aurora serves is
computed from the pressures the regulator emulator applies at that instant (its first-order lag
included): ``sim.command(p)``, ``sim.advance(elapsed)``, ``sim.measure(noise=True)`` gives the tips
in the base sensor frame (m); they are placed in the field generator's frame behind the fixed base
sensor pose of the rig's ``emulate`` section (mm, scalar-first quaternion). :meth:`write_rig`
writes a copy of the rig file whose ports are the ptys, so ``gym.make(..., backend="hardware",
rig=...)`` and ``softenvs-hw protocol`` run against it unchanged. With ``received_log`` every line
either device receives is appended, decoded and timed, to a JSON-lines file::

    {"device": "regulator", "t_s": 0.0123, "wall_time_s": ..., "raw": "SET 7 800 0 0 0 0 0 *3C",
     "verb": "SET", "seq": 7, "values_bar": [0.8, 0, 0, 0, 0, 0], "error": null}
    {"device": "tracker", "t_s": 0.0131, "wall_time_s": ..., "raw": "TX:0001A3B2",
     "command": "TX", "params": "0001", "error": null}

``t_s`` counts seconds since the emulator started (monotonic clock).
"""

from __future__ import annotations

import json
import os
import threading
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import yaml

from .backend import quat_wxyz_to_mat, robot_for_rig
from .emulators import AuroraEmulator, ReceivedCommand, ReceivedNdiCommand, RegulatorEmulator
from .rig import Rig, load_rig

__all__ = ["EmulatedRig", "ReceivedLog"]


class ReceivedLog:
    """Thread-safe JSON-lines writer of received commands (times relative to ``t0``, s)."""

    def __init__(self, path: str | Path, t0: float) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._f = self.path.open("a", encoding="utf-8")
        self._t0 = t0
        self._lock = threading.Lock()
        self.count = 0

    def regulator(self, cmd: ReceivedCommand) -> None:
        d = asdict(cmd)
        d["values_bar"] = list(cmd.values_bar)
        self._write({"device": "regulator", **d})

    def tracker(self, cmd: ReceivedNdiCommand) -> None:
        d = asdict(cmd)
        self._write({"device": "tracker", **{("command" if k == "name" else k): v for k, v in d.items()}})

    def _write(self, rec: dict[str, Any]) -> None:
        rec["t_s"] = round(rec["t_s"] - self._t0, 6)
        line = json.dumps(rec) + "\n"
        with self._lock:
            if self._f.closed:
                return
            self._f.write(line)
            self._f.flush()
            self.count += 1

    def close(self) -> None:
        with self._lock:
            self._f.close()


def _mat_to_quat_wxyz(R: np.ndarray) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).reshape(-1))
    return q


class EmulatedRig:
    """Regulator and Aurora emulators of ``rig`` (path or Rig) on ptys, driven by a softenvs Simulator.

    ``received_log``: JSON-lines file of every received command (None: none). ``robot``: the robot
    to emulate (None: the rig's). The simulator gets the rig's ``emulate.effects`` and
    ``emulate.noise_m`` (m) and is seeded with ``emulate.seed``. Use as a context manager.
    """

    def __init__(self, rig: str | Path | Rig, *, received_log: str | Path | None = None, robot=None) -> None:
        from softenvs.envs.base import parse_effects
        from softenvs.sim.simulator import Measurement, Simulator

        self.rig = rig if isinstance(rig, Rig) else load_rig(rig)
        em = self.rig.emulate
        robot, meas = robot_for_rig(self.rig, robot)
        self.sim = Simulator(robot, parse_effects(em.effects, robot),
                             Measurement(meas.translation_m, meas.rotvec_rad, noise_m=em.noise_m))
        self.sim.reset(np.random.default_rng(em.seed))
        self._base_pos = np.asarray(em.base_position_mm, float)
        self._base_quat = np.asarray(em.base_quat_wxyz, float) / np.linalg.norm(em.base_quat_wxyz)
        self._Rb = quat_wxyz_to_mat(self._base_quat)
        self._t0 = time.monotonic()
        self._sim_t = self._t0
        self._p_last: np.ndarray | None = None
        self._received_path = received_log
        self.received: ReceivedLog | None = None
        lim = self.rig.limits
        fw_max = em.firmware_max_bar or lim.max_bar
        self.regulator = RegulatorEmulator(
            n_channels=lim.n_channels, min_mbar=list(lim.min_mbar),
            max_mbar=[int(round(v * 1000)) for v in fw_max], tau_s=em.tau_s, watchdog_ms=em.watchdog_ms)
        cfg = self.rig.tracker
        self.tips = [cfg.tips[r] for r in self.rig.roles]
        self.tracker = AuroraEmulator(self._poses, handles=self.rig.handles(), rms_error_mm=em.rms_error_mm)
        self._started = False

    # ------------------------------------------------------------------ lifecycle

    def start(self) -> "EmulatedRig":
        """Open both ptys and start serving."""
        self._t0 = self._sim_t = time.monotonic()
        if self._received_path is not None:
            self.received = ReceivedLog(self._received_path, self._t0)
            self.regulator.on_received = self.received.regulator
            self.tracker.on_received = self.received.tracker
        self.regulator.start()
        self.tracker.start()
        self._started = True
        return self

    def stop(self) -> None:
        """Close both ptys (a connected bridge sees a disconnect) and the received-commands log."""
        self.tracker.stop()
        self.regulator.stop()
        if self.received is not None:
            self.received.close()
        self._started = False

    def __enter__(self) -> "EmulatedRig":
        return self.start()

    def __exit__(self, exc_type, exc, tb) -> None:
        self.stop()

    def serving(self) -> str:
        """Where the emulated devices are (``softenvs-hw emulate``'s first line)."""
        return f"regulator on {self.regulator.port}, tracker on {self.tracker.port}"

    def stopped(self) -> str:
        """What the emulated devices received (``softenvs-hw emulate``'s last line)."""
        return f"the regulator received {len(self.regulator.received)} line(s), the tracker {len(self.tracker.received)}"

    def write_rig(self, path: str | Path) -> Path:
        """Write the rig file with its ports replaced by the ptys (atomically; relative paths made absolute)."""
        if not self._started:
            raise RuntimeError("start() the emulated rig before writing its rig file")
        doc = dict(self.rig.doc)
        doc["name"] = self.rig.name
        doc["regulator"] = {**doc["regulator"], "port": self.regulator.port}
        doc["tracker"] = {**doc["tracker"], "port": self.tracker.port}
        if self.rig.model is not None:
            doc["model"] = str(Path(self.rig.model).resolve())
        if self.rig.record is not None:
            rec = doc["record"]
            p = str(Path(self.rig.record.path).resolve())
            doc["record"] = p if isinstance(rec, str) else {**rec, "path": p}
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.tmp")
        header = (f"# written by softenvs-hw emulate (pid {os.getpid()}): the devices of rig "
                  f"{self.rig.name} on pseudo-terminals; valid while that process runs\n")
        tmp.write_text(header + yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
        os.replace(tmp, path)
        return path

    # ------------------------------------------------------------------ poses

    def _poses(self, t_s: float) -> dict[str, tuple]:
        """Aurora callback: base pose (fixed) and tip poses for the pressures applied now (mm, wxyz)."""
        now = time.monotonic()
        p = np.round(np.asarray(self.regulator.pressures_bar(now), float), 3)  # 1 mbar: settled holds reuse the solve
        sim = self.sim
        sim.advance(max(0.0, now - self._sim_t))
        self._sim_t = now
        if self._p_last is None or np.any(p != self._p_last):
            sim.command(np.clip(p, 0.0, None))
            self._p_last = p
        pos = sim.measure(noise=True)
        _, rot = sim.tip_poses()
        out = {}
        if self.rig.tracker.base is not None:
            out[self.rig.tracker.base] = (tuple(self._base_pos), tuple(self._base_quat))
        for i, h in enumerate(self.tips):
            p_mm = self._base_pos + self._Rb @ (pos[i] * 1e3)
            out[h] = (tuple(p_mm), tuple(_mat_to_quat_wxyz(self._Rb @ rot[i])))
        return out
