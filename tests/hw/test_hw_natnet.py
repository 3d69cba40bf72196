"""NatNet frame-of-data codec and client, against the loopback Motive emulator (real UDP sockets)."""

from __future__ import annotations

import struct

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from softenvs.hw import natnet
from softenvs.hw.emulators import NatNetEmulator
from softenvs.hw.errors import DeviceMismatch, DeviceProtocolError, DeviceTimeout, SensorMissing
from softenvs.hw.natnet import NatNetClient, NatNetFormatError, RigidBody, decode_frame, decode_packet, encode_frame

from .hw_helpers import wait_until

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
    for version, shown in [((5, 0, 0, 0), "NatNet 5.0"), ((2, 5, 0, 0), "NatNet 2.5")]:
        with NatNetEmulator(_poses, rate_hz=100.0, natnet_version=version) as emu:
            with NatNetClient("127.0.0.1", emu.port, timeout_s=0.2) as c:
                with pytest.raises(DeviceMismatch, match=shown):
                    c.connect()


# ---------------------------------------------------------------------------------- NatNet 2.x / 3.x / 4.x

VERSIONS = [(2, 11, 0, 0), (3, 1, 0, 0), (4, 0, 0, 0), (4, 1, 0, 0)]


def test_hand_built_2x_frame_decodes_with_per_body_markers():
    """NatNet 2.11 packed field by field: bodies carry markers (positions, ids, sizes), labeled markers have
    no residual, the suffix no high-resolution stamps."""
    rb = (struct.pack("<i3f4f", 5, 0.1, 0.2, 0.3, 0, 0, 0, 1) + struct.pack("<i", 2) + struct.pack("<6f", *range(6))
          + struct.pack("<2i", 1, 2) + struct.pack("<2f", 0.01, 0.01) + struct.pack("<fh", 1e-4, 1))
    p = [struct.pack("<i", 9), struct.pack("<i", 0), struct.pack("<i", 0), struct.pack("<i", 1), rb,
         struct.pack("<i", 0),  # skeletons
         struct.pack("<i", 1), struct.pack("<i3ffh", 3, 1, 2, 3, 0.01, 0),  # labeled marker, no residual
         struct.pack("<i", 0),  # force plates
         struct.pack("<i", 1), struct.pack("<ii", 4, 1), struct.pack("<i2f", 2, 1.0, 3.0),  # device 4
         struct.pack("<IIdh", 0, 0, 2.5, 0)]
    f = decode_frame(b"".join(p), version=(2, 11, 0, 0))
    assert f.frame_number == 9 and f.timestamp_s == 2.5 and np.allclose(f.devices[4], [[1.0, 3.0]])
    body = f.rigid_bodies[5]
    assert body.tracking_valid and np.allclose(body.position_m, [0.1, 0.2, 0.3])
    assert np.allclose(body.markers_m, [[0, 1, 2], [3, 4, 5]])
    with pytest.raises(NatNetFormatError):  # the same bytes read as 3.x misalign and are refused
        decode_frame(b"".join(p), version=(3, 1, 0, 0))


def test_hand_built_41_frame_with_section_sizes_and_an_asset_decodes():
    def sec(items):
        body = b"".join(items)
        return struct.pack("<ii", len(items), len(body)) + body

    rb = struct.pack("<i3f4ffh", 6, 0.4, 0.5, 0.6, 0, 0, 0, 1, 1e-4, 1)
    asset = (struct.pack("<i", 77) + struct.pack("<i", 1) + struct.pack("<i3f4ffh", 1, 9, 9, 9, 0, 0, 0, 1, 0, 1)
             + struct.pack("<i", 1) + struct.pack("<i3ffhf", 2, 1, 1, 1, 0.01, 0, 0.0))
    dev = struct.pack("<ii", 4, 2) + struct.pack("<i2f", 2, 1.0, 2.0) + struct.pack("<i2f", 2, 3.0, 4.0)
    p = [struct.pack("<i", 11), sec([b"arm\0" + struct.pack("<i", 1) + struct.pack("<3f", 1, 2, 3)]),
         sec([struct.pack("<3f", 4, 5, 6)]), sec([rb]), sec([]), sec([asset]),
         sec([struct.pack("<i3ffhf", 3, 1, 2, 3, 0.01, 0, 0.0)]), sec([]), sec([dev]),
         struct.pack("<IId3Qh", 0, 0, 4.0, 0, 0, 0, 0)]
    data = b"".join(p)
    f = decode_frame(data, version=(4, 1, 0, 0))
    assert f.frame_number == 11 and sorted(f.rigid_bodies) == [6] and np.allclose(f.devices[4], [[1, 2], [3, 4]])
    assert f.rigid_bodies[6].markers_m is None
    bad = bytearray(data)
    struct.pack_into("<i", bad, 4 + 4 + len(b"arm\0") + 4 + 12 + 4 + 4, 13)  # unlabeled marker section: 13 bytes
    with pytest.raises(NatNetFormatError, match="unlabeled marker"):
        decode_frame(bytes(bad), version=(4, 1, 0, 0))


@pytest.mark.parametrize("version", VERSIONS)
def test_encode_decode_roundtrip_per_version(version):
    bodies = [RigidBody(2, np.array([0.01, -0.02, 0.3]), Q, 1e-4, True, np.array([[0.0, 0.1, 0.2]])),
              RigidBody(9, np.zeros(3), np.r_[1.0, 0, 0, 0], 0, False, np.zeros((0, 3)))]
    f = decode_frame(decode_packet(encode_frame(7, bodies, _devices(0), 3.25, version))[1], version=version)
    assert f.frame_number == 7 and f.timestamp_s == 3.25
    assert np.allclose(f.rigid_bodies[2].position_m, [0.01, -0.02, 0.3], atol=1e-7)
    assert np.allclose(f.rigid_bodies[2].quat_wxyz, Q, atol=1e-6) and not f.rigid_bodies[9].tracking_valid
    assert np.allclose(f.devices[7], _devices(0)[7], atol=1e-6)
    pre3 = version[:2] < (3, 0)
    assert (f.rigid_bodies[2].markers_m is not None) == pre3
    others = [v for v in VERSIONS if natnet.Layout(v).block_sizes != natnet.Layout(version).block_sizes
              or natnet.Layout(v).rb_markers != natnet.Layout(version).rb_markers]
    for other in others:  # a frame read with another layout is refused, never misread
        with pytest.raises(NatNetFormatError):
            decode_frame(decode_packet(encode_frame(7, bodies, _devices(0), 3.25, version))[1], version=other)


@pytest.mark.parametrize("version", [(2, 11, 0, 0), (3, 1, 0, 0), (4, 1, 0, 0)])
def test_client_negotiates_the_version_of_the_server(version):
    with NatNetEmulator(_poses, _devices, rate_hz=200.0, natnet_version=version) as emu:
        with NatNetClient("127.0.0.1", emu.port, timeout_s=0.3) as c:
            assert c.connect() == version
            frame, bodies = c.rigid_bodies({"base": 1, "tip": 2})
            assert np.allclose(bodies["tip"].quat_wxyz, Q, atol=1e-6)
            assert abs(bodies["tip"].position_m[2] - 0.1) < 0.01 and np.allclose(frame.devices[7], _devices(0)[7])
            if version[:2] < (3, 0):
                np.testing.assert_allclose(bodies["tip"].markers_m - bodies["tip"].position_m,
                                           [[0.02, 0, 0], [0, 0.03, 0], [-0.015, -0.01, 0.01]], atol=1e-6)
            emu.inject(untracked={2})
            sent = emu.frames_sent
            assert wait_until(lambda: emu.frames_sent >= sent + 2)  # the newest queued frame has it untracked
            with pytest.raises(SensorMissing, match="rigid body 2 .tip. not tracked"):
                c.rigid_bodies({"tip": 2})


@pytest.mark.parametrize("version", [(2, 11, 0, 0), (3, 1, 0, 0), (4, 1, 0, 0)])
def test_the_pypi_natnet_client_decodes_the_emulator_frames(version):
    """An independent implementation (PyPI ``natnet`` 0.3) connects to the emulator and decodes its frames
    to the poses, tracking bits, markers and DAQ samples the emulator streamed: our wire format is theirs."""
    natnet_pkg = pytest.importorskip("natnet")  # the PyPI client (a dev dependency, 0.3)
    frames = []
    with NatNetEmulator(_poses, _devices, rate_hz=200.0, natnet_version=version) as emu:
        emu.inject(untracked={3})
        client = natnet_pkg.NatNetClient(server_ip_address="127.0.0.1", local_ip_address="127.0.0.1",
                                         command_port=emu.port, use_multicast=False)
        client.on_data_frame_received_event.handlers.append(frames.append)
        client.connect(timeout=2.0)
        try:
            assert tuple(client.protocol_version.components) == version
            import time

            end = time.monotonic() + 2.0
            while len(frames) < 3 and time.monotonic() < end:
                client.update_sync()
                time.sleep(0.01)
        finally:
            client.shutdown()
    assert len(frames) >= 3
    f = frames[-1]
    assert f.suffix.timestamp > 0 and f.prefix.frame_number >= 3
    rbs = {rb.id_num: rb for rb in f.rigid_bodies}
    assert sorted(rbs) == [1, 2, 3]
    w, x, y, z = Q
    np.testing.assert_allclose(rbs[2].rot, [x, y, z, w], atol=1e-6)  # wire order x, y, z, w
    np.testing.assert_allclose(rbs[2].pos[:2], [0.01, -0.02], atol=1e-7)
    assert rbs[2].tracking_valid and not rbs[3].tracking_valid
    assert abs(rbs[2].marker_error - 2e-4) < 1e-9
    if version[:2] < (3, 0):
        np.testing.assert_allclose(np.array(rbs[2].markers[0].pos) - rbs[2].pos, [0.02, 0, 0], atol=1e-6)
    else:
        assert rbs[2].markers is None
    dev = {d.id_num: d for d in f.devices}
    np.testing.assert_allclose(np.array(dev[7].channel_arrays), _devices(0)[7], atol=1e-6)
    if version >= (4, 1, 0, 0):
        assert f.assets == ()
