"""Synthesised seed-000 datasets and the held-out evaluation that every sweep trial reports.

- ``DataSpec``: which log to synthesise (env, effect names, commands, seed). ``synth_log(spec)``
  is a pure function of the spec (``softenvs.replay.synth``: seed-000 protocol, measurement
  noise drawn from the same seed), so a seed fixes the log on any machine.
- ``Prepared``: one log settled once (``softenvs.agents.common.data.settle``), with a *fixed*
  trajectory-wise test split (``test_fraction`` of the trajectories, drawn with ``split_seed``,
  independent of the trial seed) and the log rows of every settled hold. All trials of a sweep
  share one ``Prepared`` (through Ray's object store).
- ``heldout_rmse``: the deployment error of an IK model on the test trajectories, in mm. The
  model predicts the pressures (bar) of each test hold from its window of measured positions
  (the targets), those pressures replace the logged commands of the test holds, the whole log
  timeline is replayed through the simulator the log was made with (same effects, no noise),
  and the error is the planar Euclidean distance between the tip at the end of each replaced
  hold and its target (the paper's Table III metric, eq. 1's task space). The robot state
  before and inside a test trajectory is the one the predicted commands produce (hysteresis
  included), as in closed deployment.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from softenvs.logs import Log, load_log
from softenvs.registration import pneumatic_arms



def make_simulator(env: str, effects):
    """The simulator of ``env`` with ``effects`` (names, or {name: params} as in a log's
    ``meta['effects']``)."""
    from softenvs.envs.base import parse_effects
    from softenvs.robots.pneumatic.spec import RobotSpec, one_segment
    from softenvs.sim.simulator import Simulator

    arms = pneumatic_arms()  # env id -> segments: the synthesisable seed-000 robots
    if env not in arms:
        raise ValueError(f"env must be one of {sorted(arms)}, got {env!r}")
    robot = RobotSpec() if arms[env] == 2 else one_segment()
    return Simulator(robot, parse_effects(effects if isinstance(effects, dict)
                                          else list(effects), robot))


@dataclass(frozen=True)
class DataSpec:
    """A synthetic log: ``env`` id, ``effects`` names, ``n_commands`` protocol commands (each
    held 6 x 0.5 s after a 35-sample rest), ``seed`` (commands and sensor noise)."""

    env: str = "SoftPneumatic1Seg-v0"
    effects: tuple = ("hysteresis",)
    n_commands: int = 500
    seed: int = 0

    def validate(self) -> "DataSpec":
        """Raise a one-line ValueError for an unknown env or effect or a bad size."""
        if self.n_commands < 1:
            raise ValueError(f"n_commands must be >= 1, got {self.n_commands}")
        make_simulator(self.env, self.effects)  # unknown env / effect names raise here
        return self

    @property
    def name(self) -> str:
        short = {"SoftPneumatic1Seg-v0": "1seg", "SoftPneumatic2Seg-v0": "2seg"}[self.env]
        eff = "-".join(self.effects) or "noeffects"
        return f"synth_{short}_{eff}_n{self.n_commands}_s{self.seed}"


def synth_log(spec: DataSpec) -> Log:
    """The log of ``spec`` (deterministic in the spec)."""
    from softenvs.replay import synth

    return synth(make_simulator(spec.env, spec.effects), spec.env, spec.n_commands, spec.seed)


def cached_log(spec: DataSpec, data_dir, make=synth_log) -> tuple[Log, Path]:
    """The canonical log file of ``spec`` under ``data_dir`` (written by ``make(spec)`` if
    missing) read back with ``load_log``, so a fresh and a cached run see the same numbers."""
    path = Path(data_dir) / f"{spec.name}.csv"
    if not path.exists():
        make(spec).save(path)
    return load_log(path), path


def hold_rows(log: Log, traj_len: int = 50) -> np.ndarray:
    """(K, 2) first and last log row of every sample of ``settle(log, traj_len=...)``, in its
    order: the leading rest block and later rests are one sample each; a block of n holds of
    one command is n samples of the most common hold length."""
    idx = log.command_index()
    edges = np.r_[0, np.nonzero(np.diff(idx))[0] + 1, len(idx)]
    blocks = list(zip(edges[:-1].tolist(), edges[1:].tolist()))
    lens = np.array([b - a for a, b in blocks[1:]] or [blocks[0][1] - blocks[0][0]])
    vals, counts = np.unique(lens, return_counts=True)
    h = int(vals[np.argmax(counts)])
    rows = []
    for bi, (a, b) in enumerate(blocks):
        is_rest = bi > 0 and not np.any(np.abs(log.u[a]) > 1e-9) and (b - a) > 2 * h
        if bi == 0 or is_rest:
            rows.append((a, b - 1))
            continue
        for j in range(max(1, int(round((b - a) / h)))):
            rows.append((a + j * h, a + min((j + 1) * h, b - a) - 1))
    return np.array(rows, int)


@dataclass
class Prepared:
    """A settled log with its fixed test split. ``test`` (K,) bool over settled samples;
    ``rows`` (K, 2) log rows of each sample; ``role`` the tracked point (the last role);
    ``source`` the log file or name."""

    log: Log
    settled: object
    rows: np.ndarray
    test: np.ndarray
    role: str
    traj_len: int
    split_seed: int
    lead_in: int = 6
    source: str = ""
    meta: dict = field(default_factory=dict)

    @property
    def scored(self) -> np.ndarray:
        """(K,) bool: the test samples whose error is reported, those at position >= lead_in
        of their trajectory (the same points for every history length m < lead_in)."""
        traj = self.settled.traj
        start = np.r_[0, np.nonzero(np.diff(traj))[0] + 1]
        pos = np.arange(len(traj)) - np.repeat(start, np.diff(np.r_[start, len(traj)]))
        return self.test & (pos >= self.lead_in)

    @property
    def n_trajectories(self) -> int:
        return int(len(np.unique(self.settled.traj)))

    @property
    def test_trajectories(self) -> np.ndarray:
        return np.unique(self.settled.traj[self.test])

    def windows(self, m: int, kind: str = "U"):
        """(W, Y, G, I, test) windows of eq. (3) for this log: W (n, m+1, d) of the role's
        positions (mm from rest), Y (n, nu) bar, G trajectory ids, I settled sample index of
        each window's target, test (n,) bool."""
        from softenvs.agents.common.data import make_windows

        st = self.settled
        W, Y, G, I = make_windows(st.rel(self.role)[:, None, :2], st.u, st.traj, m, kind)
        return W, Y, G, I, np.isin(G, self.test_trajectories)


def prepare(log: Log, traj_len: int = 50, test_fraction: float = 0.2, split_seed: int = 0,
            source: str = "", lead_in: int = 6) -> Prepared:
    """Settle ``log`` and hold out ``test_fraction`` of its trajectories of at least
    ``traj_len / 2`` commands (at least one, and two such left for training and validation),
    drawn with ``split_seed``. ``lead_in``: the first holds of each test trajectory keep their
    logged commands (they bring the robot onto the trajectory) and are not scored; it must
    exceed every evaluated history m (6 for the grid's m <= 5 with input U)."""
    from softenvs.agents.common.data import settle

    if not 0 <= lead_in < traj_len // 2:
        raise ValueError(f"lead_in must be in [0, traj_len / 2), got {lead_in}")
    if not 0.0 < test_fraction < 1.0:
        raise ValueError(f"test_fraction must be in (0, 1), got {test_fraction}")
    st = settle(log, traj_len=traj_len)
    rows = hold_rows(log, traj_len)
    if len(rows) != len(st) or not np.array_equal(log.u[rows[:, 1]], st.u):
        raise ValueError("hold rows do not match the settled samples")  # pragma: no cover
    # candidates: trajectories of at least traj_len / 2 commands (a short tail trajectory
    # would leave no test window for a long history m)
    ids, lens = np.unique(st.traj, return_counts=True)
    cand = ids[lens >= max(2, traj_len // 2)]
    if len(cand) < 3:
        raise ValueError(f"the log has {len(cand)} trajectories of {traj_len // 2}.."
                         f"{traj_len} commands; the test/train/validation split needs 3 "
                         "(more commands or a shorter traj_len)")
    # hold out whole trajectories, at most all but two so training keeps a validation one
    n_test = int(np.clip(round(test_fraction * len(cand)), 1, len(cand) - 2))
    rng = np.random.default_rng(split_seed)
    test = np.isin(st.traj, rng.choice(cand, n_test, replace=False))
    return Prepared(log, st, rows, test, list(st.pos)[-1], int(traj_len), int(split_seed),
                    int(lead_in),
                    source or str(log.meta.get("source", "")), dict(log.meta))


def execute_holds(prep: Prepared, sample_idx: np.ndarray, pressures: np.ndarray) -> np.ndarray:
    """Replay the log with the commands of settled samples ``sample_idx`` replaced by
    ``pressures`` (n, nu) bar (clipped to [0, p_max]) through the log's simulator (its env and
    effects from the sidecar, no noise); returns the role's position (n, 3) mm at the end of
    each replaced hold."""
    from softenvs.replay import ROLES, replay

    log = prep.log
    sim = make_simulator(log.meta.get("env", "SoftPneumatic1Seg-v0"),
                         log.meta.get("effects") or {})
    u = log.u.copy()
    q = np.clip(np.asarray(pressures, float), 0.0, sim.robot.p_max)
    for k, p in zip(sample_idx, q):
        a, b = prep.rows[k]
        u[a:b + 1] = p
    pos = replay(sim, log.t, u, np.random.default_rng(0), noise=False)
    tip = ROLES[pos.shape[1]].index(prep.role)
    return pos[prep.rows[sample_idx, 1], tip]


def heldout_rmse(prep: Prepared, predict, m: int, kind: str = "U") -> dict:
    """Deployment error on the scored test points (``prep.scored``) of an IK
    ``predict(W) -> (n, nu) bar`` whose windows are (m, kind); only the scored holds take the
    predicted commands. Returns rmse_mm (root mean square of the planar Euclidean tip errors,
    mm), max_mm, rmse_bar (predicted vs logged pressures) and n_test (points)."""
    st = prep.settled
    W, _, _, I, _ = prep.windows(m, kind)
    sel = prep.scored[I]
    idx = I[sel]
    if len(idx) != int(prep.scored.sum()):
        raise ValueError(f"history m={m} ({kind}) leaves scored test points without a window; "
                         f"lead_in {prep.lead_in} must exceed it")
    q = np.asarray(predict(W[sel]), float)
    reached = execute_holds(prep, idx, q)
    err = np.linalg.norm(reached[:, :2] - st.pos[prep.role][idx, :2], axis=1)
    return {"rmse_mm": float(np.sqrt(np.mean(err ** 2))), "max_mm": float(err.max()),
            "rmse_bar": float(np.sqrt(np.mean((np.clip(q, 0, None) - st.u[idx]) ** 2))),
            "n_test": int(len(idx))}


# ----------------------------------------------------------------------------- on Ray
def _synth_task(spec: DataSpec) -> Log:
    import os

    os.environ.setdefault("OMP_NUM_THREADS", "1")
    return synth_log(spec)


def generate_datasets(specs, out_dir) -> list:
    """Synthesise ``specs`` in parallel as Ray tasks (one CPU each; Ray must be initialised)
    and write each as a canonical log ``out_dir/<spec.name>.csv`` (+ ``.json`` sidecar) on the
    driver, so a cluster's workers need no shared disk. Returns the paths, in ``specs`` order."""
    import ray

    task = ray.remote(num_cpus=1)(_synth_task)
    refs = [task.remote(s) for s in specs]
    out = []
    for spec, log in zip(specs, ray.get(refs)):
        out.append(log.save(Path(out_dir) / f"{spec.name}.csv"))
    return out


__all__ = ["DataSpec", "Prepared", "make_simulator", "synth_log", "cached_log",
           "hold_rows", "prepare", "execute_holds", "heldout_rmse", "generate_datasets"]
