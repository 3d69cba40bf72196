"""Safe host driver for the regulator bridge (microcontroller + N pressure regulators).

Rigs: seed 000 (six Hoerbiger Tecno Basic regulators, 0-1.8 bar, behind an
Arduino Uno R4; the robot's safe range is 0-1.6 bar) and seed 004 (three Festo
VEAB regulators on 2 bar supply behind an Arduino Uno). The wire protocol is
:mod:`softenvs.hw.protocol`; pressures are **bar** (gauge) here and integer
**mbar** on the wire; times are **seconds**.

Safety layers, outermost first:

1. every command passes :func:`softenvs.hw.safety.clamp_command` and
   :func:`~softenvs.hw.safety.to_wire_mbar`, so nothing outside the rig's
   ``Limits`` is ever encoded (invalid input raises ``CommandError`` and sends
   nothing);
2. on connect the driver reads the firmware's compiled-in limits (PING) and
   refuses a rig file that asks for more (``DeviceMismatch``);
3. a host watchdog thread vents when no command came for ``watchdog_s``
   (a stalled control loop), and keeps the device watchdog fed otherwise;
4. the firmware clamps to its own limits and vents by itself when the host
   goes silent (process death, cable pulled) or on ESTOP.

Failures of the link (timeouts, garbled replies) are retried ``retries``
times; a ``set_pressures`` that still fails tries one vent and raises.
Closing the driver, leaving its ``with`` block (normally or by an exception)
vents.
"""

from __future__ import annotations

import logging
import threading
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import protocol
from ._serial_io import SerialLink
from .errors import (
    DeviceDisconnected,
    DeviceMismatch,
    DeviceProtocolError,
    DeviceRejected,
    DeviceTimeout,
    EStopLatched,
    HardwareError,
)
from .protocol import Message, ProtocolError
from .safety import Limits, clamp_command, to_wire_mbar

__all__ = ["RegulatorDriver", "DeviceInfo", "DeviceStatus"]

log = logging.getLogger(__name__)

_RETRYABLE_NAKS = frozenset({"CRC", "FRAME"})


@dataclass(frozen=True)
class DeviceInfo:
    """What the firmware reports about itself in its PING reply (limits in bar, watchdog in s)."""

    version: str
    n_channels: int
    watchdog_s: float
    min_bar: tuple[float, ...]
    max_bar: tuple[float, ...]


@dataclass(frozen=True)
class DeviceStatus:
    """Device state (``RUN``, ``VENTED``, ``WDOG`` or ``ESTOP``) and measured pressures in bar."""

    state: str
    pressures_bar: np.ndarray


class RegulatorDriver:
    """Pressure commands to a regulator bridge over a serial port.

    ``port``: serial device path (for the emulator, its pty path).
    ``limits``: the rig's :class:`~softenvs.hw.safety.Limits`.
    ``timeout_s``: how long to wait for each reply attempt.
    ``watchdog_s``: vent when ``set_pressures`` was not called for this long
    (``None`` disables the host watchdog; the firmware's own watchdog stays).
    ``retries``: extra attempts after a timeout or a garbled reply.
    ``connect_timeout_s``: how long to keep pinging a booting board on open.

    For holds longer than ``watchdog_s`` (the 2-3 s quasi-static holds of
    seed 000), re-send the setpoint periodically or raise ``watchdog_s``.
    The driver is thread-safe; its watchdog thread shares the port under a lock.
    """

    def __init__(
        self,
        port: str,
        limits: Limits,
        timeout_s: float = 0.2,
        watchdog_s: float | None = 1.0,
        *,
        retries: int = 3,
        baudrate: int = 115200,
        connect_timeout_s: float = 3.0,
    ) -> None:
        if not isinstance(limits, Limits):
            raise TypeError(f"limits must be a softenvs.hw.safety.Limits, got {type(limits).__name__}")
        for name, value in (("timeout_s", timeout_s), ("connect_timeout_s", connect_timeout_s)):
            if not (isinstance(value, (int, float)) and value > 0):
                raise ValueError(f"{name} must be a positive number of seconds, got {value!r}")
        if watchdog_s is not None and not (isinstance(watchdog_s, (int, float)) and watchdog_s > 0):
            raise ValueError(f"watchdog_s must be a positive number of seconds or None, got {watchdog_s!r}")
        if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
            raise ValueError(f"retries must be an integer >= 0, got {retries!r}")
        self.port = port
        self.limits = limits
        self.timeout_s = float(timeout_s)
        self.watchdog_s = None if watchdog_s is None else float(watchdog_s)
        self.retries = retries
        self.watchdog_trips = 0
        """How often the host watchdog vented."""

        self._lock = threading.RLock()
        self._stop = threading.Event()
        self._seq = 0
        self._closed = False
        self._estopped = False
        self._fault: HardwareError | None = None
        self._armed = False
        now = time.monotonic()
        self._last_cmd_t = now
        self._last_tx_t = now
        self._last_sent_bar = np.zeros(limits.n_channels)
        self._last_sent_t = now

        self._link = SerialLink(port, baudrate, b"\n", protocol.MAX_LINE_BYTES, write_timeout_s=self.timeout_s)
        try:
            self.device = self._handshake(float(connect_timeout_s))
            self._check_device(self.device)
            self.vent()
        except BaseException:
            self._link.close()
            self._closed = True
            raise
        self._heartbeat_s = self.device.watchdog_s / 4.0
        tick = min(0.05, self._heartbeat_s / 2.0, (self.watchdog_s or 1.0) / 5.0)
        self._tick_s = max(0.005, tick)
        self._thread = threading.Thread(target=self._watch, name=f"regulator-watchdog {port}", daemon=True)
        self._thread.start()

    # ------------------------------------------------------------------ public API

    def set_pressures(self, bar: Any) -> np.ndarray:
        """Command one pressure per channel in bar; returns what was sent (bar, after clamping to whole mbar).

        Invalid input raises ``CommandError`` and sends nothing; out-of-range
        values are clipped with a ``ClampWarning``. If the device cannot be
        reached after the retries, the driver tries to vent, then raises.
        """
        with self._lock:
            self._check_usable()
            if self._estopped:
                raise EStopLatched(f"{self.port}: emergency stop is latched; call resume() before set_pressures()")
            now = time.monotonic()
            safe = clamp_command(
                bar, self.limits, previous=self._last_sent_bar, dt_s=now - self._last_sent_t, stacklevel=3
            )
            mbar = to_wire_mbar(safe, self.limits)
            try:
                reply = self._transact("SET", mbar)
                applied = reply.ints()
                if applied != mbar:
                    raise DeviceMismatch(
                        f"{self.port}: device applied {list(applied)} mbar instead of {list(mbar)} mbar; "
                        "its compiled-in limits or channel count differ from the rig file"
                    )
            except (HardwareError, ProtocolError) as exc:
                self._emergency_vent()
                if isinstance(exc, ProtocolError):
                    raise DeviceProtocolError(f"{self.port}: unreadable ACK to SET: {exc}") from None
                raise
            sent = np.asarray(mbar, dtype=np.float64) / 1000.0
            self._last_sent_bar = sent
            self._last_sent_t = now
            self._last_cmd_t = time.monotonic()
            self._armed = True
            return sent.copy()

    def vent(self) -> None:
        """Set every channel to 0 bar (open to atmosphere); raises if the device does not confirm."""
        with self._lock:
            self._check_usable()
            self._transact("VENT")
            self._mark_vented()

    def estop(self) -> None:
        """Emergency stop: vent and latch; ``set_pressures`` raises ``EStopLatched`` until ``resume()``."""
        with self._lock:
            self._check_usable()
            self._estopped = True
            self._transact("ESTOP", retries=max(self.retries, 5))
            self._mark_vented()

    def resume(self) -> None:
        """Leave the emergency-stop latch; the rig stays vented until the next ``set_pressures``."""
        with self._lock:
            self._check_usable()
            self._transact("RESUME")
            self._estopped = False
            self._mark_vented()

    def status(self) -> DeviceStatus:
        """The device's state and its measured pressures in bar."""
        with self._lock:
            self._check_usable()
            reply = self._transact("STATUS")
            try:
                if len(reply.fields) != 1 + self.limits.n_channels:
                    raise ProtocolError(f"expected state and {self.limits.n_channels} pressures, got {reply.fields}")
                pressures = np.asarray(reply.ints(1), dtype=np.float64) / 1000.0
            except ProtocolError as exc:
                raise DeviceProtocolError(f"{self.port}: unreadable STATUS reply: {exc}") from None
            return DeviceStatus(reply.fields[0], pressures)

    def close(self) -> None:
        """Vent, stop the watchdog and close the port; raises if the vent could not be confirmed."""
        self._shutdown(raise_errors=True)

    def __enter__(self) -> "RegulatorDriver":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self._shutdown(raise_errors=exc_type is None)

    @property
    def closed(self) -> bool:
        """True after ``close()`` (or a failed connect)."""
        return self._closed

    @property
    def background_error(self) -> HardwareError | None:
        """The error that stopped the watchdog thread (raised again by the next call), or None."""
        return self._fault

    # ------------------------------------------------------------------ internals

    def _check_usable(self) -> None:
        if self._closed:
            raise DeviceDisconnected(f"{self.port}: the driver is closed")
        if self._fault is not None:
            raise type(self._fault)(f"{self._fault} (in the watchdog thread)")

    def _mark_vented(self) -> None:
        self._armed = False
        now = time.monotonic()
        self._last_sent_bar = np.zeros(self.limits.n_channels)
        self._last_sent_t = now
        self._last_cmd_t = now

    def _emergency_vent(self) -> None:
        """One quick vent attempt after a failed command; failures are logged, not raised."""
        try:
            self._transact("VENT", retries=0)
            self._mark_vented()
        except HardwareError as exc:
            log.warning("%s: vent after a failed command did not go through: %s", self.port, exc)

    def _next_seq(self) -> int:
        self._seq = self._seq % protocol.SEQ_MAX + 1  # 1..65535; 0 is the device's "unknown seq"
        return self._seq

    def _transact(self, verb: str, values: tuple[int, ...] = (), *, retries: int | None = None,
                  timeout_s: float | None = None) -> Message:
        """Send one command and return its ACK, retrying timeouts, garbled replies and NAK CRC/FRAME."""
        retries = self.retries if retries is None else retries
        timeout_s = self.timeout_s if timeout_s is None else timeout_s
        with self._lock:
            seq = self._next_seq()
            line = protocol.encode_set(seq, values) if verb == "SET" else protocol.encode(verb, seq)
            self._link.discard_input()
            attempts = 1 + retries
            problems: list[str] = []
            for _ in range(attempts):
                self._link.write(line)
                self._last_tx_t = time.monotonic()
                reply, problem = self._await_reply(seq, time.monotonic() + timeout_s)
                if reply is None:
                    problems.append(problem)
                    continue
                if reply.verb == "ACK":
                    return reply
                reason = reply.fields[0]
                if reason in _RETRYABLE_NAKS:
                    problems.append(f"NAK {reason}")
                    continue
                if reason == "ESTOP":
                    self._estopped = True
                    raise EStopLatched(f"{self.port} refused {verb} seq {seq}: emergency stop is latched")
                meaning = protocol.NAK_REASONS.get(reason, "unknown reason")
                raise DeviceRejected(f"{self.port} refused {verb} seq {seq}: NAK {reason} ({meaning})")
            if all(p == "timeout" for p in problems):
                raise DeviceTimeout(
                    f"no reply from {self.port} to {verb} seq {seq} after {attempts} attempt(s) of {timeout_s:g} s"
                )
            raise DeviceProtocolError(
                f"no valid reply from {self.port} to {verb} seq {seq} after {attempts} attempt(s); last: {problems[-1]}"
            )

    def _await_reply(self, seq: int, deadline: float) -> tuple[Message | None, str]:
        """The reply to ``seq``, skipping stale replies; ``(None, problem)`` on timeout or a bad line."""
        while True:
            raw = self._link.readline(deadline)
            if not raw:
                return None, "timeout"
            try:
                reply = protocol.decode(raw)
            except ProtocolError as exc:
                return None, str(exc)
            if reply.verb not in protocol.DEVICE_VERBS:
                return None, f"device sent a host command {reply.verb}"
            if reply.seq == seq or (reply.verb == "NAK" and reply.seq == 0):
                return reply, ""
            log.debug("%s: skipping stale reply %s %d while waiting for seq %d", self.port, reply.verb, reply.seq, seq)

    def _handshake(self, connect_timeout_s: float) -> DeviceInfo:
        """PING until the firmware answers (a board may reboot when the port opens)."""
        deadline = time.monotonic() + connect_timeout_s
        last = "no reply"
        while time.monotonic() < deadline:
            try:
                reply = self._transact("PING", retries=0, timeout_s=min(self.timeout_s, max(0.01, deadline - time.monotonic())))
            except (DeviceTimeout, DeviceProtocolError) as exc:
                last = str(exc)
                continue
            return self._parse_ping(reply)
        raise DeviceTimeout(
            f"no valid PING reply from {self.port} within {connect_timeout_s:g} s; is the regulator bridge firmware running? ({last})"
        )

    def _parse_ping(self, reply: Message) -> DeviceInfo:
        fields = reply.fields
        try:
            if len(fields) < 3 or fields[0] != protocol.PROTOCOL_VERSION:
                raise ProtocolError(f"expected '{protocol.PROTOCOL_VERSION} <n> <watchdog_ms> <mins> <maxs>', got {fields}")
            n, watchdog_ms = reply.ints(1)[:2]
            if not 1 <= n <= protocol.MAX_CHANNELS or watchdog_ms <= 0 or len(fields) != 3 + 2 * n:
                raise ProtocolError(f"inconsistent identification {fields}")
            ints = reply.ints(3)
        except ProtocolError as exc:
            raise DeviceMismatch(f"{self.port} does not speak protocol {protocol.PROTOCOL_VERSION}: {exc}") from None
        return DeviceInfo(
            version=fields[0],
            n_channels=n,
            watchdog_s=watchdog_ms / 1000.0,
            min_bar=tuple(v / 1000.0 for v in ints[:n]),
            max_bar=tuple(v / 1000.0 for v in ints[n:]),
        )

    def _check_device(self, info: DeviceInfo) -> None:
        if info.n_channels != self.limits.n_channels:
            raise DeviceMismatch(
                f"{self.port} drives {info.n_channels} channels but the rig file has {self.limits.n_channels}"
            )
        for i in range(info.n_channels):
            lo, hi = self.limits.min_mbar[i] / 1000.0, self.limits.max_mbar[i] / 1000.0
            if lo < info.min_bar[i] or hi > info.max_bar[i]:
                raise DeviceMismatch(
                    f"channel {i + 1}: rig limits {lo:g}..{hi:g} bar exceed the firmware's "
                    f"{info.min_bar[i]:g}..{info.max_bar[i]:g} bar on {self.port}"
                )

    def _watch(self) -> None:
        """Background thread: vent after ``watchdog_s`` without a command; otherwise keep the device fed."""
        while not self._stop.wait(self._tick_s):
            with self._lock:
                if self._closed or self._fault is not None:
                    return
                now = time.monotonic()
                try:
                    if self._armed and self.watchdog_s is not None and now - self._last_cmd_t > self.watchdog_s:
                        log.warning("%s: no command for %.3g s; venting", self.port, now - self._last_cmd_t)
                        self._transact("VENT")
                        self._mark_vented()
                        self.watchdog_trips += 1
                    elif now - self._last_tx_t > self._heartbeat_s:
                        self._transact("PING")
                except Exception as exc:  # anything here must surface in the caller's thread
                    self._fault = exc if isinstance(exc, HardwareError) else HardwareError(f"{self.port}: {exc!r}")
                    log.error("%s: watchdog thread stopped: %s", self.port, exc)
                    return

    def _shutdown(self, raise_errors: bool) -> None:
        if self._closed:
            return
        self._stop.set()
        error: HardwareError | None = None
        with self._lock:
            if self._closed:
                return
            try:
                self._transact("VENT")
                self._mark_vented()
            except HardwareError as exc:
                error = exc
                log.error("%s: vent on close failed: %s", self.port, exc)
            self._closed = True
            self._link.close()
        thread = getattr(self, "_thread", None)
        if thread is not None and thread is not threading.current_thread():
            thread.join(timeout=1.0)
        if error is not None and raise_errors:
            raise type(error)(f"{error} (while venting on close)")
