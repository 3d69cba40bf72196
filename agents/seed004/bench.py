"""Benchmark ``seed004`` (``python -m softenvs.agents.bench seed004 [--quick] [--json F] [--seed S]``).

Seed 004, Sections 5-6 on FiberSPA-v0 with the seed's effects (chamber asymmetry, chamber-wall
hysteresis, 8-bit regulator quantization with the preload dead band, stiffening; values in
softenvs/robots/fiber_spa/spec.py). A characterisation log (softenvs.robots.fiber_spa.synth,
the seed's sweeps: 4 ascending/descending cycles per chamber, then the pairs; 1500 commands, 600
with ``--quick``) gives the sixth-order fits u_i = f_i(q_i); then the square trajectory
(corners at theta = 35 deg, 30 s per lap, 2 laps, 20 Hz control, dynamic simulation; 3 s at the
first corner before scoring) is tracked with the feedforward only, with feedforward + the
adaptive PID (eqs. 17-20), and, for reference, with feedforward + the same PID at fixed gains
(the "conventional PID" of the seed's discussion). Metrics: mean absolute error (deg) of theta
and of phi (wrapped) against the reference, and the fits' residual standard deviation per
chamber (bar, the seed's Table 3).

Paper numbers: Section 6.1 gives 0.75 deg (theta) and 1.8 deg (phi) for the adaptive controller;
the abstract says 0.68 and 3.5 deg; the table quotes Section 6.1. The seed has no number for the
feedforward alone nor the conventional PID. Table 3: 6.67e-3, 1.08e-2, 7.19e-3 bar.
"""

from __future__ import annotations

import time

import numpy as np

EFFECTS = ["asymmetry", "hysteresis", "quantization", "stiffening"]
PAPER = {("feedforward + adaptive PID", "theta_mae_deg"): 0.75,
         ("feedforward + adaptive PID", "phi_mae_deg"): 1.8}
PAPER_FIT_STD = (6.67e-3, 1.08e-2, 7.19e-3)


def _row(method, setting, metric, ours, paper=None):
    return {"method": method, "setting": setting, "metric": metric, "ours": float(ours),
            "paper": None if paper is None else float(paper)}


def run(n_char: int = 1500, seed: int = 0, rate_hz: float = 20.0, period_s: float = 30.0,
        laps: int = 2, note=None) -> list[dict]:
    """The benchmark's rows (module docstring)."""
    from softenvs.robots.fiber_spa.env import FiberSPAEnv
    from softenvs.robots.fiber_spa.synth import synth

    from .control import AdaptivePID, square_trajectory, track
    from .poly import CharacterisationFit

    note = note or (lambda m: None)
    t0 = time.time()
    fit = CharacterisationFit(random_state=seed).fit(synth(n_char, seed=seed, effects=EFFECTS))
    dt = 1.0 / rate_hz
    env = FiberSPAEnv(step_mode="dynamic", effects=EFFECTS, control_period=dt)
    ref = square_trajectory(int(round(period_s * laps * rate_hz)), 35.0, laps)
    rows = [_row("sixth-order fit", f"chamber {i + 1}", "residual_std_bar",
                 fit.residual_std_[i], PAPER_FIT_STD[i]) for i in range(3)]
    setting = f"square 35 deg, {laps} laps of {period_s:g} s, {rate_hz:g} Hz"
    for name, kw in (("feedforward only", {"feedback": False}),
                     ("feedforward + adaptive PID", {}),
                     ("feedforward + fixed-gain PID", {"adaptive": False})):
        ctl = AdaptivePID(fit, dt=dt, **kw)
        r = track(env, ctl, ref, settle_steps=int(round(3.0 * rate_hz)), seed=seed)
        rows.append(_row(name, setting, "theta_mae_deg", r["theta_mae"],
                         PAPER.get((name, "theta_mae_deg"))))
        rows.append(_row(name, setting, "phi_mae_deg", r["phi_mae"],
                         PAPER.get((name, "phi_mae_deg"))))
    note(f"seed004: done in {time.time() - t0:.1f} s")
    return rows


def bench(cfg, verbose: bool) -> list[dict]:
    """Entry of softenvs.agents.bench: quick (600 characterisation commands instead of 1500) when the
    Config's n_train is below the full default (Config.quick)."""
    from softenvs.agents.benchkit import is_quick, note

    quick = is_quick(cfg)
    return run(n_char=600 if quick else 1500, seed=cfg.seed, note=note)


__all__ = ["run", "bench", "PAPER", "PAPER_FIT_STD", "EFFECTS"]
