"""Simulator backend of the trunk arm: the flagship's Simulator with the trunk's MJCF, kirigami
strip read-out and an optional time-stepped (``dynamics``) measurement.

Signal path: commanded pressures (kPa) -> effects on the pressures (none are registered for
this robot yet) -> actuator tendons of the MJCF -> static equilibrium (``softenvs.sim.statics``:
chord Newton on qfrc_passive + qfrc_actuator - qfrc_bias = 0, hinges and slides, re-linearised
and backtracked where the standing arm's gravity makes the chord diverge, load continuation from
the last equilibrium as a last resort) or
time-stepped physics -> motion-capture frames {S_i} (framepos/framequat sites, base frame) and
strip lengths (spatial tendons) -> strip resistance (nominal linear law, or
``sensor_nonlinearity``) -> divider voltage (V).

Sensor time: the strips' state (play, relaxation) is advanced with the time that passed since
its last update: once per quasi-static solve (the strain jumps to the new equilibrium at the
command and is held), and every ``sensor_period`` (0.01 s, the seed's 100 Hz motion capture)
while physics is time-stepped.
"""

from __future__ import annotations

import mujoco
import numpy as np

from ...sim.simulator import Measurement, Simulator
from . import spec as tspec
from .configuration import configuration_from_poses
from .sensors import SensorSpec, divider_voltage


def strip_response(effects):
    """The effect whose read-out hook ``response(e, gauge, dt)`` replaces the strips' linear law
    (softenvs.robots.trunk_arm.effects; ``sensor_nonlinearity``), or None: the first that has it."""
    return next((e for e in effects if callable(getattr(e, "response", None))), None)


class TrunkSimulator(Simulator):
    """One trunk arm with effects, the motion-capture measurement and the 12 strips.

    measurement: mounting of {S_0} and motion-capture noise (``noise_m`` default 1e-4 m, an
    OptiTrack-like 0.1 mm). sensors: the nominal strip model (``SensorSpec``).
    """

    sensor_period = 0.01  # s

    def __init__(self, robot: tspec.RobotSpec, effects=(), measurement: Measurement | None = None,
                 sensors: SensorSpec | None = None):
        measurement = measurement or Measurement(noise_m=1e-4)
        self.sensors = sensors or SensorSpec()
        self._R0, self._G = self.sensors.per_strip(robot.n_segments)
        self._nonlin = strip_response(effects)
        self.time_stepped = any(type(e).time_stepped for e in effects)  # Effect.time_stepped
        super().__init__(robot, list(effects), measurement, builder=tspec)
        m = self.model
        self._strips = np.array([m.tendon(n).id for n in robot.strip_names()])
        d0 = mujoco.MjData(m)
        mujoco.mj_fwdPosition(m, d0)  # straight, unloaded: the strips' rest lengths
        self.strip_rest = d0.ten_length[self._strips].copy()

    def reset(self, rng=None) -> None:
        super().reset(rng)
        self._sensor_dt = 0.0
        self._dR = None
        self.resistance = self._R0.copy()

    # ----------------------------------------------------------------- time
    def advance(self, dt: float) -> None:
        if self.time_stepped:
            self._integrate(dt)
        else:
            super().advance(dt)
            self._sensor_dt += dt

    def solve_static(self) -> None:
        """Quasi-static: static equilibrium of the effective pressures, then the strips.
        Time-stepped (``dynamics``): the state is the integrated one; only the first call after
        reset solves, so that the arm starts at rest in its equilibrium."""
        if not self.time_stepped or self._dR is None:
            key = self._last_key
            super().solve_static()
            if self._last_key != key or self._dR is None:
                mujoco.mj_fwdPosition(self.model, self.data)  # tendons and sites of q
        self._update_sensors()

    def step_dynamic(self, u, period: float) -> None:
        """Hold command u (kPa) for ``period`` seconds of time-stepped dynamics."""
        self.command(u)
        self._integrate(period)
        self._update_sensors()

    def _integrate(self, period: float) -> None:
        h = self.model.opt.timestep
        n = max(1, int(round(period / h)))
        every = max(1, int(round(self.sensor_period / h)))
        if self._dR is None:  # first motion after reset: start at rest in equilibrium
            Simulator.solve_static(self)
            self.data.qpos[:] = self.q
            self.data.qvel[:] = 0.0
            mujoco.mj_fwdPosition(self.model, self.data)
            self._update_sensors()
        for k in range(n):
            self.data.ctrl[:] = self.effective()
            self._update_plant()
            mujoco.mj_step(self.model, self.data)
            Simulator.advance(self, h)
            self._sensor_dt += h
            if (k + 1) % every == 0 and k + 1 < n:
                mujoco.mj_fwdPosition(self.model, self.data)
                self._update_sensors()
        mujoco.mj_fwdPosition(self.model, self.data)
        self.q = self.data.qpos.copy()
        self._last_key = None

    # -------------------------------------------------------------- sensors
    def strip_lengths(self) -> np.ndarray:
        """Strip lengths (m) of the current data (spatial tendons over the actuators)."""
        return self.data.ten_length[self._strips].copy()

    def _update_sensors(self) -> None:
        e = self.strip_lengths() / self.strip_rest - 1.0
        if self._nonlin is not None:
            dR = self._nonlin.response(e, self._G, self._sensor_dt)
        else:
            dR = self._G * e
        self._dR = dR
        self.resistance = self._R0 * (1.0 + dR)
        self._sensor_dt = 0.0

    def voltages(self, noise: bool = False) -> np.ndarray:
        """Divider voltages (V) of the 12 strips, after the last solve or step."""
        V = divider_voltage(self.resistance)
        if noise and self.sensors.noise_V > 0:
            V = V + self.rng.normal(0.0, self.sensors.noise_V, V.shape)
        return V

    # ---------------------------------------------------------- kinematics
    def frame_poses(self) -> np.ndarray:
        """Noise-free homogeneous poses (n_segments, 4, 4) of {S_i} in {S_0} (m)."""
        pos, rot = self.tip_poses()
        T = np.zeros((len(pos), 4, 4))
        T[:, :3, :3] = rot
        T[:, :3, 3] = pos
        T[:, 3, 3] = 1.0
        return T

    def configuration(self) -> np.ndarray:
        """q_i = (Delta_x, Delta_y, delta_L) (m), (n_segments, 3), by Algorithm 1 on {S_i}."""
        return configuration_from_poses(self.frame_poses(), self.robot.L0, self.robot.d)


__all__ = ["TrunkSimulator"]
