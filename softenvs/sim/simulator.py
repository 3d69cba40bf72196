"""The simulator backend: a nominal MuJoCo model plus a chain of effects, stepped in time.

Time semantics (shared by the envs and log replay): ``command(u)`` sends pressures at the current
time t; they reach the chambers at t + delay. ``measure()`` returns the sensors at t: with no
delay a command is seen by a measurement taken at the same instant (its instantaneous elastic
part; creep adds the rest over time). ``advance(dt)`` lets time pass with the commands held,
splitting at the instants where delayed commands arrive so that creep is integrated exactly.

Signal path: commanded p -> on_command (regulator: quantization) -> delay -> on_apply (hysteresis)
-> creep (LTI) -> chamber actuators of the MJCF (asymmetry and crosstalk live in its tendons) ->
static or dynamic solve (stiffening and drift edit the joint stiffness per solve) -> sensors ->
measurement frame (mounting of the base EM sensor) and noise.
"""

from __future__ import annotations

import mujoco
import numpy as np

from ..effects import Effect
from ..effects.base import sort_by_stage
from .measurement import Measurement
from .statics import StaticSolver


class Simulator:
    """One robot (a RobotSpec with build_spec/ModelOptions) with effects and a measurement model."""

    def __init__(self, robot, effects: list[Effect] = (), measurement: Measurement | None = None,
                 builder=None):
        from ..robots.pneumatic import spec as pspec  # default builder: the flagship's

        self.robot = robot
        self.measurement = measurement or Measurement()
        names = [e.name for e in effects]
        if len(set(names)) != len(names):
            raise ValueError(f"effect listed twice: {names}")
        # signal-path order (Effect.stage_of), whatever order the user lists them in
        self.effects = sort_by_stage(effects)
        self._builder = builder or pspec
        opts = self._builder.ModelOptions.nominal(robot)
        for e in self.effects:
            if e.implements("edit_model"):
                e.edit_model(opts, robot)
        self.opts = opts
        self.model = self._builder.build_model(robot, opts)
        self.data = mujoco.MjData(self.model)
        self.solver = StaticSolver(self.model, self.data)
        self.nu = self.model.nu
        jseg = np.array([int(self.model.joint(i).name.split("_")[0][3:]) - 1
                         if self.model.joint(i).name.startswith("seg") else 0
                         for i in range(self.model.njnt)])
        self.base = {"stiffness": self.model.jnt_stiffness.copy(), "joint_segment": jseg}
        self._on_command = [e for e in self.effects if e.implements("on_command")]
        self._on_apply = [e for e in self.effects if e.implements("on_apply")]
        self._lti = [e for e in self.effects if e.implements("advance")]
        self._plant = [e for e in self.effects if e.implements("update_model")]
        self._delay = sum(e.delay_s() for e in self.effects if e.implements("delay_s"))
        self.tip_sites = np.array([self.model.site(n).id for n in robot.tip_sensor_names()])
        self._base_site = self.model.site("base_sensor").id
        self._R = self.measurement.rotation()
        self._t0 = np.asarray(self.measurement.translation_m, float)
        self._stateful = [e for e in self.effects if type(e).state is not Effect.state]
        self._fixed_base = None  # (M, c, Rt): the base sensor's frame when it cannot move
        m = self.model
        if m.body_weldid[m.site_bodyid[self._base_site]] == 0:  # welded to the world
            d0 = mujoco.MjData(m)
            mujoco.mj_kinematics(m, d0)
            Rb = d0.site_xmat[self._base_site].reshape(3, 3).copy()
            M = Rb @ self._R.T  # p -> (p - pb) @ Rb @ R^T + t0, rotations R Rb^T X
            self._fixed_base = (M, self._t0 - d0.site_xpos[self._base_site] @ M,
                                self._R @ Rb.T)
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self, rng: np.random.Generator | None = None) -> None:
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.t = 0.0
        self._queue: list[tuple[float, np.ndarray]] = []
        self.commanded = np.zeros(self.nu)
        self.pressure = np.zeros(self.nu)  # reaching the chambers (after regulator and delay)
        self.applied = np.zeros(self.nu)  # after rate-independent effects
        for e in self.effects:
            e.reset(self.rng)
        mujoco.mj_resetData(self.model, self.data)
        self._last_key = None
        self.q = np.zeros(self.model.nq)
        self._set_pressure(np.zeros(self.nu))

    def _set_pressure(self, p: np.ndarray) -> None:
        self.pressure = p
        v = p
        for e in self._on_apply:
            v = e.on_apply(v)
        self.applied = v
        self._eff = None  # effective() changes with the applied pressures and with time

    def command(self, u) -> None:
        """Send commanded pressures (bar) at the current time."""
        u = np.asarray(u, float)
        for e in self._on_command:
            u = e.on_command(u, self.t)
        self.commanded = u
        if self._delay <= 0:
            self._set_pressure(u)
        else:
            self._queue.append((self.t + self._delay, u))

    def advance(self, dt: float) -> None:
        """Let dt seconds pass with the commands held (effects evolve exactly)."""
        t_end = self.t + dt
        while self._queue and self._queue[0][0] <= t_end + 1e-9:
            ta, u = self._queue.pop(0)
            self._lti_advance(max(ta - self.t, 0.0))
            self.t = max(ta, self.t)
            self._set_pressure(u)
        self._lti_advance(t_end - self.t)
        self.t = t_end

    def _lti_advance(self, dt: float) -> None:
        if dt > 0:
            for e in self._lti:
                e.advance(self.applied, dt)
            self._eff = None

    def effective(self) -> np.ndarray:
        """Generalised chamber pressures (bar) the actuators see now (computed once per change
        of the applied pressures or of time: the solve and ``info`` ask for it at one instant;
        do not edit the returned array)."""
        v = self._eff
        if v is None:
            v = self.applied
            for e in self._lti:
                v = e.output(v)
            self._eff = v
        return v

    def _update_plant(self) -> None:
        if self._plant:
            self.model.jnt_stiffness[:] = self.base["stiffness"]
            for e in self._plant:
                e.update_model(self.model, self.pressure, self.t, self.base)

    # ---------------------------------------------------------------- solving
    def solve_static(self, q0: np.ndarray | None = None) -> bool:
        """Static equilibrium for the effective pressures now (quasi-static plant), warm-started
        at ``q0`` (default: the last equilibrium). False when skipped: neither the effective
        pressures nor the stiffness changed since the last solve (holds without creep or
        drift), which leaves data exactly as that solve did."""
        ctrl = self.effective()
        self._update_plant()
        key = (ctrl.tobytes(), self.model.jnt_stiffness.tobytes())
        if key == self._last_key:
            return False
        self.data.ctrl[:] = ctrl
        self.q = self.solver.solve(self.q if q0 is None else q0)
        self._last_key = key
        return True

    def step_dynamic(self, u, period: float) -> None:
        """Hold command u for ``period`` seconds of time-stepped dynamics."""
        self.command(u)
        h = self.model.opt.timestep
        n = max(1, int(round(period / h)))
        for _ in range(n):
            self.data.ctrl[:] = self.effective()
            self._update_plant()
            mujoco.mj_step(self.model, self.data)
            self.advance(h)
        self.q = self.data.qpos.copy()
        self._last_key = None

    # ------------------------------------------------------------ measurement
    def tip_poses(self) -> tuple[np.ndarray, np.ndarray]:
        """Noise-free tip positions (n_tips, 3) m and rotation matrices (n_tips, 3, 3) in the
        base sensor frame (mounting applied), from the current data."""
        d = self.data
        if self._fixed_base is not None:  # the same map, its constant part taken once
            M, c, Rt = self._fixed_base
            return (d.site_xpos[self.tip_sites] @ M + c,
                    Rt @ d.site_xmat[self.tip_sites].reshape(-1, 3, 3))
        Rb = d.site_xmat[self._base_site].reshape(3, 3)
        pb = d.site_xpos[self._base_site]
        p_r = (d.site_xpos[self.tip_sites] - pb) @ Rb  # rows: Rb.T @ (p - pb)
        R_r = Rb.T @ d.site_xmat[self.tip_sites].reshape(-1, 3, 3)
        return p_r @ self._R.T + self._t0, self._R @ R_r

    def tip_positions(self) -> np.ndarray:
        """Noise-free tip positions (n_tips, 3) m in the base sensor frame (mounting applied)."""
        d = self.data
        p_r = (d.site_xpos[self.tip_sites] - d.site_xpos[self._base_site]) \
            @ d.site_xmat[self._base_site].reshape(3, 3)
        return p_r @ self._R.T + self._t0

    def measure(self, noise: bool = True) -> np.ndarray:
        """Measured tip positions (n_tips, 3) in m, base sensor frame, after a static solve."""
        self.solve_static()
        pos = self.tip_positions()
        if noise and self.measurement.noise_m > 0:
            pos = pos + self.rng.normal(0.0, self.measurement.noise_m, pos.shape)
        return pos

    def effect_states(self) -> dict:
        out = {}
        for e in self._stateful:  # effects with a state() of their own, in signal-path order
            s = e.state()
            if s:
                out[e.name] = s
        return out


__all__ = ["Simulator", "Measurement"]
