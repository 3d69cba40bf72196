"""Emulator of the DTPM's STM32 servo controller (protocol DT1, ``hw_bridge/dtpm.py``) on a pty.

It clamps pulse widths to its compiled-in limits (``emulate.firmware_min_us``/``firmware_max_us``
of the rig) and echoes them; every applied PWM is commanded to a softenvs ``ScissorSim`` (quasi-static
equilibrium under gravity and the payload: the emulated servos reach their target at once), whose
``encoder_angles()`` READ reports as 12-bit counts (the rig's encoder calibration inverted) and whose
``load_reading()`` (plus ``load_noise_kg`` of noise, kg) as decigrams. ESTOP latches (state ESTOP,
PWM answered NAK ESTOP) until RESUME.

Every received line is recorded in :attr:`DtpmEmulator.received` (:class:`ReceivedDtpmLine`: raw,
verb, seq, the PWM values in us, decode error) and, with ``log_path``, as JSON lines. Fault switches
(:meth:`inject`) as the regulator emulator's: ``drop_replies``, ``garble_replies``,
``bad_crc_replies``, ``partial_replies``, ``nak_crc`` (count down per reply), ``delay_s``,
``disconnect_after`` (lines).
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np

from .. import dtpm
from ..protocol import ChecksumError, FrameError, MessageError, ProtocolError, seq_of
from ._pty import PtyDevice
from .regulator import RegulatorFaults

__all__ = ["DtpmEmulator", "ReceivedDtpmLine"]


@dataclass(frozen=True)
class ReceivedDtpmLine:
    t_s: float
    wall_time_s: float
    raw: str
    verb: str | None
    seq: int | None
    values_us: tuple[int, ...] = ()
    error: str | None = None


class DtpmEmulator(PtyDevice):
    """The DT1 controller of ``rig`` (a :class:`~hw_bridge.dtpm.DtpmRig`) on a pty, driven by a ScissorSim."""

    def __init__(self, rig, *, effects=None, seed: int = 0, load_noise_kg: float = 5e-4,
                 log_path: str | Path | None = None) -> None:
        from softenvs.envs.base import parse_effects
        from softenvs.robots.scissor_dtpm import effects as _effects  # noqa: F401  (registers them)
        from softenvs.robots.scissor_dtpm import spec as dspec
        from softenvs.robots.scissor_dtpm.sim import Measurement, ScissorSim

        super().__init__(b"\n", 256)
        self.rig = rig
        robot = dspec.RobotSpec()
        self.sim = ScissorSim(robot, parse_effects(effects, robot), Measurement(noise_m=0.0, load_noise_kg=0.0))
        self.sim.reset(np.random.default_rng(seed))
        self._rng = np.random.default_rng(seed + 1)
        self.load_noise_kg = float(load_noise_kg)
        em = rig.emulate
        self.min_us = tuple(em.get("firmware_min_us", rig.min_us))
        self.max_us = tuple(em.get("firmware_max_us", rig.max_us))
        self.faults = RegulatorFaults()
        self.received: list[ReceivedDtpmLine] = []
        self.state = "IDLE"
        self.applied_us: tuple[int, int] | None = None
        self._log_path = Path(log_path) if log_path is not None else None
        self._log = None
        self._n_lines = 0
        self._t_start = time.monotonic()

    def start(self) -> "DtpmEmulator":
        self._t_start = time.monotonic()
        if self._log_path is not None:
            self._log = self._log_path.open("a", encoding="utf-8")
        super().start()
        return self

    def on_stop(self) -> None:
        with self._lock:
            if self._log is not None:
                self._log.close()
                self._log = None

    def inject(self, **switches) -> None:
        names = {f.name for f in fields(RegulatorFaults)}
        unknown = sorted(set(switches) - names)
        if unknown:
            raise ValueError(f"unknown fault switch(es) {unknown}; known: {sorted(names)}")
        with self._lock:
            for k, v in switches.items():
                setattr(self.faults, k, v)

    def commands(self, verb: str | None = None) -> list[ReceivedDtpmLine]:
        with self._lock:
            return [c for c in self.received if c.error is None and (verb is None or c.verb == verb)]

    # ------------------------------------------------------------------ device behaviour

    def _record(self, rec: ReceivedDtpmLine) -> None:
        self.received.append(rec)
        if self._log is not None:
            d = {"device": "dtpm", **asdict(rec)}
            d["t_s"] = round(rec.t_s - self._t_start, 6)  # s since the emulator started
            self._log.write(json.dumps(d) + "\n")
            self._log.flush()

    def _reply(self, verb: str, seq: int, fields_=()) -> None:
        line = dtpm.encode(verb, seq, fields_)
        f = self.faults
        if f.drop_replies > 0:
            f.drop_replies -= 1
            return
        if f.garble_replies > 0:
            f.garble_replies -= 1
            mid = len(line) // 2
            line = line[: mid - 1] + b"\xff\x00" + line[mid + 1:]
        elif f.bad_crc_replies > 0:
            f.bad_crc_replies -= 1
            line = line[:-3] + f"{int(line[-3:-1], 16) ^ 0x5A:02X}".encode() + b"\n"
        elif f.partial_replies > 0:
            f.partial_replies -= 1
            line = line[: len(line) // 2]
        self.send(line, f.delay_s)

    def handle_line(self, line: bytes, t: float) -> None:
        wall = time.time()
        raw = line.decode("ascii", errors="backslashreplace").rstrip("\r\n")
        self._n_lines += 1
        try:
            msg = dtpm.decode(line)
        except ProtocolError as exc:
            self._record(ReceivedDtpmLine(t, wall, raw, None, None, (), str(exc)))
            if self._disconnect_due():
                return
            reason = "CRC" if isinstance(exc, ChecksumError) else "FRAME" if isinstance(exc, FrameError) else "SYNTAX"
            if isinstance(exc, MessageError) and "unknown verb" in str(exc):
                reason = "VERB"
            self._reply("NAK", seq_of(line.split(b" *")[0]), [reason])
            return
        values = msg.ints() if msg.verb == "PWM" else ()
        self._record(ReceivedDtpmLine(t, wall, raw, msg.verb, msg.seq, values))
        if self._disconnect_due():
            return
        if self.faults.nak_crc > 0:
            self.faults.nak_crc -= 1
            self._reply("NAK", msg.seq, ["CRC"])
            return
        self._execute(msg, values)

    def _execute(self, msg, values) -> None:
        verb, seq = msg.verb, msg.seq
        if verb == "PWM":
            if len(values) != 2:
                self._reply("NAK", seq, ["LEN"])
            elif self.state == "ESTOP":
                self._reply("NAK", seq, ["ESTOP"])
            else:
                applied = tuple(min(max(v, lo), hi) for v, lo, hi in zip(values, self.min_us, self.max_us))
                self.sim.command(np.asarray(applied, float))
                self.sim.solve_static()
                self.applied_us, self.state = applied, "RUN"
                self._reply("ACK", seq, applied)
        elif verb == "READ":
            counts = self.rig.counts(self.sim.encoder_angles())
            load = self.sim.load_reading()
            if self.load_noise_kg > 0 and load > 0:
                load += self._rng.normal(0.0, self.load_noise_kg)
            load_dg = int(np.clip(round(load * 1e4), 0, 3500))
            self._reply("ACK", seq, [self.state, int(counts[0]), int(counts[1]), load_dg])
        elif verb == "PING":
            self._reply("ACK", seq, [dtpm.DT1_VERSION, 2, *self.min_us, *self.max_us, self.rig.counts_per_rev])
        elif verb == "ESTOP":
            self.state = "ESTOP"
            self._reply("ACK", seq)
        elif verb == "RESUME":
            if self.state == "ESTOP":
                self.state = "IDLE"
            self._reply("ACK", seq)
        else:  # ACK/NAK from the host
            self._reply("NAK", seq, ["VERB"])

    def _disconnect_due(self) -> bool:
        limit = self.faults.disconnect_after
        if limit is not None and self._n_lines >= limit:
            self.disconnect()
            return True
        return False
