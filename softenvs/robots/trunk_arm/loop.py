"""TrunkArm-v0 in the generic measurement loop (softenvs.loop.generic).

Channels (N, 21): positions of the motion-capture frames {S_1}..{S_3} (x, y, z each, mm, base
frame {S_0}; orientations are not used) and the 12 strip divider voltages (V). Residual weights
(``ChannelGroup.sigma``): the synthesised sensor noise, motion capture 0.1 mm per axis
(TrunkSimulator's Measurement) and DAQ 2 mV (``sensors.SensorSpec.noise_V``); both groups weigh
the same whatever their channel count.

Nominal parameters (factors on the RobotSpec / SensorSpec values, 1 = as specified):

- ``EI_scale``, ``EA_scale``: bending and axial stiffness of every segment;
- ``gain_scale``: chamber area of every segment (kPa -> moment and axial push);
- ``R0_scale_1..4``: unstrained strip resistance per kirigami cut (over actuators 1-4, the same
  cut in every segment);
- ``gauge_scale_1..4``: strip gauge factor per cut.

Replay: a fresh TrunkSimulator (nominal noise-free), at rest in its equilibrium, then each row:
time advances to the row's ``t_s``, the row's pressures are commanded when they change, the arm
is solved (or, with ``dynamics``, integrated) and read. The mechanics (poses, strip strains and
the time between strip updates) depend only on the mechanical parameters and effects; they are
cached per mechanical parameter set, and the strip read-out (the simulator's own nominal law or
``sensor_nonlinearity.response``, then the divider) is recomputed from the cached strains, so
sensor parameters cost no physics (tests/loop/test_trunk_loop.py checks it against the full
simulator).

Split blocks: command holds (``Log.command_index``). Noise floor: scatter of consecutive samples
late in each hold (>= 3 samples after the change; their difference's RMS / sqrt 2), per group.
"""

from __future__ import annotations

import hashlib
from collections import OrderedDict

import numpy as np

from ...loop.generic import ChannelGroup, LoopAdapter, NominalParam
from . import spec as tspec
from .logfile import load_trunk_log
from .sensors import SensorSpec, divider_voltage
from .sim import TrunkSimulator, strip_response
from .logfile import ENV_ID, TrunkLog
from .synth import synth as _synth

MECH = ("EI_scale", "EA_scale", "gain_scale")


def _quat(R) -> np.ndarray:
    """Rotation matrix (3, 3) -> unit quaternion (w, x, y, z), as the trunk logs store it."""
    import mujoco

    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.asarray(R, float).reshape(-1))
    return q


class _RecordingSim(TrunkSimulator):
    """TrunkSimulator that records the strains and elapsed times of every strip update."""

    def reset(self, rng=None) -> None:
        self.strain_log: list = []
        super().reset(rng)

    def _update_sensors(self) -> None:
        e = self.strip_lengths() / self.strip_rest - 1.0
        self.strain_log.append((e, self._sensor_dt))
        super()._update_sensors()


class TrunkAdapter(LoopAdapter):
    env_id = ENV_ID
    kind = "trunk"
    nominal = (
        [NominalParam("EI_scale", "1", 0.2, 5.0, 1.0, "bending stiffness / RobotSpec EI"),
         NominalParam("EA_scale", "1", 0.2, 5.0, 1.0, "axial stiffness / RobotSpec EA"),
         NominalParam("gain_scale", "1", 0.2, 5.0, 1.0, "chamber area / RobotSpec")]
        + [NominalParam(f"R0_scale_{j + 1}", "1", 0.2, 5.0, 1.0,
                        f"strip R0 of cut {j + 1} / SensorSpec") for j in range(4)]
        + [NominalParam(f"gauge_scale_{j + 1}", "1", 0.1, 10.0, 1.0,
                        f"strip gauge factor of cut {j + 1} / SensorSpec") for j in range(4)])
    groups = [
        ChannelGroup("frames", "mm", tuple(range(9)), 0.1, dim=3),
        ChannelGroup("strips", "V", tuple(range(9, 21)), SensorSpec().noise_V, dim=1),
    ]
    primary = "frames"

    def __init__(self, robot: tspec.RobotSpec | None = None, cache_size: int = 64):
        if robot is not None and not isinstance(robot, tspec.RobotSpec):
            raise ValueError(f"robot must be a trunk_arm RobotSpec, got {type(robot).__name__}")
        self.robot = robot or tspec.RobotSpec()
        if self.robot.n_segments != 3:
            raise ValueError("the trunk loop adapter expects the 3-segment arm")
        self._cache: OrderedDict = OrderedDict()
        self._cache_size = int(cache_size)

    def base_robot(self):
        return self.robot

    def apply_nominal(self, v: dict) -> tspec.RobotSpec:
        r = self.robot
        for i, s in enumerate(self.robot.segments):
            r = r.replace_segment(i, EI=s.EI * v.get("EI_scale", 1.0),
                                  EA=s.EA * v.get("EA_scale", 1.0),
                                  chamber_area=s.chamber_area * v.get("gain_scale", 1.0))
        return r

    def sensor_spec(self, v: dict) -> SensorSpec:
        s = SensorSpec()
        return SensorSpec(R0_ohm=s.R0_ohm * np.array([v.get(f"R0_scale_{j + 1}", 1.0)
                                                      for j in range(4)]),
                          gauge=s.gauge * np.array([v.get(f"gauge_scale_{j + 1}", 1.0)
                                                    for j in range(4)]),
                          noise_V=s.noise_V)

    # ------------------------------------------------------------------ mechanics
    def _mechanics(self, vals: dict, mech_effects, log):
        digest = hashlib.blake2b(np.ascontiguousarray(log.t, float).tobytes()
                                 + np.ascontiguousarray(log.u, float).tobytes(),
                                 digest_size=16).hexdigest()  # the commands and their times
        key = (digest, tuple(float(vals[k]) for k in MECH),
               tuple((e.name, repr(e.to_dict())) for e in mech_effects))
        if key in self._cache:
            self._cache.move_to_end(key)
            return self._cache[key]
        robot = self.apply_nominal(vals)
        effs = [type(e)(robot, **e.to_dict()) for e in mech_effects]
        sim = _RecordingSim(robot, effs)
        sim.reset(np.random.default_rng(0))
        sim.solve_static()  # at rest: the strips' first update
        P = np.empty((len(log), 9))
        Q = np.empty((len(log), 3, 4))  # frame orientations (w, x, y, z), for simulated logs
        marks = np.empty(len(log), int)  # index of the strip update each row reads
        prev = None
        for k, (t, u) in enumerate(zip(log.t, log.u)):
            if t > sim.t + 1e-12:
                sim.advance(t - sim.t)
            if prev is None or np.any(u != prev):
                sim.command(u)
                prev = u
            sim.solve_static()
            pos, rot = sim.tip_poses()
            P[k] = pos.ravel() * 1e3
            Q[k] = [_quat(R) for R in rot]
            marks[k] = len(sim.strain_log) - 1
        E = np.array([e for e, _ in sim.strain_log])
        dts = np.array([dt for _, dt in sim.strain_log])
        out = (P, E, dts, marks, Q)
        self._cache[key] = out
        if len(self._cache) > self._cache_size:
            self._cache.popitem(last=False)
        return out

    @staticmethod
    def readout(E, dts, G, R0, nonlin=None) -> np.ndarray:
        """Voltages (n_updates, 12) of strip strains E at each update (as TrunkSimulator does)."""
        if nonlin is None:
            return divider_voltage(R0 * (1.0 + G * E))
        nonlin.reset(None)
        dR = np.array([nonlin.response(e, G, dt) for e, dt in zip(E, dts)])
        return divider_voltage(R0 * (1.0 + dR))

    # ---------------------------------------------------------- the loop's interface
    def simulate(self, nominal_values: dict, effects, log) -> np.ndarray:
        """Predicted channels (N, 21): frames mm, strip voltages V."""
        unknown = set(nominal_values) - {p.name for p in self.nominal}
        if unknown:
            raise ValueError(f"unknown nominal parameter(s) {sorted(unknown)} for {ENV_ID}")
        vals = {p.name: float(nominal_values.get(p.name, p.start)) for p in self.nominal}
        mech = [e for e in effects if not type(e).readout_only()]  # Effect.readout_only
        P, E, dts, marks, Q = self._mechanics(vals, mech, log)
        R0, G = self.sensor_spec(vals).per_strip(3)
        V = self.readout(E, dts, G, R0, strip_response(effects))  # as the simulator picks it
        return np.column_stack([P, V[marks]])

    def fitted_robot(self, nominal_values: dict) -> tspec.RobotSpec:
        return self.apply_nominal({p.name: float(nominal_values.get(p.name, p.start))
                                   for p in self.nominal})

    def make_sim(self, nominal_values: dict, effects) -> TrunkSimulator:
        """TrunkSimulator of the fitted arm with the fitted strips (R0, gauge per cut)."""
        vals = {p.name: float(nominal_values.get(p.name, p.start)) for p in self.nominal}
        robot = self.apply_nominal(vals)
        return TrunkSimulator(robot, [type(e)(robot, **e.to_dict()) for e in effects],
                              sensors=self.sensor_spec(vals))

    def simulated_log(self, log, nominal_values: dict, effects) -> TrunkLog:
        """The replay's frame positions and orientations and strip voltages as a TrunkLog."""
        pred = self.simulate(nominal_values, effects, log)
        vals = {p.name: float(nominal_values.get(p.name, p.start)) for p in self.nominal}
        Q = self._mechanics(vals, [e for e in effects if not type(e).readout_only()], log)[4]
        roles = self.robot.tip_sensor_names()
        return TrunkLog(log.t.copy(), log.u.copy(),
                        {r: pred[:, 3 * i:3 * i + 3].copy() for i, r in enumerate(roles)},
                        dict(log.meta), quat={r: Q[:, i].copy() for i, r in enumerate(roles)},
                        voltage=pred[:, 9:21].copy())

    def channel_names(self) -> list[str]:
        return ([f"{r}_{a}" for r in self.robot.tip_sensor_names() for a in "xyz"]
                + [f"v{i + 1}" for i in range(12)])

    def measured(self, log) -> np.ndarray:
        if not isinstance(log, TrunkLog):
            raise ValueError(f"{ENV_ID} needs a TrunkLog (frames and voltages), got "
                             f"{type(log).__name__}")
        roles = self.robot.tip_sensor_names()
        if log.roles != roles:
            raise ValueError(f"{ENV_ID}: log roles {log.roles} are not {roles}")
        return np.column_stack([log.pos[r] for r in roles] + [log.voltage])

    def check_log(self, log) -> None:
        M = self.measured(log)
        if log.u.ndim != 2 or log.u.shape[1] != 12:
            raise ValueError(f"{ENV_ID}: commands must be (N, 12) kPa, got {log.u.shape}")
        if M.shape != (len(log), 21):
            raise ValueError(f"{ENV_ID}: measured channels must be (N, 21), got {M.shape}")
        if np.any(log.u < -1e-9) or np.any(log.u > self.robot.p_max + 1e-9):
            raise ValueError(f"{ENV_ID}: pressures outside [0, {self.robot.p_max}] kPa")
        if np.any(np.diff(log.t) <= 0):
            raise ValueError(f"{ENV_ID}: sample times must increase")
        super().check_log(log)

    def blocks(self, log) -> np.ndarray:
        return log.command_index()

    def noise_floor(self, log) -> dict:
        M = self.measured(log)
        since = log.samples_since_change()
        k = np.nonzero(since[1:] >= 3)[0] + 1
        k = k[since[k - 1] >= 2]
        if len(k) < 5:
            return {g.key: g.sigma for g in self.groups}
        d = M[k] - M[k - 1]
        return {g.key: float(np.sqrt(np.mean(d[:, list(g.columns)] ** 2) / 2))
                for g in self.groups}

    def noise_floor_source(self, log) -> str:
        return "scatter of consecutive samples late in each hold"

    def command_range(self):
        """Chamber pressures in [0, RobotSpec.p_max] kPa; rest 0 kPa (vented)."""
        from ...logcheck import CommandRange

        return CommandRange(0.0, float(self.robot.p_max), "kPa", "pressure",
                            tuple(f"u{i + 1}" for i in range(self.robot.n_chambers)), rest=0.0)

    def load_log(self, path, check_range: bool = True, period: float | None = None) -> TrunkLog:
        """The log at ``path``; ``check_range=False`` leaves the range to softenvs.logcheck;
        ``period`` (s) replaces the time stamps by ``index * period``."""
        return load_trunk_log(path, self.robot.n_chambers,
                              self.robot.p_max if check_range else None, period)

    def synth(self, n_commands: int, seed: int, effects=None, **kw) -> TrunkLog:
        """A trunk log of n_commands holds (seed 003 motifs); see synth.synth."""
        return _synth(n_commands, seed, effects, robot=self.robot, **kw)


__all__ = ["TrunkAdapter"]
