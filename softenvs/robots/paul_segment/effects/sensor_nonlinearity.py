"""sensor_nonlinearity: hysteresis and saturation of the conductive-rubber stretch cords."""

from __future__ import annotations

import numpy as np

from ....effects.base import Effect, Param, register

N_PLAYS = 8


@register
class CordNonlinearity(Effect):
    """The silicone-modified cords of seed 001 (Fig. 4b, Fig. 7): still negative piezoresistive
    and monotone on both branches, but with a hysteresis loop that closes when the cord returns to
    rest, and saturation at large stretch (earlier on the pre-stressed segment).

    Hysteresis: a Prandtl-Ishlinskii sum of ``N_PLAYS`` one-sided play operators on the strain,
    radii ``width * k / N_PLAYS`` (k = 1..N_PLAYS), equal weights: ``y_k = clip(y_k, e - r_k, e)``,
    so the resistance lags behind on stretching, follows on relaxing, and the loop closes at the
    rest strain; ``hysteresis`` is the weight of the play part against the instantaneous strain.
    Saturation: the resistance drop tends to ``gauge * saturation_strain``:
    ``x = gauge * s * tanh(e_h / s)`` with ``e_h = (1 - w) e + w mean_k(y_k)``.

    hysteresis: weight w of the play part (1). width: largest play radius (strain, 1).
    saturation_strain: strain scale s of the saturation (1).
    """

    name = "sensor_nonlinearity"
    robots = ("paul",)
    signature_text = ("residual in the cord voltages, not in the tip position (hysteresis and"
                      " saturation of the cords)")
    params = (
        Param("hysteresis", "1", 0.6, 0.0, 1.0, "weight of the play (hysteretic) part",
              fit_start=0.0),
        Param("width", "1", 0.08, 1e-4, 0.5, "largest play radius, strain"),
        Param("saturation_strain", "1", 0.5, 0.05, 10.0, "strain scale of the saturation",
              fit_start=10.0),
    )

    def reset(self, rng: np.random.Generator) -> None:
        self._y = None  # play states (3, N_PLAYS), set to the first strain read (rest)

    def sensor_response(self, strain: np.ndarray) -> np.ndarray:
        e = np.asarray(strain, float)
        r = float(self["width"]) * np.arange(1, N_PLAYS + 1) / N_PLAYS
        if self._y is None:
            self._y = np.repeat(e[:, None], N_PLAYS, axis=1)
        self._y = np.clip(self._y, e[:, None] - r[None, :], e[:, None])
        w = float(self["hysteresis"])
        eh = (1.0 - w) * e + w * self._y.mean(axis=1)
        s = float(self["saturation_strain"])
        return self.robot.sensors.gauge * s * np.tanh(eh / s)

    def state(self) -> dict:
        return {} if self._y is None else {"play_strain": self._y.mean(axis=1).tolist()}
