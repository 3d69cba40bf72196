"""A device emulator on a pseudo-terminal, served by one background thread.

The emulator owns the pty master; drivers open :attr:`PtyDevice.port` (the
slave path) with pyserial exactly as they would open ``/dev/ttyACM0``.
Subclasses implement :meth:`handle_line` (called for every received line)
and optionally :meth:`tick` (called at least every ``poll_s`` seconds).
Replies are queued with an optional delay so the thread never sleeps.
Closing the master (``disconnect()``, ``stop()``) makes the driver's next
read or write fail the way an unplugged USB adapter does. POSIX only.
"""

from __future__ import annotations

import errno
import heapq
import itertools
import os
import select
import threading
import time
import tty
from abc import ABC, abstractmethod

from ..protocol import LineBuffer

__all__ = ["PtyDevice"]


class PtyDevice(ABC):
    """Base class: a pty, a reader thread, a line splitter and a reply queue (times in s)."""

    def __init__(self, terminator: bytes, max_line_bytes: int, poll_s: float = 0.01) -> None:
        self._terminator = terminator
        self._lines = LineBuffer(terminator, max_line_bytes)
        self._poll_s = poll_s
        self._lock = threading.RLock()
        self._stop_event = threading.Event()
        self._thread: threading.Thread | None = None
        self._master: int | None = None
        self._slave: int | None = None
        self._outbox: list[tuple[float, int, bytes]] = []
        self._order = itertools.count()
        self.port: str = ""
        """Path of the pty slave that a driver opens."""
        self.disconnected = False
        """True once the emulator closed its end (fault or stop)."""

    # -------------------------------------------------------------- lifecycle

    def start(self) -> "PtyDevice":
        """Open the pty and start serving; returns self."""
        if self._thread is not None:
            raise RuntimeError(f"{type(self).__name__} is already started")
        master, slave = os.openpty()
        tty.setraw(slave)  # no echo, no CR/LF translation, before any driver opens it
        os.set_blocking(master, False)
        self._master, self._slave = master, slave
        self.port = os.ttyname(slave)
        self._thread = threading.Thread(target=self._serve, name=f"{type(self).__name__} {self.port}", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        """Stop the thread and close the pty (the driver then sees a disconnect)."""
        self._stop_event.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=2.0)
        self._close_fds()
        self.on_stop()

    def disconnect(self) -> None:
        """Close the pty now, as if the cable were pulled; the thread ends."""
        self._stop_event.set()
        self._close_fds()

    def __enter__(self) -> "PtyDevice":
        return self.start()

    def __exit__(self, exc_type, exc, tb) -> None:
        self.stop()

    # -------------------------------------------------------------- for subclasses

    @abstractmethod
    def handle_line(self, line: bytes, t: float) -> None:
        """React to one received line (terminator included) at monotonic time ``t``."""

    def tick(self, t: float) -> None:
        """Periodic hook at monotonic time ``t`` (device watchdogs, dynamics)."""

    def on_stop(self) -> None:
        """Hook after the pty is closed (flush logs)."""

    def send(self, data: bytes, delay_s: float = 0.0) -> None:
        """Queue ``data`` to the host, written ``delay_s`` seconds from now."""
        with self._lock:
            heapq.heappush(self._outbox, (time.monotonic() + max(0.0, delay_s), next(self._order), data))

    # -------------------------------------------------------------- internals

    def _close_fds(self) -> None:
        with self._lock:
            self.disconnected = True
            for name in ("_master", "_slave"):
                fd = getattr(self, name)
                if fd is not None:
                    try:
                        os.close(fd)
                    except OSError:
                        pass
                    setattr(self, name, None)
            self._outbox.clear()

    def _flush_outbox(self, now: float) -> float:
        """Write due replies; return seconds until the next one (or poll_s)."""
        with self._lock:
            while self._outbox and self._outbox[0][0] <= now and self._master is not None:
                _, _, data = heapq.heappop(self._outbox)
                try:
                    os.write(self._master, data)
                except BlockingIOError:
                    pass  # host not reading and the pty buffer is full: drop, like a UART overrun
                except OSError as exc:
                    if exc.errno not in (errno.EIO, errno.EBADF):
                        raise
            if self._outbox:
                return max(0.0, min(self._poll_s, self._outbox[0][0] - now))
            return self._poll_s

    def _serve(self) -> None:
        while not self._stop_event.is_set():
            wait = self._flush_outbox(time.monotonic())
            master = self._master
            if master is None:
                return
            try:
                readable, _, _ = select.select([master], [], [], wait)
            except (OSError, ValueError):
                return
            now = time.monotonic()
            if readable:
                try:
                    data = os.read(master, 4096)
                except BlockingIOError:
                    data = b""
                except OSError:
                    return
                for line in self._lines.feed(data):
                    if self._stop_event.is_set():
                        return
                    with self._lock:
                        self.handle_line(line, now)
            with self._lock:
                if self._master is None:
                    return
                self.tick(now)
