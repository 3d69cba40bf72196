"""Robot-agnostic calibrate / diagnose over measured *channels* (synth -> calibrate -> diagnose).

A robot joins through an adapter (``LoopAdapter``, one per robot folder, e.g.
``softenvs/robots/paul_segment/loop.py``) that replays a log's commands through its simulator
and returns the predicted channels (N, C) next to the measured ones (N, C), grouped into
``ChannelGroup``s of one unit each (e.g. tip position in mm, cord voltages in V).

Weighted residual and score. Each group g has a noise scale ``sigma_g`` in its unit (per axis /
per channel: the robot's nominal sensor noise, stated by the adapter). A residual e (N, C) is
normalised channel-wise by sigma_g and every group is given the same weight regardless of how
many channels it has::

    score = sqrt( mean_g [ mean_{samples n, channels c in g} (e_nc / sigma_g)^2 ] )

so ``score`` is an RMS error in units of the sensor noise (a model that is right up to the noise
scores ~1) and millimetres and volts are comparable. ``least_squares`` minimises score^2 on the
training samples; diagnosis ranks candidates by the held-out score. Every group's held-out error
is also reported in its own unit: for a vector group (dim 3: positions) the RMS of the 3D error
norm over samples and points (as softenvs.fit.rmse), for a scalar group the RMS over samples and
channels.

Split. The adapter assigns every sample to a command block (e.g. a PAUL protocol point:
deflation + inflation row). The first ``round(train_fraction * n_blocks)`` blocks train, the rest
are held out: no sample of a held-out block is used in fitting (the simulator's state still runs
through the whole log, in order).

Parameters. The adapter's nominal parameters (always fitted) and every effect parameter with
``Param.fit`` True (from its ``fit_start``); configuration parameters (``fit=False``) keep their
value unless the effect gives a grid for them (``Param.grid``): then every combination of
grid values is fitted and the lowest training cost wins. A parameter declared ``Param.switch``
(a threshold, e.g. a stick/slip friction) makes the replay switch where a simulated quantity
crosses it, so the cost is piecewise constant in it and a finite-difference gradient is zero:
it is searched, not stepped. The adapter replays the log (``adapter.switch_values``) and the
effect reports the values the threshold was compared with (``Effect.switch_values``); the only
distinct outcomes lie between consecutive sorted values, so one trial per interval (its
midpoint, plus one below the smallest and one above the largest, within the bounds; values
within 1e-3 of the bound range of each other count as one) is scored
with the other parameters held, the lowest training cost wins (on a run of equal costs, the
middle trial), least squares
fits the rest, and the search is repeated at the fitted point (at most twice more) until the
choice holds. Such a parameter is reported with ``bracket``, the interval of the compared values
around it in which the cost does not change (no ci95), and flagged when it lies below every or
above every compared value (only a bound). Confidence intervals (95 %) come from
``mujoco.sysid.calculate_intervals`` on the Jacobian at the optimum; a parameter at a bound or
with an infinite interval is flagged as not identified by this log.

Noise floor. ``adapter.noise_floor(log)`` estimates each group's noise (same units as sigma_g)
from the log itself (scatter of repeated states); ``noise_floor_score`` is the score a model that
is exact up to that noise would reach.

Deterministic: no randomness; candidates are fitted in a fixed order (or in a fork pool whose
results are keyed by name) and ties rank by name.
"""

from __future__ import annotations

import abc

import itertools
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import OptimizeResult, least_squares

from .. import verdict
from ..effects.base import Effect
from ..parallel import drive, drive_many, map_unordered


@dataclass(frozen=True)
class NominalParam:
    """A nominal-model parameter: name, unit, bounds [lo, hi], fit start, what it means, and
    ``channels``: the command columns it acts through (softenvs.logcheck: they must move for a
    log to identify it; None: all of them)."""

    name: str
    unit: str
    lo: float
    hi: float
    start: float
    doc: str
    channels: tuple[int, ...] | None = None


@dataclass(frozen=True)
class ChannelGroup:
    """Channels of one unit. columns: indices into the (N, C) channel array. sigma: noise scale
    per channel in ``unit`` (the residual weight). dim: 3 for 3D points (columns x, y, z per
    point, reported as the RMS of the error norm), 1 for scalar channels."""

    name: str
    unit: str
    columns: tuple[int, ...]
    sigma: float
    dim: int = 1

    @property
    def key(self) -> str:
        return f"{self.name}_{self.unit}"


class LoopAdapter(abc.ABC):
    """What a robot provides to join the loop. Subclasses set the class attributes and methods.

    env_id, kind (effect registry kind), nominal (list of NominalParam), groups (list of
    ChannelGroup), primary (name of the position group reported as ``*_mm``). What the loop
    reads about each effect comes from its class: ``grids`` ({(effect, param): [values]} of the
    configuration parameters with a ``Param.grid``) and ``signature_text`` ({effect: sentence},
    ``Effect.description``).
    """

    env_id: str = ""
    kind: str = ""
    nominal: list = []
    groups: list = []
    primary: str = ""

    @property
    def grids(self) -> dict:
        from ..effects.base import registry_for

        return {(n, p.name): list(p.grid) for n, c in registry_for(self.kind).items()
                for p in c.params if p.grid is not None}

    @property
    def signature_text(self) -> dict:
        from ..effects.base import registry_for

        return {n: c.description() for n, c in registry_for(self.kind).items()}

    def candidates(self) -> list[str]:
        from ..effects.base import registry_for

        return sorted(registry_for(self.kind))

    def effect_class(self, name: str) -> type[Effect]:
        from ..effects.base import effect_class

        return effect_class(name, self.kind)

    def make_effect(self, name: str, values: dict) -> Effect:
        return self.effect_class(name)(self.base_robot(), **values)

    # to implement (abstract)
    @abc.abstractmethod
    def base_robot(self):
        """The robot's nominal spec (effects are built against it)."""

    @abc.abstractmethod
    def simulate(self, nominal_values: dict, effects: list[Effect], log) -> np.ndarray:
        """Replay the log's commands at its sample times: predicted channels (N, C)."""

    @abc.abstractmethod
    def measured(self, log) -> np.ndarray:
        """The log's measured channels (N, C), in the groups' units."""

    @abc.abstractmethod
    def blocks(self, log) -> np.ndarray:
        """Command-block index of every sample (N,): the split keeps blocks whole."""

    @abc.abstractmethod
    def noise_floor(self, log) -> dict:
        """Per-group noise estimate from the log {group key: value in its unit}."""

    def noise_floor_source(self, log) -> str:
        return "adapter estimate"

    def switch_values(self, nominal_values: dict, effects: list[Effect], log) -> dict:
        """{(effect name, param): values} the effects' switch parameters were compared with in
        a replay of ``log`` (Effect.switch_values). Here: one ``simulate`` on the instances
        given; an adapter whose replay runs copies of them (or caches) overrides this."""
        for e in effects:
            e.reset(np.random.default_rng(0))
        self.simulate(nominal_values, effects, log)
        return {(e.name, pn): np.asarray(v, float).ravel() for e in effects
                for pn, v in e.switch_values().items()}

    # model files, replay and compare (softenvs.loop.model); a robot without them gets a
    # one-line ValueError from the CLI
    def fitted_robot(self, nominal_values: dict):
        """The robot spec with the nominal parameter values applied (effects are built on it)."""
        raise ValueError(f"{self.env_id}: the loop adapter does not build fitted robots")

    def make_sim(self, nominal_values: dict, effects: list[Effect]):
        """The robot's simulator (what its env steps) with the fitted values and ``effects``
        (built on ``fitted_robot``): what ``gym.make(ID, model=FILE)`` runs."""
        raise ValueError(f"{self.env_id}: the loop adapter does not build simulators")

    def simulated_log(self, log, nominal_values: dict, effects: list[Effect]):
        """``log``'s commands and times replayed (``simulate``): a log of the robot's class whose
        measured channels are the simulated ones, what ``softenvs replay`` writes."""
        raise ValueError(f"{self.env_id}: the loop adapter cannot write simulated logs")

    def channel_names(self) -> list[str]:
        """A name per channel column, in the groups' order (e.g. tip_x, v1)."""
        n = max(c for g in self.groups for c in g.columns) + 1
        names = [f"ch{i}" for i in range(n)]
        for g in self.groups:
            for k, c in enumerate(g.columns):
                names[c] = (f"{g.name}{k // g.dim + 1}_{'xyz'[k % g.dim]}" if g.dim > 1
                            else f"{g.name}{k + 1}")
        return names

    def command_range(self):
        """The robot's physical command range (softenvs.logcheck.CommandRange, from its spec),
        which every loop command checks a log's commands against before any fit."""
        raise ValueError(f"{self.env_id}: the loop adapter states no command range")

    def check_log(self, log) -> None:
        """Raise ValueError (one line) if the log cannot be used with this adapter."""
        M = self.measured(log)
        if M.ndim != 2 or M.shape[0] < 4:
            raise ValueError(f"{self.env_id}: a log needs at least 4 samples, got {M.shape[0]}")
        if not np.all(np.isfinite(M)):
            raise ValueError(f"{self.env_id}: the log's measured channels contain NaN or inf")


# ----------------------------------------------------------------------------- scoring
def group_rmse(err: np.ndarray, g: ChannelGroup) -> float:
    """Error (n, C) -> RMS in the group's unit (3D norm for dim-3 groups)."""
    e = err[:, list(g.columns)]
    if e.size == 0:
        return float("nan")
    return float(np.sqrt(g.dim * np.mean(e**2)))


def score(err: np.ndarray, groups) -> float:
    """Weighted RMS error in noise units (module docstring)."""
    if len(err) == 0:
        return float("nan")
    return float(np.sqrt(np.mean([np.mean((err[:, list(g.columns)] / g.sigma) ** 2)
                                  for g in groups])))


def weighted_residual(err: np.ndarray, groups) -> np.ndarray:
    """Flat residual whose sum of squares is score(err)^2."""
    n, G = len(err), len(groups)
    return np.concatenate([(err[:, list(g.columns)] / g.sigma).ravel()
                           / np.sqrt(n * len(g.columns) * G) for g in groups])


def split_mask(log, adapter, train_fraction: float = 0.8) -> np.ndarray:
    """True for training samples: every sample of the first train_fraction of the blocks."""
    if not 0.1 <= train_fraction < 1.0:
        raise ValueError(f"train_fraction must be in [0.1, 1), got {train_fraction!r}")
    b = np.asarray(adapter.blocks(log))
    n_blocks = int(b.max()) + 1
    n_train = int(round(train_fraction * n_blocks))
    if n_train < 1 or n_train >= n_blocks:
        raise ValueError(f"{n_blocks} command blocks cannot be split {train_fraction:.2f} / "
                         f"{1 - train_fraction:.2f}; log more commands")
    return b < n_train


# ------------------------------------------------------------------------------ result
@dataclass
class CalibResult:
    env: str
    nominal: dict  # nominal parameter values
    effects: list  # fitted Effect instances
    params: dict  # key -> {value, unit, ci95, identified[, grid]}
    flags: list
    train_score: float
    heldout_score: float
    heldout_rmse: dict  # group key (e.g. "tip_mm") -> RMS in its unit
    train_rmse: dict
    heldout_rmse_mm: float  # the primary (position) group's held-out RMS, mm
    pred: np.ndarray  # (N, C) simulated channels
    train: np.ndarray  # (N,) bool
    n_evals: int
    cost_history: list = field(default_factory=list)
    # each log's held-out score and errors (softenvs.loop.generic._per_log), one per log fitted
    logs: list = field(default_factory=list)

    def effect_dict(self) -> dict:
        return {e.name: e.to_dict() for e in self.effects}

    def to_dict(self) -> dict:
        return {"env": self.env, "nominal": dict(self.nominal), "effects": self.effect_dict(),
                "params": self.params, "flags": list(self.flags),
                "train_score": self.train_score, "heldout_score": self.heldout_score,
                "heldout_rmse": dict(self.heldout_rmse), "train_rmse": dict(self.train_rmse),
                "heldout_rmse_mm": self.heldout_rmse_mm, "n_evals": self.n_evals}


# ----------------------------------------------------------------------------- calibrate
class _Problem:
    def __init__(self, log, adapter, effects, start_nominal, fixed, train):
        # several logs of one robot (a list): their samples concatenated in order, ``train``
        # too; each log replayed from rest
        self.logs = list(log) if isinstance(log, (list, tuple)) else [log]
        self.log, self.a, self.train = self.logs[0], adapter, train
        self.meas = np.concatenate([np.asarray(adapter.measured(lg), float) for lg in self.logs])
        self.effects_start = {n: dict(p or {}) for n, p in effects.items()}
        self.fixed = {n: dict(p or {}) for n, p in (fixed or {}).items()}
        known = set(adapter.candidates())
        for n in list(self.effects_start) + list(self.fixed):
            if n not in known:
                raise ValueError(f"unknown effect {n!r} for {adapter.env_id}; known: "
                                 f"{sorted(known)}")
        names = [p.name for p in adapter.nominal]
        bad = set(start_nominal or {}) - set(names)
        if bad:
            raise ValueError(f"unknown nominal parameter(s) {sorted(bad)}; known: {names}")
        self.nominal0 = {p.name: float((start_nominal or {}).get(p.name, p.start))
                         for p in adapter.nominal}
        self.n_evals = 0
        self.layout = [("nominal", p.name, None, p.lo, p.hi, p.unit) for p in adapter.nominal]
        self.switch = {}  # (effect, param) -> (lo, hi, start): searched, not in the layout
        for name in self.effects_start:
            cls = adapter.effect_class(name)
            proto = adapter.make_effect(name, {})
            for p in cls.params:
                if not p.fit or p.name in self.fixed.get(name, {}):
                    continue
                if p.switch:
                    if proto.values[p.name].ndim:
                        raise ValueError(f"{name}.{p.name}: a switch parameter must be scalar")
                    self.switch[(name, p.name)] = (
                        p.lo, p.hi, float(self.effect_values(name, {})[p.name]))
                    continue
                size = proto.values[p.name].size
                nd = proto.values[p.name].ndim
                for j in range(size):
                    self.layout.append((name, p.name, j if nd else None, p.lo, p.hi, p.unit))

    def grid_keys(self):
        return [(n, p) for (n, p) in self.a.grids if n in self.effects_start
                and p not in self.fixed.get(n, {}) and p not in self.effects_start[n]]

    def effect_values(self, name, grid_choice):
        cls = self.a.effect_class(name)
        proto = self.a.make_effect(name, {})
        vals = {}
        for p in cls.params:
            start = p.fit_start if p.fit_start is not None else p.default
            v = self.effects_start[name].get(p.name, start)
            vals[p.name] = p.array(v, proto.values[p.name].shape).copy()
        for pn, v in self.fixed.get(name, {}).items():
            vals[pn] = v
        for (n, pn), v in grid_choice.items():
            if n == name:
                vals[pn] = v
        return vals

    def x0(self):
        x = []
        for owner, pn, j, lo, hi, _ in self.layout:
            if owner == "nominal":
                v = self.nominal0[pn]
            else:
                v = np.atleast_1d(self.effect_values(owner, {})[pn])[0 if j is None else j]
            x.append(float(np.clip(v, lo + 1e-6 * (hi - lo), hi - 1e-6 * (hi - lo))))
        return np.array(x)

    def build(self, x, grid_choice):
        nominal = dict(self.nominal0)
        evals = {n: self.effect_values(n, grid_choice) for n in self.effects_start}
        for n, v in self.fixed.items():  # effects of the current model, held at their values
            if n not in evals:
                evals[n] = dict(v)
        for (owner, pn, j, *_), v in zip(self.layout, x):
            if owner == "nominal":
                nominal[pn] = float(v)
            elif j is None:
                evals[owner][pn] = float(v)
            else:
                evals[owner][pn] = np.array(evals[owner][pn], float)
                evals[owner][pn][j] = v
        effects = [self.a.make_effect(n, v) for n, v in evals.items()]
        return nominal, effects

    def predict(self, x, grid_choice):
        nominal, effects = self.build(x, grid_choice)
        self.n_evals += 1
        return self.replay(nominal, effects)

    def replay(self, nominal, effects) -> np.ndarray:
        """Predicted channels of every log, concatenated (N, C)."""
        return np.concatenate([np.asarray(self.a.simulate(nominal, effects, lg), float)
                               for lg in self.logs])

    def switch_values(self, nominal, effects) -> dict:
        """adapter.switch_values over every log, the values of each key concatenated."""
        out = {}
        for lg in self.logs:
            for k, v in self.a.switch_values(nominal, effects, lg).items():
                out[k] = np.concatenate([out[k], v]) if k in out else v
        return out

    def residual(self, x, grid_choice):
        try:
            pred = self.predict(x, grid_choice)
        except (RuntimeError, ValueError, FloatingPointError):
            return np.full(int(self.train.sum()) * self.meas.shape[1], 1e3)
        err = pred[self.train] - self.meas[self.train]
        if not np.all(np.isfinite(err)):
            return np.full(err.size, 1e3)
        return weighted_residual(err, self.a.groups)


def _switch_trials(values, lo: float, hi: float, resolution: float = 1e-3):
    """One trial value per interval between the sorted compared values inside (lo, hi), and its
    interval: [(value, (left, right))]. Values closer than resolution * (hi - lo) to the first
    of their run are one cluster (intervals narrower than that are not tried)."""
    v = np.asarray(values, float).ravel()
    v = np.sort(v[np.isfinite(v)])
    v = v[(v > lo) & (v < hi)]
    tol = resolution * (hi - lo)
    runs = []  # [first, last] of each cluster
    for x in v:
        if runs and x - runs[-1][0] <= tol:
            runs[-1][1] = x
        else:
            runs.append([x, x])
    left = [lo] + [r[1] for r in runs]
    right = [r[0] for r in runs] + [hi]
    return [(0.5 * (a + b), (float(a), float(b))) for a, b in zip(left, right)]


def _search_switch(prob, x, gc):
    """Coordinate search of every switch parameter at x (module docstring). Returns the new
    choice and {key: {"bracket": [l, r], "trials": n, "lo": lo, "hi": hi}}."""
    gc, info = dict(gc), {}
    for key, (lo, hi, _) in prob.switch.items():
        nominal, effects = prob.build(x, gc)
        vals = prob.switch_values(nominal, effects).get(key, np.zeros(0))
        trials = _switch_trials(vals, lo, hi)
        costs = np.array([float(np.sum(prob.residual(x, {**gc, key: t}) ** 2))
                          for t, _ in trials])
        i = int(np.argmin(costs))
        tie = costs <= costs[i] * (1 + 1e-9) + 1e-15
        a = b = i  # the contiguous run of equal cost around the choice
        while a > 0 and tie[a - 1]:
            a -= 1
        while b < len(trials) - 1 and tie[b + 1]:
            b += 1
        gc[key] = float(trials[(a + b) // 2][0])  # the middle of the equal-cost run
        info[key] = {"bracket": [trials[a][1][0], trials[b][1][1]], "trials": len(trials),
                     "lo": lo, "hi": hi}
    return gc, info


def calibrate(log, adapter, effects: dict | None = None, train_fraction: float = 0.8,
              start_nominal: dict | None = None, fixed: dict | None = None,
              max_nfev: int = 50) -> CalibResult:
    """Fit the adapter's nominal parameters plus ``effects`` ({name: {param: start}}) to a log.

    fixed: {name: {param: value}} effect parameters held (effects listed only here are part of
    the model at those values, not refitted). ``log``: one log, or a list of logs of one robot:
    one set of parameters fitted to all (their samples weigh alike), each log replayed from rest
    with its own held-out part (``CalibResult.logs``). Returns a CalibResult (module docstring)."""
    logs = list(log) if isinstance(log, (list, tuple)) else [log]
    for lg in logs:
        adapter.check_log(lg)
    if int(max_nfev) < 1:
        raise ValueError(f"max_nfev must be >= 1, got {max_nfev!r}")
    train = np.concatenate([split_mask(lg, adapter, train_fraction) for lg in logs])
    prob = _Problem(logs, adapter, effects or {}, start_nominal, fixed, train)
    x0 = prob.x0()
    lo = np.array([l[3] for l in prob.layout])
    hi = np.array([l[4] for l in prob.layout])
    keys = prob.grid_keys()

    def fit(xs, gc):
        if len(xs):
            return least_squares(prob.residual, xs, bounds=(lo, hi), args=(gc,),
                                 x_scale=(hi - lo) / 10, diff_step=1e-4, max_nfev=int(max_nfev),
                                 xtol=1e-6, ftol=1e-6, method="trf")
        r0 = prob.residual(xs, gc)
        return OptimizeResult(x=xs, fun=r0, jac=np.zeros((len(r0), 0)), cost=0.5 * r0 @ r0)

    best = None
    for combo in itertools.product(*[adapter.grids[k] for k in keys]):
        gc = dict(zip(keys, combo))
        sw = {}
        if prob.switch:
            gc.update({k: v[2] for k, v in prob.switch.items()})
            gc, sw = _search_switch(prob, x0, gc)
        res = fit(x0, gc)
        for _ in range(2 if prob.switch else 0):  # search again at the fitted point
            gc2, sw2 = _search_switch(prob, res.x, gc)
            if gc2 == gc:
                sw = sw2
                break
            res2 = fit(res.x, gc2)
            if res2.cost >= res.cost - 1e-12:
                break
            res, gc, sw = res2, gc2, sw2
        if best is None or res.cost < best[0].cost - 1e-12:
            best = (res, gc, sw)
    res, gc, sw = best
    return _result(prob, res, gc, lo, hi, sw)


def _result(prob, res, grid_choice, lo, hi, switch_info=None) -> CalibResult:
    a = prob.a
    nominal, effects = prob.build(res.x, grid_choice)
    pred = prob.replay(nominal, effects)
    err = pred - prob.meas
    train, held = prob.train, ~prob.train
    try:
        from ..sysid_intervals import calculate_intervals

        _, ci = calculate_intervals([res.fun], res.jac)
        ci = np.asarray(ci, float)
    except Exception:  # singular information: every interval unknown
        ci = np.full(len(res.x), np.inf)
    params, flags = {}, []
    for (owner, pn, j, l, h, unit), v, c in zip(prob.layout, res.x, ci):
        key = pn if owner == "nominal" else f"{owner}.{pn}" + ("" if j is None else f"[{j}]")
        at_bound = bool(min(v - l, h - v) < 1e-3 * (h - l))
        ident = bool(np.isfinite(c)) and not at_bound
        params[key] = {"value": float(v), "unit": unit,
                       "ci95": [float(v - c), float(v + c)] if np.isfinite(c) else None,
                       "identified": ident}
        if not ident:
            flags.append(f"{key}: " + ("at a bound" if at_bound else "no sensitivity in this log"))
    for (owner, pn), v in grid_choice.items():
        unit = next(p.unit for p in a.effect_class(owner).params if p.name == pn)
        key = f"{owner}.{pn}"
        s = (switch_info or {}).get((owner, pn))
        if s is None:
            params[key] = {"value": float(v), "unit": unit, "ci95": None,
                           "identified": True, "grid": list(a.grids[(owner, pn)])}
            continue
        l, r = s["bracket"]
        ident = l > s["lo"] and r < s["hi"]
        params[key] = {"value": float(v), "unit": unit, "ci95": None, "identified": ident,
                       "bracket": [l, r], "trials": s["trials"]}
        if not ident:
            flags.append(f"{key}: " + (
                "no sensitivity in this log" if l <= s["lo"] and r >= s["hi"] else
                "above every compared value (a lower bound only)" if r >= s["hi"] else
                "below every compared value (an upper bound only)"))
    prim = next(g for g in a.groups if g.name == a.primary)
    return CalibResult(
        env=a.env_id, nominal=nominal, effects=effects, params=params, flags=flags,
        train_score=score(err[train], a.groups), heldout_score=score(err[held], a.groups),
        heldout_rmse={g.key: group_rmse(err[held], g) for g in a.groups},
        train_rmse={g.key: group_rmse(err[train], g) for g in a.groups},
        heldout_rmse_mm=group_rmse(err[held], prim), pred=pred, train=train,
        n_evals=prob.n_evals, logs=_per_log(prob, err))


def _per_log(prob, err) -> list:
    """Each log's part of a fit: held-out score (noise units) and RMS per group (its unit)."""
    out, i0 = [], 0
    for lg in prob.logs:
        n = len(prob.a.measured(lg))
        e, tr = err[i0:i0 + n], prob.train[i0:i0 + n]
        i0 += n
        prim = next(g for g in prob.a.groups if g.name == prob.a.primary)
        out.append({"heldout_score": score(e[~tr], prob.a.groups),
                    "train_score": score(e[tr], prob.a.groups),
                    "heldout_rmse": {g.key: group_rmse(e[~tr], g) for g in prob.a.groups},
                    "heldout_rmse_mm": group_rmse(e[~tr], prim)})
    return out


# ------------------------------------------------------------------------------ diagnose
def floor_score(floor: dict, groups) -> float:
    """Score of a model exact up to the estimated noise: sqrt(mean_g (floor_g / sigma_g)^2)."""
    v = [(floor[g.key] / g.sigma) ** 2 for g in groups]
    return float(np.sqrt(np.mean(v))) if np.all(np.isfinite(v)) else float("nan")


def _fit_candidate(args):
    log, adapter, base_nominal, model_effects, name, train_fraction, max_nfev = args
    r = calibrate(log, adapter, {name: {}}, train_fraction=train_fraction,
                  start_nominal=base_nominal, fixed=model_effects, max_nfev=max_nfev)
    return name, r


def _r(v, n=4):
    return None if v is None or not np.isfinite(v) else round(float(v), n)


def diagnose(log, adapter, model_effects: dict | None = None, start_nominal: dict | None = None,
             train_fraction: float = 0.8, processes: int = 2, log_name: str = "",
             max_nfev: int = 50, candidates: list | None = None,
             ray: str | None = None) -> tuple[dict, dict]:
    """``diagnose_steps`` with its candidate fits run by softenvs.parallel.map_unordered: a pool
    of ``processes`` workers, or Ray tasks with ``ray`` ("local" or a cluster's address)."""
    steps = diagnose_steps(log, adapter, model_effects, start_nominal, train_fraction, log_name,
                           max_nfev, candidates)
    return drive(steps, lambda jobs: map_unordered(_fit_candidate, jobs, processes, ray=ray))


def diagnose_many(calls, processes: int = 2, ray: str | None = None) -> list[tuple[dict, dict]]:
    """Several independent diagnoses (one per log): calls are [(args, kwargs)] of
    ``diagnose_steps``. Each baseline is fitted here in turn, then every (log, candidate) fit goes
    to softenvs.parallel at once; each diagnosis is the one ``diagnose`` gives. Returns
    [(doc, extras)] in calls' order."""
    steps = [diagnose_steps(*args, **kwargs) for args, kwargs in calls]
    return drive_many(steps, [next(s) for s in steps], _fit_candidate, processes, ray)


def diagnose_steps(log, adapter, model_effects: dict | None = None,
                   start_nominal: dict | None = None, train_fraction: float = 0.8,
                   log_name: str = "", max_nfev: int = 50, candidates: list | None = None):
    """Fit the current model (nominal + model_effects held at their values), then add each
    candidate effect, refit (nominal + the candidate's parameters) and rank by held-out score.

    Returns (doc, extras). doc has the keys of softenvs.diagnose.diagnose: env, log,
    baseline{heldout_rmse_mm, ...}, noise_floor_mm, ranking[{effect, heldout_rmse_mm,
    improvement, evidence, ...}], considered[...]. ``heldout_rmse_mm`` is the primary position
    group's held-out RMS (mm); ``improvement`` = 1 - score_with / score_baseline of the weighted
    held-out score (noise units, module docstring), which sets the ranking. Added keys:
    baseline.heldout_score, baseline.heldout_rmse {group_unit: value}, baseline.noise_floor
    {group_unit: per-channel noise}, baseline.noise_floor_score; ranking[i].heldout_score,
    ranking[i].heldout_rmse, ranking[i].improvement_ci95; verdict (softenvs.verdict, in noise
    units, floor 1). extras: {"base": CalibResult, "fits": {name: CalibResult}}.

    As steps (softenvs.parallel.drive): yields the candidate jobs (arguments of
    ``_fit_candidate``) and is sent their results ((name, CalibResult) pairs, any order).
    """
    model_effects = {n: dict(v or {}) for n, v in (model_effects or {}).items()}
    known = adapter.candidates()
    if candidates is not None:
        bad = [n for n in candidates if n not in known]
        if bad:
            raise ValueError(f"unknown candidate effect(s) {bad} for {adapter.env_id}; known: "
                             f"{known}")
    tried = known if candidates is None else [n for n in known if n in candidates]
    cands = [n for n in tried if n not in model_effects]
    base = calibrate(log, adapter, {}, train_fraction=train_fraction,
                     start_nominal=start_nominal, fixed=model_effects, max_nfev=max_nfev)
    jobs = [(log, adapter, base.nominal, model_effects, n, train_fraction, max_nfev)
            for n in cands]
    fits = dict((yield jobs))  # run by diagnose / diagnose_many (softenvs.parallel)
    floor = adapter.noise_floor(log)
    fscore = floor_score(floor, adapter.groups)
    prim = next(g for g in adapter.groups if g.name == adapter.primary)
    b = base.heldout_score
    ranking = []
    for n in cands:
        f = fits[n]
        imp = 1.0 - f.heldout_score / b if b > 0 else 0.0
        by = ", ".join(f"{g.name} {base.heldout_rmse[g.key]:.4g} -> {f.heldout_rmse[g.key]:.4g} "
                       f"{g.unit}" for g in adapter.groups)
        ranking.append({
            "effect": n, "heldout_rmse_mm": _r(f.heldout_rmse_mm), "improvement": _r(imp),
            "heldout_score": _r(f.heldout_score),
            "heldout_rmse": {k: _r(v, 6) for k, v in f.heldout_rmse.items()},
            "evidence": f"{adapter.signature_text.get(n, n)}: adding it moves the weighted "
                        f"held-out error {b:.3f} -> {f.heldout_score:.3f} noise units "
                        f"({100 * imp:+.0f} %; {by})."})
    ranking.sort(key=lambda r: (-(r["improvement"] if r["improvement"] is not None
                                  else -np.inf), r["effect"]))
    considered = []
    for pos, r in enumerate(ranking):
        imp = r["improvement"] or 0.0
        if pos == 0 and imp > 0.05:
            why = "ranked first: lowers the weighted held-out error the most"
        elif imp <= 0.02:
            why = "ranked low: lowers the weighted held-out error by less than 2 %"
        else:
            why = f"ranked {pos + 1}: lowers the weighted held-out error by {100 * imp:.0f} %"
        considered.append({"effect": r["effect"], "rank": pos + 1, "why": why,
                           "flags": fits[r["effect"]].flags})
    for n in model_effects:
        considered.append({"effect": n, "rank": None, "why": "already in the model"})
    for n in known:
        if n not in tried and n not in model_effects:
            considered.append({"effect": n, "rank": None, "why": "not tried (candidates=...)"})
    doc = {"env": adapter.env_id, "log": log_name,
           "baseline": {"heldout_rmse_mm": _r(base.heldout_rmse_mm),
                        "heldout_score": _r(b),
                        "heldout_rmse": {k: _r(v, 6) for k, v in base.heldout_rmse.items()},
                        "noise_floor": {k: _r(v, 6) for k, v in floor.items()},
                        "noise_floor_score": _r(fscore),
                        "noise_floor_source": adapter.noise_floor_source(log)},
           "noise_floor_mm": _r(np.sqrt(prim.dim) * floor[prim.key]),
           "ranking": ranking, "considered": considered}
    verdict.attach(doc, _verdict(log, adapter, base, [(r["effect"], fits[r["effect"]])
                                                      for r in ranking]))
    return doc, {"base": base, "fits": fits}


def _verdict(log, adapter, base: CalibResult, ranked: list) -> dict:
    """softenvs.verdict in noise units: residual columns e_c / sigma_g / sqrt(G |g|), so their RMS
    is ``score`` and the floor is 1 (the stated sensor noise; the log's own estimate,
    ``noise_floor_score``, can be an upper bound). ranked: [(name, CalibResult)] in ranking
    order."""
    meas = np.asarray(adapter.measured(log), float)
    G = len(adapter.groups)
    w = np.zeros(meas.shape[1])
    for g in adapter.groups:
        w[list(g.columns)] = 1.0 / (g.sigma * np.sqrt(G * len(g.columns)))
    cols = sorted({c for g in adapter.groups for c in g.columns})
    prim = next(g for g in adapter.groups if g.name == adapter.primary)

    def res(pred):
        return ((np.asarray(pred, float) - meas) * w)[:, cols]

    names = adapter.channel_names()
    return verdict.assess(
        res(base.pred), np.asarray(adapter.blocks(log)), ~base.train, log.t, log.u,
        1.0, {n: res(f.pred) for n, f in ranked}, unit="noise units",
        names=[names[c] for c in cols], position=meas[:, list(prim.columns)[:3]],
        position_name=prim.name)


def auto_calibrate(log, adapter, effects: dict | None = None, train_fraction: float = 0.8,
                   start_nominal: dict | None = None, *, min_gain: float = 0.02,
                   candidates: list | None = None, processes: int = 2,
                   max_rounds: int | None = None, ray: str | None = None):
    """Add effects one at a time, driven by the verdict (softenvs.autocal.forward_select, the
    flagship's rule): stop at ``explained`` / ``unexplained``, else add the verdict's top
    candidate when its improvement is significant and the refit lowers the held-out score
    (noise units) by more than min_gain, with the backward step after each addition. Returns
    (CalibResult, rounds: softenvs.autocal ROUND_KEYS, before/after in noise units,
    before_mm/after_mm of the primary group)."""
    from ..autocal import forward_select

    fit = calibrate(log, adapter, effects or {}, train_fraction, start_nominal)

    def diag(f):
        return diagnose(log, adapter, f.effect_dict(), f.nominal, train_fraction,
                        processes=processes, candidates=candidates, ray=ray)[0]

    def fit_with(f, name):
        return calibrate(log, adapter, {**f.effect_dict(), name: {}}, train_fraction, f.nominal)

    def fit_without(f, name):
        return calibrate(log, adapter, {k: v for k, v in f.effect_dict().items() if k != name},
                         train_fraction, f.nominal)

    return forward_select(fit, diag, fit_with, lambda f: f.heldout_score, min_gain=min_gain,
                          max_rounds=max_rounds, unit="noise units",
                          error_mm=lambda f: f.heldout_rmse_mm, fit_without=fit_without)


__all__ = ["LoopAdapter", "NominalParam", "ChannelGroup", "CalibResult", "calibrate",
           "diagnose", "auto_calibrate", "score", "group_rmse", "split_mask", "floor_score"]
