"""Loading a file never runs code from it: learned-model files (estimator registry, parameters
checked against the class, weights-only torch), Stable-Baselines3 policies (no ``:serialized:``
entry unpickled, pickled ``.pth`` refused), model and rig files (safe YAML). Every crafted file
below would create a marker file if any of its code ran; each refusal is one line."""

from __future__ import annotations

import base64
import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch

from softenvs.agents.common import BaseEstimator, load
from softenvs.agents.common.base import FORMAT, _ESTIMATOR_MODULES, _REGISTRY, estimator_class

ROOT = Path(__file__).resolve().parents[1]


class Tiny(BaseEstimator, estimator_name="tests.Tiny"):
    """A small estimator with a torch module, for crafted files."""

    built = 0

    def __init__(self, *, width: int = 2, scale: float = 1.0):
        type(self).built += 1
        self.width = width
        self.scale = scale

    def fit(self, X):
        self.w_ = np.asarray(X, float) * self.scale
        self._rebuild()
        return self

    def _rebuild(self):
        torch.manual_seed(0)
        self.net_ = torch.nn.Linear(self.width, 1)


class Opener:
    """Unpickling it opens (creates) ``path``: the marker that code from a file ran."""

    def __init__(self, path):
        self.path = str(path)

    def __reduce__(self):
        return (open, (self.path, "w"))


def _one_line(exc_info) -> str:
    msg = str(exc_info.value)
    assert msg and "\n" not in msg, msg
    return msg


def _payload(**over) -> dict:
    payload = Tiny(width=3).fit([1.0, 2.0])._payload()
    payload.update(over)
    return payload


def _with_state(payload: dict, key, value) -> dict:
    """``payload`` with one more learned-state entry (state is stored as a list of pairs)."""
    payload["state"]["__dict__"].append((key, value))
    return payload


# ------------------------------------------------------------------ learned-model files

def test_round_trip_and_the_stored_name_is_a_registry_key(tmp_path):
    est = Tiny(width=3, scale=2.0).fit([1.0, 2.0])
    path = est.save(tmp_path / "t.pt")
    assert torch.load(path, weights_only=True)["class"] == "tests.Tiny"
    back = load(path)
    assert isinstance(back, Tiny) and back.get_params() == est.get_params()
    np.testing.assert_array_equal(back.w_, est.w_)
    x = torch.ones(1, 3)
    assert torch.equal(back.net_(x), est.net_(x))


def test_a_class_name_that_is_a_shell_function_runs_nothing(tmp_path):
    marker = tmp_path / "MARK"
    for name in ("os.system", "posix.system", "subprocess.getoutput", "builtins.exec"):
        path = tmp_path / "evil.pt"
        torch.save(_payload(**{"class": name, "params": {"command": f"touch {marker}"}}), path)
        with pytest.raises(ValueError) as err:
            load(path)
        msg = _one_line(err)
        assert str(path) in msg and repr(name) in msg and "not a registered estimator" in msg
        assert not marker.exists()


def test_a_pickled_reduce_in_the_file_runs_nothing(tmp_path):
    marker = tmp_path / "MARK"
    path = tmp_path / "evil.pt"
    torch.save(_with_state(_payload(), "x_", Opener(marker)), path)
    with pytest.raises(ValueError) as err:
        load(path)
    msg = _one_line(err)
    assert str(path) in msg and "GLOBAL" in msg
    assert not marker.exists()


def test_parameters_are_checked_against_the_signature_before_anything_is_built(tmp_path):
    cases = {"unknown": ({"width": 3, "scale": 1.0, "__class__": 1}, "no parameter '__class__'"),
             "not a mapping": (["width"], "must be a mapping"),
             "nested bad class": ({"width": {"__estimator__": {**_payload(), "class": "os.system"}},
                                   "scale": 1.0}, "'os.system' is not a registered")}
    for name, (params, expected) in cases.items():
        path = tmp_path / f"{name}.pt"
        torch.save(_payload(params=params), path)
        before = Tiny.built
        with pytest.raises(ValueError) as err:
            load(path)
        msg = _one_line(err)
        assert str(path) in msg and expected in msg, (name, msg)
        assert Tiny.built == before, name  # refused before the class was called


def test_state_may_only_set_learned_attributes(tmp_path):
    for key in ("_rebuild", "__class__", "scale", "net_.weight"):
        path = tmp_path / "s.pt"
        torch.save(_with_state(_payload(), key, 1), path)
        with pytest.raises(ValueError) as err:
            load(path)
        assert repr(key) in _one_line(err)
    path = tmp_path / "m.pt"  # module weights under a learned name the class does not rebuild
    torch.save(_with_state(_payload(), "other_", {"__module__": {"weight": torch.zeros(1)}}), path)
    with pytest.raises(ValueError) as err:
        load(path)
    assert "other_" in _one_line(err)


def test_old_module_qualname_files_still_load(tmp_path):
    path = tmp_path / "old.pt"
    torch.save(_payload(**{"class": f"{Tiny.__module__}.{Tiny.__qualname__}"}), path)
    assert isinstance(load(path), Tiny)
    with pytest.raises(ValueError):  # the format tag is still checked
        torch.save(_payload(format="softenvs-agents/0"), path)
        load(path)


def test_registry_covers_the_project_estimators_in_a_fresh_process():
    """Old and new names resolve without the estimator modules imported first, and every
    BaseEstimator subclass of softenvs.agents lives in a module the loader knows."""
    code = (
        "import sys\n"
        "from softenvs.agents.common.base import estimator_class\n"
        "assert 'softenvs.agents.seed003.model' not in sys.modules\n"
        "a = estimator_class('seed003.Arch1')\n"
        "assert estimator_class('softenvs.agents.seed000.ik.SequenceIK') is "
        "estimator_class('agents.seed000.ik.SequenceIK') is estimator_class('seed000.SequenceIK')\n"
        "print(a.__module__)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd="/", timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "softenvs.agents.seed003.model"
    import importlib
    import pkgutil

    import softenvs.agents

    for info in pkgutil.walk_packages(softenvs.agents.__path__, "softenvs.agents."):
        if not info.name.endswith("__main__"):  # a new estimator module must join the list
            importlib.import_module(info.name)
    modules = {c.__module__ for c in _REGISTRY.values() if c.__module__.startswith("softenvs.")}
    assert modules == {f"softenvs.agents.{m}" for m in _ESTIMATOR_MODULES}


# ------------------------------------------------------------------ Stable-Baselines3 policies

@pytest.fixture(scope="module")
def policy(tmp_path_factory):
    from softenvs.agents.rl import train

    logdir = tmp_path_factory.mktemp("rl")
    model, path = train("SoftPneumatic1Seg-v0", "ppo", 64, seed=0, logdir=logdir)
    return model, path


def _obs():
    from softenvs.agents.rl import make_env

    return make_env("SoftPneumatic1Seg-v0").reset(seed=0)[0]


def _crafted(src: Path, dst: Path, data=None, members=None) -> Path:
    """Copy the zip ``src`` (and its provenance JSON) to ``dst``, with ``data`` edited by the
    callable ``data`` and members replaced from ``members`` (name -> bytes)."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            raw = zin.read(item.filename)
            if item.filename == "data" and data is not None:
                doc = json.loads(raw)
                data(doc)
                raw = json.dumps(doc).encode()
            if members and item.filename in members:
                raw = members[item.filename]
            zout.writestr(item, raw)
    dst.with_suffix(".json").write_text(src.with_suffix(".json").read_text())
    return dst


def _cloudpickled_opener(marker: Path) -> str:
    import cloudpickle

    class PolicyClass:  # defined here, so cloudpickle stores the class by value
        def __reduce__(self):
            return (open, (str(marker), "w"))

    return base64.b64encode(cloudpickle.dumps(PolicyClass())).decode()


def test_policy_round_trip_without_unpickling(policy, tmp_path):
    from softenvs.agents.rl import load as load_policy
    from softenvs.agents.rl.train import serialized_entries

    model, path = policy
    assert "policy_class" in serialized_entries(path)  # SB3 pickles these: all are replaced
    again = load_policy(path)
    obs = _obs()
    assert np.array_equal(again.predict(obs, deterministic=True)[0],
                          model.predict(obs, deterministic=True)[0])


def test_a_cloudpickled_policy_entry_is_never_unpickled(policy, tmp_path):
    from stable_baselines3 import PPO

    from softenvs.agents.rl import load as load_policy

    model, path = policy
    marker = tmp_path / "MARK"

    def poison(doc):
        doc["policy_class"][":serialized:"] = _cloudpickled_opener(marker)
        doc["lr_schedule"][":serialized:"] = _cloudpickled_opener(marker)

    evil = _crafted(path, tmp_path / "evil.zip", poison)
    again = load_policy(evil)  # every serialized entry is rebuilt, so the file still loads
    assert not marker.exists()
    obs = _obs()
    assert np.array_equal(again.predict(obs, deterministic=True)[0],
                          model.predict(obs, deterministic=True)[0])
    try:  # control: SB3's own loader unpickles the entry, so the crafted file is live
        PPO.load(str(evil), device="cpu")
    except Exception:
        pass
    assert marker.exists()


def test_an_entry_that_cannot_be_rebuilt_is_refused(policy, tmp_path):
    from softenvs.agents.rl import load as load_policy

    _, path = policy
    marker = tmp_path / "MARK"

    def add(doc):
        doc["payload"] = {":type:": "<class 'x'>", ":serialized:": _cloudpickled_opener(marker)}

    evil = _crafted(path, tmp_path / "evil.zip", add)
    with pytest.raises(ValueError) as err:
        load_policy(evil)
    msg = _one_line(err)
    assert str(evil) in msg and "'payload'" in msg and "refused" in msg
    assert not marker.exists()


def test_pickled_code_in_the_policy_weights_is_refused(policy, tmp_path):
    import io

    from softenvs.agents.rl import load as load_policy

    _, path = policy
    marker = tmp_path / "MARK"
    buf = io.BytesIO()
    torch.save({"mlp_extractor.policy_net.0.weight": Opener(marker)}, buf)
    evil = _crafted(path, tmp_path / "evil.zip", members={"policy.pth": buf.getvalue()})
    with pytest.raises(ValueError) as err:
        load_policy(evil)
    assert str(evil) in _one_line(err)
    assert not marker.exists()


def test_provenance_must_name_what_train_writes(policy, tmp_path):
    from softenvs.agents.rl import load as load_policy

    _, path = policy
    for key, value, expected in [("algo", "os.system", "algo"),
                                 ("hyperparams", {"policy_kwargs": {}, "eval": 1}, "'eval'")]:
        evil = _crafted(path, tmp_path / "p.zip")
        prov = json.loads(evil.with_suffix(".json").read_text())
        prov[key] = value
        evil.with_suffix(".json").write_text(json.dumps(prov))
        with pytest.raises(ValueError) as err:
            load_policy(evil)
        assert expected in _one_line(err)


# ------------------------------------------------------------------ model and rig files (YAML)

def _python_tag(marker: Path) -> str:
    return f"!!python/object/apply:os.system ['touch {marker}']\n"


def test_model_file_with_a_python_tag_is_refused(tmp_path):
    from softenvs.modelfile import load_model

    marker = tmp_path / "MARK"
    path = tmp_path / "model.yaml"
    path.write_text(f"format: {json.dumps('x')}\nenv: {_python_tag(marker)}")
    with pytest.raises(ValueError) as err:
        load_model(path)
    assert str(path) in _one_line(err)
    assert not marker.exists()


@pytest.mark.parametrize("loader", ["softenvs.hw.rig:load_rig", "softenvs.hw.trunk:load_trunk_rig",
                                    "softenvs.hw.paul:load_paul_rig",
                                    "softenvs.hw.dtpm:load_dtpm_rig"])
def test_rig_file_with_a_python_tag_is_refused(loader, tmp_path):
    import importlib

    from softenvs.hw.errors import RigError

    mod, name = loader.split(":")
    marker = tmp_path / "MARK"
    path = tmp_path / "rig.yaml"
    path.write_text(f"name: x\nregulator: {_python_tag(marker)}")
    with pytest.raises(RigError) as err:
        getattr(importlib.import_module(mod), name)(path)
    assert str(path) in _one_line(err)
    assert not marker.exists()
    assert os.listdir(tmp_path) == ["rig.yaml"]
