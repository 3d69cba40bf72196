"""Gymnasium environment of the fiber-reinforced 3-chamber soft pneumatic module (seed 004)."""

from __future__ import annotations

import mujoco
import numpy as np
from gymnasium import spaces

from ...effects import Effect, registry_for
from ...envs.base import REACH_MARGIN
from ..pneumatic.env import SoftPneumaticEnv
from . import kinematics
from . import spec as fspec


def _with_seed_defaults(effects, model_effect_names=()):
    """The ``effects`` argument with seed 004's parameters (``spec.EFFECT_DEFAULTS``) filled in.

    Names given without parameters get the seed values; parameters given override them key by
    key; effects stored in a model file keep the file's values; Effect instances pass unchanged.
    """
    if effects is None:
        return None
    if isinstance(effects, str):
        if effects == "all":
            robot = fspec.fiber_spa_robot()
            effects = [n for n, c in registry_for("pneumatic").items() if c.requires(robot)]
        else:
            effects = [effects]
    if isinstance(effects, (list, tuple)):
        if any(isinstance(e, Effect) for e in effects):
            return list(effects)
        effects = {str(n): None for n in effects}
    if not isinstance(effects, dict):
        raise ValueError(f"effects must be None, 'all', a list of names or a mapping; got "
                         f"{effects!r}")
    out = {}
    for name, params in effects.items():
        if params is not None and not isinstance(params, dict):
            raise ValueError(f"effect {name!r}: parameters must be a mapping, got {params!r}")
        base = {} if name in model_effect_names else fspec.EFFECT_DEFAULTS.get(name, {})
        out[name] = {**base, **(params or {})}
    return out


class FiberSPAEnv(SoftPneumaticEnv):
    """Point the tip of a fiber-reinforced 3-chamber soft pneumatic module (seed 004).

    ``FiberSPA-v0``: one 12 mm module with three arc-shaped chambers whose single-chamber bending
    planes are 132 deg apart (eq. 8's measured phi_sep), an EM 6-DoF sensor at the tip, hanging
    tip-down. The physics is the flagship's rigid-link chain with chamber tendons
    (softenvs/robots/pneumatic); the seed's geometry, stiffness and effect values are in
    ``softenvs/robots/fiber_spa/spec.py``. The nominal model is linear: chamber 1 alone at 0.4 bar
    bends the tip 92.3 deg (K(q) q = u with constant K, eq. 12).

    **Action** (Box, float32): chamber pressures in bar, ``[0, 0.4]`` (the seed's operating range,
    preload included).

    | index | chamber | bending plane alone (phi) | unit |
    |---|---|---|---|
    | 0 | chamber 1 | 90 deg | bar |
    | 1 | chamber 2 | 90 + 132 = 222 deg | bar |
    | 2 | chamber 3 | 90 - 132 = -42 deg | bar |

    Out-of-range actions are clipped with a warning (``invalid_action="raise"`` raises);
    NaN/inf or a wrong shape raises ``ValueError``: an observation is never NaN.

    **Observation** (Box, float64), in the module's base frame (z along the straight module,
    pointing from the base to the tip; chamber 1 bends towards +y):

    | index | quantity | unit | bounds |
    |---|---|---|---|
    | 0-2 | position of the tip EM sensor | m | +- 1.5 x ``reach_m()`` (36 mm: foot, body, cap) |
    | 3-6 | orientation of the tip EM sensor, quaternion (w, x, y, z) | 1 | [-1, 1] |
    | 7-9 | target tip direction (unit vector of the tip axis) | 1 | [-1, 1] |

    Positions carry the measurement noise (``noise=True``, 0.05 mm per axis); orientations are
    noise-free. **Reward**: minus the angle between the tip axis and the target direction (rad),
    the seed's orientation-tracking task (Section 5.4); ``info["reward_angle"]`` holds the same
    term. **Episode end**: never terminates; ``TimeLimit`` truncates after 50 steps.
    ``info["is_success"]`` is angle < ``success_tolerance`` (rad, default 1 deg; the seed's
    adaptive controller reaches 0.68-0.75 deg mean absolute error in theta).

    **Learning** (SoftRobotEnv): ``action_space="normalized"`` exposes Box(-1, 1) mapped affinely
    onto the action bounds above (the rig's limits on hardware; ``invalid_action`` then acts in
    normalized units); ``observation="goal"`` returns a Dict: ``observation`` (the vector above
    without the target), ``achieved_goal`` (the tip axis, a unit vector; ``compute_reward`` is minus
    the angle, rad), ``desired_goal`` (the target), with a batched ``compute_reward`` equal to the
    step reward (for HER).

    **Arguments**: ``step_mode`` "quasistatic" (default: command, ``settle_time`` = 2.0 s of
    effect evolution, static equilibrium by a chord-Newton solve) or "dynamic"
    (``control_period`` = 0.05 s of 0.5 ms implicit steps); ``effects``: None | "all" | [names] |
    {name: {param: value}} (names of shared/EFFECTS.md). A name without parameters gets seed
    004's values (``spec.EFFECT_DEFAULTS``), parameters given override them:

    | effect | seed-004 default |
    |---|---|
    | asymmetry | gain (1, 0.9794, 0.8613): chambers bend 92.3, 90.4, 79.5 deg at 0.4 bar |
    | hysteresis | chamber-wall plays, chamber_width_bar 0.0135: h_q about 4.4 % (the mean of the seed's 3.82, 6.70, 2.63 %; the shared effect has one width per segment) |
    | quantization | step 2 bar / 2^8 = 0.0078 bar, dead band 0.05 bar (the preload) |
    | stiffening | Table 2's K(q) as secant stiffness K/K0 over the pressure above the 0.05 bar preload (1 at 0.35 bar, where EI gives 92.3 deg; 4.4 near straight, 0.83 around 70 deg), beta 0: the seed's S-shaped curve |

    The other effects of the pneumatic kind (creep, delay, drift, payload) keep the shared
    defaults; crosstalk needs two segments. ``model``: a fitted model file (YAML,
    softenvs.modelfile; its effects keep the file's values); ``n_links``: links of the chain;
    ``noise``: add the measurement noise to the position observations; ``render_mode``:
    "rgb_array" (camera "side").

    **Info**: ``reward_angle``, ``is_success``, ``theta_deg`` and ``phi_deg`` (the tip's bending
    angle and bending-plane angle, eq. 6), ``q_deg`` (actuator-space angles q_i with at most two
    chambers active that give that (theta, phi) by eq. 8), ``applied_pressure_bar`` (after
    effects), ``commanded_pressure_bar``, ``effect_states``, ``time_s`` (s).

    **Version history**: v0, first release.
    """

    def __init__(self, step_mode: str = "quasistatic", effects=None, model: str | None = None,
                 settle_time: float = 2.0, control_period: float = 0.05,
                 n_links: int | None = None, robot=None, noise: bool = True,
                 success_tolerance: float = float(np.deg2rad(1.0)),
                 render_mode: str | None = None, invalid_action: str = "clip",
                 action_space: str = "native", observation: str = "flat", **kwargs):
        if kwargs.pop("n_segments", 1) != 1:
            raise ValueError("FiberSPA-v0 is one module: n_segments must be 1")
        if kwargs:
            raise ValueError(f"unknown argument(s) {sorted(kwargs)} for FiberSPA-v0")
        in_file = ()
        if model is not None:
            from ...modelfile import load_model

            in_file = tuple(load_model(model)["effects"])
        elif robot is None:
            robot = fspec.fiber_spa_robot()
        super().__init__(n_segments=1, step_mode=step_mode,
                         effects=_with_seed_defaults(effects, in_file), model=model,
                         settle_time=settle_time, control_period=control_period,
                         n_links=n_links, robot=robot, noise=noise,
                         success_tolerance=success_tolerance, render_mode=render_mode,
                         invalid_action=invalid_action, action_space=action_space,
                         observation=observation)
        b = REACH_MARGIN * self.reach_m()
        lo = np.r_[np.full(3, -b), -np.ones(4), -np.ones(3)]
        self.observation_space = spaces.Box(lo, -lo, dtype=np.float64)
        self.goal = np.array([0.0, 0.0, 1.0])

    #: seed 004's effect parameters, used by ``softenvs synth --env FiberSPA-v0 --effects ...``
    loop_effect_defaults = fspec.EFFECT_DEFAULTS
    #: the env id and success_tolerance unit in validation messages (softenvs.validate)
    env_id = "FiberSPA-v0"
    success_unit = "rad"
    goal_metric = "angle"  # the goal is a unit tip direction; reward = -angle to it

    def _achieved_goal(self) -> np.ndarray:
        return self._last_rot[:, 2]

    @classmethod
    def loop_robot(cls, **_) -> "fspec.RobotSpec":
        """The nominal robot of this env for the measurement loop (softenvs.registration)."""
        return fspec.fiber_spa_robot()

    def _sample_goal(self) -> np.ndarray:
        """A reachable tip direction: the nominal module's tip axis for one or two chambers at
        random pressures in [0, p_max] (the seed actuates at most two chambers at a time)."""
        n_act = int(self.np_random.integers(1, 3))
        p = np.zeros(3)
        ch = self.np_random.choice(3, size=n_act, replace=False)
        p[ch] = self.np_random.uniform(0.0, self.robot.p_max, n_act)
        self._goal_sim.reset()
        self._goal_sim.command(p)
        self._goal_sim.solve_static()
        _, rot = self._goal_sim.tip_poses()
        return rot[0][:, 2].copy()

    def _get_obs(self) -> np.ndarray:
        pos, rot = self.sim.tip_poses()
        if self.noise and self.sim.measurement.noise_m > 0:
            pos = pos + self.sim.rng.normal(0.0, self.sim.measurement.noise_m, pos.shape)
        q = np.zeros(4)
        mujoco.mju_mat2Quat(q, rot[0].reshape(-1))
        self._last_pos, self._last_rot = pos, rot[0]
        return np.concatenate([pos[0], q, self.goal])

    def _reward(self):
        axis = self._last_rot[:, 2]
        ang = float(np.arccos(np.clip(axis @ self.goal, -1.0, 1.0)))
        theta, phi = kinematics.configuration_from_tip_rotation(self._last_rot)
        qa = kinematics.configuration_to_actuator(theta, phi)
        return -ang, {"reward_angle": -ang, "is_success": ang < self.success_tolerance,
                      "theta_deg": float(np.degrees(theta)), "phi_deg": float(np.degrees(phi)),
                      "q_deg": np.degrees(qa)}
