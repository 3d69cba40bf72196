"""Emulators of PAUL's valve controller (PV1 on a pty) and camera tracker (CT1 on loopback UDP).

Both share one softenvs ``PaulSimulator`` (under a lock). A PULSE is clamped to the firmware's
``t_max_ms`` and commanded to the simulator at once (its valve model gives the pressures the
times reach); the controller reports BUSY until the longest valve time has passed. READ solves
the statics and reports the cords' voltages (the simulator's INA noise with ``noise``) in mV.
The camera answers TIP with the statics' tip (plus the simulator's camera noise) in 0.01 mm and a
frame number that advances at ``fps``.

Faults: the valve emulator is a :class:`~softenvs.hw.emulators._line.LineDevice` (framing, NAKs,
received-lines log, and the regulator emulator's switches: ``inject``: ``drop_replies``,
``garble_replies``, ``bad_crc_replies``, ``partial_replies``, ``nak_crc``, ``delay_s``,
``disconnect_after``); the reference firmware ``hw_bridge/firmware/paul_valves/paul_valves.ino``
answers every line as it does. The camera's (:class:`CameraFaults`): ``lost`` (answer LOST), ``freeze``
(frame number stops), ``drop_replies`` / ``garble_replies`` (count down), ``paused`` (no replies).
"""

from __future__ import annotations

import select
import socket
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import linecodec
from ..protocol import ProtocolError
from ._line import LineDevice, check_switches

__all__ = ["paul_simulator", "PaulValveEmulator", "PaulCameraEmulator", "CameraFaults", "ReceivedPaulLine"]


def paul_simulator(effects=None, seed: int = 0):
    """(PaulSimulator with ``effects``, its lock) for the emulators."""
    from softenvs.envs.base import parse_effects
    from softenvs.robots.paul_segment import effects as _effects  # noqa: F401  (registers them)
    from softenvs.robots.paul_segment import spec as pspec
    from softenvs.robots.paul_segment.sim import PaulSimulator

    robot = pspec.RobotSpec()
    sim = PaulSimulator(robot, parse_effects(effects, robot))
    sim.reset(np.random.default_rng(seed))
    return sim, threading.RLock()


@dataclass(frozen=True)
class ReceivedPaulLine:
    t_s: float
    wall_time_s: float
    raw: str
    verb: str | None
    seq: int | None
    values_ms: tuple[int, ...] = ()
    error: str | None = None


class PaulValveEmulator(LineDevice):
    """PV1 valve controller on a pty: valve times clamped to +-``t_max_ms`` (ms), cords from ``sim``."""

    decode = staticmethod(linecodec.decode_pv1)
    encode = staticmethod(linecodec.encode_pv1)
    record_type = ReceivedPaulLine
    value_verb = "PULSE"
    log_device = "valves"

    def __init__(self, sim, lock, *, t_max_ms: int = 1000, noise: bool = True, log_path: str | Path | None = None):
        super().__init__(log_path=log_path, max_line_bytes=256)
        self.sim, self.sim_lock = sim, lock
        self.t_max_ms = int(t_max_ms)
        self.noise = noise
        self.state = "IDLE"
        self.busy_until = 0.0
        self.applied_ms: tuple[int, ...] | None = None

    def _execute(self, msg, values, t) -> None:
        verb, seq = msg.verb, msg.seq
        if verb == "PULSE":
            if len(values) != 3:
                self.reply("NAK", seq, ["LEN"])
            elif self.state == "ESTOP":
                self.reply("NAK", seq, ["ESTOP"])
            else:
                applied = tuple(max(-self.t_max_ms, min(self.t_max_ms, v)) for v in values)
                with self.sim_lock:
                    self.sim.command(np.asarray(applied, float))
                self.applied_ms = applied
                self.busy_until = t + max(abs(v) for v in applied) / 1e3
                self.reply("ACK", seq, applied)
        elif verb in ("VENT", "ESTOP"):
            with self.sim_lock:
                self.sim.command(np.full(3, -float(self.t_max_ms)))
            self.busy_until = t + self.t_max_ms / 1e3
            if verb == "ESTOP":
                self.state = "ESTOP"
            self.reply("ACK", seq)
        elif verb == "RESUME":
            if self.state == "ESTOP":
                self.state = "IDLE"
            self.reply("ACK", seq)
        elif verb == "READ":
            with self.sim_lock:
                self.sim.settle(0.0)
                v = self.sim.read_sensors(noise=self.noise)
            state = self.state if self.state == "ESTOP" else ("BUSY" if t < self.busy_until else "IDLE")
            self.reply("ACK", seq, [state, *(int(round(x * 1e3)) for x in v)])
        else:  # PING
            supply = self.sim.robot.sensors.supply_v
            self.reply("ACK", seq, ["PV1", 3, self.t_max_ms, int(round(supply * 1e3))])


@dataclass
class CameraFaults:
    lost: bool = False
    freeze: bool = False
    paused: bool = False
    drop_replies: int = 0
    garble_replies: int = 0


class PaulCameraEmulator:
    """CT1 tracker on ``127.0.0.1:<port>``: TIP -> the simulator's tip (0.01 mm), frames at ``fps``."""

    def __init__(self, sim, lock, *, fps: float = 30.0, noise: bool = True, host: str = "127.0.0.1") -> None:
        self.sim, self.sim_lock = sim, lock
        self.fps, self.noise, self.host = float(fps), noise, host
        self.faults = CameraFaults()
        self.port = 0
        self.requests = 0
        self._frozen_frame = 0
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._sock = None
        self._thread = None
        self._t0 = time.monotonic()

    def start(self) -> "PaulCameraEmulator":
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._sock.bind((self.host, 0))
        self.port = self._sock.getsockname()[1]
        self._t0 = time.monotonic()
        self._thread = threading.Thread(target=self._serve, name=f"PaulCameraEmulator :{self.port}", daemon=True)
        self._thread.start()
        return self

    def inject(self, **switches) -> None:
        check_switches(CameraFaults, switches)
        with self._lock:
            if switches.get("freeze"):
                self._frozen_frame = self._frame()
            for k, v in switches.items():
                setattr(self.faults, k, v)

    def disconnect(self) -> None:
        self._stop.set()
        with self._lock:
            if self._sock is not None:
                self._sock.close()
                self._sock = None

    def stop(self) -> None:
        self.disconnect()
        if self._thread is not None:
            self._thread.join(timeout=2.0)

    def _frame(self) -> int:
        return int((time.monotonic() - self._t0) * self.fps) + 1

    def _serve(self) -> None:
        while not self._stop.is_set():
            sock = self._sock
            if sock is None:
                return
            try:
                readable, _, _ = select.select([sock], [], [], 0.05)
            except (OSError, ValueError):
                return
            if not readable:
                continue
            with self._lock:
                if self._sock is None:
                    return
                try:
                    data, addr = sock.recvfrom(512)
                except OSError:
                    continue
                self.requests += 1
                try:
                    msg = linecodec.decode_ct1(data)
                except ProtocolError:
                    continue
                f = self.faults
                if f.paused:
                    continue
                if f.drop_replies > 0:
                    f.drop_replies -= 1
                    continue
                frame = self._frozen_frame if f.freeze else self._frame()
                if f.lost:
                    fields_ = [frame, "LOST"]
                else:
                    with self.sim_lock:
                        self.sim.solve_static()
                        tip = self.sim.tip_poses()[0][0]
                        if self.noise and self.sim.measurement.noise_m > 0:
                            tip = tip + self.sim.rng.normal(0.0, self.sim.measurement.noise_m, 3)
                    fields_ = [frame, "OK", *(int(round(x / linecodec.TIP_UNIT_M)) for x in tip)]
                line = linecodec.encode_ct1("ACK", msg.seq, fields_)
                if f.garble_replies > 0:
                    f.garble_replies -= 1
                    line = line[:-4] + b"*00\n" if not line.endswith(b"*00\n") else line[:-4] + b"*01\n"
                try:
                    sock.sendto(line, addr)
                except OSError:
                    pass
