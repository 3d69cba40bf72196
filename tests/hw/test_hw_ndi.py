"""AuroraTracker against the Aurora emulator over a pseudo-terminal (no mocks)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import serial

from softenvs.hw import ndi
from softenvs.hw.emulators import AuroraEmulator
from softenvs.hw.errors import DeviceDisconnected, DeviceProtocolError, DeviceRejected, DeviceTimeout
from softenvs.hw.ndi import AuroraTracker, parse_phsr, parse_tx
from softenvs.hw.protocol import ChecksumError, FrameError, ProtocolError

TIMEOUT_S = 0.15

Q_TILT = (math.cos(0.25), math.sin(0.25), 0.0, 0.0)  # 0.5 rad about x, scalar first


def korn_like_poses(t_s: float):
    """Three sensors as in shared/data/korn2026: 0B base, 0C proximal tip, 0A distal tip (mm)."""
    sway = 2.0 * math.sin(2 * math.pi * 0.5 * t_s)
    return {
        "0B": ((10.0, -20.0, -150.0), (1.0, 0.0, 0.0, 0.0)),
        "0C": ((31.0 + sway, -30.0, -98.0), Q_TILT),
        "0A": ((32.0 + 2 * sway, -32.0, -73.0), (0.5, 0.5, 0.5, 0.5)),
    }


@pytest.fixture
def aurora():
    emu = AuroraEmulator(korn_like_poses).start()
    yield emu
    emu.stop()


@pytest.fixture
def tracker(aurora):
    trk = AuroraTracker(aurora.port, timeout_s=TIMEOUT_S, retries=2)
    yield trk
    aurora.inject(bad_crc_replies=0, partial_replies=0, drop_replies=0)
    try:
        trk.close()
    except Exception:
        pass


def test_crc16_matches_ndi_reference_replies():
    assert ndi.crc16(b"123456789") == 0xBB3D  # CRC-16/ARC check value
    assert ndi.crc16(b"OKAY") == 0xA896  # the Aurora's "OKAYA896"
    assert ndi.crc16(b"RESET") == 0xBE6F  # the Aurora's "RESETBE6F" after a break
    assert ndi.frame_command("INIT") == b"INIT:E3A5\r"


def test_unframe_reply_rejects_damage():
    assert ndi.unframe_reply(b"OKAYA896\r") == "OKAY"
    with pytest.raises(ChecksumError, match="CRC mismatch"):
        ndi.unframe_reply(b"OKAYA897\r")
    with pytest.raises(FrameError, match="partial"):
        ndi.unframe_reply(b"OKAYA8")
    with pytest.raises(FrameError, match="too short or without CRC"):
        ndi.unframe_reply(b"OKAYXYZW\r")


def test_parse_phsr_and_its_errors():
    assert parse_phsr("020A0010B031") == [("0A", 0x001), ("0B", 0x031)]
    assert parse_phsr("00") == []
    with pytest.raises(ProtocolError, match="announces 2 handles"):
        parse_phsr("020A001")


def test_parse_tx_handles_every_record_kind():
    ok = "+05000+05000+05000+05000+001234-000050+100000+00123" + "00000031" + "0000002A"
    body = (
        "04"
        + "0A" + ok + "\n"
        + "0BMISSING" + "00000071" + "0000002A" + "\n"
        + "0CDISABLED\n"
        + "0DUNOCCUPIED\n"
        + "0000"
    )
    frame = parse_tx(body)
    a = frame.pose("0a")
    assert a.status == "ok" and a.frame == 42
    np.testing.assert_allclose(a.position_mm, [12.34, -0.5, 1000.0])
    np.testing.assert_allclose(a.quaternion_wxyz, [0.5, 0.5, 0.5, 0.5])
    np.testing.assert_allclose(a.quaternion_xyzw, [0.5, 0.5, 0.5, 0.5])
    assert a.rms_error_mm == pytest.approx(0.0123)
    b = frame.pose("0B")
    assert b.status == "missing" and b.position_mm is None and b.out_of_volume
    assert frame.pose("0C").status == "disabled"
    assert "0D" not in frame.tools
    with pytest.raises(KeyError, match="handle '0E' is not in this TX reply"):
        frame.pose("0E")


@pytest.mark.parametrize(
    "body, words",
    [
        ("", "hex handle count"),
        ("010A+1\n0000", "51-character transform"),
        ("020AMISSING000000310000002A\n0000", "announces 2 handles but holds 1"),
        ("010AMISSING000000310000002A\n00G0", "system status"),
        ("010AMISSING0000003100002A\n0000", "16"),
        ("010A" + "+09000" * 4 + "+000000" * 3 + "+00000" + "0" * 16 + "\n0000", "norm"),
    ],
)
def test_parse_tx_rejects_malformed_replies(body, words):
    with pytest.raises(ProtocolError, match=words):
        parse_tx(body)


def test_connect_initialises_and_enables_every_tool(tracker, aurora):
    assert tracker.connect() == ["0A", "0B", "0C"]
    sent = [text[: text.index(":")] for _, text in aurora.received]
    assert sent == ["INIT", "PHSR", "PINIT", "PINIT", "PINIT", "PHSR", "PENA", "PENA", "PENA", "PHSR"]


def test_tracking_round_trip_poses_and_precision(tracker, aurora):
    tracker.connect()
    tracker.start_tracking()
    frame = tracker.read()
    expected = korn_like_poses(0.0)
    for handle in ("0A", "0B", "0C"):
        pose = frame.pose(handle)
        assert pose.status == "ok" and pose.port_status == 0x31
        np.testing.assert_allclose(pose.position_mm, expected[handle][0], atol=2.0 * 2 + 0.005)
        q = np.asarray(expected[handle][1]) / np.linalg.norm(expected[handle][1])
        np.testing.assert_allclose(pose.quaternion_wxyz, q, atol=1e-4)
        assert pose.rms_error_mm == pytest.approx(0.05)
    base = frame.pose("0B").position_mm
    np.testing.assert_allclose(base, [10.0, -20.0, -150.0], atol=0.005)  # 0.01 mm resolution
    later = tracker.read()
    assert later.pose("0B").frame >= frame.pose("0B").frame
    tracker.stop_tracking()
    assert not aurora.tracking


def test_missing_sensor_is_reported_per_handle(tracker, aurora):
    tracker.connect()
    tracker.start_tracking()
    aurora.inject(missing={"0c"})
    frame = tracker.read()
    assert frame.pose("0C").status == "missing"
    assert frame.pose("0C").position_mm is None and frame.pose("0C").quaternion_xyzw is None
    assert frame.pose("0A").status == "ok" and frame.pose("0B").status == "ok"
    aurora.inject(missing=set())
    assert tracker.read().pose("0C").status == "ok"


def test_pose_callable_returning_none_or_far_away_means_missing():
    poses = {"0A": ((1.0, 2.0, 3.0), (1, 0, 0, 0)), "0B": None, "0C": ((12000.0, 0.0, 0.0), (1, 0, 0, 0))}
    with AuroraEmulator(lambda t: poses) as emu:
        with AuroraTracker(emu.port, timeout_s=TIMEOUT_S) as trk:
            trk.connect()
            trk.start_tracking()
            frame = trk.read()
    assert frame.pose("0A").status == "ok"
    assert frame.pose("0B").status == "missing" and not frame.pose("0B").out_of_volume
    assert frame.pose("0C").status == "missing" and frame.pose("0C").out_of_volume


@pytest.mark.parametrize("fault", ["bad_crc_replies", "partial_replies", "drop_replies"])
def test_transient_faults_are_retried(tracker, aurora, fault):
    tracker.connect()
    tracker.start_tracking()
    aurora.inject(**{fault: 2})
    assert tracker.read().pose("0A").status == "ok"


@pytest.mark.parametrize(
    "fault, error, words",
    [
        ("bad_crc_replies", DeviceProtocolError, "to TX:0001 after 3 attempt\\(s\\); last: NDI reply CRC mismatch"),
        ("partial_replies", DeviceProtocolError, "last: partial NDI reply"),
        ("drop_replies", DeviceTimeout, "no reply from the Aurora on .* to TX:0001 after 3 attempt\\(s\\) of 0.15 s"),
    ],
)
def test_persistent_faults_raise_clear_errors(tracker, aurora, fault, error, words):
    tracker.connect()
    tracker.start_tracking()
    aurora.inject(**{fault: 1000})
    with pytest.raises(error, match=words) as info:
        tracker.read()
    assert "\n" not in str(info.value)


def test_tx_before_tstart_is_rejected_with_the_ndi_meaning(tracker):
    tracker.connect()
    with pytest.raises(DeviceRejected, match="answered ERROR0C to TX:0001 \\(command is invalid while in the current mode\\)"):
        tracker.read()


def test_commands_before_init_are_rejected(tracker):
    with pytest.raises(DeviceRejected, match="ERROR10 .*system not initialized"):
        tracker.start_tracking()


def test_emulator_checks_command_crc():
    with AuroraEmulator(korn_like_poses) as emu:
        with serial.Serial(emu.port, timeout=0.5) as raw:
            raw.write(b"INIT:0000\r")
            assert raw.read_until(b"\r") == b"ERROR04" + f"{ndi.crc16(b'ERROR04'):04X}".encode() + b"\r"
            raw.write(b"INIT \r")  # the space form carries no CRC
            assert raw.read_until(b"\r") == b"OKAYA896\r"


def test_disconnect_raises_device_disconnected(tracker, aurora):
    tracker.connect()
    tracker.start_tracking()
    aurora.inject(disconnect_after=len(aurora.received) + 1)
    with pytest.raises(DeviceDisconnected, match="failed while"):
        tracker.read()


def test_close_stops_tracking(aurora):
    with AuroraTracker(aurora.port, timeout_s=TIMEOUT_S) as trk:
        trk.connect()
        trk.start_tracking()
        assert aurora.tracking
    assert not aurora.tracking
    assert aurora.received[-1][1].startswith("TSTOP:")


def test_unknown_fault_switch_is_refused(aurora):
    with pytest.raises(ValueError, match="unknown fault switch"):
        aurora.inject(bad_crc=1)
