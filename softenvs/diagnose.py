"""Diagnosis: which physical effect does the current model miss?

1. Fit the current model (nominal if none) on the training commands.
2. Check the data: finite values, regular timestamps, excitation of every chamber, and command
   alignment (how many samples after a command change the measured motion peaks).
3. Residual signatures of every candidate effect (shared/EFFECTS.md): the share of the residual
   variance that a regressor built from the log's own commands and timing explains (loading vs.
   unloading direction, the other segment's bending moment, decay within holds, elapsed time,
   first sample after a change, magnitude nonlinearity, which chamber is active, the regulator
   grid), plus residual autocorrelation and residual-input cross-correlation with 95 % bands.
   These use the log alone, not our simulator's parameterisation.
4. Add each candidate, fit its parameters together with the stiffness and gain of every segment
   (geometry and mounting stay at the current model's values), measure the held-out error.
5. Rank by the held-out error removed, averaged over sample classes (first sample after a
   change, second, third, settled) less the worst class's rise, so that an effect which only
   trades one class's error for another's does not outrank one that lowers them all; ``improvement`` stays the plain
   fractional fall of the held-out RMS error. The evidence sentence quotes the signature.
6. Verdict (softenvs.verdict): explained / effect / partial / unexplained, each candidate's
   improvement with a block-bootstrap 95 % interval, and the remaining residual's structure.
7. Before a verdict says ``partial``, the top candidate is refitted with every nominal parameter
   free, from the current model's values and from the robot's own (the better training fit is
   kept): a baseline fitted without the effect bends geometry and mounting to absorb it (a
   hidden chamber asymmetry drives the connector length to its bound), and step 4's fit cannot
   undo that. The verdict is then taken on that refit (``verdict.full_refit``; the top ranking
   row's ``full_refit``); the ranking keeps step 4's numbers.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from . import verdict
from .effects import REGISTRY, registry_for
from .fit import Calibrator, FitResult, noise_floor_mm, rmse, start_from
from .logs import Log
from .parallel import drive, drive_many, map_unordered

def candidates_for(robot) -> list[str]:
    """The effects diagnose can try on ``robot``: its kind's registry (built-in and plugin
    effects), less those the robot cannot carry (``Effect.requires``)."""
    return [n for n, c in registry_for(robot.kind).items() if c.requires(robot)]


def moments(u: np.ndarray, robot) -> np.ndarray:
    """Per-segment 2D bending command sum_j p_j d_j (N, n_seg, 2), bar."""
    return np.stack([u[:, 3 * s:3 * s + 3] @ robot.chamber_directions(s)
                     for s in range(robot.n_segments)], axis=1)


@dataclass
class SignatureView:
    """What an effect's ``signature`` builds its regressor from: a log's commands and timing.

    u (N, nu) commands (bar); t (N,) s; dt median sample period (s); since (N,) samples since
    the command changed; moments (N, 2 n_seg) bending moments sum_j p_j d_j (bar); step (N,
    2 n_seg) the last change of the moments; direction: step normalised per row; n_segments."""

    u: np.ndarray
    t: np.ndarray
    dt: float
    since: np.ndarray
    moments: np.ndarray
    step: np.ndarray
    direction: np.ndarray
    n_segments: int

    @classmethod
    def of(cls, log: Log, robot) -> "SignatureView":
        u = log.u
        N = len(log)
        m = moments(u, robot).reshape(N, -1)
        idx = log.command_index()
        starts = np.r_[0, np.nonzero(np.diff(idx))[0] + 1]
        prev = np.zeros_like(u)
        for a, b in zip(starts[1:], np.r_[starts[2:], N]):
            prev[a:b] = u[a - 1]
        step = m - moments(prev, robot).reshape(N, -1)
        dirn = step / np.maximum(np.linalg.norm(step, axis=1, keepdims=True), 1e-9)
        dt = np.median(np.diff(log.t)) if N > 1 else 0.5
        return cls(u, log.t, float(dt), log.samples_since_change(), m, step, dirn,
                   robot.n_segments)


def _explained(res: np.ndarray, X: np.ndarray, base: np.ndarray | None = None) -> float:
    """Share of residual variance explained by X beyond the regressors in base (LS, intercept)."""
    def fitted_ss(A):
        A = np.column_stack([np.ones(len(res)), A])
        coef, *_ = np.linalg.lstsq(A, res, rcond=None)
        r = res - A @ coef
        return float(np.sum(r**2))
    tot = float(np.sum((res - res.mean(axis=0))**2))
    if tot <= 0:
        return 0.0
    b = fitted_ss(base) if base is not None else tot
    x = fitted_ss(X if base is None else np.column_stack([base, X]))
    return max(0.0, (b - x) / tot)


#: relative size (of the parameter's range) of the step the generic signature takes
RESPONSE_STEP = 0.05


def response_signature(cls, log: Log, base: FitResult, mask: np.ndarray) -> float:
    """Generic residual signature of an effect that brings none (``Effect.signature`` None):
    the share of the baseline residual's variance (training samples) that a linear combination
    of the effect's own first-order responses explains. One response per fitted parameter
    element: the replayed tip positions with the effect added to the baseline model at its fit
    start, that element moved by ``RESPONSE_STEP`` of its range, minus those of the baseline
    (measurement frame, mm); one amplitude per response over every channel (the response is a
    whole-trajectory pattern), channel means removed. Model-based, unlike the log-only built-in
    signatures: it asks whether the residual looks like what this effect can produce."""
    from .replay import replay_static
    from .sim.simulator import Simulator

    robot = base.robot
    proto = cls(robot)
    start = {}
    for p in cls.params:
        v = p.fit_start if p.fit_start is not None else p.default
        start[p.name] = p.array(v, proto.values[p.name].shape)
    R = base.measurement.rotation()
    t0 = np.asarray(base.measurement.translation_m, float) * 1e3

    def replayed(effect):
        sim = Simulator(robot, [type(e)(robot, **e.to_dict()) for e in base.effects]
                        + ([effect] if effect is not None else []))
        pos, _ = replay_static(sim, log.t, log.u, base.equilibria)
        return pos @ R.T + t0

    ref = replayed(cls(robot, **start))
    cols = []
    for p in cls.params:
        if not p.fit or p.grid is not None:
            continue
        for j in range(start[p.name].size):
            v = {k: np.array(a, float) for k, a in start.items()}
            h = RESPONSE_STEP * (p.hi - p.lo)
            flat = v[p.name].reshape(-1)
            flat[j] = flat[j] + h if flat[j] + h <= p.hi else flat[j] - h
            v[p.name] = flat.reshape(start[p.name].shape)
            cols.append((replayed(cls(robot, **v)) - ref)[mask].reshape(int(mask.sum()), -1))
    res = base.residual(log)[mask].reshape(int(mask.sum()), -1)
    res = res - res.mean(axis=0)
    tot = float(np.sum(res**2))
    if not cols or tot <= 0:
        return 0.0
    A = np.column_stack([(c - c.mean(axis=0)).ravel() for c in cols])
    coef, *_ = np.linalg.lstsq(A, res.ravel(), rcond=None)
    return max(0.0, 1.0 - float(np.sum((res.ravel() - A @ coef) ** 2)) / tot)


def signatures(log: Log, robot, residual: np.ndarray, mask: np.ndarray,
               base: FitResult | None = None, names: list | None = None) -> dict[str, float]:
    """Residual variance share explained by each candidate's regressor (training samples):
    ``Effect.signature`` on the log (``signature_beyond``: "own_commands" counts only what it
    explains beyond a linear gain on the commands' moments, "minus_own_commands" its share less
    theirs), else ``response_signature`` (needs ``base``, the baseline fit; 0 without)."""
    view = SignatureView.of(log, robot)
    res = residual[mask].reshape(int(mask.sum()), -1)
    m_own = view.moments[mask]
    out = {}
    for name in (names if names is not None else candidates_for(robot)):
        cls = registry_for(robot.kind)[name]
        X = cls.signature(view)
        if X is None:
            out[name] = response_signature(cls, log, base, mask) if base is not None else 0.0
            continue
        X = np.asarray(X, float)[mask]
        if cls.signature_beyond == "minus_own_commands":
            out[name] = max(_explained(res, X, base=None) - _explained(res, m_own, None), 0.0)
        elif cls.signature_beyond == "own_commands":
            out[name] = _explained(res, X, base=m_own)
        else:
            out[name] = _explained(res, X)
    return out


def correlations(residual: np.ndarray, log: Log, max_lag: int = 20) -> dict:
    """Residual autocorrelation and residual / command-change cross-correlation, 95 % band."""
    r = np.linalg.norm(residual, axis=-1).mean(axis=1)
    r = r - r.mean()
    du = np.r_[0.0, np.linalg.norm(np.diff(log.u, axis=0), axis=1)]
    du = du - du.mean()
    n = len(r)
    den = np.sqrt(np.sum(r**2) * np.sum(du**2)) or 1.0
    ac = [float(np.sum(r[:n - k] * r[k:]) / (np.sum(r**2) or 1.0)) for k in range(max_lag + 1)]
    xc = [float(np.sum(du[:n - k] * r[k:]) / den) for k in range(max_lag + 1)]
    return {"lags": list(range(max_lag + 1)), "autocorrelation": ac, "cross_correlation": xc,
            "band95": float(1.96 / np.sqrt(n))}


def data_checks(log: Log, robot) -> dict:
    from .timestamps import entry as time_stamps_entry

    dt = np.diff(log.t)
    u = log.u
    active = (u > 0.05).mean(axis=0)
    P = log.positions()
    speed = np.r_[0, np.linalg.norm(np.diff(P, axis=0), axis=-1).mean(axis=1)]
    since = log.samples_since_change()
    prof = [float(speed[since == s].mean()) for s in range(min(6, since.max() + 1))
            if np.any(since == s)]
    return {
        "finite": bool(np.all(np.isfinite(P)) and np.all(np.isfinite(u))),
        "samples": len(log), "commands": int(log.command_index().max() + 1),
        "dt_median_s": float(np.median(dt)), "dt_jitter_s": float(np.std(dt)),
        "chamber_activity": active.round(3).tolist(),
        "unexcited_chambers": [int(i + 1) for i in np.nonzero(active < 0.02)[0]],
        "motion_by_samples_since_change_mm": prof,
        "motion_peak_lag_samples": int(np.argmax(prof)) if prof else 0,
        "time_stamps": time_stamps_entry(log),  # resolution, repeats, unevenness, --period
    }


def sample_classes(log: Log, held: np.ndarray) -> list[np.ndarray]:
    """Held-out sample masks by time since the command changed: 0, 1, 2 and >= 3 samples."""
    since = log.samples_since_change()
    out = [held & (since == k) for k in (0, 1, 2)] + [held & (since >= 3)]
    return [m for m in out if m.sum() >= 3]


def balanced_improvement(base: FitResult, fit: FitResult, log: Log, classes) -> float:
    """Mean over sample classes of the fractional fall of held-out RMS error, minus the worst
    class's rise.

    An effect that lowers the error of one class by raising another's (as hysteresis or drift
    do when they stand in for missing creep) scores below one that lowers every class, so a
    dominant missing effect does not hide a second one."""
    meas = log.positions()
    vals = []
    for m in classes:
        b = rmse(base.sim_pos[m] - meas[m])
        if b > 0:
            vals.append(1.0 - rmse(fit.sim_pos[m] - meas[m]) / b)
    return float(np.mean(vals) + min(0.0, min(vals))) if vals else 0.0


# least_squares ftol of the candidate fits (the baseline keeps 1e-7): their trust-region paths
# end in long zig-zags that lower the training cost by < 0.1 % over the last half of the steps
CANDIDATE_FTOL = 1e-5


# starts of the full refit that confirms a verdict's top candidate (module docstring, step 7)
FULL_STARTS = ("current model", "robot nominal")


def _fit_candidate(args):
    """One candidate fit (step 4) -> (name, FitResult); with a 9th element, a start of
    FULL_STARTS, the full refit of step 7 -> ((name, start), FitResult)."""
    log, env, robot, base_kw, name, train_fraction, warm, plugin_sources, *full = args
    from .plugins import ensure_loaded

    ensure_loaded(plugin_sources)  # a worker process starts without the caller's plugins
    fixed = dict(base_kw["effects"])
    # step 7's "robot nominal" start: Calibrator's defaults (scale 1, angle 0)
    start = None if full and full[0] == FULL_STARTS[1] else base_kw["start_nominal"]
    cal = Calibrator(log, env, robot, {**fixed, name: {}}, start_nominal=start,
                     train_fraction=train_fraction, max_nfev=200 if full else 80,
                     free_nominal=None if full else REGISTRY[name].refit_nominal, fixed=fixed,
                     warm=warm, ftol=CANDIDATE_FTOL)
    c0 = time.process_time()
    r = cal.fit()
    r.cpu_s = time.process_time() - c0
    return ((name, full[0]) if full else name), r


def _verdict(log: Log, base: FitResult, ranked: list, floor: float) -> dict:
    """softenvs.verdict on this loop's arrays; ranked: [(name, FitResult)] in ranking order.
    Residuals are (N, 3 n_tips) / sqrt(n_tips): their RMS is softenvs.fit.rmse (mm)."""
    meas = log.positions()
    k = meas.shape[1]

    def res(f):
        return (f.sim_pos - meas).reshape(len(log), -1) / np.sqrt(k)

    return verdict.assess(
        res(base), log.command_index(), ~base.train, log.t, log.u, floor,
        {n: res(f) for n, f in ranked}, unit="mm",
        names=[f"{r}_{a}" for r in log.roles for a in "xyz"], position=meas[:, -1],
        position_name=log.roles[-1])


def diagnose(log: Log, env: str, robot, model_effects: dict | None = None,
             start_nominal: dict | None = None, train_fraction: float = 0.8,
             processes: int = 2, progress=None, log_name: str = "",
             candidates: list | None = None, screen: int | None = None,
             ray: str | None = None, base: FitResult | None = None,
             floor: float | None = None, confirm: bool = True) -> tuple[dict, dict]:
    """Returns (the JSON document, extras for the report: fits and correlations).

    candidates: names to try (default: every candidate of the robot). screen: fit only the
    ``screen`` candidates whose residual signature (computed from the log, no fit) explains the
    most residual variance; the others are listed in ``considered`` as screened out. The
    document's ``verdict`` and ``ranking[i]["improvement_ci95"]`` come from softenvs.verdict.
    processes, ray: where the candidate fits run (softenvs.parallel.map_unordered: a pool of
    ``processes`` workers, or Ray tasks on "local" or a cluster's address). base: the current
    model already fitted to this log (a FitResult of ``model_effects`` with this
    ``train_fraction``), used as the baseline instead of refitting it. floor: the noise floor
    (mm) the verdict uses (default: noise_floor_mm(log), the document's ``noise_floor_mm``).
    confirm: refit a ``partial`` verdict's top candidate with every nominal parameter free and
    take the verdict on it (module docstring, step 7)."""
    steps = diagnose_steps(log, env, robot, model_effects, start_nominal, train_fraction,
                           progress, log_name, candidates, screen, base, floor, confirm)
    return drive(steps, lambda jobs: map_unordered(_fit_candidate, jobs, processes, ray=ray))


def diagnose_many(calls, processes: int = 2, ray: str | None = None,
                  progress=None) -> list[tuple[dict, dict]]:
    """Several independent diagnoses (one per log): calls are [(args, kwargs)] of
    ``diagnose_steps``. Each baseline is fitted here in turn, then every (log, candidate) fit goes
    to softenvs.parallel at once (a cluster runs them all together); each diagnosis is the one
    ``diagnose`` gives. progress(done, total, label). Returns [(doc, extras)] in calls' order."""
    steps = [diagnose_steps(*args, **kwargs) for args, kwargs in calls]
    jobs = []
    for i, s in enumerate(steps):
        if progress:
            progress(i, None, f"fitting the current model of log {i + 1}/{len(steps)}")
        jobs.append(next(s))
    total = len(steps) + sum(map(len, jobs))

    def done(k, i, r):
        if progress:
            what = (f"+ {r[0]}" if isinstance(r[0], str)
                    else f"+ {r[0][0]}, every nominal parameter refitted")
            progress(min(len(steps) + k, total), total, f"log {i + 1}: fitted {what}")

    return drive_many(steps, jobs, _fit_candidate, processes, ray, done)


def diagnose_steps(log: Log, env: str, robot, model_effects: dict | None = None,
                   start_nominal: dict | None = None, train_fraction: float = 0.8,
                   progress=None, log_name: str = "", candidates: list | None = None,
                   screen: int | None = None, base: FitResult | None = None,
                   floor: float | None = None, confirm: bool = True):
    """``diagnose`` as steps (softenvs.parallel.drive): fits the baseline here, yields the
    candidate jobs (arguments of ``_fit_candidate``), is sent their results ((name, FitResult)
    pairs in any order, consumed as they come); when the verdict would be ``partial``, yields the
    top candidate's full refits (step 7) and is sent theirs; returns (doc, extras)."""
    known = candidates_for(robot)
    bad = [n for n in (candidates or []) if n not in known]
    if bad:
        raise ValueError(f"unknown candidate effect(s) {bad}; known: {known}")
    cands = [n for n in known if n not in (model_effects or {})
             and (candidates is None or n in candidates)]
    if progress:
        progress(0, len(cands) + 1, "fitting the current model")
    if base is None:
        base = Calibrator(log, env, robot, model_effects or {}, start_nominal=start_nominal,
                          train_fraction=train_fraction).fit()
    elif (sorted(e.name for e in base.effects) != sorted(model_effects or {})
          or len(base.sim_pos) != len(log)):
        raise ValueError("base: a fit of another model or log than the one diagnosed")
    res = base.residual(log)
    sig = signatures(log, robot, res, base.train, base)
    screened = []
    if screen is not None and 0 < screen < len(cands):
        order = sorted(cands, key=lambda n: -sig.get(n, 0.0))
        cands, screened = [n for n in cands if n in order[:screen]], order[screen:]
    base_kw = start_from(base)
    # each candidate's replays start their solves at the baseline's equilibria
    from .plugins import loaded_sources

    jobs = [(log, env, robot, base_kw, n, train_fraction, base.equilibria, loaded_sources())
            for n in cands]
    fits = {}

    def collect(it):
        for name, r in it:
            fits[name] = r
            if progress:
                progress(len(fits) + 1, len(cands) + 1, f"fitted + {name}")

    if progress:
        progress(1, len(cands) + 1, "fitting each candidate effect")
    collect((yield jobs))  # run by diagnose / diagnose_many (softenvs.parallel)
    log_floor = noise_floor_mm(log)
    floor = log_floor if floor is None else float(floor)
    b = base.heldout_rmse_mm
    classes = sample_classes(log, ~base.train)
    ranking, balanced = [], {}
    for n in cands:
        f = fits[n]
        imp = 1.0 - f.heldout_rmse_mm / b if b > 0 else 0.0
        balanced[n] = balanced_improvement(base, f, log, classes)
        ranking.append({"effect": n, "heldout_rmse_mm": round(f.heldout_rmse_mm, 4),
                        "improvement": round(imp, 4),
                        "evidence": f"{REGISTRY[n].description()}: this signature explains "
                                    f"{100 * sig.get(n, 0):.0f} % of the baseline residual "
                                    f"variance; adding it moves held-out error {b:.3f} -> "
                                    f"{f.heldout_rmse_mm:.3f} mm (class-balanced score "
                                    f"{100 * balanced[n]:+.0f} % over first, transient and "
                                    "settled samples)."})
    ranking.sort(key=lambda r: (-balanced[r["effect"]], r["heldout_rmse_mm"]))
    considered = []
    for pos, r in enumerate(ranking):
        n, sc = r["effect"], balanced[r["effect"]]
        if pos == 0 and sc > 0.05:
            why = "ranked first: lowers held-out error the most, in every class of samples"
        elif sc <= 0.02:
            why = ("ranked low: lowers held-out error by less than 2 % once sample classes are "
                   "balanced" + (" (it trades error between classes, standing in for another "
                                 "effect)" if r["improvement"] > 0.02 else ""))
        else:
            why = (f"ranked {pos + 1}: lowers held-out error by {100 * r['improvement']:.0f} % "
                   f"(class-balanced {100 * sc:.0f} %)")
        considered.append({"effect": n, "rank": pos + 1, "signature_share": round(sig.get(n, 0), 4),
                           "balanced_score": round(sc, 4), "why": why})
    for n in screened:
        considered.append({"effect": n, "rank": None, "signature_share": round(sig.get(n, 0), 4),
                           "why": f"screened out, not fitted: its signature explains "
                                  f"{100 * sig.get(n, 0):.0f} % of the residual variance, "
                                  f"below the {len(cands)} fitted"})
    for n in (model_effects or {}):
        considered.append({"effect": n, "rank": None, "why": "already in the model"})
    doc = {"env": env, "log": log_name, "baseline": {"heldout_rmse_mm": round(b, 4)},
           "noise_floor_mm": round(log_floor, 4), "ranking": ranking, "considered": considered}
    ranked = [(r["effect"], fits[r["effect"]]) for r in ranking]
    first = _verdict(log, base, ranked, floor)
    verdict.attach(doc, first)
    full = {}
    if confirm and doc["verdict"]["kind"] == "partial":  # step 7
        v1 = first["verdict"]
        names = [next(n for n, _ in ranked if first["ranking"][n]["significant"])]
        if v1["ranking_decided"] is False:  # undecided between the top two: confirm both
            names += [n for n in v1["top_two"] if n not in names]
        if progress:
            progress(len(cands) + 1, len(cands) + 1, f"refitting + {', '.join(names)} with "
                                                     "every nominal parameter free")
        refits = dict((yield [job + (start,) for job in jobs if job[4] in names
                              for start in FULL_STARTS]))
        notes = {}
        for n in names:
            start, f = min(((k[1], r) for k, r in refits.items() if k[0] == n),
                           key=lambda kf: kf[1].train_rmse_mm)
            used = bool(f.train_rmse_mm < fits[n].train_rmse_mm)
            if used:
                full[n] = f
            notes[n] = {"heldout_rmse_mm": round(f.heldout_rmse_mm, 4),
                        "improvement": round(1.0 - f.heldout_rmse_mm / b if b > 0 else 0.0, 4),
                        "start": start, "used_by_verdict": used}
            next(r for r in ranking if r["effect"] == n)["full_refit"] = notes[n]
        if full:
            second = _verdict(log, base, [(n, full.get(n, f)) for n, f in ranked], floor)
            second["ranking"] = first["ranking"]  # the ranking's intervals stay step 4's
            verdict.attach(doc, second)
            doc["verdict"]["text"] += (
                f" (Taken with {', '.join(full)} refitted with every nominal parameter free, "
                "geometry and mounting included, from the better of the current model's and the "
                "robot's nominal values.)")
        doc["verdict"]["full_refit"] = notes
    extras = {"base": base, "fits": fits, "full_refit": full, "signatures": sig,
              "correlations": correlations(res[base.train], log.subset(base.train)),
              "checks": data_checks(log, robot)}
    return doc, extras


def auto_floor_mm(log: Log, fit: FitResult) -> float:
    """Noise floor (mm) of an auto-calibration round: the smaller of noise_floor_mm(log) and
    the same estimate (late-in-hold sample-to-sample differences) on the current model's
    residual. Creep keeps the tips moving late in a hold and inflates the log's own estimate
    (0.186 mm against 0.087 mm of sensor noise in a 60-command creep log, seed 1); once the
    model carries creep its residual stops moving, and a second effect hidden under the inflated
    floor would otherwise be called ``explained``."""
    since = log.samples_since_change()
    k = np.nonzero(since[1:] >= 3)[0] + 1
    k = k[since[k - 1] >= 2]
    raw = noise_floor_mm(log)
    if len(k) < 5:
        return raw
    d = np.diff(fit.residual(log), axis=0)[k - 1]
    res = float(np.sqrt(np.mean(np.sum(d**2, axis=-1)) / 2))
    return min(raw, res) if np.isfinite(raw) else res


def auto_calibrate(log: Log, env: str, robot, effects: dict | None = None,
                   start_nominal: dict | None = None, train_fraction: float = 0.8,
                   progress=None, min_gain: float = 0.02, *, candidates: list | None = None,
                   screen: int | None = None, processes: int = 2, max_rounds: int | None = None,
                   ray: str | None = None):
    """Add effects one at a time, driven by the verdict (softenvs.autocal.forward_select): each
    round diagnoses the current model, stops at ``explained`` or ``unexplained``, else adds the
    verdict's top candidate when its improvement is significant (95 % CI lower bound > 0) and the
    full refit lowers held-out error by more than min_gain (fraction); after each addition, each
    earlier effect is refitted out once and dropped when the error rises by no more than min_gain
    (the backward step; the round's ``removed``).

    candidates / screen: as diagnose's (which effects each round may try). Returns (final
    FitResult, rounds: [softenvs.autocal.ROUND_KEYS], errors in mm). Each round's verdict uses
    auto_floor_mm (recorded as the round's ``noise_floor``) and is diagnose's without step 7's
    confirming refit: a round adds the top candidate whether it reads ``effect`` or ``partial``,
    and its own full refit follows."""
    from .autocal import forward_select
    from .fit import fit_model

    fit = fit_model(log, env, robot, effects or {}, start_nominal=start_nominal,
                    train_fraction=train_fraction, progress=progress)

    def diag(f):
        # f is the current model fitted to this log: the round's baseline, not refitted
        floor = auto_floor_mm(log, f)
        doc, _ = diagnose(log, env, robot, {e.name: e.to_dict() for e in f.effects},
                          train_fraction=train_fraction, processes=processes,
                          candidates=candidates, screen=screen, ray=ray, base=f, floor=floor,
                          confirm=False)  # the round's own full refit (fit_with) follows
        if floor < noise_floor_mm(log):  # the verdict was taken at the residual's floor
            doc["auto_floor_mm"] = round(floor, 4)
        return doc

    def fit_with(f, name):
        kw = start_from(f)
        kw["effects"][name] = {}
        return fit_model(log, env, robot, **kw, train_fraction=train_fraction,
                         progress=progress)

    def fit_without(f, name):
        kw = start_from(f)
        del kw["effects"][name]
        return fit_model(log, env, robot, **kw, train_fraction=train_fraction,
                         progress=progress)

    return forward_select(fit, diag, fit_with, lambda f: f.heldout_rmse_mm, min_gain=min_gain,
                          max_rounds=max_rounds, unit="mm", fit_without=fit_without)


__all__ = ["diagnose", "auto_calibrate", "auto_floor_mm", "signatures", "noise_floor_mm", "data_checks", "candidates_for",
           "FitResult", "rmse"]
