"""Helpers shared by the hardware-bridge tests."""

from __future__ import annotations

import time
from typing import Callable

FAST_TIMEOUT_S = 0.05
"""Reply timeout used by the tests: long against a pty round trip (~0.2 ms), short for the suite."""


def wait_until(predicate: Callable[[], bool], timeout_s: float = 2.0, poll_s: float = 0.005) -> bool:
    """Poll ``predicate`` until it is true or ``timeout_s`` passes; returns its last value."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(poll_s)
    return bool(predicate())
