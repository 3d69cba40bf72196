"""Verdict of a diagnosis: is anything missing, does the best candidate explain it, and what
structure is left when no candidate does. Shared by both diagnose loops (``softenvs.diagnose``,
``softenvs.loop.generic``); it sees plain arrays only.

Inputs. ``residual`` (N, D): the current model's residual over the whole log, scaled so that the
RMS error is ``sqrt(mean_n sum_d r_nd**2)`` (mm for the flagship, noise units for the loop);
``blocks`` (N,) command-block index; ``held`` (N,) held-out mask; ``t`` (N,) s; ``u`` (N, nu)
commands; ``floor`` the noise floor in the residual's unit; ``candidates`` {name: residual (N, D)}
in ranking order.

Improvement and its uncertainty. A candidate's improvement is 1 - RMS_cand / RMS_base over the
held-out samples. Its 95 % interval is a percentile block bootstrap over held-out *commands*
(``N_BOOT`` resamples of whole blocks, fixed seed). **Significant: the interval's lower bound
> 0.** The ranking is *undecided* when the interval of the top two candidates' difference
contains 0.

Structure tests (whole-log residual, each at ``ALPHA`` = 0.01; blocks, not samples, are the
independent units, because samples within a hold are correlated):

- change point: max over splits (>= 3 blocks each side) of n1 n2 / n |mean1 - mean2|^2; null:
  ``N_PERM`` permutations of the block order. The split is refined to the sample within the two
  blocks around it; a linear trend that fits the block means better is reported as a trend.
- periodicity: Lomb-Scargle periodogram (normalised power) of each residual component, after
  removing a linear trend and any change point found, over periods from 2 samples to half the
  log; statistic: the highest peak; null: ``N_PERM_LS`` permutations of whole blocks (which keeps
  the within-hold pattern, so the hold rhythm itself is not a period). The period is refined
  with ``scipy.signal.lombscargle``.
- dependence: Pearson correlation of the block-mean residual components with every command
  channel, their squares and pairwise products (and extra channels), Bonferroni-corrected over
  all pairs.
- heteroscedasticity: Spearman correlation of the block RMS residual with the block |command|.
- worst region: the 3 x 3 tercile cell (two widest workspace coordinates) with the highest RMS;
  Mann-Whitney test of its blocks' RMS residual against the other blocks', one-sided,
  Bonferroni-corrected over the cells.

The first three are systematic (signed) structure; the last two describe where the error is large
and count as structure only when that residual is above 1.5 x the floor (within the noise they may
be the sensor's own noise pattern).

Kinds: ``explained`` (held-out RMS <= 1.5 x floor and no structure), ``effect`` (a significant top
candidate with held-out RMS <= 1.5 x floor, or removing >= 50 % with no structure left),
``partial`` (significant help, structure left), ``unexplained`` (no significant candidate). The top
candidate is the first in ranking order whose improvement is significant.
"""

from __future__ import annotations

import html

import numpy as np
from scipy import stats

ALPHA = 0.01
WITHIN = 1.5  # "within the noise": held-out RMS <= WITHIN x floor
EXPLAINS = 0.5  # share of held-out RMS a candidate must remove when structure is absent
N_BOOT = 2000
N_PERM = 999
N_PERM_LS = 199
MIN_BLOCKS = 3

TEST = (f"95 % percentile block bootstrap over held-out commands ({N_BOOT} resamples); an "
        "improvement is significant when its interval's lower bound is > 0; the ranking is "
        "undecided when the top two's difference interval contains 0. Structure tests at "
        f"alpha = {ALPHA}: change point (block permutation, {N_PERM}), Lomb-Scargle period "
        f"(block permutation, {N_PERM_LS}), dependence on commands and their products (Pearson, "
        "Bonferroni), heteroscedasticity (Spearman), worst region (Mann-Whitney, Bonferroni); "
        "within noise: "
        f"held-out RMS <= {WITHIN} x floor.")


# ------------------------------------------------------------------- improvement intervals
def _block_sums(sq: np.ndarray, blocks: np.ndarray, held: np.ndarray):
    ids, inv = np.unique(blocks[held], return_inverse=True)
    return np.bincount(inv, weights=sq[held], minlength=len(ids)), \
        np.bincount(inv, minlength=len(ids)).astype(float)


def improvements(base: np.ndarray, cands: dict, blocks, held, n_boot: int = N_BOOT,
                 seed: int = 0) -> dict:
    """{name: {"improvement", "ci95", "significant", "boot"}} (module docstring)."""
    blocks, held = np.asarray(blocks), np.asarray(held, bool)
    sb, n = _block_sums(np.sum(base**2, axis=1), blocks, held)
    if len(n) == 0:
        return {k: {"improvement": float("nan"), "ci95": None, "significant": False,
                    "boot": None} for k in cands}
    idx = np.random.default_rng(seed).integers(0, len(n), (n_boot, len(n)))
    nb = n[idx].sum(axis=1)
    rb = np.sqrt(sb[idx].sum(axis=1) / nb)
    r0 = np.sqrt(sb.sum() / n.sum())
    out = {}
    for k, r in cands.items():
        sc, _ = _block_sums(np.sum(np.asarray(r)**2, axis=1), blocks, held)
        boot = 1.0 - np.sqrt(sc[idx].sum(axis=1) / nb) / np.maximum(rb, 1e-300)
        lo, hi = np.percentile(boot, [2.5, 97.5])
        out[k] = {"improvement": float(1.0 - np.sqrt(sc.sum() / n.sum()) / r0) if r0 > 0
                  else 0.0, "ci95": [float(lo), float(hi)], "significant": bool(lo > 0),
                  "boot": boot}
    return out


# ---------------------------------------------------------------------- structure tests
def _block_means(x: np.ndarray, blocks: np.ndarray):
    ids, inv = np.unique(blocks, return_inverse=True)
    n = np.bincount(inv).astype(float)
    m = np.stack([np.bincount(inv, weights=c) for c in x.T], axis=1) / n[:, None]
    return ids, inv, n, m


def _split_stats(m: np.ndarray, n: np.ndarray, lo: int) -> np.ndarray:
    """n1 n2 / n |mean1 - mean2|^2 for splits k = lo .. B - lo (first k blocks vs the rest);
    m: (..., B, D) block means, n: (..., B) counts."""
    cs = np.cumsum(n[..., None] * m, axis=-2)
    cn = np.cumsum(n, axis=-1)
    ks = np.arange(lo, m.shape[-2] - lo + 1)
    n1, tot = cn[..., ks - 1], cn[..., -1:]
    s1 = cs[..., ks - 1, :]
    mu1 = s1 / n1[..., None]
    mu2 = (cs[..., -1:, :] - s1) / (tot - n1)[..., None]
    return (n1 * (tot - n1) / tot) * np.sum((mu1 - mu2)**2, axis=-1)


def change_point(r: np.ndarray, blocks, t, n_perm: int = N_PERM, seed: int = 1) -> dict | None:
    ids, inv, n, m = _block_means(r, blocks)
    B = len(n)
    if B < 2 * MIN_BLOCKS:
        return None
    lo = max(MIN_BLOCKS, int(round(0.05 * B)))
    if B - lo < lo:
        return None
    s = _split_stats(m, n, lo)
    k = int(np.argmax(s)) + lo  # blocks [0, k) | [k, B)
    rng = np.random.default_rng(seed)
    perms = np.stack([rng.permutation(B) for _ in range(n_perm)])
    null = _split_stats(m[perms], n[perms], lo).max(axis=1)
    p = float((1 + np.sum(null >= s.max())) / (1 + n_perm))
    # refine to the sample, within the blocks either side of the split
    first = np.searchsorted(inv, k - 1)
    last = np.searchsorted(inv, k + 1)  # end of block k (exclusive)
    c = np.cumsum(r, axis=0)
    N = len(r)
    best, j = -1.0, int(np.searchsorted(inv, k))
    for i in range(max(first, 1), min(last, N - 1) + 1):
        mu1, mu2 = c[i - 1] / i, (c[-1] - c[i - 1]) / (N - i)
        v = i * (N - i) / N * float(np.sum((mu1 - mu2)**2))
        if v > best:
            best, j = v, i
    shift = r[j:].mean(axis=0) - r[:j].mean(axis=0)
    tot = float(np.sum((r - r.mean(axis=0))**2)) or 1.0
    step_share = j * (N - j) / N * float(np.sum(shift**2)) / tot
    # does a linear trend fit the block means better than the step?
    tb = np.bincount(inv, weights=t) / n
    A = np.column_stack([np.ones(B), tb])
    coef, *_ = np.linalg.lstsq(A * np.sqrt(n)[:, None], m * np.sqrt(n)[:, None], rcond=None)
    mt = float(np.sum(n[:, None] * (m - m.mean(axis=0))**2)) or 1.0
    trend = 1 - float(np.sum(n[:, None] * (m - A @ coef)**2)) / mt
    step = 1 - float(np.sum(n[:, None] * (m - np.where((np.arange(B) < k)[:, None],
                     m[:k].T @ n[:k] / n[:k].sum(), m[k:].T @ n[k:] / n[k:].sum()))**2)) / mt
    return {"significant": p < ALPHA, "p": p, "t_s": float(t[j]), "sample": j,
            "after_command": int(k), "n_commands": int(B),
            "shift": float(np.linalg.norm(shift)), "shift_vector": shift.tolist(),
            "step_share": float(step_share), "block_r2_step": float(step),
            "block_r2_trend": float(trend), "gradual": bool(trend >= step)}


def _ls_design(t: np.ndarray, f: np.ndarray):
    w = 2 * np.pi * f
    tau = np.arctan2(np.sin(2 * w[:, None] * t).sum(1), np.cos(2 * w[:, None] * t).sum(1)) / (2 * w)
    ph = w[:, None] * (t[None] - tau[:, None])
    C, S = np.cos(ph), np.sin(ph)
    return C, S, (C**2).sum(1), (S**2).sum(1)


def ls_power(t, y, f) -> np.ndarray:
    """Classic Lomb-Scargle power 0.5 [(sum y cos)^2 / sum cos^2 + (sum y sin)^2 / sum sin^2]
    (as scipy.signal.lombscargle) of y (N,) or (N, K) at frequencies f (Hz)."""
    C, S, cc, ss = _ls_design(np.asarray(t, float), np.asarray(f, float))
    y = np.asarray(y, float)
    y2 = y[:, None] if y.ndim == 1 else y
    P = 0.5 * ((C @ y2)**2 / cc[:, None] + (S @ y2)**2 / ss[:, None])
    return P[:, 0] if y.ndim == 1 else P


def _prepare(r, t):
    y = r - r.mean(axis=0)
    if y.shape[1] > 6:  # the six strongest directions
        _, _, vt = np.linalg.svd(y, full_matrices=False)
        y = y @ vt[:6].T
    A = np.column_stack([np.ones(len(t)), t - t.mean()])
    y = y - A @ np.linalg.lstsq(A, y, rcond=None)[0]
    sd = y.std(axis=0)
    keep = sd > 1e-12 * max(1.0, float(sd.max(initial=0)))
    return y[:, keep] / sd[keep], keep


def periodicity(r, blocks, t, n_perm: int = N_PERM_LS, seed: int = 2,
                names=None) -> dict | None:
    t = np.asarray(t, float)
    N = len(t)
    span = float(t[-1] - t[0])
    dt = float(np.median(np.diff(t))) if N > 1 else 0.0
    if N < 16 or span <= 0 or dt <= 0:
        return None
    y, keep = _prepare(r, t)
    if y.shape[1] == 0:
        return None
    f_lo, f_hi = 2.0 / span, 0.5 / dt
    if f_hi <= f_lo:
        return None
    over = 5.0
    while over > 1 and (f_hi - f_lo) * span * over * N > 4e6:  # never coarser than 1 / span
        over = max(1.0, over / 2)
    f = np.linspace(f_lo, f_hi, max(16, int((f_hi - f_lo) * span * over)))
    C, S, cc, ss = _ls_design(t, f)

    def power(Y):
        return 0.5 * ((C @ Y)**2 / cc[:, None] + (S @ Y)**2 / ss[:, None])

    P = power(y)
    obs = float(P.max())
    fi, d = np.unravel_index(int(np.argmax(P)), P.shape)
    # null: whole blocks permuted, concatenated in the new order on the log's own time axis
    _, inv = np.unique(np.asarray(blocks), return_inverse=True)
    starts = np.r_[0, np.nonzero(np.diff(inv))[0] + 1, N]
    segs = [np.arange(a, b) for a, b in zip(starts[:-1], starts[1:])]
    rng = np.random.default_rng(seed)
    null, K = [], y.shape[1]
    chunk = max(1, int(2000 // K))
    for c0 in range(0, n_perm, chunk):
        Ys = [y[np.concatenate([segs[i] for i in rng.permutation(len(segs))])]
              for _ in range(min(chunk, n_perm - c0))]
        Pn = power(np.concatenate(Ys, axis=1)).reshape(len(f), len(Ys), K)
        null.extend(Pn.max(axis=(0, 2)).tolist())
    p = float((1 + np.sum(np.asarray(null) >= obs)) / (1 + n_perm))
    # refine the peak with scipy's Lomb-Scargle on a fine local grid
    from scipy.signal import lombscargle

    df = f[1] - f[0]
    ff = np.linspace(max(f[fi] - 2 * df, 0.5 * f_lo), f[fi] + 2 * df, 81)
    pf = lombscargle(t, y[:, d], 2 * np.pi * ff)
    fpk = float(ff[int(np.argmax(pf))])
    comp = [n for n, k in zip(names or [], keep) if k] if names and len(keep) == len(names) \
        else None
    return {"significant": p < ALPHA, "p": p, "period_s": 1.0 / fpk, "frequency_hz": fpk,
            "peak_power": obs, "component": (comp[d] if comp and d < len(comp) else int(d)),
            "cycles_in_log": span * fpk}


def _remove_step(r, cp):
    if not cp or not cp["significant"]:
        return r
    j = cp["sample"]
    out = r.copy()
    out[:j] -= r[:j].mean(axis=0)
    out[j:] -= r[j:].mean(axis=0)
    return out


def _remove_sine(r, t, per):
    if not per or not per["significant"]:
        return r
    w = 2 * np.pi * per["frequency_hz"]
    A = np.column_stack([np.ones(len(t)), np.sin(w * t), np.cos(w * t)])
    coef, *_ = np.linalg.lstsq(A, r, rcond=None)
    return r - A[:, 1:] @ coef[1:]


def _features(u, command_names, extra):
    u = np.asarray(u, float)
    nu = u.shape[1]
    cn = list(command_names) if command_names else [f"u{i + 1}" for i in range(nu)]
    X, names = [u[:, i] for i in range(nu)], list(cn)
    for i in range(nu):
        for j in range(i, nu):
            X.append(u[:, i] * u[:, j])
            names.append(f"{cn[i]}^2" if i == j else f"{cn[i]}*{cn[j]}")
    for k, v in (extra or {}).items():
        X.append(np.asarray(v, float))
        names.append(k)
    return np.column_stack(X), names


def dependence(r, blocks, u, names=None, command_names=None, extra=None) -> dict | None:
    _, _, n, m = _block_means(r, blocks)
    X, fn = _features(u, command_names, extra)
    _, _, _, xm = _block_means(X, blocks)
    B = len(n)
    if B < 6:
        return None
    ok = xm.std(axis=0) > 1e-12
    xm, fn = xm[:, ok], [f for f, k in zip(fn, ok) if k]
    okr = m.std(axis=0) > 1e-12
    if not xm.shape[1] or not okr.any():
        return None
    rn = [n_ for n_, k in zip(names or [f"r{i}" for i in range(r.shape[1])], okr) if k]
    a = (m[:, okr] - m[:, okr].mean(0)) / m[:, okr].std(0)
    b = (xm - xm.mean(0)) / xm.std(0)
    R = np.clip(a.T @ b / B, -1 + 1e-12, 1 - 1e-12)  # (D, F)
    tstat = R * np.sqrt((B - 2) / (1 - R**2))
    p = 2 * stats.t.sf(np.abs(tstat), B - 2)
    padj = np.minimum(1.0, p * R.size)
    order = np.argsort(padj, axis=None)[:3]
    top = [{"component": rn[i], "feature": fn[j], "r": float(R[i, j]),
            "p_bonferroni": float(padj[i, j])} for i, j in zip(*np.unravel_index(order, R.shape))]
    return {"significant": bool(padj.min() < ALPHA), "p": float(padj.min()), "tests": int(R.size),
            "strongest": top}


def _block_rms(r, blocks):
    _, _, n, m = _block_means(np.sum(r**2, axis=1, keepdims=True), blocks)
    return np.sqrt(m[:, 0]), n


def heteroscedasticity(r, blocks, u) -> dict | None:
    a, n = _block_rms(r, blocks)
    _, _, _, um = _block_means(np.asarray(u, float), blocks)
    c = np.linalg.norm(um, axis=1)
    if len(a) < 6 or np.ptp(c) <= 0 or np.ptp(a) <= 0:
        return None
    rho, p = stats.spearmanr(c, a)
    q1, q2 = np.quantile(c, [1 / 3, 2 / 3])
    lo_, hi_ = a[c <= q1], a[c >= q2]
    ratio = float(np.sqrt(np.mean(hi_**2)) / max(np.sqrt(np.mean(lo_**2)), 1e-300)) \
        if len(lo_) and len(hi_) else float("nan")
    return {"significant": bool(p < ALPHA), "p": float(p), "spearman_rho": float(rho),
            "rms_ratio_top_vs_bottom_third": ratio}


def worst_region(r, blocks, position, position_name: str = "", unit: str = "") -> dict | None:
    if position is None:
        return None
    a, n = _block_rms(r, blocks)
    _, _, _, pm = _block_means(np.asarray(position, float), blocks)
    if len(a) < 18:
        return None
    ax = np.argsort(-pm.std(axis=0))[:2]
    if len(ax) < 2:
        return None
    edges = [np.quantile(pm[:, k], [0, 1 / 3, 2 / 3, 1]) for k in ax]
    cell = sum(np.clip(np.searchsorted(e[1:-1], pm[:, k], side="right"), 0, 2) * 3**i
               for i, (e, k) in enumerate(zip(edges, ax)))
    if sum(np.sum(cell == c) >= 3 for c in range(9)) < 2 or np.ptp(a) <= 0:
        return None
    rms = {c: float(np.sqrt(np.sum(n[cell == c] * a[cell == c]**2) / n[cell == c].sum()))
           for c in range(9) if np.sum(cell == c) >= 3}
    w = max(rms, key=rms.get)
    # the worst cell against the rest, one-sided, Bonferroni over the cells it was chosen from
    p = min(1.0, len(rms) * float(stats.mannwhitneyu(a[cell == w], a[cell != w],
                                                        alternative="greater").pvalue))
    overall = float(np.sqrt(np.sum(n * a**2) / n.sum()))
    ranges = {}
    for i, (e, k) in enumerate(zip(edges, ax)):
        b = (w // 3**i) % 3
        ranges["xyz"[k] if len(pm[0]) == 3 else f"c{k}"] = [float(e[b]), float(e[b + 1])]
    return {"significant": p < ALPHA, "p": p, "point": position_name, "ranges": ranges,
            "rms": rms[w], "ratio_to_log": rms[w] / overall if overall > 0 else float("nan"),
            "unit": unit}


SYSTEMATIC = ("change_point", "periodicity", "dependence")
DESCRIPTIVE = ("heteroscedasticity", "worst_region")


def structure(r, blocks, t, u, *, above_noise: bool, names=None, command_names=None,
              extra=None, position=None, position_name="", unit="") -> dict:
    """All structure tests on one residual (N, D); ``significant`` lists those that count."""
    r, t, blocks = np.asarray(r, float), np.asarray(t, float), np.asarray(blocks)
    cp = change_point(r, blocks, t)
    per = periodicity(_remove_step(r, cp), blocks, t, names=names)
    if per and per["significant"] and cp:  # the change point once the period is removed
        cp = change_point(_remove_sine(r, t, per), blocks, t)
    rr = _remove_sine(_remove_step(r, cp), t, per)
    out = {"change_point": cp, "periodicity": per,
           "dependence": dependence(rr, blocks, u, names, command_names, extra),
           "heteroscedasticity": heteroscedasticity(rr, blocks, u),
           "worst_region": worst_region(r, blocks, position, position_name, unit)}
    counted = SYSTEMATIC + (DESCRIPTIVE if above_noise else ())
    out["significant"] = [k for k in SYSTEMATIC + DESCRIPTIVE
                          if out[k] and out[k]["significant"] and k in counted]
    out["reported_only"] = [k for k in DESCRIPTIVE
                            if out[k] and out[k]["significant"] and k not in counted]
    return out


def describe(s: dict, unit: str) -> str:
    """One sentence per significant signature, each with its number."""
    parts = []
    cp = s.get("change_point")
    if cp and cp["significant"]:
        if cp["gradual"]:
            parts.append(f"the residual trends with time (a linear trend fits the command means "
                         f"better, R^2 {cp['block_r2_trend']:.2f}, than a step, R^2 "
                         f"{cp['block_r2_step']:.2f}; permutation p = {cp['p']:.3g})")
        else:
            parts.append(f"a change point at t = {cp['t_s']:.1f} s (after command "
                         f"{cp['after_command']} of {cp['n_commands']}): the residual's mean "
                         f"shifts by {cp['shift']:.3g} {unit}, a step that explains "
                         f"{100 * cp['step_share']:.0f} % of its variance (permutation p = "
                         f"{cp['p']:.3g}); the robot may have been knocked or remounted: split "
                         f"the log at t = {cp['t_s']:.1f} s and fit each part")
    per = s.get("periodicity")
    if per and per["significant"]:
        parts.append(f"periodic in time with period {per['period_s']:.3g} s "
                     f"({per['cycles_in_log']:.1f} cycles in the log, strongest in "
                     f"{per['component']}; Lomb-Scargle peak power {per['peak_power']:.1f}, "
                     f"false-alarm probability {per['p']:.3g} by block permutation), e.g. a "
                     "supply pulsation or another periodic disturbance")
    dep = s.get("dependence")
    if dep and dep["significant"]:
        top = [d for d in dep["strongest"] if d["p_bonferroni"] < ALPHA]
        parts.append("the residual depends on " + "; ".join(
            f"{d['feature']} ({d['component']}, r = {d['r']:+.2f}, Bonferroni p = "
            f"{d['p_bonferroni']:.2g})" for d in top))
    het = s.get("heteroscedasticity")
    if het and het["significant"]:
        parts.append(f"its magnitude {'grows' if het['spearman_rho'] > 0 else 'falls'} with "
                     f"|command| (Spearman rho = {het['spearman_rho']:+.2f}, p = {het['p']:.2g}; "
                     f"RMS {het['rms_ratio_top_vs_bottom_third']:.2f} x in the top third of "
                     "|command| vs. the bottom third)")
    wr = s.get("worst_region")
    if wr and wr["significant"]:
        rg = ", ".join(f"{k} in [{a:.3g}, {b:.3g}]" for k, (a, b) in wr["ranges"].items())
        parts.append(f"the worst region of the workspace is {wr['point']} {rg} {wr['unit']}: "
                     f"RMS {wr['rms']:.3g} {unit}, {wr['ratio_to_log']:.2f} x the log's "
                     f"(Mann-Whitney p = {wr['p']:.2g}, Bonferroni)")
    return "; ".join(parts)


def _rms(r, mask):
    return float(np.sqrt(np.mean(np.sum(r[mask]**2, axis=1)))) if mask.any() else float("nan")


def _pct(ci):
    return f"{100 * ci[0]:+.0f} ... {100 * ci[1]:+.0f} %"


def assess(residual, blocks, held, t, u, floor: float, candidates: dict | None = None, *,
           unit: str = "mm", names=None, command_names=None, extra=None, position=None,
           position_name: str = "", seed: int = 0) -> dict:
    """The verdict (module docstring): {kind, effects, remaining_over_floor, text, test, ...}."""
    r = np.asarray(residual, float).reshape(len(residual), -1)
    cands = {k: np.asarray(v, float).reshape(len(v), -1) for k, v in (candidates or {}).items()}
    held, blocks = np.asarray(held, bool), np.asarray(blocks)
    fl = float(floor) if floor is not None and np.isfinite(floor) and floor > 0 else float("nan")
    base = _rms(r, held)

    def over(x):
        return x / fl if np.isfinite(fl) else float("nan")

    kw = dict(names=names, command_names=command_names, extra=extra, position=position,
              position_name=position_name, unit=unit)
    imps = improvements(r, cands, blocks, held, seed=seed)
    order = list(cands)
    ranking = {k: {"improvement_ci95": v["ci95"], "significant": v["significant"]}
               for k, v in imps.items()}
    decided, diff_ci = None, None
    if len(order) >= 2 and imps[order[0]]["boot"] is not None:
        dd = imps[order[0]]["boot"] - imps[order[1]]["boot"]
        diff_ci = [float(v) for v in np.percentile(dd, [2.5, 97.5])]
        decided = not (diff_ci[0] <= 0 <= diff_ci[1])
    s_base = structure(r, blocks, t, u, above_noise=not over(base) <= WITHIN, **kw)
    sig = [k for k in order if imps[k]["significant"]]
    doc = {"test": TEST, "baseline_heldout": base, "floor": fl,
           "baseline_over_floor": over(base), "ranking_decided": decided,
           "top_two": order[:2] if len(order) >= 2 else None,
           "top_two_difference_ci95": diff_ci, "structure_of": "current model",
           "structure": s_base}
    undecided = ""
    if decided is False and (imps[order[0]]["significant"] or imps[order[1]]["significant"]):
        undecided = (f" The ranking is undecided between {order[0]} and {order[1]}: their "
                     f"improvements differ by {_pct(diff_ci)} (95 % CI).")
    if over(base) <= WITHIN and not s_base["significant"]:
        doc.update(kind="explained", effects=[], remaining_over_floor=over(base), text=(
            f"Nothing to add: the current model's held-out error {base:.3g} {unit} is "
            f"{over(base):.2f} x the noise floor {fl:.3g} {unit}, and its residual shows no "
            "significant structure (change point, period, dependence on the commands)."))
        return {"verdict": doc, "ranking": ranking}
    if not sig:
        best = max(order, key=lambda k: imps[k]["improvement"]) if order else None
        desc = describe(s_base, unit) or "no significant structure"
        lead = (f"within the noise ({over(base):.2f} x the floor) but structured"
                if over(base) <= WITHIN else f"{over(base):.2f} x the noise floor"
                if np.isfinite(fl) else f"{base:.3g} {unit} held out")
        doc.update(kind="unexplained", effects=[], remaining_over_floor=over(base), text=(
            f"No candidate removes a significant share of the residual ({lead})"
            + (f"; the best, {best}, changes held-out error by "
               f"{100 * imps[best]['improvement']:+.0f} % (95 % CI "
               f"{_pct(imps[best]['ci95'])})" if best else "")
            + f". Remaining structure: {desc}." + undecided))
        return {"verdict": doc, "ranking": ranking}
    top = sig[0]
    rt = _rms(cands[top], held)
    s_top = structure(cands[top], blocks, t, u, above_noise=not over(rt) <= WITHIN, **kw)
    doc.update(structure_of=f"current model + {top}", structure=s_top,
               structure_current_model=s_base)
    ci = imps[top]["ci95"]
    head = (f"{top} lowers held-out error {base:.3g} -> {rt:.3g} {unit} "
            f"({100 * imps[top]['improvement']:.0f} %, 95 % CI {_pct(ci)})")
    if over(rt) <= WITHIN or (imps[top]["improvement"] >= EXPLAINS and not s_top["significant"]):
        eff = [top] + ([order[1]] if decided is False and order[1] != top
                       and order[1] in sig else [])
        doc.update(kind="effect", effects=eff, remaining_over_floor=over(rt), text=(
            f"{top} explains the residual: {head}"
            + (f", {over(rt):.2f} x the noise floor" if np.isfinite(fl) else "")
            + ("" if s_top["significant"] else "; no significant structure remains") + "."
            + undecided))
        return {"verdict": doc, "ranking": ranking}
    desc = describe(s_top, unit) or ("no significant structure, but the remaining error is "
                                     f"{over(rt):.2f} x the noise floor")
    doc.update(kind="partial", effects=sig, remaining_over_floor=over(rt), text=(
        f"{top} helps but does not explain everything: {head}, "
        + (f"{over(rt):.2f} x the noise floor" if np.isfinite(fl) else "")
        + (f"; also helping: {', '.join(sig[1:])}" if len(sig) > 1 else "")
        + f". Remaining structure (with {top}): {desc}." + undecided))
    return {"verdict": doc, "ranking": ranking}


def _json(x):
    if isinstance(x, dict):
        return {k: _json(v) for k, v in x.items() if k != "boot"}
    if isinstance(x, (list, tuple)):
        return [_json(v) for v in x]
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return None if not np.isfinite(x) else round(float(x), 6)
    return x


def attach(doc: dict, result: dict) -> dict:
    """Add ``verdict`` and each ranking row's ``improvement_ci95`` / ``improvement_significant``
    to a diagnose document (in place; returns it)."""
    for row in doc.get("ranking", []):
        r = result["ranking"].get(row["effect"])
        if r:
            row["improvement_ci95"] = _json(r["improvement_ci95"])
            row["improvement_significant"] = bool(r["significant"])
    v = _json(result["verdict"])
    doc["verdict"] = {k: v[k] for k in ("kind", "effects", "remaining_over_floor", "text")}
    doc["verdict"].update({k: x for k, x in v.items() if k not in doc["verdict"]})
    return doc


def ranking_rows(doc: dict) -> list[dict]:
    """The ranking with the interval as text, for an HTML table."""
    out = []
    for r in doc.get("ranking", []):
        ci = r.get("improvement_ci95")
        out.append({**r, "improvement_ci95": _pct(ci) if ci else "",
                    "significant": "yes" if r.get("improvement_significant") else "no"})
    return out


RANKING_COLUMNS = ["effect", "heldout_rmse_mm", "improvement", "improvement_ci95", "significant",
                   "evidence"]


def html_section(doc: dict) -> tuple[str, str]:
    """("verdict", html) for the top of a diagnose report."""
    v = doc.get("verdict")
    if not v:
        return "verdict", "<p>no verdict</p>"
    ro = v.get("remaining_over_floor")
    return "verdict", (f"<p><b>{html.escape(v['kind'])}</b>"
                       + (f" (remaining error {ro:.2f} x the noise floor)" if ro is not None
                          else "") + f"</p><p>{html.escape(v['text'])}</p>"
                       f"<p><small>{html.escape(v.get('test', ''))}</small></p>")


__all__ = ["assess", "attach", "improvements", "structure", "describe", "change_point",
           "periodicity", "dependence", "heteroscedasticity", "worst_region", "ls_power",
           "html_section", "ranking_rows", "RANKING_COLUMNS", "TEST", "ALPHA"]
