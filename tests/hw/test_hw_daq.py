"""The trunk rig's DAQ interface (hw_bridge/daq.py): rig parsing, NI-DAQmx channel configuration, scaling, and
the one-line errors when nidaqmx or NI's runtime is missing. The NI path itself is not run against a device
(NI-DAQmx is not installable here); nothing below mocks the driver."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from softenvs.hw.daq import DaqDriverMissing, NatNetDaq, NidaqmxConfig, NidaqmxDaq, scale_volts
from softenvs.hw.errors import DeviceProtocolError, RigError, SensorMissing
from softenvs.hw.trunk import DaqConfig, TrunkEmulatedRig, TrunkHardwareBackend, load_trunk_rig

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ROOT / "hw_bridge" / "rigs" / "truby2020.yaml"
NI = {"kind": "nidaqmx", "device": "Dev2", "channels": [3, 2, 1, 0, 4, 5, 6, 7, 8, 9, 10, 11], "terminal": "DIFF",
      "range_v": 5.0, "rate_hz": 2000.0, "samples": 20, "timeout_s": 0.5, "gain": 2.0,
      "offset_v": [0.1] * 12}


def _rig(tmp_path, daq: dict, name="rig.yaml") -> Path:
    doc = yaml.safe_load(SHIPPED.read_text())
    doc["daq"] = daq
    path = tmp_path / name
    path.write_text(yaml.safe_dump(doc))
    return path


def _nidaqmx_missing() -> bool:
    try:
        import nidaqmx
        from nidaqmx.system import System

        System.local().driver_version
    except ImportError:
        return True
    except nidaqmx.errors.DaqNotFoundError:
        return True
    return False


def test_rig_selects_the_daq_kind(tmp_path):
    shipped = load_trunk_rig(SHIPPED)
    assert isinstance(shipped.daq, DaqConfig) and shipped.daq.device == 1  # kind natnet is the default
    explicit = load_trunk_rig(_rig(tmp_path, {"kind": "natnet", "device": 4}, "n.yaml")).daq
    assert isinstance(explicit, DaqConfig) and explicit.device == 4 and explicit.channels == tuple(range(12))
    ni = load_trunk_rig(_rig(tmp_path, NI)).daq
    assert isinstance(ni, NidaqmxConfig)
    assert (ni.device, ni.channels[:4], ni.terminal, ni.range_v, ni.rate_hz, ni.samples, ni.timeout_s) == \
        ("Dev2", (3, 2, 1, 0), "DIFF", 5.0, 2000.0, 20, 0.5)
    assert ni.gain == (2.0,) * 12 and ni.offset_v == (0.1,) * 12
    shipped_ni = yaml.safe_load((ROOT / "hw_bridge" / "rigs" / "truby2020-nidaqmx.yaml").read_text())
    assert isinstance(load_trunk_rig(ROOT / "hw_bridge" / "rigs" / "truby2020-nidaqmx.yaml").daq, NidaqmxConfig)
    assert shipped_ni["daq"]["kind"] == "nidaqmx"


@pytest.mark.parametrize("change, words", [
    ({"kind": "labview"}, "daq.kind must be one of natnet, nidaqmx"),
    ({"terminal": "SINGLE"}, "daq.terminal"),
    ({"range_v": 3.0}, "input ranges"),
    ({"rate_hz": 40000.0}, "400000 samples/s"),
    ({"channels": list(range(11))}, "daq.channels"),
    ({"channels": [0] * 12}, "daq.channels"),
    ({"device": "Dev1/ai0"}, "NI device name"),
    ({"timeout_s": 0.001}, "shorter than one reading"),
    ({"gain": 0.0}, "gain of 0"),
    ({"offset_v": [0.0] * 11}, "daq.offset_v"),
    ({"samples": 0}, "daq.samples"),
    ({"bits": 16}, "bits"),
])
def test_bad_nidaqmx_sections_fail_in_one_line(tmp_path, change, words):
    with pytest.raises(RigError) as exc:
        load_trunk_rig(_rig(tmp_path, {**NI, **change}))
    msg = str(exc.value)
    assert words in msg and "\n" not in msg and "rig.yaml" in msg


def test_channel_and_timing_configuration_handed_to_nidaqmx():
    from nidaqmx.constants import AcquisitionType, TerminalConfiguration

    cfg = NidaqmxConfig("Dev2", (3, 2, 1, 0, 4, 5, 6, 7, 8, 9, 10, 11), "DIFF", 5.0, 2000.0, 20, 0.5)
    specs = cfg.channel_specs()
    assert [s["physical_channel"] for s in specs[:4]] == ["Dev2/ai3", "Dev2/ai2", "Dev2/ai1", "Dev2/ai0"]
    assert [s["name_to_assign_to_channel"] for s in specs] == [f"strip{i}" for i in range(1, 13)]
    assert all(s["min_val"] == -5.0 and s["max_val"] == 5.0 for s in specs)
    assert getattr(TerminalConfiguration, specs[0]["terminal_config"]) is TerminalConfiguration.DIFF
    t = cfg.timing()
    assert getattr(AcquisitionType, t["sample_mode"]) is AcquisitionType.FINITE
    assert (t["rate"], t["samps_per_chan"]) == (2000.0, 20)  # 20 samples at 2 kHz: a 10 ms reading


def test_scaling_and_range_checks():
    raw = np.tile(np.linspace(1.0, 2.0, 12)[:, None], (1, 10))
    raw[:, ::2] += 0.05  # ripple that the mean removes
    raw[:, 1::2] -= 0.05
    V = scale_volts(raw, 10.0, gain=np.full(12, 2.0), offset_v=np.full(12, 0.1))
    np.testing.assert_allclose(V, 2.0 * np.linspace(1.0, 2.0, 12) + 0.1)
    with pytest.raises(DeviceProtocolError, match=r"channel ai4 \(strip 5\) reads 5.5 V \(outside the \+-5 V"):
        bad = raw.copy()
        bad[4] = 5.5
        scale_volts(bad, 5.0, channels=[f"ai{c}" for c in range(12)])
    with pytest.raises(SensorMissing, match=r"strip 3\) returned no samples"):
        bad = raw.copy()
        bad[2] = np.nan
        scale_volts(bad, 10.0)
    with pytest.raises(DeviceProtocolError, match="non-finite"):
        bad = raw.copy()
        bad[0, 3] = np.inf
        scale_volts(bad, 10.0)


def test_natnet_daq_reads_the_frame_device():
    from softenvs.hw.natnet import NatNetFrame

    cfg = DaqConfig(3, tuple(range(11, -1, -1)))
    frame = NatNetFrame(5, {}, {3: np.arange(12.0)[:, None] * np.ones((1, 4)) / 2})
    np.testing.assert_allclose(NatNetDaq(cfg).read_volts(frame), np.arange(11, -1, -1) / 2)
    with pytest.raises(SensorMissing, match="DAQ device 3 absent from frame 6"):
        NatNetDaq(cfg).read_volts(NatNetFrame(6, {}, {}))


@pytest.mark.skipif(not _nidaqmx_missing(), reason="NI-DAQmx is installed here: the driver-missing path cannot run")
def test_missing_ni_runtime_is_one_clear_line():
    """The real nidaqmx package against this host without NI-DAQmx: DaqDriverMissing, one line."""
    with pytest.raises(DaqDriverMissing) as exc:
        NidaqmxDaq(NidaqmxConfig("Dev1"))
    msg = str(exc.value)
    assert "NI-DAQmx is not installed on this host" in msg and "NI-DAQmx Dev1" in msg and "\n" not in msg


def test_missing_nidaqmx_package_is_one_clear_line(monkeypatch):
    monkeypatch.setitem(sys.modules, "nidaqmx", None)  # as if it were not installed
    with pytest.raises(DaqDriverMissing, match=r"needs the nidaqmx package \(pip install") as exc:
        NidaqmxDaq(NidaqmxConfig("Dev1"))
    assert "\n" not in str(exc.value)


@pytest.mark.skipif(not _nidaqmx_missing(), reason="NI-DAQmx is installed here: the driver-missing path cannot run")
def test_trunk_rig_with_an_ni_daq_fails_to_open_cleanly_and_vents(tmp_path, capsys):
    """Manifold and NatNet emulated, the DAQ read through nidaqmx on this host: the backend refuses to open
    (no voltages is not a degraded mode), the manifold is left vented, the CLI says it in one line (exit 1)."""
    src = _rig(tmp_path, {"kind": "natnet", "device": 1}, "emu.yaml")
    doc = yaml.safe_load(src.read_text())
    doc["settle"] = {"rest_s": 0.0, "hold_s": 0.05}
    doc["mocap"]["timeout_s"] = 0.3
    src.write_text(yaml.safe_dump(doc))
    with TrunkEmulatedRig(src) as emu:
        written = yaml.safe_load(emu.write_rig(tmp_path / "emu-written.yaml").read_text())
        written["daq"] = {"kind": "nidaqmx", "device": "Dev1"}
        ni_rig = tmp_path / "ni.yaml"
        ni_rig.write_text(yaml.safe_dump(written))
        with pytest.raises(DaqDriverMissing, match="NI-DAQmx is not installed"):
            TrunkHardwareBackend.from_rig(ni_rig)
        assert emu.regulator.received[-1].verb == "VENT"
        from softenvs.hw.cli import main

        rc = main(["protocol", "seed003", "--rig", str(ni_rig), "--out", str(tmp_path / "log"), "--commands", "2"])
    err = capsys.readouterr().err
    assert rc == 1 and err.count("\n") == 1 and "hardware error: NI-DAQmx Dev1: NI-DAQmx is not installed" in err
    assert not (tmp_path / "log.csv").exists()
    with pytest.raises(RigError, match="cannot be emulated"):
        TrunkEmulatedRig(ni_rig)
