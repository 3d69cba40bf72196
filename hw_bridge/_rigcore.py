"""The core the hardware backends share (seed 000/004 ``HardwareBackend``, trunk, DTPM, PAUL).

:class:`RigBackend`: the clock ``t`` (s since the last reset, monotonic), ``closed``, the context
manager, ``step_dynamic``, and :meth:`RigBackend._guard`, which runs a backend call and on any
failure but a refused command (``CommandError``: nothing was sent) puts the rig in its safe state
(:meth:`RigBackend._after_failure`: vent, or hold for the DTPM) before the exception leaves, a
``HardwareError``'s message then ending with ``[rig NAME, during CALL: <what the safe state did>]``.
:class:`HeldSetpoint`: for the regulator-bridge rigs, re-sending the setpoint so that neither the
host nor the firmware watchdog vents while a command is held, and venting after a failure.
:func:`close_quietly` is the finaliser that closes the devices at interpreter exit. Rig files:
:func:`read_rig_yaml`, :func:`rig_file_env`; emulated rigs: :class:`EmulatedRigBase`.
"""

from __future__ import annotations

import logging
import math
import os
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import yaml

from .errors import HardwareError, RigError
from .safety import CommandError

__all__ = ["RigBackend", "HeldSetpoint", "EmulatedRigBase", "close_quietly", "check_dt", "sleep_until", "read_rig_yaml",
           "rig_file_env"]

log = logging.getLogger(__name__)


def close_quietly(*devices) -> None:
    """Close every device that is not None; a failure is logged (nothing can be raised from a finaliser)."""
    for obj in devices:
        if obj is None:
            continue
        try:
            obj.close()
        except Exception as exc:
            log.error("closing %s failed: %s", type(obj).__name__, exc)


def check_dt(dt) -> float:
    """``dt`` (s) if it is a finite number >= 0, else ValueError."""
    if isinstance(dt, bool) or not isinstance(dt, (int, float)) or not math.isfinite(dt) or dt < 0:
        raise ValueError(f"dt must be a finite number of seconds >= 0, got {dt!r}")
    return dt


def sleep_until(t_end: float) -> None:
    """Sleep until monotonic time ``t_end`` (s), in slices of at most 50 ms."""
    while (left := t_end - time.monotonic()) > 0:
        time.sleep(min(left, 0.05))


class RigBackend:
    """Base of the rig backends. Subclasses set ``rig`` (with ``name``), ``_t0``, ``_closed`` and implement
    ``close()``, ``command(u)``, ``advance(dt)``, ``solve_static()`` and :meth:`_after_failure`."""

    rig: object
    _t0: float
    _closed: bool

    @property
    def t(self) -> float:
        """Seconds since the last reset (monotonic clock)."""
        return time.monotonic() - self._t0

    @property
    def closed(self) -> bool:
        return self._closed

    def step_dynamic(self, u, period: float) -> None:
        """Command ``u``, wait ``period`` s of real time, then read."""
        self.command(u)
        self.advance(period)
        self.solve_static()

    def effect_states(self) -> dict:
        return {}

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        try:
            self.close()
        except Exception as close_exc:
            if exc_type is None:
                raise
            log.error("closing rig %s after %s failed: %s", self.rig.name, exc_type.__name__, close_exc)

    def _after_failure(self) -> str:
        """Put the rig in its safe state after a failure; say what happened (for the error message)."""
        raise NotImplementedError

    @contextmanager
    def _guard(self, what: str):
        """Run a backend call; on any failure but a refused command, reach the safe state and say so."""
        if self._closed:
            raise HardwareError(f"rig {self.rig.name}: the hardware backend is closed ({what})")
        try:
            yield
        except CommandError:
            raise  # nothing was sent
        except HardwareError as exc:
            if "[rig " in str(exc):
                raise  # an inner guard (a call inside a call) reached the safe state and said so
            raise type(exc)(f"{exc} [rig {self.rig.name}, during {what}: {self._after_failure()}]") from None
        except BaseException:
            self._after_failure()
            raise


class HeldSetpoint:
    """Setpoint holding of the regulator-bridge rigs (RB1: seed 000/004 regulators, the trunk's manifold).

    Subclasses set ``nu``, ``commanded``, ``_feed_s`` (longest gap between re-sends, s: see
    :func:`feed_period`) and implement :meth:`_driver` (the :class:`~softenvs.hw.regulator.RegulatorDriver`),
    :meth:`_resend` and :meth:`_vent`; ``_vent_target`` names the device in messages.
    """

    _vent_target = "regulator"
    nu: int
    commanded: np.ndarray
    _feed_s: float
    _last_feed = -math.inf
    _holding = False  # a SET is in force (the host watchdog wants re-sends)
    _watchdog_trips = 0

    def _driver(self):
        raise NotImplementedError

    def _resend(self) -> None:
        """Send ``commanded`` again."""
        raise NotImplementedError

    def _vent_device(self):
        """The object whose ``vent()``/``closed`` vent the rig (None before it is open)."""
        raise NotImplementedError

    @staticmethod
    def feed_period(driver, host_watchdog_s: float | None) -> float:
        """A quarter of the shorter of the firmware and host watchdogs (s), at most 0.25 s."""
        return min(driver.device.watchdog_s / 4.0, (host_watchdog_s or math.inf) / 4.0, 0.25)

    def _hold(self, commanded: np.ndarray) -> None:
        """Book a command just sent: it is held (re-sent while waiting) until the next one or a vent."""
        self.commanded = commanded
        self._holding = True
        self._last_feed = time.monotonic()
        self._watchdog_trips = self._driver().watchdog_trips

    def _release(self) -> None:
        """Nothing held any more (vented): commands are 0 and no re-sends."""
        self.commanded = np.zeros(self.nu)
        self._holding = False

    def _feed(self) -> None:
        """Re-send the setpoint, unless the host watchdog vented since the last command (then raise: a
        stalled control loop must command again, not be re-pressurised behind its back)."""
        if self._holding:
            driver = self._driver()
            if driver.watchdog_trips != self._watchdog_trips:
                raise HardwareError(f"{driver.port}: the host watchdog vented between calls (no command for "
                                    f"{driver.watchdog_s:g} s); command again before waiting")
            self._resend()
        self._last_feed = time.monotonic()

    def _after_failure(self) -> str:
        self._release()
        dev = self._vent_device()
        if dev is None or dev.closed:
            return f"{self._vent_target} closed; the firmware watchdog vents it"
        try:
            dev.vent()
            return "pressures vented"
        except Exception as exc:
            log.error("%s: vent after a failure did not go through: %s", dev.port, exc)
            return f"VENT FAILED ({exc}); the firmware watchdog vents within {self._driver().device.watchdog_s:g} s"


# ---------------------------------------------------------------------------------- rig files

def read_rig_yaml(path: str | Path):
    """The YAML document of a rig file; RigError (one line naming the file) if unreadable or not YAML."""
    path = Path(path)
    try:
        return yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise RigError(f"cannot read rig file {path}: {exc.strerror or exc}") from None
    except yaml.YAMLError as exc:
        raise RigError(f"rig file {path} is not valid YAML: {str(exc).splitlines()[0]}") from None


def rig_file_env(path: str | Path) -> str | None:
    """The ``env:`` a YAML rig file names (None if unreadable or absent: the loader reports those)."""
    try:
        doc = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError):
        return None
    return doc.get("env") if isinstance(doc, dict) else None


class EmulatedRigBase:
    """Start/stop and ``write_rig`` of the emulated rigs (``softenvs-hw emulate``). Subclasses set ``rig``
    (with ``name`` and ``doc``), ``_emulators`` (started in order, stopped in reverse), ``_where``
    (what the written file's header says is emulated) and implement :meth:`_point` (the ports)."""

    rig: object
    _emulators: tuple = ()
    _where = "the devices of rig {name} on a pseudo-terminal and loopback UDP"
    _started = False

    def start(self):
        for dev in self._emulators:
            dev.start()
        self._started = True
        return self

    def stop(self) -> None:
        for dev in reversed(self._emulators):
            dev.stop()
        self._started = False

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    def _point(self, doc: dict) -> None:
        """Point the rig document's device sections at the running emulators (in place)."""
        raise NotImplementedError

    def write_rig(self, path: str | Path) -> Path:
        """Write the rig file with the emulators' ports, atomically; valid while this process serves them."""
        if not self._started:
            raise RuntimeError("start() the emulated rig before writing its rig file")
        doc = dict(self.rig.doc)
        doc["name"] = self.rig.name
        self._point(doc)
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.tmp")
        header = (f"# written by softenvs-hw emulate (pid {os.getpid()}): {self._where.format(name=self.rig.name)}; "
                  "valid while that process runs\n")
        tmp.write_text(header + yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
        os.replace(tmp, path)
        return path
