"""Seed 002's scissor DTPM: the STM32 servo controller (PWM, 12-bit encoders, AR-DN332 load sensor).

The paper (Section IV, Fig. 4(b)): an STM32 drives the two DHPS 380 servos "via pulsewidth
modulation (PWM) signals and communicates with the computer through Python"; the servos carry
12-bit magnetic encoders (4096 counts per turn); an AR-DN332 gravity sensor (0-350 g) reads the
load. The paper does not give the serial protocol, so this bridge defines **DT1** (PROTOCOL.md),
the framing of RB1 (CRC-8/SMBUS line protocol, ``<VERB> <seq> [<field> ...] *<CRC>\\n``):

    PWM <seq> <us_1> <us_2>   servo pulse widths (integer us); ACK echoes them as applied
    READ <seq>                ACK <seq> <state> <enc_1> <enc_2> <load_dg>
    PING <seq>                ACK <seq> DT1 2 <min_us_1> <min_us_2> <max_us_1> <max_us_2> <counts_per_rev>
    ESTOP <seq>               servo outputs off, latched: PWM is refused (NAK ESTOP) until RESUME
    RESUME <seq>              leave the latch (outputs stay off until the next PWM)

``<state>`` is ``IDLE`` (no PWM yet), ``RUN`` or ``ESTOP``; encoders in counts 0..counts_per_rev-1;
load in decigrams (0.1 g, 0..3500). NAK reasons as RB1 (CRC, FRAME, SYNTAX, VERB, LEN, ESTOP).

**Limits**: every command passes :func:`clamp_pwm` (rig ``min_us``/``max_us``, at most the
seed's [1100, 1700] us): NaN, inf, wrong type or length raise ``CommandError`` and send nothing;
finite out-of-range values are clipped with a ``ClampWarning``; the result is rounded to whole
us and clipped again, so nothing outside the limits is ever encoded. On connect the firmware's
PING limits must contain the rig's (``DeviceMismatch``); the firmware clamps and echoes, and an
echo that differs raises ``DeviceMismatch``.

**Safe state**: unlike the regulators, the servos are not "vented": a scissor mechanism whose
servos go limp folds under gravity with its payload. On a failure, on close and on host death
the controller *holds* the last pulse widths (no watchdog); ESTOP (``DtpmController.estop``) is
the deliberate way to cut the outputs. Link failures are retried ``retries`` times.

Units: us (PWM), rad (encoder angles), kg (load), m (platform), s.
"""

from __future__ import annotations

import math
import threading
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from . import protocol
from ._rigcore import EmulatedRigBase, RigBackend, check_dt, read_rig_yaml, rig_file_env, sleep_until
from ._serial_io import SerialLink
from .linecodec import DEVICE_VERBS, DT1_HOST_VERBS, DT1_VERSION, decode, encode
from .errors import DeviceMismatch, DeviceProtocolError, DeviceRejected, DeviceTimeout, EStopLatched, HardwareError
from .protocol import ChecksumError, FrameError, MessageError, ProtocolError, crc8
from .rig import _Section
from .safety import ClampWarning, CommandError, as_vector

__all__ = ["DTPM_ENV", "DT1_VERSION", "DT1_HOST_VERBS", "encode", "decode", "transact", "ping_until", "clamp_whole", "clamp_pwm", "DtpmRig", "load_dtpm_rig",
           "is_dtpm_rig", "DtpmController", "DtpmReading", "DtpmHardwareBackend", "make_dtpm_env", "DtpmEmulatedRig"]

DTPM_ENV = "ScissorDTPM-v0"
SEED_PWM_US = (1100, 1700)
"""The seed's servo command range (eq. (8): 65 deg to 5 deg)."""
LOAD_RANGE_KG = (0.0, 0.35)
_RETRYABLE = frozenset({"CRC", "FRAME"})


def clamp_whole(x: Any, lo: Sequence[float], hi: Sequence[float], *, what: str, item: str, unit: str, refused: str,
                clipped: str, stacklevel: int = 2) -> tuple[int, ...]:
    """Validate a command of one value per actuator (``unit``) and return whole units inside [lo, hi].

    Wrong type or length (``as_vector``) and NaN/inf (``refused``, formatted with the 1-based index ``i`` and
    value ``v``) raise CommandError: nothing may be sent. Finite out-of-range values are clipped with a
    ClampWarning (``clipped (unit): <item>i old->new, ...``); rounding never leaves [lo, hi].
    """
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    v = as_vector(x, lo.size, what, unit)
    bad = np.flatnonzero(~np.isfinite(v))
    if bad.size:
        raise CommandError(refused.format(i=int(bad[0]) + 1, v=float(v[bad[0]])))
    c = np.clip(v, lo, hi)
    out = np.flatnonzero(c != v)
    if out.size:
        parts = ", ".join(f"{item}{i + 1} {v[i]:.6g}->{c[i]:.6g}" for i in out)
        warnings.warn(ClampWarning(f"{clipped} ({unit}): {parts}"), stacklevel=stacklevel)
    whole = np.clip(np.rint(c), np.ceil(lo), np.floor(hi)).astype(np.int64)
    return tuple(int(u) for u in whole)


def clamp_pwm(x: Any, min_us: Sequence[float], max_us: Sequence[float], *, stacklevel: int = 2) -> tuple[int, ...]:
    """Validate a servo command (us, one per servo) and return whole us inside [min_us, max_us].

    CommandError for wrong type/length and NaN/inf; finite out-of-range values clipped with a ClampWarning.
    """
    return clamp_whole(x, min_us, max_us, what="servo command", item="servo", unit="us",
                       refused="servo command {i} is {v}; NaN and infinite PWM are refused",
                       clipped="PWM command clipped to the limits", stacklevel=stacklevel + 1)


# ---------------------------------------------------------------------------------- rig file

@dataclass(frozen=True)
class DtpmRig:
    """A DTPM rig file: controller link, PWM limits (us), encoder calibration, settle, emulate."""

    name: str
    path: Path | None
    port: str
    min_us: tuple[int, int]
    max_us: tuple[int, int]
    baudrate: int = 115200
    timeout_s: float = 0.2
    retries: int = 3
    connect_timeout_s: float = 3.0
    counts_per_rev: int = 4096
    zero_counts: tuple[int, int] = (0, 0)
    sign: tuple[int, int] = (1, 1)
    home_us: tuple[int, int] = (1400, 1400)
    rest_s: float = 1.0
    emulate: dict = field(default_factory=dict)
    doc: dict = field(default_factory=dict)

    def angles(self, counts) -> np.ndarray:
        """Encoder counts -> servo angles (rad): sign (count - zero) 2 pi / counts_per_rev, in (-pi, pi]."""
        a = np.asarray(self.sign) * (np.asarray(counts, float) - np.asarray(self.zero_counts)) * 2 * math.pi / self.counts_per_rev
        return np.pi - np.mod(np.pi - a, 2 * np.pi)

    def counts(self, angles) -> np.ndarray:
        """Inverse of :meth:`angles` (for the emulator): whole counts in 0..counts_per_rev-1."""
        c = np.rint(np.asarray(angles, float) * self.counts_per_rev / (2 * math.pi) * np.asarray(self.sign))
        return np.mod(c + np.asarray(self.zero_counts), self.counts_per_rev).astype(int)


_EMULATE_KEYS = {"effects", "seed", "noise_m", "load_noise_kg", "firmware_min_us", "firmware_max_us", "delay_s"}


def is_dtpm_rig(path: str | Path) -> bool:
    return rig_file_env(path) == DTPM_ENV


def _two_ints(sec: _Section, key: str, default, lo: int, hi: int) -> tuple[int, int]:
    v = sec.get(key, default)
    if isinstance(v, int) and not isinstance(v, bool):
        v = [v, v]
    if (not isinstance(v, (list, tuple)) or len(v) != 2
            or any(isinstance(x, bool) or not isinstance(x, int) or not lo <= x <= hi for x in v)):
        sec.fail(f"must be an integer or two integers in {lo}..{hi}, got {v!r}", key)
    return int(v[0]), int(v[1])


def dtpm_rig_from_mapping(doc: Any, path: str | Path | None = None) -> DtpmRig:
    src = str(path) if path is not None else "<rig>"
    top = _Section(src, "rig", doc, {"name", "env", "controller", "encoders", "settle", "emulate"}, {"env", "controller"})
    if top.get("env") != DTPM_ENV:
        top.fail(f"must be {DTPM_ENV!r} for a DTPM rig, got {top.get('env')!r}", "env")
    c = _Section(src, "controller", top.get("controller"),
                 {"port", "baudrate", "timeout_s", "retries", "connect_timeout_s", "min_us", "max_us"}, {"port"})
    lo = _two_ints(c, "min_us", SEED_PWM_US[0], *SEED_PWM_US)
    hi = _two_ints(c, "max_us", SEED_PWM_US[1], *SEED_PWM_US)
    if any(a >= b for a, b in zip(lo, hi)):
        c.fail(f"min_us {list(lo)} must be below max_us {list(hi)}")
    enc = _Section(src, "encoders", top.get("encoders") or {}, {"counts_per_rev", "zero_counts", "sign"})
    cpr = enc.integer("counts_per_rev", 4096, minimum=2)
    sign = _two_ints(enc, "sign", 1, -1, 1)
    if 0 in sign:
        enc.fail(f"must be +1 or -1 per servo, got {list(sign)}", "sign")
    st = _Section(src, "settle", top.get("settle") or {}, {"home_us", "rest_s"})
    home = _two_ints(st, "home_us", 1400, *SEED_PWM_US)
    if any(not a <= h <= b for h, a, b in zip(home, lo, hi)):
        st.fail(f"{list(home)} us lies outside the controller limits {list(lo)}..{list(hi)}", "home_us")
    em = _Section(src, "emulate", top.get("emulate") or {}, _EMULATE_KEYS)
    fw_lo = _two_ints(em, "firmware_min_us", lo, 500, 2500)
    fw_hi = _two_ints(em, "firmware_max_us", hi, 500, 2500)
    if any(f > a for f, a in zip(fw_lo, lo)) or any(f < b for f, b in zip(fw_hi, hi)):
        em.fail(f"firmware limits {list(fw_lo)}..{list(fw_hi)} us are narrower than the rig's; the bridge would refuse them")
    emulate = {**em.d, "firmware_min_us": fw_lo, "firmware_max_us": fw_hi}
    return DtpmRig(top.text("name", Path(path).stem if path is not None else "dtpm"), Path(path) if path else None,
                   c.text("port"), lo, hi, c.integer("baudrate", 115200, minimum=1), c.number("timeout_s", 0.2),
                   c.integer("retries", 3), c.number("connect_timeout_s", 3.0), cpr,
                   _two_ints(enc, "zero_counts", 0, 0, cpr - 1), sign, home,
                   st.number("rest_s", 1.0, positive=False, minimum=0.0), emulate, dict(doc))


def load_dtpm_rig(path: str | Path) -> DtpmRig:
    return dtpm_rig_from_mapping(read_rig_yaml(path), Path(path))


# ---------------------------------------------------------------------------------- driver

@dataclass(frozen=True)
class DtpmReading:
    """One READ: controller state, encoder counts, servo angles (rad), load (kg), host time (monotonic s)."""

    state: str
    counts: tuple[int, int]
    angles_rad: np.ndarray
    load_kg: float
    t: float


class DtpmController:
    """The STM32 servo controller over DT1 (see the module docstring). Thread-safe; close() releases the port."""

    def __init__(self, rig: DtpmRig) -> None:
        self.rig, self.port = rig, rig.port
        self.timeout_s, self.retries = rig.timeout_s, rig.retries
        self._lock = threading.RLock()
        self._seq = 0
        self._closed = False
        self.commanded_us: tuple[int, int] | None = None
        self._link = SerialLink(rig.port, rig.baudrate, b"\n", protocol.MAX_LINE_BYTES, write_timeout_s=rig.timeout_s)
        try:
            self.firmware_limits = self._handshake(rig.connect_timeout_s)
        except BaseException:
            self._link.close()
            self._closed = True
            raise

    def set_pwm(self, us: Any) -> tuple[int, int]:
        """Send the servo pulse widths (us; clamped to the rig's limits); returns what was sent and acknowledged."""
        with self._lock:
            self._check()
            sent = clamp_pwm(us, self.rig.min_us, self.rig.max_us, stacklevel=3)
            reply = self._transact("PWM", sent)
            try:
                applied = reply.ints()
            except ProtocolError as exc:
                raise DeviceProtocolError(f"{self.port}: unreadable ACK to PWM: {exc}") from None
            if applied != sent:
                raise DeviceMismatch(f"{self.port}: controller applied {list(applied)} us instead of {list(sent)} us; "
                                     "its compiled-in limits differ from the rig file")
            self.commanded_us = sent
            return sent

    def read(self) -> DtpmReading:
        with self._lock:
            self._check()
            reply = self._transact("READ")
            try:
                if len(reply.fields) != 4:
                    raise MessageError(f"expected '<state> <enc1> <enc2> <load_dg>', got {reply.fields}")
                enc1, enc2, load_dg = reply.ints(1)
                if not (0 <= enc1 < self.rig.counts_per_rev and 0 <= enc2 < self.rig.counts_per_rev):
                    raise MessageError(f"encoder counts {enc1}, {enc2} outside 0..{self.rig.counts_per_rev - 1}")
                if not 0 <= load_dg <= 3500:
                    raise MessageError(f"load {load_dg} dg outside the AR-DN332's 0..3500 dg (0-350 g)")
            except ProtocolError as exc:
                raise DeviceProtocolError(f"{self.port}: unreadable READ reply: {exc}") from None
            return DtpmReading(reply.fields[0], (enc1, enc2), self.rig.angles((enc1, enc2)), load_dg * 1e-4,
                               time.monotonic())

    def estop(self) -> None:
        """Cut the servo outputs and latch; set_pwm raises EStopLatched until resume()."""
        with self._lock:
            self._check()
            self._transact("ESTOP", retries=max(self.retries, 5))

    def resume(self) -> None:
        with self._lock:
            self._check()
            self._transact("RESUME")

    def close(self) -> None:
        """Release the port; the controller holds the last pulse widths (module docstring: safe state)."""
        with self._lock:
            if not self._closed:
                self._closed = True
                self._link.close()

    @property
    def closed(self) -> bool:
        return self._closed

    def __enter__(self) -> "DtpmController":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------ internals

    def _check(self) -> None:
        if self._closed:
            raise HardwareError(f"{self.port}: the DTPM controller is closed")

    def _transact(self, verb: str, values: Sequence[int] = (), *, retries: int | None = None,
                  timeout_s: float | None = None) -> protocol.Message:
        return transact(self, encode, decode, verb, values, retries, timeout_s)

    def _handshake(self, connect_timeout_s: float) -> tuple[tuple[int, int], tuple[int, int]]:
        reply = ping_until(self, connect_timeout_s, DT1_VERSION)
        f = reply.fields
        try:
            if len(f) != 7 or f[0] != DT1_VERSION:
                raise MessageError(f"expected 'DT1 2 <min1> <min2> <max1> <max2> <counts>', got {f}")
            n, lo1, lo2, hi1, hi2, cpr = reply.ints(1)
            if n != 2:
                raise MessageError(f"{n} servos, the DTPM has 2")
        except ProtocolError as exc:
            raise DeviceMismatch(f"{self.port} does not speak {DT1_VERSION}: {exc}") from None
        if cpr != self.rig.counts_per_rev:
            raise DeviceMismatch(f"{self.port}: encoders report {cpr} counts per turn, the rig file says "
                                 f"{self.rig.counts_per_rev}")
        for i, (a, b, fa, fb) in enumerate(zip(self.rig.min_us, self.rig.max_us, (lo1, lo2), (hi1, hi2))):
            if a < fa or b > fb:
                raise DeviceMismatch(f"servo {i + 1}: rig limits {a}..{b} us exceed the firmware's {fa}..{fb} us "
                                     f"on {self.port}")
        return (lo1, lo2), (hi1, hi2)


def transact(dev, enc, dec, verb: str, values: Sequence[int] = (), retries: int | None = None,
             timeout_s: float | None = None) -> protocol.Message:
    """Send one command of an RB1-framed protocol (codec ``enc``/``dec``) on ``dev._link`` and return its ACK.

    ``dev`` (a DT1 or PV1 driver) has ``_link``, ``_seq``, ``port``, ``retries`` and ``timeout_s`` (s). A timeout,
    a garbled reply or NAK CRC/FRAME is retried ``retries`` times with the same seq (commands are idempotent);
    NAK ESTOP raises EStopLatched, other NAKs DeviceRejected; then DeviceTimeout or DeviceProtocolError.
    """
    retries = dev.retries if retries is None else retries
    timeout_s = dev.timeout_s if timeout_s is None else timeout_s
    dev._seq = dev._seq % protocol.SEQ_MAX + 1
    seq = dev._seq
    line = enc(verb, seq, values)
    dev._link.discard_input()
    problems: list[str] = []
    for _ in range(1 + retries):
        dev._link.write(line)
        deadline = time.monotonic() + timeout_s
        reply, problem = None, "timeout"
        while True:
            raw = dev._link.readline(deadline)
            if not raw:
                break
            try:
                msg = dec(raw)
            except ProtocolError as exc:
                problem = str(exc)
                break
            if msg.verb not in DEVICE_VERBS:
                problem = f"device sent a host command {msg.verb}"
                break
            if msg.seq == seq or (msg.verb == "NAK" and msg.seq == 0):
                reply = msg
                break
        if reply is None:
            problems.append(problem)
            continue
        if reply.verb == "ACK":
            return reply
        reason = reply.fields[0]
        if reason in _RETRYABLE:
            problems.append(f"NAK {reason}")
            continue
        if reason == "ESTOP":
            raise EStopLatched(f"{dev.port} refused {verb} seq {seq}: emergency stop is latched; call resume()")
        raise DeviceRejected(f"{dev.port} refused {verb} seq {seq}: NAK {reason}")
    if all(p == "timeout" for p in problems):
        raise DeviceTimeout(f"no reply from {dev.port} to {verb} seq {seq} after {1 + retries} attempt(s) of "
                            f"{timeout_s:g} s")
    raise DeviceProtocolError(f"no valid reply from {dev.port} to {verb} seq {seq} after {1 + retries} "
                              f"attempt(s); last: {problems[-1]}")


def ping_until(dev, connect_timeout_s: float, protocol_name: str) -> protocol.Message:
    """PING ``dev`` until it answers (a board may reset when its port opens) or ``connect_timeout_s`` passes."""
    deadline = time.monotonic() + connect_timeout_s
    last = "no reply"
    while time.monotonic() < deadline:
        try:
            return dev._transact("PING", retries=0, timeout_s=min(dev.timeout_s, max(0.01, deadline - time.monotonic())))
        except (DeviceTimeout, DeviceProtocolError) as exc:
            last = str(exc)
    raise DeviceTimeout(f"no valid PING reply from {dev.port} within {connect_timeout_s:g} s; is the {protocol_name} "
                        f"firmware running? ({last})")


# ---------------------------------------------------------------------------------- backend

class DtpmHardwareBackend(RigBackend):
    """The DTPM rig with the interface ``ScissorDTPMEnv`` uses of ``ScissorSim``.

    ``command(pwm)`` sends us (clamped); ``advance(dt)`` waits; ``solve_static()`` reads the encoders
    and the load; ``observe()`` gives (platform (X, Y) m, encoder angles rad, load kg), the platform
    from the measured angles by the seed's forward kinematics eq. (1)-(3) (the rig has no platform
    tracker: the paper computes it the same way); ``tip_poses()`` that platform midpoint. ``reset``
    commands ``settle.home_us`` and waits ``rest_s``. ``model``/``data``: a nominal ScissorSim at the
    commanded pulse widths (rendering). Failures are raised with the rig's name and call; the servos
    hold (module docstring).
    """

    def __init__(self, rig: DtpmRig, robot=None) -> None:
        from softenvs.robots.scissor_dtpm import spec as dspec
        from softenvs.robots.scissor_dtpm.sim import ScissorSim
        from softenvs.sim.measurement import Measurement

        self.rig = rig
        self.robot = robot if robot is not None else dspec.RobotSpec()
        self._nominal = ScissorSim(self.robot, [])
        self.model, self.data = self._nominal.model, self._nominal.data
        self.measurement = Measurement(noise_m=0.0)  # measured poses carry their own noise
        self.nu = 2
        self.effects: list = []
        self.rng = np.random.default_rng(0)
        self.commanded = np.asarray(rig.home_us, float)
        self.target = self._angles_of(self.commanded)
        self._t0 = time.monotonic()
        self._reading: DtpmReading | None = None
        self._closed = False
        self.controller = DtpmController(rig)
        try:
            self._read()
        except BaseException:
            self.controller.close()
            self._closed = True
            raise

    @classmethod
    def from_rig(cls, rig: str | Path | DtpmRig, robot=None) -> "DtpmHardwareBackend":
        return cls(rig if isinstance(rig, DtpmRig) else load_dtpm_rig(rig), robot)

    load_rig = staticmethod(load_dtpm_rig)  # softenvs-hw: the loader of this kind of rig file

    @staticmethod
    def emulated_rig(rig, **kw) -> "DtpmEmulatedRig":
        """This rig's devices emulated (``softenvs-hw emulate``; kw as :class:`DtpmEmulatedRig`)."""
        return DtpmEmulatedRig(rig, **kw)

    def action_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The controller's pulse-width limits (us, per servo): the hardware env's action space."""
        return np.array(self.rig.min_us, float), np.array(self.rig.max_us, float)

    @staticmethod
    def _angles_of(pwm) -> np.ndarray:
        from softenvs.robots.scissor_dtpm import kinematics as K

        return np.asarray(K.pwm_to_angle(np.asarray(pwm, float)), float)

    def reset(self, rng: np.random.Generator | None = None, pwm=None) -> None:
        self.rng = rng if rng is not None else np.random.default_rng(0)
        with self._guard("reset"):
            self.command(self.rig.home_us if pwm is None else pwm)
            sleep_until(time.monotonic() + self.rig.rest_s)
            self._t0 = time.monotonic()
            self._read()

    def command(self, pwm) -> None:
        with self._guard("command"):
            sent = self.controller.set_pwm(pwm)
            self.commanded = np.asarray(sent, float)
            self.target = self._angles_of(self.commanded)

    def advance(self, dt: float) -> None:
        sleep_until(time.monotonic() + check_dt(dt))

    def solve_static(self) -> None:
        with self._guard("solve_static"):
            self._read()

    def effective(self) -> np.ndarray:
        """Servo target angles (rad) of the pulse widths sent (eq. (8))."""
        return self.target.copy()

    def encoder_angles(self) -> np.ndarray:
        return self._reading.angles_rad.copy()

    def link_angles(self) -> np.ndarray:
        """The measured encoder angles (the rig cannot see the play between horn and link)."""
        return self.encoder_angles()

    def servo_angles(self) -> np.ndarray:
        return self.encoder_angles()

    def platform_position(self) -> np.ndarray:
        from softenvs.robots.scissor_dtpm import kinematics as K

        return np.asarray(K.forward_kinematics(*self._reading.angles_rad, point="center"), float)

    def tip_poses(self) -> tuple[np.ndarray, np.ndarray]:
        """Backend protocol: the platform midpoint of the last reading as one tracked point, pos
        (1, 3) = (X, Y, 0) m in frame {B}, rot (1, 3, 3) the identity (the platform translates)."""
        return np.r_[self.platform_position(), 0.0][None], np.eye(3)[None]

    def load_reading(self) -> float:
        return self._reading.load_kg

    def observe(self, noise: bool = True):
        """(platform (X, Y) m, encoder angles rad, load kg) of the last reading (``noise`` ignored: measured)."""
        return self.platform_position(), self.encoder_angles(), self.load_reading()

    def measure(self, noise: bool = True):
        self.solve_static()
        return self.observe(noise)

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self.controller.close()

    def _after_failure(self) -> str:
        """Nothing to do: the servos hold (the safe state, module docstring); say at what, for the error."""
        held = self.controller.commanded_us
        return f"servos hold {list(held) if held else 'their power-on state'} us"

    def _read(self) -> None:
        self._reading = self.controller.read()
        if self._reading.state == "ESTOP":
            raise EStopLatched(f"{self.rig.port}: the controller reports ESTOP (servo outputs off); resume() first")
        try:
            self._nominal.command(self.commanded)
            self._nominal.solve_static()
        except Exception:  # the nominal model is for rendering only
            pass


def make_dtpm_env(rig: str | Path | DtpmRig, **env_kwargs):
    """``gym.make("ScissorDTPM-v0", backend="hardware", rig=rig, **env_kwargs)``: the env on the rig.

    A shorthand; the env checks the arguments (``effects`` must be None). ``env.close()``: the servos hold their position
    and releases the ports.
    """
    import gymnasium as gym

    import softenvs  # noqa: F401

    return gym.make(DTPM_ENV, backend="hardware", rig=rig, **env_kwargs)


# ---------------------------------------------------------------------------------- emulated rig

class DtpmEmulatedRig(EmulatedRigBase):
    """The DTPM controller emulated on a pty (:class:`softenvs.hw.emulators.dtpm.DtpmEmulator`), driven by a
    softenvs ScissorSim with the rig's ``emulate.effects`` (e.g. ``{payload: {mass_kg: 0.15}}``)."""

    _where = "the DTPM controller of rig {name} on a pseudo-terminal"

    def __init__(self, rig: str | Path | DtpmRig, *, received_log: str | Path | None = None) -> None:
        from .emulators.dtpm import DtpmEmulator

        self.rig = rig if isinstance(rig, DtpmRig) else load_dtpm_rig(rig)
        em = self.rig.emulate
        self.controller = DtpmEmulator(self.rig, effects=em.get("effects"), seed=int(em.get("seed", 0)),
                                       load_noise_kg=float(em.get("load_noise_kg", 5e-4)), log_path=received_log)
        self.regulator = self.controller  # the name softenvs-hw emulate reports
        self._emulators = (self.controller,)

    def serving(self) -> str:
        """Where the emulated devices are (``softenvs-hw emulate``'s first line)."""
        return f"servo controller on {self.controller.port}"

    def stopped(self) -> str:
        """What the emulated devices received (``softenvs-hw emulate``'s last line)."""
        return f"the servo controller received {len(self.regulator.received)} line(s)"

    def _point(self, doc: dict) -> None:
        doc["controller"] = {**doc["controller"], "port": self.controller.port}
