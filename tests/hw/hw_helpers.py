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


def rig_doc(n_segments: int = 2, *, base: str | None = "0B", **sections) -> dict:
    """A rig file mapping for emulated tests: short timeouts and settles; ``sections`` update it."""
    tips = {"proximal_tip": "0C", "distal_tip": "0A"} if n_segments == 2 else {"distal_tip": "0A"}
    doc = {
        "name": f"test{n_segments}seg",
        "regulator": {"port": "/dev/null", "channels": 3 * n_segments, "min_bar": 0.0, "max_bar": 1.6,
                      "timeout_s": SAFE_TIMEOUT_S, "watchdog_s": 1.0},
        "tracker": {"port": "/dev/null", "base": base, "tips": tips, "timeout_s": SAFE_TIMEOUT_S},
        "settle": {"rest_s": 0.0, "still_tolerance_mm": None, "hold_s": 0.05},
        "emulate": {"tau_s": 0.005, "firmware_max_bar": 1.8, "seed": 0, "watchdog_ms": 1000,
                    "base_quat_wxyz": [0.9553, 0.1773, 0.2364, 0.0]},  # base sensor tilted 0.6 rad
    }
    for key, value in sections.items():
        if isinstance(value, dict) and isinstance(doc.get(key), dict):
            doc[key] = {**doc[key], **value}
        else:
            doc[key] = value
    return doc


def write_yaml(path, doc: dict):
    """Write ``doc`` as YAML to ``path``; returns the path."""
    import yaml

    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path
