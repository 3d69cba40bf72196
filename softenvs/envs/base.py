"""Base class of the soft-robot environments (the shape of Gymnasium's MujocoEnv).

The base owns the episode: ``reset`` (seeding, the backend back to rest, the reset state),
``step`` (the action checks, clipping and normalisation, the command sent in the step mode, the
``(obs, reward, terminated, truncated, info)`` tuple; episodes never terminate, ``TimeLimit``
truncates them), the ``backend=`` / ``rig=`` / ``model=`` argument checks and the backend itself
(a :class:`Backend`: ``model``, ``data``, ``settle_time``, rendering, closing). A robot's env
supplies its spaces and these hooks:

- ``_get_obs()``: the flat observation vector of the backend's current state (noise as the env
  is configured), remembering what ``_reward`` and ``_achieved_goal`` need;
- ``_reward()``: ``(reward, terms)``, ``terms`` the info entries of the reward (``reward_*``,
  ``is_success``);
- ``_sample_goal()``: a new target from ``self.np_random``; ``_reset_model()``: the reset state
  after the backend's ``reset(rng)`` (default: ``self.goal = self._sample_goal()``, then
  ``solve_static()``);
- ``_info()``: the rest of ``info`` (default: applied/commanded pressures in bar, effect states,
  time);
- ``_advance_backend(a)``: where a robot's command path differs from the default (quasi-static:
  ``command``, ``advance(settle_time)``, ``solve_static``; dynamic: ``step_dynamic`` then
  ``mj_forward``);
- ``_achieved_goal()`` for ``observation="goal"``.

Step modes: ``"quasistatic"`` applies the command, lets ``settle_time`` pass and returns the
static equilibrium (the seeds' protocol); ``"dynamic"`` holds the command for ``control_period``
seconds of time-stepped physics. Effect states evolve in both.
"""

from __future__ import annotations

import abc
import warnings
from typing import Any, Protocol, runtime_checkable

import gymnasium as gym
import mujoco
import numpy as np

from ..effects import KIND_REGISTRY, Effect, effect_class, registry_for
from ..registration import hardware_for, resolve
from ..sim.measurement import Measurement


@runtime_checkable
class Backend(Protocol):
    """What an env needs from its backend: the simulators (softenvs.sim.simulator.Simulator and
    each robot's, e.g. PaulSimulator, ScissorSim, TrunkSimulator) and every hardware rig backend
    (softenvs.hw: HardwareBackend, PaulHardwareBackend, DtpmHardwareBackend,
    TrunkHardwareBackend) provide it; ``isinstance(obj, Backend)`` checks the members are there.

    Commands are in the robot's action unit (``SoftRobotEnv.action_unit``: bar, valve ms, servo
    PWM us, kPa); times in s; positions in m; rotations as 3x3 matrices.

    Not members (a rig backend only): ``action_bounds() -> (low, high)``, per channel, the rig
    file's command limits in the action unit, which the env's action space becomes exactly;
    ``close()``, which vents and releases the ports (``SoftRobotEnv.close`` calls it).
    """

    #: the robot's MjModel/MjData (hardware: a nominal model posed at the last reading where it
    #: can be, for rendering and spaces)
    model: mujoco.MjModel
    data: mujoco.MjData
    #: the robot's spec (a RobotSpec of its robots/<robot>/spec.py)
    robot: Any
    #: number of command channels (the action's length)
    nu: int
    #: the last command sent (action unit, (nu,)); hardware: what the bridge sent after its clamp
    commanded: np.ndarray
    #: the measurement model (mounting, noise); ``noise_m`` is 0 on hardware (measured poses)
    measurement: Measurement
    #: the backend's numpy Generator (observation noise; reseeded by ``reset``)
    rng: np.random.Generator
    #: time since the last reset (s): simulated, or the rig's monotonic clock
    t: float

    def reset(self, rng: np.random.Generator | None = None) -> None:
        """Back to rest (chambers vented, valves exhausted, servos home), time 0; ``rng`` seeds
        the noise and the effects' states."""

    def command(self, u) -> None:
        """Send the command ``u`` ((nu,), action unit) now; it is held until the next one."""

    def advance(self, dt: float) -> None:
        """Let ``dt`` s pass with the command held (simulated time, or real waiting)."""

    def solve_static(self) -> None:
        """Bring the poses up to date: the static equilibrium (simulator) or a reading of the
        trackers and sensors (hardware)."""

    def step_dynamic(self, u, period: float) -> None:
        """Hold ``u`` for ``period`` s of time-stepped physics (or real time), then update the
        poses."""

    def tip_poses(self) -> tuple[np.ndarray, np.ndarray]:
        """(pos (n_tips, 3) m, rot (n_tips, 3, 3)) of the tracked points in the frame the robot
        is measured in (the base sensor's; the DTPM: its platform midpoint in frame {B})."""

    def effective(self) -> np.ndarray:
        """What reaches the actuators after the effects ((nu,): bar, kPa; PAUL: bladder gauge
        pressures, bar; DTPM: servo target angles, rad; NaN where a rig cannot measure it)."""

    def effect_states(self) -> dict:
        """{effect name: its state} of the effects that carry one ({} on hardware)."""


#: position bounds of every observation: per axis +- REACH_MARGIN times the robot's reach (the
#: rest length of the chain from the observation's base frame to the farthest tracked point);
#: the margin covers axial stretch (soft segments lengthen 10-30 %), fitted frame offsets and noise
REACH_MARGIN = 1.5


def parse_effects(effects, robot) -> list[Effect]:
    """None | "all" | "name" | [names] | {name: {param: value}} -> effect instances."""
    if effects is None:
        return []
    if isinstance(effects, str):
        if effects == "all":
            reg = registry_for(robot.kind)
            return [c(robot) for c in reg.values() if c.requires(robot)]
        effects = [effects]
    if isinstance(effects, dict):
        out = []
        for name, params in effects.items():
            if params is not None and not isinstance(params, dict):
                raise ValueError(f"effect {name!r}: parameters must be a mapping, got {params!r}")
            out.append(_make(name, robot, params or {}))
        return out
    if isinstance(effects, (list, tuple)):
        out = []
        for e in effects:
            if isinstance(e, Effect):
                out.append(e)
            else:
                out.append(_make(str(e), robot, {}))
        return out
    raise ValueError(f"effects must be None, 'all', a list of names or a mapping; got {effects!r}")


def _make(name: str, robot, params: dict) -> Effect:
    if name not in registry_for(robot.kind):
        if not any(name in reg for reg in KIND_REGISTRY.values()):
            effect_class(name, robot.kind)  # raises "unknown effect ..."
        raise ValueError(f"effect {name!r} is not available for robot {robot.name!r}; it "
                         f"supports {sorted(registry_for(robot.kind))}")
    return effect_class(name, robot.kind)(robot, **params)


class SoftRobotEnv(gym.Env, metaclass=abc.ABCMeta):
    """The episode template of every env (module docstring: the hooks a robot's env supplies).

    A robot's ``__init__`` checks its own arguments, calls :meth:`check_backend_args` first,
    builds its robot spec and a simulator factory (from a model file where ``model=`` is given)
    and passes them here; the base opens the backend (``make_sim()``, or on
    ``backend="hardware"`` the env id's hardware backend ``from_rig(rig, robot)``, whose
    measured observations get no added noise), then the subclass assigns its spaces.

    Every env: actions must be real numbers (str, bytes, bool, complex or object arrays raise
    TypeError); ``step``/``reset`` after ``close`` raise RuntimeError; on a backend with
    ``action_bounds()`` (a hardware rig) the Box a subclass assigns to ``action_space`` is
    replaced by the rig's limits.

    Learning conventions (``gym.make`` arguments of every env):

    - ``action_space="native"`` (default: the robot's units, bar, ms, kPa, us) or
      ``"normalized"``: the exposed space is Box(-1, 1, float32) and an action ``a`` is sent as
      ``lo + (a + 1) (hi - lo) / 2`` on the native bounds (on hardware the rig file's limits, so
      +-1 never exceeds them). ``invalid_action`` acts in normalized units (clip to [-1, 1] with
      one warning, or raise) before the map; ``native_action_space`` is the native Box and
      ``info`` keeps reporting native units. Equivalent to Gymnasium's
      ``RescaleAction(env, -1, 1)`` on a native env.
    - ``observation="flat"`` (default: the env's vector) or ``"goal"``: a ``spaces.Dict`` with
      ``observation`` (the flat vector without its trailing goal), ``achieved_goal`` (what the
      reward measures: tip/platform position in m, or the tip direction) and ``desired_goal`` (the
      target), with Gymnasium-Robotics' ``compute_reward(achieved_goal, desired_goal, info)``
      (vectorised over leading batch axes, equal to the step reward), ``compute_terminated`` and
      ``compute_truncated`` (all False: episodes end only by ``TimeLimit``) for HER; these three
      exist in goal mode only (SB3 takes any env with ``compute_reward`` for a goal env).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}
    #: unit of the action, for messages (subclasses: "kPa", "ms", "us")
    action_unit = "bar"
    #: the registered id (argument messages; its hardware backend in softenvs.registration)
    env_id: str | None = None
    #: appended to the model=-on-hardware error: where such a rig takes its fitted model
    hardware_model_hint = ""
    is_hardware = False  # backend="hardware": the backend is a rig
    _closed = False
    _rig_bounds = None  # (low, high) float64 from the backend's action_bounds(), if it has them
    _normalized = False  # action_space="normalized": Box(-1, 1) mapped onto _native_bounds
    _native_bounds = None  # (low, high) float64 the normalized action maps onto
    _goal_obs = False  # observation="goal": a Dict observation (see _out)
    _bounds_of = None  # (action space, low, high, all finite) of the last checked action
    #: length of the goal at the end of the flat observation, and how the reward measures it:
    #: "distance" (reward = -||achieved - desired||, m) or "angle" (-arccos(achieved . desired))
    goal_dim = 3
    goal_metric = "distance"

    def __init__(self, robot, make_sim, step_mode: str = "quasistatic", settle_time: float = 2.0,
                 control_period: float = 0.05, render_mode: str | None = None,
                 width: int = 480, height: int = 360, invalid_action: str = "clip",
                 action_space: str = "native", observation: str = "flat", *,
                 backend: str = "sim", rig=None, noise: bool = True,
                 success_tolerance: float = 0.0):
        """``robot``: the robot spec; ``make_sim()``: the simulator backend (called on
        backend="sim" only); ``noise``: add the measurement noise to observations (always off on
        hardware); ``success_tolerance``: ``info["is_success"]``'s threshold (reward unit)."""
        self.check_backend_args(backend, rig)
        if step_mode not in ("quasistatic", "dynamic"):
            raise ValueError(f"step_mode must be 'quasistatic' or 'dynamic', got {step_mode!r}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if invalid_action not in ("clip", "raise"):
            raise ValueError("invalid_action must be 'clip' or 'raise'")
        if settle_time <= 0 or control_period <= 0:
            raise ValueError("settle_time and control_period must be positive (s)")
        if action_space not in ("native", "normalized"):
            raise ValueError(f"action_space must be 'native' or 'normalized', got {action_space!r}")
        if observation not in ("flat", "goal"):
            raise ValueError(f"observation must be 'flat' or 'goal', got {observation!r}")
        self._normalized = action_space == "normalized"
        self._goal_obs = observation == "goal"
        if self._goal_obs:  # only then: SB3 takes any env with compute_reward for a GoalEnv
            self.compute_reward = self._compute_reward
            self.compute_terminated = self._compute_terminated
            self.compute_truncated = self._compute_truncated
        self.is_hardware = backend == "hardware"
        if self.is_hardware:  # the real devices (hw_bridge/), imported only now
            self.sim = resolve(hardware_for(self.env_id)).from_rig(rig, robot)
        else:
            self.sim = make_sim()
        self.robot = robot
        self.noise = bool(noise) and not self.is_hardware  # measured data carry their noise
        self.success_tolerance = float(success_tolerance)
        self.step_mode = step_mode
        self.settle_time = float(settle_time)
        self.control_period = float(control_period)
        self.render_mode = render_mode
        self.invalid_action = invalid_action
        self._width, self._height = width, height
        self._renderer = None
        self._warned_clip = False

    @classmethod
    def check_backend_args(cls, backend: str, rig=None, effects=None, model=None,
                           robot=None) -> None:
        """The backend=/rig=/model= checks every env shares (one-line ValueError): backend "sim"
        or "hardware"; hardware needs ``rig`` and takes neither ``effects`` nor ``model`` (they
        configure the simulator); ``model`` sets the robot, so not with ``robot``."""
        if backend not in ("sim", "hardware"):
            raise ValueError(f"backend must be 'sim' or 'hardware', got {backend!r}")
        if backend == "hardware":
            if rig is None:
                raise ValueError("backend='hardware' needs rig=FILE (a YAML rig file)")
            if effects is not None:
                raise ValueError("effects= configure the simulator; a hardware rig has its real "
                                 "ones")
            if model is not None:
                raise ValueError("model= configures the simulator; it cannot be used with "
                                 f"backend='hardware'{cls.hardware_model_hint}")
        if model is not None and robot is not None:
            raise ValueError("model= sets the robot; pass model= or robot=, not both")

    # Gymnasium MujocoEnv-compatible accessors
    @property
    def model(self) -> mujoco.MjModel:
        return self.sim.model

    @property
    def data(self) -> mujoco.MjData:
        return self.sim.data

    @property
    def dt(self) -> float:
        return self.settle_time if self.step_mode == "quasistatic" else self.control_period

    @property
    def action_space(self) -> gym.spaces.Space:
        return self._action_space

    @action_space.setter
    def action_space(self, space: gym.spaces.Space) -> None:
        bounds = getattr(getattr(self, "sim", None), "action_bounds", None)
        if bounds is not None and isinstance(space, gym.spaces.Box):
            lo, hi = (np.asarray(b, dtype=float) for b in bounds())
            if lo.shape != space.shape or hi.shape != space.shape:
                raise ValueError(f"the rig's command limits have shape {lo.shape}, the env's "
                                 f"action space {space.shape}")
            self._rig_bounds = (lo, hi)
            lo_t, hi_t = lo.astype(space.dtype), hi.astype(space.dtype)  # rounded outward, so
            lo_t = np.where(lo_t > lo, np.nextafter(lo_t, -np.inf), lo_t)  # the Box holds the
            hi_t = np.where(hi_t < hi, np.nextafter(hi_t, np.inf), hi_t)  # limits themselves
            space = gym.spaces.Box(lo_t.astype(space.dtype), hi_t.astype(space.dtype),
                                   space.shape, space.dtype)
        self.native_action_space = space
        if self._normalized and isinstance(space, gym.spaces.Box):
            self._native_bounds = self._rig_bounds or (space.low.astype(float),
                                                       space.high.astype(float))
            space = gym.spaces.Box(-1.0, 1.0, space.shape, np.float32)
        self._action_space = space

    @property
    def observation_space(self) -> gym.spaces.Space:
        return self._observation_space

    @observation_space.setter
    def observation_space(self, space: gym.spaces.Space) -> None:
        """A subclass assigns its flat Box; with observation="goal" the Dict is built from it."""
        self.flat_observation_space = space
        if self._goal_obs and isinstance(space, gym.spaces.Box):
            k = self.goal_dim
            goal = gym.spaces.Box(space.low[-k:], space.high[-k:], dtype=space.dtype)
            space = gym.spaces.Dict({
                "observation": gym.spaces.Box(space.low[:-k], space.high[:-k], dtype=space.dtype),
                "achieved_goal": goal, "desired_goal": goal})
        self._observation_space = space

    def _achieved_goal(self) -> np.ndarray:
        """What the last reward measured (subclasses: tip/platform position or tip direction)."""
        raise TypeError(f"{type(self).__name__} defines no _achieved_goal(), which "
                        "observation='goal' needs")

    def _out(self, obs: np.ndarray):
        """The observation as returned: the flat vector, or the goal Dict (observation="goal")."""
        if not self._goal_obs:
            return obs
        k = self.goal_dim
        return {"observation": obs[:-k].copy(),
                "achieved_goal": np.array(self._achieved_goal(), dtype=obs.dtype),
                "desired_goal": obs[-k:].copy()}

    def _compute_reward(self, achieved_goal, desired_goal, info=None):
        """The step reward for goals with any leading batch axes (Gymnasium-Robotics GoalEnv):
        minus the distance (m), or minus the angle (rad) for direction goals."""
        a, d = np.asarray(achieved_goal, float), np.asarray(desired_goal, float)
        if self.goal_metric == "angle":
            return -np.arccos(np.clip(np.sum(a * d, axis=-1), -1.0, 1.0))
        return -np.sqrt(np.sum((a - d) ** 2, axis=-1))

    def _compute_terminated(self, achieved_goal, desired_goal, info=None):
        """False for every goal pair: these envs never terminate."""
        return np.zeros(np.shape(achieved_goal)[:-1], dtype=bool)

    def _compute_truncated(self, achieved_goal, desired_goal, info=None):
        """False for every goal pair: truncation is TimeLimit's (max_episode_steps)."""
        return np.zeros(np.shape(achieved_goal)[:-1], dtype=bool)

    def _check_action(self, action) -> np.ndarray:
        if self._closed:
            raise RuntimeError(f"step() on a closed {type(self).__name__}; make a new env")
        a = np.asarray(action)
        if a.dtype.kind not in "fiu":  # real numbers only: no str, bytes, bool, complex, object
            raise TypeError(f"action must be a real numeric array, got {type(action).__name__} "
                            f"of dtype {a.dtype}")
        a = a.astype(float, copy=False).reshape(-1)
        space = self.action_space
        if a.shape != space.shape:
            raise ValueError(f"action must have shape {space.shape}, got {a.shape}")
        bounds = self._bounds_of
        if bounds is None or bounds[0] is not space:  # per space: its bounds, finite or not
            bounds = self._bounds_of = (space, space.low, space.high,
                                        bool(np.isfinite(space.low).all()
                                             and np.isfinite(space.high).all()))
        _, lo, hi, finite = bounds
        if finite and ((a >= lo) & (a <= hi)).all():  # within finite bounds: finite itself
            return self._to_native(a)
        if not np.isfinite(a).all():  # array methods: a tenth of np.all's per-call cost
            raise ValueError(f"action contains NaN or inf: {a}")
        u = "(normalized)" if self._normalized else self.action_unit
        if (a < lo).any() or (a > hi).any():
            if self.invalid_action == "raise":
                raise ValueError(f"action {a} outside [{lo.min():g}, {hi.max():g}] {u}")
            if not self._warned_clip:
                warnings.warn(f"action outside [{lo.min():g}, {hi.max():g}] {u} clipped "
                              "(warned once per env)", stacklevel=3)
                self._warned_clip = True
            a = np.clip(a, lo, hi)
        return self._to_native(a)

    def _to_native(self, a: np.ndarray) -> np.ndarray:
        """A checked action (in the exposed space's bounds) in native units."""
        if self._normalized:  # affine onto the native (rig) bounds, never beyond them
            nlo, nhi = self._native_bounds
            return np.clip(nlo + (a + 1.0) * (0.5 * (nhi - nlo)), nlo, nhi)
        if self._rig_bounds is not None:  # within the Box's float32 rounding of the rig limits
            a = np.clip(a, *self._rig_bounds)
        return a

    # ------------------------------------------------------------------ the episode
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Seed (``np_random``, and the backend's rng from it), the backend back to rest, the
        reset state (``_reset_model``); returns ``(obs, info)`` with the reward terms in info."""
        self._reset_backend(seed)
        self._reset_model()
        obs = self._get_obs()
        _, terms = self._reward()
        return self._out(obs), {**terms, **self._info()}

    def step(self, action):
        """Check the action (real numbers, shape, finite; clip with one warning or raise; map a
        normalized one onto the native bounds), send it (``_advance_backend``), observe; never
        terminates (``TimeLimit`` truncates)."""
        a = self._check_action(action)
        self._advance_backend(a)
        obs = self._get_obs()
        reward, terms = self._reward()
        return self._out(obs), reward, False, False, {**terms, **self._info()}

    # -------------------------------------------------------- hooks of a robot's env
    @abc.abstractmethod
    def _get_obs(self) -> np.ndarray:
        """The flat observation of the backend's current state (the robot's env)."""

    @abc.abstractmethod
    def _reward(self) -> tuple[float, dict[str, Any]]:
        """(reward, its info terms) of the last observation (the robot's env)."""

    @abc.abstractmethod
    def _sample_goal(self) -> np.ndarray:
        """A new target drawn from ``self.np_random`` (the robot's env)."""

    def _reset_model(self) -> None:
        """The reset state, after the backend's reset: a new goal, and the poses brought up to
        date at rest. Override where a backend's reset leaves them up to date already."""
        self.goal = self._sample_goal()
        self.sim.solve_static()

    def _info(self) -> dict[str, Any]:
        """The info entries besides the reward terms (override with the robot's own)."""
        return {"applied_pressure_bar": self.sim.effective().copy(),
                "commanded_pressure_bar": self.sim.commanded.copy(),
                "effect_states": self.sim.effect_states(), "time_s": self.sim.t}

    def _advance_backend(self, a: np.ndarray) -> None:
        """Send the checked native action in the step mode (override where a robot's command
        path differs)."""
        if self.step_mode == "quasistatic":
            self.sim.command(a)
            self.sim.advance(self.settle_time)
            self.sim.solve_static()
        else:
            self.sim.step_dynamic(a, self.control_period)
            mujoco.mj_forward(self.sim.model, self.sim.data)

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            self._renderer = mujoco.Renderer(self.model, self._height, self._width)
        self._renderer.update_scene(self.data, camera="side")
        return self._renderer.render()

    def close(self):
        self._closed = True
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        closer = getattr(self.sim, "close", None)  # hardware backends vent and release ports
        if closer is not None:
            closer()

    def _reset_backend(self, seed: int | None) -> None:
        if self._closed:
            raise RuntimeError(f"reset() on a closed {type(self).__name__}; make a new env")
        super().reset(seed=seed)
        self.sim.reset(np.random.default_rng(self.np_random.integers(2**63)))
