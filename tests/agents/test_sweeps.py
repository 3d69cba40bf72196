"""Sweeps on Ray (agents.sweeps): the seed-000 grid definition, the held-out deployment error,
a tiny Ray Tune sweep and the Ray dataset tasks on one shared local Ray session, and the CLI's
argument errors."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from softenvs.agents.common.data import settle
from softenvs.agents.sweeps import GRIDS, LSTM_GRID, TRANSFORMER_GRID, configs
from softenvs.agents.sweeps.data import DataSpec, heldout_rmse, hold_rows, prepare, synth_log
from softenvs.agents.sweeps.grid import (SweepSettings, load_prepared, param_space, run_sweep,
                                run_trial)

# a tiny setting: 60 commands in trajectories of 10 (6 full ones: 1 test, 1 validation)
# and 3 unscored lead-in holds per test trajectory (> the tiny grid's m <= 2)
TINY = dict(n_commands=60, traj_len=10, lead_in=3, epochs_lstm=3, epochs_transformer=2,
            label="test")


# Ray leaves threads and signal handlers in the process that called ray.init, even after
# ray.shutdown; a later fork there (the multiprocessing pools of diagnose) can then hang. The Ray
# tests therefore run in a child pytest of their own (test_ray_tests_in_their_own_process).
CHILD_ENV = "SOFTENVS_SWEEPS_RAY_CHILD"
IN_CHILD = os.environ.get(CHILD_ENV) == "1"
in_ray_child = pytest.mark.skipif(not IN_CHILD, reason="runs in its own process: "
                                  "test_ray_tests_in_their_own_process")
RAY_TESTS = ("test_tiny_sweep_on_local_ray", "test_datasets_deterministic_per_seed")


def test_ray_tests_in_their_own_process():
    if IN_CHILD:
        pytest.skip("this is the child process")
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", __file__,
                        "-k", " or ".join(RAY_TESTS)], env={**os.environ, CHILD_ENV: "1"},
                       capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr[-2000:]
    assert f"{len(RAY_TESTS)} passed" in r.stdout


@pytest.fixture(scope="module")
def ray_local():
    """One local Ray instance (2 CPUs, temp dir removed afterwards) for this module."""
    from softenvs.agents.sweeps.runtime import ray_session

    with ray_session(None, num_cpus=2) as info:
        yield info


@pytest.fixture(scope="module")
def tiny_prep():
    s = SweepSettings(**TINY)
    return prepare(synth_log(s.data_spec()), s.traj_len, s.test_fraction, s.split_seed,
                   lead_in=s.lead_in)


def test_grid_is_the_issues_grid():
    assert LSTM_GRID == {"hidden_size": (64, 128, 256), "n_layers": (2, 3), "m": (0, 2, 5)}
    assert TRANSFORMER_GRID == {"d_model": (128, 256), "n_layers": (2, 4), "n_heads": (4, 8)}
    lstm, tr = configs("lstm"), configs("transformer")
    assert len(lstm) == 3 * 2 * 3 * 5 == 90 and len(tr) == 2 * 2 * 2 * 5 == 40
    # every combination exactly once per seed, seeds 0..4
    assert len({tuple(sorted(c.items())) for c in lstm + tr}) == 130
    assert {c["seed"] for c in lstm + tr} == set(range(5))
    assert {(c["hidden_size"], c["n_layers"], c["m"]) for c in lstm} == {
        (h, n, m) for h in (64, 128, 256) for n in (2, 3) for m in (0, 2, 5)}
    space = param_space("transformer")
    assert space["arch"] == "transformer"
    assert {k: v["grid_search"] for k, v in space.items() if k != "arch"} == {
        "d_model": [128, 256], "n_layers": [2, 4], "n_heads": [4, 8], "seed": [0, 1, 2, 3, 4]}
    assert set(GRIDS) == {"lstm", "transformer"}


def test_split_and_deployment_error(tiny_prep):
    """Hold rows match the settled samples; the test split holds whole trajectories, scored
    after the lead-in; the logged commands reproduce their targets to the sensor noise, zero
    pressure does not; every m is scored on the same points."""
    p = tiny_prep
    st = settle(p.log, traj_len=10)
    rows = hold_rows(p.log, 10)
    np.testing.assert_array_equal(p.log.pos["distal_tip"][rows[:, 1]], st.pos["distal_tip"])
    assert len(p.test_trajectories) == 1 and p.n_trajectories >= 6
    W, Y, G, I, test = p.windows(2)
    assert set(G[test]) == set(p.test_trajectories) and not set(G[~test]) & set(G[test])
    sel = p.scored[I]
    assert sel.sum() == p.scored.sum() == 10 - 3 and set(I[sel]) <= set(I[test])
    oracle = heldout_rmse(p, lambda w: Y[sel], 2)
    zero = heldout_rmse(p, lambda w: np.zeros((len(w), 3)), 2)
    assert oracle["n_test"] == zero["n_test"] == heldout_rmse(p, lambda w: Y[sel], 0)["n_test"]
    assert oracle["rmse_bar"] == 0.0 and oracle["rmse_mm"] < 0.3 < 1.0 < zero["rmse_mm"]
    with pytest.raises(ValueError, match="lead_in"):
        heldout_rmse(p, lambda w: np.zeros((len(w), 3)), 3)


@in_ray_child
def test_tiny_sweep_on_local_ray(ray_local, tmp_path):
    """2 LSTM configs x 1 seed through Ray Tune: one finite result per config with the grid's
    keys, sorted tables written, and each trial equal to the same training run in-process."""
    assert ray_local["cpus"] == 2
    settings = SweepSettings(**TINY)
    grids = {"lstm": {"hidden_size": (8,), "n_layers": (2,), "m": (0, 2)}}
    res = run_sweep(settings, tmp_path, grids, seeds=range(1))
    trials = res["trials"]
    assert res["failed"] == 0 and len(trials) == 2 and len(res["configs"]) == 2
    assert sorted(t["m"] for t in trials) == [0, 2]
    for t in trials:
        assert {"arch", "hidden_size", "n_layers", "m", "seed"} <= set(t)
        assert t["arch"] == "lstm" and t["seed"] == 0 and t["epochs"] == 3
        assert np.isfinite(t["rmse_mm"]) and 0 < t["rmse_mm"] < 50 and t["n_test"] > 0
    errs = [r["rmse_mm_mean"] for r in res["configs"]]
    assert errs == sorted(errs) and res["best"]["lstm"]["rmse_mm_mean"] == errs[0]
    # the same trial in this process, on the same cached log file: the same numbers
    prep, _ = load_prepared(settings, tmp_path / "data")
    local = run_trial(dict(arch="lstm", hidden_size=8, n_layers=2, m=2, seed=0), prep, settings)
    ray_m2 = next(t for t in trials if t["m"] == 2)
    assert ray_m2["rmse_mm"] == pytest.approx(local["rmse_mm"], rel=1e-9, abs=0)
    saved = json.loads((tmp_path / "results.json").read_text())
    assert len(saved["trials"]) == 2 and saved["settings"]["n_commands"] == 60
    assert len((tmp_path / "trials.csv").read_text().strip().splitlines()) == 3
    assert "| 1 | lstm |" in (tmp_path / "results.md").read_text()
    # the cached log is a canonical log written by the Ray dataset task
    assert (tmp_path / "data" / f"{settings.data_spec().name}.json").exists()


@in_ray_child
def test_datasets_deterministic_per_seed(ray_local, tmp_path):
    from softenvs.agents.sweeps.data import generate_datasets

    specs = [DataSpec(n_commands=30, seed=s) for s in (3, 4)]
    a = generate_datasets(specs, tmp_path / "a")
    b = generate_datasets(specs[:1], tmp_path / "b")
    assert [p.name for p in a] == ["synth_1seg_hysteresis_n30_s3.csv",
                                   "synth_1seg_hysteresis_n30_s4.csv"]
    assert a[0].read_bytes() == b[0].read_bytes()
    assert a[0].read_bytes() != a[1].read_bytes()
    meta = json.loads(a[0].with_suffix(".json").read_text())
    assert meta["format"] == "softenvs-log/1" and meta["source"] == "softenvs synth seed=3"


@pytest.mark.parametrize("args", [
    ["seed000-grid", "--cpus-per-trial", "0"],
    ["seed000-grid", "--n-seeds", "two"],
    ["seed000-grid", "--effects", "no_such_effect"],
    ["seed000-grid", "--n-commands", "40"],
    ["seed000-grid", "--traj-len", "12"],
    ["datasets", "--seeds", "-1"],
    ["unknown-command"],
])
def test_cli_bad_args_exit_2_one_line(args, tmp_path):
    r = subprocess.run([sys.executable, "-m", "softenvs.agents.sweeps", *args, "--out", str(tmp_path)]
                       if args[0] != "unknown-command" else
                       [sys.executable, "-m", "softenvs.agents.sweeps", *args],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("softenvs.agents.sweeps: error:"), r.stderr
    assert not list(tmp_path.iterdir())  # nothing started, nothing written
