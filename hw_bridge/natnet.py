"""OptiTrack Motive's NatNet stream: the frame-of-data subset a soft-robot rig needs, over UDP.

Seed 003 tracks a rigid body at the end of every segment of the trunk arm with OptiTrack
(Motive, 100 frames/s) and Motive also relays the NI DAQ's analog inputs (the strip voltages,
1000 Hz) to its clients. This module implements the subset itself (no dependency beyond the
standard library and numpy); the PyPI ``natnet`` client decodes the emulator's frames identically
but is not used here (hw_bridge/README.md, "NatNet versions", says why).

**Packet layout** followed: NatNet 3.0/3.1 as unpacked by the NatNet SDK's Python sample
``NatNetClient.py`` (``__unpackMocapData``, ``__unpackRigidBody``, ``__unpackDevice``; the Linux
translation github.com/b4be1/packet-client-linux, NatNetClient.py, is the one read for this
module); the 2.x and 4.1 differences below as the PyPI ``natnet`` 0.3.0 client (``data_frame.py``)
reads them, which the tests also use as an independent decoder of the emulator's frames.
All integers and floats are little-endian.

    packet         uint16 message id, uint16 payload bytes, payload
    message ids    0 NAT_CONNECT (client -> server, payload ignored: "Ping\\0" or empty)
                   1 NAT_SERVERINFO (reply: char name[256], uint8 app_version[4],
                     uint8 natnet_version[4], further fields ignored)
                   7 NAT_FRAMEOFDATA
    frame of data  int32 frame number
    (NatNet 3.x)   int32 n marker sets; each: name\\0, int32 n markers, n x float32[3]
                   int32 n unlabeled markers, n x float32[3]
                   int32 n rigid bodies; each: int32 id, float32 x y z (m),
                         float32 qx qy qz qw, float32 mean marker error (m),
                         int16 params (bit 0: tracking valid)
                   int32 n skeletons; each: int32 id, int32 n rigid bodies (as above)
                   int32 n labeled markers; each: int32 id, float32[3], float32 size,
                         int16 params, float32 residual
                   int32 n force plates; each: int32 id, int32 n channels,
                         each channel int32 n samples, n x float32
                   int32 n devices; same layout as force plates (NI-DAQ analog inputs, V)
                   uint32 timecode, uint32 timecode sub, float64 timestamp (s),
                   uint64 mid-exposure, uint64 data-received, uint64 transmit (clock ticks),
                   int16 frame params
                   (up to 4 trailing bytes, e.g. an end-of-data int32, are tolerated)

**Versions** (:class:`Layout`; the version is the one the server's NAT_SERVERINFO reply to
NAT_CONNECT states, and every frame is decoded with it):

- 2.7 <= v < 3.0: each rigid body carries, after its quaternion, int32 n markers, n x float32[3]
  positions, n x int32 ids, n x float32 sizes (kept as ``RigidBody.markers_m``); labeled markers
  have no residual; the suffix has no high-resolution stamps (timecode, sub, float64 timestamp,
  int16 params); force plates from 2.9, devices from 2.11 (absent before: no DAQ channels).
  Before 2.7 the timestamp is float32 and before 2.6 there is no tracking-valid bit: refused.
- 3.0, 3.1 and 4.0: the layout above.
- 4.1 and later 4.x: every section count is followed by a uint32 byte size of the section (checked:
  a disagreeing size raises NatNetFormatError), and an *asset* section (int32 id, n rigid bodies as
  3.x, n markers as labeled markers) comes between skeletons and labeled markers.
- 5.x and later: ``DeviceMismatch`` (unknown layout; never guessed).

Marker sets, markers, skeletons, assets and force plates are parsed to stay aligned, then dropped.

**Units**: positions in m (Motive's streaming default), quaternions returned scalar first
(w, x, y, z) although the wire order is (x, y, z, w), DAQ device samples as float32 volts.

**Tracking lost**: Motive keeps streaming a rigid body it lost with bit 0 of its params
cleared (its pose is then the last one or zeros), or drops it from the frame. Neither ever
comes back as a pose: :meth:`NatNetClient.rigid_bodies` re-reads up to ``missing_retries`` new
frames and then raises :class:`~softenvs.hw.errors.SensorMissing` naming the id, its role and
what the frame said. No new frame within ``timeout_s`` raises ``DeviceTimeout``; packets that
keep repeating one frame number raise ``SensorMissing`` (frozen stream); ``retries + 1``
undecodable packets in a row raise ``DeviceProtocolError``. There is no degraded mode.

**Transport**: the client binds a UDP socket to ``(local_ip, data_port)`` (joining
``multicast_group`` if given: Motive's multicast mode, default 239.255.42.99:1511) and sends
NAT_CONNECT from it to the server's command port (1510); the server answers there and, in
unicast mode, streams frames to that socket. The emulator (``softenvs.hw.emulators.natnet``)
streams to every client that connected.
"""

from __future__ import annotations

import errno
import select
import socket
import struct
import time
from dataclasses import dataclass, field

import numpy as np

from .errors import DeviceDisconnected, DeviceMismatch, DeviceProtocolError, DeviceTimeout, SensorMissing
from .protocol import ProtocolError

__all__ = ["Layout", "supported", "NAT_CONNECT", "NAT_SERVERINFO", "NAT_FRAMEOFDATA", "COMMAND_PORT", "DATA_PORT", "MULTICAST_GROUP",
           "NatNetFormatError", "RigidBody", "NatNetFrame", "encode_packet", "decode_packet", "encode_frame",
           "decode_frame", "encode_server_info", "decode_server_info", "NatNetClient"]

NAT_CONNECT = 0
NAT_SERVERINFO = 1
NAT_FRAMEOFDATA = 7
COMMAND_PORT = 1510
DATA_PORT = 1511
MULTICAST_GROUP = "239.255.42.99"
MAX_PACKET_BYTES = 65_503
"""Largest NatNet payload (uint16 size field, one UDP datagram)."""
_MAX_COUNT = 10_000
"""Counts above this in a frame are taken as garbage (a real frame holds far fewer of anything)."""

_I32 = struct.Struct("<i")
_HDR = struct.Struct("<HH")
_SUFFIX = struct.Struct("<IId3Qh")


class NatNetFormatError(ProtocolError):
    """A NatNet packet that is cut short, inconsistent or of an unsupported layout."""


@dataclass(frozen=True)
class RigidBody:
    """One rigid body of a frame: ``position_m`` (3,), ``quat_wxyz`` (4,), ``mean_error_m``, ``tracking_valid``."""

    id: int
    position_m: np.ndarray
    quat_wxyz: np.ndarray
    mean_error_m: float = 0.0
    tracking_valid: bool = True
    markers_m: np.ndarray | None = None
    """Before NatNet 3.0 each body carries its markers' positions (n, 3) m; None from 3.0 on."""


@dataclass(frozen=True)
class NatNetFrame:
    """A decoded frame of data: ``rigid_bodies`` {id: RigidBody}, ``devices`` {id: (n_channels, n_samples) V},
    ``timestamp_s`` (Motive's clock), ``received_t`` (host ``time.monotonic`` at reception)."""

    frame_number: int
    rigid_bodies: dict[int, RigidBody]
    devices: dict[int, np.ndarray] = field(default_factory=dict)
    timestamp_s: float = 0.0
    received_t: float = 0.0


# ---------------------------------------------------------------------------------- codec

def encode_packet(message_id: int, payload: bytes) -> bytes:
    if len(payload) > MAX_PACKET_BYTES:
        raise NatNetFormatError(f"NatNet payload of {len(payload)} bytes exceeds {MAX_PACKET_BYTES}")
    return _HDR.pack(message_id, len(payload)) + payload


def decode_packet(data: bytes) -> tuple[int, bytes]:
    """(message id, payload) of one datagram; NatNetFormatError if its size field disagrees."""
    if len(data) < _HDR.size:
        raise NatNetFormatError(f"NatNet packet of {len(data)} bytes is shorter than its 4-byte header")
    msg, n = _HDR.unpack_from(data)
    if n != len(data) - _HDR.size:
        raise NatNetFormatError(f"NatNet packet (message {msg}) says {n} payload bytes but carries {len(data) - 4}")
    return msg, bytes(data[4:])


def encode_server_info(name: str = "Motive", app_version=(2, 1, 0, 0), natnet_version=(3, 1, 0, 0)) -> bytes:
    raw = name.encode("utf-8")[:255]
    return encode_packet(NAT_SERVERINFO, raw + b"\0" * (256 - len(raw)) + bytes(app_version) + bytes(natnet_version))


def decode_server_info(payload: bytes) -> tuple[str, tuple[int, ...], tuple[int, ...]]:
    """(server name, app version, NatNet version) of a NAT_SERVERINFO payload."""
    if len(payload) < 264:
        raise NatNetFormatError(f"NAT_SERVERINFO payload of {len(payload)} bytes is shorter than 264")
    name = payload[:256].split(b"\0", 1)[0].decode("utf-8", errors="replace")
    return name, tuple(payload[256:260]), tuple(payload[260:264])


_F32 = struct.Struct("<f")
_RB_POSE = struct.Struct("<i3f4f")
_LM3 = struct.Struct("<i3ffhf")  # labeled marker, 3.x+: id, position, size, params, residual
_LM2 = struct.Struct("<i3ffh")  # 2.6 <= v < 3: no residual
_SUFFIX2 = struct.Struct("<IIdh")  # 2.7 <= v < 3: no high-resolution stamps


@dataclass(frozen=True)
class Layout:
    """Which NatNet frame-of-data fields a protocol version carries (see the module docstring)."""

    version: tuple[int, ...]

    @property
    def rb_markers(self) -> bool:  # per-body marker positions, ids, sizes: before 3.0 only
        return self.version[:2] < (3, 0)

    @property
    def hires_stamps(self) -> bool:  # mid-exposure, data-received, transmit stamps; labeled-marker residual
        return self.version[:2] >= (3, 0)

    @property
    def block_sizes(self) -> bool:  # a uint32 byte size after every section count
        return self.version[:2] >= (4, 1)

    @property
    def assets(self) -> bool:  # the asset section between skeletons and labeled markers
        return self.version[:2] >= (4, 1)

    @property
    def force_plates(self) -> bool:
        return self.version[:2] >= (2, 9)

    @property
    def devices(self) -> bool:
        return self.version[:2] >= (2, 11)


def supported(version) -> bool:
    """True for the NatNet versions decoded here: 2.7 to 4.x (2.7: tracking-valid bit and float64 timestamp)."""
    v = tuple(version)[:2]
    return (2, 7) <= v < (5, 0)


def _layout(version) -> Layout:
    v = tuple(int(x) for x in version) + (0,) * (4 - len(tuple(version)))
    if not supported(v):
        raise NatNetFormatError(f"NatNet {'.'.join(map(str, v))} frames are not decoded (2.7 to 4.x are)")
    return Layout(v)


def _section(lay: Layout, items: list[bytes]) -> bytes:
    body = b"".join(items)
    return _I32.pack(len(items)) + (_I32.pack(len(body)) if lay.block_sizes else b"") + body


def _rigid_body_bytes(rb: RigidBody, lay: Layout) -> bytes:
    w, x, y, z = (float(v) for v in rb.quat_wxyz)
    out = _RB_POSE.pack(int(rb.id), *(float(v) for v in rb.position_m), x, y, z, w)
    if lay.rb_markers:
        m = np.zeros((0, 3)) if rb.markers_m is None else np.asarray(rb.markers_m, float).reshape(-1, 3)
        out += _I32.pack(len(m)) + m.astype("<f4").tobytes()
        out += np.arange(1, len(m) + 1, dtype="<i4").tobytes() + np.full(len(m), 0.014, "<f4").tobytes()
    return out + struct.pack("<fh", float(rb.mean_error_m), 1 if rb.tracking_valid else 0)


def encode_frame(frame_number: int, rigid_bodies, devices: dict | None = None, timestamp_s: float = 0.0,
                 version=(3, 1, 0, 0)) -> bytes:
    """A NAT_FRAMEOFDATA packet in the layout of NatNet ``version`` with no marker sets, skeletons, assets,
    labeled markers or force plates.

    ``rigid_bodies``: iterable of :class:`RigidBody` (before 3.0 with their ``markers_m``);
    ``devices``: {id: array (n_channels, n_samples) V} (needs 2.11 or later; dropped before).
    """
    lay = _layout(version)
    out = [_I32.pack(frame_number), _section(lay, []), _section(lay, [])]  # marker sets, unlabeled markers
    out.append(_section(lay, [_rigid_body_bytes(rb, lay) for rb in rigid_bodies]))
    out.append(_section(lay, []))  # skeletons
    if lay.assets:
        out.append(_section(lay, []))
    out.append(_section(lay, []))  # labeled markers
    if lay.force_plates:
        out.append(_section(lay, []))
    if lay.devices:
        items = []
        for dev_id, channels in (devices or {}).items():
            ch = np.atleast_2d(np.asarray(channels, dtype="<f4"))
            items.append(_I32.pack(int(dev_id)) + _I32.pack(ch.shape[0])
                         + b"".join(_I32.pack(row.size) + row.tobytes() for row in ch))
        out.append(_section(lay, items))
    if lay.hires_stamps:
        out.append(_SUFFIX.pack(0, 0, float(timestamp_s), 0, 0, 0, 0))
    else:
        out.append(_SUFFIX2.pack(0, 0, float(timestamp_s), 0))
    return encode_packet(NAT_FRAMEOFDATA, b"".join(out))


class _Reader:
    def __init__(self, data: bytes, lay: Layout) -> None:
        self.d, self.o, self.lay = data, 0, lay

    def take(self, n: int) -> bytes:
        if n < 0 or self.o + n > len(self.d):
            raise NatNetFormatError(f"frame of data cut short at byte {self.o} (needed {n} more of {len(self.d)})")
        b = self.d[self.o:self.o + n]
        self.o += n
        return b

    def i32(self) -> int:
        return _I32.unpack(self.take(4))[0]

    def count(self, what: str) -> int:
        n = self.i32()
        if not 0 <= n <= _MAX_COUNT:
            raise NatNetFormatError(f"frame of data holds an implausible {what} count {n}")
        return n

    def section(self, what: str):
        """(count, end offset or None) of a section; 4.1+ carries the section's byte size after its count."""
        n = self.count(what)
        if not self.lay.block_sizes:
            return n, None
        size = self.i32()
        if not 0 <= size <= len(self.d) - self.o:
            raise NatNetFormatError(f"{what} section claims {size} bytes, {len(self.d) - self.o} are left")
        return n, self.o + size

    def end(self, what: str, end) -> None:
        if end is not None and self.o != end:
            raise NatNetFormatError(f"{what} section ends at byte {self.o}, its stated byte size at {end}")

    def name(self) -> None:
        end = self.d.find(b"\0", self.o, self.o + 256)
        if end < 0:
            raise NatNetFormatError(f"unterminated marker set name at byte {self.o}")
        self.o = end + 1

    def rigid_body(self) -> RigidBody:
        rid, px, py, pz, qx, qy, qz, qw = _RB_POSE.unpack(self.take(_RB_POSE.size))
        markers = None
        if self.lay.rb_markers:
            n = self.count("rigid body marker")
            markers = np.frombuffer(self.take(12 * n), dtype="<f4").astype(float).reshape(n, 3)
            self.take(8 * n)  # marker ids (int32) and sizes (float32)
        err, params = struct.unpack("<fh", self.take(6))
        pos, q = np.array([px, py, pz]), np.array([qw, qx, qy, qz])
        return RigidBody(rid, pos, q, float(err), bool(params & 0x01), markers)

    def channels(self) -> np.ndarray:
        rows = [np.frombuffer(self.take(4 * self.count("sample")), dtype="<f4").astype(float)
                for _ in range(self.count("channel"))]
        width = max((r.size for r in rows), default=0)
        out = np.full((len(rows), width), np.nan)
        for i, r in enumerate(rows):
            out[i, : r.size] = r
        return out


def decode_frame(payload: bytes, received_t: float = 0.0, version=(3, 1, 0, 0)) -> NatNetFrame:
    """Decode a NAT_FRAMEOFDATA payload laid out as NatNet ``version`` (2.7 to 4.x); NatNetFormatError if it
    is not one (cut short, implausible counts, a 4.1+ section whose byte size disagrees, trailing bytes)."""
    lay = _layout(version)
    r = _Reader(bytes(payload), lay)
    number = r.i32()
    n, end = r.section("marker set")
    for _ in range(n):
        r.name()
        r.take(12 * r.count("marker"))
    r.end("marker set", end)
    n, end = r.section("unlabeled marker")
    r.take(12 * n)
    r.end("unlabeled marker", end)
    bodies: dict[int, RigidBody] = {}
    n, end = r.section("rigid body")
    for _ in range(n):
        rb = r.rigid_body()
        if rb.id in bodies:
            raise NatNetFormatError(f"frame {number} lists rigid body {rb.id} twice")
        bodies[rb.id] = rb
    r.end("rigid body", end)
    n, end = r.section("skeleton")
    for _ in range(n):
        r.i32()
        for _ in range(r.count("skeleton bone")):
            r.rigid_body()
    r.end("skeleton", end)
    if lay.assets:
        n, end = r.section("asset")
        for _ in range(n):
            r.i32()
            r.take((_RB_POSE.size + 6) * r.count("asset rigid body"))
            r.take(_LM3.size * r.count("asset marker"))
        r.end("asset", end)
    n, end = r.section("labeled marker")
    r.take((_LM3.size if lay.hires_stamps else _LM2.size) * n)
    r.end("labeled marker", end)
    if lay.force_plates:
        n, end = r.section("force plate")
        for _ in range(n):
            r.i32()
            r.channels()
        r.end("force plate", end)
    devices = {}
    if lay.devices:
        n, end = r.section("device")
        for _ in range(n):
            dev = r.i32()
            devices[dev] = r.channels()
        r.end("device", end)
    if lay.hires_stamps:
        _, _, stamp, *_ = _SUFFIX.unpack(r.take(_SUFFIX.size))
    else:
        _, _, stamp, _ = _SUFFIX2.unpack(r.take(_SUFFIX2.size))
    if len(r.d) - r.o > 4:
        raise NatNetFormatError(f"frame {number} has {len(r.d) - r.o} unexpected trailing bytes")
    for rb in bodies.values():
        if not (np.all(np.isfinite(rb.position_m)) and np.all(np.isfinite(rb.quat_wxyz))):
            raise NatNetFormatError(f"frame {number}: rigid body {rb.id} has a non-finite pose")
        if rb.tracking_valid and not 0.5 < np.linalg.norm(rb.quat_wxyz) < 1.5:
            raise NatNetFormatError(f"frame {number}: rigid body {rb.id} quaternion is not unit")
    return NatNetFrame(number, bodies, devices, float(stamp), received_t)


# ---------------------------------------------------------------------------------- client

class NatNetClient:
    """Reads rigid bodies (and NI-DAQ device channels) from a NatNet 2.7-4.x server over UDP.

    ``server``: IP of the Motive PC; ``command_port`` (1510); ``data_port``: local port the frames
    arrive on (1511 for Motive; 0: any free port, unicast only); ``multicast_group``: join it
    (Motive's multicast mode) or None (unicast); ``timeout_s``: longest wait (s) for a reply or a new
    frame; ``retries``: undecodable packets tolerated in a row, and NAT_CONNECT re-sends;
    ``missing_retries``: new frames re-read before an untracked rigid body raises. Close it (or use
    ``with``) to release the socket.
    """

    def __init__(self, server: str = "127.0.0.1", command_port: int = COMMAND_PORT, data_port: int = 0, *,
                 multicast_group: str | None = None, local_ip: str = "0.0.0.0", timeout_s: float = 0.5,
                 retries: int = 3, missing_retries: int = 3) -> None:
        self.server, self.command_port = server, int(command_port)
        self.timeout_s, self.retries, self.missing_retries = float(timeout_s), int(retries), int(missing_retries)
        self.where = f"NatNet server {server}:{command_port}"
        self.server_name = ""
        self.natnet_version: tuple[int, ...] = ()
        self.bad_packets = 0
        """Undecodable packets seen (and skipped) so far."""
        self.last_frame: NatNetFrame | None = None
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
        try:
            self._sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            self._sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
            self._sock.bind((local_ip, int(data_port)))
            if multicast_group is not None:
                mreq = socket.inet_aton(multicast_group) + socket.inet_aton(local_ip)
                self._sock.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, mreq)
            self._sock.setblocking(False)
        except OSError as exc:
            self._sock.close()
            raise DeviceDisconnected(f"{self.where}: cannot open the data socket on {local_ip}:{data_port}: "
                                     f"{exc.strerror or exc}") from None

    # ------------------------------------------------------------------ public API

    def connect(self) -> tuple[int, ...]:
        """Send NAT_CONNECT and wait for NAT_SERVERINFO; returns the NatNet version the frames are then decoded
        with (2.7 to 4.x; others raise DeviceMismatch)."""
        for _ in range(1 + self.retries):
            self._send(encode_packet(NAT_CONNECT, b""))
            deadline = time.monotonic() + self.timeout_s
            while True:
                pkt = self._recv(deadline)
                if pkt is None:
                    break
                try:
                    msg, payload = decode_packet(pkt)
                    if msg != NAT_SERVERINFO:
                        continue  # frames of a multicast stream may arrive first
                    self.server_name, _, self.natnet_version = decode_server_info(payload)
                except NatNetFormatError:
                    self.bad_packets += 1
                    continue
                if not supported(self.natnet_version):
                    raise DeviceMismatch(f"{self.where} streams NatNet {'.'.join(map(str, self.natnet_version))}; "
                                         "softenvs.hw.natnet decodes NatNet 2.7 to 4.x")
                return self.natnet_version
        raise DeviceTimeout(f"no NAT_SERVERINFO reply from {self.where} after {1 + self.retries} NAT_CONNECT(s) "
                            f"of {self.timeout_s:g} s; is Motive streaming?")

    def read_frame(self) -> NatNetFrame:
        """The newest frame newer than the last one returned (waits up to ``timeout_s``)."""
        if not self.natnet_version:
            raise DeviceDisconnected(f"{self.where}: call connect() first")
        last = self.last_frame.frame_number if self.last_frame is not None else None
        deadline = time.monotonic() + self.timeout_s
        newest: NatNetFrame | None = None
        bad_run, repeats = 0, 0
        while True:
            pkt = self._recv(deadline if newest is None else 0.0)
            if pkt is None:
                if newest is not None:
                    break
                if repeats:
                    raise SensorMissing(f"{self.where}: the frame counter is stuck at {last} ({repeats} repeats in "
                                        f"{self.timeout_s:g} s): the stream froze")
                raise DeviceTimeout(f"no new frame from {self.where} within {self.timeout_s:g} s"
                                    + (f" (last frame {last})" if last is not None else ""))
            try:
                msg, payload = decode_packet(pkt)
                if msg != NAT_FRAMEOFDATA:
                    continue
                frame = decode_frame(payload, time.monotonic(), self.natnet_version)
            except NatNetFormatError as exc:
                self.bad_packets += 1
                bad_run += 1
                if bad_run > self.retries:
                    raise DeviceProtocolError(f"{self.where}: {bad_run} undecodable packets in a row; last: {exc}") \
                        from None
                continue
            bad_run = 0
            if last is not None and frame.frame_number == last:
                repeats += 1
                continue
            newest = frame
        self.last_frame = newest
        return newest

    def rigid_bodies(self, roles: dict[str, int]) -> tuple[NatNetFrame, dict[str, RigidBody]]:
        """A new frame in which every rigid body of ``roles`` ({role: id}) is tracked.

        Re-reads up to ``missing_retries`` new frames; then raises SensorMissing naming each missing body.
        """
        for attempt in range(1 + self.missing_retries):
            frame = self.read_frame()
            problems = []
            for role, rid in roles.items():
                rb = frame.rigid_bodies.get(rid)
                if rb is None:
                    problems.append(f"rigid body {rid} ({role}) absent from the frame")
                elif not rb.tracking_valid:
                    problems.append(f"rigid body {rid} ({role}) not tracked (tracking valid bit clear)")
            if not problems:
                return frame, {role: frame.rigid_bodies[rid] for role, rid in roles.items()}
        raise SensorMissing(f"{self.where}: {'; '.join(problems)} in frame {frame.frame_number} and the "
                            f"{self.missing_retries} frame(s) before it")

    def close(self) -> None:
        self._sock.close()

    def __enter__(self) -> "NatNetClient":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------ internals

    def _send(self, data: bytes) -> None:
        try:
            self._sock.sendto(data, (self.server, self.command_port))
        except OSError as exc:
            raise DeviceDisconnected(f"{self.where}: sending failed: {exc.strerror or exc}") from None

    def _recv(self, deadline: float) -> bytes | None:
        """One datagram, or None when none arrives before ``deadline`` (monotonic s)."""
        while True:
            if self._sock.fileno() < 0:
                raise DeviceDisconnected(f"{self.where}: the client is closed")
            try:
                return self._sock.recv(MAX_PACKET_BYTES + 4)
            except BlockingIOError:
                pass
            except ConnectionRefusedError:
                raise DeviceDisconnected(f"{self.where} refused the connection (no server on that port)") from None
            except OSError as exc:
                if exc.errno == errno.EINTR:
                    continue
                raise DeviceDisconnected(f"{self.where}: receiving failed: {exc.strerror or exc}") from None
            wait = deadline - time.monotonic()
            if wait <= 0:
                return None
            select.select([self._sock], [], [], min(wait, 0.05))
