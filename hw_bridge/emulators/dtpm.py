"""Emulator of the DTPM's STM32 servo controller (protocol DT1, ``hw_bridge/dtpm.py``) on a pty.

It clamps pulse widths to its compiled-in limits (``emulate.firmware_min_us``/``firmware_max_us``
of the rig) and echoes them; every applied PWM is commanded to a softenvs ``ScissorSim`` (quasi-static
equilibrium under gravity and the payload: the emulated servos reach their target at once), whose
``encoder_angles()`` READ reports as 12-bit counts (the rig's encoder calibration inverted) and whose
``load_reading()`` (plus ``load_noise_kg`` of noise, kg) as decigrams. ESTOP latches (state ESTOP,
PWM answered NAK ESTOP) until RESUME.

Every received line is recorded in :attr:`DtpmEmulator.received` (:class:`ReceivedDtpmLine`: raw,
verb, seq, the PWM values in us, decode error) and, with ``log_path``, as JSON lines. Framing, NAKs,
the received-lines log and the fault switches (:meth:`inject`: ``drop_replies``, ``garble_replies``,
``bad_crc_replies``, ``partial_replies``, ``nak_crc``, ``delay_s``, ``disconnect_after``) are the
regulator emulator's (:class:`~softenvs.hw.emulators._line.LineDevice`). The reference firmware
``hw_bridge/firmware/dtpm_controller/dtpm_controller.ino`` answers every line the same way.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import linecodec
from ._line import LineDevice

__all__ = ["DtpmEmulator", "ReceivedDtpmLine"]


@dataclass(frozen=True)
class ReceivedDtpmLine:
    t_s: float
    wall_time_s: float
    raw: str
    verb: str | None
    seq: int | None
    values_us: tuple[int, ...] = ()
    error: str | None = None


class DtpmEmulator(LineDevice):
    """The DT1 controller of ``rig`` (a :class:`~softenvs.hw.dtpm.DtpmRig`) on a pty, driven by a ScissorSim."""

    decode = staticmethod(linecodec.decode)
    encode = staticmethod(linecodec.encode)
    record_type = ReceivedDtpmLine
    value_verb = "PWM"
    log_device = "dtpm"

    def __init__(self, rig, *, effects=None, seed: int = 0, load_noise_kg: float = 5e-4,
                 log_path: str | Path | None = None) -> None:
        from softenvs.envs.base import parse_effects
        from softenvs.robots.scissor_dtpm import effects as _effects  # noqa: F401  (registers them)
        from softenvs.robots.scissor_dtpm import spec as dspec
        from softenvs.robots.scissor_dtpm.sim import Measurement, ScissorSim

        super().__init__(log_path=log_path, max_line_bytes=256)
        self.rig = rig
        robot = dspec.RobotSpec()
        self.sim = ScissorSim(robot, parse_effects(effects, robot), Measurement(noise_m=0.0, load_noise_kg=0.0))
        self.sim.reset(np.random.default_rng(seed))
        self._rng = np.random.default_rng(seed + 1)
        self.load_noise_kg = float(load_noise_kg)
        em = rig.emulate
        self.min_us = tuple(em.get("firmware_min_us", rig.min_us))
        self.max_us = tuple(em.get("firmware_max_us", rig.max_us))
        self.state = "IDLE"
        self.applied_us: tuple[int, int] | None = None

    # ------------------------------------------------------------------ device behaviour

    def _execute(self, msg, values, t) -> None:
        verb, seq = msg.verb, msg.seq
        if verb == "PWM":
            if len(values) != 2:
                self.reply("NAK", seq, ["LEN"])
            elif self.state == "ESTOP":
                self.reply("NAK", seq, ["ESTOP"])
            else:
                applied = tuple(min(max(v, lo), hi) for v, lo, hi in zip(values, self.min_us, self.max_us))
                self.sim.command(np.asarray(applied, float))
                self.sim.solve_static()
                self.applied_us, self.state = applied, "RUN"
                self.reply("ACK", seq, applied)
        elif verb == "READ":
            counts = self.rig.counts(self.sim.encoder_angles())
            load = self.sim.load_reading()
            if self.load_noise_kg > 0 and load > 0:
                load += self._rng.normal(0.0, self.load_noise_kg)
            load_dg = int(np.clip(round(load * 1e4), 0, 3500))
            self.reply("ACK", seq, [self.state, int(counts[0]), int(counts[1]), load_dg])
        elif verb == "PING":
            self.reply("ACK", seq, [linecodec.DT1_VERSION, 2, *self.min_us, *self.max_us, self.rig.counts_per_rev])
        elif verb == "ESTOP":
            self.state = "ESTOP"
            self.reply("ACK", seq)
        else:  # RESUME
            if self.state == "ESTOP":
                self.state = "IDLE"
            self.reply("ACK", seq)
