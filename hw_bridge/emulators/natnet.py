"""Loopback emulator of an OptiTrack Motive NatNet server (UDP on 127.0.0.1), NatNet 3.1 by default.

It answers NAT_CONNECT on its command port with NAT_SERVERINFO (stating ``natnet_version``) and
streams NAT_FRAMEOFDATA packets in that version's layout (:func:`softenvs.hw.natnet.encode_frame`:
2.7-2.x with per-body markers, 3.x/4.0, or 4.1+ with section byte sizes and an asset section; see
:mod:`softenvs.hw.natnet`) at ``rate_hz`` (100 frames/s, seed 003's camera
rate) to every client that connected. Each frame's rigid bodies come from ``poses(t_s)`` ->
{id: (position_m (3,), quat_wxyz (4,))} and its devices from ``devices(t_s)`` -> {id: array
(n_channels, n_samples) V} (both called in the emulator thread; ``t_s``: s since start).

Fault switches (:class:`NatNetFaults`, changed with :meth:`NatNetEmulator.inject`)::

    untracked       rigid body ids sent with the tracking-valid bit clear (pose zeroed, as Motive)
    omitted         rigid body ids left out of the frame
    drop_frames     frames not sent (count down)
    garble_frames   frames sent with their payload cut in half (header consistent; count down)
    freeze          keep re-sending the last frame number (a hung Motive)
    paused          send nothing (stream stopped)
    ignore_connect  do not answer NAT_CONNECT
    devices         {id: array (n_channels, n_samples)} sent instead of ``devices(t_s)`` (None: off)

``disconnect()`` closes the server socket: clients see no more frames and no reply to
NAT_CONNECT (UDP gives an unconnected client socket no error for a vanished server: silence,
hence ``DeviceTimeout``).
"""

from __future__ import annotations

import select
import socket
import threading
import time
from dataclasses import dataclass, field, fields
from typing import Callable

import numpy as np

from .. import natnet

__all__ = ["NatNetEmulator", "NatNetFaults"]

_MARKER_OFFSETS_M = np.array([[0.02, 0.0, 0.0], [0.0, 0.03, 0.0], [-0.015, -0.01, 0.01]])
"""Three markers per rigid body (m, world-aligned offsets), streamed with each body before NatNet 3.0."""


@dataclass
class NatNetFaults:
    untracked: set = field(default_factory=set)
    omitted: set = field(default_factory=set)
    drop_frames: int = 0
    garble_frames: int = 0
    freeze: bool = False
    paused: bool = False
    ignore_connect: bool = False
    devices: dict | None = None


class NatNetEmulator:
    """A NatNet server on ``127.0.0.1:<port>`` streaming ``poses``/``devices`` at ``rate_hz``."""

    def __init__(self, poses: Callable[[float], dict], devices: Callable[[float], dict] | None = None, *,
                 rate_hz: float = 100.0, host: str = "127.0.0.1", port: int = 0,
                 natnet_version: tuple[int, int, int, int] = (3, 1, 0, 0), mean_error_m: float = 2e-4,
                 faults: NatNetFaults | None = None) -> None:
        if not rate_hz > 0:
            raise ValueError(f"rate_hz must be positive, got {rate_hz!r}")
        self._poses, self._devices = poses, devices
        self.period_s = 1.0 / float(rate_hz)
        self.host, self._want_port = host, int(port)
        self.natnet_version = tuple(natnet_version)
        self._layout = natnet.Layout(self.natnet_version)
        self.mean_error_m = float(mean_error_m)
        self.faults = faults or NatNetFaults()
        self.port = 0
        """The command port clients send NAT_CONNECT to (bound at start)."""
        self.clients: list[tuple[str, int]] = []
        self.frames_sent = 0
        self.connects = 0
        self.frame_number = 0
        self.error: BaseException | None = None
        """An exception raised by ``poses``/``devices`` (it stops the stream)."""
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._sock: socket.socket | None = None
        self._thread: threading.Thread | None = None
        self._t0 = time.monotonic()

    def start(self) -> "NatNetEmulator":
        if self._thread is not None:
            raise RuntimeError("NatNetEmulator is already started")
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._sock.bind((self.host, self._want_port))
        self.port = self._sock.getsockname()[1]
        self._t0 = time.monotonic()
        self._thread = threading.Thread(target=self._serve, name=f"NatNetEmulator :{self.port}", daemon=True)
        self._thread.start()
        return self

    def inject(self, **switches) -> None:
        names = {f.name for f in fields(NatNetFaults)}
        unknown = sorted(set(switches) - names)
        if unknown:
            raise ValueError(f"unknown fault switch(es) {unknown}; known: {sorted(names)}")
        with self._lock:
            for k, v in switches.items():
                setattr(self.faults, k, set(v) if k in ("untracked", "omitted") else v)

    def disconnect(self) -> None:
        """Close the server socket now (the stream ends)."""
        self._stop.set()
        with self._lock:
            if self._sock is not None:
                self._sock.close()
                self._sock = None

    def stop(self) -> None:
        self.disconnect()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=2.0)

    def __enter__(self) -> "NatNetEmulator":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    # ------------------------------------------------------------------ internals

    def _frame(self, t_s: float) -> bytes:
        f = self.faults
        if not f.freeze:
            self.frame_number += 1
        bodies = []
        for rid, (pos, quat) in self._poses(t_s).items():
            if rid in f.omitted:
                continue
            if rid in f.untracked:
                bodies.append(natnet.RigidBody(rid, np.zeros(3), np.array([1.0, 0, 0, 0]), 0.0, False))
            else:
                pos = np.asarray(pos, float)
                markers = pos + _MARKER_OFFSETS_M if self._layout.rb_markers else None
                bodies.append(natnet.RigidBody(rid, pos, np.asarray(quat, float), self.mean_error_m, True, markers))
        devices = f.devices if f.devices is not None else self._devices(t_s) if self._devices is not None else None
        return natnet.encode_frame(self.frame_number, bodies, devices, t_s, self.natnet_version)

    def _serve(self) -> None:
        next_t = time.monotonic()
        while not self._stop.is_set():
            sock = self._sock
            if sock is None:
                return
            try:
                readable, _, _ = select.select([sock], [], [], max(0.0, next_t - time.monotonic()))
            except (OSError, ValueError):
                return
            with self._lock:
                if self._sock is None:
                    return
                if readable:
                    try:
                        data, addr = sock.recvfrom(65536)
                    except OSError:
                        data, addr = b"", None
                    try:
                        msg, _ = natnet.decode_packet(data)
                    except natnet.NatNetFormatError:
                        msg = None
                    if msg == natnet.NAT_CONNECT and not self.faults.ignore_connect:
                        self.connects += 1
                        if addr not in self.clients:
                            self.clients.append(addr)
                        sock.sendto(natnet.encode_server_info(natnet_version=self.natnet_version), addr)
                now = time.monotonic()
                if now < next_t:
                    continue
                next_t = max(next_t + self.period_s, now)
                f = self.faults
                if f.paused or not self.clients:
                    continue
                try:
                    pkt = self._frame(now - self._t0)
                except BaseException as exc:  # a broken simulator: stop streaming, keep the reason
                    self.error = exc
                    return
                if f.drop_frames > 0:
                    f.drop_frames -= 1
                    continue
                if f.garble_frames > 0:
                    f.garble_frames -= 1
                    payload = pkt[4:]
                    pkt = natnet.encode_packet(natnet.NAT_FRAMEOFDATA, payload[: len(payload) // 2])  # consistent header
                for addr in list(self.clients):
                    try:
                        sock.sendto(pkt, addr)
                    except OSError:
                        pass  # a client that went away (ICMP port unreachable)
                self.frames_sent += 1
