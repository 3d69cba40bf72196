"""Every hardware backend of the registry is a ``softenvs.envs.base.Backend`` (the typing.Protocol
the envs drive), on its emulated rig; its measurement model is the one ``Measurement`` type, with
no added noise (the simulators' side: tests/test_env_contract.py)."""

from __future__ import annotations

from pathlib import Path

import pytest

from softenvs.envs.base import Backend
from softenvs.registration import ENVS, resolve
from softenvs.sim.measurement import Measurement

RIGS = Path(__file__).resolve().parents[2] / "hw_bridge" / "rigs"
#: a shipped rig file per rig kind of the registry (the regulator rig: the emulated_rig fixture)
SHIPPED = {"paul": "paul2024.yaml", "dtpm": "dtpm2024.yaml", "trunk": "truby2020.yaml"}
BACKENDS = sorted({(e.rig_kind, e.hardware) for e in ENVS.values() if e.hardware})


def test_every_registered_rig_kind_is_covered():
    assert {kind for kind, _ in BACKENDS} == {"regulator", *SHIPPED}


@pytest.mark.parametrize("kind,entry", BACKENDS, ids=[k for k, _ in BACKENDS])
def test_hardware_backend_is_a_backend(kind, entry, emulated_rig, tmp_path):
    cls = resolve(entry)
    if kind == "regulator":
        emu, rig = emulated_rig(1)
    else:
        emu = cls.emulated_rig(RIGS / SHIPPED[kind]).start()
        rig = emu.write_rig(tmp_path / f"{kind}-emulated.yaml")
    try:
        with cls.from_rig(rig) as hw:
            assert isinstance(hw, Backend), [m for m in ("model", "data", "robot", "nu",
                                                         "commanded", "measurement", "rng", "t",
                                                         "tip_poses", "step_dynamic")
                                             if not hasattr(hw, m)]
            assert type(hw.measurement) is Measurement and hw.measurement.noise_m == 0.0
            pos, rot = hw.tip_poses()
            assert pos.ndim == 2 and pos.shape[1] == 3 and rot.shape == (len(pos), 3, 3)
    finally:
        if kind != "regulator":
            emu.stop()
