"""backend= / rig= arguments of the non-flagship envs (the rigs themselves: test_hw_<robot>.py)."""

import gymnasium as gym
import pytest

import softenvs  # noqa: F401

ENVS = ["TrunkArm-v0", "ScissorDTPM-v0", "PaulSegment-v0"]


@pytest.mark.parametrize("env_id", ENVS)
def test_hardware_backend_needs_a_rig_and_no_effects(env_id):
    with pytest.raises(ValueError, match="needs rig=FILE"):
        gym.make(env_id, backend="hardware")
    with pytest.raises(ValueError, match="effects= configure the simulator"):
        gym.make(env_id, backend="hardware", rig="x.yaml", effects=["payload"])
    with pytest.raises(ValueError, match="backend must be"):
        gym.make(env_id, backend="serial")
