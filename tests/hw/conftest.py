"""Fixtures for the hardware-bridge tests: real drivers against pty emulators (POSIX only)."""

from __future__ import annotations

import sys

import pytest

if sys.platform == "win32":  # the emulators need pseudo-terminals
    pytest.skip("hardware-bridge tests need POSIX pseudo-terminals", allow_module_level=True)

from softenvs.hw.emulators import RegulatorEmulator  # noqa: E402
from softenvs.hw.regulator import RegulatorDriver  # noqa: E402
from softenvs.hw.safety import Limits  # noqa: E402
from .hw_helpers import FAST_TIMEOUT_S  # noqa: E402


@pytest.fixture
def limits6() -> Limits:
    """The seed 000 rig: six channels, 0-1.6 bar."""
    return Limits.uniform(6, 0.0, 1.6, name="test6")


@pytest.fixture
def emulator():
    """A six-channel regulator emulator (0-1800 mbar, tau 0.1 s, watchdog 1 s), stopped afterwards."""
    emu = RegulatorEmulator(n_channels=6, max_mbar=1800, tau_s=0.1, watchdog_ms=1000).start()
    yield emu
    emu.stop()


@pytest.fixture
def driver(emulator, limits6):
    """A driver on ``emulator`` with the fault tests' short timeout and the host watchdog off."""
    drv = RegulatorDriver(emulator.port, limits6, timeout_s=FAST_TIMEOUT_S, watchdog_s=None, retries=2)
    yield drv
    if not drv.closed:
        try:
            drv.close()
        except Exception:
            pass


@pytest.fixture
def emulated_rig(tmp_path):
    """Factory: ``emulated_rig(n_segments=2, **sections)`` -> (EmulatedRig, path of its pty rig file).

    The emulators are stopped after the test (backends opened on them must be closed by the test).
    """
    from softenvs.hw.emulate import EmulatedRig

    from .hw_helpers import rig_doc, write_yaml

    started = []

    def make(n_segments: int = 2, *, received_log=None, **sections):
        src = write_yaml(tmp_path / f"rig{len(started)}.yaml", rig_doc(n_segments, **sections))
        emu = EmulatedRig(src, received_log=received_log).start()
        started.append(emu)
        return emu, emu.write_rig(tmp_path / f"rig{len(started) - 1}-emulated.yaml")

    yield make
    for emu in started:
        emu.stop()
