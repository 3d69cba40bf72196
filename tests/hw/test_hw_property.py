"""Property: whatever a caller passes to RegulatorDriver, nothing outside the limits reaches the device.

Thousands of random inputs (floats with NaN/inf, huge integers, wrong lengths, wrong types,
nested lists, numpy arrays of any dtype) go through the real driver, over the pty, to the
emulator, which decodes every line independently. The check reads only what the emulator
received.
"""

from __future__ import annotations

import time
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from softenvs.hw.emulators import RegulatorEmulator
from softenvs.hw.regulator import RegulatorDriver
from softenvs.hw.safety import ClampWarning, CommandError, Limits
from .hw_helpers import SAFE_TIMEOUT_S

N = 6
LIMITS = Limits((0.0, 0.0, 0.05, 0.0, 0.1, -0.2), (1.6, 1.2, 1.6, 0.8, 1.6, 1.0), name="property")

anything = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(-3.0, 3.0),
    st.integers(-(10**30), 10**30),
    st.integers(-(10**400), 10**400),
    st.none(),
    st.booleans(),
    st.text(max_size=4),
    st.binary(max_size=4),
    st.complex_numbers(),
    st.decimals(allow_nan=True, allow_infinity=True, places=3),
    st.fractions(max_denominator=1000),
)
good_value = st.one_of(
    st.floats(-5.0, 5.0), st.floats(-1e308, 1e308), st.integers(-5, 5), st.sampled_from([0.0, 1.6, -0.0, 1e-300])
)
dtypes = st.sampled_from(
    [np.float64, np.float32, np.float16, np.longdouble, np.int8, np.int64, np.uint16, np.uint64, np.bool_, np.complex128]
)
well_formed = st.lists(good_value, min_size=N, max_size=N)  # right length: must go through, clipped
branches = [
    well_formed,
    well_formed,  # three entries: about a third of the inputs reach the wire
    well_formed,
    st.lists(good_value | anything, min_size=N, max_size=N),  # right length, some wrong types
    st.lists(good_value, min_size=0, max_size=2 * N),  # wrong lengths mostly
    hnp.arrays(dtypes, st.sampled_from([(N,), (N,), (N - 1,), (N + 1,), (N, 1), (2, 3), (), (0,)])),
    st.lists(st.lists(good_value, max_size=N), max_size=N),  # nested, often ragged
    st.tuples(*[good_value] * N).map(lambda t: (x for x in t)),  # a generator
    st.dictionaries(st.integers(0, N), good_value, max_size=N),
    st.sets(st.floats(0, 1), max_size=N),
    anything,
]
# sampled_from + flatmap picks a branch uniformly (st.one_of would flatten `anything` into 11 branches)
commands = st.sampled_from(branches).flatmap(lambda branch: branch)


def _check_all_received_sets(emu: RegulatorEmulator) -> int:
    lo, hi = LIMITS.min_mbar, LIMITS.max_mbar
    sets = emu.commands("SET")
    assert all(c.error is None for c in emu.received), "every line on the wire must decode"
    n_commands = len({c.seq for c in sets})  # a retransmission after a slow reply repeats its seq
    for cmd in sets:
        assert len(cmd.values_mbar) == N
        for v, a, b, amin, amax in zip(cmd.values_mbar, lo, hi, LIMITS.min_bar, LIMITS.max_bar):
            assert a <= v <= b, f"{cmd.raw} leaves the limits"
            assert amin <= v / 1000.0 <= amax
    return n_commands


def test_no_command_outside_the_limits_ever_reaches_the_device():
    counts = {"sent": 0, "refused": 0}
    with RegulatorEmulator(n_channels=N, min_mbar=-1000, max_mbar=5000) as emu:
        with RegulatorDriver(emu.port, LIMITS, timeout_s=SAFE_TIMEOUT_S, watchdog_s=None) as drv:

            @settings(
                max_examples=1500,
                deadline=None,
                database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much],
            )
            @given(st.lists(commands, min_size=1, max_size=4))
            def run(batch):
                for command in batch:
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore", ClampWarning)
                        try:
                            sent = drv.set_pressures(command)
                        except CommandError as exc:
                            assert "\n" not in str(exc)
                            counts["refused"] += 1
                            continue
                    counts["sent"] += 1
                    last = emu.commands("SET")[-1]
                    assert last.values_bar == tuple(sent)  # what the driver reports is what the device got

            run()
        n_sets = _check_all_received_sets(emu)
    assert n_sets == counts["sent"]
    assert counts["sent"] + counts["refused"] >= 2000  # thousands of inputs
    assert counts["sent"] >= 500 and counts["refused"] >= 500  # both paths are exercised


def test_rate_limited_commands_respect_the_rate_over_the_wire():
    rate = 4.0  # bar/s
    limits = Limits.uniform(N, 0.0, 1.6, max_rate_bar_s=rate)
    steps: list[tuple[float, float]] = []  # (time before the previous call, time after this call)
    with RegulatorEmulator(n_channels=N) as emu:
        t_prev = time.monotonic()  # the driver's opening vent is the first reference
        with RegulatorDriver(emu.port, limits, timeout_s=SAFE_TIMEOUT_S, watchdog_s=None) as drv:

            @settings(max_examples=300, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow])
            @given(st.lists(st.floats(-1.0, 3.0), min_size=N, max_size=N))
            def run(command):
                nonlocal t_prev
                t_call = time.monotonic()
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", ClampWarning)
                    drv.set_pressures(command)
                steps.append((t_prev, time.monotonic()))
                t_prev = t_call

            run()
        sets = emu.commands("SET")
    by_seq = {c.seq: c for c in sets}  # one entry per call, even if a slow reply caused a retransmission
    assert len(by_seq) == len(steps) >= 300
    previous = np.zeros(N)
    for cmd, (t_from, t_to) in zip(by_seq.values(), steps):
        now = np.asarray(cmd.values_mbar, dtype=float)
        allowed = rate * 1000.0 * (t_to - t_from) + 1.0  # + rounding to whole mbar
        assert np.all(np.abs(now - previous) <= allowed), f"{cmd.raw} steps faster than {rate} bar/s"
        previous = now


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")])
def test_a_single_non_finite_channel_refuses_the_whole_command(bad):
    with RegulatorEmulator(n_channels=N, min_mbar=-1000, max_mbar=5000) as emu:
        with RegulatorDriver(emu.port, LIMITS, timeout_s=SAFE_TIMEOUT_S, watchdog_s=None) as drv:
            drv.set_pressures([0.5] * N)
            with pytest.raises(CommandError, match="NaN and infinite pressures are refused"):
                drv.set_pressures([0.5, 0.5, bad, 0.5, 0.5, 0.5])
        assert len(emu.commands("SET")) == 1
