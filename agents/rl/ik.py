"""The learned-IK pipeline the RL baselines are compared with: an FNN inverse model trained on
a log of N commands.

``collect(env_id, n, seed)`` sends n uniform random commands, each from rest (reset, one
quasi-static step: exactly the interactions of an RL run of n steps with one-command episodes),
and logs (achieved tip, command), both in the RLTask's normalised units (tasks.py).
``InverseFNN`` (2 x 64 tanh, Adam, MSE, full batch, 10 % held out, best validation epoch kept)
maps the achieved tip to the command; as a policy it reads the goal half of the observation.

The seeds' own pipelines (``SEED_PIPELINES``) wrap each seed's class (seed 000 SequenceIK,
seed 001 ReferenceGenerator, seed 002 LearnedKinematics, seed 004 CharacterisationFit) as such
a policy, fitted on the same log converted to the seed's units (mm, bar, ms, us, deg).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from softenvs.registration import ENVS, resolve

from .tasks import RLTask, make_env, task_for


def collect(env_id: str, n: int, seed: int = 0, raw: bool = False, commands=None):
    """(X (n, d) achieved tips, A (n, nu) commands in [-1, 1]) from n one-command episodes;
    with ``raw`` also R (n, obs) the env's own (noisy, SI) observations after each command.
    ``commands`` (n, nu) in [-1, 1] replaces the uniform random ones."""
    task = task_for(env_id)
    env = make_env(env_id, 1)
    inner = env
    while not isinstance(inner, RLTask):  # its last raw observation
        inner = inner.env
    rng = np.random.default_rng(seed)
    X, A, R = [], [], []
    nu = env.action_space.shape[0]
    for k in range(int(n)):
        env.reset(seed=int(seed) * 100003 + k)
        a = (rng.uniform(task.ik_low, 1.0, nu) if commands is None
             else np.asarray(commands[k], float)).astype(np.float32)
        obs, *_ = env.step(a)
        X.append(obs[: len(obs) // 2])
        A.append(a)
        R.append(inner._raw.copy())
    env.close()
    out = np.array(X, dtype=np.float32), np.array(A, dtype=np.float32)
    return (*out, np.array(R)) if raw else out


class InverseFNN:
    """Feed-forward inverse model tip -> command (normalised units), seeded and deterministic."""

    def __init__(self, hidden: int = 64, epochs: int = 2000, lr: float = 3e-3,
                 weight_decay: float = 1e-5, random_state: int = 0):
        self.hidden, self.epochs, self.lr = int(hidden), int(epochs), float(lr)
        self.weight_decay, self.random_state = float(weight_decay), int(random_state)

    def fit(self, X: np.ndarray, A: np.ndarray) -> "InverseFNN":
        import torch

        from softenvs.agents.common.base import seeded

        torch.set_num_threads(1)
        X = torch.as_tensor(np.asarray(X, dtype=np.float32))
        A = torch.as_tensor(np.asarray(A, dtype=np.float32))
        with seeded(self.random_state) as rng:
            perm = rng.permutation(len(X))
            n_val = max(1, len(X) // 10) if len(X) >= 10 else 0
            val, tr = perm[:n_val], perm[n_val:]
            net = torch.nn.Sequential(torch.nn.Linear(X.shape[1], self.hidden), torch.nn.Tanh(),
                                      torch.nn.Linear(self.hidden, self.hidden), torch.nn.Tanh(),
                                      torch.nn.Linear(self.hidden, A.shape[1]))
            opt = torch.optim.Adam(net.parameters(), lr=self.lr, weight_decay=self.weight_decay)
            best, best_state = np.inf, None
            for _ in range(self.epochs):
                opt.zero_grad()
                loss = torch.mean((net(X[tr]) - A[tr]) ** 2)
                loss.backward()
                opt.step()
                with torch.no_grad():
                    v = float(torch.mean((net(X[val]) - A[val]) ** 2)) if n_val else float(loss)
                if v < best:
                    best, best_state = v, {k: t.clone() for k, t in net.state_dict().items()}
            net.load_state_dict(best_state)
        self.net_, self.val_mse_ = net.eval(), best
        return self

    def predict(self, X: np.ndarray) -> np.ndarray:
        import torch

        with torch.no_grad():
            out = self.net_(torch.as_tensor(np.atleast_2d(np.asarray(X, dtype=np.float32))))
        return np.clip(out.numpy(), -1.0, 1.0)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Policy form: the command for the goal half of an RLTask observation."""
        obs = np.asarray(obs, dtype=np.float32)
        return self.predict(obs[len(obs) // 2:])[0]


# ------------------------------------------------------------- the seeds' own pipelines
class SeedPipeline:
    """A seed's own learned-IK class as a policy on the RLTask (obs -> command in [-1, 1]).

    ``fit(R, A)`` takes the raw (SI) observations R (n, obs) after n one-command episodes from
    rest and their commands A (n, nu) in [-1, 1] (``collect(..., raw=True)``), converts them to
    the seed's units and fits the seed's class; ``__call__`` reads the goal half of the
    normalised observation back to SI, asks the seed's model for the command in its units and
    rescales it to [-1, 1]. ``epochs``: training epochs of a gradient-trained seed net (None:
    the seed's default). Subclasses set ``name`` and implement ``_fit``/``_command``."""

    name = "seed pipeline"

    def __init__(self, env_id: str, epochs: int | None = None, random_state: int = 0):
        import gymnasium as gym

        from .tasks import goal_stats, make_raw

        self.env_id, self.epochs, self.random_state = env_id, epochs, int(random_state)
        self.task = task_for(env_id)
        mu, sd, _ = goal_stats(env_id)
        self.mu, self.sd = np.array(mu), np.array(sd)
        env = make_raw(env_id, 1, noise=False)
        box = env.action_space
        assert isinstance(box, gym.spaces.Box)
        self.low, self.high = box.low.astype(float), box.high.astype(float)
        self.rest_obs = np.asarray(env.reset(seed=0)[0], float)  # no command sent
        env.close()

    def to_env(self, A) -> np.ndarray:
        """[-1, 1] -> the env's command units (RescaleAction's map)."""
        return self.low + (np.asarray(A, float) + 1.0) / 2.0 * (self.high - self.low)

    def to_action(self, u) -> np.ndarray:
        """The env's command units -> [-1, 1]."""
        return np.clip(2.0 * (np.asarray(u, float) - self.low) / (self.high - self.low) - 1.0,
                       -1.0, 1.0).astype(np.float32)

    def fit(self, R, A) -> "SeedPipeline":
        self._fit(np.asarray(R, float), self.to_env(A))
        return self

    def __call__(self, obs) -> np.ndarray:
        obs = np.asarray(obs, float)
        goal = obs[len(obs) // 2:] * self.sd + self.mu
        return self.to_action(np.asarray(self._command(goal), float).reshape(-1))


class Seed000SequenceIK(SeedPipeline):
    """Seed 000's ``SequenceIK`` (LSTM on U windows, eq. 3): the tracked tip's (x, y) mm from
    rest -> chamber pressures (bar). A one-command episode from rest is the path
    (rest, ..., rest, tip), so each training window's history is the rest pose, as
    ``path_windows`` pads a deployed target; z is not an input (the seed's IK is planar)."""

    def __init__(self, env_id: str, epochs: int | None = None, random_state: int = 0,
                 m: int = 1):
        super().__init__(env_id, epochs, random_state)
        self.m = int(m)
        self.name = f"seed 000 SequenceIK (LSTM, U, m={self.m})"
        a, b = (int(i) for i in self.task.achieved.split(":")[1:])
        self._slice = slice(a, b)
        self.rest_xy_mm = self.rest_obs[a:a + 2] * 1e3

    def _fit(self, R, U) -> None:
        from softenvs.agents.common.data import make_windows
        from softenvs.agents.seed000.ik import SequenceIK

        rel = R[:, self._slice][:, :2] * 1e3 - self.rest_xy_mm  # (n, 2) mm from rest
        k = self.m + 2  # states per episode: m + 1 rest states, then the tip
        states = np.zeros((len(rel), k, 2))
        states[:, -1] = rel
        targets = np.repeat(U[:, None, :], k, axis=1)
        traj = np.repeat(np.arange(len(rel)), k)
        W, Y, G, _ = make_windows(states.reshape(-1, 2), targets.reshape(-1, U.shape[1]), traj,
                                  self.m, "U")
        kw = {} if self.epochs is None else {"epochs": int(self.epochs)}
        self.model_ = SequenceIK(arch="lstm", input="U", m=self.m, p_max=float(self.high.max()),
                                 random_state=self.random_state, verbose=False, **kw)
        self.model_.fit(W, Y, groups=G)

    def _command(self, goal) -> np.ndarray:
        target = goal[:2] * 1e3 - self.rest_xy_mm
        return self.model_.predict_path(target[None])[0]


class Seed001ReferenceGenerator(SeedPipeline):
    """Seed 001's ``ReferenceGenerator`` (3-25-3 sigmoid FFNN, L-BFGS): tip position (mm, base
    frame) -> inflation times (ms, clipped to [0, 1000]), fitted on the inflations from empty."""

    name = "seed 001 ReferenceGenerator"

    def _fit(self, R, U) -> None:
        from softenvs.agents.seed001.nets import ReferenceGenerator

        a, b = (int(i) for i in self.task.achieved.split(":")[1:])
        # the seed's own stopping rule (6 validation checks, at most 1000 epochs); no epochs
        self.model_ = ReferenceGenerator(random_state=self.random_state)
        self.model_.fit(R[:, a:b] * 1e3, U)

    def _command(self, goal) -> np.ndarray:
        return self.model_.times(goal * 1e3)


class Seed002LearnedKinematics(SeedPipeline):
    """Seed 002's inverse ``LearnedKinematics`` (GRU + Conv1D with the load feature): platform
    (X, Y) mm and the gravity sensor's load (g) -> servo angles (deg) -> PWM (us, eq. 8). The
    deployed load is the mean reading of the training log."""

    name = "seed 002 LearnedKinematics (GRU+Conv1D, load)"

    def _fit(self, R, U) -> None:
        from softenvs.agents.seed002.model import LearnedKinematics

        self.load_g_ = float(np.mean(R[:, 4]) * 1e3)  # obs: pos (2) m, encoders (2), load kg
        X = np.column_stack([R[:, 0:2] * 1e3, R[:, 4] * 1e3])
        kw = {} if self.epochs is None else {"epochs": int(self.epochs)}
        self.model_ = LearnedKinematics(arch="gru", direction="inverse", use_load=True,
                                        random_state=self.random_state, **kw)
        self.model_.fit(X, (1750.0 - U) / 10.0)

    def _command(self, goal) -> np.ndarray:
        return self.model_.predict_pwm(goal[None] * 1e3, self.load_g_)[0]


class Seed004Feedforward(SeedPipeline):
    """Seed 004's actuator-space feedforward: goal tip direction -> (theta, phi) -> eq. (8)'s
    actuator angles q (deg, ``config_to_q``) -> pressures u_i = f_i(q_i) (bar, the 6th-order
    ``CharacterisationFit`` of eq. 13). The fit needs single-chamber sweeps, so this pipeline
    gets its own N commands (``commands``: seed 004's protocol, every chamber at the 0.05 bar
    preload and chamber k mod 3 at a uniform pressure above it, each from rest) with q_i from
    the measured tip axis."""

    name = "seed 004 CharacterisationFit feedforward"

    def commands(self, n: int, seed: int) -> np.ndarray:
        """(n, 3) single-chamber commands in [-1, 1] above the preload (the fit's u = 0 point)."""
        from softenvs.agents.seed004.poly import CharacterisationFit

        rng = np.random.default_rng(seed)
        n = int(n)
        pre = np.maximum(CharacterisationFit().preload, self.low)
        U = np.tile(pre, (n, 1))
        k = np.arange(n) % 3
        U[np.arange(n), k] = rng.uniform(pre[k], self.high[k])
        return self.to_action(U).astype(np.float32)

    @staticmethod
    def _theta_phi_deg(axis) -> tuple[np.ndarray, np.ndarray]:
        axis = np.atleast_2d(np.asarray(axis, float))
        return (np.degrees(np.arccos(np.clip(axis[:, 2], -1.0, 1.0))),
                np.degrees(np.arctan2(axis[:, 1], axis[:, 0])))

    def _fit(self, R, U) -> None:
        from softenvs.agents.seed004.control import config_to_q
        from softenvs.agents.seed004.poly import CharacterisationFit

        from .tasks import achieved

        th, ph = self._theta_phi_deg(np.array([achieved(self.task, r) for r in R]))
        Qall = config_to_q(th, ph)
        active = np.argmax(U - self.low, axis=1)
        n = min(np.bincount(active, minlength=3))
        Q = np.column_stack([Qall[active == i, i][:n] for i in range(3)])
        P = np.column_stack([U[active == i, i][:n] for i in range(3)])
        self.model_ = CharacterisationFit(random_state=self.random_state).fit(Q, P)

    def _command(self, goal) -> np.ndarray:
        from softenvs.agents.seed004.control import config_to_q

        th, ph = self._theta_phi_deg(goal)
        return self.model_.predict(config_to_q(th, ph))[0]


class _SeedPipelines(Mapping):
    """env id -> the seed pipeline compared with the RL learners (None: the seed learns no IK),
    read from each registration entry (softenvs.registration.Robot.ik_pipeline) on access."""

    def __getitem__(self, env_id: str):
        r = ENVS[env_id]
        return None if r.ik_pipeline is None else resolve(r.ik_pipeline)

    def __iter__(self):
        return iter(ENVS)

    def __len__(self) -> int:
        return len(ENVS)


SEED_PIPELINES = _SeedPipelines()
