"""NDI Aurora electromagnetic tracker: a subset of its serial command API, on pyserial.

Units: positions in **mm**, orientation as a unit quaternion ``(q0, qx, qy,
qz)`` with the scalar first as the Aurora sends it (``quaternion_xyzw``
gives the scalar-last order of the project's logs), RMS error in **mm**,
time in **s**.

Why this module instead of ``scikit-surgerynditracker``: that package drives
the tracker through ``ndicapi``, a compiled C extension that opens the serial
device itself. Its probe checks the DSR modem line and recovers the tracker
with a serial break, and a pseudo-terminal has neither (on Linux
``tcsendbreak`` on a pty sends nothing and ``TIOCMGET`` fails with ENOTTY),
so it cannot be driven against an emulator, and it has no way to inject
faults. The subset needed here is small and documented by NDI, so it is
implemented directly: every code path, including missing sensors, bad CRCs
and cut-off replies, is tested against :mod:`softenvs.hw.emulators.ndi`, and the
project gains no binary dependency.

Framing (NDI serial API): a command is ``NAME:params`` followed by the four
upper-case hex digits of its CRC-16 and ``\\r``; a reply is its text, its
CRC-16 and ``\\r``. The CRC is CRC-16/ARC (polynomial 0x8005 reflected,
i.e. 0xA001, init 0, no final xor) over every character before the CRC
(``crc16(b"OKAY") == 0xA896``, ``crc16(b"INIT:") == 0xE3A5``). An error
reply is ``ERRORxx`` with a two-digit hex code.

Commands implemented: ``INIT`` (initialise), ``PHSR:0n`` (port-handle
search: 02 = occupied, not initialised; 03 = initialised, not enabled;
04 = enabled), ``PINIT:hh`` (initialise handle), ``PENA:hhD`` (enable with
dynamic priority), ``TSTART`` / ``TSTOP`` (tracking mode) and ``TX:0001``
(transforms as text). Not implemented: baud-rate change (``COMM``; the port
stays at the rate it is opened with, 9600 baud at the Aurora's power-on),
break reset, ``BX`` binary replies, port-handle freeing, tool definition
files for passive tools.

TX:0001 reply layout, one record per handle then the system status::

    <nn>  <hh><record>\\n ... <hh><record>\\n  <ssss><CRC16>\\r

where a record is ``MISSING<port status:8 hex><frame:8 hex>``,
``DISABLED`` (optionally followed by status and frame), ``UNOCCUPIED``, or
a transform of 51 characters ``q0 qx qy qz`` (sign and 5 digits, x 1e-4),
``tx ty tz`` (sign and 6 digits, x 0.01 mm), error (sign and 5 digits, x 1e-4)
followed by port status and frame number.
"""

from __future__ import annotations

import re
import time
from dataclasses import dataclass

import numpy as np

from ._serial_io import SerialLink
from .errors import DeviceProtocolError, DeviceRejected, DeviceTimeout
from .protocol import ChecksumError, FrameError, ProtocolError

__all__ = [
    "crc16",
    "frame_command",
    "unframe_reply",
    "parse_phsr",
    "parse_tx",
    "ToolPose",
    "TrackingFrame",
    "AuroraTracker",
    "NDI_ERRORS",
    "PORT_OCCUPIED",
    "PORT_INITIALIZED",
    "PORT_ENABLED",
    "PORT_OUT_OF_VOLUME",
    "PORT_PARTIALLY_OUT_OF_VOLUME",
]

MAX_REPLY_BYTES = 2048

PORT_OCCUPIED = 0x01
PORT_INITIALIZED = 0x10
PORT_ENABLED = 0x20
PORT_OUT_OF_VOLUME = 0x40
PORT_PARTIALLY_OUT_OF_VOLUME = 0x80

NDI_ERRORS = {
    0x01: "invalid command",
    0x02: "command too long",
    0x03: "command too short",
    0x04: "invalid CRC calculated for command",
    0x05: "time-out on command execution",
    0x07: "incorrect number of command parameters",
    0x08: "invalid port handle selected",
    0x09: "invalid tracking priority selected (must be S, D or B)",
    0x0C: "command is invalid while in the current mode",
    0x0E: "selected port handle not initialized",
    0x0F: "selected port handle not enabled",
    0x10: "system not initialized",
}
"""Meaning of the NDI error codes this subset can meet (from NDI's API guide)."""

_HEX_RE = re.compile(r"[0-9A-Fa-f]+\Z")
_TRANSFORM_RE = re.compile(r"([+-]\d{5}){4}([+-]\d{6}){3}[+-]\d{5}\Z")


def _build_table() -> tuple[int, ...]:
    table = []
    for byte in range(256):
        crc = byte
        for _ in range(8):
            crc = (crc >> 1) ^ 0xA001 if crc & 1 else crc >> 1
        table.append(crc)
    return tuple(table)


_CRC16_TABLE = _build_table()


def crc16(data: bytes) -> int:
    """CRC-16 of NDI's serial protocol (CRC-16/ARC); ``crc16(b"123456789") == 0xBB3D``."""
    crc = 0
    for byte in data:
        crc = (crc >> 8) ^ _CRC16_TABLE[(crc ^ byte) & 0xFF]
    return crc


def frame_command(name: str, params: str = "") -> bytes:
    """``NAME:params`` with its CRC-16 and ``\\r``, e.g. ``frame_command("INIT") == b"INIT:E3A5\\r"``."""
    if not re.fullmatch(r"[A-Z][A-Z0-9]*", name) or not re.fullmatch(r"[ -~]*", params):
        raise ValueError(f"invalid NDI command {name!r} with params {params!r}")
    text = f"{name}:{params}".encode("ascii")
    return text + f"{crc16(text):04X}".encode("ascii") + b"\r"


def unframe_reply(raw: bytes) -> str:
    """Check a reply's ``\\r`` and CRC-16; return its text without both (FrameError, ChecksumError)."""
    if not raw.endswith(b"\r"):
        shown = raw[:40] + (b"..." if len(raw) > 40 else b"")
        raise FrameError(f"partial NDI reply of {len(raw)} bytes without CR: {shown!r}")
    body, crc_text = raw[:-5], raw[-5:-1]
    if len(raw) < 5 or not _HEX_RE.match(crc_text.decode("ascii", errors="replace")):
        raise FrameError(f"NDI reply too short or without CRC: {raw[:40]!r}")
    expected = crc16(body)
    if int(crc_text, 16) != expected:
        raise ChecksumError(f"NDI reply CRC mismatch (reply says {crc_text.decode()}, body gives {expected:04X}): {raw[:40]!r}")
    try:
        return body.decode("ascii")
    except UnicodeDecodeError:
        raise FrameError(f"NDI reply is not ASCII: {raw[:40]!r}") from None


def parse_phsr(body: str) -> list[tuple[str, int]]:
    """``(handle, status)`` pairs of a PHSR reply: 2 hex count, then 2 hex handle + 3 hex status each."""
    if len(body) < 2 or not _HEX_RE.match(body[:2]):
        raise ProtocolError(f"PHSR reply does not start with a hex count: {body[:40]!r}")
    n = int(body[:2], 16)
    if len(body) != 2 + 5 * n or (n and not _HEX_RE.match(body[2:])):
        raise ProtocolError(f"PHSR reply announces {n} handles but has {len(body)} characters: {body[:40]!r}")
    return [(body[2 + 5 * i : 4 + 5 * i].upper(), int(body[4 + 5 * i : 7 + 5 * i], 16)) for i in range(n)]


@dataclass(frozen=True)
class ToolPose:
    """One handle's entry in a TX reply; pose fields are None unless ``status == "ok"``.

    ``status``: ``"ok"``, ``"missing"`` (sensor not seen: out of the field,
    unplugged, disturbed) or ``"disabled"``. Position in mm, quaternion
    scalar-first and unit-norm, RMS error in mm.
    """

    handle: str
    status: str
    position_mm: np.ndarray | None
    quaternion_wxyz: np.ndarray | None
    rms_error_mm: float | None
    port_status: int
    frame: int | None

    @property
    def quaternion_xyzw(self) -> np.ndarray | None:
        """The orientation scalar-last, as in the korn2026 logs."""
        return None if self.quaternion_wxyz is None else np.roll(self.quaternion_wxyz, -1)

    @property
    def out_of_volume(self) -> bool:
        return bool(self.port_status & PORT_OUT_OF_VOLUME)

    @property
    def partially_out_of_volume(self) -> bool:
        return bool(self.port_status & PORT_PARTIALLY_OUT_OF_VOLUME)


@dataclass(frozen=True)
class TrackingFrame:
    """A decoded TX reply: the tools by handle (``"0A"`` ...), the system status word and host time (s)."""

    tools: dict[str, ToolPose]
    system_status: int
    host_time_s: float

    def pose(self, handle: str) -> ToolPose:
        """The tool on ``handle``; KeyError with the known handles if it is not in the reply."""
        try:
            return self.tools[handle.upper()]
        except KeyError:
            raise KeyError(f"handle {handle!r} is not in this TX reply (handles: {sorted(self.tools)})") from None


def _hex_field(text: str, what: str) -> int:
    if len(text) != 8 or not _HEX_RE.match(text):
        raise ProtocolError(f"TX {what} {text!r} is not 8 hex digits")
    return int(text, 16)


def parse_tx(body: str, host_time_s: float = 0.0) -> TrackingFrame:
    """Decode the text of a ``TX:0001`` reply (CRC already removed) into a TrackingFrame."""
    if len(body) < 2 or not _HEX_RE.match(body[:2]):
        raise ProtocolError(f"TX reply does not start with a hex handle count: {body[:40]!r}")
    n = int(body[:2], 16)
    *records, status_text = body[2:].split("\n")
    if len(records) != n:
        raise ProtocolError(f"TX reply announces {n} handles but holds {len(records)} records")
    if len(status_text) != 4 or not _HEX_RE.match(status_text):
        raise ProtocolError(f"TX reply system status {status_text!r} is not 4 hex digits")
    tools: dict[str, ToolPose] = {}
    for rec in records:
        handle, rest = rec[:2].upper(), rec[2:]
        if len(handle) != 2 or not _HEX_RE.match(handle):
            raise ProtocolError(f"TX record {rec[:20]!r} does not start with a hex handle")
        if rest.startswith("UNOCCUPIED"):
            continue
        if rest.startswith("DISABLED"):
            tail = rest[8:]
            status = _hex_field(tail[:8], "port status") if tail else 0
            tools[handle] = ToolPose(handle, "disabled", None, None, None, status, None)
            continue
        if rest.startswith("MISSING"):
            tail = rest[7:]
            if len(tail) != 16:
                raise ProtocolError(f"TX record for {handle} MISSING has {len(tail)} status characters, expected 16")
            tools[handle] = ToolPose(
                handle, "missing", None, None, None, _hex_field(tail[:8], "port status"), _hex_field(tail[8:], "frame")
            )
            continue
        if len(rest) != 67 or not _TRANSFORM_RE.match(rest[:51]):
            raise ProtocolError(f"TX record for {handle} is not a 51-character transform + status + frame: {rest[:60]!r}")
        q = np.array([int(rest[i : i + 6]) for i in range(0, 24, 6)], dtype=np.float64) * 1e-4
        t = np.array([int(rest[i : i + 7]) for i in range(24, 45, 7)], dtype=np.float64) * 1e-2
        err = int(rest[45:51]) * 1e-4
        norm = float(np.linalg.norm(q))
        if not 0.9 < norm < 1.1:
            raise ProtocolError(f"TX record for {handle} has a quaternion of norm {norm:.3f}")
        tools[handle] = ToolPose(
            handle, "ok", t, q / norm, err, _hex_field(rest[51:59], "port status"), _hex_field(rest[59:67], "frame")
        )
    return TrackingFrame(tools, int(status_text, 16), host_time_s)


class AuroraTracker:
    """NDI Aurora on a serial port: initialise, enable all tools, track, read TX frames.

    ``timeout_s`` bounds each reply (s); ``retries`` extra attempts follow a
    timeout, a bad CRC or a cut-off reply (every command used is safe to
    repeat). Use as a context manager or call ``close()``: it stops tracking.
    """

    def __init__(self, port: str, *, timeout_s: float = 1.0, retries: int = 2, baudrate: int = 9600) -> None:
        if not timeout_s > 0:
            raise ValueError(f"timeout_s must be positive, got {timeout_s!r}")
        if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
            raise ValueError(f"retries must be an integer >= 0, got {retries!r}")
        self.port = port
        self.timeout_s = float(timeout_s)
        self.retries = retries
        self.tracking = False
        self.handles: list[str] = []
        """Handles enabled by :meth:`connect`."""
        self._link = SerialLink(port, baudrate, b"\r", MAX_REPLY_BYTES, write_timeout_s=self.timeout_s)

    def command(self, name: str, params: str = "") -> str:
        """Send one command; return the reply text (CRC removed), raising on ERRORxx or a dead link."""
        line = frame_command(name, params)
        shown = line[:-5].decode("ascii")
        attempts = 1 + self.retries
        problems = []
        for _ in range(attempts):
            self._link.discard_input()
            self._link.write(line)
            raw = self._link.readline(time.monotonic() + self.timeout_s)
            if not raw:
                problems.append("timeout")
                continue
            try:
                body = unframe_reply(raw)
            except ProtocolError as exc:
                problems.append(str(exc))
                continue
            if body.startswith("ERROR"):
                code_text = body[5:7]
                code = int(code_text, 16) if _HEX_RE.match(code_text) else -1
                meaning = NDI_ERRORS.get(code, "unknown error code")
                raise DeviceRejected(f"Aurora on {self.port} answered {body} to {shown} ({meaning})")
            return body
        if all(p == "timeout" for p in problems):
            raise DeviceTimeout(f"no reply from the Aurora on {self.port} to {shown} after {attempts} attempt(s) of {self.timeout_s:g} s")
        raise DeviceProtocolError(f"no valid reply from the Aurora on {self.port} to {shown} after {attempts} attempt(s); last: {problems[-1]}")

    def _expect_okay(self, name: str, params: str = "") -> None:
        body = self.command(name, params)
        if body != "OKAY":
            raise DeviceProtocolError(f"Aurora on {self.port} answered {body[:40]!r} to {name}:{params}, expected OKAY")

    def _phsr(self, option: str) -> list[str]:
        body = self.command("PHSR", option)
        try:
            return [handle for handle, _ in parse_phsr(body)]
        except ProtocolError as exc:
            raise DeviceProtocolError(f"Aurora on {self.port}: {exc}") from None

    def connect(self) -> list[str]:
        """INIT, initialise and enable every occupied port handle; returns the enabled handles."""
        self._expect_okay("INIT")
        for handle in self._phsr("02"):
            self._expect_okay("PINIT", handle)
        for handle in self._phsr("03"):
            self._expect_okay("PENA", handle + "D")
        self.handles = self._phsr("04")
        return list(self.handles)

    def start_tracking(self) -> None:
        """Enter tracking mode (TSTART)."""
        self._expect_okay("TSTART")
        self.tracking = True

    def stop_tracking(self) -> None:
        """Leave tracking mode (TSTOP)."""
        self._expect_okay("TSTOP")
        self.tracking = False

    def read(self) -> TrackingFrame:
        """One TX:0001 frame: pose and per-handle status of every enabled tool."""
        body = self.command("TX", "0001")
        try:
            return parse_tx(body, host_time_s=time.monotonic())
        except ProtocolError as exc:
            raise DeviceProtocolError(f"Aurora on {self.port}: {exc}") from None

    def close(self) -> None:
        """Stop tracking (when tracking) and close the port; a failing TSTOP is raised after closing."""
        try:
            if self.tracking and self._link.is_open:
                self.stop_tracking()
        finally:
            self._link.close()

    def __enter__(self) -> "AuroraTracker":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
            return
        try:
            self.close()
        except Exception:  # the original exception matters more than a failed TSTOP
            pass
