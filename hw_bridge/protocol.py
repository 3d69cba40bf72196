"""Line protocol between the host and the regulator bridge microcontroller.

One message per line of printable ASCII, fields separated by single spaces,
ended by a checksum field and ``\\n``::

    <VERB> <seq> [<field> ...] *<CRC>\\n

``<CRC>`` is two upper-case hex digits of CRC-8/SMBUS (polynomial 0x07, init
0x00, no reflection, no final xor) over every byte before the `` *``.
Pressures travel as signed integer **millibar** (1 bar = 1000 mbar, gauge).
``seq`` is a decimal integer 0..65535 chosen by the host and echoed by the
device; the device answers ``0`` when it could not read the seq of a line.

Host to device::

    SET <seq> <p1_mbar> ... <pN_mbar>   set N setpoints; ACK echoes the applied setpoints
    VENT <seq>                          all setpoints to 0 mbar (open to atmosphere)
    ESTOP <seq>                         vent and latch: SET is refused until RESUME
    RESUME <seq>                        leave the emergency-stop latch (stays vented)
    PING <seq>                          identify; also feeds the device watchdog
    STATUS <seq>                        measured pressures and state

Device to host::

    ACK <seq> [<field> ...]             done; fields depend on the command
    NAK <seq> <reason>                  refused; reason is one token (see NAK_REASONS)

The full contract, with the ACK fields of every command and the device's
watchdog, is in ``hw_bridge/PROTOCOL.md``. This module only encodes and
decodes; it knows nothing about limits (see :mod:`softenvs.hw.safety`).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Iterable, Sequence

import numpy as np

__all__ = [
    "PROTOCOL_VERSION",
    "MAX_LINE_BYTES",
    "MAX_CHANNELS",
    "MAX_ABS_MBAR",
    "SEQ_MAX",
    "HOST_VERBS",
    "DEVICE_VERBS",
    "NAK_REASONS",
    "ProtocolError",
    "FrameError",
    "ChecksumError",
    "MessageError",
    "Message",
    "crc8",
    "encode",
    "encode_set",
    "decode",
    "seq_of",
    "LineBuffer",
]

PROTOCOL_VERSION = "RB1"
"""Token the device sends first in its PING reply."""

MAX_LINE_BYTES = 256
"""Longest valid line, newline included (the firmware's receive buffer)."""

MAX_CHANNELS = 16
"""Most pressure channels one SET may carry."""

MAX_ABS_MBAR = 99_999
"""Largest magnitude of a pressure field in mbar (five digits)."""

SEQ_MAX = 65_535

HOST_VERBS = frozenset({"SET", "VENT", "ESTOP", "RESUME", "PING", "STATUS"})
DEVICE_VERBS = frozenset({"ACK", "NAK"})

NAK_REASONS = {
    "CRC": "checksum of the received line was wrong",
    "FRAME": "line too long, not ASCII or without checksum field",
    "SYNTAX": "fields could not be read",
    "VERB": "unknown command",
    "LEN": "SET carried a number of pressures other than the device's channel count",
    "ESTOP": "emergency stop is latched; send RESUME first",
}
"""Reasons the firmware may give in ``NAK <seq> <reason>``."""

_FIELD_RE = re.compile(r"[A-Za-z0-9_.\-]+\Z")
_INT_RE = re.compile(r"-?[0-9]{1,5}\Z")
_SEQ_RE = re.compile(r"[0-9]{1,5}\Z")
_HEX2_RE = re.compile(r"[0-9A-F]{2}\Z")


class ProtocolError(ValueError):
    """A line that is not a valid protocol message."""


class FrameError(ProtocolError):
    """The line is cut short, too long, not printable ASCII, or has no checksum field."""


class ChecksumError(ProtocolError):
    """The line's CRC-8 does not match its body."""


class MessageError(ProtocolError):
    """The checksum is right but the fields are not a valid message (verb, seq, integers)."""


def _build_table() -> tuple[int, ...]:
    table = []
    for byte in range(256):
        crc = byte
        for _ in range(8):
            crc = ((crc << 1) ^ 0x07) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
        table.append(crc)
    return tuple(table)


_CRC8_TABLE = _build_table()


def crc8(data: bytes) -> int:
    """CRC-8/SMBUS of ``data`` (poly 0x07, init 0); ``crc8(b"123456789") == 0xF4``."""
    crc = 0
    for byte in data:
        crc = _CRC8_TABLE[crc ^ byte]
    return crc


def _show(line: bytes | str, limit: int = 60) -> str:
    """Short printable rendering of a line for one-line error messages."""
    text = repr(line)
    return text if len(text) <= limit else text[: limit - 3] + "..."


@dataclass(frozen=True)
class Message:
    """One decoded line: ``verb``, ``seq`` and the remaining space-separated ``fields``."""

    verb: str
    seq: int
    fields: tuple[str, ...] = ()

    def ints(self, start: int = 0) -> tuple[int, ...]:
        """Fields from index ``start`` on as integers; raises MessageError if one is not."""
        out = []
        for field in self.fields[start:]:
            if not _INT_RE.match(field):
                raise MessageError(f"{self.verb} {self.seq}: field {field!r} is not an integer of at most 5 digits")
            out.append(int(field))
        return tuple(out)


def _check_seq(seq: object) -> int:
    if isinstance(seq, bool) or not isinstance(seq, (int, np.integer)) or not 0 <= int(seq) <= SEQ_MAX:
        raise MessageError(f"seq must be an integer in 0..{SEQ_MAX}, got {seq!r}")
    return int(seq)


def encode(verb: str, seq: int, fields: Iterable[object] = ()) -> bytes:
    """Encode one line, checksum and ``\\n`` included; raises MessageError on invalid parts."""
    if verb not in HOST_VERBS and verb not in DEVICE_VERBS:
        raise MessageError(f"unknown verb {verb!r}")
    seq = _check_seq(seq)
    texts = []
    for field in fields:
        text = str(int(field)) if isinstance(field, (int, np.integer)) and not isinstance(field, bool) else str(field)
        if not _FIELD_RE.match(text):
            raise MessageError(f"field {text!r} is not a token of letters, digits, '_', '.' or '-'")
        texts.append(text)
    body = " ".join([verb, str(seq), *texts]).encode("ascii")
    line = body + b" *" + f"{crc8(body):02X}".encode("ascii") + b"\n"
    if len(line) > MAX_LINE_BYTES:
        raise MessageError(f"{verb} line would be {len(line)} bytes, more than {MAX_LINE_BYTES}")
    return line


def encode_set(seq: int, mbar: Sequence[int]) -> bytes:
    """Encode ``SET seq p1..pN`` from integer millibar; this checks the wire format only, not safety limits."""
    values = list(mbar)
    if not 1 <= len(values) <= MAX_CHANNELS:
        raise MessageError(f"SET needs 1..{MAX_CHANNELS} pressures, got {len(values)}")
    for value in values:
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise MessageError(f"SET pressures must be integer mbar, got {value!r}")
        if abs(int(value)) > MAX_ABS_MBAR:
            raise MessageError(f"SET pressure {int(value)} mbar exceeds the wire range of +-{MAX_ABS_MBAR} mbar")
    return encode("SET", seq, [int(v) for v in values])


def decode(line: bytes | str) -> Message:
    """Decode one line (with its ``\\n``); raises FrameError, ChecksumError or MessageError."""
    if isinstance(line, str):
        try:
            line = line.encode("ascii")
        except UnicodeEncodeError:
            raise FrameError(f"line is not ASCII: {_show(line)}") from None
    if not isinstance(line, (bytes, bytearray)):
        raise FrameError(f"line must be bytes, got {type(line).__name__}")
    line = bytes(line)
    if len(line) > MAX_LINE_BYTES:
        raise FrameError(f"line of {len(line)} bytes is longer than {MAX_LINE_BYTES}: {_show(line)}")
    if not line.endswith(b"\n"):
        raise FrameError(f"partial line (no terminating newline): {_show(line)}")
    text = line[:-2] if line.endswith(b"\r\n") else line[:-1]
    if not text or any(b < 0x20 or b > 0x7E for b in text):
        raise FrameError(f"line is empty or not printable ASCII: {_show(line)}")
    body, sep, crc_text = text.rpartition(b" *")
    if not sep:
        raise FrameError(f"line has no ' *<crc>' checksum field: {_show(line)}")
    crc_str = crc_text.decode("ascii")
    if not _HEX2_RE.match(crc_str):
        raise FrameError(f"checksum field {crc_str!r} is not two upper-case hex digits: {_show(line)}")
    expected = crc8(body)
    if int(crc_str, 16) != expected:
        raise ChecksumError(f"checksum mismatch (line says {crc_str}, body gives {expected:02X}): {_show(line)}")
    tokens = body.decode("ascii").split(" ")
    if len(tokens) < 2 or any(not token for token in tokens):
        raise MessageError(f"need '<VERB> <seq>' separated by single spaces: {_show(line)}")
    verb, seq_text, *fields = tokens
    if verb not in HOST_VERBS and verb not in DEVICE_VERBS:
        raise MessageError(f"unknown verb {verb!r}: {_show(line)}")
    if not _SEQ_RE.match(seq_text) or int(seq_text) > SEQ_MAX:
        raise MessageError(f"seq {seq_text!r} is not an integer in 0..{SEQ_MAX}: {_show(line)}")
    for field in fields:
        if not _FIELD_RE.match(field):
            raise MessageError(f"field {field!r} has characters outside letters, digits, '_', '.', '-': {_show(line)}")
    message = Message(verb, int(seq_text), tuple(fields))
    if verb == "SET":
        if not 1 <= len(fields) <= MAX_CHANNELS:
            raise MessageError(f"SET needs 1..{MAX_CHANNELS} pressures, got {len(fields)}: {_show(line)}")
        message.ints()
    elif verb in HOST_VERBS and fields:
        raise MessageError(f"{verb} takes no fields, got {len(fields)}: {_show(line)}")
    elif verb == "NAK" and len(fields) != 1:
        raise MessageError(f"NAK needs exactly one reason, got {len(fields)}: {_show(line)}")
    return message


def seq_of(body: bytes) -> int:
    """Best-effort seq of a damaged line (0 when unreadable), for the device's NAK."""
    parts = body.split(b" ")
    if len(parts) >= 2 and parts[1].isdigit() and len(parts[1]) <= 5 and int(parts[1]) <= SEQ_MAX:
        return int(parts[1])
    return 0


class LineBuffer:
    """Splits a byte stream into lines ending in ``terminator``.

    A run of more than ``max_bytes`` bytes without a terminator is handed out
    as one over-long chunk (so that :func:`decode` reports it) and dropped.
    """

    def __init__(self, terminator: bytes = b"\n", max_bytes: int = MAX_LINE_BYTES) -> None:
        self.terminator = terminator
        self.max_bytes = max_bytes
        self._buf = bytearray()

    def feed(self, data: bytes) -> list[bytes]:
        """Add received bytes; return the complete lines (terminator included) now available."""
        self._buf.extend(data)
        lines = []
        while True:
            end = self._buf.find(self.terminator)
            if end < 0:
                if len(self._buf) > self.max_bytes:
                    lines.append(bytes(self._buf))
                    self._buf.clear()
                return lines
            end += len(self.terminator)
            lines.append(bytes(self._buf[:end]))
            del self._buf[:end]

    def pending(self) -> bytes:
        """Bytes received after the last complete line."""
        return bytes(self._buf)

    def clear(self) -> None:
        """Drop the bytes of an unfinished line."""
        self._buf.clear()
