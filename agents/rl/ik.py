"""The learned-IK pipeline the RL baselines are compared with: an FNN inverse model trained on
a log of N commands.

``collect(env_id, n, seed)`` sends n uniform random commands, each from rest (reset, one
quasi-static step: exactly the interactions of an RL run of n steps with one-command episodes),
and logs (achieved tip, command), both in the RLTask's normalised units (tasks.py).
``InverseFNN`` (2 x 64 tanh, Adam, MSE, full batch, 10 % held out, best validation epoch kept)
maps the achieved tip to the command; as a policy it reads the goal half of the observation.
"""

from __future__ import annotations

import numpy as np

from .tasks import make_env, task_for


def collect(env_id: str, n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """(X (n, d) achieved tips, A (n, nu) commands in [-1, 1]) from n one-command episodes."""
    task = task_for(env_id)
    env = make_env(env_id, 1)
    rng = np.random.default_rng(seed)
    X, A = [], []
    nu = env.action_space.shape[0]
    for k in range(int(n)):
        env.reset(seed=int(seed) * 100003 + k)
        a = rng.uniform(task.ik_low, 1.0, nu).astype(np.float32)
        obs, *_ = env.step(a)
        X.append(obs[: len(obs) // 2])
        A.append(a)
    env.close()
    return np.array(X, dtype=np.float32), np.array(A, dtype=np.float32)


class InverseFNN:
    """Feed-forward inverse model tip -> command (normalised units), seeded and deterministic."""

    def __init__(self, hidden: int = 64, epochs: int = 2000, lr: float = 3e-3,
                 weight_decay: float = 1e-5, random_state: int = 0):
        self.hidden, self.epochs, self.lr = int(hidden), int(epochs), float(lr)
        self.weight_decay, self.random_state = float(weight_decay), int(random_state)

    def fit(self, X: np.ndarray, A: np.ndarray) -> "InverseFNN":
        import torch

        from agents.common.base import seeded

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
