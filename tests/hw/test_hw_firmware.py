"""The reference sketch and the Python emulator answer every line the same way.

The sketch is compiled for the host with g++ against a small Arduino stand-in
(``firmware_shim/``), fed a script of valid and damaged lines, and its replies are
compared with the emulator's replies to the same lines over a pty. Skipped where no
C++ compiler is installed (the sketch itself targets the Arduino toolchain).
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest
import serial

from softenvs.hw import protocol
from softenvs.hw.emulators import RegulatorEmulator

ROOT = Path(__file__).resolve().parents[2]
FIRMWARE = ROOT / "hw_bridge" / "firmware"
SKETCH = FIRMWARE / "regulator_bridge" / "regulator_bridge.ino"
SHIM = Path(__file__).resolve().parent / "firmware_shim"
LIBRARY = FIRMWARE / "libraries" / "RB1Line" / "src"

CXX = shutil.which("g++") or shutil.which("clang++")
pytestmark = pytest.mark.skipif(CXX is None, reason="no C++ compiler to build the sketch for the host")


def sealed(body: bytes) -> bytes:
    return body + b" *" + f"{protocol.crc8(body):02X}".encode() + b"\n"


def damaged(encode, verb: str, fields_: list, fieldless: str) -> list[bytes]:
    """Lines every RB1-framed device answers the same way (NAK FRAME, CRC, SYNTAX, VERB; two valid ones),
    built on ``verb`` with ``fields_`` and on the protocol's ``fieldless`` verb (READ, STATUS)."""
    good = encode(verb, 30, fields_)
    body = good[:-5]
    return [
        body + b" *%02X\n" % (protocol.crc8(body) ^ 0x5A),  # CRC
        body + b"\n",  # FRAME: no checksum field; the seq is still read
        fieldless.encode() + b" 31\n",  # FRAME: a fieldless line without checksum (seq 31)
        body + b" *ab\n",  # FRAME: lower-case hex
        body + b" *ABC\n",  # FRAME: three hex digits
        b"PI\xffNG 32 *00\n",  # FRAME: not ASCII
        b"PING\x00 33 *00\n",  # FRAME: a NUL byte
        b"PING 34\r\r\n",  # FRAME: a stray CR
        b"\n",  # FRAME: empty
        verb.encode() + b" 35 " + b"1" * 300 + b"\n",  # FRAME: too long
        b"X" * 300 + b"\n",  # FRAME: too long, no seq
        sealed(body.replace(b" 30", b"  36", 1)),  # SYNTAX: double space
        sealed(body + b" "),  # SYNTAX: trailing space
        sealed(fieldless.encode() + b" x"),  # SYNTAX: seq not a number
        sealed(fieldless.encode() + b" 65536"),  # SYNTAX: seq out of range
        sealed(fieldless.encode() + b" 000012"),  # SYNTAX: six digits
        sealed(fieldless.encode() + b" 37 extra"),  # SYNTAX: fields on a fieldless command
        sealed(b"PING 38 +1"),  # SYNTAX: '+' is no field character
        sealed(b""),  # SYNTAX: empty body
        sealed(b"NAK 39"),  # SYNTAX: NAK without reason
        sealed(b"FLY 40"),  # VERB
        sealed(b"SET 41 1 2"),  # VERB on DT1/PV1 (an RB1 verb); LEN on RB1
        sealed(b"ACK 42"),  # VERB: a reply sent to the device
        sealed(b"NAK 43 CRC"),  # VERB
        sealed(b"PING 00044"),  # valid: leading zeros
        sealed(b"PING 45").replace(b"\n", b"\r\n"),  # valid: CRLF
    ]


SCRIPT = [
    protocol.encode("PING", 1),
    protocol.encode_set(2, [100, 2000, -5, 1600, 0, 99999]),  # clamped to 0..1600 by both
    protocol.encode_set(3, [1, 2, 3]),  # LEN
    protocol.encode_set(4, [1, 2, 3, 4, 5, 6, 7, 8]),  # LEN
    b"SET 5 1 2 3 4 5 6 *00\n",  # CRC
    b"SET 6 1 2 3 4 5 6\n",  # FRAME: no checksum field
    b"PING 7 *ad\n",  # FRAME: lower-case hex
    b"PI\xffNG 8 *00\n",  # FRAME: not ASCII
    b"X" * 300 + b"\n",  # FRAME: too long
    sealed(b"SET  9 1 2 3 4 5 6"),  # SYNTAX: double space
    sealed(b"SET x 1 2 3 4 5 6"),  # SYNTAX: seq
    sealed(b"SET 10 1 2 3 4.5 5 6"),  # SYNTAX: not an integer
    sealed(b"PING 11 extra"),  # SYNTAX: fields on a fieldless command
    sealed(b"FLY 12"),  # VERB
    protocol.encode("ACK", 13),  # VERB: a device verb sent to the device
    protocol.encode("STATUS", 14),
    sealed(b"SET 22"),  # SYNTAX: SET without pressures
    sealed(b"SET 23 " + b" ".join(b"1" for _ in range(17))),  # SYNTAX: more than 16 pressures
    *damaged(protocol.encode, "SET", [1, 2, 3, 4, 5, 6], "STATUS"),
    protocol.encode("ESTOP", 15),
    protocol.encode_set(16, [500] * 6),  # NAK ESTOP
    protocol.encode("VENT", 17),
    protocol.encode("STATUS", 18),  # still ESTOP
    protocol.encode("RESUME", 19),
    protocol.encode_set(20, [900] * 6),
    protocol.encode("STATUS", 21),
]


def build(sketch: Path, out_dir: Path) -> Path:
    """Compile ``sketch`` for the host against the shim and the RB1Line library; no warning allowed."""
    exe = out_dir / f"{sketch.stem}_host"
    cmd = [CXX, "-std=c++11", "-Wall", "-Wextra", f"-I{SHIM}", f"-I{LIBRARY}", f'-DSKETCH="{sketch}"', "-o", str(exe),
           str(SHIM / "host_main.cpp")]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert "warning" not in result.stderr, result.stderr
    return exe


@pytest.fixture(scope="module")
def firmware(tmp_path_factory) -> Path:
    return build(SKETCH, tmp_path_factory.mktemp("fw"))


def run_firmware(exe: Path, lines: list[bytes]) -> list[bytes]:
    out = subprocess.run([str(exe)], input=b"".join(lines), capture_output=True, timeout=30, check=True).stdout
    return [line + b"\n" for line in out.split(b"\n")[:-1]]


def serve(emulator, lines: list[bytes]) -> list[bytes]:
    """The emulator's reply to each line, sent one at a time over its pty (a started emulator)."""
    replies = []
    with serial.Serial(emulator.port, timeout=2.0) as raw:
        for line in lines:
            raw.write(line)
            replies.append(raw.readline())
    return replies


def emulator_replies(lines: list[bytes]) -> list[bytes]:
    with RegulatorEmulator(n_channels=6, min_mbar=0, max_mbar=1600, watchdog_ms=1000) as emu:
        return serve(emu, lines)


def comparable(reply: bytes) -> protocol.Message:
    msg = protocol.decode(reply)
    if msg.verb == "ACK" and msg.fields and msg.fields[0] in ("RUN", "VENTED", "WDOG", "ESTOP"):
        return protocol.Message(msg.verb, msg.seq, msg.fields[:1])  # measured pressures differ (ADC vs model)
    return msg


def test_sketch_and_emulator_give_the_same_replies(firmware):
    fw = run_firmware(firmware, SCRIPT)
    emu = emulator_replies(SCRIPT)
    assert len(fw) == len(SCRIPT) == len(emu)
    for line, a, b in zip(SCRIPT, fw, emu):
        assert comparable(a) == comparable(b), f"{line!r}: firmware {a!r}, emulator {b!r}"
    assert protocol.decode(fw[1]).ints() == (100, 1600, 0, 1600, 0, 1600)
    assert protocol.decode(fw[-1]).fields[0] == "RUN"


def test_sketch_vents_on_watchdog_timeout_and_drives_the_outputs(firmware):
    out = run_firmware(
        firmware,
        [protocol.encode_set(1, [900, 1800, 0, 0, 0, 0]), b"#PWM 3\n", b"#PWM 5\n", b"#T 900\n",
         protocol.encode("STATUS", 2), b"#T 1001\n", protocol.encode("STATUS", 3), b"#PWM 3\n"],
    )
    text = [line.decode().strip() for line in out]
    assert text[1] == "PWM 3 128"  # 900 of 1800 mbar full scale on 8-bit PWM
    assert text[2] == "PWM 5 227"  # 1800 asked, clamped to the compiled-in 1600 mbar
    assert protocol.decode(out[3]).fields[0] == "RUN"  # 900 ms without a line: still fed
    assert protocol.decode(out[4]).fields[0] == "WDOG"  # 1001 ms after the last valid line
    assert text[5] == "PWM 3 0"


def test_sketch_estop_vents_the_outputs(firmware):
    out = run_firmware(firmware, [protocol.encode_set(1, [1600] * 6), protocol.encode("ESTOP", 2), b"#PWM 11\n"])
    assert out[-1].decode().strip() == "PWM 11 0"
