"""Rig limits and the command gate (no device involved)."""

from __future__ import annotations

import warnings
from decimal import Decimal
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from softenvs.hw.safety import ClampWarning, CommandError, Limits, LimitsError, clamp_command, to_wire_mbar

RIGS = Path(__file__).resolve().parents[2] / "hw_bridge" / "rigs"


def test_shipped_rig_files_load():
    korn = Limits.from_yaml(RIGS / "korn2026.yaml")
    assert korn.name == "korn2026" and korn.n_channels == 6
    assert korn.max_bar == (1.6,) * 6 and korn.max_rate_bar_s is None
    fiber = Limits.from_yaml(RIGS / "fiberspa.yaml")
    assert fiber.n_channels == 3 and fiber.max_mbar == (400, 400, 400)


def test_rig_file_per_channel_lists_and_rate(tmp_path):
    path = tmp_path / "rig.yaml"
    path.write_text("regulator:\n  channels: 2\n  min_bar: [0.0, 0.1]\n  max_bar: [1.0, 1.5]\n  max_rate_bar_s: 2\n")
    lim = Limits.from_yaml(path)
    assert (lim.min_bar, lim.max_bar, lim.max_rate_bar_s, lim.name) == ((0.0, 0.1), (1.0, 1.5), (2.0, 2.0), "rig")


@pytest.mark.parametrize(
    "text, words",
    [
        ("name: x\n", "no 'regulator' section"),
        ("regulator: [1, 2]\n", "must be a mapping"),
        ("regulator:\n  channels: 2\n  min_bar: 0\n", "lacks \\['max_bar'\\]"),
        ("regulator:\n  channels: 2\n  min_bar: 0\n  max_bar: 1\n  max_bars: 2\n", "unknown key"),
        ("regulator:\n  channels: 0\n  min_bar: 0\n  max_bar: 1\n", "channels must be"),
        ("regulator:\n  channels: 2\n  min_bar: 0\n  max_bar: [1, 2, 3]\n", "3 entries, expected 2"),
        ("regulator:\n  channels: 2\n  min_bar: 1\n  max_bar: 1\n", "must be below"),
        ("regulator:\n  channels: 2\n  min_bar: 0\n  max_bar: .nan\n", "finite"),
        ("regulator:\n  channels: 2\n  min_bar: 0\n  max_bar: 500\n", "not plausible"),
        ("regulator:\n  channels: 2\n  min_bar: 0\n  max_bar: 1\n  max_rate_bar_s: -1\n", "positive"),
        ("regulator:\n  channels: 1\n  min_bar: 0.0001\n  max_bar: 0.0009\n", "no whole mbar"),
        ("regulator: {channels: 2\n", "not valid YAML"),
    ],
)
def test_bad_rig_files_raise_limits_error_naming_the_file(tmp_path, text, words):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(LimitsError, match=words) as info:
        Limits.from_yaml(path)
    assert "\n" not in str(info.value)


def test_missing_rig_file_raises_limits_error(tmp_path):
    with pytest.raises(LimitsError, match="cannot read rig file"):
        Limits.from_yaml(tmp_path / "absent.yaml")


def test_mbar_limits_round_inwards():
    lim = Limits((0.0505, -0.2), (1.2345, 1.6))
    assert lim.min_mbar == (51, -200)
    assert lim.max_mbar == (1234, 1600)


LIM = Limits.uniform(3, 0.0, 1.6)

REJECTED = [
    (None, "is None"),
    ("0.5 0.5 0.5", "is a str"),
    (b"\x00\x01\x02", "is a bytes"),
    ({0: 1.0, 1: 1.0, 2: 1.0}, "no channel order"),
    ({0.1, 0.2, 0.3}, "no channel order"),
    (0.5, "single float"),
    (True, "single bool"),
    (np.float64(0.5), "single float64"),
    ([0.5, 0.5], r"shape \(2,\)"),
    ([0.5] * 4, r"shape \(4,\)"),
    ([], r"shape \(0,\)"),
    ([[0.5, 0.5, 0.5]], r"shape \(1, 3\)"),
    ([[0.5], [0.5, 0.5], 0.5], "not a flat sequence"),
    (np.zeros((3, 1)), r"shape \(3, 1\)"),
    ([0.5, float("nan"), 0.5], "channel 2 is nan"),
    ([float("inf"), 0.5, 0.5], "channel 1 is inf"),
    ([0.5, 0.5, -np.inf], "channel 3 is -inf"),
    (np.array([True, False, True]), "booleans"),
    ([True, False, True], "booleans"),
    ([1 + 2j, 0, 0], "complex"),
    (["0.5", "0.5", "0.5"], "strings"),
    ([0.5, None, 0.5], "channel 2 is a NoneType"),
    ([0.5, "a", object()], "channel 2 is a str"),
    ([10**400, 0, 0], "cannot be converted"),
    ((x for x in [0.5, 0.5, 0.5]), r"shape \(\)"),
    (np.array([np.datetime64("2024-01-01")] * 3), "datetimes"),
]


@pytest.mark.parametrize("command, words", REJECTED, ids=[repr(c)[:30] for c, _ in REJECTED])
def test_invalid_commands_raise_command_error(command, words):
    with pytest.raises(CommandError, match=words) as info:
        clamp_command(command, LIM)
    assert isinstance(info.value, ValueError) and "\n" not in str(info.value)


@pytest.mark.parametrize(
    "command, expected",
    [
        ([0.0, 0.8, 1.6], [0.0, 0.8, 1.6]),
        ((0, 1, 1), [0.0, 1.0, 1.0]),
        (np.array([0.1, 0.2, 0.3], dtype=np.float32), np.array([0.1, 0.2, 0.3], dtype=np.float32).astype(float)),
        (np.array([0, 1, 1], dtype=np.uint8), [0.0, 1.0, 1.0]),
        ([Decimal("0.5"), Fraction(1, 4), np.int16(1)], [0.5, 0.25, 1.0]),
    ],
)
def test_valid_commands_pass_unchanged(command, expected):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out = clamp_command(command, LIM)
    assert out.dtype == np.float64 and out.shape == (3,)
    np.testing.assert_array_equal(out, expected)


def test_out_of_range_values_are_clipped_with_a_warning():
    with pytest.warns(ClampWarning, match=r"ch1 -0\.5->0, ch2 1e\+300->1\.6"):
        out = clamp_command([-0.5, 1e300, 0.7], LIM)
    np.testing.assert_array_equal(out, [0.0, 1.6, 0.7])
    if np.finfo(np.longdouble).max > 1e4000:  # extended precision: finite values beyond float64
        with pytest.warns(ClampWarning):
            out = clamp_command(np.array([1, 2, -3], dtype=np.longdouble) * np.longdouble("1e4000"), LIM)
        np.testing.assert_array_equal(out, [1.6, 1.6, 0.0])


def test_clamp_does_not_modify_its_input():
    command = np.array([2.0, 0.5, -1.0])
    with pytest.warns(ClampWarning):
        clamp_command(command, LIM)
    np.testing.assert_array_equal(command, [2.0, 0.5, -1.0])


def test_rate_limit_bounds_the_step_per_elapsed_time():
    lim = Limits.uniform(3, 0.0, 1.6, max_rate_bar_s=2.0)
    with pytest.warns(ClampWarning, match="rate-limited"):
        out = clamp_command([1.6, 0.0, 0.05], lim, previous=[0.0, 1.0, 0.0], dt_s=0.1)
    np.testing.assert_allclose(out, [0.2, 0.8, 0.05])
    np.testing.assert_array_equal(clamp_command([1.6, 0.0, 0.0], lim), [1.6, 0.0, 0.0])  # no previous: range only
    with pytest.raises(CommandError, match="dt_s"):
        clamp_command([0.1, 0.1, 0.1], lim, previous=[0.0] * 3, dt_s=float("nan"))


def test_to_wire_mbar_never_leaves_the_limits():
    lim = Limits((0.0505, 0.0, 0.0), (1.2345, 1.6, 1.6))
    assert to_wire_mbar([0.0505, 1.2345, 0.0004], lim) == (51, 1234, 0)
    assert to_wire_mbar([0.0, 99.0, -3.0], lim) == (51, 1600, 0)
    with pytest.raises(CommandError):
        to_wire_mbar([0.1, float("nan"), 0.1], lim)
