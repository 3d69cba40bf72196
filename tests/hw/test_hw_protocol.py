"""The regulator line protocol: checksum, encode/decode, rejection of damaged lines."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from softenvs.hw import protocol
from softenvs.hw.protocol import ChecksumError, FrameError, LineBuffer, MessageError, ProtocolError

PROTOCOL_MD = Path(__file__).resolve().parents[2] / "hw_bridge" / "PROTOCOL.md"


def test_crc8_is_crc8_smbus():
    assert protocol.crc8(b"123456789") == 0xF4  # the catalogued check value of CRC-8/SMBUS
    assert protocol.crc8(b"") == 0


def test_set_round_trip():
    line = protocol.encode_set(17, [0, 1600, -5, 99999, 12, 800])
    assert line.endswith(b"\n") and b" *" in line
    msg = protocol.decode(line)
    assert (msg.verb, msg.seq, msg.ints()) == ("SET", 17, (0, 1600, -5, 99999, 12, 800))


@pytest.mark.parametrize("verb", sorted(protocol.HOST_VERBS - {"SET"}))
def test_fieldless_commands_round_trip(verb):
    msg = protocol.decode(protocol.encode(verb, 65535))
    assert (msg.verb, msg.seq, msg.fields) == (verb, 65535, ())


def test_crlf_is_tolerated():
    line = protocol.encode("PING", 3)
    assert protocol.decode(line[:-1] + b"\r\n") == protocol.decode(line)


@pytest.mark.parametrize(
    "line, error, words",
    [
        (b"PING 1 *AD", FrameError, "partial"),
        (b"PING 1\n", FrameError, "checksum field"),
        (b"PING 1 *ad\n", FrameError, "hex"),
        (b"PING 1 *AD7\n", FrameError, "hex"),
        (b"PI\xffNG 1 *AD\n", FrameError, "ASCII"),
        (b"\n", FrameError, "empty"),
        (b"X" * 300 + b"\n", FrameError, "longer"),
        (b"PING 1 *AE\n", ChecksumError, "mismatch"),
        (b"PING 2 *AD\n", ChecksumError, "mismatch"),
    ],
)
def test_damaged_lines_raise_the_right_error(line, error, words):
    with pytest.raises(error, match=words):
        protocol.decode(line)


def _sealed(body: bytes) -> bytes:
    return body + b" *" + f"{protocol.crc8(body):02X}".encode() + b"\n"


@pytest.mark.parametrize(
    "body, words",
    [
        (b"JUMP 1", "unknown verb"),
        (b"SET x 1 2", "seq"),
        (b"SET 70000 1", "seq"),
        (b"SET 1", "1..16 pressures"),
        (b"SET 1 1.5", "not an integer"),
        (b"SET 1 123456", "not an integer"),
        (b"SET  1 5", "single spaces"),
        (b"PING 1 extra", "takes no fields"),
        (b"NAK 1", "exactly one reason"),
        (b"ACK 1 a#b", "characters outside"),
    ],
)
def test_well_sealed_but_invalid_messages_raise_message_error(body, words):
    with pytest.raises(MessageError, match=words):
        protocol.decode(_sealed(body))


@pytest.mark.parametrize(
    "call, words",
    [
        (lambda: protocol.encode_set(1, []), "1..16"),
        (lambda: protocol.encode_set(1, [1.5]), "integer mbar"),
        (lambda: protocol.encode_set(1, [True]), "integer mbar"),
        (lambda: protocol.encode_set(1, [100_000]), "wire range"),
        (lambda: protocol.encode("SET", -1, [1]), "seq"),
        (lambda: protocol.encode("FLY", 1), "unknown verb"),
        (lambda: protocol.encode("ACK", 1, ["two words"]), "token"),
    ],
)
def test_encoder_refuses_what_the_decoder_would_refuse(call, words):
    with pytest.raises(MessageError, match=words):
        call()


def test_every_protocol_error_is_a_value_error_with_one_line():
    for line in (b"PING 1", b"PING 1 *AE\n", _sealed(b"JUMP 1")):
        with pytest.raises(ProtocolError) as info:
            protocol.decode(line)
        assert isinstance(info.value, ValueError) and "\n" not in str(info.value)


def test_line_buffer_splits_lines_and_hands_out_overlong_runs():
    buf = LineBuffer(b"\n", max_bytes=16)
    assert buf.feed(b"PING 1 *AD\nPI") == [b"PING 1 *AD\n"]
    assert buf.pending() == b"PI"
    assert buf.feed(b"NG 2 *") == []
    overlong = buf.feed(b"X" * 20)
    assert len(overlong) == 1 and len(overlong[0]) > 16
    with pytest.raises(FrameError, match="partial"):
        protocol.decode(overlong[0])
    assert buf.pending() == b""


def test_protocol_md_example_session_is_exact():
    text = PROTOCOL_MD.read_text(encoding="utf-8")
    block = text.split("## Example session", 1)[1]
    lines = re.findall(r"^(?:host|device):\s+(.*)$", block, flags=re.M)
    assert len(lines) == 10
    decoded = [protocol.decode(line.encode() + b"\n") for line in lines]
    assert [m.verb for m in decoded[::2]] == ["PING", "SET", "STATUS", "ESTOP", "SET"]
    assert decoded[-1].fields == ("ESTOP",)


@settings(max_examples=300, deadline=None, database=None)
@given(st.binary(max_size=300))
def test_decoder_raises_only_protocol_errors_on_random_bytes(raw):
    try:
        msg = protocol.decode(raw)
    except ProtocolError:
        return
    assert protocol.decode(protocol.encode(msg.verb, msg.seq, msg.fields)) == msg


@settings(max_examples=300, deadline=None, database=None)
@given(
    st.integers(0, protocol.SEQ_MAX),
    st.lists(st.integers(-protocol.MAX_ABS_MBAR, protocol.MAX_ABS_MBAR), min_size=1, max_size=protocol.MAX_CHANNELS),
    st.integers(0, 10_000),
    st.integers(0, 7),
)
def test_any_single_bit_flip_is_detected(seq, values, where, bit):
    line = protocol.encode_set(seq, values)
    assert protocol.decode(line).ints() == tuple(values)
    i = where % (len(line) - 1)  # keep the newline so that damage to the content is what is tested
    damaged = bytearray(line)
    damaged[i] ^= 1 << bit
    with pytest.raises(ProtocolError):
        protocol.decode(bytes(damaged))
