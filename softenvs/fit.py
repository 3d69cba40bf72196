"""Calibration: fit the nominal model plus chosen effects to a log, report held-out error.

Parameters. The nominal model's physical parameters (per-segment bending stiffness EI, chamber gain
and length as factors on the RobotSpec values, the tip-sensor offset, the distal segments'
chamber angle, the mounting roll that sets gravity's direction about the axis) edit the MjSpec
through the RobotSpec. Effect parameters live outside MjModel (states of the signal path: plays,
relaxation, delay), so all parameters are plain bounded parameters of our own.

Solver. ``mujoco.sysid``'s rollout residuals assume a time-stepped trajectory from a known
initial state; our quasi-static replay carries effect states that MjModel does not hold, so the
residual is our own: replay the whole log, drop held-out samples, and compare. The rigid mounting
transform between the base EM sensor and the robot is solved in closed form inside every residual
evaluation (Kabsch / variable projection), which removes six parameters from the search. The
search is scipy's ``least_squares`` (trust-region reflective, bounds); non-smooth parameters
(delay, regulator step and dead band) are chosen on a grid first. Confidence intervals come from
``mujoco.sysid.calculate_intervals`` on the Jacobian at the optimum; a parameter with no
sensitivity (infinite interval) or at a bound is flagged as not identified by this log.

Split. Held-out samples are the last ``1 - train_fraction`` of the *commands* (contiguous), with
every sample of a held-out command excluded from fitting (the state still runs through them).

Several logs of one robot (days, sessions): one set of nominal and effect parameters for all; each
log has its own closed-form mounting (the base sensor is re-taped between days), its own split
(the last commands of each log held out) and effect states starting at rest at its first sample.
Their training residuals are concatenated (every sample weighs alike); ``FitResult.logs`` holds
each log's mounting and held-out error, the pooled errors are over all logs' samples.
"""

from __future__ import annotations

import contextlib
import ctypes
import itertools
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from .effects import REGISTRY, Effect, registry_for
from .logs import Log
from .replay import replay_static
from .robots.pneumatic import spec as pspec
from .sim.simulator import Measurement, Simulator

# static solver force tolerance (N m) of fitting replays: they start warm at the last replay's
# equilibria, and finite differences of step 1e-3 then agree with cold solves to ~1e-5
FIT_TOL = 1e-11

class _Grids(Mapping):
    """{(effect, param): [values]} of the flagship's non-smooth parameters, searched on a grid
    before the smooth ones are fitted: every ``Param.grid`` of the registry's effects (read
    live, so a plugin's grids are here too), in registry then declaration order."""

    _cache: tuple = ((), {})

    def _items(self):
        reg = tuple(registry_for("pneumatic").items())  # cheap: a fit asks per evaluation
        if reg != self._cache[0]:
            self._cache = (reg, {(n, p.name): list(p.grid) for n, c in reg for p in c.params
                                 if p.grid is not None})
        return self._cache[1]

    def __getitem__(self, key):
        return self._items()[key]

    def __iter__(self):
        return iter(self._items())

    def __len__(self):
        return len(self._items())


GRIDS = _Grids()


@dataclass
class NominalParam:
    """A nominal parameter: name, unit, bounds, meaning, and ``channels``: the command columns it
    acts through (softenvs.logcheck: they must move for a log to identify it; None: all)."""

    name: str
    unit: str
    lo: float
    hi: float
    doc: str
    channels: tuple[int, ...] | None = None


def nominal_params(robot) -> list[NominalParam]:
    out = []
    seg = [tuple(range(3 * i, 3 * i + 3)) for i in range(robot.n_segments)]  # its 3 chambers
    for i in range(robot.n_segments):
        out.append(NominalParam(f"EI_scale_{i + 1}", "1", 0.2, 5.0,
                                f"segment {i + 1} bending stiffness / RobotSpec EI", seg[i]))
        out.append(NominalParam(f"gain_scale_{i + 1}", "1", 0.2, 5.0,
                                f"segment {i + 1} chamber area / RobotSpec area", seg[i]))
        out.append(NominalParam(f"length_scale_{i + 1}", "1", 0.7, 1.4,
                                f"segment {i + 1} length / RobotSpec length", seg[i]))
    out.append(NominalParam("connector_scale", "1", 0.3, 3.0,
                            "tip-sensor offset beyond each segment / RobotSpec connector_length"))
    for i in range(1, robot.n_segments):
        out.append(NominalParam(f"chamber_angle_{i + 1}", "rad", -np.pi, np.pi,
                                f"segment {i + 1} chamber-1 angle relative to segment 1", seg[i]))
    out.append(NominalParam("mount_roll", "rad", -np.pi, np.pi,
                            "rotation of the robot about its axis (gravity direction)"))
    return out


def apply_nominal(robot, values: dict) -> "pspec.RobotSpec":
    r = robot
    for i, seg in enumerate(robot.segments):
        r = r.replace_segment(i, EI=seg.EI * values.get(f"EI_scale_{i + 1}", 1.0),
                              chamber_area=seg.chamber_area * values.get(f"gain_scale_{i + 1}", 1.0),
                              length=seg.length * values.get(f"length_scale_{i + 1}", 1.0))
        if i > 0:
            r = r.replace_segment(i, chamber_angle0=seg.chamber_angle0
                                  + values.get(f"chamber_angle_{i + 1}", 0.0))
    return r.replace(mount_roll=robot.mount_roll + values.get("mount_roll", 0.0),
                     connector_length=robot.connector_length * values.get("connector_scale", 1.0))


@contextlib.contextmanager
def one_blas_thread():
    """Run the block with every loaded OpenBLAS on one thread (restored after). A fit's LAPACK
    calls (the SVD of a tall Jacobian per trust-region step) gain nothing from threads, and with
    the candidate pool on every core threaded OpenBLAS spins against itself: on 2 shared cores
    an SVD took 15x longer. What threadpoolctl does, for OpenBLAS only (Linux; no-op
    elsewhere)."""
    libs = []
    try:
        with open("/proc/self/maps") as f:
            paths = {ln.split()[-1] for ln in f if "openblas" in ln.lower() and ".so" in ln}
        for path in sorted(paths):
            lib = ctypes.CDLL(path)
            for suffix in ("64_", ""):
                get = getattr(lib, f"scipy_openblas_get_num_threads{suffix}", None) \
                    or getattr(lib, f"openblas_get_num_threads{suffix}", None)
                put = getattr(lib, f"scipy_openblas_set_num_threads{suffix}", None) \
                    or getattr(lib, f"openblas_set_num_threads{suffix}", None)
                if get is not None and put is not None:
                    libs.append((put, int(get())))
                    put(1)
                    break
    except OSError:
        pass
    try:
        yield
    finally:
        for put, n in libs:
            put(n)


def kabsch(sim: np.ndarray, meas: np.ndarray):
    """Rigid (R, t) minimising sum ||R sim + t - meas||^2 over (M, 3) point sets."""
    cs, cm = sim.mean(axis=0), meas.mean(axis=0)
    H = (sim - cs).T @ (meas - cm)
    U, _, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(Vt.T @ U.T))
    R = Vt.T @ np.diag([1, 1, d]) @ U.T
    return R, cm - R @ cs


def _rotvec(R: np.ndarray) -> np.ndarray:
    ang = np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1))
    if ang < 1e-12:
        return np.zeros(3)
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return ang * w / (2 * np.sin(ang))


def split_mask(log: Log, train_fraction: float = 0.8) -> np.ndarray:
    """True for training samples: all samples of the first train_fraction of the commands."""
    if not 0.1 <= train_fraction < 1.0:
        raise ValueError("train_fraction must be in [0.1, 1)")
    idx = log.command_index()
    n_cmd = idx.max() + 1
    return idx < int(round(train_fraction * n_cmd))


def rmse(err: np.ndarray) -> float:
    """RMS of the 3D position error norm (mm) over every sample and tracked point."""
    return float(np.sqrt(np.mean(np.sum(err**2, axis=-1))))


def noise_floor_mm(log: Log) -> float:
    """3D RMS noise (mm) from sample-to-sample differences late in each hold."""
    since = log.samples_since_change()
    P = log.positions()
    k = np.nonzero(since[1:] >= 3)[0] + 1
    k = k[since[k - 1] >= 2]
    if len(k) < 5:
        return float("nan")
    d = P[k] - P[k - 1]
    return float(np.sqrt(np.mean(np.sum(d**2, axis=-1)) / 2))


@dataclass
class LogFit:
    """One log's part of a fit over several logs: its name, its own mounting and noise
    (``measurement``: base sensor -> robot, m and rad), its held-out split (last 20 % of its
    commands by default) and its errors (mm)."""

    name: str
    measurement: Measurement
    train_rmse_mm: float
    heldout_rmse_mm: float
    per_sensor_heldout_rmse_mm: dict
    sim_pos: np.ndarray  # (N, n_tips, 3) mm, this log's measurement frame
    train: np.ndarray
    equilibria: np.ndarray | None = field(default=None, repr=False)


@dataclass
class FitResult:
    env: str
    robot: "pspec.RobotSpec"
    measurement: Measurement
    effects: list[Effect]
    nominal: dict
    train_rmse_mm: float
    heldout_rmse_mm: float
    per_sensor_heldout_rmse_mm: dict
    params: dict
    sim_pos: np.ndarray  # (N, n_tips, 3) mm, measurement frame
    train: np.ndarray
    n_evals: int
    flags: list = field(default_factory=list)
    cpu_s: float = 0.0  # CPU seconds of the fit (set by diagnose's candidate workers)
    # static equilibrium q of every sample (N, nq) at the optimum: warm starts for other fits
    equilibria: np.ndarray | None = field(default=None, repr=False)
    # each log's part (one entry per log fitted, in order); with several logs the fields above
    # are pooled: sim_pos, train and equilibria concatenated over the logs, errors over all
    # their samples, measurement the first log's
    logs: list[LogFit] = field(default_factory=list)

    def residual(self, log: Log) -> np.ndarray:
        return self.sim_pos - log.positions()

    def simulator(self) -> Simulator:
        return Simulator(self.robot, self.effects, self.measurement)


class Calibrator:
    """Fit ``effects`` (names) on top of a starting model to a log, or to several logs of one
    robot (a list): one set of nominal and effect parameters shared by all, each log with its own
    closed-form mounting, its own held-out split (the last ``1 - train_fraction`` of its
    commands) and effect states starting at rest at its first sample; ``names`` label the logs
    in ``FitResult.logs``."""

    def __init__(self, log: "Log | list[Log]", env: str, robot, effects: dict[str, dict] | None = None,
                 start_nominal: dict | None = None, train_fraction: float = 0.8,
                 fixed: dict[str, dict] | None = None, max_nfev: int = 200,
                 freeze_nominal: bool = False, progress=None,
                 free_nominal: tuple[str, ...] | None = None, warm: np.ndarray | None = None,
                 ftol: float = 1e-7, names: list[str] | None = None):
        self.logs = list(log) if isinstance(log, (list, tuple)) else [log]
        if not self.logs:
            raise ValueError("no log to fit")
        self.names = list(names) if names is not None else [f"log {i + 1}"
                                                             for i in range(len(self.logs))]
        if len(self.names) != len(self.logs):
            raise ValueError(f"{len(self.names)} names for {len(self.logs)} logs")
        for name, lg in zip(self.names[1:], self.logs[1:]):
            if lg.u.shape[1] != self.logs[0].u.shape[1] or lg.roles != self.logs[0].roles:
                raise ValueError(f"{name}: {lg.u.shape[1]} command columns and sensors "
                                 f"{', '.join(lg.roles)}; {self.names[0]} has "
                                 f"{self.logs[0].u.shape[1]} and {', '.join(self.logs[0].roles)}"
                                 " (several logs must come from one robot)")
        self.log, self.env, self.robot0 = self.logs[0], env, robot
        self.meass = [lg.positions() for lg in self.logs]
        self.trains = [split_mask(lg, train_fraction) for lg in self.logs]
        self.meas, self.train = self.meass[0], self.trains[0]
        self.effects_start = {n: dict(p) for n, p in (effects or {}).items()}
        self._robot_configuration(env)
        self.fixed = fixed or {}
        self.nominal_defs = nominal_params(robot)
        self.nominal0 = {p.name: (start_nominal or {}).get(
            p.name, 0.0 if p.unit == "rad" else 1.0) for p in self.nominal_defs}
        self.max_nfev = max_nfev
        self.ftol = ftol  # least_squares: stop when an accepted step lowers the cost by less
        self.freeze_nominal = freeze_nominal  # fit only effect parameters (diagnosis ranking)
        self.progress = progress  # callable(done, total, label) or None
        # nominal parameters refitted (prefixes); None: all of them
        self.free_nominal = free_nominal
        self.n_evals = 0
        # per-sample equilibria (N, nq) each replay starts its solves from: a previous fit's
        # (FitResult.equilibria, concatenated over the logs), then always the last replay's
        # (same solution, fewer steps); one entry per log
        self._warm = [None] * len(self.logs)
        ns = np.cumsum([len(lg) for lg in self.logs])
        if warm is not None and len(warm) == ns[-1]:
            self._warm = np.split(warm, ns[:-1])
        for n in self.effects_start:
            if n not in REGISTRY:
                raise ValueError(f"unknown effect {n!r}; known: {sorted(REGISTRY)}")

    def _robot_configuration(self, env: str) -> None:
        """Fill unset configuration parameters (``fit=False``, not grid-searched) from the robot's
        known values (the env class's ``loop_effect_defaults``, e.g. FiberSPA's per-chamber
        hysteresis ratios): they describe the hardware, and no fit would move them."""
        from .registration import ENVS, loop_effect_defaults

        known = loop_effect_defaults(env) if env in ENVS else {}
        for name, start in self.effects_start.items():
            cls = REGISTRY.get(name)
            for p in (cls.params if cls else ()):
                if (not p.fit and (name, p.name) not in GRIDS and p.name not in start
                        and p.name in known.get(name, {})):
                    start[p.name] = known[name][p.name]

    # ---- parameter vector: nominal, then the smooth effect params
    def _layout(self):
        lay = [] if self.freeze_nominal else [
            ("nominal", p.name, None, p.lo, p.hi) for p in self.nominal_defs
            if self.free_nominal is None or p.name.startswith(self.free_nominal)]
        for name in self.effects_start:
            cls = REGISTRY[name]
            proto = cls(self.robot0)
            for p in cls.params:
                if not p.fit or (name, p.name) in GRIDS or p.name in self.fixed.get(name, {}):
                    continue
                for j in range(proto.values[p.name].size):
                    lay.append((name, p.name, j if proto.values[p.name].ndim else None, p.lo, p.hi))
        return lay

    def _effect_values(self, name, grid_choice):
        cls = REGISTRY[name]
        proto = cls(self.robot0)
        vals = {}
        for p in cls.params:
            start = p.fit_start if p.fit_start is not None else p.default
            v = self.effects_start[name].get(p.name, start)
            vals[p.name] = p.array(v, proto.values[p.name].shape).copy()
        vals.update(self.fixed.get(name, {}))
        for (n, pn), v in grid_choice.items():
            if n == name:
                vals[pn] = v
        return vals

    def build(self, x, grid_choice):
        lay = self._layout()
        nominal = dict(self.nominal0)
        evals = {n: self._effect_values(n, grid_choice) for n in self.effects_start}
        for (owner, pn, j, _, _), v in zip(lay, x):
            if owner == "nominal":
                nominal[pn] = float(v)
            elif j is None:
                evals[owner][pn] = float(v)
            else:
                evals[owner][pn] = np.array(evals[owner][pn], float)
                evals[owner][pn][j] = v
        robot = apply_nominal(self.robot0, nominal)
        effects = [REGISTRY[n](robot, **v) for n, v in evals.items()]
        return robot, effects, nominal

    def simulate(self, x, grid_choice) -> list:
        """Each log's simulated tip positions (N, n_tips, 3) mm, robot frame; one evaluation."""
        robot, effects, _ = self.build(x, grid_choice)
        self.n_evals += 1
        if self.progress:
            # no total: max_nfev bounds the trust-region steps, not the finite-difference
            # Jacobian columns, so a total from it would be overrun (and its ETA wrong)
            self.progress(self.n_evals, None, "model evaluations")
        out = []
        for i, lg in enumerate(self.logs):  # replay_static resets the effect states per log
            pos, self._warm[i] = replay_static(Simulator(robot, effects), lg.t, lg.u,
                                               self._warm[i], FIT_TOL)
            out.append(pos)
        return out

    def _residual(self, x, grid_choice):
        try:
            ss = self.simulate(x, grid_choice)
        except (RuntimeError, ValueError):
            return np.full(sum(int(tr.sum()) * m.shape[1] * 3
                               for tr, m in zip(self.trains, self.meass)), 1e3)
        parts = []
        for s, meas, train in zip(ss, self.meass, self.trains):  # each log's own mounting
            st, mt = s[train].reshape(-1, 3), meas[train].reshape(-1, 3)
            R, t = kabsch(st, mt)
            parts.append(((st @ R.T + t) - mt).ravel())
        return parts[0] if len(parts) == 1 else np.concatenate(parts)

    def x0(self):
        lay = self._layout()
        x = []
        for owner, pn, j, lo, hi in lay:
            if owner == "nominal":
                v = self.nominal0[pn]
            else:
                v = np.atleast_1d(self._effect_values(owner, {})[pn])[0 if j is None else j]
            x.append(float(np.clip(v, lo + 1e-9 * (hi - lo), hi - 1e-9 * (hi - lo))))
        return np.array(x)

    def _grid_keys(self):
        return [(n, p) for (n, p) in GRIDS if n in self.effects_start
                and p not in self.fixed.get(n, {})]

    def _grid_search(self, x0) -> dict:
        """Coordinate search over the non-smooth parameters (two passes), smooth ones at x0."""
        keys = self._grid_keys()
        choice = {k: GRIDS[k][0] for k in keys}
        for k in keys:  # start from the effect's own starting value where it is on the grid
            v = self._effect_values(k[0], {})[k[1]]
            choice[k] = min(GRIDS[k], key=lambda g: abs(g - float(v)))
        for _ in range(2 if len(keys) > 1 else 1):
            for k in keys:
                costs = [float(np.sum(self._residual(x0, {**choice, k: g}) ** 2)) for g in GRIDS[k]]
                choice[k] = GRIDS[k][int(np.argmin(costs))]
        return choice

    def fit(self, progress=None) -> FitResult:
        with one_blas_thread():
            return self._fit()

    def _fit(self) -> FitResult:
        x0 = self.x0()
        lay = self._layout()
        lo = np.array([l[3] for l in lay])
        hi = np.array([l[4] for l in lay])
        grid_choice = self._grid_search(x0)
        if len(x0):
            scale = np.where(np.isfinite(hi - lo), (hi - lo) / 10, 1.0)
            res = least_squares(self._residual, x0, bounds=(lo, hi), args=(grid_choice,),
                                x_scale=scale, diff_step=1e-3, max_nfev=self.max_nfev,
                                xtol=1e-6, ftol=self.ftol, method="trf")
        else:
            from scipy.optimize import OptimizeResult

            r0 = self._residual(x0, grid_choice)
            res = OptimizeResult(x=x0, fun=r0, jac=np.zeros((len(r0), 0)))
        return self._result(res, grid_choice, lay, lo, hi)

    def _result(self, res, grid_choice, lay, lo, hi) -> FitResult:
        from .sysid_intervals import calculate_intervals

        from .replay import ROLES

        x = res.x
        robot, effects, nominal = self.build(x, grid_choice)
        parts, mounts_mm = [], []
        for i, (lg, meas, train) in enumerate(zip(self.logs, self.meass, self.trains)):
            s, q_eq = replay_static(Simulator(robot, effects), lg.t, lg.u, self._warm[i],
                                    FIT_TOL)
            st, mt = s[train].reshape(-1, 3), meas[train].reshape(-1, 3)
            R, t = kabsch(st, mt)
            mounts_mm.append(t)
            sim_pos = s @ R.T + t
            err = sim_pos - meas
            floor = noise_floor_mm(lg)  # 3D RMS from sample-to-sample jitter late in holds
            noise = floor / np.sqrt(3) if np.isfinite(floor) else rmse(err[train]) / np.sqrt(3)
            held = ~train
            per = {role: rmse(err[held][:, k]) if held.any() else float("nan")
                   for k, role in enumerate(ROLES[s.shape[1]])}
            parts.append(LogFit(self.names[i], Measurement(t * 1e-3, _rotvec(R),
                                                           float(noise) * 1e-3),
                                rmse(err[train]), rmse(err[held]) if held.any() else float("nan"),
                                per, sim_pos, train, q_eq))
        if len(parts) == 1:
            sim_pos, train, q_eq = parts[0].sim_pos, parts[0].train, parts[0].equilibria
            per = parts[0].per_sensor_heldout_rmse_mm
        else:  # pooled over the logs: every sample of every log weighs the same
            sim_pos = np.concatenate([p.sim_pos for p in parts])
            train = np.concatenate([p.train for p in parts])
            q_eq = np.concatenate([p.equilibria for p in parts])
            err_all = sim_pos - np.concatenate(self.meass)
            per = {role: rmse(err_all[~train][:, k]) if (~train).any() else float("nan")
                   for k, role in enumerate(ROLES[sim_pos.shape[1]])}
        err = sim_pos - np.concatenate(self.meass)
        held = ~train
        measurement = parts[0].measurement
        try:
            _, ci = calculate_intervals([res.fun], res.jac)
        except Exception:  # singular information: every interval unknown
            ci = np.full(len(x), np.inf)
        params, flags = {}, []
        for (owner, pn, j, l, h), v, c in zip(lay, x, ci):
            key = pn if owner == "nominal" else f"{owner}.{pn}" + ("" if j is None else f"[{j}]")
            unit = ("1" if owner == "nominal" and "scale" in pn else
                    "rad" if owner == "nominal" else
                    next(p.unit for p in REGISTRY[owner].params if p.name == pn))
            at_bound = bool(min(v - l, h - v) < 1e-4 * (h - l))
            ident = bool(np.isfinite(c)) and not at_bound
            params[key] = {"value": float(v), "unit": unit,
                           "ci95": [float(v - c), float(v + c)] if np.isfinite(c) else None,
                           "identified": ident}
            if not ident:
                flags.append(f"{key}: " + ("at a bound" if at_bound else "no sensitivity in this log"))
        for (owner, pn), v in grid_choice.items():
            params[f"{owner}.{pn}"] = {"value": float(v), "unit": next(
                p.unit for p in REGISTRY[owner].params if p.name == pn), "ci95": None,
                "identified": True, "grid": GRIDS[(owner, pn)]}
        for k, tk in enumerate(mounts_mm):  # each log's mounting (one log: no suffix, as before)
            for i, r in enumerate(["x", "y", "z"]):
                key = f"mount_translation_{r}" + ("" if len(parts) == 1 else f"[{k}]")
                params[key] = {"value": float(tk[i]), "unit": "mm", "ci95": None,
                               "identified": True}
        return FitResult(self.env, robot, measurement, effects, nominal,
                         rmse(err[train]), rmse(err[held]) if held.any() else float("nan"),
                         per, params, sim_pos, train, self.n_evals, flags, equilibria=q_eq,
                         logs=parts)


def fit_model(log: "Log | list[Log]", env: str, robot, effects: dict[str, dict] | None = None,
              **kw) -> FitResult:
    """Calibrator(log or [logs], ...).fit(): shared parameters, each log its own mounting."""
    return Calibrator(log, env, robot, effects, **kw).fit()


def start_from(result: FitResult) -> dict:
    """Keyword arguments that start a new calibration at a previous result."""
    return {"start_nominal": dict(result.nominal),
            "effects": {e.name: e.to_dict() for e in result.effects}}


__all__ = ["Calibrator", "FitResult", "LogFit", "fit_model", "split_mask", "rmse", "noise_floor_mm", "kabsch", "start_from"]
