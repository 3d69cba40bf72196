"""``softenvs-hw``: emulate a rig on pseudo-terminals, or run a seed's protocol on a rig.

    softenvs-hw emulate RIG [--write-rig FILE] [--log-received FILE] [--duration S]
    softenvs-hw protocol NAME --rig FILE --out LOG [--commands N] [--seed S] [--settle S]
                         [--cycles N] [--preload BAR] [--sample-period S]

``emulate`` serves the rig's regulator bridge and Aurora on ptys, with poses from the softenvs
simulator, writes a rig file pointing at them and, with ``--log-received``, every command the
devices receive (JSON lines); it runs until Ctrl-C, SIGTERM or ``--duration`` seconds. A rig file
whose ``env`` is TrunkArm-v0, ScissorDTPM-v0 or PaulSegment-v0 is served by the emulators of
``hw_bridge.trunk``, ``hw_bridge.dtpm`` or ``hw_bridge.paul`` instead.

``protocol`` runs ``seed000`` (alias ``random``: N random 0/1/2-chamber commands, default 500,
each held ``--settle`` s, default the rig's ``settle.hold_s``) or ``seed004`` (alias ``sweep``:
per chamber ``--cycles`` ascending/descending sweeps from ``--preload`` bar to the rig's maximum
in regulator-resolution steps, or over N levels with ``--commands N``) and records every sample to
the canonical log LOG (crash-safe; an existing LOG is never overwritten): the rest reading after
the reset, one reading at the end of each hold and, with ``--sample-period``, readings during it.

Exit codes: 0 done, 1 hardware failure, 2 bad input (one-line error, no traceback), 130
interrupted. Ctrl-C and SIGTERM vent the regulators before exiting.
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
PROTOCOLS = {"seed000": "seed000", "random": "seed000", "seed004": "seed004", "sweep": "seed004"}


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
    p.add_argument("name", help="seed000 (random) or seed004 (sweep)")
    p.add_argument("--rig", required=True, help="rig file (YAML)")
    p.add_argument("--out", required=True, help="canonical log to write (.csv + .json sidecar)")
    p.add_argument("--commands", type=_positive(int), default=None,
                   help="seed000: number of commands (500); seed004: pressure levels per ascent")
    p.add_argument("--seed", type=int, default=0, help="seed000: random seed")
    p.add_argument("--settle", type=_positive(float), default=None, help="hold per command (s; default: rig)")
    p.add_argument("--cycles", type=_positive(int), default=4, help="seed004: sweeps per chamber")
    p.add_argument("--preload", type=float, default=None, help="seed004: preload of every chamber (bar; 0.05)")
    p.add_argument("--sample-period", type=_positive(float), default=None,
                   help="also sample every S seconds during each hold (default: the rig's record.sample_period_s)")
    p.set_defaults(fn=cmd_protocol)
    return ap


def _say(text: str) -> None:
    print(f"{PROG}: {text}", file=sys.stderr, flush=True)


def cmd_emulate(a) -> int:
    from .emulate import EmulatedRig
    from .rig import load_rig

    from .trunk import TrunkEmulatedRig, is_trunk_rig, load_trunk_rig

    from .dtpm import DtpmEmulatedRig, is_dtpm_rig, load_dtpm_rig
    from .paul import PaulEmulatedRig, is_paul_rig, load_paul_rig

    trunk = is_trunk_rig(a.rig)  # env: TrunkArm-v0 -> manifold + NatNet (hw_bridge/trunk.py)
    dtpm = is_dtpm_rig(a.rig)  # env: ScissorDTPM-v0 -> DT1 servo controller (hw_bridge/dtpm.py)
    paul = is_paul_rig(a.rig)  # env: PaulSegment-v0 -> PV1 valves + CT1 camera (hw_bridge/paul.py)
    rig = (load_trunk_rig(a.rig) if trunk else load_dtpm_rig(a.rig) if dtpm else load_paul_rig(a.rig) if paul
           else load_rig(a.rig))
    out = Path(a.write_rig) if a.write_rig else Path(f"{rig.name}-emulated.yaml")
    if out.resolve() == Path(a.rig).resolve():
        raise UsageError(f"--write-rig {out} would overwrite the rig file being emulated")
    kind = TrunkEmulatedRig if trunk else DtpmEmulatedRig if dtpm else PaulEmulatedRig if paul else EmulatedRig
    emu = kind(rig, received_log=a.log_received)
    emu.start()
    try:
        emu.write_rig(out)
        where = (f"manifold on {emu.regulator.port}, NatNet on 127.0.0.1:{emu.mocap.port}" if trunk else
                 f"servo controller on {emu.controller.port}" if dtpm else
                 f"valves on {emu.valves.port}, camera on 127.0.0.1:{emu.camera.port}" if paul else
                 f"regulator on {emu.regulator.port}, tracker on {emu.tracker.port}")
        print(f"emulating rig {rig.name}: {where}; "
              f"rig file {out}" + (f"; received commands -> {a.log_received}" if a.log_received else ""), flush=True)
        end = time.monotonic() + a.duration if a.duration else math.inf
        try:
            while time.monotonic() < end:
                time.sleep(min(0.1, max(0.0, end - time.monotonic())))
        except KeyboardInterrupt:
            pass
    finally:
        emu.stop()
    n_reg = len(emu.regulator.received)
    if dtpm:
        print(f"stopped: the servo controller received {n_reg} line(s)", flush=True)
    elif paul:
        print(f"stopped: the valves received {n_reg} line(s), the camera {emu.camera.requests} request(s)",
              flush=True)
    elif trunk:
        print(f"stopped: the manifold received {n_reg} line(s), NatNet served {emu.mocap.frames_sent} frame(s) "
              f"to {len(emu.mocap.clients)} client(s)", flush=True)
    else:
        print(f"stopped: the regulator received {n_reg} line(s), the tracker {len(emu.tracker.received)}", flush=True)
    return 0


def cmd_protocol(a) -> int:
    from .backend import HardwareBackend, robot_for_rig
    from .experiment import SEED004_PRELOAD_BAR, random_commands, run_protocol, sweep_commands
    from .record import RecordError
    from .rig import RecordConfig, load_rig

    name = PROTOCOLS.get(a.name.lower())
    if name is None:
        raise UsageError(f"unknown protocol {a.name!r}; choose seed000 (random) or seed004 (sweep)")
    rig = load_rig(a.rig)
    out = Path(a.out)
    csv_path = out if out.suffix == ".csv" else out.with_suffix(".csv")
    if csv_path.exists():
        raise RecordError(f"{csv_path} exists already; choose another --out (recordings are never overwritten)")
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
            U = sweep_commands(rig.limits.n_channels, p_top, preload=preload, cycles=a.cycles, levels=a.commands)
        except ValueError as exc:
            raise UsageError(str(exc)) from None
        what = (f"seed 004 sweeps, {a.cycles} cycle(s) per chamber, {preload:g}..{p_top:g} bar, "
                f"{len(U)} commands")
    period = a.sample_period if a.sample_period is not None else (rig.record.sample_period_s if rig.record else None)
    rig = dataclasses.replace(rig, record=RecordConfig(csv_path, period))
    backend = HardwareBackend.from_rig(rig, robot, log_meta={"protocol": what, "hold_s": hold,
                                                             "notes": "softenvs-hw protocol"})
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


def _close_after_failure(backend) -> None:
    try:
        backend.close()
    except Exception as exc:
        _say(f"closing the rig failed too: {str(exc).splitlines()[0]}")


def _sigterm(signum, frame):
    raise KeyboardInterrupt


def main(argv=None) -> int:
    """Entry point of ``softenvs-hw``; returns the exit code (see the module docstring)."""
    from softenvs.logs import LogError

    from .errors import HardwareError, RigError
    from .record import RecordError
    from .safety import CommandError, LimitsError

    try:
        a = build_parser().parse_args(argv)
    except UsageError as exc:
        _say(f"error: {exc}")
        return 2
    except SystemExit as exc:  # --help
        return int(exc.code or 0)
    previous = signal.signal(signal.SIGTERM, _sigterm) if _main_thread() else None
    try:
        return a.fn(a)
    except KeyboardInterrupt:
        _say("interrupted; regulators vented")
        return 130
    except (UsageError, RigError, RecordError, CommandError, LimitsError, LogError) as exc:
        _say(f"error: {str(exc).splitlines()[0]}")
        return 2
    except HardwareError as exc:
        _say(f"hardware error: {str(exc).splitlines()[0]}")
        return 1
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _main_thread() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()


if __name__ == "__main__":
    sys.exit(main())
