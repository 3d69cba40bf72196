"""The trunk's drift effect, a module of softenvs/robots/trunk_arm/effects/ and nothing else: found
by the registry, taken by gym.make and the model files, a candidate of the loop, and physical: the
same command bends the arm further after an hour, by the factor its softening law gives."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import softenvs  # noqa: F401  (registers the envs)
from softenvs.effects import registry_for

ID = "TrunkArm-v0"
U = [60.0, 0.0, 0.0, 0.0] * 3  # actuator 1 of every segment at 60 kPa


def _tip(env, hours):
    sim = env.unwrapped.sim
    sim.reset()
    sim.command(np.array(U))
    sim.advance(hours * 3600.0)
    sim.solve_static()
    return sim.tip_poses()[0][-1]  # end of segment 3 (m, base frame)


def test_trunk_drift_is_found_and_softens_with_time(tmp_path):
    assert registry_for("trunk")["drift"].stage_of() == 60.0  # update_model: the plant
    from softenvs.loop import adapter_for
    from softenvs.loop.model import read
    from softenvs.modelfile import save_loop_model

    A = adapter_for(ID)
    assert "drift" in A.candidates()
    path = save_loop_model(tmp_path / "m.yaml", ID, {}, [A.make_effect("drift", {})])
    assert read(path, A)[1] == {"drift": {"softening_per_hour": 0.3}}
    rest = gym.make(ID).unwrapped.sim
    rest.reset()
    rest.solve_static()
    home = rest.tip_poses()[0][-1]
    env = gym.make(ID, effects={"drift": {"softening_per_hour": 0.5}})
    assert [e.name for e in env.unwrapped.sim.effects] == ["drift"]
    early, late = _tip(env, 0.0), _tip(env, 1.0)
    nominal = _tip(gym.make(ID), 1.0)
    np.testing.assert_allclose(early, nominal, atol=1e-9)  # no softening at t = 0
    d0, d1 = np.linalg.norm(early - home), np.linalg.norm(late - home)
    # compliance x 1.5 after an hour: the deflection grows, by less than 1.5 (geometric
    # nonlinearity and gravity), by clearly more than noise
    assert 1.1 * d0 < d1 < 1.6 * d0, (d0, d1)
    env.close()
