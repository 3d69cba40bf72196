"""Simulator backend of the scissor DTPM: the MJCF of spec.py, its effects, the static solver.

Signal path: PWM command (us) -> eq. (8) servo target angle (rad) -> ``quantization`` (target on
the encoder's count grid) -> servo position loops -> mechanism (``compliance``: flexible links,
``clearance``: play between horn and link, ``payload``: mass on the gravity sensor) -> static
equilibrium (quasi-static) or time-stepped physics (dynamic) -> measurement: platform midpoint
(motion capture, m, frame {B}), encoder angles (rad, ``quantization`` floors them to the count),
load on the gravity sensor (kg, saturating at 0.35 kg), with optional noise.

It is a softenvs.envs.base.Backend with servo commands in PWM instead of bar: ``reset(rng)``,
``command(pwm)``, ``advance(dt)``, ``solve_static()``, ``step_dynamic(pwm, T)``, ``tip_poses()``
(the platform midpoint), ``effect_states()``, ``t``; and ``platform_position()``,
``encoder_angles()``, ``load_reading()``, ``observe(noise)``.
"""

from __future__ import annotations

import mujoco
import numpy as np

from ...effects.base import sort_by_stage
from ...sim.measurement import Measurement
from . import kinematics as K
from . import spec as dspec
from .statics import StaticSolver

LOAD_RANGE_KG = (0.0, 0.35)  # AR-DN332 gravity sensor range, seed 002


#: motion-capture position noise per axis (m) and gravity-sensor noise (kg) of seed 002's rig
NOISE_M = 1.0e-4
LOAD_NOISE_KG = 0.5e-3


def default_measurement() -> Measurement:
    """The DTPM's measurement model (softenvs.sim.measurement.Measurement): platform tracked in
    frame {B} itself, motion-capture noise ``NOISE_M`` and load-sensor noise ``LOAD_NOISE_KG``."""
    return Measurement(noise_m=NOISE_M, load_noise_kg=LOAD_NOISE_KG)


class ScissorSim:
    """One DTPM with effects: quasi-static (Newton) or dynamic (MuJoCo time-stepping)."""

    def __init__(self, robot: dspec.RobotSpec, effects=(), measurement: Measurement | None = None):
        names = [e.name for e in effects]
        if len(set(names)) != len(names):
            raise ValueError(f"effect listed twice: {names}")
        self.robot = robot
        self.measurement = measurement or default_measurement()
        self.effects = sort_by_stage(effects)  # signal-path order (Effect.stage_of)
        opts = dspec.ModelOptions.nominal(robot)
        for e in self.effects:
            e.edit_model(opts, robot)
        self.opts = opts
        self.model = dspec.build_model(robot, opts)
        self.data = mujoco.MjData(self.model)
        self.solver = StaticSolver(self.model, self.data)
        self.nu = 2
        m = self.model
        self._servo_dof = np.array([m.jnt_dofadr[m.joint(f"servo{i}").id] for i in (1, 2)])
        self._play_dof = (np.array([m.jnt_dofadr[m.joint(f"play{i}").id] for i in (1, 2)])
                          if opts.play_rad else None)
        self._site = m.site("platform_center").id
        self._load_sensor = m.sensor("load_force").adr[0]
        # effects by what they implement (effects/__init__.py), never by name
        self._on_command = [e for e in self.effects if e.implements("on_command")]
        self._encoders = [e for e in self.effects if callable(getattr(e, "encoder", None))]
        self._play = next((e for e in self.effects if all(
            callable(getattr(e, m, None)) for m in ("candidate", "slip", "commit"))), None)
        # dspec.rigid_qpos as a map: its hinge angles are affine in the servo turns (read once
        # from it), its two platform slides follow the analytic midpoint
        ref = np.array(self.robot.theta_ref, float)
        self._rq0 = dspec.rigid_qpos(m, self.robot, ref)
        self._rqA = np.stack([dspec.rigid_qpos(m, self.robot, ref + e) - self._rq0
                              for e in np.eye(2)], axis=1)
        self._slides = [(m.jnt_qposadr[j], 0 if m.joint(j).name.endswith("_x") else 1)
                        for j in range(m.njnt) if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE]
        for adr, _ in self._slides:
            self._rqA[adr] = 0.0
        r = self.robot
        self._fk_ref = K.forward_kinematics(*ref, "center", l0=r.l0, l1=r.l1, n=r.n)
        self.reset()

    def _rigid_qpos(self, theta) -> np.ndarray:
        """dspec.rigid_qpos(model, robot, theta), without its per-call name lookups."""
        theta = np.asarray(theta, float)
        q = self._rq0 + self._rqA @ (theta - np.array(self.robot.theta_ref))
        r = self.robot
        dc = K.forward_kinematics(theta[0], theta[1], "center", l0=r.l0, l1=r.l1, n=r.n) \
            - self._fk_ref
        for adr, k in self._slides:
            q[adr] = self._rq0[adr] + dc[k]
        return q

    # ------------------------------------------------------------------ state
    def reset(self, rng: np.random.Generator | None = None, pwm=None) -> None:
        """Back to the home pose (theta_ref, or ``pwm``) at rest, time 0."""
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.t = 0.0
        for e in self.effects:
            e.reset(self.rng)
        mujoco.mj_resetData(self.model, self.data)
        self.solver.reset()
        self.q = self.model.qpos0.copy()
        self._q_theta = np.array(self.robot.theta_ref, float)  # targets self.q belongs to
        self._key = None
        home = K.angle_to_pwm(np.array(self.robot.theta_ref)) if pwm is None else pwm
        self.command(home)
        self.solve_static()

    def command(self, pwm) -> None:
        """Send servo commands (PWM, us) now: targets by eq. (8), then the encoder grid."""
        pwm = np.asarray(pwm, float).reshape(-1)
        if pwm.shape != (2,) or not np.all(np.isfinite(pwm)):
            raise ValueError(f"command must be two finite PWM values (us), got {pwm}")
        self.commanded = pwm.copy()
        target = K.pwm_to_angle(pwm)
        for e in self._on_command:  # e.g. quantization: the target on the encoder's count grid
            target = e.on_command(target, self.t)
        self.target = target

    def advance(self, dt: float) -> None:
        """Let dt seconds pass with the commands held (no effect here evolves in time)."""
        self.t += float(dt)

    def effective(self) -> np.ndarray:
        """Servo target angles (rad) after the encoder grid."""
        return self.target

    # ---------------------------------------------------------------- solving
    def solve_static(self) -> None:
        """Servo-held equilibrium under gravity and load for the current targets."""
        key = self.target.tobytes()
        if key == self._key:
            return
        # predictor: the rigid mechanism at the new targets. Carrying the last deformation over
        # to a distant configuration can start Newton next to a buckled equilibrium; from the
        # rigid pose it finds the loaded one that grows continuously from it.
        self.q = self._rigid_qpos(self.target)
        self._q_theta = self.target.copy()
        clr = self._play
        if clr is None:
            self.q, _ = self.solver.solve(self.q, self.target)
        else:
            delta = clr.candidate(self.target)
            for _ in range(3):  # stick, then let joints whose load beats friction slip
                fixed = dict(zip(self._play_dof.tolist(), delta.tolist()))
                q, hold = self.solver.solve(self.q, self.target, fixed)
                new = clr.slip(delta, hold)
                if np.array_equal(new, delta):
                    break
                delta = new
            self.q = q
            clr.commit(self.target, delta)
        self.data.qpos[:] = self.q
        self.data.qvel[:] = 0.0
        self.data.ctrl[:] = self.target
        mujoco.mj_kinematics(self.model, self.data)
        self._static = True
        self._key = key

    def step_dynamic(self, pwm, period: float) -> None:
        """Hold command pwm for ``period`` seconds of time-stepped dynamics."""
        self.command(pwm)
        m, d = self.model, self.data
        if self._static:  # continue from the equilibrium at rest
            d.qpos[:] = self.q
            d.qvel[:] = 0.0
            self._static = False
        n = max(1, int(round(period / m.opt.timestep)))
        dmax = self.robot.servo_speed * m.opt.timestep
        for _ in range(n):  # the servo's set point slews toward the target at its rated speed
            d.ctrl[:] += np.clip(self.target - d.ctrl, -dmax, dmax)
            mujoco.mj_step(m, d)
        self.t += n * m.opt.timestep
        mujoco.mj_forward(m, d)
        self.q = d.qpos.copy()
        self._q_theta = self.link_angles()
        clr = self._play
        if clr is not None:
            clr.commit(self.target, self.q[self._play_dof])
        self._key = None

    # ------------------------------------------------------------ measurement
    def platform_position(self) -> np.ndarray:
        """Noise-free platform midpoint (X, Y) in m, frame {B} (origin A1, Y up)."""
        p = self.data.site_xpos[self._site]
        return np.array([p[0], p[2]])

    def tip_poses(self) -> tuple[np.ndarray, np.ndarray]:
        """Backend protocol: the platform midpoint as the one tracked point, noise-free: pos
        (1, 3) = (X, Y, 0) m in frame {B} (Z normal to the mechanism's plane), rot (1, 3, 3) the
        identity (the platform only translates)."""
        return np.r_[self.platform_position(), 0.0][None], np.eye(3)[None]

    def servo_angles(self) -> np.ndarray:
        """True servo shaft (horn) angles theta1, theta2 (rad)."""
        return self.data.qpos[self._servo_dof].copy()

    def link_angles(self) -> np.ndarray:
        """Angles (rad) of the two driven links (shaft plus play)."""
        a = self.servo_angles()
        if self._play_dof is not None:
            a = a + self.data.qpos[self._play_dof]
        return a

    def encoder_angles(self) -> np.ndarray:
        """What the servos' encoders report (rad)."""
        return self._encode(self.servo_angles())

    def _encode(self, a: np.ndarray) -> np.ndarray:
        """Encoder reading (rad) of shaft angles ``a`` (rad): each ``encoder`` effect in turn."""
        for e in self._encoders:
            a = e.encoder(a)
        return a

    def load_reading(self) -> float:
        """Gravity sensor: the force the platform exerts on the load, as a mass (kg), clipped
        to the sensor's 0-0.35 kg. At rest that is the payload; in dynamic mode it includes the
        load's acceleration (MuJoCo force sensor)."""
        if self.opts.payload_mass <= 0:
            return 0.0
        if self._static:
            val = self.opts.payload_mass
        else:
            f = self.data.sensordata[self._load_sensor:self._load_sensor + 3]
            # site frame = base frame {B}: the support force along +Y (up)
            val = abs(float(f[1])) / self.robot.gravity
        return float(np.clip(val, *LOAD_RANGE_KG))

    def measure(self, noise: bool = True):
        """(platform (X, Y) m, encoder angles rad, load kg) after a static solve."""
        self.solve_static()
        return self.observe(noise)

    def observe(self, noise: bool = True):
        pos = self.platform_position()
        load = self.load_reading()
        if noise and self.measurement.noise_m > 0:
            pos = pos + self.rng.normal(0.0, self.measurement.noise_m, 2)
        if noise and self.measurement.load_noise_kg > 0 and self.opts.payload_mass > 0:
            load = float(np.clip(load + self.rng.normal(0.0, self.measurement.load_noise_kg),
                                 *LOAD_RANGE_KG))
        return pos, self.encoder_angles(), load

    def effect_states(self) -> dict:
        return {e.name: e.state() for e in self.effects if e.state()}


__all__ = ["ScissorSim", "Measurement", "default_measurement", "LOAD_RANGE_KG"]
