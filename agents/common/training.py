"""Mini-batch training of a torch regressor with a rich progress bar.

Adam on the mean squared error of standardised targets, mini-batches drawn in a numpy-Generator
order (so a fit is a pure function of ``random_state``), validation MSE after every epoch, and
the weights of the best validation epoch restored at the end (the last epoch's without a
validation set).
"""

from __future__ import annotations

import contextlib
import copy

import numpy as np
import torch
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn


def progress_bar(enabled: bool) -> Progress:
    """A transient rich progress bar (disabled when ``enabled`` is False)."""
    return Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                    TextColumn("{task.fields[info]}"), TimeElapsedColumn(),
                    transient=True, disable=not enabled)


@contextlib.contextmanager
def torch_threads(n: int = 1):
    """Run torch ops on ``n`` intra-op threads for the block. The seed-000 nets are tiny:
    here one thread takes ~4 ms per LSTM step where two take ~65 ms (thread overhead)."""
    prev = torch.get_num_threads()
    torch.set_num_threads(n)
    try:
        yield
    finally:
        torch.set_num_threads(prev)


def train_regressor(net: torch.nn.Module, Xtr: np.ndarray, Ytr: np.ndarray,
                    Xva: np.ndarray | None, Yva: np.ndarray | None, *, epochs: int,
                    batch_size: int, lr: float, weight_decay: float,
                    rng: np.random.Generator, verbose: bool = True,
                    desc: str = "train") -> dict:
    """Train ``net`` in place; returns the history {train: [...], val: [...], best_epoch}.

    Xtr (n, ...) and Ytr (n, o) are standardised float arrays; losses are MSE in those units."""
    if epochs < 1:
        raise ValueError(f"epochs must be >= 1, got {epochs}")
    xt = torch.as_tensor(Xtr, dtype=torch.float32)
    yt = torch.as_tensor(Ytr, dtype=torch.float32)
    has_val = Xva is not None and len(Xva) > 0
    if has_val:
        xv = torch.as_tensor(Xva, dtype=torch.float32)
        yv = torch.as_tensor(Yva, dtype=torch.float32)
    opt = torch.optim.Adam(net.parameters(), lr=lr, weight_decay=weight_decay)
    loss_fn = torch.nn.MSELoss()
    hist = {"train": [], "val": [], "best_epoch": epochs - 1}
    best, best_state = np.inf, None
    n = len(xt)
    with progress_bar(verbose) as bar, torch_threads(1):
        task = bar.add_task(desc, total=epochs, info="")
        for ep in range(epochs):
            net.train()
            perm = torch.as_tensor(rng.permutation(n))
            tot = 0.0
            for i in range(0, n, batch_size):
                idx = perm[i:i + batch_size]
                opt.zero_grad(set_to_none=True)
                loss = loss_fn(net(xt[idx]), yt[idx])
                loss.backward()
                opt.step()
                tot += float(loss.detach()) * len(idx)
            hist["train"].append(tot / n)
            if has_val:
                net.eval()
                with torch.no_grad():
                    v = float(loss_fn(net(xv), yv))
                hist["val"].append(v)
                if v < best:
                    best, best_state = v, copy.deepcopy(net.state_dict())
                    hist["best_epoch"] = ep
            bar.update(task, advance=1,
                       info=f"train {hist['train'][-1]:.4f}"
                       + (f" val {hist['val'][-1]:.4f}" if has_val else ""))
    if best_state is not None:
        net.load_state_dict(best_state)
    net.eval()
    return hist


__all__ = ["train_regressor", "progress_bar", "torch_threads"]
