"""A user's own effect as a plugin (softenvs.plugins, issue #11 item 3): the README's worked example
end to end from examples/pulsation_plugin.py (outside the package), broken plugins (hooks that
raise, return NaN or the wrong shape; files that fail to import or register nothing) as one line
naming the plugin, a model file that needs a plugin not loaded, a plugin of a name, params and
one hook only, and the entry-point group ``softenvs.effects`` of an installed distribution."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from softenvs import plugins
from softenvs.effects import base
from softenvs.effects.base import PluginError

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "pulsation_plugin.py"


@pytest.fixture
def registry():
    """Registries and loaded plugins restored after the test (a plugin stays out of the
    others' tests in this process)."""
    base.load_all()
    saved = {k: dict(v) for k, v in dict.items(base.KIND_REGISTRY)}
    loaded = dict(plugins._LOADED)
    yield
    for k in list(dict.keys(base.KIND_REGISTRY)):
        if k in saved:
            reg = dict.__getitem__(base.KIND_REGISTRY, k)
            reg.clear()
            reg.update(saved[k])
        else:
            dict.__delitem__(base.KIND_REGISTRY, k)
    plugins._LOADED.clear()
    plugins._LOADED.update(loaded)


def _cli(*args, cwd, env=None):
    return subprocess.run([sys.executable, "-m", "softenvs.cli", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, env=env, timeout=600)


def _one_line(stderr: str) -> str:
    lines = [ln for ln in stderr.splitlines() if ln.startswith("softenvs: error:")]
    assert len(lines) == 1 and "Traceback" not in stderr, stderr
    return lines[0]


def _plugin(tmp_path, name, body, robots="('pneumatic',)") -> Path:
    p = tmp_path / f"{name}.py"
    p.write_text(textwrap.dedent(f"""
        import numpy as np
        from softenvs.effects import Effect, Param, register

        @register
        class P(Effect):
            name = {name!r}
            robots = {robots}
            params = (Param("k", "1", 0.1, -1.0, 1.0, "a number", fit_start=0.0),)
        """) + textwrap.indent(textwrap.dedent(body), "    "), encoding="utf-8")
    return p


# --------------------------------------------------------------------- the README's example
def test_pulsation_example_end_to_end(tmp_path):
    """synth with the plugin's effect hidden, diagnose ranks it first, calibrate fits a and b
    (the hidden 0.06, 0.03) and the held-out error falls; the model file records the plugin, and
    reading it without --plugin fails in one line naming the effect and the --plugin to pass."""
    log = tmp_path / "log.csv"
    r = _cli("synth", "--plugin", EXAMPLE, "--effects", "supply_pulsation", "--commands", 30,
             "--seed", 1, "--out", log, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    r = _cli("diagnose", log, "--plugin", EXAMPLE, "--candidates", "drift,supply_pulsation",
             "--json", tmp_path / "d.json", cwd=tmp_path)  # the README runs every candidate
    assert r.returncode == 0, r.stderr
    doc = json.loads((tmp_path / "d.json").read_text())
    top = doc["ranking"][0]
    assert top["effect"] == "supply_pulsation", doc["ranking"]
    assert top["improvement"] > 0.5
    assert f"--plugin {EXAMPLE}" in r.stdout  # the next command carries the plugin
    sig = {c["effect"]: c["signature_share"] for c in doc["considered"]}
    assert sig["supply_pulsation"] > 0.3 > sig["drift"]  # the generic signature sees it
    model = tmp_path / "m.yaml"
    r = _cli("calibrate", log, "--plugin", EXAMPLE, "--effects", "+supply_pulsation", "--out",
             model, "--json", tmp_path / "c.json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    fit = json.loads((tmp_path / "c.json").read_text())
    assert abs(fit["params"]["supply_pulsation.a"]["value"] - 0.06) < 0.01
    assert abs(fit["params"]["supply_pulsation.b"]["value"] - 0.03) < 0.01
    assert fit["heldout_rmse_mm"] < 0.5 * doc["baseline"]["heldout_rmse_mm"]
    import yaml

    rec = yaml.safe_load(model.read_text())["plugins"]["supply_pulsation"]
    assert rec["plugin"] == str(EXAMPLE)
    r = _cli("compare", log, "--model", model, cwd=tmp_path)
    line = _one_line(r.stderr)
    assert r.returncode == 2 and "'supply_pulsation'" in line and f"--plugin {EXAMPLE}" in line
    r = _cli("compare", log, "--model", model, "--plugin", EXAMPLE, cwd=tmp_path)
    assert r.returncode == 0, r.stderr


# ------------------------------------------------------------------------- broken plugins
def _replay_with(name):
    from softenvs.effects import REGISTRY
    from softenvs.replay import protocol_timeline, replay
    from softenvs.robots.pneumatic import spec
    from softenvs.sim.simulator import Simulator

    robot = spec.RobotSpec()
    t, u = protocol_timeline(np.full((3, 6), 0.5), hold=2, rest=1)
    return replay(Simulator(robot, [REGISTRY[name](robot)]), t, u)


@pytest.mark.parametrize("hook,body,says", [
    ("on_command", "def on_command(self, u, t):\n    raise RuntimeError('valve map missing')\n",
     "on_command raised RuntimeError: valve map missing"),
    ("output", "def advance(self, u, dt):\n    pass\n"
               "def output(self, u):\n    return u * np.nan\n",
     "output returned NaN or infinite values"),
    ("on_apply", "def on_apply(self, u):\n    return u[:3]\n",
     "on_apply returned shape (3,), expected (6,)"),
    ("delay_s", "def delay_s(self):\n    return float('nan')\n", "delay_s returned nan s"),
])
def test_broken_hook_names_the_plugin(tmp_path, registry, hook, body, says):
    path = _plugin(tmp_path, f"broken_{hook}", body)
    plugins.load_plugin(path)
    with pytest.raises(PluginError) as e:
        _replay_with(f"broken_{hook}")
    msg = str(e.value)
    assert "\n" not in msg and f"'broken_{hook}'" in msg and str(path.resolve()) in msg, msg
    assert says in msg, msg


def test_broken_hook_in_a_fit_is_not_taken_for_a_bad_parameter(tmp_path, registry):
    """A fit turns a replay's ValueError into a large residual; a plugin's error ends it."""
    from softenvs.fit import Calibrator
    from softenvs.replay import protocol_timeline
    from softenvs.logs import Log
    from softenvs.robots.pneumatic import spec

    path = _plugin(tmp_path, "broken_fit", "def on_command(self, u, t):\n    return u[:2]\n")
    plugins.load_plugin(path)
    t, u = protocol_timeline(np.full((5, 6), 0.5), hold=2, rest=1)
    log = Log(t, u, {"proximal_tip": np.zeros((len(t), 3)), "distal_tip": np.ones((len(t), 3))},
              {"env": "SoftPneumatic2Seg-v0"})
    with pytest.raises(PluginError, match="broken_fit"):
        Calibrator(log, "SoftPneumatic2Seg-v0", spec.RobotSpec(), {"broken_fit": {}},
                   max_nfev=2).fit()


def test_broken_plugin_files_one_line(tmp_path, registry):
    bad = tmp_path / "bad_import.py"
    bad.write_text("import numpy\nraise ImportError('needs the vendor SDK')\n")
    with pytest.raises(PluginError, match=r"bad_import\.py: cannot be imported: ImportError: "
                                          r"needs the vendor SDK"):
        plugins.load_plugin(bad)
    empty = tmp_path / "nothing.py"
    empty.write_text("X = 1\n")
    with pytest.raises(PluginError, match="registers no effect"):
        plugins.load_plugin(empty)
    with pytest.raises(PluginError, match="no such file"):
        plugins.load_plugin(tmp_path / "missing.py")
    clash = _plugin(tmp_path, "creep", "def on_command(self, u, t):\n    return u\n")
    with pytest.raises(PluginError, match="already a built-in"):
        plugins.load_plugin(clash)
    from softenvs.effects import REGISTRY

    assert REGISTRY["creep"].origin is None  # the built-in stays


def test_cli_broken_plugin_exit_2(tmp_path):
    path = _plugin(tmp_path, "broken_cli", "def on_command(self, u, t):\n    return u * np.nan\n")
    r = _cli("synth", "--plugin", path, "--effects", "broken_cli", "--commands", 2, "--out",
             tmp_path / "log.csv", cwd=tmp_path)
    line = _one_line(r.stderr)
    assert r.returncode == 2 and "'broken_cli'" in line and "NaN" in line, r.stderr
    assert not (tmp_path / "log.csv").exists()
    r = _cli("synth", "--plugin", tmp_path / "nope.py", "--out", tmp_path / "log.csv",
             cwd=tmp_path)
    assert r.returncode == 2 and "nope.py: no such file" in _one_line(r.stderr)


# ---------------------------------------------------------------------- model files
def test_model_file_without_its_plugin(tmp_path, registry):
    """The file records the plugin; without it loaded, one line names the effect and the
    --plugin to pass, and nothing of the plugin runs (its import would write a marker)."""
    import gymnasium as gym

    from softenvs.fit import Calibrator  # noqa: F401  (the flagship's model-file writer below)
    from softenvs.modelfile import load_model, save_model
    from softenvs.robots.pneumatic import spec
    from softenvs.sim.simulator import Measurement

    marker = tmp_path / "ran"
    path = _plugin(tmp_path, "marked", f"def on_command(self, u, t):\n    return u\n")
    path.write_text(path.read_text() + f"\nopen({str(marker)!r}, 'w').close()\n")
    robot = spec.RobotSpec()
    (cls,) = plugins.load_plugin(path)
    marker.unlink()
    model = tmp_path / "m.yaml"
    save_model(model, "SoftPneumatic2Seg-v0", robot, Measurement(), [cls(robot, k=0.2)])
    for reg in dict.values(base.KIND_REGISTRY):  # as in a fresh process: the plugin not loaded
        reg.pop("marked", None)
    plugins._LOADED.clear()
    with pytest.raises(ValueError) as e:
        load_model(model)
    msg = str(e.value)
    assert "\n" not in msg and "'marked'" in msg and f"--plugin {path.resolve()}" in msg, msg
    with pytest.raises(ValueError, match="--plugin"):
        gym.make("SoftPneumatic2Seg-v0", model=str(model))
    assert not marker.exists()
    plugins.load_plugin(path)
    env = gym.make("SoftPneumatic2Seg-v0", model=str(model))
    assert [e.name for e in env.unwrapped.sim.effects] == ["marked"]
    assert float(env.unwrapped.sim.effects[0]["k"]) == 0.2
    env.close()


# ------------------------------------------------------------- the smallest plugin works
def test_plugin_of_name_params_and_one_hook(tmp_path, registry):
    """A regulator droop p (1 - s p) through on_command only: every other attribute defaults
    (signal-path stage, generic signature text, no grids, any robot of its kind); gym.make
    takes it and a fit recovers the hidden s."""
    import gymnasium as gym

    from softenvs.fit import Calibrator
    from softenvs.replay import synth
    from softenvs.robots.pneumatic import spec
    from softenvs.sim.simulator import Simulator

    p = tmp_path / "droop.py"
    p.write_text(textwrap.dedent("""
        from softenvs.effects import Effect, Param, register

        @register
        class Droop(Effect):
            name = "droop"
            params = (Param("s_per_bar", "1/bar", 0.1, 0.0, 0.5, "regulator droop",
                            fit_start=0.0),)

            def on_command(self, u, t):
                return u * (1 - self["s_per_bar"] * u)
        """))
    (cls,) = plugins.load_plugin(p)
    assert cls.stage_of() == base.HOOK_STAGES["on_command"]
    assert cls.grids() == {} and cls.signature(None) is None and "droop" in cls.description()
    env = gym.make("SoftPneumatic2Seg-v0", effects=["droop", "creep"])
    assert [e.name for e in env.unwrapped.sim.effects] == ["droop", "creep"]  # stage order
    env.close()
    robot = spec.RobotSpec()
    log = synth(Simulator(robot, [cls(robot, s_per_bar=0.12)]), "SoftPneumatic2Seg-v0", 20, 2)
    fit = Calibrator(log, "SoftPneumatic2Seg-v0", robot, {"droop": {}}, max_nfev=30).fit()
    assert abs(fit.params["droop.s_per_bar"]["value"] - 0.12) < 0.02, fit.params


# ------------------------------------------------------------------- installed plugins
def test_entry_point_group_of_an_installed_distribution(tmp_path):
    """A distribution on sys.path declaring ``[softenvs.effects]`` is found on the first
    registry lookup, in a fresh process; its effect records the distribution; a broken one is
    one line naming it."""
    site = tmp_path / "site"
    (site / "pulseplug-1.0.dist-info").mkdir(parents=True)
    (site / "pulseplug-1.0.dist-info" / "METADATA").write_text(
        "Metadata-Version: 2.1\nName: pulseplug\nVersion: 1.0\n")
    (site / "pulseplug-1.0.dist-info" / "entry_points.txt").write_text(
        "[softenvs.effects]\npulsation = pulseplug_effects\n")
    (site / "pulseplug_effects.py").write_text(EXAMPLE.read_text())
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), str(ROOT)])}
    code = ("import gymnasium as gym, softenvs\n"
            "from softenvs.effects import REGISTRY\n"
            "print(REGISTRY['supply_pulsation'].origin)\n"
            "e = gym.make('SoftPneumatic2Seg-v0', effects=['supply_pulsation'])\n"
            "print([x.name for x in e.unwrapped.sim.effects])\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    assert "distribution pulseplug" in r.stdout and "['supply_pulsation']" in r.stdout
    (site / "pulseplug_effects.py").write_text("raise RuntimeError('half installed')\n")
    r = subprocess.run([sys.executable, "-m", "softenvs.cli", "synth", "--effects", "creep",
                        "--commands", "2", "--out", str(tmp_path / "l.csv")],
                       capture_output=True, text=True, env=env, timeout=300)
    line = _one_line(r.stderr)
    assert r.returncode == 2 and "distribution pulseplug" in line and "half installed" in line
