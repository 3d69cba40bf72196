"""Per-segment states of the two-segment robot from settled logs (seed 000 Secs. III-B, V-A).

Segment 1's state s1 is the proximal tip displacement from rest in the base frame; segment 2's
state s2 is the distal tip displacement from rest in the proximal tip frame, R1^T (p2 - p1) - o2,
with R1 estimated from s1 by constant curvature (the logs carry positions only) and o2 the rest
offset between the tips. Both are (K, 2) mm (the planar part, eq. 1).

Crosstalk offsets (Sec. III-B, projected on the xy-plane as in Sec. IV-B2):

- Case 1, proximal actuated, distal unpressurised: eta_2 = p2 - (p1 + R1 o2). In the proximal
  frame this is exactly s2 of such a sample (what the distal tip does without its own pressure).
- Case 2, distal actuated, proximal unpressurised: eta_1 = p1 - p1_rest = s1 of such a sample.
"""

from __future__ import annotations

import numpy as np

from ..common.data import Settled
from .cc import Geometry

PROXIMAL, DISTAL = "proximal_tip", "distal_tip"


def segment_states(st: Settled, geometry: Geometry) -> tuple[np.ndarray, np.ndarray]:
    """(s1, s2) (K, 2) mm each: proximal displacement (base frame) and distal displacement in
    the proximal tip frame, both from rest."""
    for r in (PROXIMAL, DISTAL):
        if r not in st.pos:
            raise ValueError(f"a two-segment log must track {PROXIMAL!r} and {DISTAL!r}; "
                             f"this one tracks {list(st.pos)}")
    p1, p2 = st.rel(PROXIMAL), st.rel(DISTAL)
    o2 = st.rest[DISTAL] - st.rest[PROXIMAL]
    d = geometry.local_distal(p1, p2, o2)
    return p1[:, :2].copy(), d[:, :2].copy()


def active_segments(u: np.ndarray, tol: float = 1e-9) -> list[int]:
    """Indices of the segments (3 chambers each) commanded above zero anywhere in u (K, 3S)."""
    u = np.asarray(u)
    return [s for s in range(u.shape[1] // 3) if np.any(np.abs(u[:, 3 * s:3 * s + 3]) > tol)]


__all__ = ["segment_states", "active_segments", "PROXIMAL", "DISTAL"]
