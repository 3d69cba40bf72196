"""The PAUL simulator backend: valves -> bladder pressures -> MuJoCo body -> cords -> voltages.

It is a softenvs.envs.base.Backend, with PAUL's command being valve times instead of pressures:

- ``command(u)``: u (3,) signed valve times (ms): > 0 opens bladder i's inlet valve for u_i ms,
  < 0 its exhaust valve for |u_i| ms (the protocol's full deflation is -1000 ms). The valves open
  at the current time; in the quasi-static path the air that flows while they are open is
  integrated exactly by the valve model (pneumatics.ValveBank), so a command's pressures are
  known at once and held (no leak) until the next command.
- ``advance(dt)``, ``solve_static()``: time passes (the valves close after their times), then the
  static equilibrium of the body under the bladder pressures and gravity (softenvs.sim.statics).
- ``step_dynamic(u, period)``: valves timed as above, pressures integrated along the valve model
  at every physics step (a valve still open at the end of the period is closed: the next command
  re-times it), time-stepped MuJoCo physics.
- ``effective()``: bladder gauge pressures (bar); ``commanded``: the last valve times (ms).
- ``read_sensors(noise)``: the three cord voltages (V); ``tip_poses()``: the tracked tip in the
  base frame (m).

Sensor path: cord length (spatial tendon, m) -> strain of the cord against its free length ->
crosstalk (``sensor_strain``) -> resistance drop (nominal ``gauge * strain``, or the
``sensor_response`` of sensor_nonlinearity) -> R -> divider (24 V, 10 kOhm) -> INA voltage +
noise. Hysteresis state is updated on every read: once per step in quasi-static mode, every
physics step in dynamic mode.
"""

from __future__ import annotations

import mujoco
import numpy as np

from ...effects import Effect
from ...sim.measurement import Measurement
from ...sim.statics import StaticSolver
from . import spec as pspec
from .effects import SENSOR_HOOKS
from .pneumatics import BAR, ValveBank


class PaulSimulator:
    """One PAUL segment with its effects."""

    def __init__(self, robot: pspec.RobotSpec, effects: list[Effect] = ()):
        names = [e.name for e in effects]
        if len(set(names)) != len(names):
            raise ValueError(f"effect listed twice: {names}")
        self.robot = robot
        self.effects = list(effects)
        self.load = None  # recorded load (extra segments) of the current rows; None: unknown
        self._build()
        self.nu = self.model.nu
        self.valves = ValveBank(robot.pneumatics)
        # camera tracking of the tip, given in the base frame: only its noise (m, per axis)
        self.measurement = Measurement(noise_m=float(robot.camera_noise_m))
        self._strain_fx = [e for e in self.effects if hasattr(e, SENSOR_HOOKS[0])]
        self._response_fx = [e for e in self.effects if hasattr(e, SENSOR_HOOKS[1])]
        if len(self._response_fx) > 1:
            raise ValueError("only one effect may define the cords' resistance response")
        # free cord length: the rest length on the undeformed body, less the prestrain
        mujoco.mj_fwdPosition(self.model, self.data)
        self.cord_free_m = self.data.ten_length[self._sensors] / (1.0 + robot.sensors.prestrain)
        self.reset()

    def _build(self) -> None:
        """Compile the body with the effects' edits (and the recorded load, for payload)."""
        opts = pspec.ModelOptions.nominal(self.robot)
        opts.logged_segments = self.load
        for e in self.effects:
            if e.implements("edit_model"):
                e.edit_model(opts, self.robot)
        self.opts = opts
        self.model = pspec.build_model(self.robot, opts)
        self.data = mujoco.MjData(self.model)
        self.solver = StaticSolver(self.model, self.data)
        self._tip = self.model.site("tip").id
        self._base = self.model.site("base_frame").id
        self._sensors = np.array([self.model.tendon(f"sensor{i + 1}").id for i in range(3)])

    def set_load(self, segments) -> None:
        """The experimental load of the next rows: ``segments`` extra non-actuated segments hung
        below the connector (0, 1 or 2; seed 001's load tests). Only an effect that acts on the
        recorded load (``payload``) rebuilds the body with it; the nominal model ignores it. The
        bladders keep their air, time and effect states go on, the body re-settles statically."""
        n = float(segments)
        if n not in (0.0, 1.0, 2.0):
            raise ValueError(f"load must be 0, 1 or 2 extra segments, got {segments!r}")
        n = int(n)
        if n == self.load:
            return
        self.load = n
        if not any(type(e).load_param is not None for e in self.effects):
            return
        self._build()
        self.q = np.zeros(self.model.nq)
        self._last_key = None
        self.solve_static()
        self._update_sensors()

    # ------------------------------------------------------------------ state
    def reset(self, rng: np.random.Generator | None = None) -> None:
        """Rest: bladders vented, body at its gravity equilibrium, time 0."""
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.t = 0.0
        self.commanded = np.zeros(self.nu)
        self.p_pa = np.zeros(self.nu)
        for e in self.effects:
            e.reset(self.rng)
        mujoco.mj_resetData(self.model, self.data)
        self.q = np.zeros(self.model.nq)
        self._last_key = None
        self.solve_static()
        self._update_sensors()

    def _valve_seconds(self, u) -> np.ndarray:
        u = np.asarray(u, float)
        if u.shape != (self.nu,) or not np.all(np.isfinite(u)):
            raise ValueError(f"valve times must be {self.nu} finite values (ms), got {u}")
        t_max = self.robot.t_max_ms
        if np.any(np.abs(u) > t_max + 1e-9):
            raise ValueError(f"valve times {u} ms outside [-{t_max}, {t_max}] ms")
        return u / 1e3

    def command(self, u) -> None:
        """Open the valves for the signed times u (ms) now; the pressures follow at once."""
        sec = self._valve_seconds(u)
        self.commanded = np.asarray(u, float).copy()
        self.p_pa = self.valves.open_for(self.p_pa, sec)

    def advance(self, dt: float) -> None:
        """Let dt seconds pass (bladders hold their air; nothing else evolves)."""
        self.t += float(dt)

    def effective(self) -> np.ndarray:
        """Bladder gauge pressures (bar) acting on the body now."""
        return self.p_pa / BAR

    # ---------------------------------------------------------------- solving
    def solve_static(self) -> None:
        """Static equilibrium under the bladder pressures and gravity (skipped if unchanged)."""
        ctrl = self.effective()
        key = ctrl.tobytes()
        if key == self._last_key:
            return
        if np.any(self.data.qvel):  # after dynamic steps: statics at zero velocity
            self.data.qvel[:] = 0.0
            mujoco.mj_forward(self.model, self.data)
        self.data.ctrl[:] = ctrl
        self.q = self.solver.solve(self.q)
        mujoco.mj_fwdPosition(self.model, self.data)  # tendon (cord) lengths of q
        self._last_key = key

    def settle(self, dt: float) -> None:
        """Quasi-static step after a command: dt passes, then the equilibrium and a sensor read."""
        self.advance(dt)
        self.solve_static()
        self._update_sensors()

    def step_dynamic(self, u, period: float) -> None:
        """Time the valves by u (ms) and run ``period`` seconds of physics."""
        sec = self._valve_seconds(u)
        self.commanded = np.asarray(u, float).copy()
        m, d = self.model, self.data
        h = m.opt.timestep
        n = max(1, int(round(period / h)))
        open_until = np.abs(sec)
        sign = np.sign(sec)
        for k in range(n):
            t0 = k * h
            dt_open = np.clip(open_until - t0, 0.0, h)  # valve-open time within this step
            if np.any(dt_open > 0):
                self.p_pa = self.valves.open_for(self.p_pa, sign * dt_open)
            d.ctrl[:] = self.p_pa / BAR
            mujoco.mj_step(m, d)
            self._update_sensors()
        self.t += n * h
        self.q = d.qpos.copy()
        self._last_key = None

    # ------------------------------------------------------------ measurement
    def tip_poses(self) -> tuple[np.ndarray, np.ndarray]:
        """Noise-free tip position (1, 3) m and rotation (1, 3, 3) in the base frame."""
        d = self.data
        Rb = d.site_xmat[self._base].reshape(3, 3)
        p = (d.site_xpos[self._tip] - d.site_xpos[self._base]) @ Rb
        R = Rb.T @ d.site_xmat[self._tip].reshape(3, 3)
        return p[None, :], R[None, :, :]

    def cord_strain(self) -> np.ndarray:
        """Strain of the three cords (1) against their free length, crosstalk included."""
        e = self.data.ten_length[self._sensors] / self.cord_free_m - 1.0
        for fx in self._strain_fx:
            e = fx.sensor_strain(e, self.effective())
        return e

    def _update_sensors(self) -> None:
        e = self.cord_strain()
        if self._response_fx:
            x = self._response_fx[0].sensor_response(e)
        else:
            x = self.robot.sensors.gauge * e
        s = self.robot.sensors
        # the cord's resistance cannot fall below 1 % of its free value (never reached in the
        # workspace: x < 0.7 at the largest command)
        R = s.r_free * (1.0 - np.minimum(x, 0.99))
        self._volts = s.supply_v * R / (R + s.r_series)

    def read_sensors(self, noise: bool = True) -> np.ndarray:
        """Cord voltages (V) read by the INA, clipped to the 0..supply range it can read."""
        v = self._volts
        if noise and self.robot.sensors.noise_v > 0:
            v = v + self.rng.normal(0.0, self.robot.sensors.noise_v, 3)
        return np.clip(v, 0.0, self.robot.sensors.supply_v)

    def inflation_state_ms(self) -> np.ndarray:
        """Each bladder's pressure as the inlet time from empty that gives it (ms)."""
        return self.valves.equivalent_inflation_ms(self.p_pa)

    def effect_states(self) -> dict:
        return {e.name: e.state() for e in self.effects if e.state()}


__all__ = ["PaulSimulator", "Measurement"]
