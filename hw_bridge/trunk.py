"""Seed 003's trunk arm rig: a 16-line pressure manifold, OptiTrack frames and DAQ strip voltages.

The rig (Truby, Della Santina, Rus 2020, Section III-B): a 16-line pressure manifold inflates the
arm's 12 actuators with 0-120 kPa; OptiTrack (Motive, 100 frames/s) tracks a rigid body at the
base {S_0} and at the end of every segment {S_1}..{S_3}; a NI USB-6212 DAQ reads the 12 strips'
divider voltages at 1000 Hz, and "Motive ... coordinates all motion capture data and sensor
inputs from the DAQ": Motive relays the DAQ's analog inputs to its NatNet clients as a
*device* of the frame of data (:mod:`softenvs.hw.natnet`). So one NatNet stream carries frames and
voltages, sampled together.

- :class:`Manifold`: the manifold is a regulator-bridge variant (:mod:`softenvs.hw.regulator`,
  protocol RB1 of PROTOCOL.md, with ``N_CHANNELS = 16`` lines). Commands are **kPa** per chamber
  (12, the env's action order); ``chamber_lines`` maps chamber i to its manifold line. The four
  unused lines are always sent 0 mbar (their limit is 0..1 mbar: ``Limits`` needs min < max and
  1 mbar is the wire's resolution; nothing but 0 is ever sent on them). Limits are enforced in
  the bridge: invalid input (NaN, inf, wrong type or length) raises ``CommandError`` and sends
  nothing; out-of-range values are clipped with a ``ClampWarning`` (1 kPa = 10 mbar).
- :class:`TrunkHardwareBackend`: the env backend (a ``softenvs.envs.base.Backend`` plus
  what ``TrunkArmEnv`` reads of ``TrunkSimulator``: ``voltages``, ``resistance``,
  ``strip_lengths``, ``configuration``, ``frame_poses``).
- :class:`TrunkEmulatedRig`: a manifold emulator (pty) and a NatNet emulator (loopback UDP)
  driven by a softenvs ``TrunkSimulator``.
- :func:`make_trunk_env`: ``TrunkArm-v0`` on a rig (see README: ``gym.make("TrunkArm-v0",
  backend="hardware", rig=FILE)`` needs a one-line change in softenvs/robots/trunk_arm/env.py).

Units: kPa, V, m, s. Rig file schema: hw_bridge/README.md ("Trunk arm rigs").
"""

from __future__ import annotations

import logging
import math
import threading
import time
import warnings
import weakref
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from ._rigcore import EmulatedRigBase, HeldSetpoint, RigBackend, check_dt, close_quietly, read_rig_yaml, rig_file_env
from .errors import NotAtRest, RigError
from .natnet import NatNetClient
from .regulator import RegulatorDriver
from .daq import DaqConfig, daq_from_mapping, open_daq
from .rig import RegulatorLink, _int_list, _Section
from .safety import ClampWarning, Limits, as_vector, clamp_command

__all__ = ["TRUNK_ENV", "TrunkRig", "ManifoldConfig", "MocapConfig", "DaqConfig", "TrunkSettle", "TrunkEmulate",
           "load_trunk_rig", "is_trunk_rig", "Manifold", "TrunkHardwareBackend", "TrunkEmulatedRig", "make_trunk_env"]

log = logging.getLogger(__name__)

TRUNK_ENV = "TrunkArm-v0"
KPA_PER_BAR = 100.0
N_CHAMBERS = 12
N_FRAMES = 3
DAQ_RANGE_V = 10.0
"""The USB-6212's analog input range is +-10 V: a reading beyond it is not a voltage."""


# ---------------------------------------------------------------------------------- rig file

@dataclass(frozen=True)
class ManifoldConfig:
    """Manifold link (a :class:`~softenvs.hw.rig.RegulatorLink`), its ``lines`` (16), the line (1-based) of
    each chamber, and the limits in kPa (per chamber) and kPa/s."""

    link: RegulatorLink
    lines: int
    chamber_lines: tuple[int, ...]
    min_kpa: tuple[float, ...]
    max_kpa: tuple[float, ...]
    max_rate_kpa_s: float | None = None


@dataclass(frozen=True)
class MocapConfig:
    """NatNet server and the rigid-body ids of {S_0} (``base``) and {S_1}..{S_3} (``frames``)."""

    server: str
    base: int
    frames: tuple[int, ...]
    command_port: int = 1510
    data_port: int = 1511
    multicast_group: str | None = "239.255.42.99"
    local_ip: str = "0.0.0.0"
    timeout_s: float = 0.5
    retries: int = 3
    missing_retries: int = 3


@dataclass(frozen=True)
class TrunkSettle:
    hold_s: float = 3.0
    vent_tolerance_kpa: float = 2.0
    vent_timeout_s: float = 5.0
    rest_s: float = 3.0


@dataclass(frozen=True)
class TrunkEmulate:
    """``softenvs-hw emulate`` settings: regulator lag ``tau_s``, firmware watchdog, the firmware's
    compiled-in max (kPa, every line), simulator seed, mocap noise (m), frame rate (Hz), DAQ samples
    per frame, fixed base pose in Motive's frame (m, wxyz)."""

    tau_s: float = 0.05
    watchdog_ms: int = 1000
    firmware_max_kpa: float = 150.0
    seed: int = 0
    noise_m: float = 1e-4
    rate_hz: float = 100.0
    daq_samples: int = 10
    base_position_m: tuple[float, float, float] = (0.0, 1.2, 0.0)
    base_quat_wxyz: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class TrunkRig:
    name: str
    path: Path | None
    manifold: ManifoldConfig
    mocap: MocapConfig
    daq: DaqConfig
    settle: TrunkSettle = field(default_factory=TrunkSettle)
    emulate: TrunkEmulate = field(default_factory=TrunkEmulate)
    doc: dict = field(default_factory=dict)

    def chamber_limits(self) -> Limits:
        """The 12 chambers' limits in bar (for :func:`~softenvs.hw.safety.clamp_command`)."""
        m = self.manifold
        rate = None if m.max_rate_kpa_s is None else (m.max_rate_kpa_s / KPA_PER_BAR,) * N_CHAMBERS
        return Limits(tuple(v / KPA_PER_BAR for v in m.min_kpa), tuple(v / KPA_PER_BAR for v in m.max_kpa), rate,
                      name=self.name)

    def line_limits(self) -> Limits:
        """All manifold lines' limits in bar: the chambers' on used lines, 0..1 mbar on unused ones."""
        m = self.manifold
        lo, hi = [0.0] * m.lines, [0.001] * m.lines
        for c, line in enumerate(m.chamber_lines):
            lo[line - 1], hi[line - 1] = m.min_kpa[c] / KPA_PER_BAR, m.max_kpa[c] / KPA_PER_BAR
        return Limits(tuple(lo), tuple(hi), name=f"{self.name} manifold")


def _kpa(sec: _Section, key: str, default=None) -> tuple[float, ...]:
    v = sec.get(key, default)
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        v = [v] * N_CHAMBERS
    if not isinstance(v, (list, tuple)) or len(v) != N_CHAMBERS:
        sec.fail(f"must be a number or a list of {N_CHAMBERS} numbers (kPa), got {v!r}", key)
    sec.d[key] = list(v)
    return sec.vector(key, N_CHAMBERS, ())


def is_trunk_rig(path: str | Path) -> bool:
    """True if the YAML rig file names ``env: TrunkArm-v0`` (unreadable files: False, load_rig reports them)."""
    return rig_file_env(path) == TRUNK_ENV


def trunk_rig_from_mapping(doc: Any, path: str | Path | None = None) -> TrunkRig:
    src = str(path) if path is not None else "<rig>"
    top = _Section(src, "rig", doc, {"name", "env", "manifold", "mocap", "daq", "settle", "emulate"},
                   {"env", "manifold", "mocap", "daq"})
    if top.get("env") != TRUNK_ENV:
        top.fail(f"must be {TRUNK_ENV!r} for a trunk arm rig, got {top.get('env')!r}", "env")
    name = top.text("name", Path(path).stem if path is not None else "trunk")

    mf = _Section(src, "manifold", top.get("manifold"),
                  {"port", "baudrate", "timeout_s", "retries", "connect_timeout_s", "watchdog_s", "lines",
                   "chamber_lines", "min_kpa", "max_kpa", "max_rate_kpa_s"}, {"port", "chamber_lines", "max_kpa"})
    lines = mf.integer("lines", 16, minimum=N_CHAMBERS)
    if lines > 16:
        mf.fail(f"at most 16 lines (protocol RB1 carries 16 channels), got {lines}", "lines")
    chamber_lines = _int_list(mf, "chamber_lines", N_CHAMBERS, 1, lines)
    min_kpa, max_kpa = _kpa(mf, "min_kpa", 0.0), _kpa(mf, "max_kpa")
    for i, (a, b) in enumerate(zip(min_kpa, max_kpa)):
        if not 0.0 <= a < b <= 1000.0:
            mf.fail(f"chamber {i + 1}: need 0 <= min_kpa < max_kpa <= 1000, got {a:g}..{b:g}")
    rate = mf.get("max_rate_kpa_s")
    watchdog = mf.get("watchdog_s", 1.0)
    link = RegulatorLink(port=mf.text("port"), baudrate=mf.integer("baudrate", 115200, minimum=1),
                         timeout_s=mf.number("timeout_s", 0.2), retries=mf.integer("retries", 3),
                         connect_timeout_s=mf.number("connect_timeout_s", 3.0),
                         watchdog_s=None if watchdog is None else mf.number("watchdog_s", 1.0))
    manifold = ManifoldConfig(link, lines, chamber_lines, min_kpa, max_kpa,
                              None if rate is None else mf.number("max_rate_kpa_s", 1.0))

    mc = _Section(src, "mocap", top.get("mocap"),
                  {"server", "base", "frames", "command_port", "data_port", "multicast_group", "local_ip", "timeout_s",
                   "retries", "missing_retries"}, {"server", "base", "frames"})
    frames = _int_list(mc, "frames", N_FRAMES, 0, 2**31 - 1)
    base = mc.integer("base", 0)
    if base in frames:
        mc.fail(f"base rigid body {base} is also one of frames {list(frames)}", "base")
    group = mc.get("multicast_group", "239.255.42.99")
    mocap = MocapConfig(server=mc.text("server"), base=base, frames=frames,
                        command_port=mc.integer("command_port", 1510, minimum=1),
                        data_port=mc.integer("data_port", 1511), multicast_group=None if group is None else mc.text("multicast_group"),
                        local_ip=mc.text("local_ip", "0.0.0.0"), timeout_s=mc.number("timeout_s", 0.5),
                        retries=mc.integer("retries", 3), missing_retries=mc.integer("missing_retries", 3))

    daq = daq_from_mapping(  # kind natnet (DaqConfig) or nidaqmx (hw_bridge/daq.py)
        src, top.get("daq"))

    settle = TrunkSettle()
    if top.get("settle") is not None:
        st = _Section(src, "settle", top.get("settle"), set(TrunkSettle.__dataclass_fields__))
        settle = TrunkSettle(st.number("hold_s", 3.0), st.number("vent_tolerance_kpa", 2.0),
                             st.number("vent_timeout_s", 5.0), st.number("rest_s", 3.0, positive=False, minimum=0.0))
    emulate = TrunkEmulate()
    if top.get("emulate") is not None:
        em = _Section(src, "emulate", top.get("emulate"), set(TrunkEmulate.__dataclass_fields__))
        fw = em.number("firmware_max_kpa", 150.0)
        if fw < max(max_kpa):
            em.fail(f"{fw:g} kPa is below the rig's max_kpa {max(max_kpa):g}; the bridge would refuse such firmware",
                    "firmware_max_kpa")
        emulate = TrunkEmulate(em.number("tau_s", 0.05), em.integer("watchdog_ms", 1000, minimum=1), fw,
                               em.integer("seed", 0), em.number("noise_m", 1e-4, positive=False, minimum=0.0),
                               em.number("rate_hz", 100.0), em.integer("daq_samples", 10, minimum=1),
                               em.vector("base_position_m", 3, TrunkEmulate.base_position_m),
                               em.vector("base_quat_wxyz", 4, TrunkEmulate.base_quat_wxyz))
    return TrunkRig(name, Path(path) if path is not None else None, manifold, mocap, daq, settle, emulate, dict(doc))


def load_trunk_rig(path: str | Path) -> TrunkRig:
    """Read and check a trunk arm rig file; RigError (one line naming file and key) if it cannot be used."""
    return trunk_rig_from_mapping(read_rig_yaml(path), Path(path))


# ---------------------------------------------------------------------------------- manifold

class Manifold:
    """The 16-line manifold (regulator bridge firmware, 16 channels): 12 chambers in kPa.

    ``set_kpa(u)`` validates and clamps ``u`` (kPa, one per chamber) and sends all lines (unused: 0);
    it returns the kPa sent (whole mbar). ``measured_kpa()`` reads the chambers' measured pressures.
    """

    def __init__(self, rig: TrunkRig) -> None:
        m = rig.manifold
        self.rig, self.port = rig, m.link.port
        self.chamber_limits = rig.chamber_limits()
        self._idx = np.asarray(m.chamber_lines) - 1
        self._prev_bar: np.ndarray | None = None
        self._prev_t = time.monotonic()
        self.driver = RegulatorDriver(m.link.port, rig.line_limits(), timeout_s=m.link.timeout_s,
                                      watchdog_s=m.link.watchdog_s, retries=m.link.retries, baudrate=m.link.baudrate,
                                      connect_timeout_s=m.link.connect_timeout_s)

    def set_kpa(self, u: Any) -> np.ndarray:
        kpa = as_vector(u, N_CHAMBERS, "pressure command", "kPa")  # CommandError for wrong types/shapes: nothing sent
        now = time.monotonic()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", ClampWarning)
            safe_bar = clamp_command(kpa / KPA_PER_BAR, self.chamber_limits, previous=self._prev_bar,
                                     dt_s=now - self._prev_t)
        if any(issubclass(w.category, ClampWarning) for w in caught):
            clipped = np.flatnonzero(np.abs(safe_bar * KPA_PER_BAR - kpa) > 1e-9)
            parts = ", ".join(f"ch{i + 1} {kpa[i]:.4g}->{safe_bar[i] * KPA_PER_BAR:.4g}" for i in clipped[:4])
            more = f" (+{clipped.size - 4} more)" if clipped.size > 4 else ""
            warnings.warn(ClampWarning(f"pressure command clipped to the limits of {self.rig.name} (kPa): {parts}{more}"),
                          stacklevel=3)
        lines = np.zeros(self.rig.manifold.lines)
        lines[self._idx] = safe_bar
        sent = self.driver.set_pressures(lines)
        self._prev_bar, self._prev_t = sent[self._idx].copy(), now
        return sent[self._idx] * KPA_PER_BAR

    def vent(self) -> None:
        self.driver.vent()
        self._prev_bar, self._prev_t = np.zeros(N_CHAMBERS), time.monotonic()

    def measured_kpa(self) -> np.ndarray:
        return self.driver.status().pressures_bar[self._idx] * KPA_PER_BAR

    def close(self) -> None:
        self.driver.close()

    @property
    def closed(self) -> bool:
        return self.driver.closed


# ---------------------------------------------------------------------------------- backend

def _quat_to_mat(q) -> np.ndarray:
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, np.asarray(q, float) / np.linalg.norm(q))
    return R.reshape(3, 3)


class TrunkHardwareBackend(HeldSetpoint, RigBackend):
    """The trunk arm rig with the interface ``TrunkArmEnv`` uses of ``TrunkSimulator``.

    ``command(u)`` sends kPa (clamped, :class:`Manifold`); ``advance(dt)`` waits dt s re-sending the
    setpoint so neither watchdog vents; ``solve_static()`` reads one NatNet frame (frames {S_i} in the
    base rigid body's frame: ``p = R_0^T (p_i - p_0)``, ``R = R_0^T R_i``; the DAQ channels, averaged
    over the frame's samples) and the measured pressures; ``reset`` vents and waits for them to fall
    to ``vent_tolerance_kpa`` (else NotAtRest) and ``rest_s``. ``resistance`` and ``strip_lengths()``
    are estimated from the voltages with the nominal strip law (``SensorSpec``); ``configuration()`` is
    Algorithm 1 on the measured frames. ``model``/``data``: a nominal TrunkSimulator at its statics of
    the measured pressures (rendering only; not fitted to the frames). Any failure inside a call vents
    before the exception leaves; ``close()`` vents and releases the port and the socket (failure guard and
    watchdog feeding: :mod:`softenvs.hw._rigcore`).
    """

    _vent_target = "manifold"

    def __init__(self, rig: TrunkRig, robot=None) -> None:
        from softenvs.robots.trunk_arm import spec as tspec
        from softenvs.robots.trunk_arm.sim import TrunkSimulator
        from softenvs.sim.measurement import Measurement

        self.rig = rig
        self.robot = robot if robot is not None else tspec.RobotSpec()
        if self.robot.n_chambers != N_CHAMBERS or self.robot.n_segments != N_FRAMES:
            raise RigError(f"{rig.path}: the trunk rig drives 12 chambers and 3 frames; the robot has "
                           f"{self.robot.n_chambers} and {self.robot.n_segments}")
        self._nominal = TrunkSimulator(self.robot, [])
        self._nominal.reset(np.random.default_rng(0))
        self.model, self.data = self._nominal.model, self._nominal.data
        self.measurement = Measurement(noise_m=0.0)  # measured poses carry their own noise
        self.nu = N_CHAMBERS
        self.effects: list = []
        self.rng = np.random.default_rng(0)
        self.commanded = np.zeros(self.nu)
        self._effective = np.zeros(self.nu)
        self._pos = np.full((N_FRAMES, 3), np.nan)
        self._rot = np.tile(np.eye(3), (N_FRAMES, 1, 1))
        self._V = np.full(N_CHAMBERS, np.nan)
        self._t0 = time.monotonic()
        self._last_feed = -math.inf
        self._holding = False
        self._watchdog_trips = 0
        self._closed = False
        self.manifold: Manifold | None = None
        self.mocap: NatNetClient | None = None
        wd = rig.manifold.link.watchdog_s
        try:
            self.manifold = Manifold(rig)
            self._feed_s = self.feed_period(self.manifold.driver, wd)
            mc = rig.mocap
            self.mocap = NatNetClient(mc.server, mc.command_port, mc.data_port, multicast_group=mc.multicast_group,
                                      local_ip=mc.local_ip, timeout_s=mc.timeout_s, retries=mc.retries,
                                      missing_retries=mc.missing_retries)
            self.mocap.connect()
            self._read()  # fail now, not in the first step, if a rigid body or the DAQ is unseen
        except BaseException:
            close_quietly(self.manifold, self.mocap)
            self._closed = True
            raise
        self._finalizer = weakref.finalize(self, close_quietly, self.manifold, self.mocap)

    @classmethod
    def from_rig(cls, rig: str | Path | TrunkRig, robot=None) -> "TrunkHardwareBackend":
        return cls(rig if isinstance(rig, TrunkRig) else load_trunk_rig(rig), robot)

    load_rig = staticmethod(load_trunk_rig)  # softenvs-hw: the loader of this kind of rig file

    @staticmethod
    def emulated_rig(rig, **kw) -> "TrunkEmulatedRig":
        """This rig's devices emulated (``softenvs-hw emulate``; kw as :class:`TrunkEmulatedRig`)."""
        return TrunkEmulatedRig(rig, **kw)

    def action_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The manifold's limits (kPa, per chamber): the hardware env's action space."""
        m = self.rig.manifold
        return np.array(m.min_kpa, float), np.array(m.max_kpa, float)

    # ------------------------------------------------------------------ backend protocol

    def reset(self, rng: np.random.Generator | None = None) -> None:
        self.rng = rng if rng is not None else np.random.default_rng(0)
        st = self.rig.settle
        with self._guard("reset"):
            self.manifold.vent()
            self._release()
            deadline = time.monotonic() + st.vent_timeout_s
            while True:
                p = self.manifold.measured_kpa()
                if float(np.max(p)) <= st.vent_tolerance_kpa:
                    break
                if time.monotonic() >= deadline:
                    ch = int(np.argmax(p)) + 1
                    raise NotAtRest(f"{self.manifold.port}: chamber {ch} still at {p[ch - 1]:.1f} kPa "
                                    f"{st.vent_timeout_s:g} s after venting (tolerance {st.vent_tolerance_kpa:g} kPa)")
                time.sleep(0.01)
            self._sleep(st.rest_s)
            self._t0 = time.monotonic()
            self._read()

    def command(self, u) -> None:
        with self._guard("command"):
            self._hold(self.manifold.set_kpa(u))

    def advance(self, dt: float) -> None:
        check_dt(dt)
        with self._guard("advance"):
            end = time.monotonic() + dt
            while (left := end - time.monotonic()) > 1e-4:
                if time.monotonic() - self._last_feed >= self._feed_s:
                    self._feed()
                time.sleep(max(0.0, min(left, self._last_feed + self._feed_s - time.monotonic(), 0.05)))
            self._feed()

    def solve_static(self) -> None:
        with self._guard("solve_static"):
            self._read()

    def measure(self, noise: bool = False) -> np.ndarray:
        self.solve_static()
        return self._pos.copy()

    def tip_poses(self) -> tuple[np.ndarray, np.ndarray]:
        """Measured {S_1}..{S_3} in {S_0}: positions (3, 3) m and rotations (3, 3, 3)."""
        return self._pos.copy(), self._rot.copy()

    def frame_poses(self) -> np.ndarray:
        T = np.zeros((N_FRAMES, 4, 4))
        T[:, :3, :3], T[:, :3, 3], T[:, 3, 3] = self._rot, self._pos, 1.0
        return T

    def voltages(self, noise: bool = False) -> np.ndarray:
        """DAQ voltages (V) of strips 1..12 at the last reading (``noise`` ignored: the DAQ's is real)."""
        return self._V.copy()

    @property
    def resistance(self) -> np.ndarray:
        from softenvs.robots.trunk_arm.sensors import resistance_from_voltage

        return resistance_from_voltage(self._V)

    def strip_lengths(self) -> np.ndarray:
        """Strip lengths (m) estimated from the voltages with the nominal linear strip law."""
        R0, G = self._nominal._R0, self._nominal._G
        return self._nominal.strip_rest * (1.0 + (self.resistance / R0 - 1.0) / G)

    def configuration(self) -> np.ndarray:
        from softenvs.robots.trunk_arm.configuration import configuration_from_poses

        return configuration_from_poses(self.frame_poses(), self.robot.L0, self.robot.d)

    def effective(self) -> np.ndarray:
        """Chamber pressures (kPa) the manifold reported at the last reading."""
        return self._effective.copy()

    def close(self) -> None:
        """Vent, close the manifold port and the NatNet socket; raises if the vent was not confirmed."""
        if self._closed:
            return
        self._closed = True
        self._finalizer.detach()
        try:
            if self.manifold is not None:
                self.manifold.close()
        finally:
            if self.mocap is not None:
                self.mocap.close()
            if getattr(self, "daq", None) is not None:
                self.daq.close()

    # ------------------------------------------------------------------ internals

    def _driver(self):
        return self.manifold.driver

    def _vent_device(self) -> Manifold | None:
        return self.manifold

    def _resend(self) -> None:
        self.manifold.set_kpa(self.commanded)

    def _sleep(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while (left := end - time.monotonic()) > 0:
            if self._holding and time.monotonic() - self._last_feed >= self._feed_s:
                self._feed()
            time.sleep(min(left, 0.05))

    def _read(self) -> None:
        mc, dq = self.rig.mocap, self.rig.daq
        roles = {"base": mc.base, **{f"S{i + 1}": rid for i, rid in enumerate(mc.frames)}}
        frame, bodies = self.mocap.rigid_bodies(roles)
        if getattr(self, "daq", None) is None:
            self.daq = open_daq(dq)  # the NatNet device, or NI-DAQmx on this host (hw_bridge/daq.py)
        V = self.daq.read_volts(frame, self.mocap.where)
        b = bodies["base"]
        Rb = _quat_to_mat(b.quat_wxyz)
        pos, rot = np.empty((N_FRAMES, 3)), np.empty((N_FRAMES, 3, 3))
        for i in range(N_FRAMES):
            rb = bodies[f"S{i + 1}"]
            pos[i] = Rb.T @ (rb.position_m - b.position_m)
            rot[i] = Rb.T @ _quat_to_mat(rb.quat_wxyz)
        self._effective = self.manifold.measured_kpa()
        self._pos, self._rot, self._V = pos, rot, V
        try:  # pose the nominal model at the measured pressures (rendering only)
            self._nominal.command(np.clip(self._effective, 0.0, self.robot.p_max))
            self._nominal.solve_static()
        except Exception as exc:  # a model that fails to solve must not stop the rig
            log.warning("rig %s: nominal model did not solve: %s", self.rig.name, exc)


def make_trunk_env(rig: str | Path | TrunkRig, **env_kwargs):
    """``gym.make("TrunkArm-v0", backend="hardware", rig=rig, **env_kwargs)``: the env on the rig.

    A shorthand; the env checks the arguments (``effects`` must be None). ``env.close()``: vents
    and releases the ports.
    """
    import gymnasium as gym

    import softenvs  # noqa: F401  (registers the envs)

    return gym.make(TRUNK_ENV, backend="hardware", rig=rig, **env_kwargs)


# ---------------------------------------------------------------------------------- emulator

class TrunkEmulatedRig(EmulatedRigBase):
    """The trunk rig emulated: the manifold (RegulatorEmulator with 16 lines, pty) and Motive (NatNet
    emulator on loopback UDP) driven by a softenvs TrunkSimulator.

    Each frame: the manifold emulator's lagged line pressures (kPa, rounded to 0.1 kPa) are commanded
    to the simulator, its static equilibrium is solved (quasi-static: the emulator does not swing),
    {S_1}..{S_3} are placed behind the fixed base pose with ``noise_m`` of mocap noise, and the strips'
    voltages (with the simulator's DAQ noise) fill ``daq_samples`` samples of each DAQ channel.
    ``received_log``: JSON lines of every line the manifold receives. Use as a context manager.
    """

    def __init__(self, rig: str | Path | TrunkRig, *, received_log: str | Path | None = None, robot=None) -> None:
        from softenvs.robots.trunk_arm import spec as tspec
        from softenvs.robots.trunk_arm.sim import TrunkSimulator
        from softenvs.sim.simulator import Measurement

        from .emulators import NatNetEmulator, RegulatorEmulator

        self.rig = rig if isinstance(rig, TrunkRig) else load_trunk_rig(rig)
        if getattr(self.rig.daq, "kind", "natnet") != "natnet":
            raise RigError(f"{self.rig.path}: daq.kind {self.rig.daq.kind} cannot be emulated (the emulator streams "
                           "the DAQ as a NatNet device: use kind natnet)")
        em, m = self.rig.emulate, self.rig.manifold
        self.sim = TrunkSimulator(robot or tspec.RobotSpec(), [], Measurement(noise_m=em.noise_m))
        self.sim.reset(np.random.default_rng(em.seed))
        self._idx = np.asarray(m.chamber_lines) - 1
        self._pb = np.asarray(em.base_position_m, float)
        self._qb = np.asarray(em.base_quat_wxyz, float) / np.linalg.norm(em.base_quat_wxyz)
        self._Rb = _quat_to_mat(self._qb)
        self._p_last: np.ndarray | None = None
        self._V = np.zeros(N_CHAMBERS)
        self._lock = threading.Lock()
        self._received_path = received_log
        self._received_file = None
        self._t0 = time.monotonic()
        self.regulator = RegulatorEmulator(n_channels=m.lines, min_mbar=0, max_mbar=int(round(em.firmware_max_kpa * 10)),
                                           tau_s=em.tau_s, watchdog_ms=em.watchdog_ms)
        self.mocap = NatNetEmulator(self._poses, self._devices, rate_hz=em.rate_hz)
        self._emulators = (self.regulator, self.mocap)

    def start(self) -> "TrunkEmulatedRig":
        self._t0 = time.monotonic()
        if self._received_path is not None:
            self._received_file = open(self._received_path, "a", encoding="utf-8")
            self.regulator.on_received = self._log_received
        return super().start()

    def stop(self) -> None:
        super().stop()
        with self._lock:
            if self._received_file is not None:
                self._received_file.close()
                self._received_file = None

    @property
    def tracker(self):
        """The NatNet emulator (named like EmulatedRig's tracker for ``softenvs-hw emulate``)."""
        return self.mocap

    def serving(self) -> str:
        """Where the emulated devices are (``softenvs-hw emulate``'s first line)."""
        return f"manifold on {self.regulator.port}, NatNet on 127.0.0.1:{self.mocap.port}"

    def stopped(self) -> str:
        """What the emulated devices received (``softenvs-hw emulate``'s last line)."""
        return (f"the manifold received {len(self.regulator.received)} line(s), NatNet served {self.mocap.frames_sent} "
                f"frame(s) to {len(self.mocap.clients)} client(s)")

    def _point(self, doc: dict) -> None:
        """The manifold's pty and the NatNet emulator's loopback address (unicast)."""
        doc["manifold"] = {**doc["manifold"], "port": self.regulator.port}
        doc["mocap"] = {**doc["mocap"], "server": "127.0.0.1", "command_port": self.mocap.port, "data_port": 0,
                        "multicast_group": None, "local_ip": "127.0.0.1"}

    def _log_received(self, cmd) -> None:
        import json

        rec = {"device": "manifold", **asdict(cmd), "values_kpa": [v / 10.0 for v in cmd.values_mbar]}
        rec["t_s"] = round(rec["t_s"] - self._t0, 6)
        with self._lock:
            if self._received_file is not None:
                self._received_file.write(json.dumps(rec) + "\n")
                self._received_file.flush()

    def _poses(self, t_s: float) -> dict:
        p = np.round(np.asarray(self.regulator.pressures_bar(), float)[self._idx] * KPA_PER_BAR, 1)
        sim = self.sim
        if self._p_last is None or np.any(p != self._p_last):
            sim.command(np.clip(p, 0.0, None))
            sim.solve_static()
            self._p_last = p
        pos, rot = sim.tip_poses()
        if sim.measurement.noise_m > 0:
            pos = pos + sim.rng.normal(0.0, sim.measurement.noise_m, pos.shape)
        self._V = sim.voltages(noise=False)  # the DAQ noise is added per sample in _devices
        out = {self.rig.mocap.base: (tuple(self._pb), tuple(self._qb))}
        for i, rid in enumerate(self.rig.mocap.frames):
            q = np.zeros(4)
            mujoco.mju_mat2Quat(q, (self._Rb @ rot[i]).reshape(-1))
            out[rid] = (tuple(self._pb + self._Rb @ pos[i]), tuple(q))
        return out

    def _devices(self, t_s: float) -> dict:
        dq, n = self.rig.daq, self.rig.emulate.daq_samples
        ch = np.zeros((max(dq.channels) + 1, n))
        noise = self.sim.sensors.noise_V
        for i, c in enumerate(dq.channels):
            ch[c] = self._V[i] + (self.sim.rng.normal(0.0, noise, n) if noise > 0 else 0.0)
        return {dq.device: ch}
