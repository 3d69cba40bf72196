"""NatNet frame-of-data codec and client, against the loopback Motive emulator (real UDP sockets)."""

from __future__ import annotations

import struct

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hw_bridge import natnet
from hw_bridge.emulators import NatNetEmulator
from hw_bridge.errors import DeviceMismatch, DeviceProtocolError, DeviceTimeout, SensorMissing
from hw_bridge.natnet import NatNetClient, NatNetFormatError, RigidBody, decode_frame, decode_packet, encode_frame

Q = np.array([0.9553, 0.1773, 0.2364, 0.0]) / np.linalg.norm([0.9553, 0.1773, 0.2364, 0.0])


def _poses(t):
    return {1: ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)),
            2: ((0.01, -0.02, 0.1 + 0.001 * t), tuple(Q)),
            3: ((0.02, 0.0, 0.2), (1.0, 0.0, 0.0, 0.0))}


def _devices(t):
    return {7: np.arange(24, dtype=float).reshape(12, 2) / 10.0}


def test_hand_built_frame_with_every_section_decodes():
    """A frame packed field by field from the documented layout (markers, skeleton, labeled markers,
    force plate and device included) decodes to the rigid bodies and device samples it holds."""
    p = [struct.pack("<i", 42)]
    p += [struct.pack("<i", 1), b"arm\0", struct.pack("<i", 2), struct.pack("<6f", *range(6))]  # marker set
    p += [struct.pack("<i", 1), struct.pack("<3f", 1, 2, 3)]  # unlabeled marker
    p += [struct.pack("<i", 2),
          struct.pack("<i3f4ffh", 5, 0.1, 0.2, 0.3, 0.0, 0.0, 0.0, 1.0, 1e-4, 1),
          struct.pack("<i3f4ffh", 6, 9.0, 9.0, 9.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0)]
    p += [struct.pack("<i", 1), struct.pack("<ii", 99, 1), struct.pack("<i3f4ffh", 8, 0, 0, 0, 0, 0, 0, 1, 0, 1)]
    p += [struct.pack("<i", 1), struct.pack("<i3ffhf", 3, 1, 2, 3, 0.01, 0, 0.0)]  # labeled marker
    p += [struct.pack("<i", 1), struct.pack("<ii", 1, 1), struct.pack("<i2f", 2, 5.0, 6.0)]  # force plate
    p += [struct.pack("<i", 1), struct.pack("<ii", 4, 2), struct.pack("<i3f", 3, 1.0, 1.5, 2.0),
          struct.pack("<i3f", 3, 4.0, 4.5, 5.0)]  # device 4: 2 channels x 3 samples
    p += [struct.pack("<IId3Qh", 0, 0, 12.5, 0, 0, 0, 0), struct.pack("<i", 0)]  # suffix + end-of-data
    payload = b"".join(p)
    msg, body = decode_packet(struct.pack("<HH", 7, len(payload)) + payload)
    f = decode_frame(body)
    assert msg == natnet.NAT_FRAMEOFDATA and f.frame_number == 42 and f.timestamp_s == 12.5
    assert sorted(f.rigid_bodies) == [5, 6]
    rb = f.rigid_bodies[5]
    assert rb.tracking_valid and np.allclose(rb.position_m, [0.1, 0.2, 0.3]) and np.allclose(rb.quat_wxyz, [1, 0, 0, 0])
    assert not f.rigid_bodies[6].tracking_valid
    assert np.allclose(f.devices[4], [[1.0, 1.5, 2.0], [4.0, 4.5, 5.0]])


def test_encode_decode_roundtrip():
    bodies = [RigidBody(2, np.array([0.01, -0.02, 0.3]), Q, 1e-4, True), RigidBody(9, np.zeros(3), np.r_[1.0, 0, 0, 0], 0, False)]
    f = decode_frame(decode_packet(encode_frame(7, bodies, _devices(0), 3.25))[1])
    assert f.frame_number == 7 and f.timestamp_s == 3.25
    assert np.allclose(f.rigid_bodies[2].position_m, [0.01, -0.02, 0.3], atol=1e-7)
    assert np.allclose(f.rigid_bodies[2].quat_wxyz, Q, atol=1e-7) and not f.rigid_bodies[9].tracking_valid
    assert np.allclose(f.devices[7], _devices(0)[7], atol=1e-6)


_VALID = encode_frame(3, [RigidBody(1, np.array([0.1, 0.2, 0.3]), Q), RigidBody(2, np.zeros(3), np.r_[1.0, 0, 0, 0])],
                      _devices(0), 1.0)


@settings(max_examples=300, deadline=None)
@given(cut=st.integers(0, len(_VALID) - 1))
def test_property_truncated_frame_never_decodes(cut):
    """A frame cut anywhere (header made consistent) raises NatNetFormatError: never a partial frame."""
    payload = _VALID[4:4 + max(0, cut - 4)]
    with pytest.raises(NatNetFormatError):
        decode_frame(decode_packet(natnet.encode_packet(7, payload))[1])


@settings(max_examples=300, deadline=None)
@given(pos=st.integers(4, len(_VALID) - 1), byte=st.integers(0, 255))
def test_property_corrupted_frame_raises_or_stays_finite(pos, byte):
    """Any single corrupted byte either raises NatNetFormatError or decodes to finite, unit-quaternion bodies."""
    data = bytearray(_VALID)
    data[pos] = byte
    try:
        f = decode_frame(decode_packet(bytes(data))[1])
    except NatNetFormatError:
        return
    for rb in f.rigid_bodies.values():
        assert np.all(np.isfinite(rb.position_m))
        if rb.tracking_valid:
            assert 0.5 < np.linalg.norm(rb.quat_wxyz) < 1.5


@pytest.fixture
def server():
    emu = NatNetEmulator(_poses, _devices, rate_hz=200.0).start()
    yield emu
    emu.stop()


@pytest.fixture
def client(server):
    c = NatNetClient("127.0.0.1", server.port, timeout_s=0.2, retries=2, missing_retries=2)
    yield c
    c.close()


def test_client_streams_emulator_poses(server, client):
    assert client.connect() == (3, 1, 0, 0)
    f1 = client.read_frame()
    f2 = client.read_frame()
    assert f2.frame_number > f1.frame_number
    frame, bodies = client.rigid_bodies({"base": 1, "s1": 2, "s2": 3})
    assert np.allclose(bodies["s1"].position_m[:2], [0.01, -0.02], atol=1e-7)
    assert abs(bodies["s1"].position_m[2] - (0.1 + 0.001 * frame.timestamp_s)) < 1e-6
    assert np.allclose(bodies["s1"].quat_wxyz, Q, atol=1e-6)
    assert np.allclose(frame.devices[7], _devices(0)[7], atol=1e-6)


@pytest.mark.parametrize("fault", ["untracked", "omitted"])
def test_lost_rigid_body_raises_then_recovers(server, client, fault):
    client.connect()
    server.inject(**{fault: {2}})
    client.read_frame()  # a frame sent before the switch may still be queued
    with pytest.raises(SensorMissing, match=r"rigid body 2 \(s1\) " + ("not tracked" if fault == "untracked" else "absent")):
        client.rigid_bodies({"base": 1, "s1": 2})
    server.inject(**{fault: set()})
    _, bodies = client.rigid_bodies({"base": 1, "s1": 2})
    assert bodies["s1"].tracking_valid


def test_paused_stream_times_out(server, client):
    client.connect()
    client.read_frame()
    server.inject(paused=True)
    with pytest.raises(DeviceTimeout, match="no new frame"):
        for _ in range(3):  # at most one frame may be in flight when the pause starts
            client.read_frame()


def test_frozen_frame_counter_raises(server, client):
    client.connect()
    client.read_frame()
    server.inject(freeze=True)
    with pytest.raises(SensorMissing, match="stuck"):
        for _ in range(3):
            client.read_frame()


def test_garbled_frames_skipped_then_fatal(server, client):
    client.connect()
    server.inject(garble_frames=2)  # within retries=2: skipped
    client.read_frame()
    server.inject(garble_frames=10_000)
    with pytest.raises(DeviceProtocolError, match="undecodable"):
        for _ in range(3):
            client.read_frame()
    assert client.bad_packets >= 3


def test_disconnect(server, client):
    client.connect()
    client.read_frame()
    server.disconnect()
    with pytest.raises(DeviceTimeout):
        for _ in range(3):
            client.read_frame()
    with pytest.raises(DeviceTimeout, match="NAT_SERVERINFO"):  # UDP: a dead server is silence
        client.connect()


def test_no_server_info_and_wrong_version():
    with NatNetEmulator(_poses, rate_hz=100.0) as emu:
        emu.inject(ignore_connect=True)
        with NatNetClient("127.0.0.1", emu.port, timeout_s=0.05, retries=1) as c:
            with pytest.raises(DeviceTimeout, match="NAT_SERVERINFO"):
                c.connect()
    with NatNetEmulator(_poses, rate_hz=100.0, natnet_version=(4, 1, 0, 0)) as emu:
        with NatNetClient("127.0.0.1", emu.port, timeout_s=0.2) as c:
            with pytest.raises(DeviceMismatch, match="NatNet 4.1"):
                c.connect()
