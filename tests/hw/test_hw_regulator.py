"""RegulatorDriver against the regulator emulator over a pseudo-terminal (no mocks)."""

from __future__ import annotations

import json
import math
import os
import threading
import time
import tty

import numpy as np
import pytest
import serial

from softenvs.hw import protocol
from softenvs.hw.emulators import RegulatorEmulator
from softenvs.hw.errors import (
    DeviceDisconnected,
    DeviceMismatch,
    DeviceProtocolError,
    DeviceTimeout,
    EStopLatched,
)
from softenvs.hw.regulator import RegulatorDriver
from softenvs.hw.safety import ClampWarning, CommandError, Limits
from .hw_helpers import FAST_TIMEOUT_S, SAFE_TIMEOUT_S, wait_until


def n_lines(emu: RegulatorEmulator) -> int:
    with emu._lock:
        return len(emu.received)


# ---------------------------------------------------------------- connect


def test_connect_pings_then_vents(driver, emulator):
    assert driver.device.version == protocol.PROTOCOL_VERSION
    assert driver.device.n_channels == 6
    assert driver.device.max_bar == (1.8,) * 6 and driver.device.watchdog_s == 1.0
    verbs = [c.verb for c in emulator.commands()]
    assert verbs[:2] == ["PING", "VENT"]


def test_connect_to_a_silent_port_times_out(limits6):
    master, slave = os.openpty()
    tty.setraw(slave)
    try:
        t0 = time.monotonic()
        with pytest.raises(DeviceTimeout, match="no valid PING reply .* within 0.2 s"):
            RegulatorDriver(os.ttyname(slave), limits6, timeout_s=FAST_TIMEOUT_S, connect_timeout_s=0.2)
        assert time.monotonic() - t0 < 1.0
    finally:
        os.close(master)
        os.close(slave)


def test_connect_to_a_missing_port_raises_disconnected(limits6):
    with pytest.raises(DeviceDisconnected, match="cannot open serial port /dev/does-not-exist"):
        RegulatorDriver("/dev/does-not-exist", limits6)


def test_connect_refuses_a_channel_count_mismatch(limits6):
    with RegulatorEmulator(n_channels=3) as emu:
        with pytest.raises(DeviceMismatch, match="drives 3 channels but the rig file has 6"):
            RegulatorDriver(emu.port, limits6, timeout_s=FAST_TIMEOUT_S)


def test_connect_refuses_limits_wider_than_the_firmware(limits6):
    with RegulatorEmulator(n_channels=6, max_mbar=[1800, 1800, 1000, 1800, 1800, 1800]) as emu:
        with pytest.raises(DeviceMismatch, match="channel 3: rig limits 0..1.6 bar exceed the firmware's 0..1 bar"):
            RegulatorDriver(emu.port, limits6, timeout_s=FAST_TIMEOUT_S)
        assert not any(c.verb == "SET" for c in emu.commands())


@pytest.mark.parametrize(
    "kwargs, error, words",
    [
        ({"timeout_s": 0}, ValueError, "timeout_s"),
        ({"watchdog_s": -1}, ValueError, "watchdog_s"),
        ({"retries": -1}, ValueError, "retries"),
    ],
)
def test_constructor_validates_arguments(emulator, limits6, kwargs, error, words):
    with pytest.raises(error, match=words):
        RegulatorDriver(emulator.port, limits6, **kwargs)


def test_constructor_needs_limits(emulator):
    with pytest.raises(TypeError, match="Limits"):
        RegulatorDriver(emulator.port, [0.0, 1.6])


# ---------------------------------------------------------------- round trips


def test_set_pressures_round_trip(driver, emulator):
    sent = driver.set_pressures([0.0, 0.25, 0.5, 1.0, 1.2345, 1.6])
    np.testing.assert_array_equal(sent, [0.0, 0.25, 0.5, 1.0, 1.234, 1.6])
    last = emulator.commands("SET")[-1]
    assert last.values_mbar == (0, 250, 500, 1000, 1234, 1600)
    assert emulator.setpoints_mbar == (0, 250, 500, 1000, 1234, 1600)
    assert emulator.state == "RUN"


def test_status_reports_first_order_dynamics(driver, emulator):
    driver.set_pressures([1.0, 0.5, 0.0, 0.0, 0.0, 1.6])
    time.sleep(0.05)
    status = driver.status()
    set_t = emulator.commands("SET")[-1].t_s
    status_t = emulator.commands("STATUS")[-1].t_s
    rise = 1.0 - math.exp(-(status_t - set_t) / emulator.tau_s)
    assert status.state == "RUN"
    np.testing.assert_allclose(status.pressures_bar, np.array([1.0, 0.5, 0, 0, 0, 1.6]) * rise, atol=0.0011)
    assert 0.3 < rise < 0.99  # the pressure is visibly on its way, not already there


def test_out_of_range_values_are_clipped_before_encoding(driver, emulator):
    with pytest.warns(ClampWarning, match="ch1 2.5->1.6"):
        sent = driver.set_pressures([2.5, -1.0, 0.1, 0.1, 0.1, 0.1])
    np.testing.assert_array_equal(sent, [1.6, 0.0, 0.1, 0.1, 0.1, 0.1])
    assert emulator.commands("SET")[-1].values_mbar == (1600, 0, 100, 100, 100, 100)


@pytest.mark.parametrize("bad", [None, [0.1] * 5, [float("nan")] * 6, "1 1 1 1 1 1", [[0.1] * 6]])
def test_invalid_commands_send_nothing(driver, emulator, bad):
    before = n_lines(emulator)
    with pytest.raises(CommandError):
        driver.set_pressures(bad)
    assert n_lines(emulator) == before


def test_rate_limit_is_applied_over_the_wire(emulator):
    limits = Limits.uniform(6, 0.0, 1.6, max_rate_bar_s=1.0)
    t_before_open = time.monotonic()  # the driver vents on open; its rate limit starts from that vent
    with RegulatorDriver(emulator.port, limits, timeout_s=SAFE_TIMEOUT_S, watchdog_s=None) as drv:
        with pytest.warns(ClampWarning, match="rate-limited"):
            drv.set_pressures([1.6] * 6)
        bound_mbar = 1000.0 * (time.monotonic() - t_before_open) + 1
        assert max(emulator.commands("SET")[-1].values_mbar) <= bound_mbar < 1600


def test_concurrent_callers_share_the_port_safely(driver, emulator):
    errors = []

    def worker(level: float) -> None:
        try:
            for _ in range(100):
                driver.set_pressures([level] * 6)
        except Exception as exc:  # collected and asserted below
            errors.append(exc)

    threads = [threading.Thread(target=worker, args=(lvl,)) for lvl in (0.3, 0.6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=20)
    assert errors == []
    sets = emulator.commands("SET")
    assert len({c.seq for c in sets}) == 200  # a slow reply may cause a retransmission with the same seq
    assert all(c.error is None for c in emulator.received)
    assert {c.values_mbar[0] for c in sets} == {300, 600}


def test_emulator_writes_a_json_lines_log(tmp_path, limits6):
    log = tmp_path / "commands.jsonl"
    with RegulatorEmulator(log_path=log) as emu:
        with RegulatorDriver(emu.port, limits6, timeout_s=FAST_TIMEOUT_S, watchdog_s=None) as drv:
            drv.set_pressures([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
        recorded = len(emu.received)
    rows = [json.loads(line) for line in log.read_text().splitlines()]
    assert len(rows) == recorded
    set_rows = [r for r in rows if r["verb"] == "SET"]
    assert set_rows[0]["values_mbar"] == [100, 200, 300, 400, 500, 600]
    assert all(r["t_s"] > 0 and r["wall_time_s"] > 1e9 for r in rows)
    assert rows[-1]["verb"] == "VENT"


# ---------------------------------------------------------------- venting


def test_close_vents_and_blocks_further_use(driver, emulator):
    driver.set_pressures([1.0] * 6)
    driver.close()
    assert emulator.commands()[-1].verb == "VENT"
    assert emulator.setpoints_mbar == (0,) * 6
    assert driver.closed
    with pytest.raises(DeviceDisconnected, match="closed"):
        driver.set_pressures([0.1] * 6)
    driver.close()  # idempotent


def test_exception_in_with_block_vents(emulator, limits6):
    with pytest.raises(RuntimeError, match="controller crashed"):
        with RegulatorDriver(emulator.port, limits6, timeout_s=FAST_TIMEOUT_S, watchdog_s=None) as drv:
            drv.set_pressures([1.2] * 6)
            assert emulator.setpoints_mbar == (1200,) * 6
            raise RuntimeError("controller crashed")
    assert emulator.commands()[-1].verb == "VENT"
    assert emulator.setpoints_mbar == (0,) * 6


def test_host_watchdog_vents_after_silence_and_rearms(emulator, limits6):
    with RegulatorDriver(emulator.port, limits6, timeout_s=FAST_TIMEOUT_S, watchdog_s=0.1) as drv:
        drv.set_pressures([1.0] * 6)
        t_set = emulator.commands("SET")[-1].t_s
        assert wait_until(lambda: emulator.setpoints_mbar == (0,) * 6, timeout_s=2.0)
        vent = [c for c in emulator.commands("VENT") if c.t_s > t_set][0]
        assert 0.1 <= vent.t_s - t_set < 2.5  # upper bound loose: loaded CI machines
        assert wait_until(lambda: drv.watchdog_trips == 1, timeout_s=2.0)  # counted after the vent
        drv.set_pressures([0.5] * 6)
        assert emulator.setpoints_mbar == (500,) * 6


def test_host_watchdog_stays_quiet_while_commands_flow(emulator, limits6):
    with RegulatorDriver(emulator.port, limits6, timeout_s=SAFE_TIMEOUT_S, watchdog_s=0.3) as drv:
        t_end = time.monotonic() + 0.5
        while time.monotonic() < t_end:
            drv.set_pressures([0.4] * 6)
            time.sleep(0.03)
        assert drv.watchdog_trips == 0
        first_set = emulator.commands("SET")[0].t_s
        assert not any(c.t_s > first_set for c in emulator.commands("VENT"))


def test_heartbeat_keeps_the_device_watchdog_fed_during_a_hold(limits6):
    with RegulatorEmulator(watchdog_ms=400) as emu:
        with RegulatorDriver(emu.port, limits6, timeout_s=SAFE_TIMEOUT_S, watchdog_s=None) as drv:
            drv.set_pressures([0.8] * 6)
            time.sleep(0.9)  # a quasi-static hold, 2.25 device watchdog periods long
            assert emu.state == "RUN" and emu.watchdog_trips == 0
            assert drv.status().state == "RUN"
            assert len(emu.commands("PING")) >= 3


def test_device_watchdog_vents_when_the_host_goes_silent():
    with RegulatorEmulator(watchdog_ms=200) as emu:
        with serial.Serial(emu.port, timeout=0.5) as raw:
            raw.write(protocol.encode_set(1, [900] * 6))
            assert protocol.decode(raw.readline()).verb == "ACK"
            assert emu.state == "RUN"
            assert wait_until(lambda: emu.state == "WDOG", timeout_s=1.0)
            assert emu.setpoints_mbar == (0,) * 6 and emu.watchdog_trips == 1
            raw.write(protocol.encode("STATUS", 2))
            assert protocol.decode(raw.readline()).fields[0] == "WDOG"


def test_estop_latches_until_resume(driver, emulator):
    driver.set_pressures([1.0] * 6)
    driver.estop()
    assert emulator.state == "ESTOP" and emulator.setpoints_mbar == (0,) * 6
    before = n_lines(emulator)
    with pytest.raises(EStopLatched, match="resume"):
        driver.set_pressures([0.5] * 6)
    assert n_lines(emulator) == before  # refused on the host, nothing sent
    driver.vent()
    assert emulator.state == "ESTOP"  # VENT does not clear the latch
    driver.resume()
    assert emulator.state == "VENTED"
    driver.set_pressures([0.5] * 6)
    assert emulator.setpoints_mbar == (500,) * 6


def test_estop_latched_on_the_device_is_reported(driver, emulator):
    driver.set_pressures([1.0] * 6)
    with emulator._lock:
        emulator._execute(protocol.Message("ESTOP", 0), (), time.monotonic())  # the panel button
    with pytest.raises(EStopLatched, match="emergency stop is latched"):
        driver.set_pressures([0.5] * 6)
    assert emulator.setpoints_mbar == (0,) * 6


def test_device_clamping_is_detected_and_vents(driver, emulator):
    with emulator._lock:
        emulator.max_mbar = (1000,) * 6  # firmware reflashed with lower limits behind our back
    with pytest.raises(DeviceMismatch, match="device applied \\[1000"):
        driver.set_pressures([1.5] * 6)
    assert emulator.commands()[-1].verb == "VENT"
    assert emulator.setpoints_mbar == (0,) * 6


# ---------------------------------------------------------------- faults


@pytest.mark.parametrize("fault", ["drop_replies", "garble_replies", "bad_crc_replies", "partial_replies", "nak_crc"])
def test_transient_faults_are_retried(driver, emulator, fault):
    emulator.inject(**{fault: 2})  # retries=2: the third attempt gets through
    sent = driver.set_pressures([0.7] * 6)
    np.testing.assert_array_equal(sent, [0.7] * 6)
    assert emulator.setpoints_mbar == (700,) * 6
    assert len(emulator.commands("SET")) == 3


@pytest.mark.parametrize(
    "fault, error, words, executed",
    [
        ("drop_replies", DeviceTimeout, "no reply from .* to SET seq \\d+ after 3 attempt\\(s\\) of 0.1 s", True),
        ("garble_replies", DeviceProtocolError, "after 3 attempt\\(s\\); last: line is empty or not printable ASCII", True),
        ("bad_crc_replies", DeviceProtocolError, "last: checksum mismatch", True),
        ("partial_replies", DeviceProtocolError, "last: partial line", True),
        ("nak_crc", DeviceProtocolError, "last: NAK CRC", False),
    ],
)
def test_persistent_faults_raise_clear_errors_and_vent(driver, emulator, fault, error, words, executed):
    driver.set_pressures([0.3] * 6)
    emulator.inject(**{fault: 1000})
    t0 = time.monotonic()
    with pytest.raises(error, match=words) as info:
        driver.set_pressures([0.9] * 6)
    assert time.monotonic() - t0 < 4 * FAST_TIMEOUT_S + 0.5  # bounded: 3 attempts + one vent attempt
    assert "\n" not in str(info.value)
    assert emulator.commands()[-1].verb == "VENT"  # the driver tried to vent
    if executed:  # the device executed the vent even though its reply was lost
        assert emulator.setpoints_mbar == (0,) * 6


def test_late_reply_to_a_retried_command_is_accepted(driver, emulator):
    emulator.inject(delay_s=1.5 * FAST_TIMEOUT_S)  # later than one attempt, earlier than two
    driver.set_pressures([0.2] * 6)
    assert emulator.setpoints_mbar == (200,) * 6


def test_replies_later_than_all_attempts_time_out_and_stale_ones_are_skipped(driver, emulator):
    emulator.inject(delay_s=5 * FAST_TIMEOUT_S)
    with pytest.raises(DeviceTimeout, match="after 3 attempt"):
        driver.set_pressures([0.2] * 6)
    emulator.inject(delay_s=0.0)
    driver.set_pressures([0.4] * 6)
    time.sleep(5.5 * FAST_TIMEOUT_S)  # the delayed replies to the old seqs arrive now
    np.testing.assert_array_equal(driver.set_pressures([0.6] * 6), [0.6] * 6)
    assert driver.status().state == "RUN"


def test_disconnect_raises_device_disconnected(driver, emulator):
    driver.set_pressures([0.5] * 6)
    emulator.inject(disconnect_after=n_lines(emulator) + 1)  # the next line pulls the cable
    with pytest.raises(DeviceDisconnected, match="failed while (reading|writing)"):
        driver.set_pressures([0.6] * 6)
    with pytest.raises(DeviceDisconnected):
        driver.status()
    with pytest.raises(DeviceDisconnected, match="while venting on close"):
        driver.close()
    assert driver.closed


def test_disconnect_while_idle_is_caught_by_the_watchdog_thread(limits6):
    with RegulatorEmulator(watchdog_ms=100) as emu:
        drv = RegulatorDriver(emu.port, limits6, timeout_s=FAST_TIMEOUT_S, watchdog_s=None)
        emu.disconnect()
        assert wait_until(lambda: drv.background_error is not None, timeout_s=2.0)  # heartbeat every 25 ms
        with pytest.raises(DeviceDisconnected, match="in the watchdog thread"):
            drv.set_pressures([0.1] * 6)
        with pytest.raises(DeviceDisconnected):
            drv.close()


def test_unknown_fault_switch_is_refused(emulator):
    with pytest.raises(ValueError, match="unknown fault switch"):
        emulator.inject(explode=1)


def test_emulator_naks_damaged_and_unknown_lines():
    with RegulatorEmulator() as emu:
        with serial.Serial(emu.port, timeout=0.5) as raw:
            for line, reason in [
                (b"SET 5 1 2 3 4 5 6 *00\n", "CRC"),
                (b"SET 6 1\n", "FRAME"),
                (protocol.encode_set(7, [1, 2]), "LEN"),
                (b"FLY 8 *" + f"{protocol.crc8(b'FLY 8'):02X}".encode() + b"\n", "VERB"),
            ]:
                raw.write(line)
                reply = protocol.decode(raw.readline())
                assert (reply.verb, reply.fields) == ("NAK", (reason,))
        assert [c.error is None for c in emu.received] == [False, False, True, False]
