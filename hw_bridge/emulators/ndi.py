"""Emulator of an NDI Aurora on a pseudo-terminal, serving poses from a callable.

It answers the subset implemented by :mod:`softenvs.hw.ndi` (INIT, PHSR,
PINIT, PENA, TSTART, TSTOP, TX:0001) with NDI's framing and CRC-16, and
keeps the Aurora's modes: handles must be initialised before they are
enabled, the system initialised before tracking, and TX is only valid while
tracking. ``poses(t_s)`` gets the seconds since TSTART and returns, per
handle (``"0A"`` ...), ``(position_mm, quaternion_wxyz)`` or ``None`` for a
sensor that is not seen; positions beyond the 7-character field
(|x| >= 10000 mm) are reported MISSING and out of volume. Frames count at
``frame_rate_hz`` (the Aurora's 40 Hz by default).

Every received line is kept in :attr:`AuroraEmulator.received` and, decoded
as a :class:`ReceivedNdiCommand`, passed to ``on_received`` (called in the
emulator thread).

Fault switches (:class:`AuroraFaults`, set with :meth:`AuroraEmulator.inject`)::

    missing            handles always reported MISSING
    bad_crc_replies    next K replies carry a wrong CRC
    partial_replies    next K replies are cut in half, without CR
    drop_replies       next K replies are not sent
    disconnect_after   close the pty after this many received commands
"""

from __future__ import annotations

import math
import re
import time
from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

from ..ndi import PORT_ENABLED, PORT_INITIALIZED, PORT_OCCUPIED, PORT_OUT_OF_VOLUME, crc16
from ._line import check_switches
from ._pty import PtyDevice

__all__ = ["AuroraEmulator", "AuroraFaults", "ReceivedNdiCommand"]

PoseFn = Callable[[float], Mapping[str, "tuple[Sequence[float], Sequence[float]] | None"]]

_COMMAND_RE = re.compile(r"([A-Z][A-Z0-9]*)([: ])(.*)\Z", re.S)


@dataclass
class AuroraFaults:
    """Fault-injection switches; the integer ones count down once per affected reply."""

    missing: set[str] = field(default_factory=set)
    bad_crc_replies: int = 0
    partial_replies: int = 0
    drop_replies: int = 0
    disconnect_after: int | None = None


@dataclass(frozen=True)
class ReceivedNdiCommand:
    """One line as the emulator received it (times in s); ``error`` says why it was refused, if it was."""

    t_s: float
    wall_time_s: float
    raw: str
    name: str | None
    params: str | None
    error: str | None = None


def _signed(value: float, scale: float, digits: int) -> str:
    n = int(round(value * scale))
    return f"{'-' if n < 0 else '+'}{abs(n):0{digits}d}"


class AuroraEmulator(PtyDevice):
    """Aurora on a pty with tools on ``handles``, their poses given by ``poses(t_s)`` (mm, scalar-first quaternion)."""

    def __init__(
        self,
        poses: PoseFn,
        handles: Sequence[str] = ("0A", "0B", "0C"),
        *,
        rms_error_mm: float = 0.05,
        frame_rate_hz: float = 40.0,
        faults: AuroraFaults | None = None,
        on_received: Callable[[ReceivedNdiCommand], None] | None = None,
    ) -> None:
        super().__init__(b"\r", 256)
        if not callable(poses):
            raise TypeError("poses must be a callable t_s -> {handle: (position_mm, quaternion_wxyz) or None}")
        self.poses = poses
        self.handles = [h.upper() for h in handles]
        if any(not re.fullmatch(r"[0-9A-F]{2}", h) for h in self.handles):
            raise ValueError(f"handles must be two hex digits, got {list(handles)}")
        self.rms_error_mm = float(rms_error_mm)
        self.frame_rate_hz = float(frame_rate_hz)
        self.faults = faults if faults is not None else AuroraFaults()
        self.on_received = on_received
        self.received: list[tuple[float, str]] = []
        """(monotonic time in s, command text without CR) of every received line."""
        self.initialized = False
        self.tracking = False
        self._port_status = {h: PORT_OCCUPIED for h in self.handles}
        self._t_start = time.monotonic()

    def inject(self, **switches: object) -> None:
        """Set fault switches by name (see :class:`AuroraFaults`), thread-safely."""
        check_switches(AuroraFaults, switches)
        with self._lock:
            for name, value in switches.items():
                setattr(self.faults, name, set(v.upper() for v in value) if name == "missing" else value)

    # -------------------------------------------------------------- replies

    def _reply(self, text: str) -> None:
        body = text.encode("ascii")
        crc = crc16(body)
        f = self.faults
        if f.drop_replies > 0:
            f.drop_replies -= 1
            return
        if f.bad_crc_replies > 0:
            f.bad_crc_replies -= 1
            crc ^= 0x1234
        data = body + f"{crc:04X}".encode("ascii") + b"\r"
        if f.partial_replies > 0:
            f.partial_replies -= 1
            data = data[: max(1, len(data) // 2)]
        self.send(data)

    def _error(self, code: int) -> None:
        self._reply(f"ERROR{code:02X}")

    def _handles_with(self, option: str) -> list[str]:
        def wanted(status: int) -> bool:
            if option == "00":
                return True
            if option == "01":
                return False
            if option == "02":
                return not status & PORT_INITIALIZED
            if option == "03":
                return bool(status & PORT_INITIALIZED) and not status & PORT_ENABLED
            return bool(status & PORT_ENABLED)

        return [h for h in self.handles if wanted(self._port_status[h])]

    def _tx(self, t: float) -> str:
        t_s = t - self._t_start
        frame = int(t_s * self.frame_rate_hz) & 0xFFFFFFFF
        poses = dict(self.poses(t_s) or {})
        enabled = self._handles_with("04")
        out = [f"{len(enabled):02X}"]
        for h in enabled:
            status = self._port_status[h]
            pose = None if h in self.faults.missing else poses.get(h)
            if pose is not None:
                pos, quat = pose
                if len(pos) != 3 or len(quat) != 4:
                    raise ValueError(f"pose of {h} must be 3 positions and 4 quaternion components")
                if any(abs(v) >= 9999.995 for v in pos):
                    status |= PORT_OUT_OF_VOLUME
                    pose = None
            if pose is None:
                out.append(f"{h}MISSING{status:08X}{frame:08X}\n")
                continue
            norm = math.sqrt(sum(v * v for v in quat)) or 1.0
            fields_ = [_signed(v / norm, 1e4, 5) for v in quat]
            fields_ += [_signed(v, 1e2, 6) for v in pos]
            fields_.append(_signed(self.rms_error_mm, 1e4, 5))
            out.append(f"{h}{''.join(fields_)}{status:08X}{frame:08X}\n")
        out.append("0000")
        return "".join(out)

    # -------------------------------------------------------------- command handling

    def handle_line(self, line: bytes, t: float) -> None:
        text = line[:-1].decode("ascii", errors="replace")
        self.received.append((t, text))
        limit = self.faults.disconnect_after
        if limit is not None and len(self.received) >= limit:
            self._notify(t, text, None, None, "disconnected")
            self.disconnect()
            return
        m = _COMMAND_RE.match(text)
        if not m:
            self._notify(t, text, None, None, "not a command")
            self._error(0x01)
            return
        name, sep, params = m.groups()
        if sep == ":":
            if len(params) < 4:
                self._notify(t, text, name, params, "no CRC")
                self._error(0x04)
                return
            body, crc_text = text[:-4], params[-4:]
            if not re.fullmatch(r"[0-9A-F]{4}", crc_text) or int(crc_text, 16) != crc16(body.encode("ascii")):
                self._notify(t, text, name, params[:-4], "bad CRC")
                self._error(0x04)
                return
            params = params[:-4]
        self._notify(t, text, name, params, None)
        self._execute(name, params, t)

    def _notify(self, t: float, raw: str, name: str | None, params: str | None, error: str | None) -> None:
        if self.on_received is not None:
            self.on_received(ReceivedNdiCommand(t, time.time(), raw, name, params, error))

    def _execute(self, name: str, params: str, t: float) -> None:
        if name == "INIT":
            self.initialized = True
            self.tracking = False
            self._reply("OKAY")
        elif name == "PHSR":
            option = params or "00"
            if option not in ("00", "01", "02", "03", "04"):
                self._error(0x07)
                return
            found = self._handles_with(option)
            self._reply(f"{len(found):02X}" + "".join(f"{h}{self._port_status[h] & 0xFFF:03X}" for h in found))
        elif name in ("PINIT", "PENA", "TSTART", "TSTOP", "TX"):
            if not self.initialized:
                self._error(0x10)
            elif name == "PINIT":
                self._pinit(params)
            elif name == "PENA":
                self._pena(params)
            elif name == "TSTART":
                self.tracking = True
                self._t_start = t
                self._reply("OKAY")
            elif name == "TSTOP":
                self.tracking = False
                self._reply("OKAY")
            elif not self.tracking:
                self._error(0x0C)
            elif params not in ("", "0001"):
                self._error(0x07)
            else:
                self._reply(self._tx(t))
        else:
            self._error(0x01)

    def _pinit(self, params: str) -> None:
        handle = params.upper()
        if self.tracking:
            self._error(0x0C)
        elif handle not in self._port_status:
            self._error(0x08)
        else:
            self._port_status[handle] |= PORT_INITIALIZED
            self._reply("OKAY")

    def _pena(self, params: str) -> None:
        handle, priority = params[:2].upper(), params[2:]
        if self.tracking:
            self._error(0x0C)
        elif len(params) != 3:
            self._error(0x07)
        elif handle not in self._port_status:
            self._error(0x08)
        elif priority not in ("S", "D", "B"):
            self._error(0x09)
        elif not self._port_status[handle] & PORT_INITIALIZED:
            self._error(0x0E)
        else:
            self._port_status[handle] |= PORT_ENABLED
            self._reply("OKAY")

