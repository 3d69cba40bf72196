"""``softenvs`` command line: synth, replay, compare, calibrate, diagnose, demo.

Bad input ends with a one-line error and exit code 2 (no traceback); outputs are written only
after the work succeeded, so a failing run never truncates an existing file. Before any work
every output path is checked (softenvs.outputs): it must not be an input (log, sidecar, model
file), another output or an existing file (unless ``--force``), and its directory must exist and
be writable; outputs go to a temporary file renamed into place.
"""

from __future__ import annotations

import argparse
import contextlib
import html
import json
import sys
from pathlib import Path

import numpy as np

from .logs import LogError



class UsageError(Exception):
    pass


DEMO_FILES = ("diagnosis.json", "report.html", "model.yaml", "hysteresis_loop.png", "crosstalk.png")


def _preflight(a) -> None:
    """Refuse (UsageError) any output of command ``a`` that would replace an input, another
    output or, without --force, an existing file, or that cannot be written; before any work."""
    from .outputs import OutputError, check_new_dir, log_inputs, log_outputs, plan_outputs

    cmd = a.cmd
    logs = getattr(a, "log", None)  # calibrate: a list of logs
    ins = [f for p in (logs if isinstance(logs, list) else [logs]) for f in log_inputs(p)] + [
        getattr(a, "model", None)]
    new_dirs = ()
    try:
        if cmd == "synth":
            outs = (log_outputs("--out", a.out) if a.format == "canonical" else [("--out", a.out)])
        elif cmd == "replay":
            outs = log_outputs("--out", a.out)
        elif cmd == "compare":
            outs = [("--json", a.json), ("--report", a.report)]
        elif cmd == "diagnose":  # several logs: a report each (report_paths)
            outs = [("--json", a.json)] + [("--report", r) for r in report_paths(a.report, a.log)]
        elif cmd == "calibrate":
            outs = [("--out", a.out), ("--json", a.json)]
        elif cmd == "demo":
            d = check_new_dir("--out", a.out, ins)
            new_dirs = (d,)
            outs = ([] if a.log else log_outputs("--out", d / "demo_log.csv")) + [
                ("--out", d / f) for f in DEMO_FILES]
        else:
            return
        plan_outputs(outs, ins, a.force, new_dirs)
    except OutputError as e:
        raise UsageError(str(e)) from None


def _write_text(path, text: str) -> None:
    """Write an output atomically and say so (every command prints the paths it wrote)."""
    from .outputs import write_text

    write_text(path, text)
    print(f"wrote {path}")


def _robot_and_model(env: str, model: str | None):
    from .modelfile import load_model, robot_from_dict
    from .robots.pneumatic import spec as pspec
    from .sim.simulator import Measurement

    from .registration import loop_robot

    try:
        robot = loop_robot(env)
    except ValueError as e:
        raise UsageError(str(e)) from None
    if model is None:
        return robot, {}, None
    doc = load_model(model)
    if doc["env"] != env:
        raise UsageError(f"{model} is a model of {doc['env']}, not {env}")
    if "robot" not in doc:
        raise UsageError(f"{model}: a model of {env} needs 'robot' and 'measurement' mappings")
    robot = robot_from_dict(pspec.RobotSpec, pspec.SegmentSpec, doc["robot"])
    # the stored robot already carries the fitted values: a new fit starts at scale 1 from it
    return robot, dict(doc["effects"]), Measurement.from_dict(doc["measurement"])


class _Lines:
    """Progress as plain timestamped lines on stderr, for output that is not a terminal (a log
    file, CI). Quiet for the first ``every_s`` seconds (a quick stage, or a refusal, prints
    nothing); then a line at most every ``every_s`` seconds with the stage, the elapsed time and,
    once ``cb(done, total, label)`` has given a total, an ETA; and one at the end."""

    def __init__(self, text: str, every_s: float = 5.0):
        self.text, self.every_s = text, every_s
        self.spoke = self.reporting = False

    def _say(self, msg: str) -> None:
        import time

        print(f"[{time.strftime('%H:%M:%S')}] {self.text}: {msg}", file=sys.stderr, flush=True)
        self.spoke = True

    def __enter__(self):
        import threading
        import time

        self.t0 = self.last = time.monotonic()
        self._stop = threading.Event()
        self._beat = threading.Thread(target=self._heartbeat, daemon=True)
        self._beat.start()
        return self

    def _heartbeat(self) -> None:
        """For stages that report no progress: a line every ``every_s`` s while they run."""
        import time

        while not self._stop.wait(self.every_s):
            if not self.reporting and time.monotonic() - self.last >= self.every_s:
                self._line(0, None, "running")

    def cb(self, done, total, label) -> None:
        """The stage's own progress report (the heartbeat then stays quiet)."""
        self.reporting = True
        self._line(done, total, label)

    def _line(self, done, total, label) -> None:
        import time

        now = time.monotonic()
        if now - self.last < self.every_s:
            return
        self.last = now
        el = now - self.t0
        eta = (f", about {el / done * (total - done):.0f} s left"
               if total and 0 < done < total else "")
        self._say(f"{label} ({done}/{total or '?'}, {el:.0f} s{eta})")

    def __exit__(self, *exc):
        import time

        self._stop.set()
        if self.spoke and exc[0] is None:
            self._say(f"done after {time.monotonic() - self.t0:.1f} s")
        return False


def _interactive() -> bool:
    return sys.stderr.isatty()


def _run_with_spinner(text, fn, *a, **kw):
    if not _interactive():
        with _Lines(text):
            return fn(*a, **kw)
    from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

    with Progress(SpinnerColumn(), TextColumn(text), TimeElapsedColumn(), transient=True) as p:
        p.add_task(text, total=None)
        return fn(*a, **kw)


def _run_with_bar(text, fn, *a, **kw):
    """Run fn(..., progress=cb) under a rich progress bar in a terminal, or with timestamped
    lines and an ETA on stderr otherwise; cb(done, total, label)."""
    if not _interactive():
        with _Lines(text) as lines:
            return fn(*a, progress=lines.cb, **kw)
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                  TimeElapsedColumn(), transient=True) as p:  # "n/?" while the total is unknown
        task = p.add_task(text, total=None)

        def cb(done, total, label):
            p.update(task, completed=done, total=total, description=f"{text}: {label}")

        return fn(*a, progress=cb, **kw)


def _effects_arg(s: str | None) -> list[str]:
    from .effects import REGISTRY

    if s in (None, "", "none"):
        return []
    names = [x.strip() for x in s.split(",") if x.strip()]
    for n in names:
        if n not in REGISTRY:
            raise UsageError(f"unknown effect {n!r}; known: {', '.join(sorted(REGISTRY))}")
    return names


def cmd_synth(a):
    if getattr(a, "loads", None) is not None:
        raise UsageError(f"{a.env}: --loads is for PaulSegment-v0 (extra segments hung)")
    if getattr(a, "approach", None) is not None:
        raise UsageError(f"{a.env}: --approach is for ScissorDTPM-v0 (backlash protocol)")
    from .envs.base import parse_effects
    from .logs import save_korn_raw
    from .replay import synth
    from .sim.simulator import Simulator

    robot, eff_model, meas = _robot_and_model(a.env, a.model)
    names = _effects_arg(a.effects)
    from .registration import loop_effect_defaults

    defaults = loop_effect_defaults(a.env)  # e.g. FiberSPA-v0: seed 004's measured values
    effects = parse_effects({**eff_model, **{n: dict(defaults.get(n, {})) for n in names}}, robot)
    if a.commands < 1:
        raise UsageError("--commands must be at least 1")
    log = _run_with_spinner("synthesising", synth, Simulator(robot, effects, meas), a.env,
                            a.commands, a.seed)
    out = Path(a.out)
    if a.format == "korn-raw":
        if robot.n_segments != 2:
            raise UsageError("korn-raw needs the two-segment robot")
        save_korn_raw(log, out)
    else:
        out = log.save(out)
    print(f"wrote {out} ({len(log)} samples, {a.commands} commands, effects: "
          f"{', '.join(names) or 'none'})")


def _sim_from(a):
    from .envs.base import parse_effects
    from .sim.simulator import Simulator

    robot, eff, meas = _robot_and_model(a.env, a.model)
    return Simulator(robot, parse_effects(eff, robot), meas)


def _period_arg(a) -> None:
    """--period S as a float (s), before any work: finite and > 0, and on a log (demo: --log)."""
    from .timestamps import check_period

    if getattr(a, "period", None) is None:
        return
    if a.cmd == "demo" and not a.log:
        raise UsageError("--period applies to the log given by --log; the demo's own log is "
                         "evenly sampled")
    try:
        a.period = check_period(a.period)
    except ValueError as e:
        raise UsageError(str(e)) from None


def _checked_log(a, robot, fits: bool):
    """``a.log`` loaded and checked before any work (softenvs.logcheck): its commands against
    ``robot``'s range [0, p_max] bar (clipped with --allow-out-of-range) and, when ``fits``, the
    excitation of every nominal parameter a fit fits."""
    from .fit import nominal_params
    from .logcheck import check_log_commands, pneumatic_range
    from .logs import load_log

    from .timestamps import print_notes

    # a sidecar of another env: one-line error (demo has no --env: its robot is the flagship's)
    log = load_log(a.log, p_max=None, env=getattr(a, "env", None),
                   period=getattr(a, "period", None))
    print_notes(a.log, log)  # --period used, or uneven sampling: one stderr line
    check_log_commands(a.log, log, pneumatic_range(robot, log),
                       nominal_params(robot) if fits else None,
                       getattr(a, "allow_out_of_range", False))
    return log


def cmd_replay(a):
    from .replay import replay_log

    sim = _sim_from(a)
    log = _checked_log(a, sim.robot, fits=False)
    _check_shape(log, sim, a.log)
    out = _run_with_spinner("replaying", replay_log, sim, log, a.env)
    path = out.save(a.out)
    print(f"wrote {path} ({len(out)} samples)")


def _check_shape(log, sim, name):
    if log.u.shape[1] != sim.nu:
        raise UsageError(f"{name}: {log.u.shape[1]} command columns, {sim.robot.name} has {sim.nu}")


def cmd_compare(a):
    from . import report as rp
    from .fit import kabsch, rmse, split_mask
    from .replay import replay

    sim = _sim_from(a)
    log = _checked_log(a, sim.robot, fits=False)
    _check_shape(log, sim, a.log)
    pos = _run_with_spinner("replaying", replay, sim, log.t, log.u)
    meas = log.positions()
    how, mount, tf = ("nominal", None, 0.8) if a.model is None else _compare_mounting(a, log)
    train = split_mask(log, tf)
    if a.model is None:  # an unfitted model: align the frames rigidly (the mounting transform)
        R, t = kabsch(pos.reshape(-1, 3), meas.reshape(-1, 3))
        pos = pos @ R.T + t
    elif how == "refit":  # a log it was not fitted on: its own mounting, on its training part
        R, t = kabsch(pos[train].reshape(-1, 3), meas[train].reshape(-1, 3))
        pos = pos @ R.T + t
        print(f"mounting refitted for this log; all other parameters from {a.model}")
    elif how == "log":  # one of the model's logs: the mounting fitted for it
        m0 = sim.measurement
        pos = ((pos - 1e3 * m0.translation_m) @ m0.rotation()) @ mount.rotation().T \
            + 1e3 * mount.translation_m
    err = pos - meas
    since = log.samples_since_change()
    settled = since >= min(3, int(since.max()))
    res = {"env": a.env, "log": str(a.log), "rmse_mm": rmse(err),
           "heldout_rmse_mm": rmse(err[~train]) if (~train).any() else float("nan"),
           "train_fraction": tf, "mounting": {"nominal": "fitted to the whole log",
                                              "refit": "refitted for this log",
                                              "log": "fitted with this log (model file)",
                                              "model": "model file"}[how],
           "per_sensor": {r: {"all_rmse_mm": rmse(err[:, i]),
                              "settled_rmse_mm": rmse(err[settled, i]),
                              "transient_rmse_mm": rmse(err[~settled, i])}
                          for i, r in enumerate(log.roles)}}
    for r, v in res["per_sensor"].items():
        print(f"{r:14s} all {v['all_rmse_mm']:.3f} mm  settled {v['settled_rmse_mm']:.3f} mm  "
              f"transient {v['transient_rmse_mm']:.3f} mm")
    if how == "refit":
        print(f"held-out RMSE (last {1 - tf:.0%} of the commands) {res['heldout_rmse_mm']:.3f} mm;"
              f" all {res['rmse_mm']:.3f} mm")
    if a.json:
        _write_text(a.json, json.dumps(res, indent=2))
    if a.report:
        html = rp.page(f"compare {Path(a.log).name}", [
            ("errors", rp.table([{"sensor": r, **{k: f"{x:.3f}" for k, x in v.items()}}
                                 for r, v in res["per_sensor"].items()],
                                ["sensor", "all_rmse_mm", "settled_rmse_mm", "transient_rmse_mm"])),
            ("measured vs simulated", rp._png(rp.fig_time(log, pos))),
            ("error over the workspace", rp._png(rp.fig_workspace_error(log, pos)))])
        _write_text(a.report, html)


def _fit_json(env, fit, model_file):
    return {"env": env, "effects": [e.name for e in fit.effects],
            "heldout_rmse_mm": fit.heldout_rmse_mm,
            "per_sensor_heldout_rmse_mm": fit.per_sensor_heldout_rmse_mm,
            "train_rmse_mm": fit.train_rmse_mm, "params": fit.params,
            "unidentified": fit.flags, "model_file": str(model_file)}


def calibrate(log, env, robot, effects: dict, start_nominal, train_fraction, auto=False,
              progress=None, ray=None):
    from .diagnose import auto_calibrate
    from .fit import fit_model

    if auto:
        return auto_calibrate(log, env, robot, effects, start_nominal, train_fraction, progress,
                              ray=ray)
    return fit_model(log, env, robot, effects, start_nominal=start_nominal,
                     train_fraction=train_fraction, progress=progress), []


def _print_rounds(rounds, doc):
    """--effects auto: one line per round (softenvs.autocal.round_line); doc["rounds"] for --json."""
    from .autocal import round_line

    if rounds:
        doc["rounds"] = rounds
    for r in rounds:
        print(round_line(r))


def cmd_calibrate(a):
    from .modelfile import save_model

    if len(a.log) > 1 and (a.effects or "none") == "auto":
        raise UsageError("--effects auto takes one log (the diagnosis ranks effects on one log); "
                         "name the effects (e1,e2 or +e1) to fit several logs")
    robot, eff_model, _ = _robot_and_model(a.env, a.model)
    logs = _checked_logs(a, robot)
    log = logs[0] if len(logs) == 1 else logs
    spec = a.effects or "none"
    auto = spec == "auto"
    if spec == "none":
        effects = {}
    elif auto:
        effects = dict(eff_model)
    elif spec.startswith("+"):
        effects = dict(eff_model)
        for n in _effects_arg(spec[1:]):
            effects[n] = {}
    else:
        effects = {n: eff_model.get(n, {}) for n in _effects_arg(spec)}
    with _ray_session(_ray_for_calibrate(a, auto)):  # --ray: each round's candidate fits
        fit, rounds = _run_with_bar("calibrating", calibrate, log, a.env, robot, effects,
                                    None, a.train_fraction, auto, ray=a.ray if auto else None)
    out = save_model(a.out, a.env, fit.robot, fit.measurement, fit.effects,
                     {**_logs_provenance(a, logs, fit), "heldout_rmse_mm": fit.heldout_rmse_mm,
                      "nominal": fit.nominal, "rounds": rounds})
    doc = _fit_json(a.env, fit, out)
    doc["logs"] = _logs_json(a, logs, fit)
    _print_rounds(rounds, doc)
    print(f"effects: {', '.join(doc['effects']) or 'none'}; held-out RMSE "
          f"{fit.heldout_rmse_mm:.3f} mm (" + ", ".join(
              f"{k} {v:.3f}" for k, v in fit.per_sensor_heldout_rmse_mm.items()) + ")")
    if len(logs) > 1:  # the pooled error above; each log's beside it
        print(f"held-out RMSE of each of the {len(logs)} logs (one robot, each its own mounting):")
        for r in doc["logs"]:
            m = r["mounting"]
            print(f"  {r['path']}: {r['heldout_rmse_mm']:.3f} mm (" + ", ".join(
                f"{k} {v:.3f}" for k, v in r["per_sensor_heldout_rmse_mm"].items())
                + "); mounting [" + ", ".join(f"{1e3 * v:.2f}" for v in m["translation_m"])
                + f"] mm, rotation {np.linalg.norm(m['rotvec_rad']):.4f} rad")
    for f in fit.flags:
        print(f"not identified: {f}")
    if a.json:
        _write_text(a.json, json.dumps(doc, indent=2))
    print(f"wrote {out}")


def log_digest(log) -> str:
    """A log's identity for model files: SHA-256 (first 16 hex digits) of its commands and
    measured positions as loaded (not the file's bytes nor its time stamps: the same log read
    from a moved file or with --period is the same log)."""
    import hashlib

    h = hashlib.sha256(np.ascontiguousarray(log.u, float).tobytes())
    h.update(np.ascontiguousarray(log.positions(), float).tobytes())
    return h.hexdigest()[:16]


def _checked_logs(a, robot) -> list:
    """calibrate's logs (``a.log``: a list of paths), each loaded and checked as ``_checked_log``
    checks one log; the same log given twice is refused (one line)."""
    logs, seen = [], {}
    for path in a.log:
        log = _checked_log(argparse.Namespace(**{**vars(a), "log": path}), robot, fits=True)
        key = log_digest(log)
        if key in seen:
            raise UsageError(f"{path}: the same log as {seen[key]} (given twice)")
        seen[key] = path
        logs.append(log)
    return logs


def _logs_json(a, logs, fit) -> list:
    """Each fitted log: path, digest, held-out RMSE (mm) and its mounting (base sensor ->
    robot: translation m, rotation vector rad) for --json and the model file's provenance."""
    return [{"path": str(path), "digest": log_digest(log), "heldout_rmse_mm": part.heldout_rmse_mm,
             "train_rmse_mm": part.train_rmse_mm,
             "per_sensor_heldout_rmse_mm": part.per_sensor_heldout_rmse_mm,
             "mounting": {k: v for k, v in part.measurement.to_dict().items()
                          if k != "noise_m"}}
            for path, log, part in zip(a.log, logs, fit.logs)]


def _logs_provenance(a, logs, fit) -> dict:
    """The model file's record of the logs it was fitted on (``log``: the path, one log only;
    ``logs``: each one's path, digest, held-out RMSE and mounting; ``train_fraction``)."""
    out = {"log": str(a.log[0])} if len(logs) == 1 else {}
    return {**out, "logs": _logs_json(a, logs, fit), "train_fraction": float(a.train_fraction)}


def _compare_mounting(a, log):
    """How compare --model places this log's measurements: ("model", None) the model file's
    mounting (the log it was fitted on, or a file that records no logs); ("log", Measurement) the
    mounting fitted for this log in a several-log fit; ("refit", None) a log the model was not
    fitted on: its mounting refitted in closed form. Also the train fraction (provenance, else
    0.8)."""
    from .modelfile import MEASUREMENT_FIELDS, load_model
    from .sim.simulator import Measurement
    from .validate import check_vector

    prov = load_model(a.model).get("provenance") or {}
    tf = float(prov.get("train_fraction", 0.8))
    entries = prov.get("logs")
    if isinstance(entries, list):
        key = log_digest(log)
        for i, e in enumerate(entries):
            if isinstance(e, dict) and e.get("digest") == key:
                if len(entries) == 1:
                    return "model", None, tf
                m = e.get("mounting")
                if not isinstance(m, dict):
                    raise ValueError(f"{a.model}: provenance.logs[{i}].mounting must be a mapping")
                for k in ("translation_m", "rotvec_rad"):
                    n, lo, hi, unit = MEASUREMENT_FIELDS[k]
                    check_vector(str(a.model), f"provenance.logs[{i}].mounting.{k}", m.get(k),
                                 n, lo, hi, unit)
                return "log", Measurement.from_dict(m), tf
        return "refit", None, tf
    if "log" in prov:  # a one-log file without digests: the same path is the same log
        same = Path(str(prov["log"])).resolve() == Path(a.log).resolve()
        return ("model" if same else "refit"), None, tf
    return "model", None, tf


def next_step(doc: dict, log_path, env: str, model=None) -> str:
    """What to run after a diagnosis, from its verdict: the calibrate command that adds the
    effects that help, or why there is nothing to add from the library."""
    v = doc.get("verdict") or {}
    kind = v.get("kind")
    base = f"softenvs calibrate {log_path} --env {env}" + (f" --model {model}" if model else "")
    if kind == "explained":
        return "nothing to add: the model is within the noise; " + base + " --out model.yaml"
    if kind == "unexplained" or not doc["ranking"]:
        return ("no effect in the library explains the residual (see the verdict); write the "
                "missing effect, or split the log where the verdict finds a change point")
    names = v.get("effects") or [doc["ranking"][0]["effect"]]
    from .plugins import loaded_sources

    plugins = "".join(f" --plugin {s}" for s in loaded_sources())  # what the effects need
    return base + plugins + " --effects +" + ",".join(names) + " --out model.yaml"


def _checks_table(checks: dict) -> str:
    """The data checks as a two-column table (lists joined, floats to 4 digits)."""
    from . import report as rp

    def fmt(v):
        if isinstance(v, float):
            return f"{v:.4g}"
        if isinstance(v, (list, tuple)):
            return ", ".join(fmt(x) for x in v) or "none"
        if isinstance(v, dict):
            return "; ".join(f"{k}: {fmt(x)}" for k, x in v.items())
        return str(v)

    return rp.table([{"check": k.replace("_", " "), "value": fmt(v)} for k, v in checks.items()],
                    ["check", "value"])


def diagnose_report(log, doc, extras, robot, log_path, env, out_html):
    from . import report as rp

    base = extras["base"]
    res = base.residual(log)
    from .verdict import RANKING_COLUMNS, html_section, ranking_rows

    secs = [html_section(doc), ("next step", f"<pre>{html.escape(next_step(doc, log_path, env))}</pre>"),
            ("ranking", rp.table(ranking_rows(doc), RANKING_COLUMNS)),
            ("data checks", _checks_table(extras["checks"])),
            ("where the model fails over the workspace",
             rp._png(rp.fig_workspace_error(log, base.sim_pos))),
            ("loops", rp._png(rp.fig_loops(log, res, robot))),
            ("residual vs. the other segment's command", rp._png(rp.fig_other_segment(log, res, robot))),
            ("residual within holds", rp._png(rp.fig_within_hold(log, res))),
            ("residual over time", rp._png(rp.fig_over_time(log, res))),
            ("correlations", rp._png(rp.fig_correlations(extras["correlations"])))]
    for r in doc["ranking"][:2]:
        f = extras["fits"][r["effect"]]
        secs.append((f"before / after adding {r['effect']}",
                     rp._png(rp.fig_time(log, f.sim_pos, f"with {r['effect']}: held-out "
                                                          f"{f.heldout_rmse_mm:.3f} mm",
                                         train=base.train))))
    _write_text(out_html, rp.page(f"diagnosis of {Path(log_path).name}", secs))


def report_paths(report, logs) -> list:
    """diagnose's --report file of each log: ``report`` itself for one log; for several,
    ``<report stem>-<log stem><report suffix>`` beside it (diagnosis.html with D.csv and P.csv:
    diagnosis-D.html, diagnosis-P.html). Two logs of one stem are refused (one line)."""
    if report is None:
        return []
    logs = logs if isinstance(logs, list) else [logs]
    if len(logs) == 1:
        return [report]
    r = Path(report)
    if not r.name or r.name in (".", ".."):
        raise UsageError(f"--report {report}: not a file name")
    out, seen = [], {}
    for lg in logs:
        stem = Path(lg).stem
        q = r.with_name(f"{r.stem}-{stem}{r.suffix}")
        if stem in seen:
            raise UsageError(f"--report {report}: logs {seen[stem]} and {lg} would both write "
                             f"{q}; rename one, or diagnose them one at a time")
        seen[stem] = lg
        out.append(q)
    return out


def _ray_for_calibrate(a, auto: bool):
    """``a`` for _ray_session when calibrate distributes fits (--effects auto), else a note on
    stderr that --ray has nothing to run (one fit) and None."""
    if a.ray is not None and not auto:
        print("softenvs: note: --ray runs the candidate fits of --effects auto; this calibration "
              "is one fit, run here", file=sys.stderr)
        return None
    return a


@contextlib.contextmanager
def _ray_session(a):
    """--ray [ADDRESS]: Ray started or joined for the command (softenvs.parallel.session, before
    the fits; a bad address or a missing Ray is a one-line error) and a stderr line saying so."""
    from .parallel import session

    with session(getattr(a, "ray", None) if a is not None else None) as info:
        if info is not None:
            print(f"ray {info['address']}: {info['nodes']} node(s), {info['cpus']:g} CPUs",
                  file=sys.stderr)
        yield info


def _print_diagnoses(a, results) -> None:
    """Each log's ranking, verdict and next step (a ``== LOG`` line above each of several)."""
    for path, (doc, _) in zip(a.log, results):
        if len(a.log) > 1:
            print(f"== {path}")
        _print_ranking(doc)
        print(f"next: {next_step(doc, path, a.env, a.model)}")


def _diagnosis_json(docs: list, **kw) -> str:
    """--json: one log's document as it is; several logs' as a list, in the order given."""
    return json.dumps(docs[0] if len(docs) == 1 else docs, indent=2, **kw)


def cmd_diagnose(a):
    from .diagnose import diagnose, diagnose_many

    robot, eff_model, _ = _robot_and_model(a.env, a.model)
    logs = _checked_logs(a, robot)  # every log checked before any fit; one given twice refused
    kw = dict(start_nominal=None, train_fraction=a.train_fraction,
              candidates=_candidates_arg(a))
    with _ray_session(a):
        if len(logs) == 1:
            results = [_run_with_bar("diagnosing", diagnose, logs[0], a.env, robot, eff_model,
                                     log_name=str(a.log[0]), ray=a.ray, **kw)]
        else:  # every (log, candidate) fit at once
            results = _run_with_bar(f"diagnosing {len(logs)} logs", diagnose_many,
                                    [((lg, a.env, robot, eff_model), {**kw, "log_name": str(p)})
                                     for p, lg in zip(a.log, logs)], ray=a.ray)
    _print_diagnoses(a, results)
    if a.json:  # with the data checks (time_stamps among them)
        _write_text(a.json, _diagnosis_json([{**doc, "data_checks": ex["checks"]}
                                             for doc, ex in results]))
    for path, log, (doc, extras), rep in zip(a.log, logs, results,
                                             report_paths(a.report, a.log)):
        diagnose_report(log, doc, extras, robot, path, a.env, rep)


def _candidates_arg(a) -> list[str] | None:
    """--candidates e1,e2 as a list (None: every candidate of the robot)."""
    spec = getattr(a, "candidates", None)
    if not spec:
        return None
    return [n.strip() for n in spec.split(",") if n.strip()]


def _print_ranking(doc):
    print(f"baseline held-out RMSE {doc['baseline']['heldout_rmse_mm']:.3f} mm, noise floor "
          f"{doc['noise_floor_mm']:.3f} mm")
    for i, r in enumerate(doc["ranking"]):
        ci = r.get("improvement_ci95")
        print(f"{i + 1}. {r['effect']:13s} {r['heldout_rmse_mm']:.3f} mm "
              f"({100 * r['improvement']:+.0f} %"
              + (f", 95 % CI {100 * ci[0]:+.0f} .. {100 * ci[1]:+.0f} %" if ci else "") + ")")
    if "verdict" in doc:
        print(f"verdict: {doc['verdict']['kind']}: {doc['verdict']['text']}")


#: the demo's log length and how many candidates it fits (the strongest residual signatures
#: first): the loop in about a minute of compute on two cores; diagnose itself fits every one
DEMO_COMMANDS = 60
DEMO_SCREEN = 4


def cmd_demo(a):
    from .diagnose import diagnose
    from .envs.base import parse_effects
    from .fit import fit_model, start_from
    from .replay import synth
    from .robots.pneumatic import spec as pspec
    from .sim.simulator import Simulator

    out = Path(a.out)
    env = "SoftPneumatic2Seg-v0"
    robot = pspec.RobotSpec()
    log = _checked_log(a, robot, fits=True) if a.log else None  # before anything is written
    out.mkdir(parents=True, exist_ok=True)
    if a.log:
        log_path = a.log
        hidden = "unknown"
    else:
        hidden = "creep"
        log = synth(Simulator(robot, parse_effects([hidden], robot)), env, a.commands, a.seed)
        log_path = str(log.save(out / "demo_log.csv"))
        print(f"synthesised {log_path}: {a.commands} commands, hidden effect kept secret "
              f"from the diagnosis (it is '{hidden}')")
    doc, extras = _run_with_bar("diagnosing", diagnose, log, env, robot, {}, log_name=log_path,
                                screen=DEMO_SCREEN)
    screened = [c["effect"] for c in doc["considered"] if c.get("why", "").startswith("screened")]
    print(f"fitted the {len(doc['ranking'])} candidates whose residual signature is strongest "
          f"(screened out: {', '.join(screened) or 'none'}; 'softenvs diagnose' fits all)")
    _print_ranking(doc)
    _write_text(out / "diagnosis.json", json.dumps({**doc, "data_checks": extras["checks"]},
                                                   indent=2))
    diagnose_report(log, doc, extras, robot, log_path, env, out / "report.html")
    top = doc["ranking"][0]["effect"]
    kw = start_from(extras["fits"][top])  # warm start: the diagnosis already fitted it
    fit = _run_with_bar(f"calibrating with {top}", fit_model, log, env, robot, **kw)
    from .modelfile import save_model

    save_model(out / "model.yaml", env, fit.robot, fit.measurement, fit.effects,
               {"log": log_path, "heldout_rmse_mm": fit.heldout_rmse_mm, "nominal": fit.nominal})
    _effect_plots(out)
    print()
    print("| step | held-out RMSE (mm) |")
    print("|---|---|")
    print(f"| nominal model | {doc['baseline']['heldout_rmse_mm']:.3f} |")
    print(f"| + {top} (named by diagnose) | {fit.heldout_rmse_mm:.3f} |")
    print(f"\nnoise floor {doc['noise_floor_mm']:.3f} mm; hidden effect: {hidden}; "
          f"report {out / 'report.html'}, model {out / 'model.yaml'}")


def _effect_plots(out: Path):
    """The hysteresis loop and segment 2's crosstalk motion, as PNGs."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .envs.base import parse_effects
    from .outputs import atomic_paths
    from .robots.pneumatic import spec as pspec
    from .sim.simulator import Simulator

    robot = pspec.RobotSpec()
    fig, ax = plt.subplots(figsize=(5, 4))
    ps = np.r_[np.linspace(0, 1.6, 33), np.linspace(1.6, 0, 33)]
    for w in (0.0, 0.06, 0.12):
        sim = Simulator(robot, parse_effects({"hysteresis": {"width_bar": [w, w]}}, robot))
        x = []
        for p in ps:
            sim.command([p, 0, 0, 0, 0, 0])
            sim.advance(2.0)
            x.append(-1e3 * sim.measure(noise=False)[0, 0])
        ax.plot(ps, x, label=f"width {w} bar")
    ax.set_xlabel("chamber 1 pressure (bar)")
    ax.set_ylabel("proximal tip deflection (mm)")
    ax.set_title("hysteresis: up and down sweep")
    ax.legend()
    with atomic_paths(out / "hysteresis_loop.png") as tmp:
        fig.savefig(tmp, dpi=100, bbox_inches="tight")
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(5, 4))
    for name, eff in (("no crosstalk", None), ("crosstalk", ["crosstalk"])):
        sim = Simulator(robot, parse_effects(eff, robot))
        sim.model.opt.gravity[:] = 0
        eta = []
        for p in ps[:33]:
            sim.command([p, 0, 0, 0, 0, 0])
            sim.advance(2.0)
            sim.measure(noise=False)
            pos, rot = sim.tip_poses()
            l2 = robot.segments[1].length + robot.connector_length
            eta.append(1e3 * np.linalg.norm(pos[1] - pos[0] - rot[0] @ [0, 0, l2]))
        ax.plot(ps[:33], eta, label=name)
    ax.set_xlabel("proximal chamber 1 pressure (bar)")
    ax.set_ylabel("|eta_2|: distal tip off the rigid extension (mm)")
    ax.set_title("crosstalk: segment 2's unintended motion")
    ax.legend()
    with atomic_paths(out / "crosstalk.png") as tmp:
        fig.savefig(tmp, dpi=100, bbox_inches="tight")
    plt.close(fig)


# ---- robots outside the pneumatic machinery: the channel-based loop of softenvs.loop
def _generic_adapter(env: str):
    from .loop import ADAPTERS, adapter_for

    return adapter_for(env) if env in ADAPTERS else None


def _generic_names(ad, spec: str | None) -> list[str]:
    names = [n.strip() for n in (spec or "").split(",") if n.strip()]
    for n in names:
        if n not in ad.candidates():
            raise UsageError(f"unknown effect {n!r} for {ad.env_id}; known: "
                             f"{', '.join(ad.candidates())}")
    return names


def generic_synth(a, ad):
    if a.model is not None or a.format != "canonical":
        raise UsageError(f"{a.env}: synth takes no --model and writes the canonical format only")
    if a.commands < 1:
        raise UsageError("--commands must be at least 1")
    names = _generic_names(ad, a.effects)
    kw = {}
    if getattr(a, "loads", None) is not None:  # seed 001's load tests: points repeated per load
        if ad.env_id != "PaulSegment-v0":
            raise UsageError(f"{a.env}: --loads is for PaulSegment-v0 (extra segments hung)")
        try:
            kw["loads"] = [int(v) for v in a.loads.split(",") if v.strip()]
        except ValueError:
            raise UsageError(f"--loads must be counts like 0,1,2, got {a.loads!r}") from None
        if not kw["loads"] or any(v not in (0, 1, 2) for v in kw["loads"]):
            raise UsageError(f"--loads must be extra-segment counts among 0, 1, 2, got {a.loads!r}")
    if getattr(a, "approach", None) is not None:  # expose joint play: reach each target from either side
        if ad.env_id != "ScissorDTPM-v0":
            raise UsageError(f"{a.env}: --approach is for ScissorDTPM-v0 (backlash protocol)")
        kw["approach"] = a.approach
    log = _run_with_spinner("synthesising", ad.synth, a.commands, a.seed, names or None, **kw)
    out = log.save(a.out)
    print(f"wrote {out} ({len(log)} samples, {a.commands} commands, effects: "
          f"{', '.join(names) or 'none'})")


def _generic_model(a, ad):
    """(nominal values, {effect: params}, provenance) of --model, or the nominal robot's."""
    from .loop import model as lm

    if a.model is None:
        return {p.name: p.start for p in ad.nominal}, {}, {}
    return lm.read(a.model, ad)


def _generic_checked_log(a, ad, fits: bool):
    """``a.log`` loaded by the robot's adapter and checked before any work (softenvs.logcheck):
    its commands against ``ad.command_range()`` (clipped with --allow-out-of-range) and, when
    ``fits``, the excitation of every nominal parameter (``ad.nominal``)."""
    from .logcheck import check_log_commands

    from .timestamps import print_notes

    log = ad.load_log(a.log, check_range=False, period=getattr(a, "period", None))
    print_notes(a.log, log)  # --period used, or uneven sampling: one stderr line
    check_log_commands(a.log, log, ad.command_range(), ad.nominal if fits else None,
                       getattr(a, "allow_out_of_range", False))
    return log


def _generic_checked_logs(a, ad) -> list:
    """calibrate's logs (``a.log``: a list of paths), each loaded and checked as
    ``_generic_checked_log`` checks one; the same log given twice is refused (one line)."""
    import hashlib

    logs, seen = [], {}
    for path in a.log:
        log = _generic_checked_log(argparse.Namespace(**{**vars(a), "log": path}), ad, fits=True)
        h = hashlib.sha256(np.ascontiguousarray(log.u, float).tobytes())
        h.update(np.ascontiguousarray(ad.measured(log), float).tobytes())
        if h.hexdigest() in seen:
            raise UsageError(f"{path}: the same log as {seen[h.hexdigest()]} (given twice)")
        seen[h.hexdigest()] = path
        logs.append(log)
    return logs


def _generic_effects(ad, eff: dict):
    return [ad.make_effect(n, v) for n, v in eff.items()]


def generic_calibrate(a, ad):
    from .loop import generic
    from .loop import model as lm

    if len(a.log) > 1 and (a.effects or "none") == "auto":
        raise UsageError("--effects auto takes one log (the diagnosis ranks effects on one log); "
                         "name the effects (e1,e2 or +e1) to fit several logs")
    logs = _generic_checked_logs(a, ad)
    log = logs[0] if len(logs) == 1 else logs
    start, eff_model, _ = _generic_model(a, ad)
    start = start if a.model is not None else None
    spec = a.effects or "none"
    rounds = []
    if spec == "auto":  # forward selection driven by the verdict (softenvs.autocal)
        with _ray_session(a):  # --ray: each round's candidate fits
            fit, rounds = _run_with_spinner("auto-calibrating", generic.auto_calibrate, log, ad,
                                            dict(eff_model), a.train_fraction, start, ray=a.ray)
    else:
        _ray_for_calibrate(a, False)  # one fit: --ray has nothing to run
        if spec.startswith("+"):  # the model's effects (from their values) plus these
            if a.model is None:
                raise UsageError(f"{a.env}: '+effect' adds to --model's effects; give --model")
            effects = dict(eff_model)
            effects.update({n: {} for n in _generic_names(ad, spec[1:])})
        else:
            effects = {n: eff_model.get(n, {})
                       for n in ([] if spec == "none" else _generic_names(ad, spec))}
        fit = _run_with_spinner("calibrating", generic.calibrate, log, ad, effects,
                                a.train_fraction, start)
    out = lm.save_fit(a.out, fit, a.log[0] if len(logs) == 1 else a.log, a.train_fraction,
                      rounds)
    doc = {"env": a.env, "effects": [e.name for e in fit.effects],
           "heldout_rmse_mm": fit.heldout_rmse_mm, "per_sensor_heldout_rmse": fit.heldout_rmse,
           "heldout_score": fit.heldout_score, "params": fit.params, "unidentified": fit.flags,
           "model_file": str(out),
           "logs": [{"path": str(p), **r} for p, r in zip(a.log, fit.logs)]}
    _print_rounds(rounds, doc)
    print(f"effects: {', '.join(doc['effects']) or 'none'}; held-out " + ", ".join(
        f"{k} {v:.4g}" for k, v in fit.heldout_rmse.items())
        + f"; score {fit.heldout_score:.3f} (noise units)")
    if len(logs) > 1:  # the pooled error above; each log's beside it
        print(f"held-out error of each of the {len(logs)} logs (one robot):")
        for r in doc["logs"]:
            print(f"  {r['path']}: " + ", ".join(f"{k} {v:.4g}" for k, v in
                                                 r["heldout_rmse"].items())
                  + f"; score {r['heldout_score']:.3f}")
    for f in fit.flags:
        print(f"not identified: {f}")
    if a.json:
        _write_text(a.json, json.dumps(doc, indent=2, default=float))
    print(f"wrote {out}")


def generic_diagnose(a, ad):
    from .loop import generic

    logs = _generic_checked_logs(a, ad)  # every log checked before any fit
    start, eff_model, _ = _generic_model(a, ad)
    cands = _candidates_arg(a)
    if cands is not None:
        bad = [n for n in cands if n not in ad.candidates()]
        if bad:
            raise UsageError(f"unknown candidate effect(s) {', '.join(bad)} for {ad.env_id}; "
                             f"known: {', '.join(ad.candidates())}")
    kw = dict(train_fraction=a.train_fraction, candidates=cands)
    start = start if a.model is not None else None
    with _ray_session(a):
        if len(logs) == 1:
            results = [_run_with_spinner("diagnosing", generic.diagnose, logs[0], ad, eff_model,
                                         start, log_name=str(a.log[0]), ray=a.ray, **kw)]
        else:  # every (log, candidate) fit at once
            results = _run_with_spinner(
                f"diagnosing {len(logs)} logs", generic.diagnose_many,
                [((lg, ad, eff_model, start), {**kw, "log_name": str(p)})
                 for p, lg in zip(a.log, logs)], ray=a.ray)
    _print_diagnoses(a, results)
    if a.json:  # with the data checks: the time stamps as read (softenvs.timestamps)
        from .timestamps import entry

        _write_text(a.json, _diagnosis_json([{**doc, "data_checks": {"time_stamps": entry(lg)}}
                                             for lg, (doc, _) in zip(logs, results)],
                                            default=float))
    for path, log, (doc, extras), rep in zip(a.log, logs, results,
                                             report_paths(a.report, a.log)):
        _generic_report(a, ad, path, log, doc, extras, rep)


def _generic_report(a, ad, path, log, doc, extras, out_html) -> None:
    """The channel loop's diagnosis report of one log (verdict, ranking, measured vs simulated)."""
    from . import report as rp
    from .loop.compare import fig_channels
    from .verdict import RANKING_COLUMNS, html_section, ranking_rows

    meas = np.asarray(ad.measured(log), float)
    secs = [html_section(doc),
            ("next step", f"<pre>{html.escape(next_step(doc, path, a.env, a.model))}</pre>"),
            ("ranking (improvement: fall of the noise-weighted held-out score)",
             rp.table(ranking_rows(doc), RANKING_COLUMNS)),
            ("current model: measured vs simulated",
             rp._png(fig_channels(log, ad, extras["base"].pred, meas,
                                  train_fraction=a.train_fraction)))]
    for r in doc["ranking"][:1]:
        f = extras["fits"][r["effect"]]
        secs.append((f"with {r['effect']}", rp._png(fig_channels(
            log, ad, f.pred, meas, f"with {r['effect']}: held-out score "
            f"{f.heldout_score:.3f} noise units", train_fraction=a.train_fraction))))
    _write_text(out_html, rp.page(f"diagnosis of {Path(path).name}", secs))


def generic_replay(a, ad):
    log = _generic_checked_log(a, ad, fits=False)
    ad.check_log(log)
    nominal, eff, _ = _generic_model(a, ad)
    out = _run_with_spinner("replaying", ad.simulated_log, log, nominal,
                            _generic_effects(ad, eff))
    out.meta["source"] = (f"softenvs replay {a.log} --env {a.env}"
                          + (f" --model {a.model}" if a.model else "") + " (noise-free)")
    path = out.save(a.out)
    print(f"wrote {path} ({len(out)} samples)")


def generic_compare(a, ad):
    from .loop import compare as lc

    log = _generic_checked_log(a, ad, fits=False)
    nominal, eff, prov = _generic_model(a, ad)
    tf = float(prov.get("train_fraction", 0.8))
    doc, pred, meas = _run_with_spinner("replaying", lc.compare, log, ad, nominal,
                                        _generic_effects(ad, eff), tf)
    doc.update(log=str(a.log), model=a.model)
    for r in doc["channels"]:
        held = (f"  held-out {r['heldout_rmse']:.4g} {r['unit']} "
                f"({r['heldout_rmse_noise']:.2f} noise)" if "heldout_rmse" in r else "")
        print(f"{r['channel']:14s} {r['rmse']:.4g} {r['unit']} ({r['rmse_noise']:.2f} noise)"
              + held)
    hs = doc["heldout_score"]
    print(f"score {doc['score']:.3f} noise units" + (f", held-out {hs:.3f}" if hs is not None
                                                     else ""))
    if a.json:
        _write_text(a.json, json.dumps(doc, indent=2, default=float))
    if a.report:
        _write_text(a.report, lc.report_html(log, ad, doc, pred, meas,
                                             f"compare {Path(a.log).name}"))


GENERIC = {"synth": generic_synth, "calibrate": generic_calibrate, "diagnose": generic_diagnose,
           "replay": generic_replay, "compare": generic_compare}


class _HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Adds "(default: X)" to an option's help, unless it has no default (None, a flag) or its
    help already says what the default is; keeps the example epilog's line breaks."""

    def _get_help_string(self, action):
        if action.default in (None, False) or "default" in (action.help or ""):
            return action.help
        return super()._get_help_string(action)

    def _fill_text(self, text, width, indent):
        return "\n".join(indent + line if line.startswith("  ") else
                         argparse.HelpFormatter._fill_text(self, line, width, indent)
                         for line in text.splitlines())


def build_parser() -> argparse.ArgumentParser:
    from . import __version__
    from .registration import ENVS

    ap = argparse.ArgumentParser(prog="softenvs", description=__doc__)
    ap.add_argument("--version", action="version", version=f"softenvs {__version__}")
    sub = ap.add_subparsers(dest="cmd", required=True)

    def common(p, log=True, several=False):
        if several:
            p.add_argument("log", nargs="+", help="measured logs of one robot: canonical CSV "
                           "(+ JSON sidecar) or raw EM-tracker logs of the flagship; several: "
                           "one robot fitted to all, each log with its own mounting and held-out "
                           "part")
        elif log:
            p.add_argument("log", help="measured log: canonical CSV (+ JSON sidecar) or a raw "
                                       "EM-tracker log of the flagship")
        p.add_argument("--env", default=None,
                       help="env id (" + ", ".join(ENVS) + "); default: the env the log's "
                            "sidecar names, else SoftPneumatic2Seg-v0")
        p.add_argument("--model", default=None,
                       help="model file from 'softenvs calibrate' (YAML); default: the nominal "
                            "robot")
        plugin(p)
        if log:
            allow_out_of_range(p)
            period(p)

    def plugin(p):
        p.add_argument("--plugin", action="append", default=None, metavar="FILE_OR_MODULE",
                       help="load your own effects from this Python file or module (an Effect "
                            "subclass with @register; README 'Your own effect'); repeatable")

    def period(p):
        p.add_argument("--period", default=None, metavar="S",
                       help="sampling period in s (finite, > 0): time the log's rows by "
                            "index x S instead of its time stamps, for stamps that repeat "
                            "(coarse clocks); default: the stamps (repeated ones are refused)")

    def allow_out_of_range(p):
        p.add_argument("--allow-out-of-range", action="store_true",
                       help="clip commands outside the robot's range into it, with a warning on "
                            "stderr (for a regulator known to saturate), instead of refusing the "
                            "log; ranges (spec defaults; a --model robot's p_max counts): "
                            "SoftPneumatic* [0, 1.8] bar, FiberSPA [0, 0.4] bar, PaulSegment "
                            "[-1000, 1000] ms valve time, TrunkArm [0, 120] kPa, ScissorDTPM "
                            "[1100, 1700] us pulse width")

    def force(p):
        from .outputs import FORCE_HELP

        p.add_argument("--force", action="store_true", help=FORCE_HELP)

    def ray(p, what):
        p.add_argument("--ray", nargs="?", const="local", default=None, metavar="ADDRESS",
                       help=f"run {what} as Ray tasks (extra 'cluster'): --ray alone starts a "
                            "local instance, --ray HOST:PORT (or auto) joins that cluster, "
                            "whose workers need softenvs; put it after the logs or write "
                            "--ray=ADDRESS; default: a process pool on this machine")

    def cmd(name, help, example):
        return sub.add_parser(name, help=help, description=help.replace("%%", "%"),
                              formatter_class=_HelpFormatter, epilog="example:\n  " + example)

    p = cmd("synth", "synthesise a log with the robot's own data protocol (the seed paper's), "
            "optionally with hidden effects", "softenvs synth --env SoftPneumatic2Seg-v0 "
            "--effects creep --commands 200 --seed 0 --out log.csv")
    common(p, log=False)
    p.add_argument("--effects", default=None,
                   help="effects to hide in the log, e1,e2 (softenvs list effects --env ID); "
                        "default: none")
    p.add_argument("--commands", type=int, default=500, help="number of commands (holds)")
    p.add_argument("--seed", type=int, default=0, help="random seed: fixes commands and noise")
    p.add_argument("--format", choices=["canonical", "korn-raw"], default="canonical",
                   help="canonical: CSV (t_s, commands, positions in mm) + JSON sidecar; "
                        "korn-raw: the raw EM-tracker format of the flagship's lab")
    p.add_argument("--loads", default=None,
                   help="PaulSegment-v0: repeat the points under these loads (extra segments, "
                        "e.g. 0,1,2), recorded in the log")
    p.add_argument("--approach", choices=["direct", "bidirectional"], default=None,
                   help="ScissorDTPM-v0: 'bidirectional' precedes every target by a pre-position "
                        "50 us to a random side per servo, so joint play shows (default: direct)")
    p.add_argument("--out", required=True, help="log to write (CSV; the sidecar goes beside it)")
    force(p)
    p.set_defaults(fn=cmd_synth)
    p = cmd("replay", "run a log's commands through the simulator and write the simulated, "
            "noise-free log in the same format", "softenvs replay log.csv --model model.yaml "
            "--out sim.csv")
    common(p)
    p.add_argument("--out", required=True, help="simulated log to write (CSV + sidecar)")
    force(p)
    p.set_defaults(fn=cmd_replay)
    p = cmd("compare", "error of the simulator against a log, per sensor or channel, in its "
            "unit (mm, V, rad, kg) and in noise units", "softenvs compare log.csv --model "
            "model.yaml --report compare.html")
    common(p)
    p.add_argument("--json", default=None, help="also write the numbers as JSON here")
    p.add_argument("--report", default=None, help="write an HTML report (plots) here")
    force(p)
    p.set_defaults(fn=cmd_compare)
    p = cmd("calibrate", "fit the nominal model (and effects) on the first commands, report the "
            "error on the held-out rest, and write a model file for gym.make(ID, model=FILE)",
            "softenvs calibrate log.csv --effects +creep --out model.yaml\n  softenvs calibrate "
            "day1.csv day2.csv --effects creep --out model.yaml   # one robot, two mountings")
    common(p, several=True)
    p.add_argument("--effects", default="none",
                   help="auto: add effects while the diagnosis finds one that helps; none: the "
                        "nominal model; e1,e2: exactly these; +e1: --model's effects plus e1")
    p.add_argument("--train-fraction", type=float, default=0.8,
                   help="share of the commands fitted (first), the rest held out (1)")
    p.add_argument("--out", required=True, help="model file to write (softenvs-model/1 YAML)")
    p.add_argument("--json", default=None, help="also write the fit (parameters with units and "
                                               "95 %% intervals, errors) as JSON here")
    ray(p, "the candidate fits of each --effects auto round")
    force(p)
    p.set_defaults(fn=cmd_calibrate)
    p = cmd("diagnose", "which physical effect is the model missing? Fits the model, adds each "
            "candidate effect, ranks them by held-out error removed (with 95 %% bootstrap "
            "intervals) and gives a verdict", "softenvs diagnose log.csv --report "
            "diagnosis.html --json diagnosis.json")
    common(p, log=False)
    p.add_argument("log", nargs="+", help="measured logs: canonical CSV (+ JSON sidecar) or raw "
                   "EM-tracker logs of the flagship; several: one diagnosis each, their fits "
                   "run together (--json: a list; --report R.html: R-<log stem>.html each)")
    allow_out_of_range(p)
    period(p)
    ray(p, "every candidate fit of every log")
    p.add_argument("--candidates", default=None,
                   help="only try these effects, e1,e2 (default: every effect the robot has)")
    p.add_argument("--json", default=None, help="also write the diagnosis as JSON here")
    p.add_argument("--report", default=None, help="write an HTML report (verdict, ranking, "
                                                 "residual plots) here")
    p.add_argument("--train-fraction", type=float, default=0.8,
                   help="share of the commands fitted (first), the rest held out (1)")
    force(p)
    p.set_defaults(fn=cmd_diagnose)
    p = cmd("demo", "the whole loop: synthesise a log with a hidden effect (or take --log), "
            "diagnose it, add the effect named, calibrate, write a report and a model",
            "softenvs demo --out demo_out")
    p.add_argument("--log", default=None, help="run the loop on this flagship log instead")
    p.add_argument("--out", default="demo_out", help="folder for the log, report and model")
    p.add_argument("--commands", type=int, default=DEMO_COMMANDS,
                   help="commands in the synthesised log")
    p.add_argument("--seed", type=int, default=0, help="random seed of the synthesised log")
    plugin(p)
    allow_out_of_range(p)
    period(p)
    force(p)
    p.set_defaults(fn=cmd_demo)
    from .minari_io import add_cli as add_minari_cli  # export-minari (minari imported lazily)

    add_minari_cli(sub)
    p = sub.add_parser("list", help="the envs (robot, action unit and range, effects) and the "
                                    "effects (parameters with units and bounds)",
                       epilog="examples: softenvs list; softenvs list envs; "
                              "softenvs list effects --env PaulSegment-v0")
    p.add_argument("what", nargs="?", choices=["envs", "effects"], default=None,
                   help="what to list (default: both)")
    p.add_argument("--env", default=None, help="with 'effects': only this env's (default: all)")
    p.set_defaults(fn=cmd_list)
    p = sub.add_parser("models", help="the Menagerie model folders shipped in the package",
                       epilog="example: softenvs models export my_models/")
    msub = p.add_subparsers(dest="models_cmd", required=True)
    q = msub.add_parser("export", help="write every robot's folder (robot.xml with a 'home' "
                                       "key, scene.xml, README.md, LICENSE) under DIR",
                        epilog="example: softenvs models export my_models/")
    q.add_argument("dir", help="target directory (created if missing)")
    q.add_argument("--force", action="store_true", help="replace files that exist already")
    q.set_defaults(fn=cmd_models_export)
    return ap


def cmd_list(a):
    from . import catalog
    from .registration import ENVS

    if a.env is not None and a.env not in ENVS:
        raise UsageError(f"unknown env {a.env!r}; choose one of {', '.join(ENVS)}")
    if a.what in (None, "envs"):
        print("envs:")
        for env_id in ENVS:
            e = catalog.env_info(env_id)
            act = e["action"]
            print(f"  {env_id:22s} {e['robot']}")
            print(f"  {'':22s} action {act['shape'][0]} x [{act['low']:g}, {act['high']:g}] "
                  f"{act['unit']}, observation {e['observation_size']} values, "
                  f"{e['max_episode_steps']} steps per episode; effects: "
                  f"{', '.join(e['effects']) or 'none'}")
    if a.what in (None, "effects"):
        print("effects:")
        for env_id in ([a.env] if a.env else ENVS):
            print(f"  {env_id}:")
            for eff in catalog.effect_info(env_id):
                print(f"    {eff['name']}: {eff['doc']}")
                for p in eff["params"]:
                    print(f"      {p['name']} ({p['unit']}, default {p['default']}, "
                          f"[{p['lo']:g}, {p['hi']:g}]): {p['doc']}")


def cmd_models_export(a):
    from . import catalog

    try:
        files = catalog.export_models(a.dir, force=a.force)
    except ValueError as e:
        raise UsageError(str(e)) from None
    for f in files:
        print(f"wrote {f}")


def _env_from_sidecar(log_path) -> str | None:
    """The env id a canonical log's sidecar (``LOG.json`` beside ``LOG.csv``) names, if any."""
    side = Path(log_path).with_suffix(".json")
    if Path(log_path).suffix == ".json" or not side.is_file():
        return None
    try:
        doc = json.loads(side.read_text(encoding="utf-8-sig"))
    except (OSError, ValueError):
        return None  # the loader reports a broken sidecar with its own one-line error
    env = doc.get("env") if isinstance(doc, dict) else None
    return env if isinstance(env, str) else None


def resolve_env(a) -> None:
    """Fill ``a.env`` when the user gave none: the log's sidecar env, else the flagship."""
    if not hasattr(a, "env") or a.cmd == "list" or a.env is not None:
        return
    if getattr(a, "log", None):
        a.env = _env_from_sidecar(a.log[0] if isinstance(a.log, list) else a.log)
    if a.env is None:
        a.env = "SoftPneumatic2Seg-v0"


def main(argv=None) -> int:
    """Entry point; returns the exit code: 2 on bad input (one line, softenvs.crash.EXPECTED),
    130 on Ctrl-C, 70 on an internal error (one line naming the crash log with the traceback)."""
    from .crash import EXPECTED, expected_message, report_unexpected

    try:
        return _main(argv)
    except KeyboardInterrupt:
        print("softenvs: interrupted", file=sys.stderr)
        return 130
    except EXPECTED as exc:
        print(f"softenvs: error: {expected_message(exc)}", file=sys.stderr)
        return 2
    except Exception as exc:  # noqa: BLE001 - the crash log keeps the traceback
        return report_unexpected("softenvs", exc, argv)


def _main(argv=None) -> int:
    ap = build_parser()
    try:
        a = ap.parse_args(argv)
    except SystemExit as e:
        return int(e.code or 0)
    try:
        _preflight(a)  # every output checked before any work
        if getattr(a, "plugin", None):  # the user's own effects, before any name is looked up
            from .plugins import load_plugins

            load_plugins(a.plugin)
        _period_arg(a)
        resolve_env(a)
        ad = _generic_adapter(a.env) if hasattr(a, "env") and a.cmd != "list" else None
        if ad is not None:
            if a.cmd not in GENERIC:
                raise UsageError(f"{a.env}: '{a.cmd}' is not available; use "
                                 f"{', '.join(GENERIC)}")
            GENERIC[a.cmd](a, ad)
        else:
            a.fn(a)
    except (LogError, UsageError, FileNotFoundError, ValueError) as exc:
        from .crash import expected_message

        print(f"softenvs: error: {expected_message(exc)}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
