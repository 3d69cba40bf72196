"""ScissorDTPM-v0 in the generic measurement loop (softenvs.loop.generic).

Channels (N, 5), one sample per held PWM command (seed 002 protocol, synth.py): platform
midpoint X, Y (mm, frame {B}; motion capture), encoder angles theta1, theta2 (deg), gravity
sensor load (g). Residual weights (``ChannelGroup.sigma``), the rig's stated noise:

- platform: 0.1 mm per axis (sim.NOISE_M), reported as the RMS of the planar
  error norm (dim 2);
- encoders: 0.0254 deg, the RMS of a uniform error over one count of the 12-bit encoder
  (360 / 4096 / sqrt 12 deg, seed 002 Section III-A);
- load: 0.5 g (sim.LOAD_NOISE_KG).

Nominal parameters (physical, fitted on every log):

- ``platform_dx_mm``, ``platform_dy_mm``: offset of the motion-capture frame's origin from A1
  (mm, along X and Y of {B}); added to the predicted platform position;
- ``servo1_offset_deg``, ``servo2_offset_deg``: horn mounting offset of each servo (deg): the
  shaft sits at the encoder-frame angle plus the offset, so the platform moves by it while the
  encoder (which the servo loop holds at the target) does not;

Not fitted: the servo stiffness (RobotSpec.servo_kp) and the link masses. They only set the
droop under the mechanism's weight (about 0.15 mm at the platform, the size of the motion-capture
noise): a ``servo_kp_scale`` in [0.2, 5] fitted to 0.62 on an 18-command nominal log without a
flag, i.e. it fitted noise, and every extra mechanical parameter costs a full replay per Jacobian.

Replay (as synth.synth does it): the commands are split into the protocol's six consecutive load
blocks (``np.array_split``, loads synth.LOADS_KG); each block starts a fresh ``OffsetScissorSim``
(the ScissorSim with the horn offsets, also what ``gym.make(..., model=FILE)`` runs) at the home
pose; each command is sent, held and solved statically, then read noise-free. The loads are
carried only when ``payload`` is in the model: its ``mass_kg`` is then the load of the heaviest
block (300 g in the protocol) and block b carries ``mass_kg * LOADS_KG[b] / LOADS_KG[-1]`` (the
protocol's weights in their proportions; 0.30 kg recovers the schedule). The mechanics (platform,
shaft angles, load) depend on the offsets, the stiffness and the effects only; they are cached per
parameter set, and the frame offsets are added afterwards, so fitting them costs no physics.

Split blocks: every command is its own block (one sample each), so the held-out part is the last
commands of the log (the heaviest load blocks). Noise floor: one sample per command gives no
repeated states, so the platform's floor is its stated noise (0.1 mm); the load's is the scatter
of consecutive readings within a load block (RMS of their difference / sqrt 2; 0 where the sensor
reads a constant, e.g. no load); the encoders' is a count's uniform RMS where the readings lie on
the 12-bit count grid, and 0 where they are continuous (a noise-free encoder).
"""

from __future__ import annotations

import hashlib
from collections import OrderedDict

import numpy as np

from ...loop.generic import ChannelGroup, LoopAdapter, NominalParam
from . import kinematics as K
from . import spec as dspec
from .logfile import load_scissor_log
from .sim import LOAD_NOISE_KG, NOISE_M, ScissorSim, default_measurement
from .logfile import ENV_ID, ScissorLog
from .synth import LOADS_KG
from .synth import synth as _synth

ENC_STEP_DEG = 360.0 / 4096  # one count of the 12-bit encoder (deg)
MECH = ("servo1_offset_deg", "servo2_offset_deg")


class OffsetScissorSim(ScissorSim):
    """ScissorSim with the loop's fitted offsets: servo horn offsets ``horn_offset_rad`` (the
    shaft sits at the encoder-frame target plus the offset; the encoders report the shaft minus
    it) and the motion-capture origin ``frame_offset_m`` (X, Y of {B}, added to the platform
    position). What ``gym.make("ScissorDTPM-v0", model=FILE)`` runs."""

    def __init__(self, robot, effects=(), measurement=None, horn_offset_rad=(0.0, 0.0),
                 frame_offset_m=(0.0, 0.0)):
        self.horn_offset = np.asarray(horn_offset_rad, float).reshape(2)
        self.frame_offset = np.asarray(frame_offset_m, float).reshape(2)
        super().__init__(robot, effects, measurement)

    def command(self, pwm) -> None:
        super().command(pwm)
        self.target = self.target + self.horn_offset

    def platform_position(self) -> np.ndarray:
        return super().platform_position() + self.frame_offset

    def encoder_angles(self) -> np.ndarray:
        return self._encode(self.servo_angles() - self.horn_offset)  # in the encoder's frame


class DtpmAdapter(LoopAdapter):
    env_id = ENV_ID
    kind = "dtpm"
    nominal = [
        NominalParam("platform_dx_mm", "mm", -20.0, 20.0, 0.0,
                     "motion-capture origin offset from A1 along X of {B}"),
        NominalParam("platform_dy_mm", "mm", -20.0, 20.0, 0.0,
                     "motion-capture origin offset from A1 along Y of {B}"),
        NominalParam("servo1_offset_deg", "deg", -3.0, 3.0, 0.0,
                     "servo 1 horn offset: shaft angle minus encoder-frame angle", (0,)),
        NominalParam("servo2_offset_deg", "deg", -3.0, 3.0, 0.0,
                     "servo 2 horn offset: shaft angle minus encoder-frame angle", (1,)),
    ]
    groups = [
        ChannelGroup("platform", "mm", (0, 1), NOISE_M * 1e3, dim=2),
        ChannelGroup("encoders", "deg", (2, 3), ENC_STEP_DEG / np.sqrt(12.0), dim=1),
        ChannelGroup("load", "g", (4,), LOAD_NOISE_KG * 1e3, dim=1),
    ]
    primary = "platform"

    def __init__(self, robot: dspec.RobotSpec | None = None, cache_size: int = 64):
        if robot is not None and not isinstance(robot, dspec.RobotSpec):
            raise ValueError(f"robot must be a scissor_dtpm RobotSpec, got {type(robot).__name__}")
        self.robot = robot or dspec.RobotSpec()
        self._cache: OrderedDict = OrderedDict()
        self._cache_size = int(cache_size)

    def base_robot(self):
        return self.robot

    # ------------------------------------------------------------------ mechanics
    def _mechanics(self, vals: dict, effects, log, collect: list | None = None) -> np.ndarray:
        """Noise-free (N, 5): platform X, Y (mm, no frame offset), encoders (deg), load (g).
        collect: a list that receives every effect instance the replay ran (uncached)."""
        digest = hashlib.blake2b(np.ascontiguousarray(log.u, float).tobytes(),
                                 digest_size=16).hexdigest()
        key = (digest, tuple(float(vals[k]) for k in MECH),
               tuple((e.name, repr(e.to_dict())) for e in effects))
        if key in self._cache and collect is None:
            self._cache.move_to_end(key)
            return self._cache[key]
        robot = self.robot
        off = np.deg2rad([vals["servo1_offset_deg"], vals["servo2_offset_deg"]])
        n = len(log)
        out = np.zeros((n, 5))
        # without a per-block load (Effect.load_param) or a state (Effect.stateful: it restarts
        # with each block at home) the equilibria do not depend on the path (each static solve
        # starts from the rigid pose), so one sim replays the whole log
        per_block = any(type(e).load_param is not None or type(e).stateful() for e in effects)
        sim = None
        for b, idx in enumerate(np.array_split(np.arange(n), len(LOADS_KG))):
            if len(idx) == 0:
                continue
            if sim is None or per_block:  # a fresh sim at the home pose (its __init__ resets)
                effs = []
                for e in effects:
                    params = dict(e.to_dict())
                    load = type(e).load_param
                    if load is not None:  # the heaviest block's load, scaled to block b
                        params[load] = float(e[load]) * LOADS_KG[b] / LOADS_KG[-1]
                    effs.append(type(e)(robot, **params))
                sim = OffsetScissorSim(robot, effs, horn_offset_rad=off)  # home, offset
                if collect is not None:
                    collect.extend(effs)
            for i in idx:
                sim.command(log.u[i])
                sim.advance(2.0)  # the protocol's hold (no dtpm effect evolves in time)
                p, enc, m = sim.measure(noise=False)
                out[i] = np.r_[p * 1e3, np.rad2deg(enc), m * 1e3]
        self._cache[key] = out
        if len(self._cache) > self._cache_size:
            self._cache.popitem(last=False)
        return out

    # ---------------------------------------------------------- the loop's interface
    def simulate(self, nominal_values: dict, effects, log) -> np.ndarray:
        """Predicted channels (N, 5): platform X, Y mm, encoders deg, load g."""
        unknown = set(nominal_values) - {p.name for p in self.nominal}
        if unknown:
            raise ValueError(f"unknown nominal parameter(s) {sorted(unknown)} for {ENV_ID}")
        vals = {p.name: float(nominal_values.get(p.name, p.start)) for p in self.nominal}
        out = self._mechanics(vals, list(effects), log).copy()
        out[:, 0] += vals["platform_dx_mm"]
        out[:, 1] += vals["platform_dy_mm"]
        return out

    def switch_values(self, nominal_values: dict, effects, log) -> dict:
        """{(effect, param): values} from a replay of the log's blocks (each block runs its own
        effect instances)."""
        vals = {p.name: float(nominal_values.get(p.name, p.start)) for p in self.nominal}
        ran: list = []
        self._mechanics(vals, list(effects), log, collect=ran)
        out: dict = {}
        for e in ran:
            for pn, v in e.switch_values().items():
                out.setdefault((e.name, pn), []).append(np.asarray(v, float).ravel())
        return {k: np.concatenate(v) for k, v in out.items()}

    def fitted_robot(self, nominal_values: dict) -> dspec.RobotSpec:
        return self.robot  # the nominal parameters are offsets, not spec values

    def make_sim(self, nominal_values: dict, effects) -> OffsetScissorSim:
        """The DTPM with the fitted horn offsets and motion-capture origin; ``payload``'s
        mass_kg is carried as it is (the heaviest block's load of the protocol)."""
        v = {p.name: float(nominal_values.get(p.name, p.start)) for p in self.nominal}
        return OffsetScissorSim(self.robot, [type(e)(self.robot, **e.to_dict()) for e in effects],
                                default_measurement(),
                                horn_offset_rad=np.deg2rad([v["servo1_offset_deg"],
                                                            v["servo2_offset_deg"]]),
                                frame_offset_m=1e-3 * np.array([v["platform_dx_mm"],
                                                                v["platform_dy_mm"]]))

    def simulated_log(self, log, nominal_values: dict, effects) -> ScissorLog:
        """Platform X, Y (Z 0: the platform moves in the XY plane), encoders and load replayed;
        other channels of the log are left out."""
        pred = self.simulate(nominal_values, effects, log)
        pos = np.column_stack([pred[:, :2], np.zeros(len(log))])
        meta = dict(log.meta)
        sim = {"theta1_enc_deg": pred[:, 2].copy(), "theta2_enc_deg": pred[:, 3].copy(),
               "load_g": pred[:, 4].copy()}
        order = [n for n in log.channels if n in sim]  # the log's column order
        return ScissorLog(log.t.copy(), log.u.copy(), {"platform": pos}, meta,
                          channels={n: sim[n] for n in order + [n for n in sim
                                                                if n not in order]})

    def channel_names(self) -> list[str]:
        return ["platform_x", "platform_y", "theta1_enc", "theta2_enc", "load"]

    def measured(self, log) -> np.ndarray:
        if not isinstance(log, ScissorLog):
            raise ValueError(f"{ENV_ID} needs a ScissorLog (platform, encoders, load), got "
                             f"{type(log).__name__}")
        if "platform" not in log.pos:
            raise ValueError(f"{ENV_ID}: the log has no platform positions")
        miss = [c for c in ("theta1_enc_deg", "theta2_enc_deg", "load_g") if c not in log.channels]
        if miss:
            raise ValueError(f"{ENV_ID}: the log lacks channel(s) {miss}")
        ch = log.channels
        return np.column_stack([log.pos["platform"][:, :2], ch["theta1_enc_deg"],
                                ch["theta2_enc_deg"], ch["load_g"]])

    def check_log(self, log) -> None:
        M = self.measured(log)
        if log.u.ndim != 2 or log.u.shape[1] != 2:
            raise ValueError(f"{ENV_ID}: commands must be (N, 2) PWM us, got {log.u.shape}")
        if np.any(log.u < K.PWM_MIN - 1e-9) or np.any(log.u > K.PWM_MAX + 1e-9):
            raise ValueError(f"{ENV_ID}: PWM commands outside [{K.PWM_MIN}, {K.PWM_MAX}] us")
        if np.any(np.diff(log.t) <= 0):
            raise ValueError(f"{ENV_ID}: sample times must increase")
        if M.shape[0] < 2 * len(LOADS_KG):
            raise ValueError(f"{ENV_ID}: a log needs at least {2 * len(LOADS_KG)} commands (two "
                             f"per load block), got {M.shape[0]}")
        super().check_log(log)

    def blocks(self, log) -> np.ndarray:
        return np.arange(len(log))

    def noise_floor(self, log) -> dict:
        M = self.measured(log)
        n = len(log)
        d = []
        for idx in np.array_split(np.arange(n), len(LOADS_KG)):
            if len(idx) >= 2:
                d.append(np.diff(M[idx, 4]))
        d = np.concatenate(d) if d else np.zeros(0)
        load = float(np.sqrt(np.mean(d**2) / 2)) if len(d) else self.groups[2].sigma
        enc = M[:, 2:4] / ENC_STEP_DEG
        on_grid = bool(np.all(np.abs(enc - np.round(enc)) < 1e-3))
        return {"platform_mm": self.groups[0].sigma,
                "encoders_deg": ENC_STEP_DEG / np.sqrt(12.0) if on_grid else 0.0,
                "load_g": load}

    def noise_floor_source(self, log) -> str:
        return ("platform: stated motion-capture noise (one sample per command); load: scatter "
                "within load blocks; encoders: count grid of the readings")

    def command_range(self):
        """Servo pulse widths in [PWM_MIN, PWM_MAX] us (eq. 8's range); every width acts."""
        from ...logcheck import CommandRange

        return CommandRange(float(K.PWM_MIN), float(K.PWM_MAX), "us", "pulse width",
                            ("u1", "u2"), rest=None)

    def load_log(self, path, check_range: bool = True, period: float | None = None
                 ) -> ScissorLog:
        """The log at ``path``; ``check_range=False`` leaves the range to softenvs.logcheck;
        ``period`` (s) replaces the time stamps by ``index * period``."""
        return load_scissor_log(path, (K.PWM_MIN, K.PWM_MAX) if check_range else None, period)

    def synth(self, n_commands: int, seed: int, effects=None, **kw) -> ScissorLog:
        """A seed-002-protocol log of n_commands held PWM pairs; see synth.synth."""
        return _synth(n_commands, seed, effects, robot=self.robot, **kw)


__all__ = ["DtpmAdapter"]
