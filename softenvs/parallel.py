"""Where the independent fits of diagnose and calibrate run: this machine's process pool by
default, or Ray tasks on a local instance or an existing cluster (``--ray [ADDRESS]``).

``map_unordered(fn, jobs, processes, ray)`` yields ``fn(job)`` for every job as it finishes:

- ``ray`` None: a forkserver ``multiprocessing`` pool of ``min(processes, len(jobs))`` workers
  (forkserver, not fork: a caller's threads, e.g. torch's, Ray's or a GUI's, may hold locks at
  fork time and a forked worker would wait on them forever); serially in this process for one
  process or one job.
- ``ray`` "local": Ray tasks (one CPU each) on a local instance started for the call (every CPU
  of this machine, no dashboard, a temporary directory removed afterwards) and shut down after.
- ``ray`` "auto" or ``[ray://]HOST:PORT``: Ray tasks on that running cluster; this process
  connects as a driver and disconnects afterwards, the cluster keeps running. Its workers need
  softenvs installed (the same version).

Inside ``session(ray)`` (the CLI enters one per command, so the rounds of ``calibrate --effects
auto`` share one instance) every map reuses that connection; a Ray already initialised by the
caller is used and left running. Jobs and results travel pickled both ways, as through the pool,
so ``fn`` gets the same inputs and the caller ordinary, writable arrays: the fits and rankings
are the pool's. ``fn`` runs as it does in a pool worker (the fits' one-BLAS-thread block
included); Ray's workers also start with one BLAS/OpenMP thread (``THREAD_ENV``).

Ray is optional (extra ``cluster``): imported only when ``ray`` is given, a missing one is a
one-line ``ParallelError`` naming the extra. A malformed or unreachable address is one too,
raised before any work (``session``).
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing as mp
import os
import pickle
import re
import shutil
import socket
import tempfile
from pathlib import Path

LOCAL = "local"
INSTALL = "pip install 'softenvs[cluster]'"
#: seconds to wait for a TCP connection to a cluster's address before calling it unreachable
CONNECT_TIMEOUT_S = 5.0
THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
_ADDRESS = re.compile(r"^(ray://)?(?P<host>[^\s:/]+|\[[0-9A-Fa-f:.]+\]):(?P<port>\d{1,5})$")


class ParallelError(ValueError):
    """Ray missing, a malformed address or a cluster that cannot be reached (one line)."""


def check_address(ray: str) -> str:
    """``ray`` as given when it is "local", "auto" or ``[ray://]HOST:PORT``, else ParallelError."""
    s = str(ray).strip()
    if s in (LOCAL, "auto"):
        return s
    m = _ADDRESS.match(s)
    if m and 0 < int(m["port"]) < 65536:
        return s
    hint = ("; it names a file: put --ray after the logs, or write --ray=ADDRESS"
            if Path(s).exists() else "")
    raise ParallelError(f"--ray {s!r}: an address is 'local', 'auto' or HOST:PORT (a Ray "
                        f"cluster's head, e.g. 10.0.0.5:6379, or ray://HOST:10001){hint}")


def _import_ray():
    try:
        import ray
    except ImportError:
        raise ParallelError(f"--ray needs Ray, which is not installed: {INSTALL}") from None
    return ray


def _auto_address() -> str | None:
    """The cluster Ray's "auto" would join: $RAY_ADDRESS, else the last ``ray start`` on this
    machine (Ray's /tmp/ray/ray_current_cluster); None when neither names one."""
    env = os.environ.get("RAY_ADDRESS", "").strip()
    if env:
        return env
    try:
        return Path(tempfile.gettempdir(), "ray", "ray_current_cluster").read_text().strip() or None
    except OSError:
        return None


def _probe(address: str, given: str) -> None:
    """A TCP connection to HOST:PORT within CONNECT_TIMEOUT_S, else ParallelError: ray.init
    itself retries an unreachable address without end."""
    m = _ADDRESS.match(address)
    if not m:
        raise ParallelError(f"--ray {given}: {address!r} is not HOST:PORT")
    host = m["host"].strip("[]")
    try:
        socket.create_connection((host, int(m["port"])), timeout=CONNECT_TIMEOUT_S).close()
    except OSError as e:
        raise ParallelError(f"--ray {given}: cannot reach a Ray cluster at {host}:{m['port']} "
                            f"({e.strerror or e})") from None


@contextlib.contextmanager
def session(ray: str | None):
    """Connect to (or start) the Ray that ``ray`` names for the block; yields {address, cpus,
    nodes, started}, or None when ``ray`` is None (the process pool needs no session).

    A Ray initialised before is reused and left running; a local instance started here is shut
    down after the block, a cluster joined here is only disconnected from."""
    if ray is None:
        yield None
        return
    given = check_address(ray)
    r = _import_ray()
    if r.is_initialized():
        yield _info(r, given, started=False)
        return
    kwargs = dict(log_to_driver=False, logging_level=logging.WARNING,
                  runtime_env={"env_vars": dict(THREAD_ENV)})
    tmp = None
    if given == LOCAL:
        tmp = tempfile.mkdtemp(prefix="ray-")  # short: Ray's socket paths must stay < 107 bytes
        kwargs.update(address=LOCAL, num_cpus=max(1, os.cpu_count() or 1), include_dashboard=False,
                      object_store_memory=256 * 2 ** 20, _temp_dir=tmp)
    else:
        address = _auto_address() if given == "auto" else given
        if address is None:
            raise ParallelError("--ray auto: no running Ray cluster found ($RAY_ADDRESS is unset "
                                "and no 'ray start' on this machine); give its HOST:PORT")
        _probe(address, given)
        kwargs["address"] = address
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    try:
        try:
            r.init(**kwargs)
        except (ConnectionError, RuntimeError, TimeoutError, ValueError) as e:
            msg = (str(e).strip().splitlines() or [type(e).__name__])[0]
            raise ParallelError(f"--ray {given}: {msg}") from None
        try:
            yield _info(r, given, started=True)
        finally:
            r.shutdown()
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)


def _info(r, given: str, started: bool) -> dict:
    res = r.cluster_resources()
    return {"address": given, "cpus": float(res.get("CPU", 0.0)),
            "nodes": len([n for n in r.nodes() if n.get("Alive")]), "started": started}


def _run_pickled(blob: bytes) -> bytes:
    """A Ray task: unpickle (fn, job), return pickle.dumps(fn(job)) (a pool worker's round trip)."""
    fn, job = pickle.loads(blob)
    return pickle.dumps(fn(job), protocol=pickle.HIGHEST_PROTOCOL)


def _ray_map(fn, jobs: list):
    r = _import_ray()
    task = r.remote(num_cpus=1, max_retries=0)(_run_pickled)
    pending = [task.remote(pickle.dumps((fn, j), protocol=pickle.HIGHEST_PROTOCOL))
               for j in jobs]
    try:
        while pending:
            done, pending = r.wait(pending, num_returns=1)
            try:
                blob = r.get(done[0])
            except r.exceptions.RayTaskError as e:  # the job's own exception, as the pool raises
                cause = getattr(e, "cause", None)
                raise (cause if isinstance(cause, Exception) else e) from None
            yield pickle.loads(blob)
    finally:
        for ref in pending:  # an error or an abandoned iteration: stop what has not finished
            r.cancel(ref)


def map_unordered(fn, jobs, processes: int = 2, ray: str | None = None):
    """Yield fn(job) for every job, in the order they finish (module docstring).

    fn: a module-level function (pickled by reference); jobs: picklable arguments, one each;
    processes: pool workers when ``ray`` is None; ray: None (the pool), "local", "auto" or
    ``[ray://]HOST:PORT``."""
    jobs = list(jobs)
    if ray is not None:
        with session(ray):
            yield from _ray_map(fn, jobs)
    elif int(processes) > 1 and len(jobs) > 1:
        with mp.get_context("forkserver").Pool(min(int(processes), len(jobs))) as pool:
            yield from pool.imap_unordered(fn, jobs)
    else:
        yield from map(fn, jobs)


class _Keyed:
    """fn applied to the job of a (key, job) pair, returning (key, fn(job)); picklable."""

    def __init__(self, fn):
        self.fn = fn

    def __call__(self, item):
        key, job = item
        return key, self.fn(job)


def map_keyed(fn, items, processes: int = 2, ray: str | None = None):
    """map_unordered over (key, job) pairs, yielding (key, fn(job)): the results of several
    callers' jobs in one batch, each told apart by its key."""
    return map_unordered(_Keyed(fn), list(items), processes, ray)


def drive(steps, run):
    """Run a generator of steps that yields lists of jobs and is sent each list's results:
    ``run(jobs)`` gives them (an iterable); returns what the generator returns. A generator may
    yield more than once (a later round that depends on the first's results)."""
    try:
        jobs = next(steps)
        while True:
            jobs = steps.send(run(jobs))
    except StopIteration as e:
        return e.value


def drive_many(steps, jobs, fn, processes: int = 2, ray: str | None = None, on_result=None):
    """Several generators of ``drive``'s kind, run in rounds: each round, the jobs of every
    generator still running (at first ``jobs[i]``, what ``steps[i]`` already yielded) go to one
    map_keyed batch, and each generator is sent its own results. ``on_result(done, i, result)``
    after each result (done counts over all rounds). Returns what each generator returns, in
    order."""
    out = [None] * len(steps)
    pending = dict(enumerate(jobs))
    done = 0
    while pending:
        results = {i: [] for i in pending}
        items = [(i, j) for i, js in pending.items() for j in js]
        for i, r in map_keyed(fn, items, processes, ray):
            done += 1
            results[i].append(r)
            if on_result is not None:
                on_result(done, i, r)
        nxt = {}
        for i, r in results.items():
            try:
                nxt[i] = steps[i].send(r)
            except StopIteration as e:
                out[i] = e.value
        pending = nxt
    return out


__all__ = ["map_unordered", "map_keyed", "session", "check_address", "drive", "drive_many",
           "ParallelError",
           "LOCAL", "INSTALL", "THREAD_ENV"]
