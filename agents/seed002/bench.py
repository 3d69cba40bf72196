"""Seed 002 benchmark (``python -m softenvs.agents.bench seed002 [--quick] [--json F]``).

On the simulated rig (``rig.EFFECTS``: compliance, clearance, quantization, payload):

1. Table I: GRU + Conv1D, LSTM + Conv1D and MLP 128-64-32-8 inverse models trained on 100
   manipulability-guided samples (20 under each of 0, 50, 100, 200, 300 g), tested on 70 uniform
   samples under 150 g: acc % and loss (pwm^2) as read in ``rig.paper_accuracy`` (mean over
   ``n_seeds`` model seeds); the forward GRU's test RMSE (mm).
2. Tables II/III: triangle T1 and circle T2 (100 points) under 0 g and 250 g (a load absent from
   training), the learned GRU inverse model vs the analytic eq. (4), RMSE (mm; mean of ``reps``
   repetitions with fresh sensor noise), the analytic one also after its best constant offset;
   repeatability = the std over repetitions of the mean x / y position; the GRU without the load
   feature as an ablation.
3. Fig. 13: T1 under actual loads {0, 150, 300} g with the load input varied 0-300 g, and why
   the ratio differs here (``wrong_load_diagnostics``; the same study for a GRU trained on
   uniform data, which covers T1; README "Wrong-load study").
4. Fig. 7(f): 0 g, two-input GRU (X, Y) -> angles, 20 manipulability samples vs 20 and 25
   uniform ones (and 100 uniform), acc % on 40 uniform test samples, mean over ``n_seeds`` data
   seeds; and the coverage of the low-manipulability quarter of the PWM square (``rig
   .guided_coverage``, us).

Paper values are quoted from seed 002 (Tables I-III, the text of Sec. III-C and IV-B).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from softenvs.robots.scissor_dtpm.synth import synth

from .model import LearnedKinematics
from .rig import (EFFECTS, analytic_pwm, collect, guided_coverage, offset_rmse_mm,
                  paper_accuracy, rmse_mm, track, trajectory)

PAPER_T1 = {"mlp": (99.4, 35.48), "lstm": (99.5, 20.18), "gru": (99.7, 18.95)}
PAPER_T1_SD = {"mlp": 0.26, "lstm": 0.27, "gru": 0.21}  # "acc (mean +- SD)"
PAPER_T2 = {("T1", 0): 6.58, ("T1", 250): 8.86, ("T2", 0): 11.46, ("T2", 250): 10.21}
PAPER_T3 = {("T1", 0): (37.34, 10.15), ("T1", 250): (55.71, 11.64),
            ("T2", 0): (42.13, 12.86), ("T2", 250): (62.21, 16.04)}
PAPER_REPEAT = {("T1", 0): (0.65, 0.91), ("T1", 250): (0.58, 0.86),
                ("T2", 0): (0.98, 1.58), ("T2", 250): (0.69, 0.68)}
PAPER_WRONG_300 = 22.0      # "when the input error reaches 300 g, the error increases to ~22 mm"
PAPER_WRONG_RATIO = 3.0     # "nearly three times the RMSE of the correct input"
PAPER_UNIFORM_100 = 99.4    # Fig. 7(d): uniform distribution, 100 samples
NAMES = {"gru": "GRU+Conv1D", "lstm": "LSTM+Conv1D", "mlp": "MLP 128-64-32-8"}


@dataclass
class Config002:
    epochs: int = 800
    n_seeds: int = 3
    reps: int = 5
    n_points: int = 100
    wrong_actual: tuple = (0, 150, 300)
    wrong_inputs: tuple = (0, 50, 100, 150, 200, 250, 300)
    dist_seeds: int = 5
    n_per_load: int = 20
    n_test: int = 70
    n_test0: int = 40
    dist_cases: tuple = (("manipulability", 20), ("uniform", 20), ("uniform", 25),
                         ("uniform", 100))
    seed: int = 0

    @classmethod
    def quick(cls, seed: int = 0) -> "Config002":
        return cls(epochs=300, n_seeds=1, reps=1, n_points=60, wrong_actual=(0, 300),
                   wrong_inputs=(0, 150, 300), dist_seeds=2, seed=seed)


def _row(method, setting, metric, ours, paper=None):
    return {"method": method, "setting": setting, "metric": metric,
            "ours": None if ours is None else float(ours),
            "paper": None if paper is None else float(paper)}


def robust_synth(n: int, seed: int, **kw):
    """``synth`` with the next data seeds (seed + 10007 k) tried when the simulator meets a
    command without static equilibrium (synth has no per-sample fallback)."""
    for k in range(5):
        try:
            return synth(n, seed + 10007 * k, **kw)
        except RuntimeError:
            continue
    raise RuntimeError(f"synth failed for 5 seeds from {seed}")


def training_set(seed: int, n_per_load: int = 20):
    """The paper's training set: 20 manipulability-guided samples under each of 0, 50, 100,
    200 and 300 g (the synthesiser's 150 g block is left out)."""
    log = robust_synth(6 * n_per_load, seed, effects=EFFECTS, sampling="manipulability")
    keep = np.abs(log.channels["load_g"] - 150.0) > 20.0
    return log, keep


def wrong_load_rows(ik, method: str, tg, cfg: Config002, paper: bool) -> list[dict]:
    """Fig. 13 rows for inverse model ``ik``: T1 RMSE (mm) under each actual load with each
    load input (g), and per actual load the 300 g-error RMSE and its ratio to the correct one."""
    rows = []
    for actual in cfg.wrong_actual:
        res = {}
        for inp in cfg.wrong_inputs:
            res[inp] = rmse_mm(track(ik.predict_pwm(tg, inp), actual, seed=cfg.seed + 2000), tg)
            rows.append(_row(method, f"T1 actual {actual} g, input {inp} g", "rmse_mm",
                             res[inp]))
        far = max(cfg.wrong_inputs, key=lambda i: abs(i - actual))
        if abs(far - actual) == 300:
            rows.append(_row(method, f"T1 actual {actual} g, input {far} g", "rmse_mm "
                             "(300 g input error)", res[far], PAPER_WRONG_300 if paper else None))
            rows.append(_row(method, f"T1 actual {actual} g", "rmse ratio wrong(300 g)/"
                             "correct", res[far] / res[actual],
                             PAPER_WRONG_RATIO if paper else None))
    return rows


def t1_region(xy_mm) -> np.ndarray:
    """Mask of points (n, 2) mm inside T1's bounding box grown by 100 mm (the workspace the
    wrong-load study tracks in)."""
    xy = np.asarray(xy_mm, float)
    return (xy[:, 0] > -103) & (xy[:, 0] < 497) & (xy[:, 1] > 1000) & (xy[:, 1] < 1400)


def wrong_load_diagnostics(ik, tg, log, keep, seed: int, phys: bool = True) -> dict:
    """Why the wrong-load ratio is what it is (noise-free tracks): the platform shift 0 -> 300 g
    for the same (eq. 4) PWMs along ``tg`` (the error a load-aware model must make with a 300 g
    wrong input), the GRU's PWM change when its load input goes 0 -> 300 g (us) and the
    platform motion it causes under one actual load (mm), and how many training samples lie in
    T1's region (``phys=False``: without the model-independent shift rows).
    Returns {key: (method, setting, metric, value)}."""
    U0, U3 = ik.predict_pwm(tg, 0.0), ik.predict_pwm(tg, 300.0)
    d_net = track(U3, 0.0, seed=seed, noise=False) - track(U0, 0.0, seed=seed, noise=False)
    xy = ik.arrays_from_log(log)[0][keep, :2]
    rms = lambda d: float(np.sqrt(np.nanmean(np.sum(d ** 2, axis=1))))  # noqa: E731
    out = {}
    if phys:
        U = analytic_pwm(tg)
        d = track(U, 300.0, seed=seed, noise=False) - track(U, 0.0, seed=seed, noise=False)
        out["phys"] = ("simulator", "T1, same PWMs, 0 g vs 300 g", "platform shift rms_mm",
                       rms(d))
        out["phys_y"] = ("simulator", "T1, same PWMs, 0 g vs 300 g",
                         "platform shift mean_y_mm", float(np.nanmean(d[:, 1])))
    return out | {
        "pwm": ("GRU+Conv1D", "T1, load input 0 vs 300 g", "pwm change rms_us",
                float(np.sqrt(np.mean((U3 - U0) ** 2)))),
        "net": ("GRU+Conv1D", "T1, load input 0 vs 300 g, actual 0 g",
                "platform shift rms_mm", rms(d_net)),
        "net_y": ("GRU+Conv1D", "T1, load input 0 vs 300 g, actual 0 g",
                  "platform shift mean_y_mm", float(np.nanmean(d_net[:, 1]))),
        "cover": ("dataset", f"{int(keep.sum())} training samples", "in T1 region (count)",
                  float(t1_region(xy).sum())),
    }


def run(quick: bool = False, seed: int = 0, verbose: bool = False, note=print,
        cfg: Config002 | None = None) -> list[dict]:
    """The benchmark rows ({method, setting, metric, ours, paper}); ``cfg`` overrides the
    quick/full configuration."""
    if cfg is None:
        cfg = Config002.quick(seed) if quick else Config002(seed=seed)
    rows: list[dict] = []
    t0 = time.time()
    log, keep = training_set(cfg.seed, cfg.n_per_load)
    rng = np.random.default_rng(cfg.seed + 100)
    th_te, xy_te, m_te = collect(rng.integers(1100, 1701, (cfg.n_test, 2)).astype(float), 150.0,
                                 seed=cfg.seed + 101)
    note(f"seed002: data in {time.time() - t0:.0f} s")

    def fit(arch, direction="inverse", use_load=True, s=0):
        est = LearnedKinematics(arch=arch, direction=direction, use_load=use_load,
                                epochs=cfg.epochs, random_state=cfg.seed + s, verbose=verbose)
        X, y = est.arrays_from_log(log)
        return est.fit(X[keep], y[keep])

    # ---- Table I
    models = {}
    for arch in ("mlp", "lstm", "gru"):
        accs, losses = [], []
        for s in range(cfg.n_seeds):
            est = fit(arch, s=s)
            models.setdefault(arch, est)
            a, lo = paper_accuracy(th_te, est.predict(np.column_stack([xy_te, m_te])))
            accs.append(a)
            losses.append(lo)
        rows.append(_row(NAMES[arch], f"inverse, test {len(m_te)} @ 150 g", "acc_%",
                         np.mean(accs), PAPER_T1[arch][0]))
        if cfg.n_seeds > 1:
            rows.append(_row(NAMES[arch], f"inverse, test {len(m_te)} @ 150 g", "acc_sd_%",
                             np.std(accs), PAPER_T1_SD[arch]))
        rows.append(_row(NAMES[arch], f"inverse, test {len(m_te)} @ 150 g", "loss_pwm2",
                         np.mean(losses), PAPER_T1[arch][1]))
    fwd = fit("gru", direction="forward")
    pf = fwd.predict(np.column_stack([th_te, m_te]))
    rows.append(_row("GRU+Conv1D forward", f"test {len(m_te)} @ 150 g", "rmse_mm",
                     rmse_mm(pf, xy_te)))
    note(f"seed002: Table I in {time.time() - t0:.0f} s")

    # ---- Tables II/III and the no-load ablation
    gru = models["gru"]
    noload = fit("gru", use_load=False)
    for T in ("T1", "T2"):
        tg = trajectory(T, cfg.n_points)
        for L in (0, 250):
            setting = f"{T} @ {L} g"
            runs = {"gru": [], "ana": [], "noload": []}
            for r in range(cfg.reps):
                sd = cfg.seed + 1000 + 17 * r
                runs["gru"].append(track(gru.predict_pwm(tg, L), L, seed=sd))
                runs["ana"].append(track(analytic_pwm(tg), L, seed=sd))
                if r == 0:
                    runs["noload"].append(track(noload.predict_pwm(tg), L, seed=sd))
            rows.append(_row("GRU+Conv1D (learned)", setting, "rmse_mm",
                             np.mean([rmse_mm(P, tg) for P in runs["gru"]]), PAPER_T2[(T, L)]))
            if cfg.reps > 1:
                sd_xy = np.array([P - tg for P in runs["gru"]]).std(axis=0).mean(0)
                for k, ax in enumerate("xy"):
                    rows.append(_row("GRU+Conv1D (learned)", setting,
                                     f"repeatability_{ax}_mm", sd_xy[k],
                                     PAPER_REPEAT[(T, L)][k]))
            rows.append(_row("Analytic eq. (4)", setting, "rmse_mm",
                             np.mean([rmse_mm(P, tg) for P in runs["ana"]]), PAPER_T3[(T, L)][0]))
            rows.append(_row("Analytic eq. (4) + best offset", setting, "rmse_mm",
                             np.mean([offset_rmse_mm(P, tg) for P in runs["ana"]]),
                             PAPER_T3[(T, L)][1]))
            rows.append(_row("GRU+Conv1D without load input", setting, "rmse_mm",
                             rmse_mm(runs["noload"][0], tg)))
    note(f"seed002: trajectories in {time.time() - t0:.0f} s")

    # ---- Fig. 13: wrong load input (+ why: diagnostics, and a GRU on uniform data)
    tg = trajectory("T1", cfg.n_points)
    rows += wrong_load_rows(gru, "GRU+Conv1D", tg, cfg, paper=True)
    for v in wrong_load_diagnostics(gru, tg, log, keep, cfg.seed + 2100).values():
        rows.append(_row(*v[:3], v[3]))
    ulog = robust_synth(6 * cfg.n_per_load, cfg.seed + 400, effects=EFFECTS, sampling="uniform")
    uni = LearnedKinematics(arch="gru", epochs=cfg.epochs, random_state=cfg.seed)
    Xu, yu = uni.arrays_from_log(ulog)
    ukeep = np.abs(Xu[:, 2] - 150.0) > 20.0
    uni.fit(Xu[ukeep], yu[ukeep])
    label = "GRU+Conv1D, uniform training data"
    rows += wrong_load_rows(uni, label, tg, cfg, paper=False)
    for v in wrong_load_diagnostics(uni, tg, ulog, ukeep, cfg.seed + 2100, phys=False).values():
        rows.append(_row(label if v[0] != "dataset" else "dataset, uniform", *v[1:3], v[3]))
    note(f"seed002: wrong-load study in {time.time() - t0:.0f} s")

    # ---- Fig. 7(f): dataset distribution at 0 g
    nopay = {k: v for k, v in EFFECTS.items() if k != "payload"}
    rng = np.random.default_rng(cfg.seed + 300)
    th0, xy0, _ = collect(rng.integers(1100, 1701, (cfg.n_test0, 2)).astype(float), 0.0,
                          effects=nopay, seed=cfg.seed + 301)
    for sampling, n in cfg.dist_cases:
        accs, cov = [], []
        for s in range(cfg.dist_seeds):
            lg = robust_synth(n, cfg.seed + 500 + s, effects=nopay, sampling=sampling)
            est = LearnedKinematics(arch="gru", use_load=False, epochs=cfg.epochs,
                                    random_state=cfg.seed + s).fit(lg)
            accs.append(paper_accuracy(th0, est.predict(xy0))[0])
            cov.append(guided_coverage(lg.u))
        setting = f"0 g, {n} {sampling} samples, test {len(xy0)} uniform"
        rows.append(_row("GRU+Conv1D (X, Y)", setting, "acc_%", np.mean(accs),
                         PAPER_UNIFORM_100 if (sampling, n) == ("uniform", 100) else None))
        rows.append(_row("dataset", f"{n} {sampling} samples", "low-w coverage_us",
                         np.mean(cov)))
    note(f"seed002: distribution study in {time.time() - t0:.0f} s")
    return rows


def bench(cfg, verbose: bool) -> list[dict]:
    """Entry of softenvs.agents.bench: ``cfg`` is its Config (softenvs.agents.benchkit); quick when its
    n_train is below the full default."""
    from softenvs.agents.benchkit import is_quick, note

    return run(quick=is_quick(cfg), seed=cfg.seed, verbose=verbose, note=note)


__all__ = ["bench", "run", "Config002", "training_set", "robust_synth"]
