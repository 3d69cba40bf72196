"""``softenvs-hw``: emulate a rig on pseudo-terminals, or run a seed's protocol on a rig.

    softenvs-hw emulate RIG [--write-rig FILE] [--log-received FILE] [--duration S]
    softenvs-hw protocol NAME --rig FILE --out LOG [--force] [--commands N] [--seed S] [--settle S]
                         [--cycles N] [--preload BAR] [--sample-period S]
                         [--loads G,G,...] [--load-tolerance-g G] [--sampling KIND] [--motif NAME]

``emulate`` serves the rig's regulator bridge and Aurora on ptys, with poses from the softenvs
simulator, writes a rig file pointing at them and, with ``--log-received``, every command the
devices receive (JSON lines); it runs until Ctrl-C, SIGTERM or ``--duration`` seconds. A rig file
whose ``env`` is TrunkArm-v0, ScissorDTPM-v0 or PaulSegment-v0 is served by the emulators of
``softenvs.hw.trunk``, ``softenvs.hw.dtpm`` or ``softenvs.hw.paul`` instead.

``protocol`` runs ``seed000`` (alias ``random``: N random 0/1/2-chamber commands, default 500,
each held ``--settle`` s, default the rig's ``settle.hold_s``) or ``seed004`` (alias ``sweep``:
per chamber ``--cycles`` ascending/descending sweeps from ``--preload`` bar to the rig's maximum
in regulator-resolution steps, or over N levels with ``--commands N``) and records every sample to
the canonical log LOG (crash-safe; checked before the rig is touched: an existing LOG is refused
unless ``--force``, as is LOG equal to the rig file or in a missing directory): the rest reading after
the reset, one reading at the end of each hold and, with ``--sample-period``, readings during it.
On the other seeds' rigs (``softenvs.hw.robot_protocols``; logs in the robot's own format):
``seed001`` (alias ``paul``, a PaulSegment-v0 rig: N (500) unique inflation-time points, each after a
full deflation, hold 2.5 s), ``seed002`` (alias ``dtpm``, a ScissorDTPM-v0 rig: N (300) PWM pairs,
``--sampling`` manipulability or uniform, in one block per ``--loads`` entry (g, default the seed's
0,50,100,150,200,300); before each block the operator is asked on stdin to put the load on and
press Enter, and the gravity sensor must then read it within ``--load-tolerance-g`` (5 g), hold 2 s)
and ``seed003`` (alias ``trunk``, a TrunkArm-v0 rig: ``--motif`` sweep, step, random, swing,
extension or mixed (default), the motifs' own holds unless ``--settle``, sampled every
``--sample-period`` (0.5 s); ``--commands N`` truncates to N holds).

Exit codes: 0 done, 1 hardware failure, 2 bad input (one-line error, no traceback), 130
interrupted, 70 internal error (one line naming the crash log that holds the traceback,
softenvs.crash). Ctrl-C and SIGTERM put the rig in its safe state before exiting (regulators, PAUL
bladders and the trunk's manifold vented; the DTPM servos hold) and close the log.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import signal
import sys
import time
from pathlib import Path

__all__ = ["main", "build_parser"]

PROG = "softenvs-hw"
PROTOCOLS = {"seed000": "seed000", "random": "seed000", "seed004": "seed004", "sweep": "seed004",
             "seed001": "seed001", "paul": "seed001", "seed002": "seed002", "dtpm": "seed002",
             "seed003": "seed003", "trunk": "seed003"}
SEED002_LOADS_G = (0.0, 50.0, 100.0, 150.0, 200.0, 300.0)
"""Seed 002's loads M (g): softenvs.robots.scissor_dtpm.synth.LOADS_KG."""


class UsageError(Exception):
    """Bad command-line input (exit 2)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, no usage block
        raise UsageError(f"{message} (see {self.prog} --help)")


def _positive(kind):
    def parse(text: str):
        try:
            v = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a positive {kind.__name__}, got {text!r}") from None
        if not (v > 0 and math.isfinite(v)):
            raise argparse.ArgumentTypeError(f"expected a positive {kind.__name__}, got {text!r}")
        return v
    parse.__name__ = kind.__name__
    return parse


def _loads(text: str) -> tuple[float, ...]:
    try:
        v = tuple(float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected loads in g separated by commas, got {text!r}") from None
    if not v or not all(math.isfinite(x) and 0.0 <= x <= 350.0 for x in v):
        raise argparse.ArgumentTypeError(f"loads must lie in the gravity sensor's 0..350 g, got {text!r}")
    return v


def build_parser() -> argparse.ArgumentParser:
    ap = _Parser(prog=PROG, description="Hardware bridge of softenvs: emulated rigs and seed protocols.")
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("emulate", help="serve a rig's devices on pseudo-terminals, poses from the simulator")
    p.add_argument("rig", help="rig file (YAML) to emulate")
    p.add_argument("--write-rig", default=None, help="where to write the rig file of the ptys "
                   "(default: ./<rig name>-emulated.yaml)")
    p.add_argument("--log-received", default=None, help="JSON-lines file of every command received")
    p.add_argument("--duration", type=_positive(float), default=None, help="stop after this many seconds")
    p.set_defaults(fn=cmd_emulate)
    p = sub.add_parser("protocol", help="run a seed's data-collection protocol on a rig and record it")
    p.add_argument("name", help="seed000 (random), seed001 (paul), seed002 (dtpm), seed003 (trunk) or seed004 (sweep)")
    p.add_argument("--rig", required=True, help="rig file (YAML)")
    p.add_argument("--out", required=True, help="canonical log to write (.csv + .json sidecar)")
    p.add_argument("--force", action="store_true", help="overwrite existing output files")
    p.add_argument("--commands", type=_positive(int), default=None,
                   help="seed000: number of commands (500); seed004: pressure levels per ascent; "
                        "seed001: points (500); seed002: commands (300); seed003: holds (one pass)")
    p.add_argument("--seed", type=int, default=None, help="random seed (seed000-003; 0)")
    p.add_argument("--settle", type=_positive(float), default=None, help="hold per command (s; default: rig)")
    p.add_argument("--cycles", type=_positive(int), default=None, help="seed004: sweeps per chamber (4)")
    p.add_argument("--preload", type=float, default=None, help="seed004: preload of every chamber (bar; 0.05)")
    p.add_argument("--sample-period", type=_positive(float), default=None,
                   help="also sample every S seconds during each hold (default: the rig's record.sample_period_s; "
                        "seed003: 0.5)")
    p.add_argument("--loads", type=_loads, default=None,
                   help="seed002: loads of the blocks, g, comma-separated (0,50,100,150,200,300)")
    p.add_argument("--load-tolerance-g", type=_positive(float), default=None,
                   help="seed002: the gravity sensor must read each load within this (g; 5)")
    p.add_argument("--sampling", choices=("manipulability", "uniform"), default=None,
                   help="seed002: PWM sampling (manipulability)")
    p.add_argument("--motif", choices=("sweep", "step", "random", "swing", "extension", "mixed"), default=None,
                   help="seed003: actuation motif (mixed)")
    p.set_defaults(fn=cmd_protocol)
    return ap


def _say(text: str) -> None:
    print(f"{PROG}: {text}", file=sys.stderr, flush=True)


def _robot_rig(path):
    """The softenvs.registration entry of a robot's own rig (the env the rig file names has a
    ``rig_kind`` other than "regulator"), or None for a regulator + tracker rig."""
    from softenvs.registration import ENVS

    entry = ENVS.get(_rig_env(path))
    return entry if entry is not None and entry.rig_kind not in (None, "regulator") else None


def cmd_emulate(a) -> int:
    entry = _robot_rig(a.rig)
    if entry is None:  # regulator + Aurora (hw_bridge/emulate.py)
        from .emulate import EmulatedRig as make
        from .rig import load_rig as load
    else:  # the robot's own devices: its hardware backend's rig loader and emulator
        backend = entry.hardware_class()
        load, make = backend.load_rig, backend.emulated_rig
    rig = load(a.rig)
    out = Path(a.write_rig) if a.write_rig else Path(f"{rig.name}-emulated.yaml")
    if out.resolve() == Path(a.rig).resolve():
        raise UsageError(f"--write-rig {out} would overwrite the rig file being emulated")
    emu = make(rig, received_log=a.log_received)
    emu.start()
    try:
        emu.write_rig(out)
        print(f"emulating rig {rig.name}: {emu.serving()}; "
              f"rig file {out}" + (f"; received commands -> {a.log_received}" if a.log_received else ""), flush=True)
        end = time.monotonic() + a.duration if a.duration else math.inf
        try:
            while time.monotonic() < end:
                time.sleep(min(0.1, max(0.0, end - time.monotonic())))
        except KeyboardInterrupt:
            pass
    finally:
        emu.stop()
    print(f"stopped: {emu.stopped()}", flush=True)
    return 0


def cmd_protocol(a) -> int:
    from .backend import HardwareBackend, robot_for_rig
    from .experiment import SEED004_PRELOAD_BAR, random_commands, run_protocol, sweep_commands
    from .rig import RecordConfig, load_rig

    name = PROTOCOLS.get(a.name.lower())
    if name is None:
        raise UsageError(f"unknown protocol {a.name!r}; choose seed000 (random), seed001 (paul), seed002 (dtpm), "
                         "seed003 (trunk) or seed004 (sweep)")
    _check_options(a, name)
    a.seed = 0 if a.seed is None else a.seed
    if name in ("seed001", "seed002", "seed003"):
        return _robot_protocol(a, name)
    _check_rig_kind(a.rig, name)
    csv_path = _check_out(a)
    rig = load_rig(a.rig)
    hold = a.settle if a.settle is not None else rig.settle.hold_s
    if name == "seed000" and a.preload is not None:
        raise UsageError("--preload applies to seed004 only")
    robot, _ = robot_for_rig(rig)
    p_top = min(min(rig.limits.max_bar), robot.p_max)
    if name == "seed000":
        n = a.commands if a.commands is not None else 500
        U = random_commands(rig.n_segments, n, p_top, a.seed)
        what = f"seed 000 random protocol, {n} commands in [0, {p_top:g}] bar, seed {a.seed}"
    else:
        preload = SEED004_PRELOAD_BAR if a.preload is None else a.preload
        try:
            U = sweep_commands(rig.limits.n_channels, p_top, preload=preload, cycles=a.cycles or 4, levels=a.commands)
        except ValueError as exc:
            raise UsageError(str(exc)) from None
        what = (f"seed 004 sweeps, {a.cycles or 4} cycle(s) per chamber, {preload:g}..{p_top:g} bar, "
                f"{len(U)} commands")
    period = a.sample_period if a.sample_period is not None else (rig.record.sample_period_s if rig.record else None)
    rig = dataclasses.replace(rig, record=RecordConfig(csv_path, period))
    backend = HardwareBackend.from_rig(rig, robot, log_meta={"protocol": what, "hold_s": hold,
                                                             "notes": "softenvs-hw protocol"},
                                       overwrite_log=a.force)
    _say(f"{what}; hold {hold:g} s; about {len(U) * hold / 60:.1f} min; recording to {csv_path}")
    step = max(1, len(U) // 10)

    def progress(k: int, n: int) -> None:
        if k % step == 0 or k == n:
            _say(f"{k}/{n} commands")

    completed = False
    try:
        run_protocol(backend, U, hold, progress)
        completed = True
    finally:
        rows = backend.recorder.rows
        if completed:
            backend.close()
        else:
            _close_after_failure(backend)
            _say(f"stopped after {rows} samples in {csv_path}")
    _say(f"done: {rows} samples in {csv_path}; regulators vented")
    return 0


_ONLY = {  # option -> the protocols it applies to
    "cycles": ("seed004",), "preload": ("seed004",), "loads": ("seed002",), "load_tolerance_g": ("seed002",),
    "sampling": ("seed002",), "motif": ("seed003",),
    "sample_period": ("seed000", "seed003", "seed004"), "seed": ("seed000", "seed001", "seed002", "seed003"),
}


def _rig_envs() -> dict[str, str]:
    """Protocol -> the env of the robot rig it runs on: every softenvs.registration entry whose
    ``rig_kind`` is a protocol alias here (e.g. "paul" -> seed001: PaulSegment-v0)."""
    from softenvs.registration import ENVS

    return {PROTOCOLS[e.rig_kind]: env_id for env_id, e in ENVS.items()
            if e.rig_kind not in (None, "regulator") and e.rig_kind in PROTOCOLS}


def _check_out(a) -> Path:
    """The log ``--out`` names (``.csv`` added if missing), checked before the rig is touched: it
    and its sidecar are not the rig file, not existing unless --force, in a writable directory."""
    from softenvs.outputs import OutputError, log_outputs, plan_outputs

    out = Path(a.out)
    csv_path = out if out.suffix == ".csv" else out.with_suffix(".csv")
    try:
        plan_outputs(log_outputs("--out", csv_path), [a.rig], a.force)
    except OutputError as exc:
        raise UsageError(str(exc)) from None
    return csv_path


def _check_options(a, name: str) -> None:
    for opt, names in _ONLY.items():
        if getattr(a, opt) is not None and name not in names:
            raise UsageError(f"--{opt.replace('_', '-')} applies to {' and '.join(names)} only")


def _rig_env(path) -> str | None:
    import yaml

    try:
        doc = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError, UnicodeDecodeError):
        return None  # the rig loader reports it in one line
    return doc.get("env") if isinstance(doc, dict) else None


def _check_rig_kind(path, name: str) -> None:
    env = _rig_env(path)
    rig_envs = _rig_envs()
    want = rig_envs.get(name)
    if want is None and env in rig_envs.values():
        raise UsageError(f"{name} runs on a regulator + Aurora rig; {path} is a {env} rig "
                         f"(use {next(k for k, v in rig_envs.items() if v == env)})")
    if want is not None and env != want:
        raise UsageError(f"{name} needs a {want} rig file; {path} has env {env!r}")


def _confirm_on_stdin(n_blocks: int, tolerance_g: float):
    """The seed-002 operator prompt: one line on stderr per load block, Enter on stdin confirms."""
    def confirm(b: int, load_g: float, reading_g) -> bool:
        if reading_g is None:
            _say(f"load block {b + 1}/{n_blocks}: put {load_g:g} g on the platform, then press Enter")
        else:
            _say(f"the gravity sensor reads {reading_g:.1f} g, not {load_g:g} g (+-{tolerance_g:g} g): "
                 "correct the load, then press Enter")
        return sys.stdin.readline() != ""  # EOF: nobody is there to change the load
    return confirm


def _robot_protocol(a, name: str) -> int:
    """seed001/002/003 on a PAUL, DTPM or trunk rig, recorded in the robot's own log format."""
    from . import robot_protocols as rp
    from .record import TableRecorder

    _check_rig_kind(a.rig, name)
    a.safe_state = {"seed001": "bladders vented", "seed002": "servos hold", "seed003": "manifold vented"}[name]
    csv_path = _check_out(a)
    source = f"softenvs-hw protocol {name}"
    if name == "seed001":
        from softenvs.robots.paul_segment.synth import UNITS

        from .paul import load_paul_rig, PaulHardwareBackend as Backend

        rig = load_paul_rig(a.rig)
        n = a.commands if a.commands is not None else 500
        hold = a.settle if a.settle is not None else 2.5
        try:
            times = rp.paul_commands(n, a.seed, rig.max_inflate_ms)
        except ValueError as exc:
            raise UsageError(str(exc)) from None
        what = (f"seed 001: {n} unique inflation-time points on a {rp.PAUL_GRID_MS} ms grid in "
                f"[0, {rig.max_inflate_ms}] ms, each after a full deflation ({rig.max_exhaust_ms} ms), seed {a.seed}")
        columns = rp.paul_columns()
        meta = {"env": _rig_envs()[name], "units": UNITS, "roles": ["tip"], "hold_s": hold,
                "measured_at": "t_s + hold_s (end of the hold)", "protocol": what, "rig": rig.name, "source": source}
        total_s = 2 * n * (hold + 0.5 * (rig.max_exhaust_ms + rig.max_inflate_ms) / 1000)

        def run(backend, rec, progress):
            rp.run_paul_protocol(backend, times, hold, rec, progress)
    elif name == "seed002":
        from .dtpm import load_dtpm_rig, DtpmHardwareBackend as Backend

        rig = load_dtpm_rig(a.rig)
        n = a.commands if a.commands is not None else 300
        hold = a.settle if a.settle is not None else 2.0
        loads = a.loads if a.loads is not None else SEED002_LOADS_G
        tol = a.load_tolerance_g if a.load_tolerance_g is not None else 5.0
        sampling = a.sampling or "manipulability"
        if len(loads) > n:
            raise UsageError(f"{len(loads)} loads need at least as many commands, got --commands {n}")
        pwm = rp.dtpm_commands(n, a.seed, sampling)
        what = (f"seed 002: {n} {sampling} PWM pairs in [1100, 1700] us, {len(loads)} load block(s) "
                f"{[round(x, 3) for x in loads]} g, hold {hold:g} s, one sample at the end of each hold, seed {a.seed}")
        columns = rp.dtpm_columns()
        meta = {"env": _rig_envs()[name], "loads_g": list(loads), "protocol": what, "hold_s": hold, "rig": rig.name,
                "source": source, "channels": ["load_g", "theta1_enc_deg", "theta2_enc_deg"],
                "units": {"t_s": "s", "u": "PWM us (theta = (1750 - pwm)/10 deg)",
                          "positions": "mm, frame {B}: origin A1, X along A1A2, Y up; forward kinematics of the "
                                       "measured encoder angles (the rig has no platform tracker)",
                          "load_g": "g", "theta1_enc_deg": "deg", "theta2_enc_deg": "deg"}}
        total_s = n * hold + len(loads) * rig.rest_s
        confirm = _confirm_on_stdin(len(loads), tol)

        def run(backend, rec, progress):
            rp.run_dtpm_protocol(backend, pwm, loads, hold, rec, confirm, tolerance_g=tol, progress=progress)
    else:
        from .trunk import load_trunk_rig, TrunkHardwareBackend as Backend

        rig = load_trunk_rig(a.rig)
        motif = a.motif or "mixed"
        period = a.sample_period if a.sample_period is not None else 0.5
        p_max = min(120.0, min(rig.manifold.max_kpa))
        plan = rp.trunk_plan(motif, a.commands, a.seed, p_max, a.settle)
        what = (f"seed 003: motif {motif}, {len(plan)} holds in [0, {p_max:g}] kPa, sampled every {period:g} s, "
                f"seed {a.seed}" + (f", every hold {a.settle:g} s" if a.settle is not None else ""))
        from softenvs.robots.trunk_arm import spec as tspec

        roles = tspec.RobotSpec().tip_sensor_names()
        columns = rp.trunk_columns(roles)
        meta = {"env": _rig_envs()[name], "roles": roles, "protocol": what, "motif": motif, "sample_period_s": period,
                "rig": rig.name, "source": source, "base_sensor": "base frame S0",
                "units": {"t_s": "s", "u": "kPa", "positions": "mm", "quat": "1 (w, x, y, z)", "voltage": "V"}}
        total_s = sum(h for _, h in plan) + len(plan) * period

        def run(backend, rec, progress):
            rp.run_trunk_protocol(backend, plan, period, rec, progress)

    backend = Backend.from_rig(rig)  # connects (and checks the devices) before the log is created
    completed = False
    rec = None
    try:
        rec = TableRecorder(csv_path, columns, meta, overwrite=a.force)
        _say(f"{what}; about {total_s / 60:.1f} min; recording to {csv_path}")
        step = [0]

        def progress(k: int, n_: int) -> None:
            if k == n_ or k >= step[0]:
                _say(f"{k}/{n_} {'points' if name == 'seed001' else 'holds' if name == 'seed003' else 'commands'}")
                step[0] = k + max(1, n_ // 10)

        run(backend, rec, progress)
        completed = True
    finally:
        rows = rec.rows if rec is not None else 0
        if rec is not None:
            rec.close(stopped_early=not completed)
        if completed:
            backend.close()
        else:
            _close_after_failure(backend)
            _say(f"stopped after {rows} rows in {csv_path}")
    _say(f"done: {rows} rows in {csv_path}")
    return 0


def _close_after_failure(backend) -> None:
    try:
        backend.close()
    except Exception as exc:
        _say(f"closing the rig failed too: {str(exc).splitlines()[0]}")


def _sigterm(signum, frame):
    raise KeyboardInterrupt


def main(argv=None) -> int:
    """Entry point of ``softenvs-hw``; returns the exit code (see the module docstring)."""
    from softenvs.crash import EXPECTED, expected_message, report_unexpected
    from softenvs.logs import LogError

    from .errors import HardwareError, RigError
    from .record import RecordError
    from .robot_protocols import LoadNotConfirmed
    from .safety import CommandError, LimitsError

    try:
        a = build_parser().parse_args(argv)
    except UsageError as exc:
        _say(f"error: {exc}")
        return 2
    except SystemExit as exc:  # --help
        return int(exc.code or 0)
    previous = signal.signal(signal.SIGTERM, _sigterm) if _main_thread() else None
    # Ctrl-C must vent even where SIGINT came in ignored (a background job of a non-interactive
    # shell inherits SIG_IGN, and Python then never raises KeyboardInterrupt)
    prev_int = signal.signal(signal.SIGINT, signal.default_int_handler) if _main_thread() else None
    try:
        return a.fn(a)
    except KeyboardInterrupt:
        _say(f"interrupted; {getattr(a, 'safe_state', 'regulators vented')}")
        return 130
    except (UsageError, RigError, RecordError, CommandError, LimitsError, LogError, LoadNotConfirmed) as exc:
        _say(f"error: {str(exc).splitlines()[0]}")
        return 2
    except HardwareError as exc:
        _say(f"hardware error: {str(exc).splitlines()[0]}")
        return 1
    except EXPECTED as exc:  # bad input of any other kind (softenvs.crash): one line
        _say(f"error: {expected_message(exc)}")
        return 2
    except Exception as exc:  # noqa: BLE001 - one line; the traceback goes to a crash log
        return report_unexpected(PROG, exc, argv)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
        if prev_int is not None:
            signal.signal(signal.SIGINT, prev_int)


def _main_thread() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()


if __name__ == "__main__":
    sys.exit(main())
