"""The DT1 and PV1 reference sketches answer every line as the Python emulators do, and drive their outputs safely.

Each sketch (hw_bridge/firmware/dtpm_controller, hw_bridge/firmware/paul_valves) is compiled for the host
against tests/hw/firmware_shim and fed a script of valid and damaged lines; its replies are compared with
the emulator's replies to the same lines over a pty. Measured values (encoder counts, load, cord voltages:
ADC/INA3221 on the board, the simulator in the emulator) and the PV1 BUSY/IDLE state (the emulator runs on
the wall clock, the host build on a scripted millis()) are compared by form only; the sketch-only tests
script the time and the sensors. Skipped where no C++ compiler is installed.
"""

from __future__ import annotations

import pytest

from softenvs.hw import dtpm, paul, protocol
from softenvs.hw.emulators._line import nak_seq

from .test_hw_firmware import CXX, FIRMWARE, build, damaged, run_firmware, sealed, serve

pytestmark = pytest.mark.skipif(CXX is None, reason="no C++ compiler to build the sketches for the host")

DT1_SKETCH = FIRMWARE / "dtpm_controller" / "dtpm_controller.ino"
PV1_SKETCH = FIRMWARE / "paul_valves" / "paul_valves.ino"


def dt1_script() -> list[bytes]:
    enc = dtpm.encode
    return [
        enc("PING", 1),
        enc("READ", 2),  # IDLE before any PWM
        enc("PWM", 3, [1000, 2500]),  # clamped to 1100..1700 by both
        enc("PWM", 4, [1250, 1650]),
        enc("PWM", 5, [1, 2, 3]),  # LEN
        enc("PWM", 6, [1200]),  # LEN
        enc("PWM", 7),  # LEN: no values
        sealed(b"PWM 8 1200 1300.5"),  # SYNTAX: not an integer
        sealed(b"PWM 9 1200 123456"),  # SYNTAX: six digits
        sealed(b"PWM 10 -0 -00017"),  # valid integers, clamped
        *damaged(enc, "PWM", [1200, 1300], "READ"),
        enc("READ", 11),  # RUN
        enc("ESTOP", 12),
        enc("PWM", 13, [1400, 1400]),  # NAK ESTOP
        enc("PWM", 14, [1400]),  # LEN before ESTOP
        enc("READ", 15),  # ESTOP
        enc("RESUME", 16),
        enc("READ", 17),  # IDLE: outputs stay off
        enc("RESUME", 18),  # idempotent
        enc("PWM", 19, [1400, 1400]),
        enc("READ", 20),  # RUN
    ]


def pv1_script() -> list[bytes]:
    enc = paul.encode_pv1
    return [
        enc("PING", 1),
        enc("READ", 2),
        enc("PULSE", 3, [400, 0, -2000]),  # clamped to +-1000 by both
        enc("PULSE", 4, [99999, -99999, 0]),
        enc("PULSE", 5, [1, 2]),  # LEN
        enc("PULSE", 6, [1, 2, 3, 4]),  # LEN
        sealed(b"PULSE 7 1 2 3.0"),  # SYNTAX
        *damaged(enc, "PULSE", [100, 0, -100], "READ"),
        enc("VENT", 8),
        enc("READ", 9),
        enc("ESTOP", 10),
        enc("PULSE", 11, [100, 100, 100]),  # NAK ESTOP
        enc("VENT", 12),  # allowed while latched
        enc("READ", 13),  # ESTOP
        enc("RESUME", 14),
        enc("PULSE", 15, [0, 0, 0]),
        enc("READ", 16),
    ]


def comparable(reply: bytes, decode, read_states: tuple[str, ...], timed: tuple[str, ...] = ()) -> tuple:
    """(verb, seq, fields) with measured values replaced by their count and timed states by one token."""
    msg = decode(reply)
    f = msg.fields
    if msg.verb == "ACK" and f and f[0] in read_states:
        state = "IDLE|BUSY" if f[0] in timed else f[0]
        assert all(protocol._INT_RE.match(x) for x in f[1:]), reply
        return msg.verb, msg.seq, state, len(f)
    return msg.verb, msg.seq, f


@pytest.fixture(scope="module")
def dt1(tmp_path_factory):
    return build(DT1_SKETCH, tmp_path_factory.mktemp("dt1"))


@pytest.fixture(scope="module")
def pv1(tmp_path_factory):
    return build(PV1_SKETCH, tmp_path_factory.mktemp("pv1"))


def _dtpm_rig():
    doc = {"env": dtpm.DTPM_ENV, "controller": {"port": "unused"},
           "emulate": {"firmware_min_us": 1100, "firmware_max_us": 1700}}  # the sketch's MIN_US/MAX_US
    return dtpm.dtpm_rig_from_mapping(doc)


def test_dt1_sketch_and_emulator_give_the_same_replies(dt1):
    from softenvs.hw.emulators.dtpm import DtpmEmulator

    script = dt1_script()
    fw = run_firmware(dt1, script)
    with DtpmEmulator(_dtpm_rig(), load_noise_kg=0.0) as emu:
        em = serve(emu, script)
    assert len(fw) == len(script) == len(em)
    states = ("IDLE", "RUN", "ESTOP")
    for line, a, b in zip(script, fw, em):
        assert comparable(a, dtpm.decode, states) == comparable(b, dtpm.decode, states), \
            f"{line!r}: firmware {a!r}, emulator {b!r}"
    assert fw[0] == dtpm.encode("ACK", 1, ["DT1", 2, 1100, 1100, 1700, 1700, 4096])
    assert dtpm.decode(fw[2]).ints() == (1100, 1700)
    reads = [dtpm.decode(r).fields[0] for line, r in zip(script, fw) if line.startswith(b"READ") and r.startswith(b"ACK")]
    assert reads == ["IDLE", "RUN", "ESTOP", "IDLE", "RUN"]
    naks = [dtpm.decode(r).fields[0] for r in fw if r.startswith(b"NAK")]
    assert {"LEN", "SYNTAX", "CRC", "FRAME", "VERB", "ESTOP"} == set(naks)


def test_dt1_sketch_clamps_holds_without_watchdog_and_cuts_outputs_on_estop(dt1):
    enc = dtpm.encode
    out = run_firmware(dt1, [
        b"#SERVO 9\n",  # no pulses at power-up
        enc("PWM", 1, [1050, 1800]), b"#SERVO 9\n", b"#SERVO 10\n",
        b"#ADC 14 688\n", b"#ADC 15 4095\n", b"#ADC 16 1800\n", enc("READ", 2),
        b"#T 600000\n", b"#SERVO 9\n", enc("READ", 3),  # ten minutes without a line: still holding
        enc("ESTOP", 4), b"#SERVO 9\n", b"#SERVO 10\n",
        enc("RESUME", 5), b"#SERVO 9\n", enc("PWM", 6, [1400, 1300]), b"#SERVO 9\n", b"#SERVO 10\n",
    ])
    text = [line.decode().strip() for line in out]
    assert text[0] == "SERVO 9 OFF"
    assert text[2:4] == ["SERVO 9 1100", "SERVO 10 1700"]  # 1050 and 1800 us asked: the compiled-in limits
    assert dtpm.decode(out[4]).fields == ("RUN", "688", "4095", "1538")  # 1800 of 4095 ADC counts of 350 g
    assert text[5] == "SERVO 9 1100" and dtpm.decode(out[6]).fields[0] == "RUN"
    assert text[8:10] == ["SERVO 9 OFF", "SERVO 10 OFF"]
    assert text[11] == "SERVO 9 OFF"  # RESUME leaves the outputs off
    assert text[13:15] == ["SERVO 9 1400", "SERVO 10 1300"]


INA_ON = [b"#I2C 0x40 2 0x5DC0\n", b"#I2C 0x40 4 0x2EE0\n", b"#I2C 0x40 6 0x0008\n"]  # 24000, 12000, 8 mV


def test_pv1_sketch_and_emulator_give_the_same_replies(pv1):
    from softenvs.hw.emulators.paul import PaulValveEmulator, paul_simulator

    script = pv1_script()
    fw = run_firmware(pv1, INA_ON + script)
    sim, lock = paul_simulator(None, 0)
    with PaulValveEmulator(sim, lock, t_max_ms=1000, noise=False) as emu:
        em = serve(emu, script)
    assert len(fw) == len(script) == len(em)
    states, timed = ("IDLE", "BUSY", "ESTOP"), ("IDLE", "BUSY")
    for line, a, b in zip(script, fw, em):
        assert comparable(a, paul.decode_pv1, states, timed) == comparable(b, paul.decode_pv1, states, timed), \
            f"{line!r}: firmware {a!r}, emulator {b!r}"
    assert fw[0] == paul.encode_pv1("ACK", 1, ["PV1", 3, 1000, 24000])
    assert paul.decode_pv1(fw[1]).fields == ("IDLE", "24000", "12000", "8")
    assert paul.decode_pv1(fw[2]).ints() == (400, 0, -1000)
    assert paul.decode_pv1(fw[3]).ints() == (1000, -1000, 0)


def events(out: list[bytes]) -> list:
    """Firmware output as a list: a tuple of valve pin states per ``#VALVES``, the reply line otherwise."""
    ev, pins = [], []
    for line in out:
        if line.startswith(b"PIN "):
            pins.append(int(line.split()[2]))
            if len(pins) == 6:
                ev.append(tuple(pins))
                pins = []
        else:
            ev.append(line)
    return ev


VALVES = [b"#PIN %d\n" % p for p in (2, 3, 4, 5, 6, 7)]  # inlet 1, exhaust 1, inlet 2, exhaust 2, inlet 3, exhaust 3
SHUT = (0,) * 6


def test_pv1_sketch_times_every_valve_and_never_opens_inlet_and_exhaust_together(pv1):
    enc = paul.encode_pv1
    lines = [*INA_ON, *VALVES, enc("PULSE", 1, [400, 0, -150]), *VALVES,
             b"#T 149\n", *VALVES, b"#T 1\n", *VALVES, enc("READ", 2), b"#T 250\n", *VALVES, enc("READ", 3),
             enc("PULSE", 4, [5000, 300, 0]), b"#T 100\n", enc("PULSE", 5, [-300, 300, 0]), *VALVES,
             b"#T 299\n", *VALVES, b"#T 1\n", *VALVES, enc("PULSE", 6, [5000, 0, 0]), b"#T 999\n", *VALVES,
             b"#T 1\n", *VALVES,
             enc("ESTOP", 7), *VALVES, b"#T 1000\n", *VALVES, enc("PULSE", 8, [10, 10, 10]), enc("READ", 9),
             b"#I2COFF 0x40\n", enc("READ", 10)]
    ev = events(run_firmware(pv1, lines))
    dec = paul.decode_pv1
    assert ev[0] == SHUT  # power-up: every valve shut
    assert dec(ev[1]).ints() == (400, 0, -150)
    assert ev[2] == ev[3] == (1, 0, 0, 0, 0, 1)  # inlet 1 for 400 ms, exhaust 3 for 150 ms
    assert ev[4] == (1, 0, 0, 0, 0, 0)  # exhaust 3 shut after exactly 150 ms
    assert dec(ev[5]).fields[0] == "BUSY"
    assert ev[6] == SHUT and dec(ev[7]).fields[0] == "IDLE"
    # PULSE 5 replaces PULSE 4: bladder 1 from inlet to exhaust (never both open), bladder 2 restarts its 300 ms
    assert ev[10] == ev[11] == (0, 1, 1, 0, 0, 0) and ev[12] == SHUT
    assert dec(ev[13]).ints() == (1000, 0, 0)  # 5000 ms asked: at most t_max
    assert ev[14] == (1, 0, 0, 0, 0, 0) and ev[15] == SHUT
    assert ev[17] == (0, 1, 0, 1, 0, 1)  # ESTOP: exhausts open for t_max ...
    assert ev[18] == SHUT  # ... then shut
    assert ev[19] == enc("NAK", 8, ["ESTOP"]) and dec(ev[20]).fields[0] == "ESTOP"
    assert ev[21] == enc("NAK", 10, ["SENSOR"])  # no INA3221: no made-up voltage


def test_nak_seq_reads_the_seq_of_a_line_without_checksum():
    assert nak_seq(b"READ 31\n") == 31 and nak_seq(b"PI\xffNG 8 *00\n") == 8
    assert nak_seq(b"PING 34\r\r\n") == 0 and nak_seq(b"X" * 300 + b"\n") == 0
