"""The core install: a wheel of the checkout in an empty venv outside it (no torch, Ray, Minari,
pyserial), under 500 MB, runs an env and the measurement loop; importing softenvs pulls nothing
of the learning, hardware or plotting stacks."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_import_softenvs_and_make_every_env_imports_no_heavy_stack():
    code = ("import sys, gymnasium as gym, softenvs\n"
            "for e in softenvs.ENVS: gym.make(e).reset(seed=0)\n"
            "print(sorted(m for m in ('torch', 'ray', 'matplotlib', 'serial', 'minari') "
            "if m in sys.modules))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                       cwd=ROOT.parent)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "[]"


def _du_mb(path: Path) -> float:
    return sum(f.stat().st_size for f in path.rglob("*") if f.is_file() and not f.is_symlink()) / 2**20


@pytest.mark.slow
def test_wheel_in_an_empty_venv_is_small_and_runs_an_env_and_the_loop(tmp_path):
    wheels = tmp_path / "wheels"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(wheels),
                    str(ROOT)], check=True, timeout=600, capture_output=True)
    whl = next(wheels.glob("softenvs-*.whl"))
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300)
    py = venv / "bin" / "python"
    r = subprocess.run([str(py), "-m", "pip", "install", "-q", str(whl)], capture_output=True,
                       text=True, timeout=1500)
    assert r.returncode == 0, r.stderr[-2000:]
    size = _du_mb(venv)
    assert size < 500, f"core venv is {size:.0f} MB"
    listed = subprocess.run([str(py), "-m", "pip", "list"], capture_output=True, text=True).stdout
    for heavy in ("torch", "ray", "minari", "pyserial", "stable_baselines3", "imageio-ffmpeg"):
        assert heavy not in listed.lower().replace("_", "-").replace("stable-baselines3",
                                                                       "stable_baselines3"), heavy
    work = tmp_path / "work"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    run = lambda *a: subprocess.run([str(venv / "bin" / "softenvs"), *a], cwd=work, env=env,  # noqa: E731
                                    capture_output=True, text=True, timeout=900)
    step = subprocess.run([str(py), "-c",
                           "import gymnasium as gym, numpy as np, softenvs\n"
                           "e = gym.make('TrunkArm-v0'); e.reset(seed=0)\n"
                           "o = e.step(e.action_space.sample())[0]; print(np.isfinite(o).all())"],
                          cwd=work, env=env, capture_output=True, text=True, timeout=300)
    assert step.stdout.strip() == "True", step.stderr
    assert run("synth", "--commands", "10", "--out", "log.csv").returncode == 0
    r = run("calibrate", "log.csv", "--out", "model.yaml")
    assert r.returncode == 0, r.stderr
    assert "held-out RMSE" in r.stdout and (work / "model.yaml").is_file()
    r = run("models", "export", "models")
    assert r.returncode == 0 and len(list((work / "models").glob("*/robot.xml"))) == 6
    # the models come from inside the installed package, not from this checkout
    assert str(ROOT) not in subprocess.run([str(py), "-c", "import softenvs; print(softenvs.__file__)"],
                                           capture_output=True, text=True, cwd=work).stdout
    shutil.rmtree(venv)
