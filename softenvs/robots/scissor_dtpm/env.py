"""Gymnasium environment of the 2-DOF deployable scissor manipulator (seed 002)."""

from __future__ import annotations


import numpy as np
from gymnasium import spaces

from ...envs.base import REACH_MARGIN, SoftRobotEnv, parse_effects
from . import kinematics as K
from . import spec as dspec
from .sim import LOAD_RANGE_KG, ScissorSim, default_measurement
from ...registration import adapter_class

ENV_ID = "ScissorDTPM-v0"


class ScissorDTPMEnv(SoftRobotEnv):
    """Reach a target with the moving platform of the scissor DTPM (seed 002), ``ScissorDTPM-v0``.

    Two scissor limbs (l0 = 114 mm, l1 = 182 mm, n = 14, m = 5) stand up from the fixed platform;
    two servos at A1, A2 set the angles theta1, theta2 of the first links; the moving platform
    translates in the vertical XY plane (gravity along -Y) and carries a gravity sensor.

    **Action** (Box, float32): servo PWM commands in microseconds, ``[1100, 1700]``; eq. (8):
    theta = (1750 - pwm) / 10 deg, so 1100 us is 65 deg (deployed) and 1700 us is 5 deg (folded).

    | index | servo | unit |
    |---|---|---|
    | 0 | theta1 at A1 (link angle from -X) | us |
    | 1 | theta2 at A2 (link angle from +X) | us |

    Out-of-range actions are clipped with a warning (``invalid_action="raise"`` raises);
    NaN/inf or a wrong shape raises ``ValueError``: an observation is never NaN.

    **Observation** (Box, float64), frame {B} (origin A1, X along A1A2, Y up):

    | index | quantity | unit | bounds |
    |---|---|---|---|
    | 0-1 | platform midpoint (X, Y), motion capture | m | X l1/2 +- b, Y +- b |
    | 2-3 | servo encoder angles theta1, theta2 | rad | [-pi, pi] (encoder range) |
    | 4 | gravity sensor: load on the platform | kg | [0, 0.35] (sensor range) |
    | 5-6 | target (X, Y) of the platform midpoint | m | as 0-1 |

    b = ``REACH_MARGIN`` (1.5) x ``reach_m()`` = n l0 (1.596 m, the stretched limb of eq. 2).

    **Reward**: minus the platform's distance to the target (m); ``info["reward_distance"]``.
    **Episode end**: never terminates; ``TimeLimit`` truncates after 50 steps.
    ``info["is_success"]``: distance < ``success_tolerance`` (default 5 mm).

    **Learning** (SoftRobotEnv): ``action_space="normalized"`` exposes Box(-1, 1) mapped affinely
    onto the action bounds above (the rig's limits on hardware; ``invalid_action`` then acts in
    normalized units); ``observation="goal"`` returns a Dict: ``observation`` (the vector above
    without the target), ``achieved_goal`` (the platform midpoint (X, Y) the reward uses, m),
    ``desired_goal`` (the target), with a batched ``compute_reward`` equal to the step reward (for
    HER).

    **Arguments**: ``step_mode`` "quasistatic" (default: the command is applied, ``settle_time``
    = 2 s pass, the servo-held static equilibrium under gravity and load is returned, by a
    Newton solve of the closed-loop mechanism) or "dynamic" (``control_period`` = 0.05 s of
    0.5 ms implicit MuJoCo steps, servo set points slewing at 5 rad/s; ``compliance``'s flex
    hinges are damped there, RobotSpec.flex_damping / flex_armature);
    ``effects``: None | "all" | [names] | {name: {param: value}}
    among ``clearance``, ``compliance``, ``payload``, ``quantization`` (shared/EFFECTS.md);
    ``model``: a model file of this env written by ``softenvs calibrate`` (softenvs-model/1,
    softenvs.loop.model): the fitted nominal parameters and effects, with ``effects`` on top (a
    mapping overrides by name, names are added); not with ``robot`` or the hardware backend;
    its servo horn offsets and motion-capture origin then shift the servo targets, encoders and
    platform position (``loop.OffsetScissorSim``); ``robot``: a ``spec.RobotSpec``; ``noise``: motion-capture (0.1 mm) and load-sensor (0.5 g)
    noise on observations; ``render_mode``: "rgb_array"; ``invalid_action``: "clip" | "raise".
    ``backend``: "sim" (default) or "hardware" with ``rig=FILE`` (a hw_bridge rig YAML: the same
    spaces and info on the real devices; ``effects`` then must be None).

    **Info**: ``reward_distance``, ``is_success``, ``commanded_pwm`` (us),
    ``servo_target_rad`` (after the encoder grid), ``link_angle_rad`` (after the play),
    ``platform_true_m`` (noise-free), ``analytic_platform_m`` (eq. (1)-(3) at the commanded
    angles), ``load_kg`` (noise-free reading), ``effect_states``, ``time_s``.

    **Version history**: v0, first release.
    """

    action_unit = "us"
    env_id = ENV_ID

    def __init__(self, step_mode: str = "quasistatic", effects=None, settle_time: float = 2.0,
                 control_period: float = 0.05, robot: dspec.RobotSpec | None = None,
                 noise: bool = True, success_tolerance: float = 5e-3,
                 render_mode: str | None = None, invalid_action: str = "clip",
                 backend: str = "sim", rig=None, model: str | None = None,
                 action_space: str = "native", observation: str = "flat"):
        from ...validate import check_env_args

        ok = check_env_args(ENV_ID, settle_time=settle_time,
                            control_period=control_period, noise=noise,
                            success_tolerance=success_tolerance, robot=robot,
                            robot_type=dspec.RobotSpec)
        settle_time, control_period = ok["settle_time"], ok["control_period"]
        self.check_backend_args(backend, rig, effects, model, robot)
        robot = robot if robot is not None else dspec.RobotSpec()
        if model is not None:  # the fitted offsets and the file's effects
            from ...loop.model import env_setup

            robot, make = env_setup(model, adapter_class(ENV_ID)(robot), effects)
        else:
            effs = parse_effects(effects, robot)
            make = lambda: ScissorSim(robot, effs, default_measurement())  # noqa: E731
        super().__init__(robot, make, step_mode, settle_time, control_period, render_mode,
                         invalid_action=invalid_action, action_space=action_space,
                         observation=observation, backend=backend, rig=rig, noise=noise,
                         success_tolerance=success_tolerance)
        self.action_space = spaces.Box(float(K.PWM_MIN), float(K.PWM_MAX), (2,), np.float32)
        b = REACH_MARGIN * self.reach_m()  # around A1; the midpoint sits l1/2 along X
        c = robot.l1 / 2
        lo = np.array([c - b, -b, -np.pi, -np.pi, LOAD_RANGE_KG[0], c - b, -b])
        hi = np.array([c + b, b, np.pi, np.pi, LOAD_RANGE_KG[1], c + b, b])
        self.observation_space = spaces.Box(lo, hi, dtype=np.float64)
        self.goal = np.zeros(2)
        self._pos = np.zeros(2)

    goal_dim = 2  # the target (X, Y)

    def reach_m(self) -> float:
        """Reach of the platform joints from A1/A2 (m): n l0, the fully stretched limb (eq. 2);
        the midpoint lies within it around (l1/2, 0)."""
        return float(K.N_SEGMENTS * self.robot.l0)

    def _achieved_goal(self) -> np.ndarray:
        return self._pos

    def _sample_goal(self) -> np.ndarray:
        """A reachable target: the analytic platform midpoint for random PWM commands."""
        pwm = self.np_random.uniform(K.PWM_MIN, K.PWM_MAX, 2)
        return K.forward_kinematics(*K.pwm_to_angle(pwm), point="center")

    def _reset_model(self) -> None:
        """A new goal; the backend's reset already solved the home pose."""
        self.goal = self._sample_goal()

    def _get_obs(self) -> np.ndarray:
        pos, enc, load = self.sim.observe(noise=self.noise)
        self._pos = pos
        return np.concatenate([pos, enc, [load], self.goal]).astype(np.float64)

    def _reward(self):
        dist = float(np.linalg.norm(self._pos - self.goal))
        return -dist, {"reward_distance": -dist, "is_success": dist < self.success_tolerance}

    def _info(self) -> dict:
        s = self.sim
        return {"commanded_pwm": s.commanded.copy(), "servo_target_rad": s.target.copy(),
                "link_angle_rad": s.link_angles(), "platform_true_m": s.platform_position(),
                "analytic_platform_m": K.forward_kinematics(*K.pwm_to_angle(s.commanded),
                                                            point="center"),
                "load_kg": s.load_reading(), "effect_states": s.effect_states(),
                "time_s": s.t}
