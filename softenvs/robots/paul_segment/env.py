"""Gymnasium environment of one PAUL segment (seed 001): valve times in, cord voltages out."""

from __future__ import annotations


import numpy as np
from gymnasium import spaces

from ...envs.base import REACH_MARGIN, SoftRobotEnv, parse_effects
from . import spec as pspec
from .sim import PaulSimulator
from ...registration import adapter_class

ENV_ID = "PaulSegment-v0"


class PaulSegmentEnv(SoftRobotEnv):
    """Reach a target with the tip of one hanging PAUL segment driven by valve times (seed 001).

    A 100 mm cast-silicone segment (187 g with its connector) with three bladders at 0, 120 and
    240 deg hangs from its base. Each bladder has an inlet valve from a 1.5 bar supply and an
    exhaust valve; the command is how long each valve opens. A valve model (ISO 6358 flow into a
    compliant bladder, softenvs.robots.paul_segment.pneumatics) turns times into pressures, so
    the same time gives less pressure the fuller the bladder is. Three conductive-rubber cords
    bonded over the bladders are the proprioceptive sensors; the tip is tracked by cameras.

    **Action** (Box, float32, shape (3,)): signed valve times in ms, ``[-1000, 1000]``.

    | index | valve | unit |
    |---|---|---|
    | 0-2 | bladder 1-3 valve time: > 0 inlet open, < 0 exhaust open for abs(time) | ms |

    The seed's protocol is ``[-1000] * 3`` (deflate fully) followed by inflation times in
    ``[0, 1000]`` ms in 50 ms steps (see ``synth.py``); its closed loop sends increments. The
    valves open at the start of the step. Out-of-range actions are clipped with a warning
    (``invalid_action="raise"`` raises); NaN/inf or a wrong shape raises ``ValueError``.

    **Observation** (Box, float64, shape (9,)), base frame (origin at the base face, z down the
    undeformed axis, x toward bladder 1):

    | index | quantity | unit | bounds |
    |---|---|---|---|
    | 0-2 | voltage across stretch cord 1-3 (over bladder 1-3), read by the INA | V | [0, supply_v] (24 V) |
    | 3-5 | camera-tracked tip position (end of the soft body) | m | +- 1.5 x ``reach_m()`` |
    | 6-8 | current target of the tip | m | +- 1.5 x ``reach_m()`` |

    ``reach_m()``: soft body and connector, 125 mm (``REACH_MARGIN`` 1.5 covers the stretch).

    A cord's voltage falls as it stretches (negative piezoresistivity). ``noise=True`` adds the
    INA noise (5 mV) and the camera noise (0.5 mm per axis).

    **Reward**: minus the tip's distance to the target (m); ``info["reward_distance"]`` holds the
    same term. **Episode end**: never terminates; ``TimeLimit`` truncates after
    ``max_episode_steps`` (50). ``info["is_success"]`` is distance < ``success_tolerance``
    (default 5 mm, the seed's goal).

    **Learning** (SoftRobotEnv): ``action_space="normalized"`` exposes Box(-1, 1) mapped affinely
    onto the action bounds above (the rig's limits on hardware; ``invalid_action`` then acts in
    normalized units); ``observation="goal"`` returns a Dict: ``observation`` (the vector above
    without the target), ``achieved_goal`` (the tip position the reward uses, m), ``desired_goal``
    (the target), with a batched ``compute_reward`` equal to the step reward (for HER).

    **Arguments**: ``step_mode`` "quasistatic" (default: the valves run, ``settle_time`` = 2.0 s
    passes, the static equilibrium is returned; settle_time must be >= 1 s, the longest valve
    time) or "dynamic" (``control_period`` = 0.05 s of physics per step; a valve time longer than
    the period is cut at its end); ``model``: a model file of this env written by ``softenvs calibrate`` (softenvs-model/1,
    softenvs.loop.model): the fitted nominal parameters and effects, with ``effects`` on top (a
    mapping overrides by name, names are added); not with ``robot`` or the hardware backend;
    ``effects``: None | "all" | [names] | {name: {param: value}},
    names of shared/EFFECTS.md available for PAUL: ``payload`` (extra non-actuated segments,
    ``segments`` = 1 or 2, each 125 mm / 187 g, and ``tip_mass_kg``; a recorded load set with
    ``env.unwrapped.sim.set_load(n)``, as in seed 001's load tests, overrides ``segments``),
    ``crosstalk`` (a bladder's
    swelling stretches the other cords, ``gain`` 1/bar), ``sensor_nonlinearity`` (cord hysteresis
    and saturation); ``n_links``: links of the soft body; ``robot``: a ``spec.RobotSpec``;
    ``noise``; ``render_mode``: "rgb_array".
    ``backend``: "sim" (default) or "hardware" with ``rig=FILE`` (a hw_bridge rig YAML: the same
    spaces and info on the real devices; ``effects`` then must be None).

    **Info**: ``reward_distance``, ``is_success``, ``applied_pressure_bar`` (bladder gauge
    pressures), ``commanded_valve_time_ms``, ``inflation_state_ms`` (each bladder's pressure as
    the inlet time from empty that gives it: what the seed's state estimator predicts from the
    voltages), ``tip_true_m`` (noise-free tip), ``effect_states``, ``time_s``.

    **Version history**: v0, first release.
    """

    action_unit = "ms"
    env_id = ENV_ID

    def __init__(self, step_mode: str = "quasistatic", effects=None, settle_time: float = 2.0,
                 control_period: float = 0.05, n_links: int | None = None, robot=None,
                 noise: bool = True, success_tolerance: float = 5e-3,
                 render_mode: str | None = None, invalid_action: str = "clip",
                 backend: str = "sim", rig=None, model: str | None = None,
                 action_space: str = "native", observation: str = "flat"):
        from ...validate import check_env_args, check_spec

        ok = check_env_args(ENV_ID, settle_time=settle_time,
                            control_period=control_period, n_links=n_links, n_links_min=2,
                            noise=noise, success_tolerance=success_tolerance)
        settle_time, control_period = ok["settle_time"], ok["control_period"]
        self.check_backend_args(backend, rig, effects, model, robot)
        robot = robot if robot is not None else pspec.RobotSpec()
        if not isinstance(robot, pspec.RobotSpec):
            raise ValueError(f"robot must be a paul_segment RobotSpec, got {type(robot).__name__}")
        if n_links is not None:
            robot = robot.replace(n_links=ok["n_links"])
        check_spec(robot, ENV_ID, "robot.")
        if step_mode == "quasistatic" and settle_time < robot.t_max_ms / 1e3:
            raise ValueError(f"settle_time {settle_time} s is shorter than the longest valve "
                             f"time ({robot.t_max_ms / 1e3} s)")
        if model is not None:  # the fitted robot (n_links kept) and the file's effects
            from ...loop.model import env_setup

            robot, make = env_setup(model, adapter_class(ENV_ID)(robot), effects)
        else:
            effs = parse_effects(effects, robot)
            make = lambda: PaulSimulator(robot, effs)  # noqa: E731
        super().__init__(robot, make, step_mode, settle_time, control_period, render_mode,
                         invalid_action=invalid_action, action_space=action_space,
                         observation=observation, backend=backend, rig=rig, noise=noise,
                         success_tolerance=success_tolerance)
        self._goal_sim = PaulSimulator(robot, [])
        t = robot.t_max_ms
        self.action_space = spaces.Box(-t, t, (3,), np.float32)
        v = robot.sensors.supply_v
        b = REACH_MARGIN * self.reach_m()
        lo = np.r_[np.zeros(3), np.full(6, -b)]
        hi = np.r_[np.full(3, v), np.full(6, b)]
        self.observation_space = spaces.Box(lo, hi, dtype=np.float64)
        self.goal = np.zeros(3)

    def reach_m(self) -> float:
        """Rest length from the base face to the tracked tip (m): soft body and connector."""
        return float(self.robot.segment.length + self.robot.connector_length)

    def _achieved_goal(self) -> np.ndarray:
        return self._last_pos

    def _advance_backend(self, a: np.ndarray) -> None:
        """Quasi-static: ``settle`` (time passes, the equilibrium, and the cords' sensor state is
        updated once per step); dynamic: ``step_dynamic`` alone (no extra ``mj_forward``)."""
        if self.step_mode == "quasistatic":
            self.sim.command(a)
            self.sim.settle(self.settle_time)
        else:
            self.sim.step_dynamic(a, self.control_period)

    def _reset_model(self) -> None:
        """A new goal; the backend's reset already settled the deflated segment."""
        self.goal = self._sample_goal()

    def _sample_goal(self) -> np.ndarray:
        """A reachable tip target: the nominal segment's tip for random inflation times from
        empty, on the seed's 50 ms grid."""
        t = self.np_random.integers(0, 21, 3) * 50.0
        self._goal_sim.reset()
        self._goal_sim.command(t)
        self._goal_sim.settle(self.settle_time)
        return self._goal_sim.tip_poses()[0][0].copy()

    def _get_obs(self) -> np.ndarray:
        pos = self.sim.tip_poses()[0][0]
        self._tip_true = pos.copy()
        if self.noise and self.sim.measurement.noise_m > 0:
            pos = pos + self.sim.rng.normal(0.0, self.sim.measurement.noise_m, 3)
        self._last_pos = pos
        return np.concatenate([self.sim.read_sensors(noise=self.noise), pos, self.goal])

    def _reward(self):
        dist = float(np.linalg.norm(self._last_pos - self.goal))
        return -dist, {"reward_distance": -dist, "is_success": dist < self.success_tolerance}

    def _info(self) -> dict:
        return {"applied_pressure_bar": self.sim.effective().copy(),
                "commanded_valve_time_ms": self.sim.commanded.copy(),
                "inflation_state_ms": self.sim.inflation_state_ms(),
                "tip_true_m": self._tip_true.copy(),
                "effect_states": self.sim.effect_states(), "time_s": self.sim.t}
