"""softenvs.parallel and diagnose over several logs (``--ray [ADDRESS]``): the pool, serial and
Ray give the same results; Ray runs in child processes of its own (as in tests/agents/
test_sweeps.py: ray.init leaves threads in its process that a later fork can hang on)."""

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from softenvs.cli import main
from softenvs.fit import rmse
from softenvs.parallel import (ParallelError, check_address, drive, drive_many, map_keyed,
                               map_unordered)

ENV = "SoftPneumatic2Seg-v0"
CANDS = "creep,delay"  # creep hidden: ranked first; delay: a second, gridded candidate
ROOT = Path(__file__).resolve().parents[1]


def _jobs():
    return [np.random.default_rng(i).normal(size=(40, 2, 3)) * (1 + i) for i in range(5)]


def test_pool_serial_and_keyed_give_the_same_results():
    serial = sorted(map_unordered(rmse, _jobs(), processes=1))
    pool = sorted(map_unordered(rmse, _jobs(), processes=2))
    assert serial == pool  # the same floats, bit for bit, in completion order (sorted here)
    assert serial == sorted(rmse(j) for j in _jobs())
    keyed = dict(map_keyed(rmse, [(f"k{i}", j) for i, j in enumerate(_jobs())], processes=2))
    assert keyed == {f"k{i}": rmse(j) for i, j in enumerate(_jobs())}


def _steps(n_rounds: int, scale: float):
    """A steps generator of ``drive``'s kind: each round yields jobs built from the previous
    round's results (so a later round cannot run before the earlier one is sent back)."""
    seen, prev = [], 1.0
    for k in range(n_rounds):
        res = yield [np.full((4, 1, 3), scale * prev * (k + j + 1)) for j in range(2)]
        res = sorted(res)
        seen.append(res)
        prev = res[0]
    return seen


def test_steps_may_yield_several_rounds_alone_and_in_one_batch():
    alone = drive(_steps(3, 1.0), lambda jobs: map(rmse, jobs))
    # rmse(full(v)) = v sqrt(3): round 2's first job is round 1's smallest result x 2
    assert len(alone) == 3 and alone[1][0] == pytest.approx(alone[0][0] * 2 * np.sqrt(3))
    runs = [_steps(3, 1.0), _steps(1, 2.0), _steps(2, 0.5)]
    done = []
    many = drive_many(runs, [next(s) for s in runs], rmse, processes=2,
                      on_result=lambda k, i, r: done.append((k, i)))
    assert many[0] == alone  # the same rounds as on their own, whatever ran beside them
    assert [len(m) for m in many] == [3, 1, 2]
    assert [k for k, _ in done] == list(range(1, 13))  # 6 + 2 + 4 results counted over rounds


@pytest.mark.parametrize("bad", ["", "nonsense", "host", "host:0", "host:99999", "a b:1",
                                 "http://h:1"])
def test_malformed_addresses_are_refused(bad):
    with pytest.raises(ParallelError, match="an address is 'local', 'auto' or HOST:PORT"):
        check_address(bad)


@pytest.mark.parametrize("ok", ["local", "auto", "10.0.0.5:6379", "head-node:6379",
                                "ray://head:10001", "[::1]:6379"])
def test_well_formed_addresses_pass(ok):
    assert check_address(ok) == ok


def _synth(tmp: Path, name: str, seed: int, commands: int = 12) -> Path:
    out = tmp / f"{name}.csv"
    assert main(["synth", "--env", ENV, "--effects", "creep", "--commands", str(commands),
                 "--seed", str(seed), "--out", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("logs")
    return [_synth(tmp, "robotA", 0), _synth(tmp, "robotB", 1)]


def _one_line_error(capsys, args, *words):
    """main(args) exits 2 with one stderr line holding every word."""
    assert main(list(map(str, args))) == 2
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("softenvs: error:"), err
    for w in words:
        assert w in lines[0], lines[0]


def test_a_missing_log_among_several_is_one_line_and_writes_nothing(logs, tmp_path, capsys):
    out = tmp_path / "d.json"
    _one_line_error(capsys, ["diagnose", logs[0], tmp_path / "nope.csv", logs[1], "--json", out,
                             "--report", tmp_path / "r.html"], "nope")
    assert not out.exists() and not list(tmp_path.glob("r*.html"))


def test_report_names_of_several_logs_are_checked_before_any_work(logs, tmp_path, capsys):
    same = tmp_path / "other"
    same.mkdir()
    twin = same / logs[0].name
    twin.write_bytes(logs[0].read_bytes())
    twin.with_suffix(".json").write_bytes(logs[0].with_suffix(".json").read_bytes())
    _one_line_error(capsys, ["diagnose", logs[0], twin, "--report", tmp_path / "r.html"],
                    "would both write", "robotA")
    (tmp_path / "r-robotB.html").write_text("mine")  # a derived name that exists: refused
    _one_line_error(capsys, ["diagnose", *logs, "--report", tmp_path / "r.html"],
                    "r-robotB.html exists already")
    assert (tmp_path / "r-robotB.html").read_text() == "mine"


def test_the_same_log_twice_is_refused(logs, capsys):
    _one_line_error(capsys, ["diagnose", logs[0], logs[0]], "given twice")


def test_bad_ray_addresses_and_a_missing_ray_are_one_line_errors(logs, tmp_path, capsys,
                                                                monkeypatch):
    out = tmp_path / "d.json"
    _one_line_error(capsys, ["diagnose", logs[0], "--ray=nohost", "--json", out],
                    "--ray 'nohost'", "HOST:PORT")
    # --ray before the logs takes the first log as its address: said so
    _one_line_error(capsys, ["diagnose", "--ray", logs[0], logs[1], "--json", out],
                    "put --ray after the logs")
    # a port nothing listens on (Ray itself would retry without end)
    _one_line_error(capsys, ["diagnose", logs[0], "--ray=127.0.0.1:1", "--json", out],
                    "cannot reach a Ray cluster at 127.0.0.1:1")
    # without Ray installed (its import blocked): the extra to install
    monkeypatch.setitem(sys.modules, "ray", None)
    _one_line_error(capsys, ["calibrate", logs[0], "--effects", "auto", "--ray", "--out",
                             tmp_path / "m.yaml"], "pip install 'softenvs[cluster]'")
    _one_line_error(capsys, ["diagnose", logs[0], "--ray", "--json", out],
                    "pip install 'softenvs[cluster]'")
    assert not out.exists() and not (tmp_path / "m.yaml").exists()


def _approx_equal(a, b, path=""):
    """JSON documents equal, floats to within 1e-9 relative (float noise), strings exactly."""
    assert type(a) is type(b) or {type(a), type(b)} <= {int, float}, (path, a, b)
    if isinstance(a, dict):
        assert a.keys() == b.keys(), path
        for k in a:
            _approx_equal(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            _approx_equal(x, y, f"{path}[{i}]")
    elif isinstance(a, float):
        assert a == pytest.approx(b, rel=1e-9, abs=1e-12), path
    else:
        assert a == b, path


# the child: a local Ray instance of 2 CPUs; the CLI joins it by address in a grandchild (its
# candidate fits run as that instance's tasks), which must leave it running
RAY_CHILD = textwrap.dedent("""
    import logging, shutil, subprocess, sys, tempfile
    import ray
    tmp = tempfile.mkdtemp(prefix="ray-")
    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False,
             logging_level=logging.WARNING, object_store_memory=256 * 2**20, _temp_dir=tmp)
    try:
        addr = ray.get_runtime_context().gcs_address
        r = subprocess.run([sys.executable, "-m", "softenvs.cli", "diagnose", *sys.argv[1:],
                            "--ray", addr], capture_output=True, text=True, timeout=500)
        sys.stdout.write(r.stdout)
        sys.stderr.write(r.stderr)
        alive = ray.get(ray.remote(lambda: "alive").remote())
        print("cluster after the CLI:", alive, len([n for n in ray.nodes() if n["Alive"]]))
        sys.exit(r.returncode)
    finally:
        ray.shutdown()
        shutil.rmtree(tmp, ignore_errors=True)
""")


def test_several_logs_on_ray_equal_the_process_pool(logs, tmp_path):
    """Two logs, two candidates each: the default pool and a local Ray instance joined by
    address give the same JSON (rankings, held-out errors, verdicts); one report per log."""
    args = [*logs, "--candidates", CANDS]
    pool_json = tmp_path / "pool.json"
    assert main(["diagnose", *map(str, args), "--json", str(pool_json),
                 "--report", str(tmp_path / "diag.html")]) == 0
    assert sorted(p.name for p in tmp_path.glob("diag*.html")) == ["diag-robotA.html",
                                                                   "diag-robotB.html"]
    ray_json = tmp_path / "ray.json"
    r = subprocess.run([sys.executable, "-c", RAY_CHILD, *map(str, args), "--json",
                        str(ray_json)], capture_output=True, text=True, timeout=600,
                       cwd=tmp_path)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    assert "ray " in r.stderr and "2 CPUs" in r.stderr  # the CLI said where its fits ran
    assert "cluster after the CLI: alive 1" in r.stdout  # joined, not shut down
    assert r.stdout.count("== ") == 2 and r.stdout.count("verdict: ") == 2
    pool, on_ray = json.loads(pool_json.read_text()), json.loads(ray_json.read_text())
    assert [d["log"] for d in pool] == [str(p) for p in logs]
    for d in pool:  # the hidden effect ranks first on both logs, well above the second
        assert [x["effect"] for x in d["ranking"]] == ["creep", "delay"]
        assert d["ranking"][0]["heldout_rmse_mm"] < 0.6 * d["baseline"]["heldout_rmse_mm"]
    _approx_equal(pool, on_ray)


LOCAL_CHILD = textwrap.dedent("""
    import numpy as np, ray
    from softenvs.fit import rmse
    from softenvs.parallel import map_unordered
    jobs = [np.random.default_rng(i).normal(size=(40, 2, 3)) * (1 + i) for i in range(5)]
    got = sorted(map_unordered(rmse, jobs, ray="local"))
    assert got == sorted(rmse(j) for j in jobs), got
    assert not ray.is_initialized()  # the instance it started is shut down
    print("local ok")
""")


def test_ray_local_starts_and_stops_its_own_instance():
    r = subprocess.run([sys.executable, "-c", LOCAL_CHILD], capture_output=True, text=True,
                       timeout=300, cwd=ROOT)
    assert r.returncode == 0 and "local ok" in r.stdout, r.stdout[-2000:] + r.stderr[-3000:]


def test_channel_loop_several_logs_equal_one_at_a_time():
    """generic.diagnose_many (PaulSegment, the two logs' fits in one pool) gives each log the
    diagnosis generic.diagnose gives it alone, serially."""
    from softenvs.loop import adapter_for, generic

    a = adapter_for("PaulSegment-v0")
    logs = [a.synth(6, seed, ["crosstalk"]) for seed in (1, 2)]
    many = generic.diagnose_many([((lg, a), {"candidates": ["crosstalk"], "log_name": n})
                                  for lg, n in zip(logs, "ab")], processes=2)
    one, _ = generic.diagnose(logs[1], a, candidates=["crosstalk"], log_name="b", processes=1)
    assert [d["log"] for d, _ in many] == ["a", "b"]
    assert json.dumps(many[1][0], sort_keys=True, default=float) == json.dumps(
        one, sort_keys=True, default=float)
    assert many[0][0]["ranking"][0]["effect"] == "crosstalk"
    assert many[0][0]["ranking"][0]["improvement"] > 0.3  # the hidden crosstalk is found
