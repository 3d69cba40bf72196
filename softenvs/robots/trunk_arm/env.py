"""Gymnasium environment of the sensorized trunk-like arm of seed 003 (``TrunkArm-v0``)."""

from __future__ import annotations

import mujoco
import numpy as np
from gymnasium import spaces

from ...envs.base import REACH_MARGIN, SoftRobotEnv, parse_effects
from . import spec as tspec
from .sensors import VCC
from .sim import TrunkSimulator
from ...registration import adapter_class

ENV_ID = "TrunkArm-v0"


class TrunkArmEnv(SoftRobotEnv):
    """Reach a target with the tip of a hanging, sensorized three-segment soft arm (seed 003).

    Three extensible segments (110/100/90 mm, radii 14/12.5/11 mm) hang from the base, each with
    four fluidic actuators in a cross (12 in all), a kirigami piezoresistive strip over every
    actuator read through a voltage divider (Vcc = 9 V, R2 = 7.5 MOhm) and a motion-capture frame
    {S_i} at every segment's end. The model and its parameters: ``softenvs.robots.trunk_arm.spec``.

    **Action** (Box, float32): actuator pressures in kPa, ``[0, p_max]`` (default 120 kPa).

    | index | actuator | unit |
    |---|---|---|
    | 4i+0..4i+3 | segment S(i+1), actuators 1-4 (at +x, +y, -x, -y of {S_i}; inflating them bends the segment towards -x, -y, +x, +y) | kPa |

    Out-of-range actions are clipped with a warning (``invalid_action="raise"`` raises);
    NaN/inf or a wrong shape raises ``ValueError``: an observation is never NaN.

    **Observation** (Box, float64), in the base frame {S_0} (z along the hanging axis):

    | index | quantity | unit | bounds |
    |---|---|---|---|
    | 7i+0..7i+2 | position of frame {S_(i+1)} (end of segment i+1), i = 0..2 | m | +- b |
    | 7i+3..7i+6 | orientation of {S_(i+1)}, quaternion (w, x, y, z) | 1 | [-1, 1] |
    | 21..32 | divider voltage of strips 1-12 (strip 4i+j over actuator j of segment i+1) | V | [0, Vcc] (9 V) |
    | 33..35 | current target of the tip {S_3} | m | +- b |

    b = ``REACH_MARGIN`` (1.5) x ``reach_m()``, the rest length of segments and connectors
    (324 mm); the extensible arm reaches about 1.1 x that at full pressure.

    Positions carry the motion-capture noise (0.1 mm) and voltages the DAQ noise (2 mV) unless
    ``noise=False``.

    **Reward**: minus the distance of {S_3} to the target (m); ``info["reward_distance"]`` holds
    the same term. **Episode end**: never terminates; ``TimeLimit`` truncates after
    ``max_episode_steps`` (50). ``info["is_success"]`` is distance < ``success_tolerance`` (m).

    **Learning** (SoftRobotEnv): ``action_space="normalized"`` exposes Box(-1, 1) mapped affinely
    onto the action bounds above (the rig's limits on hardware; ``invalid_action`` then acts in
    normalized units); ``observation="goal"`` returns a Dict: ``observation`` (the vector above
    without the target), ``achieved_goal`` (the noise-free tip {S_3} the reward uses, m),
    ``desired_goal`` (the target), with a batched ``compute_reward`` equal to the step reward (for
    HER).

    **Arguments**: ``step_mode`` "quasistatic" (default: the command is held for
    ``settle_time`` = 2.0 s of sensor evolution, then the static equilibrium) or "dynamic"
    (``control_period`` = 0.05 s of 1 ms implicit physics per step; the arm swings after steps);
    ``effects``: None | "all" | [names] | {name: {param: value}}, names of shared/EFFECTS.md
    available for this robot: ``sensor_nonlinearity``, ``dynamics`` (with ``dynamics`` the
    quasi-static step time-steps the physics through ``settle_time``, so the returned pose is
    not an equilibrium); ``model``: a model file of this env written by ``softenvs calibrate`` (softenvs-model/1,
    softenvs.loop.model): the fitted nominal parameters and effects, with ``effects`` on top (a
    mapping overrides by name, names are added); not with ``robot`` or the hardware backend;
    ``n_links``: links per segment; ``robot``: a ``RobotSpec``;
    ``noise``: add measurement noise; ``render_mode``: "rgb_array".
    ``backend``: "sim" (default) or "hardware" with ``rig=FILE`` (a hw_bridge rig YAML: the same
    spaces and info on the real devices; ``effects`` then must be None).

    **Info**: ``reward_distance``, ``is_success``, ``configuration_m`` (3, 3): q_i = (Delta_x,
    Delta_y, delta_L) in m by the seed's Algorithm 1 on the noise-free frames,
    ``strip_length_m`` (12,), ``strip_resistance_ohm`` (12,), ``applied_pressure_kpa`` (after
    effects), ``commanded_pressure_kpa``, ``effect_states``, ``time_s``.

    **Version history**: v0, first release.
    """

    action_unit = "kPa"
    env_id = ENV_ID

    def __init__(self, step_mode: str = "quasistatic", effects=None, settle_time: float = 2.0,
                 control_period: float = 0.05, n_links: int | None = None, robot=None,
                 noise: bool = True, success_tolerance: float = 5e-3,
                 render_mode: str | None = None, invalid_action: str = "clip",
                 backend: str = "sim", rig=None, model: str | None = None,
                 action_space: str = "native", observation: str = "flat"):
        from ...validate import check_env_args, check_spec

        ok = check_env_args(ENV_ID, settle_time=settle_time,
                            control_period=control_period, n_links=n_links, noise=noise,
                            success_tolerance=success_tolerance, robot=robot,
                            robot_type=tspec.RobotSpec)
        settle_time, control_period = ok["settle_time"], ok["control_period"]
        self.check_backend_args(backend, rig, effects, model, robot)
        robot = robot if robot is not None else tspec.RobotSpec()
        if n_links is not None:
            robot = robot.replace(n_links=ok["n_links"])
        check_spec(robot, ENV_ID, "robot.")
        if model is not None:  # the fitted arm and strips (n_links kept), the file's effects
            from ...loop.model import env_setup

            robot, make = env_setup(model, adapter_class(ENV_ID)(robot), effects)
        else:
            effs = parse_effects(effects, robot)
            make = lambda: TrunkSimulator(robot, effs)  # noqa: E731
        super().__init__(robot, make, step_mode, settle_time, control_period, render_mode,
                         invalid_action=invalid_action, action_space=action_space,
                         observation=observation, backend=backend, rig=rig, noise=noise,
                         success_tolerance=success_tolerance)
        self._goal_sim = TrunkSimulator(robot, [])
        self.action_space = spaces.Box(0.0, robot.p_max, (robot.n_chambers,), np.float32)
        n = robot.n_segments
        b = REACH_MARGIN * self.reach_m()
        lo = np.concatenate([np.r_[np.full(3, -b), -np.ones(4)]] * n
                            + [np.zeros(robot.n_chambers), np.full(3, -b)])
        hi = np.concatenate([np.r_[np.full(3, b), np.ones(4)]] * n
                            + [np.full(robot.n_chambers, VCC), np.full(3, b)])
        self.observation_space = spaces.Box(lo, hi, dtype=np.float64)
        self.goal = np.zeros(3)

    def reach_m(self) -> float:
        """Rest length from {S_0} to the tip frame {S_3} (m): segments and connectors."""
        r = self.robot
        return float(r.L0.sum() + r.n_segments * r.connector_length)

    def _achieved_goal(self) -> np.ndarray:
        return self._last_pos[-1]

    def _sample_goal(self) -> np.ndarray:
        """A reachable tip target: the nominal arm's tip for random pressures."""
        p = self.np_random.uniform(0.0, self.robot.p_max, self.robot.n_chambers)
        self._goal_sim.reset()
        self._goal_sim.command(p)
        self._goal_sim.solve_static()
        return self._goal_sim.tip_poses()[0][-1].copy()

    def _get_obs(self) -> np.ndarray:
        pos, rot = self.sim.tip_poses()
        self._last_pos = pos
        if self.noise and self.sim.measurement.noise_m > 0:
            pos = pos + self.sim.rng.normal(0.0, self.sim.measurement.noise_m, pos.shape)
        parts = []
        for i in range(len(pos)):
            q = np.zeros(4)
            mujoco.mju_mat2Quat(q, rot[i].reshape(-1))
            parts += [pos[i], q]
        V = np.clip(self.sim.voltages(noise=self.noise), 0.0, VCC)
        return np.concatenate(parts + [V, self.goal])

    def _reward(self):
        dist = float(np.linalg.norm(self._last_pos[-1] - self.goal))
        return -dist, {"reward_distance": -dist, "is_success": dist < self.success_tolerance}

    def _info(self) -> dict:
        return {"configuration_m": self.sim.configuration(),
                "strip_length_m": self.sim.strip_lengths(),
                "strip_resistance_ohm": self.sim.resistance.copy(),
                "applied_pressure_kpa": self.sim.effective().copy(),
                "commanded_pressure_kpa": self.sim.commanded.copy(),
                "effect_states": self.sim.effect_states(), "time_s": self.sim.t}

    def _advance_backend(self, a: np.ndarray) -> None:
        """The default command path without the extra ``mj_forward`` after a dynamic step."""
        if self.step_mode == "quasistatic":
            self.sim.command(a)
            self.sim.advance(self.settle_time)
            self.sim.solve_static()
        else:
            self.sim.step_dynamic(a, self.control_period)
