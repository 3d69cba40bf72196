"""The benchmarks: ``python -m softenvs.agents.bench NAME [--quick] [--json F] [--seed S] [--progress]``.

``BENCHMARKS`` names each one's ``"module:function"``, a ``bench(cfg, verbose) -> rows`` that lives
with its seed (cfg: softenvs.agents.benchkit.Config; rows: {method, setting, metric, ours, paper}):
seed 000's ``table3``, ``table4``, ``latency`` (agents/seed000/bench.py), ``sim2real`` and
``sample-efficiency``; ``seed001`` .. ``seed004``; ``rl`` (agents/rl/bench.py). A new benchmark
is its module plus one line here.

Prints a markdown table (ours, the paper's number and ours/paper) and with ``--json F`` writes
{"benchmark", "rows": [{"method", "setting", "metric", "ours", "paper"}], "ci95", "config",
"elapsed_s"}. ``--quick`` (small data, few epochs) is a smoke run whose numbers are not comparable
with the paper; ``--hysteresis BAR``, ``--n-train``, ``--epochs-*`` set the sizes (Config).
"""

from __future__ import annotations

import os

# one BLAS/OpenMP thread (set before numpy loads): the latency rows are single-core by
# definition, and these small problems run slower, not faster, with more threads on a busy host
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import importlib  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from dataclasses import asdict, replace  # noqa: E402
from pathlib import Path  # noqa: E402

from softenvs.agents.benchkit import Config, note  # noqa: E402,F401  (Config, note: public here too)

BENCHMARKS = {
    "table3": "softenvs.agents.seed000.bench:table3",
    "table4": "softenvs.agents.seed000.bench:table4",
    "latency": "softenvs.agents.seed000.bench:latency",
    "sim2real": "softenvs.agents.seed000.sim2real:bench",
    "sample-efficiency": "softenvs.agents.seed000.sample_efficiency:bench",
    "seed001": "softenvs.agents.seed001.bench:bench",
    "seed002": "softenvs.agents.seed002.bench:bench",
    "seed003": "softenvs.agents.seed003.bench:bench",
    "seed004": "softenvs.agents.seed004.bench:bench",
    "rl": "softenvs.agents.rl.bench:bench",
}


def load(name: str):
    """The ``bench(cfg, verbose)`` of benchmark ``name`` (imports its module); KeyError if unknown."""
    mod, _, fn = BENCHMARKS[name].partition(":")
    return getattr(importlib.import_module(mod), fn)


# ------------------------------------------------------------------------------ output
def markdown(name: str, rows: list[dict]) -> str:
    lines = [f"### {name}", "",
             "| method | setting | metric | ours | 95% CI | paper | ours/paper |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        ours, paper = r["ours"], r["paper"]
        ci = r.get("_ci")
        fmt = (lambda v: f"{v:.3g}") if r["metric"].startswith("p_value") else (
            lambda v: f"{v:.3f}")
        ratio = (f"{ours / paper:.2f}" if ours is not None and paper not in (None, 0)
                 and not r["metric"].startswith("p_value") else "")
        pap = ("" if paper is None else
               (f"< {paper:g}" if r["metric"].startswith("p_value") else fmt(paper)))
        lines.append(f"| {r['method']} | {r['setting']} | {r['metric']} | "
                     f"{'' if ours is None else fmt(ours)} | "
                     f"{'' if ci is None else f'[{ci[0]:.3f}, {ci[1]:.3f}]'} | {pap} | {ratio} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m softenvs.agents.bench", description=__doc__.split("\n")[0])
    ap.add_argument("name", choices=sorted(BENCHMARKS))
    ap.add_argument("--quick", action="store_true", help="small data, few epochs (smoke run)")
    ap.add_argument("--json", type=Path, default=None, help="write the rows to this JSON file")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--progress", action="store_true", help="show training progress bars")
    ap.add_argument("--n-train", type=int, default=None,
                    help="commands per single-segment training log (default 500, quick 80)")
    ap.add_argument("--epochs-lstm", type=int, default=None, help="epochs of every LSTM")
    ap.add_argument("--epochs-transformer", type=int, default=None)
    ap.add_argument("--hysteresis", type=float, default=None, metavar="BAR",
                    help="hysteresis play half-width (bar) instead of the effect's default")
    args = ap.parse_args(argv)
    cfg = Config.quick(args.seed) if args.quick else Config(seed=args.seed)
    over = {"n_train": args.n_train, "epochs_lstm": args.epochs_lstm,
            "epochs_transformer": args.epochs_transformer, "hysteresis_bar": args.hysteresis}
    cfg = replace(cfg, **{k: v for k, v in over.items() if v is not None})
    t0 = time.time()
    rows = load(args.name)(cfg, args.progress)
    elapsed = time.time() - t0
    print(markdown(args.name + (" (quick: not comparable with the paper)" if args.quick else ""),
                   rows))
    print(f"\n{len(rows)} rows in {elapsed:.1f} s")
    if args.json is not None:
        doc = {"benchmark": args.name,
               "rows": [{k: r[k] for k in ("method", "setting", "metric", "ours", "paper")}
                        for r in rows],
               "ci95": [r.get("_ci") for r in rows],
               "config": {**asdict(cfg), "quick": bool(args.quick)},
               "elapsed_s": round(elapsed, 2)}
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(doc, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
