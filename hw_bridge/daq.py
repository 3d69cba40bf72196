"""The trunk rig's DAQ (seed 003: the 12 strip divider voltages), behind one small interface.

Seed 003 reads the strips with a NI USB-6212 at 1000 Hz, and Motive "coordinates all motion capture
data and sensor inputs from the DAQ". Two ways to get the voltages, chosen by ``daq.kind`` in the rig
file (hw_bridge/README.md, "DAQ"):

- ``natnet`` (default): Motive relays the DAQ's analog inputs as a NatNet *device*;
  :class:`NatNetDaq` averages each channel over the frame's samples (1000 Hz / 100 fps = 10).
- ``nidaqmx``: this host reads the DAQ itself through NI's ``nidaqmx`` Python package
  (:class:`NidaqmxDaq`: one task, 12 voltage channels, a finite acquisition of ``samples`` at
  ``rate_hz`` per reading, averaged). **Untested against a device here**: ``nidaqmx`` needs NI's
  NI-DAQmx C runtime, which is not installable on this (Linux, no NI hardware) machine. What is tested
  is everything up to that boundary: rig parsing, the channel and timing configuration handed to
  nidaqmx (:meth:`NidaqmxConfig.channel_specs`, :meth:`NidaqmxConfig.timing`), the scaling and range
  checks (:func:`scale_volts`), and the one-line error when the package or the driver is missing.

Both return volts of strips 1..12 (:meth:`read_volts`), after ``V = gain * V_daq + offset_v`` (a
divider or amplifier between strip and DAQ; gain 1, offset 0 by default). A missing channel raises
``SensorMissing``; a non-finite reading or one outside the channel's input range raises
``DeviceProtocolError`` (a railed input is not a voltage).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import DeviceProtocolError, HardwareError, RigError, SensorMissing

__all__ = ["N_STRIPS", "USB6212_RANGES_V", "TERMINALS", "DaqConfig", "NidaqmxConfig", "DaqDriverMissing", "daq_from_mapping",
           "scale_volts", "NatNetDaq", "NidaqmxDaq", "open_daq"]

N_STRIPS = 12
USB6212_RANGES_V = (0.2, 1.0, 5.0, 10.0)
"""The USB-6212's bipolar analog input ranges (+-V)."""
USB6212_MAX_RATE_S = 400_000.0
"""The USB-6212's aggregate sample rate (samples/s over all channels)."""
TERMINALS = ("RSE", "NRSE", "DIFF", "DEFAULT")
"""nidaqmx.constants.TerminalConfiguration members accepted in the rig file."""
KINDS = ("natnet", "nidaqmx")


class DaqDriverMissing(HardwareError):
    """The ``nidaqmx`` package or NI's NI-DAQmx runtime is not installed on this host."""


@dataclass(frozen=True)
class DaqConfig:
    """NatNet device id of the DAQ in Motive and the device channel (0-based) of strips 1..12."""

    device: int
    channels: tuple[int, ...] = tuple(range(N_STRIPS))


@dataclass(frozen=True)
class NidaqmxConfig:
    """``daq: {kind: nidaqmx, ...}``: NI device name, the ai channel of strips 1..12, terminal
    configuration, input range (+-V), sample rate (Hz per channel), samples averaged per reading,
    read timeout (s), and the linear scale to strip volts (gain, offset V; one or 12 each)."""

    device: str
    channels: tuple[int, ...] = tuple(range(N_STRIPS))
    terminal: str = "RSE"
    range_v: float = 10.0
    rate_hz: float = 1000.0
    samples: int = 10
    timeout_s: float = 1.0
    gain: tuple[float, ...] = (1.0,) * N_STRIPS
    offset_v: tuple[float, ...] = (0.0,) * N_STRIPS
    kind: str = "nidaqmx"

    def channel_specs(self) -> list[dict[str, Any]]:
        """The arguments of ``task.ai_channels.add_ai_voltage_chan`` for strips 1..12, in order
        (``terminal_config`` as the TerminalConfiguration member name)."""
        return [{"physical_channel": f"{self.device}/ai{c}", "name_to_assign_to_channel": f"strip{i + 1}",
                 "terminal_config": self.terminal, "min_val": -self.range_v, "max_val": self.range_v}
                for i, c in enumerate(self.channels)]

    def timing(self) -> dict[str, Any]:
        """The arguments of ``task.timing.cfg_samp_clk_timing``: a finite acquisition per reading."""
        return {"rate": self.rate_hz, "sample_mode": "FINITE", "samps_per_chan": self.samples}


def _numbers(sec, key: str, default: float, lo: float, hi: float) -> tuple[float, ...]:
    v = sec.get(key, default)
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        v = [v] * N_STRIPS
    if (not isinstance(v, (list, tuple)) or len(v) != N_STRIPS
            or any(isinstance(x, bool) or not isinstance(x, (int, float)) or not (math.isfinite(x) and lo <= x <= hi)
                   for x in v)):
        sec.fail(f"must be a number or {N_STRIPS} numbers in [{lo:g}, {hi:g}], got {v!r}", key)
    return tuple(float(x) for x in v)


def daq_from_mapping(src: str, doc: Any):
    """The ``daq`` section of a trunk rig file: a :class:`DaqConfig` (kind natnet) or a :class:`NidaqmxConfig`.

    RigError (one line naming the file and key) for unknown keys, a bad kind, channel list or value.
    """
    from .rig import _int_list, _Section

    kind = doc.get("kind", "natnet") if isinstance(doc, dict) else None
    if kind not in KINDS:
        raise RigError(f"{src}: daq.kind must be one of {', '.join(KINDS)}, got {kind!r}")
    if kind == "natnet":
        dq = _Section(src, "daq", doc, {"kind", "device", "channels"}, {"device"})
        return DaqConfig(dq.integer("device", 0), _int_list(dq, "channels", N_STRIPS, 0, 255, list(range(N_STRIPS))))
    dq = _Section(src, "daq", doc, {"kind", "device", "channels", "terminal", "range_v", "rate_hz", "samples",
                                    "timeout_s", "gain", "offset_v"}, {"device"})
    device = dq.text("device")
    if "/" in device or not device.strip():
        dq.fail(f"must be an NI device name such as Dev1 (the channels are given by number), got {device!r}", "device")
    channels = _int_list(dq, "channels", N_STRIPS, 0, 31, list(range(N_STRIPS)))
    terminal = dq.get("terminal", "RSE")
    if terminal not in TERMINALS:
        dq.fail(f"must be one of {', '.join(TERMINALS)}, got {terminal!r}", "terminal")
    rng = dq.number("range_v", 10.0)
    if rng not in USB6212_RANGES_V:
        dq.fail(f"must be one of the USB-6212's input ranges +-{', +-'.join(f'{r:g}' for r in USB6212_RANGES_V)} V, "
                f"got {rng:g}", "range_v")
    rate = dq.number("rate_hz", 1000.0)
    if rate * N_STRIPS > USB6212_MAX_RATE_S:
        dq.fail(f"{rate:g} Hz x {N_STRIPS} channels exceeds the USB-6212's {USB6212_MAX_RATE_S:g} samples/s", "rate_hz")
    samples = dq.integer("samples", 10, minimum=1)
    timeout = dq.number("timeout_s", 1.0)
    if timeout < samples / rate:
        dq.fail(f"{timeout:g} s is shorter than one reading ({samples} samples at {rate:g} Hz)", "timeout_s")
    gain = _numbers(dq, "gain", 1.0, -1e6, 1e6)
    if any(g == 0 for g in gain):
        dq.fail("a gain of 0 would read every strip as its offset", "gain")
    return NidaqmxConfig(device, channels, terminal, rng, rate, samples, timeout, gain,
                         _numbers(dq, "offset_v", 0.0, -1e3, 1e3))


def scale_volts(samples_v, range_v: float, gain=1.0, offset_v=0.0, *, where: str = "DAQ", channels=None) -> np.ndarray:
    """Strip volts (12,) from raw DAQ samples (12, n) V: per-channel mean, checked, then ``gain * V + offset_v``.

    A channel without samples raises SensorMissing; a non-finite sample or a mean beyond +-``range_v`` (the
    input saturated) raises DeviceProtocolError naming the channel and strip.
    """
    x = np.asarray(samples_v, float)
    x = x.reshape(x.shape[0], -1) if x.ndim >= 1 else x.reshape(1, 1)
    names = list(channels) if channels is not None else list(range(x.shape[0]))
    for i in range(x.shape[0]):
        row = x[i]
        if row.size == 0 or np.all(np.isnan(row)):
            raise SensorMissing(f"{where} channel {names[i]} (strip {i + 1}) returned no samples")
        if not np.all(np.isfinite(row[~np.isnan(row)])):
            raise DeviceProtocolError(f"{where} channel {names[i]} (strip {i + 1}) returned a non-finite sample")
    with np.errstate(all="ignore"):
        mean = np.nanmean(x, axis=1)
    bad = np.flatnonzero(np.abs(mean) > range_v)
    if bad.size:
        i = int(bad[0])
        raise DeviceProtocolError(f"{where} channel {names[i]} (strip {i + 1}) reads {mean[i]:g} V (outside the "
                                  f"+-{range_v:g} V input range)")
    return np.asarray(gain, float) * mean + np.asarray(offset_v, float)


class NatNetDaq:
    """Strip volts from the NatNet device Motive relays the DAQ as (:class:`DaqConfig`: device id, channels)."""

    range_v = 10.0  # the USB-6212's widest input range: Motive does not say which one it set

    def __init__(self, config) -> None:
        self.config = config

    def read_volts(self, frame, where: str = "NatNet") -> np.ndarray:
        dq = self.config
        dev = frame.devices.get(dq.device)
        if dev is None:
            raise SensorMissing(f"{where}: DAQ device {dq.device} absent from frame {frame.frame_number} "
                                f"(devices: {sorted(frame.devices) or 'none'}); is the DAQ enabled in Motive?")
        if dev.shape[0] <= max(dq.channels):
            raise SensorMissing(f"{where}: DAQ device {dq.device} streams {dev.shape[0]} channel(s); the "
                                f"rig reads channel {max(dq.channels)}")
        return scale_volts(dev[list(dq.channels)], self.range_v, where=f"{where} frame {frame.frame_number} DAQ",
                           channels=dq.channels)

    def close(self) -> None:
        pass


def _import_nidaqmx():
    try:
        import nidaqmx
        from nidaqmx import constants, errors
    except ImportError as exc:
        raise DaqDriverMissing(f"daq.kind nidaqmx needs the nidaqmx package (pip install 'nidaqmx>=1,<2'): {exc}") \
            from None
    return nidaqmx, constants, errors


class NidaqmxDaq:
    """Strip volts read by this host from the NI DAQ with ``nidaqmx`` (one finite acquisition per reading).

    Opening creates the task and its 12 channels: without the nidaqmx package or NI's NI-DAQmx runtime it
    raises :class:`DaqDriverMissing` (one line); any other DAQmx error raises HardwareError with DAQmx's
    first line. Untested against a device here (module docstring). ``close()`` releases the task.
    """

    def __init__(self, config: NidaqmxConfig) -> None:
        self.config = config
        self.where = f"NI-DAQmx {config.device}"
        nidaqmx, constants, errors = _import_nidaqmx()
        self._errors = errors
        self._task = None
        try:
            self._task = nidaqmx.Task()
            for spec in config.channel_specs():
                self._task.ai_channels.add_ai_voltage_chan(
                    spec["physical_channel"], name_to_assign_to_channel=spec["name_to_assign_to_channel"],
                    terminal_config=getattr(constants.TerminalConfiguration, spec["terminal_config"]),
                    min_val=spec["min_val"], max_val=spec["max_val"])
            t = config.timing()
            self._task.timing.cfg_samp_clk_timing(t["rate"], sample_mode=constants.AcquisitionType.FINITE,
                                                  samps_per_chan=t["samps_per_chan"])
        except errors.DaqNotFoundError as exc:
            self.close()
            raise DaqDriverMissing(f"{self.where}: NI-DAQmx is not installed on this host (nidaqmx: "
                                   f"{str(exc).splitlines()[0]})") from None
        except errors.Error as exc:
            self.close()
            raise HardwareError(f"{self.where}: {str(exc).splitlines()[0]}") from None

    def read_volts(self, frame=None, where: str | None = None) -> np.ndarray:
        """Acquire ``samples`` per channel now (the mocap ``frame`` is not used) and return strip volts."""
        c = self.config
        try:
            data = self._task.read(number_of_samples_per_channel=c.samples, timeout=c.timeout_s)
        except self._errors.Error as exc:
            raise HardwareError(f"{self.where}: reading failed: {str(exc).splitlines()[0]}") from None
        return scale_volts(np.asarray(data, float).reshape(N_STRIPS, -1), c.range_v, c.gain, c.offset_v,
                           where=self.where, channels=[f"ai{ch}" for ch in c.channels])

    def close(self) -> None:
        task, self._task = self._task, None
        if task is not None:
            try:
                task.close()
            except Exception:
                pass


def open_daq(config):
    """The DAQ reader of a trunk rig's ``daq`` config (``NatNetDaq`` or ``NidaqmxDaq``)."""
    if isinstance(config, NidaqmxConfig):
        return NidaqmxDaq(config)
    return NatNetDaq(config)
