"""One Ray session for the sweeps: a bounded, quiet local instance, or an existing cluster.

``ray_session(address)`` calls ``ray.init(address=address, ...)``: with ``address`` None Ray
starts a local instance on this machine (``num_cpus`` CPUs, a small object store, no dashboard,
its temp dir under the output when the path is short enough for Ray's socket names, else a
fresh one in the system temp dir, removed afterwards); with an address (``HOST:PORT`` or
``auto``) it joins that cluster and the local-only limits are left to the cluster. Either way
workers get one BLAS/OpenMP thread and worker output stays off the driver's terminal unless
``log_to_driver``. If Ray is already initialised (a test's shared session) it is reused and
left running.
"""

from __future__ import annotations

import contextlib
import logging
import os
import shutil
import tempfile
from pathlib import Path

# Ray's unix socket paths (<temp>/session_<date>_<pid>/sockets/plasma_store) must stay below
# the 107-byte limit; the session part takes ~70 bytes
MAX_TEMP_DIR_LEN = 36
THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
QUIET_ENV = {"RAY_USAGE_STATS_ENABLED": "0",  # no usage-stats upload attempts
             "RAY_AIR_NEW_OUTPUT": "0",  # Tune's reporter honours verbose=0
             "RAY_DEDUP_LOGS": "1"}


def quiet_env() -> None:
    """Set the environment variables that keep Ray and Tune quiet (before they start)."""
    for k, v in {**QUIET_ENV, **THREAD_ENV}.items():
        os.environ.setdefault(k, v)


def default_num_cpus() -> int:
    """CPUs of a local instance: all of this machine's (``os.cpu_count``)."""
    return max(1, os.cpu_count() or 1)


@contextlib.contextmanager
def ray_session(address: str | None = None, num_cpus: int | None = None, temp_dir=None,
                log_to_driver: bool = False, object_store_mb: int = 256):
    """Context manager around ``ray.init``; yields a dict {address, cpus, nodes, started}.

    address: None starts a local instance, else the cluster to join. num_cpus,
    object_store_mb, temp_dir: limits of a local instance (ignored when joining)."""
    quiet_env()
    import ray

    started, tmp_made = False, None
    try:
        if not ray.is_initialized():
            kwargs = dict(address=address, include_dashboard=False, log_to_driver=log_to_driver,
                          logging_level=logging.WARNING,
                          runtime_env={"env_vars": dict(THREAD_ENV)})
            if address is None:
                short = (temp_dir is not None
                         and len(str(Path(temp_dir).resolve())) <= MAX_TEMP_DIR_LEN)
                if short:
                    tdir = Path(temp_dir).resolve()
                    tdir.mkdir(parents=True, exist_ok=True)
                else:
                    tmp_made = tdir = Path(tempfile.mkdtemp(prefix="ray-"))
                kwargs.update(num_cpus=int(num_cpus or default_num_cpus()),
                              object_store_memory=int(object_store_mb) * 2 ** 20,
                              _temp_dir=str(tdir))
            ray.init(**kwargs)
            started = True
        res = ray.cluster_resources()
        yield {"address": address or "local", "cpus": float(res.get("CPU", 0.0)),
               "nodes": len([n for n in ray.nodes() if n.get("Alive")]), "started": started}
    finally:
        if started:
            ray.shutdown()
        if tmp_made is not None:
            shutil.rmtree(tmp_made, ignore_errors=True)


__all__ = ["ray_session", "quiet_env", "default_num_cpus", "THREAD_ENV"]
