"""Exceptions raised by the hardware drivers.

Every message is one line that names the port and what failed, so a log of a
failed experiment says what happened without a traceback.

    HardwareError            base of everything a device or its link can do wrong
    ├── DeviceTimeout        no (complete) reply within the timeout, after the retries
    ├── DeviceDisconnected   the serial port vanished or cannot be opened
    ├── DeviceProtocolError  replies kept arriving garbled (bad CRC, cut short, NAK CRC)
    ├── DeviceRejected       the device understood the command and refused it
    │   └── EStopLatched     the regulator bridge is latched in emergency stop
    ├── DeviceMismatch       the firmware does not match the rig file (channels, limits)
    ├── SensorMissing        a tracker sensor named in the rig file is not seen (never stale data)
    └── NotAtRest            the regulators did not vent within the rig's timeout

A rig file that cannot be used raises :class:`RigError` (a ``ValueError``: the
file, not the device, is at fault); its message names the file and the key.

Malformed lines themselves raise :class:`softenvs.hw.protocol.ProtocolError`, and
invalid pressure commands raise :class:`softenvs.hw.safety.CommandError`; both
are ``ValueError`` because the caller, not the device, is at fault.
"""

from __future__ import annotations

__all__ = [
    "HardwareError",
    "DeviceTimeout",
    "DeviceDisconnected",
    "DeviceProtocolError",
    "DeviceRejected",
    "EStopLatched",
    "DeviceMismatch",
    "SensorMissing",
    "NotAtRest",
    "RigError",
]


class HardwareError(RuntimeError):
    """Base class of device and link failures."""


class DeviceTimeout(HardwareError):
    """No complete, valid reply arrived within ``timeout_s`` on any attempt."""


class DeviceDisconnected(HardwareError):
    """The serial port could not be opened, or it disappeared while in use."""


class DeviceProtocolError(HardwareError):
    """Replies arrived but stayed invalid (checksum, framing, NAK CRC) on every attempt."""


class DeviceRejected(HardwareError):
    """The device answered with a refusal (``NAK <reason>`` or NDI ``ERRORxx``)."""


class EStopLatched(DeviceRejected):
    """The regulator bridge is in emergency stop; call ``resume()`` deliberately to leave it."""


class DeviceMismatch(HardwareError):
    """The connected firmware disagrees with the rig file (channel count, compiled-in limits)."""


class SensorMissing(HardwareError):
    """A tracker sensor of the rig file is reported MISSING/DISABLED or absent, or its frames froze."""


class NotAtRest(HardwareError):
    """After a vent, the measured chamber pressures stayed above the rig's tolerance."""


class RigError(ValueError):
    """A rig file that is missing, unreadable or inconsistent; the one-line message names file and key."""
