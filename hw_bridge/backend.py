"""The hardware backend: a real rig behind the interface of softenvs.sim.simulator.Simulator.

``gym.make("SoftPneumatic2Seg-v0", backend="hardware", rig=FILE)`` builds a
:class:`HardwareBackend` with :meth:`HardwareBackend.from_rig`; the env then drives it exactly
like the simulator (it is a softenvs.envs.base.Backend):

- ``command(u)`` sends pressures (bar) through :class:`~softenvs.hw.regulator.RegulatorDriver`
  (clamped to the rig's limits); ``commanded`` is what was sent, in whole mbar;
- ``advance(dt)`` waits dt seconds of ``time.monotonic`` while re-sending the setpoint so that
  neither the host nor the firmware watchdog vents (and samples every ``record.sample_period_s``);
- ``solve_static()`` reads the Aurora (base sensor + tip sensors) and the regulators' measured
  pressures; ``tip_poses()`` gives the tips in the base sensor's frame (m, rotation matrices);
  ``effective()`` the measured pressures (bar);
- ``reset(rng)`` vents, waits until the pressures are down and the tips are still (rig
  ``settle``), and restarts the clock ``t`` (s);
- ``model``/``data`` are a nominal softenvs Simulator's, posed after every reading so that its
  tips match the measured ones where the model allows (``model_fit_rmse_mm``), for rendering;
- ``measurement.noise_m`` is 0 (the poses are measured), ``effect_states()`` is ``{}``.

Safety: any failure inside a call (a device error, a missing sensor, Ctrl-C) vents the regulators
before the exception leaves, and its message says whether the vent went through. A tracker
sensor that is MISSING, DISABLED, absent from the reply or whose frames stop advancing raises
:class:`~softenvs.hw.errors.SensorMissing`: the backend never returns a stale pose. Every sample is
appended to a crash-safe canonical log (:class:`~softenvs.hw.record.Recorder`) when the rig names one.
"""

from __future__ import annotations

import logging
import math
import time
import warnings
import weakref
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from ._rigcore import HeldSetpoint, RigBackend, check_dt, close_quietly, sleep_until
from .errors import NotAtRest, RigError, SensorMissing
from .ndi import AuroraTracker, TrackingFrame
from .record import Recorder
from .regulator import RegulatorDriver
from .rig import Rig, load_rig

__all__ = ["HardwareBackend", "robot_for_rig", "quat_wxyz_to_mat"]

log = logging.getLogger(__name__)

AURORA_FRAME_S = 1.0 / 40.0
"""Frame period of the Aurora (s): the pause between re-reads of a missing sensor."""


def quat_wxyz_to_mat(q: np.ndarray) -> np.ndarray:
    """Rotation matrix of a unit quaternion given scalar first (w, x, y, z)."""
    w, x, y, z = np.asarray(q, float) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def robot_for_rig(rig: Rig, robot=None):
    """(robot, measurement) of the nominal model: the rig's model file if any, else ``robot``, else the
    nominal robot of the rig's env (or of its number of tip sensors). Raises RigError on a mismatch."""
    from softenvs.robots.pneumatic import spec as pspec
    from softenvs.sim.simulator import Measurement

    measurement = Measurement(noise_m=0.0)
    if rig.model is not None:
        from softenvs.modelfile import load_model, robot_from_dict

        try:
            doc = load_model(rig.model)
            model_robot = robot_from_dict(pspec.RobotSpec, pspec.SegmentSpec, doc["robot"])
            m = Measurement.from_dict(doc["measurement"])
        except (OSError, KeyError, TypeError, ValueError) as exc:
            reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise RigError(f"{rig.path}: model: cannot use {rig.model}: {reason}") from None
        measurement = Measurement(m.translation_m, m.rotvec_rad, noise_m=0.0)
        if robot is not None and (robot.n_segments != model_robot.n_segments):
            raise RigError(f"{rig.path}: model: {rig.model} is a {model_robot.n_segments}-segment robot, "
                           f"the env's has {robot.n_segments}")
        robot = model_robot
    if robot is None:
        from softenvs.registration import pneumatic_arms

        n_seg = pneumatic_arms()[rig.env] if rig.env is not None else rig.n_segments
        robot = pspec.RobotSpec() if n_seg == 2 else pspec.one_segment()
    if robot.n_segments != rig.n_segments:
        raise RigError(f"{rig.path}: tracker.tips names {rig.n_segments} tip sensor(s) but the robot "
                       f"{robot.name} has {robot.n_segments} segment(s)")
    if robot.n_chambers != rig.limits.n_channels:
        raise RigError(f"{rig.path}: regulator.channels is {rig.limits.n_channels} but the robot "
                       f"{robot.name} has {robot.n_chambers} chambers")
    return robot, measurement


class HardwareBackend(HeldSetpoint, RigBackend):
    """A rig (regulator bridge + NDI Aurora) with the simulator's interface.

    Build it with :meth:`from_rig`. ``rig``: a parsed :class:`~softenvs.hw.rig.Rig`; ``robot``: the
    env's RobotSpec (None: from the rig); ``record``: a log path overriding the rig's ``record``
    (False: record nothing); ``log_meta``: extra fields of the log's sidecar; ``overwrite_log``: replace an
    existing log (else refused). Times in s, pressures
    in bar, poses in m. Close it (or leave its ``with`` block) to vent and release the ports; a
    finaliser does it at interpreter exit. Failure guard, watchdog feeding: :mod:`softenvs.hw._rigcore`.
    """

    def __init__(self, rig: Rig, robot=None, *, record: str | Path | bool | None = None,
                 log_meta: dict | None = None, overwrite_log: bool = False) -> None:
        from scipy.optimize import least_squares  # noqa: F401  (imported here, not in the first reset)
        from softenvs.sim.simulator import Simulator

        self.rig = rig
        self.robot, self.measurement = robot_for_rig(rig, robot)
        self._nominal = Simulator(self.robot, [], self.measurement)
        self.model: mujoco.MjModel = self._nominal.model
        self.data: mujoco.MjData = self._nominal.data
        self.nu = self.robot.n_chambers
        self.tip_sites = self._nominal.tip_sites
        self.effects: list = []
        self.roles = list(rig.roles)
        self.rng = np.random.default_rng(0)
        self.commanded = np.zeros(self.nu)
        self.model_fit_rmse_mm = math.nan
        """RMS distance (mm) between the measured tips and the posed nominal model's."""
        self._effective = np.zeros(self.nu)
        self._pos = np.full((len(self.roles), 3), np.nan)
        self._rot = np.tile(np.eye(3), (len(self.roles), 1, 1))
        self._t0 = time.monotonic()
        self._last_feed = -math.inf
        self._last_frame: tuple[int | None, float] = (None, 0.0)
        self._watchdog_trips = 0
        self._holding = False  # a SET is in force (the host watchdog wants re-sends)
        self._fit_x = np.zeros(2 * self.robot.n_segments)
        self._fit_basis = self._curvature_basis()
        self.regulator: RegulatorDriver | None = None
        self.tracker: AuroraTracker | None = None
        self.recorder: Recorder | None = None
        self._closed = False
        reg, trk = rig.regulator, rig.tracker
        try:
            self.regulator = RegulatorDriver(reg.port, rig.limits, timeout_s=reg.timeout_s, watchdog_s=reg.watchdog_s,
                                             retries=reg.retries, baudrate=reg.baudrate,
                                             connect_timeout_s=reg.connect_timeout_s)
            # longest gap (s) between setpoint re-sends while waiting: a quarter of either watchdog
            self._feed_s = self.feed_period(self.regulator, reg.watchdog_s)
            self.tracker = AuroraTracker(trk.port, timeout_s=trk.timeout_s, retries=trk.retries, baudrate=trk.baudrate)
            enabled = self.tracker.connect()
            absent = [f"{h} ({role})" for role, h in self._handles() if h not in enabled]
            if absent:
                raise SensorMissing(f"Aurora on {trk.port}: sensor(s) {', '.join(absent)} of rig {rig.name} are not "
                                    f"plugged in (enabled handles: {enabled or 'none'})")
            self.tracker.start_tracking()
            self._pos, self._rot, _ = self._read_tracker()  # fail now, not in the first step, if a sensor is unseen
            path = rig.record.path if rig.record is not None else None
            if record is False:
                path = None
            elif record not in (None, True):
                path = Path(record)
            if path is not None:
                self.recorder = Recorder(path, self.nu, self.roles, {**self._log_meta(), **(log_meta or {})},
                                         overwrite=overwrite_log)
        except BaseException:
            close_quietly(self.regulator, self.tracker)
            self._closed = True
            raise
        self._finalizer = weakref.finalize(self, close_quietly, self.regulator, self.tracker, self.recorder)

    @classmethod
    def from_rig(cls, rig: str | Path | Rig, robot=None, *, record: str | Path | bool | None = None,
                 log_meta: dict | None = None, overwrite_log: bool = False) -> "HardwareBackend":
        """Open the devices of a rig file (YAML path or parsed Rig) for ``robot`` (see the class)."""
        return cls(rig if isinstance(rig, Rig) else load_rig(rig), robot, record=record, log_meta=log_meta,
                   overwrite_log=overwrite_log)

    # ------------------------------------------------------------------ the backend protocol

    def action_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The rig's pressure limits (bar, per chamber): the hardware env's action space."""
        return np.array(self.rig.limits.min_bar, float), np.array(self.rig.limits.max_bar, float)

    def reset(self, rng: np.random.Generator | None = None) -> None:
        """Vent, wait for rest (pressures down, rest_s, tips still), restart the clock, read the tips."""
        self.rng = rng if rng is not None else np.random.default_rng(0)
        st = self.rig.settle
        with self._guard("reset"):
            self.regulator.vent()
            self._release()
            self._wait_vented(st.vent_tolerance_bar, st.vent_timeout_s)
            self._sleep(st.rest_s)
            if st.still_tolerance_mm is not None:
                self._wait_still(st.still_tolerance_mm, st.still_interval_s, st.still_timeout_s)
            self._t0 = time.monotonic()
            if self.recorder is not None:
                self.recorder.mark_reset()
            self._sample()
            self._pose_model()

    def command(self, u) -> None:
        """Send pressures (bar, one per chamber) now; clipped to the rig's limits with a ClampWarning."""
        with self._guard("command"):
            self._hold(self.regulator.set_pressures(u))

    def advance(self, dt: float) -> None:
        """Wait ``dt`` seconds with the commands held, keeping the watchdogs fed (and sampling when the
        rig's ``record.sample_period_s`` is set)."""
        check_dt(dt)
        with self._guard("advance"):
            start = time.monotonic()
            end = start + dt
            period = self.rig.record.sample_period_s if (self.rig.record and self.recorder) else None
            next_sample = start + period if period else math.inf
            while True:
                now = time.monotonic()
                if now >= end - 1e-4:
                    break
                if now - self._last_feed >= self._feed_s:
                    self._feed()
                if now >= next_sample:
                    self._sample()
                    next_sample += period
                wake = min(end, next_sample, self._last_feed + self._feed_s)
                time.sleep(max(0.0, min(wake - time.monotonic(), 0.05)))
            self._feed()

    def solve_static(self) -> None:
        """Read the tracker and the measured pressures (the hardware's 'equilibrium'), log the sample,
        and pose the nominal model accordingly."""
        with self._guard("solve_static"):
            self._sample()
            self._pose_model()

    def measure(self, noise: bool = False) -> np.ndarray:
        """Measured tip positions (n_tips, 3) m in the base sensor frame, read now (``noise`` is ignored:
        the tracker's noise is real)."""
        self.solve_static()
        return self._pos.copy()

    def tip_poses(self) -> tuple[np.ndarray, np.ndarray]:
        """Last measured tip positions (n_tips, 3) m and rotations (n_tips, 3, 3), base sensor frame."""
        return self._pos.copy(), self._rot.copy()

    def effective(self) -> np.ndarray:
        """Chamber pressures (bar) the regulators reported at the last reading."""
        return self._effective.copy()

    # ------------------------------------------------------------------ lifecycle

    def close(self) -> None:
        """Vent, stop tracking, close the ports and the log; raises if the vent was not confirmed (or the
        log could not be closed); a tracker that cannot stop tracking is only logged."""
        if self._closed:
            return
        self._closed = True
        self._finalizer.detach()
        errors = []
        for obj in (self.regulator, self.tracker, self.recorder):
            if obj is None:
                continue
            try:
                obj.close()
            except Exception as exc:
                if obj is self.tracker:  # a tracker that cannot stop tracking is no hazard
                    log.warning("%s: stopping the tracker failed: %s", self.tracker.port, exc)
                else:
                    errors.append(exc)
        if errors:
            raise errors[0]

    # ------------------------------------------------------------------ internals

    def _driver(self) -> RegulatorDriver:
        return self.regulator

    def _vent_device(self) -> RegulatorDriver | None:
        return self.regulator

    def _resend(self) -> None:
        self.regulator.set_pressures(self.commanded)

    def _sleep(self, seconds: float) -> None:
        sleep_until(time.monotonic() + seconds)

    def _wait_vented(self, tol_bar: float, timeout_s: float) -> None:
        deadline = time.monotonic() + timeout_s
        while True:
            status = self.regulator.status()
            self._effective = status.pressures_bar
            high = float(np.max(status.pressures_bar))
            if high <= tol_bar:
                return
            if time.monotonic() >= deadline:
                ch = int(np.argmax(status.pressures_bar)) + 1
                raise NotAtRest(f"{self.regulator.port}: channel {ch} still at {high:.3f} bar {timeout_s:g} s after "
                                f"venting (tolerance {tol_bar:g} bar); check the exhaust of the regulators")
            time.sleep(0.01)

    def _wait_still(self, tol_mm: float, interval_s: float, timeout_s: float) -> None:
        deadline = time.monotonic() + timeout_s
        prev = self._read_tracker()[0]
        while True:
            self._sleep(interval_s)
            pos = self._read_tracker()[0]
            moved = float(np.max(np.linalg.norm(pos - prev, axis=1))) * 1e3
            if moved <= tol_mm:
                return
            if time.monotonic() >= deadline:
                warnings.warn(f"rig {self.rig.name}: tips still moving {moved:.3f} mm per {interval_s:g} s after "
                              f"{timeout_s:g} s at rest (tolerance {tol_mm:g} mm); starting anyway", RuntimeWarning,
                              stacklevel=4)
                return
            prev = pos

    def _read_tracker(self) -> tuple[np.ndarray, np.ndarray, TrackingFrame]:
        """Tips in the base sensor frame (m, rotations) from one TX frame; re-reads a missing sensor up to
        ``missing_retries`` frames, then raises SensorMissing."""
        cfg = self.rig.tracker
        handles = self._handles()
        for attempt in range(cfg.missing_retries + 1):
            frame = self.tracker.read()
            bad = []
            for role, h in handles:
                tool = frame.tools.get(h)
                if tool is None:
                    bad.append(f"{h} ({role}) is not in the reply")
                elif tool.status != "ok":
                    flags = " out of volume" if tool.out_of_volume else ""
                    bad.append(f"{h} ({role}) is {tool.status.upper()} (port status 0x{tool.port_status:08X}{flags})")
            if not bad:
                break
            if attempt < cfg.missing_retries:
                time.sleep(AURORA_FRAME_S)
        else:
            raise SensorMissing(f"Aurora on {cfg.port}: {'; '.join(bad)} in {cfg.missing_retries + 1} "
                                "consecutive frame(s); no pose is returned rather than a stale one")
        self._check_fresh(frame)
        if cfg.base is None:  # no base sensor: the field generator's frame
            Rb, pb = np.eye(3), np.zeros(3)
        else:
            base = frame.tools[cfg.base]
            Rb, pb = quat_wxyz_to_mat(base.quaternion_wxyz), base.position_mm
        pos = np.empty((len(self.roles), 3))
        rot = np.empty((len(self.roles), 3, 3))
        for i, role in enumerate(self.roles):
            tool = frame.tools[cfg.tips[role]]
            pos[i] = Rb.T @ (tool.position_mm - pb) * 1e-3
            rot[i] = Rb.T @ quat_wxyz_to_mat(tool.quaternion_wxyz)
        return pos, rot, frame

    def _handles(self) -> list[tuple[str, str]]:
        """(role, handle) of every sensor the rig reads, base first."""
        cfg = self.rig.tracker
        base = [("base", cfg.base)] if cfg.base is not None else []
        return base + list(cfg.tips.items())

    def _check_fresh(self, frame: TrackingFrame) -> None:
        numbers = {t.frame for t in frame.tools.values() if t.frame is not None}
        number = max(numbers) if numbers else None
        last, since = self._last_frame
        if number is None or number != last:
            self._last_frame = (number, frame.host_time_s)
        elif frame.host_time_s - since > self.rig.tracker.stale_after_s:
            raise SensorMissing(f"Aurora on {self.rig.tracker.port}: frame number {number} has not advanced for "
                                f"{frame.host_time_s - since:.2f} s; the tracker stopped measuring (stale poses refused)")

    def _sample(self) -> None:
        pos, rot, frame = self._read_tracker()
        self._effective = self.regulator.status().pressures_bar
        if self.regulator.watchdog_trips != self._watchdog_trips:
            self._watchdog_trips = self.regulator.watchdog_trips
            self._release()
            warnings.warn(f"rig {self.rig.name}: the host watchdog vented (no command for "
                          f"{self.regulator.watchdog_s:g} s); commands are 0 bar until the next command",
                          RuntimeWarning, stacklevel=4)
        self._pos, self._rot = pos, rot
        if self.recorder is not None:
            self.recorder.append(frame.host_time_s, self.commanded, pos * 1e3)

    def _curvature_basis(self) -> np.ndarray:
        """(nq, 2 n_segments): unit bend about each hinge axis of a segment, spread over its links."""
        m = self.model
        B = np.zeros((m.nq, 2 * self.robot.n_segments))
        for j in range(m.njnt):
            name = m.joint(j).name
            if name.startswith("seg") and "_b" in name:
                seg = int(name[3:name.index("_")]) - 1
                axis = name[name.index("_b") + 2]
                B[m.jnt_qposadr[j], 2 * seg + (0 if axis == "x" else 1)] = 1.0 / self.robot.n_links
        return B

    def _pose_model(self) -> None:
        """Pose ``data``: the nominal statics at the measured pressures, bent per segment (constant
        curvature correction) so that its tips match the measured ones in the least-squares sense."""
        from scipy.optimize import least_squares

        nom = self._nominal
        nom.command(np.clip(self._effective, 0.0, None))
        nom.solve_static()
        q0 = nom.q.copy()
        target = self._pos
        d, m = self.data, self.model

        def residual(x):
            d.qpos[:] = q0 + self._fit_basis @ x
            mujoco.mj_kinematics(m, d)
            return (nom.tip_poses()[0] - target).ravel() * 1e3

        try:
            res = least_squares(residual, self._fit_x, bounds=(-1.5, 1.5), x_scale=0.1, max_nfev=60)
            x = res.x if np.all(np.isfinite(res.x)) else np.zeros_like(self._fit_x)
        except ValueError:  # x0 outside the bounds after a jump: start from the nominal shape
            x = np.zeros_like(self._fit_x)
        self._fit_x = x
        d.qpos[:] = q0 + self._fit_basis @ x
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        self.model_fit_rmse_mm = float(np.sqrt(np.mean(np.sum((nom.tip_poses()[0] - target) ** 2, axis=1)))) * 1e3

    def _log_meta(self) -> dict[str, Any]:
        env = self.rig.env or ("SoftPneumatic2Seg-v0" if self.robot.n_segments == 2 else "SoftPneumatic1Seg-v0")
        return {
            "env": env,
            "source": f"hw_bridge rig {self.rig.name}",
            "rig": str(self.rig.path.resolve()) if self.rig.path else None,
            "base_sensor": self.rig.tracker.base,
            "sensor_roles": {"base": self.rig.tracker.base, **self.rig.tracker.tips},
            "limits_bar": {"min": list(self.rig.limits.min_bar), "max": list(self.rig.limits.max_bar)},
            "notes": "t_s: tracker read time; u: pressures sent to the regulators (whole mbar) in force then"
                     + ("" if self.rig.tracker.base else "; no base sensor: positions in the field generator frame"),
        }
