"""What an effect says about itself to a replay (issue #11 item 2: no central table names effects):
``Effect.readout_only()`` and ``Effect.stateful()`` read off the hooks a class implements,
``Effect.load_param`` and ``Effect.time_stepped`` class attributes with a default. Asserted for the
built-in effects that the robot loops and simulators act on (the DTPM's per-block replay, the
trunk's read-out split and time-stepping, PAUL's recorded load) and for minimal plugin-style
effects (a name, params and one hook) that get the defaults with no extra line."""

from __future__ import annotations

import numpy as np

from softenvs.effects.base import HOOKS, Effect, Param, effect_class, load_all, KIND_REGISTRY


class _Gain(Effect):
    """Plugin-style: a name, params and one hook on the command path."""

    name = "test_gain"
    robots = ("dtpm", "trunk")
    params = (Param("k", "1", 1.0, 0.5, 2.0, "gain"),)

    def on_command(self, u, t):
        return u * float(self["k"])


class _Readout(Effect):
    """Plugin-style: a robot read-out method only (no framework hook)."""

    name = "test_readout"
    robots = ("trunk",)
    params = (Param("offset", "1", 0.0, -1.0, 1.0, "unused"),)

    def sensor_response(self, strain):
        return strain


class _Memory(Effect):
    """Plugin-style: a state of its own (reset) and nothing else."""

    name = "test_memory"
    robots = ("dtpm",)
    params = (Param("a", "1", 0.0, 0.0, 1.0, "unused"),)

    def reset(self, rng):
        self.seen = 0


def test_builtin_metadata():
    # read-out only: no framework hook, only the robot's sensor methods
    for kind, name in (("trunk", "sensor_nonlinearity"), ("paul", "sensor_nonlinearity"),
                       ("paul", "crosstalk")):
        assert effect_class(name, kind).readout_only(), (kind, name)
    for kind, name in (("trunk", "dynamics"), ("trunk", "drift"), ("dtpm", "clearance"),
                       ("dtpm", "quantization"), ("pneumatic", "crosstalk")):
        assert not effect_class(name, kind).readout_only(), (kind, name)
    # state carried from command to command: restarted with each DTPM load block
    assert effect_class("clearance", "dtpm").stateful()
    for name in ("payload", "compliance", "quantization"):
        assert not effect_class(name, "dtpm").stateful(), name
    assert effect_class("hysteresis").stateful() and effect_class("creep").stateful()
    # the load a protocol sets per block (DTPM) or per row (PAUL)
    assert effect_class("payload", "dtpm").load_param == "mass_kg"
    assert effect_class("payload", "paul").load_param == "segments"
    assert effect_class("payload").load_param == "mass_kg"
    assert effect_class("clearance", "dtpm").load_param is None
    # time-stepped physics
    assert effect_class("dynamics", "trunk").time_stepped
    load_all()
    for kind, reg in dict.items(KIND_REGISTRY):
        for name, cls in reg.items():
            if cls.origin is not None:
                continue  # a plugin another test left loaded
            assert cls.readout_only() == (not cls.hooks()), (kind, name)
            assert cls.load_param is None or cls.load_param in {p.name for p in cls.params}
            assert cls.time_stepped == ((kind, name) == ("trunk", "dynamics")), (kind, name)
            assert cls.load_param is None or name == "payload", (kind, name)


def test_plugin_style_effects_get_the_defaults():
    assert _Gain.hooks() == ("on_command",) and set(_Gain.hooks()) <= set(HOOKS)
    assert not _Gain.readout_only() and not _Gain.stateful()
    assert _Gain.load_param is None and _Gain.time_stepped is False
    assert _Readout.readout_only() and not _Readout.stateful()
    assert _Memory.stateful() and _Memory.readout_only()  # no hook touches the mechanics


def test_dtpm_replay_restarts_a_stateful_effect_per_block():
    """A stateful effect (any, by its reset) makes the DTPM loop replay each load block in a fresh
    simulator; a stateless one runs the whole log in one, with unchanged channels."""
    from softenvs.loop import adapter_for
    from softenvs.robots.scissor_dtpm.synth import LOADS_KG, synth

    A = adapter_for("ScissorDTPM-v0")
    nom = {p.name: p.start for p in A.nominal}
    log = synth(6, 3, noise=False)
    vals = {p.name: float(p.start) for p in A.nominal}
    P0 = A.simulate(nom, [], log)
    for eff, blocks in ((_Gain(A.robot), 1), (_Memory(A.robot), len(LOADS_KG))):
        ran: list = []
        A._mechanics(vals, [eff], log, collect=ran)
        assert len(ran) == blocks, (eff.name, len(ran))
        # at their defaults both leave the mechanism as it is (a gain of 1 on the targets): the
        # same solves up to the static solver's tolerance (its chord Hessian carries over)
        assert np.allclose(A.simulate(nom, [eff], log), P0, atol=1e-6, rtol=0)
    ran = []
    A._mechanics(vals, [A.make_effect("payload", {"mass_kg": 0.30})], log, collect=ran)
    assert [round(float(e["mass_kg"]), 6) for e in ran] == [round(0.30 * m / LOADS_KG[-1], 6)
                                                            for m in LOADS_KG]


def test_trunk_replay_leaves_a_readout_only_effect_out_of_the_mechanics():
    from softenvs.loop import adapter_for

    A = adapter_for("TrunkArm-v0")
    nom = {p.name: p.start for p in A.nominal}
    log = A.synth(3, 1, None)
    P0 = A.simulate(nom, [], log)
    # no framework hook, no ``response``: out of the mechanics and of the strip read-out
    assert np.array_equal(A.simulate(nom, [_Readout(A.robot)], log), P0)


class _Encoder(Effect):
    """Plugin-style DTPM read-out: the encoders read a fixed offset (rad)."""

    name = "test_encoder"
    robots = ("dtpm",)
    params = (Param("offset_rad", "rad", 0.01, -0.1, 0.1, "encoder offset"),)

    def encoder(self, theta):
        return np.asarray(theta, float) + float(self["offset_rad"])


def test_dtpm_sim_applies_any_effects_command_hook_and_encoder():
    """The DTPM simulator finds effects by what they implement, not by name: a plugin's
    ``on_command`` scales the servo targets (and moves the platform), a plugin's ``encoder``
    shifts the encoder reading; with the built-in quantization both compose in order."""
    from softenvs.robots.scissor_dtpm import kinematics as K
    from softenvs.robots.scissor_dtpm import spec as dspec
    from softenvs.robots.scissor_dtpm.sim import ScissorSim

    robot = dspec.RobotSpec()
    pwm = K.angle_to_pwm(np.array(robot.theta_ref) + np.array([0.05, -0.04]))
    sims = {k: ScissorSim(robot, e) for k, e in (
        ("none", []), ("gain", [_Gain(robot, k=1.02)]), ("enc", [_Encoder(robot)]),
        ("both", [effect_class("quantization", "dtpm")(robot), _Encoder(robot)]))}
    for s in sims.values():
        s.command(pwm)
        s.solve_static()
    t0 = sims["none"].target
    assert np.allclose(sims["gain"].target, 1.02 * t0)
    assert np.linalg.norm(sims["gain"].platform_position()
                          - sims["none"].platform_position()) > 1e-4  # m
    assert np.allclose(sims["enc"].encoder_angles(), sims["none"].encoder_angles() + 0.01)
    q = effect_class("quantization", "dtpm")(robot)
    assert np.allclose(sims["both"].encoder_angles(),
                       q.encoder(sims["both"].servo_angles()) + 0.01)

