"""Serial-port plumbing shared by the drivers: open, write, read a line by a deadline.

pyserial failures become :mod:`softenvs.hw.errors` exceptions with one-line
messages; reading never blocks past the caller's deadline (time in seconds,
``time.monotonic`` clock).
"""

from __future__ import annotations

import time

import serial

try:
    import termios

    _PORT_ERRORS: tuple[type[BaseException], ...] = (serial.SerialException, OSError, termios.error)
except ImportError:  # Windows
    _PORT_ERRORS = (serial.SerialException, OSError)

from .errors import DeviceDisconnected, DeviceTimeout

_POLL_S = 0.02
"""Longest single blocking read; bounds how far a read can overrun a deadline."""


class SerialLink:
    """A pyserial port read in lines ending in ``terminator``, with deadlines in seconds."""

    def __init__(self, port: str, baudrate: int, terminator: bytes, max_line_bytes: int, write_timeout_s: float) -> None:
        self.port = port
        self.terminator = terminator
        self.max_line_bytes = max_line_bytes
        self._buf = bytearray()
        try:
            self._ser = serial.Serial(port, baudrate=baudrate, timeout=_POLL_S, write_timeout=write_timeout_s)
        except (*_PORT_ERRORS, ValueError) as exc:
            raise DeviceDisconnected(f"cannot open serial port {port}: {_reason(exc)}") from None

    @property
    def is_open(self) -> bool:
        return self._ser.is_open

    def discard_input(self) -> None:
        """Drop everything received so far (stale replies, halves of lines)."""
        self._buf.clear()
        try:
            self._ser.reset_input_buffer()
        except _PORT_ERRORS as exc:
            raise DeviceDisconnected(f"serial port {self.port} failed: {_reason(exc)}") from None

    def write(self, data: bytes) -> None:
        """Send ``data`` completely or raise DeviceTimeout / DeviceDisconnected."""
        try:
            self._ser.write(data)
            self._ser.flush()
        except serial.SerialTimeoutException:
            raise DeviceTimeout(f"writing to {self.port} blocked for {self._ser.write_timeout} s") from None
        except _PORT_ERRORS as exc:
            raise DeviceDisconnected(f"serial port {self.port} failed while writing: {_reason(exc)}") from None

    def readline(self, deadline: float) -> bytes:
        """Next line (terminator included) received before ``deadline``.

        Returns the bytes of an unfinished line (no terminator; ``b""`` if
        nothing came) when the deadline passes, or an over-long chunk of
        ``max_line_bytes + 1`` bytes when no terminator came in time.
        """
        while True:
            end = self._buf.find(self.terminator)
            if end >= 0:
                end += len(self.terminator)
                line = bytes(self._buf[:end])
                del self._buf[:end]
                return line
            if len(self._buf) > self.max_line_bytes:
                line = bytes(self._buf[: self.max_line_bytes + 1])
                del self._buf[: self.max_line_bytes + 1]
                return line
            if time.monotonic() >= deadline:
                line = bytes(self._buf)
                self._buf.clear()
                return line
            try:
                chunk = self._ser.read(max(1, self._ser.in_waiting))
            except _PORT_ERRORS as exc:
                raise DeviceDisconnected(f"serial port {self.port} failed while reading: {_reason(exc)}") from None
            self._buf.extend(chunk)

    def close(self) -> None:
        try:
            self._ser.close()
        except _PORT_ERRORS:
            pass


def _reason(exc: BaseException) -> str:
    text = str(exc).strip() or type(exc).__name__
    return text.splitlines()[0]
