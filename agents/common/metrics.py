"""Error statistics for the benchmarks: Euclidean errors, RMSE with a bootstrap 95 % CI, and
the paired t-test of seed 000 Table IV."""

from __future__ import annotations

import numpy as np
from scipy import stats


def euclidean(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per-point Euclidean distance (n,) between (n, k) arrays (same unit as the inputs)."""
    return np.linalg.norm(np.asarray(a, float) - np.asarray(b, float), axis=-1)


def rmse(err: np.ndarray) -> float:
    """Root mean square of per-point errors."""
    err = np.asarray(err, float)
    return float(np.sqrt(np.mean(err ** 2)))


def rmse_ci(err: np.ndarray, n_boot: int = 2000, seed: int = 0) -> tuple[float, float, float]:
    """(RMSE, low, high): percentile-bootstrap 95 % interval of the RMSE of per-point errors."""
    err = np.asarray(err, float)
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, len(err), size=(n_boot, len(err)))
    boot = np.sqrt(np.mean(err[idx] ** 2, axis=1))
    lo, hi = np.percentile(boot, [2.5, 97.5])
    return rmse(err), float(lo), float(hi)


def paired_t(err_a: np.ndarray, err_b: np.ndarray) -> tuple[float, float]:
    """(t, two-sided p) of the paired t-test that errors a and b on the same targets have equal
    means (scipy.stats.ttest_rel)."""
    res = stats.ttest_rel(np.asarray(err_a, float), np.asarray(err_b, float))
    return float(res.statistic), float(res.pvalue)


__all__ = ["euclidean", "rmse", "rmse_ci", "paired_t"]
