"""Command line of the sweeps (``python -m softenvs.agents.sweeps``).

```
python -m softenvs.agents.sweeps seed000-grid [--address ADDR] [--quick] [--out DIR] [--n-seeds N]
        [--cpus-per-trial C] [--num-cpus N] [--arch lstm|transformer ...] [--n-commands N]
        [--epochs-lstm E] [--epochs-transformer E] [--data-seed S] [--env ENV]
        [--effects NAME ...] [--traj-len L] [--test-fraction F] [--log-to-driver]
python -m softenvs.agents.sweeps datasets [--address ADDR] [--out DIR] [--seeds S ...] [--n-commands N]
        [--env ENV] [--effects NAME ...] [--num-cpus N] [--log-to-driver]
```

Without ``--address`` a local Ray instance is started (``--num-cpus``, default all CPUs) and
shut down at the end; with it (``HOST:PORT`` or ``auto``) the run joins that cluster. Bad
arguments print one line and exit 2 (before Ray starts); failed trials exit 1. The results
table goes to stdout, progress lines to stderr.
"""

from __future__ import annotations

import argparse
import sys
import time

PROG = "softenvs.agents.sweeps"


class UsageError(Exception):
    """A bad argument: one line on stderr, exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, not argparse's usage + message
        raise UsageError(message)


def note(msg: str) -> None:
    print(f"[{PROG} {time.strftime('%H:%M:%S')}] {msg}", file=sys.stderr, flush=True)


def _positive_int(name):
    def conv(s):
        try:
            v = int(s)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be an integer, got {s!r}") from None
        if v < 1:
            raise argparse.ArgumentTypeError(f"{name} must be >= 1, got {v}")
        return v
    return conv


def _positive_float(name):
    def conv(s):
        try:
            v = float(s)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {s!r}") from None
        if not v > 0:
            raise argparse.ArgumentTypeError(f"{name} must be > 0, got {v}")
        return v
    return conv


def _seed(s):
    try:
        v = int(s)
    except ValueError:
        raise argparse.ArgumentTypeError(f"seeds must be integers, got {s!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"seeds must be >= 0, got {v}")
    return v


def _common(p: argparse.ArgumentParser, out: str) -> None:
    from softenvs.registration import pneumatic_arms

    p.add_argument("--address", default=None,
                   help="Ray cluster to join (HOST:PORT or 'auto'); default: start a local one")
    p.add_argument("--num-cpus", type=_positive_int("--num-cpus"), default=None,
                   help="CPUs of the local instance (default: all); ignored with --address")
    p.add_argument("--out", default=out, help=f"output folder (default {out})")
    p.add_argument("--env", default="SoftPneumatic1Seg-v0", choices=sorted(pneumatic_arms()))
    p.add_argument("--effects", nargs="*", default=["hysteresis"], metavar="NAME",
                   help="effect names of the synthesised logs (default: hysteresis)")
    p.add_argument("--n-commands", type=_positive_int("--n-commands"), default=None,
                   help="protocol commands per log")
    p.add_argument("--log-to-driver", action="store_true", help="show Ray workers' output")


def parser() -> argparse.ArgumentParser:
    p = _Parser(prog=f"python -m {PROG}", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True, parser_class=_Parser)
    g = sub.add_parser("seed000-grid", help="the seed-000 LSTM/Transformer grid on Ray Tune")
    _common(g, "sweeps_out/seed000-grid")
    g.add_argument("--quick", action="store_true",
                   help="small log and few epochs (250 commands, 60/30 epochs, 2 seeds)")
    g.add_argument("--n-seeds", type=_positive_int("--n-seeds"), default=None,
                   help="training seeds 0..N-1 per configuration (default 5; 2 with --quick)")
    g.add_argument("--cpus-per-trial", type=_positive_float("--cpus-per-trial"), default=1.0)
    g.add_argument("--arch", nargs="+", choices=["lstm", "transformer"],
                   default=["lstm", "transformer"], help="architectures to sweep")
    g.add_argument("--epochs-lstm", type=_positive_int("--epochs-lstm"), default=None)
    g.add_argument("--epochs-transformer", type=_positive_int("--epochs-transformer"),
                   default=None)
    g.add_argument("--data-seed", type=_seed, default=0, help="seed of the synthesised log")
    g.add_argument("--traj-len", type=_positive_int("--traj-len"), default=50,
                   help="commands per trajectory of the trajectory-wise split")
    g.add_argument("--test-fraction", type=float, default=0.2,
                   help="fraction of trajectories held out for the reported error")
    d = sub.add_parser("datasets", help="synthesise seed-000 logs in parallel on Ray tasks")
    _common(d, "sweeps_out/datasets")
    d.add_argument("--seeds", nargs="+", type=_seed, default=[0, 1, 2, 3],
                   help="one log per seed (default 0 1 2 3)")
    return p


def _check_grid(a):
    from .data import DataSpec
    from .grid import GRIDS, SweepSettings

    if not 0.0 < a.test_fraction < 1.0:
        raise UsageError(f"--test-fraction must be in (0, 1), got {a.test_fraction}")
    lead_in = SweepSettings.lead_in
    if a.traj_len // 2 <= lead_in:
        raise UsageError(f"--traj-len must be >= {2 * lead_in + 2} (test trajectories start "
                         f"with {lead_in} unscored holds), got {a.traj_len}")
    kw = {k: v for k, v in {"n_commands": a.n_commands, "epochs_lstm": a.epochs_lstm,
                            "epochs_transformer": a.epochs_transformer}.items() if v is not None}
    kw.update(env=a.env, effects=tuple(a.effects), data_seed=a.data_seed, traj_len=a.traj_len,
              test_fraction=a.test_fraction)
    s = SweepSettings.quick(**kw) if a.quick else SweepSettings(**kw)
    DataSpec(s.env, s.effects, s.n_commands, s.data_seed).validate()
    # the synth protocol has one rest, so trajectories are consecutive traj_len-command runs
    n = s.n_commands + 1
    usable = n // s.traj_len + (1 if n % s.traj_len >= max(2, s.traj_len // 2) else 0)
    if usable < 3:
        raise UsageError(f"--n-commands {s.n_commands} gives {usable} trajectories of "
                         f"{s.traj_len} commands; the test/train/validation split needs 3")
    n_seeds = a.n_seeds or (2 if a.quick else 5)
    return s, {arch: GRIDS[arch] for arch in dict.fromkeys(a.arch)}, range(n_seeds)


def cmd_grid(a) -> int:
    from .grid import configs, markdown, run_sweep
    from .runtime import ray_session

    settings, grids, seeds = _check_grid(a)
    n = sum(len(configs(arch, g, seeds)) for arch, g in grids.items())
    note(f"seed000-grid ({settings.label}): {n} trials, out {a.out}")
    with ray_session(a.address, a.num_cpus, temp_dir=f"{a.out}/ray",
                     log_to_driver=a.log_to_driver) as info:
        note(f"ray {info['address']}: {info['nodes']} node(s), {info['cpus']:g} CPUs")
        res = run_sweep(settings, a.out, grids, seeds, a.cpus_per_trial, note=note)
    print(markdown(res), end="")
    note(f"wrote {a.out}/results.md, results.json, trials.csv, configs.csv "
         f"({res['elapsed_s']:.0f} s)")
    return 1 if res["failed"] else 0


def cmd_datasets(a) -> int:
    from pathlib import Path

    from .data import DataSpec, generate_datasets
    from .runtime import ray_session

    specs = [DataSpec(a.env, tuple(a.effects), a.n_commands or 500, s)
             for s in dict.fromkeys(a.seeds)]
    specs[0].validate()
    Path(a.out).mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    with ray_session(a.address, a.num_cpus, temp_dir=f"{a.out}/ray",
                     log_to_driver=a.log_to_driver) as info:
        note(f"ray {info['address']}: {info['nodes']} node(s), {info['cpus']:g} CPUs; "
             f"{len(specs)} logs")
        paths = generate_datasets(specs, a.out)
    print("| seed | commands | file |\n|---|---|---|")
    for spec, p in zip(specs, paths):
        print(f"| {spec.seed} | {spec.n_commands} | {p} |")
    note(f"wrote {len(paths)} logs in {time.time() - t0:.1f} s")
    return 0


def main(argv=None) -> int:
    try:
        a = parser().parse_args(argv)
        return cmd_grid(a) if a.cmd == "seed000-grid" else cmd_datasets(a)
    except (UsageError, ValueError, OSError, ConnectionError) as exc:
        msg = str(exc).strip().splitlines()
        print(f"{PROG}: error: {msg[0] if msg else type(exc).__name__}", file=sys.stderr)
        return 2


__all__ = ["main", "parser"]
