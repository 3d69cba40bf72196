"""softenvs.registration: one entry per env id carries everything the package reads about it, and
a new robot needs only its folder plus one entry."""

from __future__ import annotations

import subprocess
import sys

import gymnasium as gym
import pytest

import softenvs
from softenvs.registration import ENVS, Robot, register, resolve


@pytest.mark.parametrize("env_id", list(ENVS))
def test_every_entry_resolves(env_id):
    from softenvs.loop.generic import LoopAdapter
    from softenvs.agents.rl.tasks import TASKS, Task

    entry = ENVS[env_id]
    assert isinstance(entry, Robot)
    cls = entry.env_class()
    assert issubclass(cls, gym.Env) and gym.spec(env_id).entry_point == entry.env
    assert gym.spec(env_id).kwargs == dict(entry.kwargs)
    assert gym.spec(env_id).max_episode_steps == entry.max_episode_steps
    if entry.loop is not None:
        adapter = entry.adapter_class()
        assert issubclass(adapter, LoopAdapter) and adapter().env_id == env_id
    if entry.hardware is not None:
        import softenvs.hw.backend  # noqa: F401  (the test imports hw_bridge, softenvs does not)

        hw = entry.hardware_class()
        assert hw.__module__.startswith("softenvs.hw.") and callable(hw.from_rig)
        assert entry.rig_kind is not None
        if entry.rig_kind != "regulator":  # a robot's own rig: softenvs-hw loads and emulates it
            assert callable(hw.load_rig) and callable(hw.emulated_rig)
    assert entry.rl_task is not None and TASKS[env_id] == Task(**entry.rl_task)


def test_import_softenvs_imports_no_env_adapter_or_hardware_module():
    code = ("import sys, softenvs\n"
            "bad = [m for m in sys.modules if m.startswith(('softenvs.robots', 'softenvs.hw', 'softenvs.loop',"
            " 'softenvs.agents', 'mujoco', 'torch'))]\n"
            "assert not bad, bad\n"
            "assert all(isinstance(e.env, str) for e in softenvs.ENVS.values())\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr[-2000:]


def test_readers_take_the_entries():
    from softenvs.agents.rl.bench import ALL_ENVS
    from softenvs.hw.cli import _rig_envs
    from softenvs.loop import ADAPTERS
    from softenvs.registration import hardware_for

    assert dict(ADAPTERS) == {k: e.loop for k, e in ENVS.items() if e.loop}
    assert ALL_ENVS == tuple(ENVS)
    assert _rig_envs() == {"seed001": "PaulSegment-v0", "seed002": "ScissorDTPM-v0",
                           "seed003": "TrunkArm-v0"}
    assert hardware_for("PaulSegment-v0") == ENVS["PaulSegment-v0"].hardware
    with pytest.raises(ValueError, match="unknown env"):
        hardware_for("Nope-v0")
    with pytest.raises(ValueError, match="not 'module:name'"):
        resolve("softenvs.registration")


def test_a_new_robot_is_one_entry():
    """A throwaway id pointing at PAUL's env class and adapter shows up in the loop's adapters,
    the catalog, the RL tasks and gym.make, with no other edit."""
    from softenvs import catalog, loop
    from softenvs.agents.rl.tasks import TASKS, task_for
    from softenvs.robots.paul_segment.loop import PaulAdapter

    new = "ThrowawayPaul-v0"
    entry = Robot("softenvs.robots.paul_segment.env:PaulSegmentEnv",
                  loop="softenvs.robots.paul_segment.loop:PaulAdapter",
                  rl_task={"achieved": "pos:3:6", "goal": (6, 9)}, max_episode_steps=7)
    try:
        register(new, entry)
        assert new in softenvs.ENVS and new in loop.ADAPTERS
        assert isinstance(loop.adapter_for(new), PaulAdapter)
        assert task_for(new).goal == (6, 9) and new in TASKS
        info = catalog.env_info(new)
        assert info["id"] == new and info["max_episode_steps"] == 7
        env = gym.make(new)
        try:
            obs, _ = env.reset(seed=0)
            assert env.observation_space.contains(obs)
        finally:
            env.close()
        with pytest.raises(ValueError, match="already registered"):
            register(new, entry)
    finally:
        ENVS.pop(new, None)
        gym.registry.pop(new, None)
    assert new not in loop.ADAPTERS and new not in TASKS


def test_per_robot_tables_come_from_the_entries():
    """The log units, the regulator rig's and the sweeps' arms and the RL bench's seed
    pipelines are read from the registration entries: a throwaway three-segment arm registered
    with one line is on the rig and in the sweeps, with bar logs and no IK pipeline."""
    from softenvs.agents.rl.bench import NO_SEED_PIPELINE
    from softenvs.agents.rl.ik import SEED_PIPELINES, Seed001ReferenceGenerator
    from softenvs.agents.sweeps.data import make_simulator
    from softenvs.hw.rig import rig_from_mapping
    from softenvs.logs import LogError, read_sidecar
    from softenvs.registration import log_units, pneumatic_arms

    assert log_units("PaulSegment-v0")["u"] == "ms" and log_units("TrunkArm-v0")["u"] == "kPa"
    assert SEED_PIPELINES["PaulSegment-v0"] is Seed001ReferenceGenerator
    assert SEED_PIPELINES["TrunkArm-v0"] is None and "TrunkArm-v0" in NO_SEED_PIPELINE
    assert pneumatic_arms() == {"SoftPneumatic2Seg-v0": 2, "SoftPneumatic1Seg-v0": 1}
    new = "ThrowawayArm3-v0"
    try:
        register(new, Robot("softenvs.robots.pneumatic.env:SoftPneumaticEnv", {"n_segments": 3}))
        assert pneumatic_arms()[new] == 3 and log_units(new)["u"] == "bar"
        assert new in SEED_PIPELINES and SEED_PIPELINES[new] is None
        doc = {"name": "two-tip", "env": new,
               "regulator": {"port": "/dev/null", "channels": 6, "min_bar": 0.0, "max_bar": 1.6},
               "tracker": {"port": "/dev/null", "base": "0B",
                           "tips": {"proximal_tip": "0C", "distal_tip": "0A"}}}
        with pytest.raises(Exception, match=f"{new} has 3 tip sensor"):  # the rig knows it
            rig_from_mapping(doc)
        with pytest.raises(ValueError, match="must be one of"):
            make_simulator(new + "x", [])
    finally:
        ENVS.pop(new, None)
        gym.registry.pop(new, None)
    assert new not in pneumatic_arms()
