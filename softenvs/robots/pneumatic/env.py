"""Gymnasium environments of the two- and one-segment morphable-chamber manipulator (seed 000)."""

from __future__ import annotations

import math

import mujoco
import numpy as np
from gymnasium import spaces

from ...envs.base import REACH_MARGIN, SoftRobotEnv, parse_effects
from ...sim.simulator import Measurement, Simulator
from . import spec as pspec


def _robot_for(n_segments: int, n_links: int | None, robot) -> pspec.RobotSpec:
    r = robot if robot is not None else (pspec.RobotSpec() if n_segments == 2
                                          else pspec.one_segment())
    if n_links is not None:
        r = r.replace(n_links=int(n_links))
    return r


class SoftPneumaticEnv(SoftRobotEnv):
    """Reach a target with the distal tip of a soft pneumatic manipulator (seed 000).

    ``SoftPneumatic2Seg-v0`` (two segments, 6 chambers) and ``SoftPneumatic1Seg-v0`` (one segment,
    3 chambers). Mounted horizontally, so gravity bends the robot.

    **Action** (Box, float32): chamber pressures in bar, ``[0, p_max]`` (default 1.8 bar).

    | index | chamber | unit |
    |---|---|---|
    | 0-2 | proximal segment chambers 1-3 (at 0, 120, 240 deg) | bar |
    | 3-5 | distal segment chambers 1-3 (2-segment env only) | bar |

    Out-of-range actions are clipped with a warning (``invalid_action="raise"`` raises);
    NaN/inf or a wrong shape raises ``ValueError``: an observation is never NaN.

    **Observation** (Box, float64), in the base EM sensor's frame:

    | index | quantity | unit | bounds |
    |---|---|---|---|
    | 7i+0..7i+2 | position of tip sensor i (i = 0 proximal, 1 distal) | m | +- b |
    | 7i+3..7i+6 | orientation of tip sensor i, quaternion (w, x, y, z) | 1 | [-1, 1] |
    | 7n..7n+2 | current target of the distal tip | m | +- b |

    b = ``REACH_MARGIN`` (1.5) x ``reach_m()``, the rest length from the base sensor to the
    distal tip (base piece, segments, connectors: 85 mm for two segments, 60 mm for one).

    **Reward**: minus the distal tip's distance to the target (m); ``info["reward_distance"]``
    holds the same term. **Episode end**: never terminates; ``TimeLimit`` truncates after
    ``max_episode_steps`` (50). ``info["is_success"]`` is distance < ``success_tolerance``.

    **Learning** (SoftRobotEnv): ``action_space="normalized"`` exposes Box(-1, 1) mapped affinely
    onto the action bounds above (the rig's limits on hardware; ``invalid_action`` then acts in
    normalized units); ``observation="goal"`` returns a Dict: ``observation`` (the vector above
    without the target), ``achieved_goal`` (the distal tip position the reward uses, m),
    ``desired_goal`` (the target), with a batched ``compute_reward`` equal to the step reward (for
    HER).

    **Arguments**: ``step_mode`` "quasistatic" (default; settle ``settle_time`` = 2.0 s, then the
    static equilibrium) or "dynamic" (``control_period`` = 0.05 s of physics per step);
    ``effects``: None | "all" | [names] | {name: {param: value}} (names of shared/EFFECTS.md);
    ``model``: a fitted model file (YAML, see softenvs.modelfile) whose robot, measurement and
    effects are used, with ``effects`` overriding its effects by name; ``n_links``: links per
    segment; ``noise``: add the measurement noise to observations; ``render_mode``: "rgb_array".

    **Info**: ``reward_distance``, ``is_success``, ``applied_pressure_bar`` (after effects),
    ``commanded_pressure_bar``, ``effect_states``, ``time_s``.

    **Version history**: v0, first release.
    """

    #: where a regulator rig takes its fitted model (backend="hardware" refuses model=)
    hardware_model_hint = "; a regulator rig's fitted model goes in its rig file (model: key)"

    def __init__(self, n_segments: int = 2, step_mode: str = "quasistatic",
                 effects=None, model: str | None = None, settle_time: float = 2.0,
                 control_period: float = 0.05, n_links: int | None = None, robot=None,
                 noise: bool = True, success_tolerance: float = 1e-3,
                 render_mode: str | None = None, invalid_action: str = "clip", backend="sim",
                 rig=None, action_space: str = "native", observation: str = "flat"):
        from ...validate import check_env_args, check_spec

        if n_segments not in (1, 2) or isinstance(n_segments, bool):
            raise ValueError(f"n_segments={n_segments!r} outside integers in [1, 2]")
        where = type(self).env_id or f"SoftPneumatic{n_segments}Seg-v0"
        ok = check_env_args(where, settle_time=settle_time, control_period=control_period,
                            n_links=n_links, noise=noise, success_tolerance=success_tolerance,
                            success_unit=getattr(type(self), "success_unit", "m"), robot=robot,
                            robot_type=pspec.RobotSpec)
        settle_time, control_period = ok["settle_time"], ok["control_period"]
        n_links = ok.get("n_links")
        self.check_backend_args(backend, rig, effects, model, robot)
        measurement = None
        if model is not None:
            from ...modelfile import is_loop_model, load_model, robot_from_dict

            doc = load_model(model)
            if is_loop_model(doc):
                raise ValueError(f"{model} is a model of {doc['env']}, not of a pneumatic manipulator")
            robot = robot_from_dict(pspec.RobotSpec, pspec.SegmentSpec, doc["robot"])
            if robot.n_segments != n_segments:
                raise ValueError(f"{model}: a {robot.n_segments}-segment model cannot drive a "
                                 f"{n_segments}-segment env")
            measurement = Measurement.from_dict(doc["measurement"])
            merged = dict(doc["effects"])
            if isinstance(effects, dict):
                merged.update(effects)
            elif effects is not None:
                for e in parse_effects(effects, robot):
                    merged.setdefault(e.name, e.to_dict())
            effects = merged
        robot = _robot_for(n_segments, n_links, robot)
        check_spec(robot, str(model) if model is not None else where, "robot.")
        effs = parse_effects(effects, robot)
        self.env_id = where
        super().__init__(robot, lambda: Simulator(robot, effs, measurement), step_mode,
                         settle_time, control_period, render_mode,
                         invalid_action=invalid_action, action_space=action_space,
                         observation=observation, backend=backend, rig=rig, noise=noise,
                         success_tolerance=success_tolerance)
        self._goal_sim = Simulator(robot, [], measurement)
        n_tips = robot.n_segments
        self.action_space = spaces.Box(0.0, robot.p_max, (robot.n_chambers,), np.float32)
        b = REACH_MARGIN * self.reach_m()
        lo = np.concatenate([np.r_[np.full(3, -b), -np.ones(4)]] * n_tips + [np.full(3, -b)])
        self.observation_space = spaces.Box(lo, -lo, dtype=np.float64)
        self.goal = np.zeros(3)

    @classmethod
    def loop_robot(cls, n_segments: int = 2, **_) -> pspec.RobotSpec:
        """The nominal robot of this env for the measurement loop (softenvs.registration)."""
        return _robot_for(n_segments, None, None)

    def reach_m(self) -> float:
        """Rest length from the base sensor to the distal tip sensor (m): base piece, segments
        and connectors, plus the robot origin's offset in the sensor frame (model files)."""
        r = self.robot
        t0 = getattr(self.sim.measurement, "translation_m", np.zeros(3))
        return float(r.base_length + sum(s.length for s in r.segments)
                     + r.n_segments * r.connector_length + np.linalg.norm(t0))

    def _achieved_goal(self) -> np.ndarray:
        return self._last_pos[-1]

    def _sample_goal(self) -> np.ndarray:
        """A reachable distal-tip target: the nominal robot's tip for random pressures."""
        p = self.np_random.uniform(0.0, self.robot.p_max, self.robot.n_chambers)
        self._goal_sim.reset()
        self._goal_sim.command(p)
        return self._goal_sim.measure(noise=False)[-1].copy()

    def _get_obs(self) -> np.ndarray:
        pos, rot = self.sim.tip_poses()
        if self.noise and self.sim.measurement.noise_m > 0:
            pos = pos + self.sim.rng.normal(0.0, self.sim.measurement.noise_m, pos.shape)
        n = len(pos)
        obs = np.empty(7 * n + 3)
        tips = obs[:7 * n].reshape(n, 7)  # a view: (position, quaternion) per tip
        tips[:, :3] = pos
        for i in range(n):
            mujoco.mju_mat2Quat(tips[i, 3:], rot[i].reshape(-1))
        obs[7 * n:] = self.goal
        self._last_pos = pos
        return obs

    def _reward(self):
        e = self._last_pos[-1] - self.goal
        dist = math.sqrt(e @ e)  # what np.linalg.norm computes for a vector
        return -dist, {"reward_distance": -dist, "is_success": dist < self.success_tolerance}
