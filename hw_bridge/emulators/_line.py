"""Base of the emulators of RB1-framed line devices (regulator bridge RB1, DTPM DT1, PAUL valves PV1).

:class:`LineDevice` is a :class:`~softenvs.hw.emulators._pty.PtyDevice` that decodes every received
line with its protocol's decoder, records it (:attr:`LineDevice.received`, ``on_received``, and a
JSON-lines log), answers damaged lines ``NAK CRC|FRAME|SYNTAX|VERB`` and lines carrying a device
verb (ACK/NAK) ``NAK VERB``, and passes every valid host command to the subclass's
:meth:`LineDevice._execute`. Its replies go through the fault switches of :class:`LineFaults`::

    drop_replies      execute, send nothing
    garble_replies    execute, send the reply with bytes overwritten (not ASCII)
    bad_crc_replies   execute, send the reply with a wrong checksum
    partial_replies   execute, send the first half of the reply, no newline
    nak_crc           do not execute, answer NAK CRC (as if the line arrived corrupted)
    delay_s           every reply leaves this many seconds late
    disconnect_after  close the pty when this many lines have been received
                      (the last one is recorded but neither executed nor answered)

The integer switches count down once per affected reply. Times in s (monotonic and wall clock).
"""

from __future__ import annotations

import json
import time
from abc import abstractmethod
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Callable, Sequence

from .. import protocol
from ..protocol import ChecksumError, FrameError, MessageError, ProtocolError
from ._pty import PtyDevice

__all__ = ["LineDevice", "LineFaults", "nak_seq", "check_switches"]


@dataclass
class LineFaults:
    """Fault-injection switches; the integer ones count down once per affected reply."""

    drop_replies: int = 0
    garble_replies: int = 0
    bad_crc_replies: int = 0
    partial_replies: int = 0
    nak_crc: int = 0
    delay_s: float = 0.0
    disconnect_after: int | None = None


def check_switches(faults_type: type, switches: dict) -> None:
    """ValueError naming the switches that are not fields of the dataclass ``faults_type``."""
    names = {f.name for f in fields(faults_type)}
    unknown = sorted(set(switches) - names)
    if unknown:
        raise ValueError(f"unknown fault switch(es) {unknown}; known: {sorted(names)}")


def nak_seq(line: bytes) -> int:
    """Seq a device puts in the NAK of a damaged line: :func:`softenvs.hw.protocol.seq_of` of the text
    before the first `` *``, with the terminator (``\\n``, then one ``\\r``) removed first, as the
    decoder does; so ``PING 5\\n`` (no checksum) is answered ``NAK 5 FRAME`` (the firmware's answer)."""
    text = line[:-1] if line.endswith(b"\n") else line
    text = text[:-1] if text.endswith(b"\r") else text
    return protocol.seq_of(text.split(b" *")[0])


class LineDevice(PtyDevice):
    """A line device on a pty. Subclasses set ``decode``/``encode`` (the protocol's codec),
    ``record_type`` (a dataclass ``(t_s, wall_time_s, raw, verb, seq, values, error)``),
    ``value_verb`` (the verb whose integer fields are recorded as ``values``) and ``log_device``
    (the ``"device"`` of each log line, whose ``t_s`` is then s since start; None: the record as it
    is, monotonic ``t_s``), and implement :meth:`_execute`."""

    record_type: type
    value_verb: str
    log_device: str | None = None

    def __init__(self, *, log_path: str | Path | None = None, faults: LineFaults | None = None,
                 on_received: Callable | None = None, max_line_bytes: int = protocol.MAX_LINE_BYTES) -> None:
        super().__init__(b"\n", max_line_bytes)
        self.faults = faults if faults is not None else LineFaults()
        self.on_received = on_received
        self.received: list = []
        """Every received line, decoded, in arrival order."""
        self._log_path = Path(log_path) if log_path is not None else None
        self._log_file = None
        self._lines_received = 0
        self._t_start = time.monotonic()

    @staticmethod
    @abstractmethod
    def decode(line: bytes) -> protocol.Message:
        """The protocol's decoder (FrameError, ChecksumError or MessageError on a bad line)."""

    @staticmethod
    @abstractmethod
    def encode(verb: str, seq: int, fields_: Sequence[object] = ()) -> bytes:
        """The protocol's encoder."""

    @abstractmethod
    def _execute(self, msg: protocol.Message, values: tuple[int, ...], t: float) -> None:
        """Carry out one valid host command received at monotonic time ``t`` (s) and reply."""

    # -------------------------------------------------------------- public

    def start(self) -> "LineDevice":
        self._t_start = time.monotonic()
        if self._log_path is not None:
            self._log_file = self._log_path.open("a", encoding="utf-8")
        super().start()
        return self

    def inject(self, **switches: object) -> None:
        """Set fault switches by name (see :class:`LineFaults`), thread-safely."""
        check_switches(LineFaults, switches)
        with self._lock:
            for name, value in switches.items():
                setattr(self.faults, name, value)

    def commands(self, verb: str | None = None) -> list:
        """Received commands that decoded, optionally only those with ``verb``."""
        with self._lock:
            return [c for c in self.received if c.error is None and (verb is None or c.verb == verb)]

    # -------------------------------------------------------------- internals

    def reply(self, verb: str, seq: int, fields_: Sequence[object] = ()) -> None:
        """Encode one reply and queue it through the fault switches."""
        line = self.encode(verb, seq, fields_)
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

    def _record(self, rec) -> None:
        self.received.append(rec)
        if self.on_received is not None:
            self.on_received(rec)
        if self._log_file is not None:
            d = asdict(rec)
            if self.log_device is not None:
                d = {"device": self.log_device, **d, "t_s": round(rec.t_s - self._t_start, 6)}
            self._log_file.write(json.dumps(d) + "\n")
            self._log_file.flush()

    def handle_line(self, line: bytes, t: float) -> None:
        wall = time.time()
        raw = line.decode("ascii", errors="backslashreplace").rstrip("\r\n")
        self._lines_received += 1
        try:
            msg = self.decode(line)
        except ProtocolError as exc:
            self._record(self.record_type(t, wall, raw, None, None, (), str(exc)))
            if self._disconnect_due():
                return
            reason = "CRC" if isinstance(exc, ChecksumError) else "FRAME" if isinstance(exc, FrameError) else "SYNTAX"
            if isinstance(exc, MessageError) and "unknown verb" in str(exc):
                reason = "VERB"
            self.reply("NAK", nak_seq(line), [reason])
            return
        values = msg.ints() if msg.verb == self.value_verb else ()
        self._record(self.record_type(t, wall, raw, msg.verb, msg.seq, values))
        if self._disconnect_due():
            return
        if self.faults.nak_crc > 0:
            self.faults.nak_crc -= 1
            self.reply("NAK", msg.seq, ["CRC"])
            return
        if msg.verb in protocol.DEVICE_VERBS:
            self.reply("NAK", msg.seq, ["VERB"])
            return
        self._execute(msg, values, t)

    def _disconnect_due(self) -> bool:
        limit = self.faults.disconnect_after
        if limit is not None and self._lines_received >= limit:
            self.disconnect()
            return True
        return False

    def on_stop(self) -> None:
        with self._lock:
            if self._log_file is not None:
                self._log_file.close()
                self._log_file = None
