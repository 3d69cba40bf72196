"""Emulator of the regulator bridge firmware on a pseudo-terminal.

It speaks :mod:`hw_bridge.protocol` like ``firmware/regulator_bridge.ino``:
clamps setpoints to its own compiled-in limits (mbar), vents on ESTOP and
when no valid line came for ``watchdog_ms``, and reports measured pressures
that follow the setpoint with first-order dynamics of time constant
``tau_s`` (s), ``p(t) = sp + (p0 - sp) exp(-(t - t0) / tau_s)``, in bar.

Every received line is decoded and recorded with its monotonic and wall time
(s) in :attr:`RegulatorEmulator.received`, passed to ``on_received`` (a
callable taking the :class:`ReceivedCommand`, called in the emulator thread)
and, with ``log_path``, appended to a JSON-lines file. Fault switches (:class:`RegulatorFaults`, changed at run
time with :meth:`RegulatorEmulator.inject`) count down per reply::

    drop_replies      execute, send nothing
    garble_replies    execute, send the reply with bytes overwritten (not ASCII)
    bad_crc_replies   execute, send the reply with a wrong checksum
    partial_replies   execute, send the first half of the reply, no newline
    nak_crc           do not execute, answer NAK CRC (as if the line arrived corrupted)
    delay_s           every reply leaves this many seconds late
    disconnect_after  close the pty when this many lines have been received
                      (the last one is recorded but neither executed nor answered)

Usage::

    with RegulatorEmulator(n_channels=6, max_mbar=1800) as emu:
        drv = RegulatorDriver(emu.port, limits)
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Callable, Sequence

from .. import protocol
from ..protocol import ChecksumError, FrameError, MessageError, ProtocolError
from ._pty import PtyDevice

__all__ = ["RegulatorEmulator", "RegulatorFaults", "ReceivedCommand"]


@dataclass
class RegulatorFaults:
    """Fault-injection switches; the integer ones count down once per affected reply."""

    drop_replies: int = 0
    garble_replies: int = 0
    bad_crc_replies: int = 0
    partial_replies: int = 0
    nak_crc: int = 0
    delay_s: float = 0.0
    disconnect_after: int | None = None


@dataclass(frozen=True)
class ReceivedCommand:
    """One line as the emulator received it; ``values_mbar`` holds SET pressures (integer mbar)."""

    t_s: float
    wall_time_s: float
    raw: str
    verb: str | None
    seq: int | None
    values_mbar: tuple[int, ...] = ()
    error: str | None = None

    @property
    def values_bar(self) -> tuple[float, ...]:
        return tuple(v / 1000.0 for v in self.values_mbar)


def _per_channel(name: str, value: int | Sequence[int], n: int) -> tuple[int, ...]:
    values = [value] * n if isinstance(value, int) else list(value)
    if len(values) != n or not all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        raise ValueError(f"{name} must be an integer or {n} integers (mbar), got {value!r}")
    return tuple(values)


class RegulatorEmulator(PtyDevice):
    """Regulator bridge on a pty: ``n_channels`` regulators with limits in mbar and lag ``tau_s`` in s."""

    def __init__(
        self,
        n_channels: int = 6,
        min_mbar: int | Sequence[int] = 0,
        max_mbar: int | Sequence[int] = 1800,
        *,
        tau_s: float = 0.1,
        watchdog_ms: int = 1000,
        log_path: str | Path | None = None,
        faults: RegulatorFaults | None = None,
        on_received: Callable[[ReceivedCommand], None] | None = None,
    ) -> None:
        super().__init__(b"\n", protocol.MAX_LINE_BYTES)
        if not 1 <= n_channels <= protocol.MAX_CHANNELS:
            raise ValueError(f"n_channels must be in 1..{protocol.MAX_CHANNELS}, got {n_channels}")
        if tau_s <= 0 or watchdog_ms <= 0:
            raise ValueError("tau_s and watchdog_ms must be positive")
        self.n_channels = n_channels
        self.min_mbar = _per_channel("min_mbar", min_mbar, n_channels)
        self.max_mbar = _per_channel("max_mbar", max_mbar, n_channels)
        self.tau_s = float(tau_s)
        self.watchdog_ms = int(watchdog_ms)
        self.faults = faults if faults is not None else RegulatorFaults()
        self.on_received = on_received
        self.received: list[ReceivedCommand] = []
        """Every received line, decoded, in arrival order."""
        self.watchdog_trips = 0
        """How often the device watchdog vented."""
        self.state = "VENTED"
        self._log_path = Path(log_path) if log_path is not None else None
        self._log_file = None
        self._lines_received = 0
        now = time.monotonic()
        self._last_valid_t = now
        self._sp = [0.0] * n_channels  # setpoints, bar
        self._p0 = [0.0] * n_channels  # pressure at _t0, bar
        self._t0 = now

    # -------------------------------------------------------------- public

    def start(self) -> "RegulatorEmulator":
        if self._log_path is not None:
            self._log_file = self._log_path.open("a", encoding="utf-8")
        super().start()
        return self

    def inject(self, **switches: object) -> None:
        """Set fault switches by name (see :class:`RegulatorFaults`), thread-safely."""
        names = {f.name for f in fields(RegulatorFaults)}
        unknown = sorted(set(switches) - names)
        if unknown:
            raise ValueError(f"unknown fault switch(es) {unknown}; known: {sorted(names)}")
        with self._lock:
            for name, value in switches.items():
                setattr(self.faults, name, value)

    def pressures_bar(self, t: float | None = None) -> tuple[float, ...]:
        """Measured pressure of each channel in bar at monotonic time ``t`` (default now)."""
        t = time.monotonic() if t is None else t
        with self._lock:
            decay = math.exp(-max(0.0, t - self._t0) / self.tau_s)
            return tuple(sp + (p0 - sp) * decay for sp, p0 in zip(self._sp, self._p0))

    @property
    def setpoints_mbar(self) -> tuple[int, ...]:
        """Current setpoints in integer mbar."""
        with self._lock:
            return tuple(int(round(v * 1000)) for v in self._sp)

    def commands(self, verb: str | None = None) -> list[ReceivedCommand]:
        """Received commands that decoded, optionally only those with ``verb``."""
        with self._lock:
            return [c for c in self.received if c.error is None and (verb is None or c.verb == verb)]

    # -------------------------------------------------------------- device behaviour

    def _apply(self, setpoints_mbar: Sequence[int], t: float) -> None:
        self._p0 = list(self.pressures_bar(t))
        self._t0 = t
        self._sp = [v / 1000.0 for v in setpoints_mbar]

    def _record(self, cmd: ReceivedCommand) -> None:
        self.received.append(cmd)
        if self.on_received is not None:
            self.on_received(cmd)
        if self._log_file is not None:
            self._log_file.write(json.dumps(asdict(cmd)) + "\n")
            self._log_file.flush()

    def _reply(self, verb: str, seq: int, fields_: Sequence[object] = ()) -> None:
        line = protocol.encode(verb, seq, fields_)
        f = self.faults
        if f.drop_replies > 0:
            f.drop_replies -= 1
            return
        if f.garble_replies > 0:
            f.garble_replies -= 1
            mid = len(line) // 2
            line = line[: mid - 1] + b"\xff\x00" + line[mid + 1 :]
        elif f.bad_crc_replies > 0:
            f.bad_crc_replies -= 1
            crc = int(line[-3:-1], 16) ^ 0x5A
            line = line[:-3] + f"{crc:02X}".encode() + b"\n"
        elif f.partial_replies > 0:
            f.partial_replies -= 1
            line = line[: len(line) // 2]
        self.send(line, f.delay_s)

    def handle_line(self, line: bytes, t: float) -> None:
        wall = time.time()
        raw = line.decode("ascii", errors="backslashreplace").rstrip("\r\n")
        self._lines_received += 1
        try:
            msg = protocol.decode(line)
        except ProtocolError as exc:
            self._record(ReceivedCommand(t, wall, raw, None, None, (), str(exc)))
            if self._disconnect_due():
                return
            reason = "CRC" if isinstance(exc, ChecksumError) else "FRAME" if isinstance(exc, FrameError) else "SYNTAX"
            if isinstance(exc, MessageError) and "unknown verb" in str(exc):
                reason = "VERB"
            self._reply("NAK", protocol.seq_of(line.split(b" *")[0]), [reason])
            return
        values = msg.ints() if msg.verb == "SET" else ()
        self._record(ReceivedCommand(t, wall, raw, msg.verb, msg.seq, values))
        if self._disconnect_due():
            return
        if self.faults.nak_crc > 0:
            self.faults.nak_crc -= 1
            self._reply("NAK", msg.seq, ["CRC"])
            return
        if msg.verb in protocol.DEVICE_VERBS:
            self._reply("NAK", msg.seq, ["VERB"])
            return
        self._last_valid_t = t
        self._execute(msg, values, t)

    def _execute(self, msg: protocol.Message, values: tuple[int, ...], t: float) -> None:
        verb, seq = msg.verb, msg.seq
        if verb == "SET":
            if len(values) != self.n_channels:
                self._reply("NAK", seq, ["LEN"])
            elif self.state == "ESTOP":
                self._reply("NAK", seq, ["ESTOP"])
            else:
                applied = [min(max(v, lo), hi) for v, lo, hi in zip(values, self.min_mbar, self.max_mbar)]
                self._apply(applied, t)
                self.state = "RUN"
                self._reply("ACK", seq, applied)
        elif verb == "VENT":
            self._apply([0] * self.n_channels, t)
            if self.state != "ESTOP":
                self.state = "VENTED"
            self._reply("ACK", seq)
        elif verb == "ESTOP":
            self._apply([0] * self.n_channels, t)
            self.state = "ESTOP"
            self._reply("ACK", seq)
        elif verb == "RESUME":
            if self.state == "ESTOP":
                self.state = "VENTED"
            self._reply("ACK", seq)
        elif verb == "PING":
            ident = [protocol.PROTOCOL_VERSION, self.n_channels, self.watchdog_ms, *self.min_mbar, *self.max_mbar]
            self._reply("ACK", seq, ident)
        elif verb == "STATUS":
            measured = [int(round(p * 1000)) for p in self.pressures_bar(t)]
            self._reply("ACK", seq, [self.state, *measured])

    def _disconnect_due(self) -> bool:
        limit = self.faults.disconnect_after
        if limit is not None and self._lines_received >= limit:
            self.disconnect()
            return True
        return False

    def tick(self, t: float) -> None:
        if self.state == "RUN" and (t - self._last_valid_t) * 1000.0 > self.watchdog_ms:
            self._apply([0] * self.n_channels, t)
            self.state = "WDOG"
            self.watchdog_trips += 1

    def on_stop(self) -> None:
        with self._lock:
            if self._log_file is not None:
                self._log_file.close()
                self._log_file = None

