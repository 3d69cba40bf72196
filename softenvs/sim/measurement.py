"""The measurement model of every backend (simulators and hardware rigs): one type, ``Measurement``.

It says where the robot sits in the frame its poses are reported in, and how noisy the sensors
are. A simulator adds the noise to what it reports; a hardware backend carries ``noise_m = 0``
(its readings are measured, they already have their noise). numpy only: every backend imports it
without pulling in a simulator.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


def _rotvec_to_mat(rv) -> np.ndarray:
    rv = np.asarray(rv, float)
    th = np.linalg.norm(rv)
    if th < 1e-12:
        return np.eye(3)
    k = rv / th
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K


@dataclass
class Measurement:
    """Nominal measurement model: where the robot sits in its tracker's frame, and noise.

    translation_m: robot base origin in the frame the poses are reported in (m; the flagship's
    base EM sensor; zero where a robot is tracked in its own base frame). rotvec_rad: rotation of
    the robot frame in that frame (axis-angle, rad). noise_m: std of the tracked positions' noise
    (m), per axis (EM sensor, motion capture, camera). load_noise_kg: std of a load sensor's noise
    (kg; the DTPM's gravity sensor, 0 where there is none).
    """

    translation_m: np.ndarray = field(default_factory=lambda: np.zeros(3))
    rotvec_rad: np.ndarray = field(default_factory=lambda: np.zeros(3))
    noise_m: float = 5e-5
    load_noise_kg: float = 0.0

    def rotation(self) -> np.ndarray:
        return _rotvec_to_mat(self.rotvec_rad)

    def to_dict(self) -> dict:
        """The mapping of a model file (``measurement:``); ``load_noise_kg`` only when set."""
        d = {"translation_m": np.asarray(self.translation_m, float).tolist(),
             "rotvec_rad": np.asarray(self.rotvec_rad, float).tolist(),
             "noise_m": float(self.noise_m)}
        if self.load_noise_kg:
            d["load_noise_kg"] = float(self.load_noise_kg)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "Measurement":
        return cls(np.asarray(d.get("translation_m", [0, 0, 0]), float),
                   np.asarray(d.get("rotvec_rad", [0, 0, 0]), float),
                   float(d.get("noise_m", 5e-5)), float(d.get("load_noise_kg", 0.0)))


__all__ = ["Measurement"]
