"""PaulSegment-v0 in the generic measurement loop (softenvs.loop.generic).

Channels (N, 6): tip x, y, z (mm, base frame, camera) and cord voltages v1..v3 (V). Residual
weights (noise scale per channel, ``ChannelGroup.sigma``): the robot's nominal sensor noise,
camera 0.5 mm per axis (``RobotSpec.camera_noise_m``) and INA 5 mV (``SensorSpec.noise_v``), so
a weighted score of 1 means "right up to the sensor noise"; both groups weigh the same.

Nominal parameters (factors on the RobotSpec values, 1 = as specified):

- ``EI_scale``: bending stiffness of the soft body (tip deflection per bladder moment);
- ``EA_scale``: axial stiffness (stretch under the bladders' push and the hanging weight);
- ``gain_scale``: bladder end area (pressure -> bending moment and axial push);
- ``valve_scale``: inlet sonic conductance (valve time -> air mass -> pressure);
- ``gauge_scale``: the cords' negative piezoresistive gauge factor (strain -> resistance drop);
- ``r_free_scale``: the cords' free resistance (sets the voltage at a given strain).

Replay: the log's commands are sent in order to a fresh PaulSimulator, each held ``hold_s``
(log sidecar, else the row spacing) and read at the end of the hold, noise-free. A log that
records its load (PaulLog.load, seed 001's load tests) passes it to the simulator row by row;
only ``payload`` acts on it, the nominal model ignores it.

Split blocks: a protocol point (full-deflation row + the inflation row after it); a log without
deflation rows falls back to one block per command. Noise floor: the deflation rows all return
the segment to the same vented rest, so the scatter between consecutive deflation rows (their
difference's RMS / sqrt 2, per channel) is the measurement noise; with fewer than 5 such pairs
the nominal sensor noise is used; pairs across a change of the recorded load are skipped.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ...loop.generic import ChannelGroup, LoopAdapter, NominalParam
from . import spec as pspec
from .logfile import load_paul_log
from .sim import PaulSimulator
from .logfile import ENV_ID, PaulLog
from .synth import synth as _synth

_R = pspec.RobotSpec()


class PaulAdapter(LoopAdapter):
    env_id = ENV_ID
    kind = "paul"
    nominal = [
        NominalParam("EI_scale", "1", 0.2, 5.0, 1.0, "bending stiffness / RobotSpec EI"),
        NominalParam("EA_scale", "1", 0.2, 5.0, 1.0, "axial stiffness / RobotSpec EA"),
        NominalParam("gain_scale", "1", 0.2, 5.0, 1.0, "bladder end area / RobotSpec"),
        NominalParam("valve_scale", "1", 0.2, 5.0, 1.0,
                     "inlet valve sonic conductance / RobotSpec"),
        NominalParam("gauge_scale", "1", 0.2, 5.0, 1.0, "cord gauge factor / RobotSpec"),
        NominalParam("r_free_scale", "1", 0.5, 2.0, 1.0, "cord free resistance / RobotSpec"),
    ]
    groups = [
        ChannelGroup("tip", "mm", (0, 1, 2), _R.camera_noise_m * 1e3, dim=3),
        ChannelGroup("sensors", "V", (3, 4, 5), _R.sensors.noise_v, dim=1),
    ]
    primary = "tip"

    def __init__(self, robot: pspec.RobotSpec | None = None):
        if robot is not None and not isinstance(robot, pspec.RobotSpec):
            raise ValueError(f"robot must be a paul_segment RobotSpec, got {type(robot).__name__}")
        self.robot = robot or pspec.RobotSpec()

    def base_robot(self):
        return self.robot

    def apply_nominal(self, values: dict) -> pspec.RobotSpec:
        r = self.robot
        sg = r.segment
        seg = dataclasses.replace(sg, EI=sg.EI * values.get("EI_scale", 1.0),
                                  EA=sg.EA * values.get("EA_scale", 1.0),
                                  bladder_area=sg.bladder_area * values.get("gain_scale", 1.0))
        pn = dataclasses.replace(r.pneumatics,
                                 inlet_conductance=r.pneumatics.inlet_conductance
                                 * values.get("valve_scale", 1.0))
        se = dataclasses.replace(r.sensors, gauge=r.sensors.gauge * values.get("gauge_scale", 1.0),
                                 r_free=r.sensors.r_free * values.get("r_free_scale", 1.0))
        return r.replace(segment=seg, pneumatics=pn, sensors=se)

    # ---------------------------------------------------------------- the loop's interface
    def simulate(self, nominal_values: dict, effects, log) -> np.ndarray:
        """Predicted channels (N, 6): tip mm, voltages V, replaying the log's valve times."""
        unknown = set(nominal_values) - {p.name for p in self.nominal}
        if unknown:
            raise ValueError(f"unknown nominal parameter(s) {sorted(unknown)} for {ENV_ID}")
        sim = self.make_sim(nominal_values, effects)
        hold = float(log.meta.get("hold_s", np.median(np.diff(log.t)) if len(log) > 1 else 2.5))
        out = np.empty((len(log), 6))
        load = getattr(log, "load", None)  # the recorded load; only payload acts on it
        for k, u in enumerate(log.u):
            if load is not None:
                sim.set_load(load[k])
            sim.command(u)
            sim.settle(hold)
            out[k, :3] = sim.tip_poses()[0][0] * 1e3
            out[k, 3:] = sim.read_sensors(noise=False)
        return out

    def fitted_robot(self, nominal_values: dict) -> pspec.RobotSpec:
        return self.apply_nominal({p.name: float(nominal_values.get(p.name, p.start))
                                   for p in self.nominal})

    def make_sim(self, nominal_values: dict, effects) -> PaulSimulator:
        """PaulSimulator of the fitted robot; the effects are rebuilt on it."""
        robot = self.fitted_robot(nominal_values)
        return PaulSimulator(robot, [type(e)(robot, **e.to_dict()) for e in effects])

    def simulated_log(self, log, nominal_values: dict, effects) -> PaulLog:
        pred = self.simulate(nominal_values, effects, log)
        return PaulLog(log.t.copy(), log.u.copy(), {"tip": pred[:, :3].copy()},
                       dict(log.meta), volts=pred[:, 3:6].copy())

    def channel_names(self) -> list[str]:
        return ["tip_x", "tip_y", "tip_z", "v1", "v2", "v3"]

    def measured(self, log) -> np.ndarray:
        if not isinstance(log, PaulLog):
            raise ValueError(f"{ENV_ID} needs a PaulLog (tip and voltages), got "
                             f"{type(log).__name__}")
        return np.column_stack([log.pos["tip"], log.volts])

    def check_log(self, log) -> None:
        M = self.measured(log)
        if log.u.ndim != 2 or log.u.shape[1] != 3:
            raise ValueError(f"{ENV_ID}: commands must be (N, 3) valve times, got {log.u.shape}")
        if M.shape != (len(log), 6):
            raise ValueError(f"{ENV_ID}: measured channels must be (N, 6), got {M.shape}")
        if np.any(np.abs(log.u) > self.robot.t_max_ms + 1e-9):
            raise ValueError(f"{ENV_ID}: valve times outside +-{self.robot.t_max_ms} ms")
        super().check_log(log)

    def _deflation(self, log) -> np.ndarray:
        return np.all(log.u <= -self.robot.t_max_ms + 1e-9, axis=1)

    def blocks(self, log) -> np.ndarray:
        d = self._deflation(log)
        if d.sum() < 2:
            return log.command_index()
        b = np.cumsum(d)
        return b - 1 if d[0] else b

    def noise_floor(self, log) -> dict:
        """Per-channel noise of each group (mm per axis, V) from repeated deflation rows."""
        M = self.measured(log)
        k = np.nonzero(self._deflation(log))[0]
        if len(k) < 6:
            return {g.key: g.sigma for g in self.groups}
        d = np.diff(M[k], axis=0)
        load = getattr(log, "load", None)
        if load is not None:  # pairs under the same recorded load only
            d = d[np.diff(load[k]) == 0]
        return {g.key: float(np.sqrt(np.mean(d[:, list(g.columns)] ** 2) / 2))
                for g in self.groups}

    def noise_floor_source(self, log) -> str:
        n = int(self._deflation(log).sum())
        if n < 6:
            return "nominal sensor noise (fewer than 6 deflation rows)"
        return (f"scatter of {n} repeated full-deflation rows (an upper bound where the rest "
                "reading is not repeatable, e.g. sensor hysteresis)")

    def command_range(self):
        """Signed valve times in [-t_max, t_max] ms (> 0 inlet); rest 0: no inlet opening."""
        from ...logcheck import CommandRange

        return CommandRange(-self.robot.t_max_ms, self.robot.t_max_ms, "ms", "valve time",
                            ("u1", "u2", "u3"), rest=0.0)

    def load_log(self, path, check_range: bool = True, period: float | None = None) -> PaulLog:
        """The log at ``path``; ``check_range=False`` leaves the range to softenvs.logcheck;
        ``period`` (s) replaces the time stamps by ``index * period``."""
        return load_paul_log(path, self.robot.t_max_ms if check_range else None, period)

    def synth(self, n_commands: int, seed: int, effects=None, **kw) -> PaulLog:
        """A PAUL protocol log (2 rows per command: deflation, inflation); see synth.synth."""
        return _synth(n_commands, seed, effects, **kw)


__all__ = ["PaulAdapter"]
