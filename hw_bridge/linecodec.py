"""The line codecs of the RB1-framed device protocols (PROTOCOL.md): DT1 (the DTPM's servo controller,
softenvs.hw.dtpm), PV1 and CT1 (PAUL's valve controller and camera tracker, softenvs.hw.paul).

Shared by the drivers and their emulators (softenvs.hw.emulators), so that neither imports the other.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from . import protocol
from .protocol import ChecksumError, FrameError, MessageError, crc8

__all__ = ["DT1_VERSION", "DT1_HOST_VERBS", "DEVICE_VERBS", "encode", "decode", "PV1_HOST_VERBS", "CT1_HOST_VERBS",
           "TIP_UNIT_M", "encode_pv1", "decode_pv1", "encode_ct1", "decode_ct1"]

DT1_VERSION = "DT1"
DT1_HOST_VERBS = frozenset({"PWM", "READ", "PING", "ESTOP", "RESUME"})
DEVICE_VERBS = frozenset({"ACK", "NAK"})


# ---------------------------------------------------------------------------------- DT1 codec

def encode(verb: str, seq: int, fields: Sequence[object] = (), host_verbs: frozenset = DT1_HOST_VERBS) -> bytes:
    """One line of DT1 (or of another RB1-framed protocol with ``host_verbs``), checksum and newline included."""
    if verb not in host_verbs and verb not in DEVICE_VERBS:
        raise MessageError(f"unknown verb {verb!r}")
    if isinstance(seq, bool) or not isinstance(seq, int) or not 0 <= seq <= protocol.SEQ_MAX:
        raise MessageError(f"seq must be an integer in 0..{protocol.SEQ_MAX}, got {seq!r}")
    texts = [str(int(f)) if isinstance(f, (int, np.integer)) and not isinstance(f, bool) else str(f) for f in fields]
    for t in texts:
        if not protocol._FIELD_RE.match(t):
            raise MessageError(f"field {t!r} is not a token of letters, digits, '_', '.' or '-'")
    body = " ".join([verb, str(seq), *texts]).encode("ascii")
    return body + b" *" + f"{crc8(body):02X}".encode("ascii") + b"\n"


def decode(line: bytes, host_verbs: frozenset = DT1_HOST_VERBS, int_verbs: frozenset = frozenset({"PWM"})
           ) -> protocol.Message:
    """Decode one DT1 line (or one of another RB1-framed protocol: ``host_verbs``, and the verbs whose fields
    are integers, ``int_verbs``); FrameError, ChecksumError or MessageError as :func:`softenvs.hw.protocol.decode`."""
    if not isinstance(line, (bytes, bytearray)):
        raise FrameError(f"line must be bytes, got {type(line).__name__}")
    line = bytes(line)
    if len(line) > protocol.MAX_LINE_BYTES:
        raise FrameError(f"line of {len(line)} bytes is longer than {protocol.MAX_LINE_BYTES}")
    if not line.endswith(b"\n"):
        raise FrameError(f"partial line (no terminating newline): {line[:40]!r}")
    text = line[:-2] if line.endswith(b"\r\n") else line[:-1]
    if not text or any(b < 0x20 or b > 0x7E for b in text):
        raise FrameError(f"line is empty or not printable ASCII: {line[:40]!r}")
    body, sep, crc_text = text.rpartition(b" *")
    if not sep or not protocol._HEX2_RE.match(crc_text.decode("ascii")):
        raise FrameError(f"line has no ' *<crc>' checksum field: {line[:40]!r}")
    if int(crc_text, 16) != crc8(body):
        raise ChecksumError(f"checksum mismatch (line says {crc_text.decode()}, body gives {crc8(body):02X})")
    tokens = body.decode("ascii").split(" ")
    if len(tokens) < 2 or any(not t for t in tokens):
        raise MessageError("need '<VERB> <seq>' separated by single spaces")
    verb, seq_text, *fields = tokens
    if verb not in host_verbs and verb not in DEVICE_VERBS:
        raise MessageError(f"unknown verb {verb!r}")
    if not protocol._SEQ_RE.match(seq_text) or int(seq_text) > protocol.SEQ_MAX:
        raise MessageError(f"seq {seq_text!r} is not an integer in 0..{protocol.SEQ_MAX}")
    if any(not protocol._FIELD_RE.match(f) for f in fields):
        raise MessageError("a field has characters outside letters, digits, '_', '.', '-'")
    msg = protocol.Message(verb, int(seq_text), tuple(fields))
    if verb in int_verbs:
        msg.ints()
    elif verb in host_verbs and fields:
        raise MessageError(f"{verb} takes no fields, got {len(fields)}")
    elif verb == "NAK" and len(fields) != 1:
        raise MessageError(f"NAK needs exactly one reason, got {len(fields)}")
    return msg


# ------------------------------------------------------------------------------ PV1 and CT1

PV1_HOST_VERBS = frozenset({"PULSE", "READ", "VENT", "ESTOP", "RESUME", "PING"})
CT1_HOST_VERBS = frozenset({"TIP"})
TIP_UNIT_M = 1e-5
"""CT1 position unit: 0.01 mm."""


def encode_pv1(verb: str, seq: int, fields: Sequence[object] = ()) -> bytes:
    return encode(verb, seq, fields, PV1_HOST_VERBS)


def decode_pv1(line: bytes) -> protocol.Message:
    return decode(line, PV1_HOST_VERBS, frozenset({"PULSE"}))


def encode_ct1(verb: str, seq: int, fields: Sequence[object] = ()) -> bytes:
    return encode(verb, seq, fields, CT1_HOST_VERBS)


def decode_ct1(line: bytes) -> protocol.Message:
    return decode(line, CT1_HOST_VERBS, frozenset())
