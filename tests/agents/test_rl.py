"""agents/rl: SB3 PPO/SAC on the quasi-static reaching tasks, and the `rl` benchmark."""

import json
import math
import warnings

import numpy as np
import pytest

from softenvs.agents.rl import evaluate, load, make_env, make_targets, train
from softenvs.agents.rl.tasks import TASKS, achieved, make_raw

ENV = "SoftPneumatic1Seg-v0"
warnings.filterwarnings("ignore", message=".*clipped.*")


def test_every_env_has_a_goal_conditioned_reaching_task():
    """The observation's goal slice is the env's goal, and minus the reward is the distance
    (angle for FiberSPA) between it and the achieved quantity read from the observation."""
    from softenvs.registration import ENVS

    assert set(TASKS) == set(ENVS)
    for env_id, task in TASKS.items():
        env = make_raw(env_id, 1, noise=False)
        env.reset(seed=3)
        env.action_space.seed(3)
        raw, _, _, _, info = env.step(env.action_space.sample())
        a, b = task.goal
        assert np.allclose(raw[a:b], env.unwrapped.goal), env_id
        ach = achieved(task, raw)
        err = (np.linalg.norm(ach - raw[a:b]) if task.unit == "mm"
               else np.arccos(np.clip(ach @ raw[a:b], -1, 1)))
        assert err == pytest.approx(-info[task.error_key], rel=1e-6, abs=1e-9), env_id


def test_train_saves_loadable_policy_provenance_and_tensorboard(tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    model, path = train(ENV, "ppo", 64, seed=0, logdir=tmp_path)
    assert path.exists() and path.suffix == ".zip"
    prov = json.loads(path.with_suffix(".json").read_text())
    assert prov["env_id"] == ENV and prov["algo"] == "ppo" and prov["seed"] == 0
    assert prov["robot_interactions"] >= 64 and prov["step_mode"] == "quasistatic"
    events = list((tmp_path / prov["tensorboard"]).glob("events.out.tfevents.*"))
    assert events
    acc = EventAccumulator(str(events[0]))
    acc.Reload()
    assert "train/value_loss" in acc.Tags()["scalars"]  # PPO updated at least once
    obs = make_env(ENV).reset(seed=0)[0]
    again = load(path)
    assert np.array_equal(again.predict(obs, deterministic=True)[0],
                          model.predict(obs, deterministic=True)[0])


def test_same_seed_same_evaluation(tmp_path):
    targets = make_targets(ENV, 8, seed=123)
    runs = [evaluate(train(ENV, "sac", 150, seed=s, logdir=tmp_path / f"r{i}")[0], ENV, targets)
            for i, s in enumerate((4, 4, 5))]
    assert np.array_equal(runs[0]["errors"], runs[1]["errors"])
    assert not np.array_equal(runs[0]["errors"], runs[2]["errors"])


def test_trained_policy_beats_constant_and_random_commands(tmp_path):
    """400 commands of PPO (one per episode) bring the single segment's tip closer to held-out
    goals than the mid-range or a random command (seeds 0-4 measured 0.79-1.01 mm vs 2.28 mm
    for the mid-range command on these targets)."""
    targets = make_targets(ENV, 30, seed=90_000)
    model, _ = train(ENV, "ppo", 400, seed=0, logdir=tmp_path)
    ppo = evaluate(model, ENV, targets)
    mid = evaluate(lambda obs: np.zeros(3, np.float32), ENV, targets)
    rng = np.random.default_rng(0)
    rand = evaluate(lambda obs: rng.uniform(-1, 1, 3), ENV, targets)
    assert ppo["unit"] == "mm"
    assert ppo["mean"] < 0.6 * mid["mean"] and ppo["mean"] < 0.5 * rand["mean"]
    assert ppo["success_rate"] > mid["success_rate"]


def test_bench_rows_schema(tmp_path):
    from softenvs.agents.bench import BENCHMARKS
    from softenvs.agents.rl.bench import RLConfig, run, table

    assert "rl" in BENCHMARKS
    cfg = RLConfig(envs=("FiberSPA-v0",), n_steps=64, n_targets=4, fnn_epochs=50,
                   logdir=str(tmp_path))
    rows = run(cfg)
    assert all(set(r) == {"method", "setting", "metric", "ours", "paper"} for r in rows)
    assert all(r["paper"] is None and isinstance(r["ours"], float) and math.isfinite(r["ours"])
               for r in rows)
    got = {(r["method"], r["metric"]) for r in rows}
    for m in ("PPO", "SAC", "FNN IK", "seed 004 CharacterisationFit feedforward",
              "mid-range command", "random command"):
        for metric in ("mean_err_deg", "median_err_deg", "success_rate"):
            assert (m, metric) in got
    assert ("seed 004 CharacterisationFit feedforward", "train_s") in got
    assert all(0.0 <= r["ours"] <= 1.0 for r in rows if r["metric"] == "success_rate")
    assert {r["setting"] for r in rows} == {"FiberSPA-v0 N=64"}
    assert "| FiberSPA-v0 N=64 | PPO |" in table(rows)
    assert len(list(tmp_path.glob("*.zip"))) == 2


def test_seed_pipelines_cover_every_env_and_rescale_commands():
    """Every env has its seed's IK pipeline or a stated reason why not (TrunkArm-v0: seed 003
    learns proprioception); a pipeline's command units map onto [-1, 1] and back."""
    from softenvs.registration import ENVS

    from softenvs.agents.rl.bench import NO_SEED_PIPELINE
    from softenvs.agents.rl.ik import SEED_PIPELINES, Seed001ReferenceGenerator

    assert set(SEED_PIPELINES) == set(ENVS)
    assert {e for e, c in SEED_PIPELINES.items() if c is None} == set(NO_SEED_PIPELINE)
    p = Seed001ReferenceGenerator("PaulSegment-v0")
    ms = np.array([0.0, 500.0, 1000.0])  # inflation times, ms
    assert np.allclose(p.to_action(ms), [0.0, 0.5, 1.0])
    assert np.allclose(p.to_env(p.to_action(ms)), ms)
    assert np.allclose(p.to_action([2000.0, -3000.0, 0.0]), [1.0, -1.0, 0.0])  # clipped


def test_bench_cli_rejects_bad_input(capsys):
    from softenvs.agents.rl.bench import main

    with pytest.raises(SystemExit) as e:
        main(["--steps", "0"])
    assert e.value.code == 2 and "--steps must be >= 1" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:
        main(["--envs", "Nope-v0"])
    assert e.value.code == 2


def test_trunk_returns_to_rest_after_an_extreme_command():
    """Going back to rest from this command (the static solver's chord Jacobian is the bent
    pose's, so it re-linearises) the reset gives the rest pose and goal of a fresh env."""
    kpa = np.array([0, 120, 120, 0, 0, 120, 120, 120, 0, 120, 120, 120], dtype=float)
    env = make_env("TrunkArm-v0", noise=False)
    env.reset(seed=5)
    env.step((kpa / 60.0 - 1.0).astype(np.float32))
    obs, info = env.reset(seed=5)
    fresh, fresh_info = make_env("TrunkArm-v0", noise=False).reset(seed=5)
    assert np.allclose(obs, fresh, atol=1e-6)
    assert info["task_error"] == pytest.approx(fresh_info["task_error"], abs=1e-9)


def test_agents_bench_rl_quick_cli(tmp_path):
    """``python -m softenvs.agents.bench rl --quick --json F``: the CI-sized run, its JSON rows, and the
    learners ahead of the data-free references on both quick envs."""
    import os
    import subprocess
    import sys

    out = tmp_path / "rl.json"
    env = {**os.environ, "TMPDIR": str(tmp_path)}  # the policies' temporary logdir
    res = subprocess.run([sys.executable, "-m", "softenvs.agents.bench", "rl", "--quick", "--json",
                          str(out)], capture_output=True, text=True, timeout=300, env=env)
    assert res.returncode == 0, res.stderr[-2000:]
    doc = json.loads(out.read_text())
    assert doc["benchmark"] == "rl" and doc["config"]["quick"] is True
    rows = {(r["method"], r["setting"], r["metric"]): r["ours"] for r in doc["rows"]}
    assert all(set(r) == {"method", "setting", "metric", "ours", "paper"} and r["paper"] is None
               for r in doc["rows"])
    for env_id in ("SoftPneumatic1Seg-v0", "PaulSegment-v0"):
        s = f"{env_id} N=500"
        ref = rows[("mid-range command", s, "mean_err_mm")]
        for m in ("PPO", "SAC", "FNN IK"):
            assert rows[(m, s, "mean_err_mm")] < ref, (m, s)
    # the seeds' own IK pipelines on the same 500 commands (measured 0.36 mm vs 2.38 mm and
    # 0.76 mm vs 22.6 mm): well ahead of the mid-range command
    for m, env_id in (("seed 000 SequenceIK (LSTM, U, m=1)", "SoftPneumatic1Seg-v0"),
                      ("seed 001 ReferenceGenerator", "PaulSegment-v0")):
        s = f"{env_id} N=500"
        assert rows[(m, s, "mean_err_mm")] < 0.5 * rows[("mid-range command", s, "mean_err_mm")]
        assert rows[(m, s, "success_rate")] > rows[("mid-range command", s, "success_rate")]
    assert len(list(tmp_path.glob("softenvs-rl-*/*.zip"))) == 4


def test_vectorised_training_counts_commands_seeds_copies_and_records_the_curve(tmp_path):
    """n_envs=2 worker processes: the budget counts commands over both copies, SAC takes one
    gradient step per command, the learning curve is evaluated every 32 commands and at the
    end, and a seed fixes the curve; the bench collects the curves and plots them."""
    from softenvs.agents.rl.bench import RLConfig, main, plot_curves, run

    targets = make_targets(ENV, 4, seed=90_000)
    runs = []
    for i in range(2):
        model, path = train(ENV, "sac", 64, seed=3, logdir=tmp_path / f"s{i}", n_envs=2,
                            curve_every=32, curve_targets=targets)
        prov = json.loads(path.with_suffix(".json").read_text())
        assert prov["n_envs"] == 2 and prov["robot_interactions"] == 64
        assert [p["commands"] for p in prov["curve"]] == [32, 64]
        learning = 64 - prov["hyperparams"]["learning_starts"]
        assert abs(model._n_updates - learning) <= 2  # one gradient step per command
        runs.append([p["mean"] for p in prov["curve"]])
    assert runs[0] == runs[1]
    model, path = train(ENV, "ppo", 64, seed=3, logdir=tmp_path / "p", n_envs=2)
    prov = json.loads(path.with_suffix(".json").read_text())
    assert prov["robot_interactions"] == 64 and prov["curve"] == []
    assert prov["hyperparams"]["n_steps"] * 2 <= 64
    with pytest.raises(ValueError, match="n_envs"):
        train(ENV, "ppo", 64, n_envs=0, logdir=tmp_path)

    curves: dict = {}
    rows = run(RLConfig(envs=(ENV,), n_steps=32, n_targets=4, fnn_epochs=20,
                        seed_pipelines=False, curve_points=2, logdir=str(tmp_path / "b")),
               curves=curves)
    assert set(curves[f"{ENV} N=32"]) == {"PPO", "SAC"}
    assert all([p["commands"] for p in c] == [16, 32] for c in curves[f"{ENV} N=32"].values())
    png = tmp_path / "curves.png"
    plot_curves(curves, rows, png)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for bad in (["--n-envs", "0"], ["--plot", str(png)]):  # --plot needs --curve-points
        with pytest.raises(SystemExit) as e:
            main(bad)
        assert e.value.code == 2
