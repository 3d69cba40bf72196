"""The generic loop's search over switch (threshold) parameters (softenvs.loop.generic).

A toy robot, one channel in mm per command x (mm): y = gain * x, plus a step of ``jump_mm`` on
every command whose x exceeds the effect's threshold ``thr_mm`` (a stick/slip-like switch). The
cost is piecewise constant in thr_mm, so least squares alone keeps its start; the search tries
one value between each pair of consecutive compared x and must land in the true bracket.
"""

import numpy as np
import pytest

from softenvs.effects.base import Effect, Param, register
from softenvs.loop import generic
from softenvs.loop.generic import ChannelGroup, LoopAdapter, NominalParam

KIND = "toy_switch_test"


@register
class _Step(Effect):
    name = "step"
    robots = (KIND,)
    params = (Param("thr_mm", "mm", 5.0, 0.0, 10.0, "switch threshold on x", fit_start=1.0,
                    switch=True),
              Param("jump_mm", "mm", 2.0, 0.0, 5.0, "step above the threshold", fit_start=0.5))

    def reset(self, rng):
        self.seen = []

    def apply(self, x):
        self.seen.append(np.asarray(x, float))
        return np.where(x > float(self["thr_mm"]), float(self["jump_mm"]), 0.0)

    def switch_values(self):
        return {"thr_mm": np.concatenate(self.seen) if self.seen else np.zeros(0)}


class _Toy(LoopAdapter):
    env_id, kind, primary = "Toy-v0", KIND, "y"
    nominal = [NominalParam("gain", "1", 0.5, 2.0, 1.0, "y per x")]
    groups = [ChannelGroup("y", "mm", (0,), 0.01)]

    def base_robot(self):
        return None

    def simulate(self, nominal_values, effects, log):
        y = nominal_values["gain"] * log
        for e in effects:
            y = y + e.apply(log)
        return y[:, None]

    def measured(self, log):
        return self.y[:, None]

    def blocks(self, log):
        return np.arange(len(log))

    def noise_floor(self, log):
        return {"y_mm": 0.01}


def test_switch_parameter_is_searched_into_its_bracket_and_reported():
    rng = np.random.default_rng(0)
    x = rng.uniform(0.0, 10.0, 40)
    a = _Toy()
    a.y = 1.2 * x + np.where(x > 6.3, 2.0, 0.0) + rng.normal(0, 0.01, len(x))
    r = generic.calibrate(x, a, {"step": {}})
    p = r.params["step.thr_mm"]
    train = np.sort(x[r.train])
    below, above = train[train < 6.3].max(), train[train > 6.3].min()
    # the bracket is the gap between the training commands around the true threshold
    assert p["identified"] and p["ci95"] is None
    assert p["bracket"][0] == pytest.approx(below) and p["bracket"][1] == pytest.approx(above)
    assert below < p["value"] < above
    assert r.params["step.jump_mm"]["value"] == pytest.approx(2.0, abs=0.02)
    assert r.nominal["gain"] == pytest.approx(1.2, abs=0.002)
    assert r.heldout_score < 1.5, r.heldout_score
    # held at its start the threshold leaves the step unexplained (what gradient steps reach)
    held = generic.calibrate(x, a, {"step": {}}, fixed={"step": {"thr_mm": 1.0}})
    assert held.heldout_score > 20 * r.heldout_score


def test_switch_above_every_compared_value_is_flagged():
    x = np.linspace(0.0, 4.0, 20)
    a = _Toy()
    a.y = 1.0 * x  # no step: with a 1 mm jump only a threshold above every training x fits
    r = generic.calibrate(x, a, {"step": {}}, fixed={"step": {"jump_mm": 1.0}})
    p = r.params["step.thr_mm"]
    assert r.train_score < 1e-6
    assert p["bracket"][0] == pytest.approx(x[r.train].max()) and p["bracket"][1] == 10.0
    assert not p["identified"] and p["value"] > x[r.train].max()
    assert "step.thr_mm: above every compared value (a lower bound only)" in r.flags
