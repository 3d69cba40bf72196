"""Seed 001's PAUL segment: the valve controller (inflation times, cord voltages) and the camera tracker.

The paper (Sections 3-4): each of the three bladders has an inlet valve (1.5 bar supply) and an
exhaust valve, and the input is how long each opens ("inflation times", [0, 1000] ms "for safety
reasons"); the stretch cords are read by INA3221 amplifiers on an Arduino Uno; the tip is tracked
by "a beacon consisting of three coloured balls and two cameras". The paper gives no protocol;
this bridge defines two, both framed like RB1 (CRC-8/SMBUS lines, PROTOCOL.md):

**PV1**, the valve controller (USB serial, 115200 8N1)::

    PULSE <seq> <t_1> <t_2> <t_3>   signed ms: > 0 inlet open, < 0 exhaust open for |t|; replaces
                                    running pulses; ACK echoes the times as applied (clamped)
    READ <seq>                      ACK <seq> <state> <mv_1> <mv_2> <mv_3>: IDLE | BUSY (a valve is
                                    open) | ESTOP, cord voltages in mV
    VENT <seq>                      inlets shut, exhausts open for t_max (bladders deflate)
    ESTOP <seq> / RESUME <seq>      VENT and latch (PULSE answered NAK ESTOP) / leave the latch
    PING <seq>                      ACK <seq> PV1 3 <t_max_ms> <supply_mv>

**CT1**, the camera tracker (a UDP request/reply service of the tracking PC)::

    TIP <seq>                       ACK <seq> <frame> OK <x> <y> <z>   tip in the segment's base
                                    frame, units of 0.01 mm; or ACK <seq> <frame> LOST (a ball unseen)

**Limits** (in the bridge, whatever the caller sends): valve times are validated (NaN, inf, wrong
type or length: ``CommandError``, nothing sent), clipped into ``[-max_exhaust_ms, max_inflate_ms]``
(at most the seed's 1000 ms) with a ``ClampWarning`` and rounded to whole ms; the firmware's
``t_max`` must cover the rig's (``DeviceMismatch``) and its echo must equal what was sent.
**Safe state**: deflated. Any failure inside a backend call, ``close()`` and interpreter exit
send VENT; ``estop()`` latches it. **Tracking**: a LOST tip is re-read ``missing_retries`` times
(``frame_period_s`` apart), then ``SensorMissing``; a frame number that stops advancing for
``stale_after_s`` raises ``SensorMissing``; never a stale or made-up position.

Units: ms (valves), V (cords; mV on the wire), m (tip; 0.01 mm on the wire), s.
"""

from __future__ import annotations

import select
import socket
import threading
import time
import weakref
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from . import protocol
from ._rigcore import EmulatedRigBase, RigBackend, check_dt, close_quietly, read_rig_yaml, rig_file_env, sleep_until
from ._serial_io import SerialLink
from .dtpm import clamp_whole, ping_until, transact
from .linecodec import (CT1_HOST_VERBS, PV1_HOST_VERBS, TIP_UNIT_M, decode_ct1, decode_pv1, encode_ct1,
                        encode_pv1)
from .errors import (DeviceDisconnected, DeviceMismatch, DeviceProtocolError, DeviceTimeout,
                     EStopLatched, SensorMissing)
from .protocol import MessageError, ProtocolError
from .rig import _Section

__all__ = ["PAUL_ENV", "PV1_HOST_VERBS", "CT1_HOST_VERBS", "encode_pv1", "decode_pv1", "encode_ct1", "decode_ct1",
           "clamp_valve_ms", "PaulRig", "load_paul_rig", "is_paul_rig", "PaulValves", "PaulCamera",
           "PaulHardwareBackend", "make_paul_env", "PaulEmulatedRig"]

PAUL_ENV = "PaulSegment-v0"
SEED_MAX_MS = 1000


def clamp_valve_ms(x: Any, max_exhaust_ms: float, max_inflate_ms: float, *, stacklevel: int = 2) -> tuple[int, ...]:
    """Validate three signed valve times (ms) and return whole ms in [-max_exhaust_ms, max_inflate_ms]."""
    return clamp_whole(x, [-max_exhaust_ms] * 3, [max_inflate_ms] * 3, what="valve command", item="valve", unit="ms",
                       refused="valve {i} time is {v}; NaN and infinite times are refused",
                       clipped="valve times clipped to the limits", stacklevel=stacklevel + 1)


# ---------------------------------------------------------------------------------- rig file

@dataclass(frozen=True)
class PaulRig:
    name: str
    path: Path | None
    port: str
    camera_host: str
    camera_port: int
    max_inflate_ms: int = 1000
    max_exhaust_ms: int = 1000
    baudrate: int = 115200
    timeout_s: float = 0.2
    retries: int = 3
    connect_timeout_s: float = 3.0
    camera_timeout_s: float = 0.2
    camera_retries: int = 2
    missing_retries: int = 3
    frame_period_s: float = 1 / 30
    stale_after_s: float = 0.5
    rest_s: float = 1.0
    emulate: dict = field(default_factory=dict)
    doc: dict = field(default_factory=dict)


_EMULATE_KEYS = {"effects", "seed", "firmware_max_ms", "camera_fps", "noise"}


def is_paul_rig(path: str | Path) -> bool:
    return rig_file_env(path) == PAUL_ENV


def paul_rig_from_mapping(doc: Any, path: str | Path | None = None) -> PaulRig:
    src = str(path) if path is not None else "<rig>"
    top = _Section(src, "rig", doc, {"name", "env", "valves", "camera", "settle", "emulate"}, {"env", "valves", "camera"})
    if top.get("env") != PAUL_ENV:
        top.fail(f"must be {PAUL_ENV!r} for a PAUL rig, got {top.get('env')!r}", "env")
    v = _Section(src, "valves", top.get("valves"), {"port", "baudrate", "timeout_s", "retries", "connect_timeout_s",
                                                    "max_inflate_ms", "max_exhaust_ms"}, {"port"})
    inflate, exhaust = v.integer("max_inflate_ms", 1000, minimum=1), v.integer("max_exhaust_ms", 1000, minimum=1)
    for key, val in (("max_inflate_ms", inflate), ("max_exhaust_ms", exhaust)):
        if val > SEED_MAX_MS:
            v.fail(f"at most {SEED_MAX_MS} ms (the seed's longest valve time), got {val}", key)
    c = _Section(src, "camera", top.get("camera"), {"host", "port", "timeout_s", "retries", "missing_retries",
                                                    "frame_period_s", "stale_after_s"}, {"host", "port"})
    st = _Section(src, "settle", top.get("settle") or {}, {"rest_s"})
    em = _Section(src, "emulate", top.get("emulate") or {}, _EMULATE_KEYS)
    fw = em.integer("firmware_max_ms", SEED_MAX_MS, minimum=1)
    if fw < max(inflate, exhaust) or fw > SEED_MAX_MS:
        em.fail(f"must be in {max(inflate, exhaust)}..{SEED_MAX_MS} ms (the rig's limits .. the simulator's), got {fw}",
                "firmware_max_ms")
    return PaulRig(top.text("name", Path(path).stem if path is not None else "paul"), Path(path) if path else None,
                   v.text("port"), c.text("host"), c.integer("port", 0, minimum=0), inflate, exhaust,
                   v.integer("baudrate", 115200, minimum=1), v.number("timeout_s", 0.2), v.integer("retries", 3),
                   v.number("connect_timeout_s", 3.0), c.number("timeout_s", 0.2), c.integer("retries", 2),
                   c.integer("missing_retries", 3), c.number("frame_period_s", 1 / 30), c.number("stale_after_s", 0.5),
                   st.number("rest_s", 1.0, positive=False, minimum=0.0), {**em.d, "firmware_max_ms": fw}, dict(doc))


def load_paul_rig(path: str | Path) -> PaulRig:
    return paul_rig_from_mapping(read_rig_yaml(path), Path(path))


# ---------------------------------------------------------------------------------- valves

class PaulValves:
    """The PV1 valve controller. ``pulse(ms)`` (clamped) / ``read()`` (state, V) / ``vent()`` / ``estop()``;
    ``close()`` vents and releases the port."""

    def __init__(self, rig: PaulRig) -> None:
        self.rig, self.port = rig, rig.port
        self.timeout_s, self.retries = rig.timeout_s, rig.retries
        self._lock = threading.RLock()
        self._seq = 0
        self._closed = False
        self.pulse_end_t = 0.0
        """Monotonic time at which the last pulse's longest valve closes."""
        self._link = SerialLink(rig.port, rig.baudrate, b"\n", protocol.MAX_LINE_BYTES, write_timeout_s=rig.timeout_s)
        try:
            self.t_max_ms, self.supply_v = self._handshake()
            self.vent()
        except BaseException:
            self._link.close()
            self._closed = True
            raise

    def pulse(self, ms: Any) -> tuple[int, ...]:
        with self._lock:
            self._check()
            sent = clamp_valve_ms(ms, self.rig.max_exhaust_ms, self.rig.max_inflate_ms, stacklevel=3)
            reply = self._transact("PULSE", sent)
            try:
                applied = reply.ints()
            except ProtocolError as exc:
                raise DeviceProtocolError(f"{self.port}: unreadable ACK to PULSE: {exc}") from None
            if applied != sent:
                raise DeviceMismatch(f"{self.port}: controller applied {list(applied)} ms instead of {list(sent)} ms")
            self.pulse_end_t = time.monotonic() + max(abs(t) for t in sent) / 1e3
            return sent

    def read(self) -> tuple[str, np.ndarray]:
        """(state, cord voltages in V)."""
        with self._lock:
            self._check()
            reply = self._transact("READ")
            try:
                if len(reply.fields) != 4 or reply.fields[0] not in ("IDLE", "BUSY", "ESTOP"):
                    raise MessageError(f"expected '<IDLE|BUSY|ESTOP> <mv1> <mv2> <mv3>', got {reply.fields}")
                mv = np.asarray(reply.ints(1), float)
                if np.any(mv < 0) or np.any(mv > self.supply_v * 1e3):
                    raise MessageError(f"cord voltages {mv.tolist()} mV outside 0..{self.supply_v * 1e3:g} mV")
            except ProtocolError as exc:
                raise DeviceProtocolError(f"{self.port}: unreadable READ reply: {exc}") from None
            return reply.fields[0], mv / 1e3

    def vent(self) -> None:
        with self._lock:
            self._check()
            self._transact("VENT")
            self.pulse_end_t = time.monotonic() + self.t_max_ms / 1e3

    def estop(self) -> None:
        with self._lock:
            self._check()
            self._transact("ESTOP", retries=max(self.rig.retries, 5))

    def resume(self) -> None:
        with self._lock:
            self._check()
            self._transact("RESUME")

    def close(self) -> None:
        """Vent, then release the port; raises if the vent was not confirmed."""
        with self._lock:
            if self._closed:
                return
            try:
                self._transact("VENT")
            finally:
                self._closed = True
                self._link.close()

    @property
    def closed(self) -> bool:
        return self._closed

    def _check(self) -> None:
        if self._closed:
            raise DeviceDisconnected(f"{self.port}: the valve controller is closed")

    def _transact(self, verb, values=(), *, retries=None, timeout_s=None):
        return transact(self, encode_pv1, decode_pv1, verb, values, retries, timeout_s)

    def _handshake(self) -> tuple[int, float]:
        reply = ping_until(self, self.rig.connect_timeout_s, "PV1")
        try:
            if len(reply.fields) != 4 or reply.fields[0] != "PV1":
                raise MessageError(f"expected 'PV1 3 <t_max_ms> <supply_mv>', got {reply.fields}")
            n, t_max, supply_mv = reply.ints(1)
            if n != 3:
                raise MessageError(f"{n} bladders, a PAUL segment has 3")
        except ProtocolError as exc:
            raise DeviceMismatch(f"{self.port} does not speak PV1: {exc}") from None
        need = max(self.rig.max_inflate_ms, self.rig.max_exhaust_ms)
        if t_max < need:
            raise DeviceMismatch(f"{self.port}: the firmware opens a valve at most {t_max} ms, the rig file allows "
                                 f"{need} ms")
        return t_max, supply_mv / 1e3


# ---------------------------------------------------------------------------------- camera

class PaulCamera:
    """CT1 client: ``tip()`` -> (frame number, tip position (3,) m in the base frame)."""

    def __init__(self, rig: PaulRig) -> None:
        self.rig = rig
        self.where = f"camera tracker {rig.camera_host}:{rig.camera_port}"
        self._seq = 0
        self._last: tuple[int, float] | None = None  # (frame, monotonic time it last advanced)
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._sock.setblocking(False)

    def tip(self) -> tuple[int, np.ndarray]:
        for attempt in range(1 + self.rig.missing_retries):
            frame, fields = self._request()
            now = time.monotonic()
            if self._last is None or frame != self._last[0]:
                self._last = (frame, now)
            elif now - self._last[1] > self.rig.stale_after_s:
                raise SensorMissing(f"{self.where}: frame number stuck at {frame} for {now - self._last[1]:.2f} s "
                                    f"(more than stale_after_s {self.rig.stale_after_s:g} s): the tracker froze")
            if fields[0] == "OK":
                return frame, np.asarray([int(f) for f in fields[1:]], float) * TIP_UNIT_M
            if attempt < self.rig.missing_retries:
                time.sleep(self.rig.frame_period_s)
        raise SensorMissing(f"{self.where}: tip beacon LOST in {1 + self.rig.missing_retries} consecutive readings "
                            f"(last frame {frame}); no position is returned rather than a stale one")

    def _request(self) -> tuple[int, tuple[str, ...]]:
        self._seq = self._seq % protocol.SEQ_MAX + 1
        seq = self._seq
        line = encode_ct1("TIP", seq)
        problems = []
        for _ in range(1 + self.rig.camera_retries):
            try:
                self._sock.sendto(line, (self.rig.camera_host, self.rig.camera_port))
            except OSError as exc:
                raise DeviceDisconnected(f"{self.where}: sending failed: {exc.strerror or exc}") from None
            deadline = time.monotonic() + self.rig.camera_timeout_s
            problem = "timeout"
            while (left := deadline - time.monotonic()) > 0:
                select.select([self._sock], [], [], left)
                try:
                    data = self._sock.recv(512)
                except BlockingIOError:
                    continue
                except ConnectionRefusedError:
                    problem = "refused"
                    break
                except OSError as exc:
                    raise DeviceDisconnected(f"{self.where}: receiving failed: {exc.strerror or exc}") from None
                try:
                    msg = decode_ct1(data)
                    if msg.verb != "ACK" or msg.seq != seq:
                        continue  # a stale reply to an earlier request
                    f = msg.fields
                    frame = int(f[0]) if f and f[0].isdigit() else -1
                    if frame < 0 or not ((len(f) == 2 and f[1] == "LOST") or (len(f) == 5 and f[1] == "OK")):
                        raise MessageError(f"expected '<frame> OK <x> <y> <z>' or '<frame> LOST', got {f}")
                    if f[1] == "OK":
                        msg.ints(2)
                    return frame, f[1:]
                except ProtocolError as exc:
                    problem = str(exc)
                    break
            problems.append(problem)
        if all(p in ("timeout", "refused") for p in problems):
            raise DeviceTimeout(f"no reply from {self.where} to TIP seq {seq} after {1 + self.rig.camera_retries} "
                                f"attempt(s) of {self.rig.camera_timeout_s:g} s")
        raise DeviceProtocolError(f"no valid reply from {self.where} to TIP seq {seq}; last: {problems[-1]}")

    def close(self) -> None:
        self._sock.close()


# ---------------------------------------------------------------------------------- backend

class PaulHardwareBackend(RigBackend):
    """The PAUL rig with the interface ``PaulSegmentEnv`` uses of ``PaulSimulator``.

    ``command(u)`` opens the valves for the signed times u (ms, clamped); ``settle(dt)``/``advance(dt)``
    wait dt s (at least until the pulse is over, for ``settle``) and ``settle``/``solve_static`` read the
    cords (V) and the camera (m); ``step_dynamic(u, period)`` pulses, waits ``period`` and reads (a new
    PULSE cuts the running one, as the simulator's period cuts long times). ``tip_poses()`` gives the
    tip position and a NaN rotation (CT1 tracks position only); ``effective()`` and
    ``inflation_state_ms()`` are NaN: the rig has no pressure sensors (the seed estimates the state
    from the voltages with its own network). ``model``/``data``: a nominal PaulSimulator given the same
    valve times (open loop, rendering only). Failures vent (VENT) before the exception leaves.
    """

    def __init__(self, rig: PaulRig, robot=None) -> None:
        from softenvs.robots.paul_segment import spec as pspec
        from softenvs.robots.paul_segment.sim import PaulSimulator
        from softenvs.sim.measurement import Measurement

        self.rig = rig
        self.robot = robot if robot is not None else pspec.RobotSpec()
        self._nominal = PaulSimulator(self.robot, [])
        self.model, self.data = self._nominal.model, self._nominal.data
        self.measurement = Measurement(noise_m=0.0)  # measured poses carry their own noise
        self.nu = 3
        self.effects: list = []
        self.rng = np.random.default_rng(0)
        self.commanded = np.zeros(3)
        self._volts = np.full(3, np.nan)
        self._tip = np.full(3, np.nan)
        self._t0 = time.monotonic()
        self._closed = False
        self.valves: PaulValves | None = None
        self.camera: PaulCamera | None = None
        try:
            self.valves = PaulValves(rig)
            self.camera = PaulCamera(rig)
            self._read()
        except BaseException:
            close_quietly(self.valves, self.camera)
            self._closed = True
            raise
        self._finalizer = weakref.finalize(self, close_quietly, self.valves, self.camera)

    @classmethod
    def from_rig(cls, rig: str | Path | PaulRig, robot=None) -> "PaulHardwareBackend":
        return cls(rig if isinstance(rig, PaulRig) else load_paul_rig(rig), robot)

    load_rig = staticmethod(load_paul_rig)  # softenvs-hw: the loader of this kind of rig file

    @staticmethod
    def emulated_rig(rig, **kw) -> "PaulEmulatedRig":
        """This rig's devices emulated (``softenvs-hw emulate``; kw as :class:`PaulEmulatedRig`)."""
        return PaulEmulatedRig(rig, **kw)

    def action_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Signed valve times (ms, per valve; negative exhausts): the hardware env's action space."""
        return np.full(3, -float(self.rig.max_exhaust_ms)), np.full(3, float(self.rig.max_inflate_ms))

    def reset(self, rng: np.random.Generator | None = None) -> None:
        """Vent (exhausts open for t_max), wait for it and ``rest_s``, restart the clock, read."""
        self.rng = rng if rng is not None else np.random.default_rng(0)
        with self._guard("reset"):
            self.valves.vent()
            self.commanded = np.zeros(3)
            sleep_until(self.valves.pulse_end_t + self.rig.rest_s)
            self._nominal.reset()
            self._t0 = time.monotonic()
            self._read()

    def command(self, u) -> None:
        with self._guard("command"):
            sent = self.valves.pulse(u)
            self.commanded = np.asarray(sent, float)
            try:
                self._nominal.command(self.commanded)
            except ValueError:
                pass  # nominal model is for rendering only

    def advance(self, dt: float) -> None:
        sleep_until(time.monotonic() + check_dt(dt))

    def settle(self, dt: float) -> None:
        """Quasi-static step: dt s pass (and the pulse ends), then read."""
        self.advance(dt)
        sleep_until(self.valves.pulse_end_t)
        self.solve_static()

    def solve_static(self) -> None:
        with self._guard("solve_static"):
            self._read()

    def tip_poses(self) -> tuple[np.ndarray, np.ndarray]:
        return self._tip[None, :].copy(), np.full((1, 3, 3), np.nan)

    def read_sensors(self, noise: bool = True) -> np.ndarray:
        """Cord voltages (V) of the last reading (``noise`` ignored: they are measured)."""
        return self._volts.copy()

    def effective(self) -> np.ndarray:
        return np.full(3, np.nan)

    def inflation_state_ms(self) -> np.ndarray:
        return np.full(3, np.nan)

    def close(self) -> None:
        """Vent and release the port and the socket; raises if the vent was not confirmed."""
        if self._closed:
            return
        self._closed = True
        self._finalizer.detach()
        try:
            self.valves.close()
        finally:
            self.camera.close()

    def _after_failure(self) -> str:
        """VENT (the safe state: deflated); what happened, for the error message."""
        v = self.valves
        if v is None or v.closed:
            return "valve controller closed"
        try:
            v.vent()
            return "bladders vented"
        except Exception as exc:
            return f"VENT FAILED ({exc})"

    def _read(self) -> None:
        state, volts = self.valves.read()
        if state == "ESTOP":
            raise EStopLatched(f"{self.rig.port}: the valve controller reports ESTOP; resume() first")
        _, tip = self.camera.tip()
        self._volts, self._tip = volts, tip
        try:
            self._nominal.solve_static()
        except Exception:
            pass


def make_paul_env(rig: str | Path | PaulRig, **env_kwargs):
    """``gym.make("PaulSegment-v0", backend="hardware", rig=rig, **env_kwargs)``: the env on the rig.

    A shorthand; the env checks the arguments (``effects`` must be None). ``env.close()``: vents
    and releases the ports.
    """
    import gymnasium as gym

    import softenvs  # noqa: F401

    return gym.make(PAUL_ENV, backend="hardware", rig=rig, **env_kwargs)


class PaulEmulatedRig(EmulatedRigBase):
    """PAUL's valve controller (pty) and camera tracker (loopback UDP), both driven by one PaulSimulator
    (``softenvs.hw.emulators.paul``). ``received_log``: JSON lines of every line the valve controller receives."""

    def __init__(self, rig: str | Path | PaulRig, *, received_log: str | Path | None = None) -> None:
        from .emulators.paul import PaulCameraEmulator, PaulValveEmulator, paul_simulator

        self.rig = rig if isinstance(rig, PaulRig) else load_paul_rig(rig)
        em = self.rig.emulate
        self.sim, self.lock = paul_simulator(em.get("effects"), int(em.get("seed", 0)))
        noise = bool(em.get("noise", True))
        self.valves = PaulValveEmulator(self.sim, self.lock, t_max_ms=em["firmware_max_ms"], noise=noise,
                                        log_path=received_log)
        self.camera = PaulCameraEmulator(self.sim, self.lock, fps=float(em.get("camera_fps", 30.0)), noise=noise)
        self.regulator = self.valves
        self._emulators = (self.valves, self.camera)

    def serving(self) -> str:
        """Where the emulated devices are (``softenvs-hw emulate``'s first line)."""
        return f"valves on {self.valves.port}, camera on 127.0.0.1:{self.camera.port}"

    def stopped(self) -> str:
        """What the emulated devices received (``softenvs-hw emulate``'s last line)."""
        return f"the valves received {len(self.regulator.received)} line(s), the camera {self.camera.requests} request(s)"

    def _point(self, doc: dict) -> None:
        doc["valves"] = {**doc["valves"], "port": self.valves.port}
        doc["camera"] = {**doc["camera"], "host": "127.0.0.1", "port": self.camera.port}
