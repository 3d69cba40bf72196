"""Emulator of the regulator bridge firmware on a pseudo-terminal.

It speaks :mod:`softenvs.hw.protocol` like ``firmware/regulator_bridge.ino``:
clamps setpoints to its own compiled-in limits (mbar), vents on ESTOP and
when no valid line came for ``watchdog_ms``, and reports measured pressures
that follow the setpoint with first-order dynamics of time constant
``tau_s`` (s), ``p(t) = sp + (p0 - sp) exp(-(t - t0) / tau_s)``, in bar.

Every received line is decoded and recorded with its monotonic and wall time
(s) in :attr:`RegulatorEmulator.received`, passed to ``on_received`` (a
callable taking the :class:`ReceivedCommand`, called in the emulator thread)
and, with ``log_path``, appended to a JSON-lines file. Framing, NAKs, the log and
the fault switches (:class:`RegulatorFaults`: ``drop_replies``, ``garble_replies``,
``bad_crc_replies``, ``partial_replies``, ``nak_crc``, ``delay_s``, ``disconnect_after``;
changed at run time with :meth:`RegulatorEmulator.inject`) are
:class:`~softenvs.hw.emulators._line.LineDevice`'s, shared with the DT1 and PV1 emulators.

Usage::

    with RegulatorEmulator(n_channels=6, max_mbar=1800) as emu:
        drv = RegulatorDriver(emu.port, limits)
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Sequence

from .. import protocol
from ._line import LineDevice, LineFaults

__all__ = ["RegulatorEmulator", "RegulatorFaults", "ReceivedCommand"]

RegulatorFaults = LineFaults
"""The fault switches (:class:`~softenvs.hw.emulators._line.LineFaults`), under the name this module gave them."""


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


class RegulatorEmulator(LineDevice):
    """Regulator bridge on a pty: ``n_channels`` regulators with limits in mbar and lag ``tau_s`` in s."""

    decode = staticmethod(protocol.decode)
    encode = staticmethod(protocol.encode)
    record_type = ReceivedCommand
    value_verb = "SET"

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
        super().__init__(log_path=log_path, faults=faults, on_received=on_received)
        if not 1 <= n_channels <= protocol.MAX_CHANNELS:
            raise ValueError(f"n_channels must be in 1..{protocol.MAX_CHANNELS}, got {n_channels}")
        if tau_s <= 0 or watchdog_ms <= 0:
            raise ValueError("tau_s and watchdog_ms must be positive")
        self.n_channels = n_channels
        self.min_mbar = _per_channel("min_mbar", min_mbar, n_channels)
        self.max_mbar = _per_channel("max_mbar", max_mbar, n_channels)
        self.tau_s = float(tau_s)
        self.watchdog_ms = int(watchdog_ms)
        self.watchdog_trips = 0
        """How often the device watchdog vented."""
        self.state = "VENTED"
        now = time.monotonic()
        self._last_valid_t = now
        self._sp = [0.0] * n_channels  # setpoints, bar
        self._p0 = [0.0] * n_channels  # pressure at _t0, bar
        self._t0 = now

    # -------------------------------------------------------------- public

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

    # -------------------------------------------------------------- device behaviour

    def _apply(self, setpoints_mbar: Sequence[int], t: float) -> None:
        self._p0 = list(self.pressures_bar(t))
        self._t0 = t
        self._sp = [v / 1000.0 for v in setpoints_mbar]

    def _execute(self, msg: protocol.Message, values: tuple[int, ...], t: float) -> None:
        self._last_valid_t = t  # every valid line feeds the watchdog
        verb, seq = msg.verb, msg.seq
        if verb == "SET":
            if len(values) != self.n_channels:
                self.reply("NAK", seq, ["LEN"])
            elif self.state == "ESTOP":
                self.reply("NAK", seq, ["ESTOP"])
            else:
                applied = [min(max(v, lo), hi) for v, lo, hi in zip(values, self.min_mbar, self.max_mbar)]
                self._apply(applied, t)
                self.state = "RUN"
                self.reply("ACK", seq, applied)
        elif verb == "VENT":
            self._apply([0] * self.n_channels, t)
            if self.state != "ESTOP":
                self.state = "VENTED"
            self.reply("ACK", seq)
        elif verb == "ESTOP":
            self._apply([0] * self.n_channels, t)
            self.state = "ESTOP"
            self.reply("ACK", seq)
        elif verb == "RESUME":
            if self.state == "ESTOP":
                self.state = "VENTED"
            self.reply("ACK", seq)
        elif verb == "PING":
            ident = [protocol.PROTOCOL_VERSION, self.n_channels, self.watchdog_ms, *self.min_mbar, *self.max_mbar]
            self.reply("ACK", seq, ident)
        elif verb == "STATUS":
            measured = [int(round(p * 1000)) for p in self.pressures_bar(t)]
            self.reply("ACK", seq, [self.state, *measured])

    def tick(self, t: float) -> None:
        if self.state == "RUN" and (t - self._last_valid_t) * 1000.0 > self.watchdog_ms:
            self._apply([0] * self.n_channels, t)
            self.state = "WDOG"
            self.watchdog_trips += 1
