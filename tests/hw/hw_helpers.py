"""Helpers shared by the hardware-bridge tests."""

from __future__ import annotations

import time
from typing import Callable

FAST_TIMEOUT_S = 0.1
"""Reply timeout of the fault tests: 500x a pty round trip (~0.2 ms), short enough for the suite."""

SAFE_TIMEOUT_S = 1.0
"""Reply timeout where no fault is injected, so that a loaded CI machine cannot fail the test."""


def wait_until(predicate: Callable[[], bool], timeout_s: float = 2.0, poll_s: float = 0.005) -> bool:
    """Poll ``predicate`` until it is true or ``timeout_s`` passes; returns its last value."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(poll_s)
    return bool(predicate())
