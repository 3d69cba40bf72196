"""Auto-calibration by forward selection of effects, driven by the diagnosis verdict.

Shared by both loops (``softenvs.diagnose.auto_calibrate`` for the flagship and FiberSPA,
``softenvs.loop.generic.auto_calibrate`` for PAUL, the trunk and the DTPM); it sees only
callables and the diagnose document, so it imports nothing of softenvs.

A round: diagnose the current model (``diagnose(fit)`` -> the document of
``softenvs.diagnose.diagnose``, with ``verdict`` and the ranking's ``improvement_ci95``);

- verdict ``explained``: stop, nothing to add (the held-out error is within 1.5 x the noise
  floor and the residual has no structure);
- verdict ``unexplained``: stop, no candidate lowers held-out error significantly;
- otherwise (``effect`` / ``partial``) take the verdict's top candidate (``effects[0]``: the first
  in the class-balanced ranking whose improvement is significant), check its improvement's 95 %
  block-bootstrap interval has a lower bound > 0, refit the whole model with it
  (``fit_with(fit, name)``) and keep it when the refit's held-out error falls by more than
  ``min_gain`` (fraction); a kept effect starts the next round, a rejected one stops;
- backward step (with ``fit_without``): after a round keeps an effect, each effect added in an
  earlier round is tried out once: refit without it, starting from the current fit
  (``fit_without(fit, name)``); when the held-out error does not rise by more than ``min_gain``
  (fraction) the effect is no longer needed and is dropped (the round's ``removed``: effect,
  error with it ``before`` and without it ``after``). One refit per earlier effect per round; a
  dropped effect is not added again (the selection stops if the verdict names it once more).

Stepwise selection (scikit-learn's SequentialFeatureSelector, forward, with one backward pass
after each addition), but the stopping rule is the verdict and
each step's significance, not a fixed number of features. Each round is recorded (``ROUND_KEYS``;
``ranking``: the round's first three candidates with improvement and 95 % interval)
and the rounds go into the model file's ``rounds`` field.
"""

from __future__ import annotations

#: keys of a recorded round; errors in ``unit`` (mm for the flagship, noise units for the loop)
ROUND_KEYS = ("round", "verdict", "added", "improvement", "improvement_ci95", "before", "after",
              "noise_floor", "unit", "kept", "stop", "before_mm", "after_mm", "ranking", "removed")


def forward_select(fit, diagnose, fit_with, error, *, min_gain: float = 0.02,
                   max_rounds: int | None = None, unit: str = "mm", floor_key=None,
                   error_mm=None, progress=None, fit_without=None):
    """Forward selection of effects (module docstring).

    fit: the current model's fit result. diagnose(fit) -> diagnose document. fit_with(fit, name)
    -> the refit with effect ``name`` added. error(fit) -> held-out error in ``unit`` (float).
    floor_key(doc) -> noise floor in ``unit`` (default: the verdict's ``floor``, which is
    ``noise_floor_mm`` for the flagship and 1 in the loop's noise units).
    error_mm(fit) -> held-out RMSE of the primary position (mm), recorded as ``before_mm`` /
    ``after_mm`` (default: ``error``).
    fit_without(fit, name) -> the refit with effect ``name`` taken out (the backward step; None:
    forward only). ``removed``: [{effect, before, after}] dropped in the round (errors in ``unit``:
    with the effect, then without it).
    progress(text): one line per round. Returns (final fit, rounds: list of dicts with
    ``ROUND_KEYS``; the last round says why the selection stopped in ``stop``)."""
    if not 0 <= min_gain < 1:
        raise ValueError(f"min_gain must be in [0, 1), got {min_gain!r}")
    floor_key = floor_key or (lambda d: (d.get("verdict") or {}).get("floor",
                                                                    d.get("noise_floor_mm")))
    error_mm = error_mm or error
    rounds = []
    added, dropped = [], set()  # effects added by earlier rounds still in the model; removed ones
    k = 0
    while max_rounds is None or k < max_rounds:
        k += 1
        doc = diagnose(fit)
        v = doc.get("verdict") or {}
        kind = v.get("kind")
        before = float(error(fit))
        r = {"round": k, "verdict": kind, "added": None, "improvement": None,
             "improvement_ci95": None, "before": before, "after": None,
             "noise_floor": floor_key(doc), "unit": unit, "kept": False, "stop": None,
             "before_mm": float(error_mm(fit)), "after_mm": None,
             "ranking": [{k: x.get(k) for k in ("effect", "improvement", "improvement_ci95")}
                         for x in doc.get("ranking", [])[:3]], "removed": []}
        rounds.append(r)
        if kind == "explained":
            r["stop"] = ("explained: the held-out error is within the noise and the residual "
                         "has no structure; nothing to add")
            break
        if kind == "unexplained" or not v.get("effects"):
            r["stop"] = ("unexplained: no candidate lowers the held-out error significantly"
                         if doc.get("ranking") else "no candidate effect left to add")
            break
        top = v["effects"][0]
        row = next(x for x in doc["ranking"] if x["effect"] == top)
        ci = row.get("improvement_ci95")
        r.update(added=top, improvement=row.get("improvement"), improvement_ci95=ci)
        if top in dropped:
            r["stop"] = f"{top}: removed by an earlier round's backward step; not added again"
            break
        if ci is None or ci[0] is None or not ci[0] > 0:
            r["stop"] = f"{top}: its improvement is not significant (95 % CI {ci})"
            break
        if progress:
            progress(f"round {k}: verdict {kind}, adding {top}")
        new = fit_with(fit, top)
        after = float(error(new))
        r["after"], r["after_mm"] = after, float(error_mm(new))
        r["kept"] = bool(after < (1.0 - min_gain) * before)
        if not r["kept"]:
            r["stop"] = (f"{top}: the refit's held-out error {after:.4g} {unit} does not fall by "
                         f"more than {100 * min_gain:g} % from {before:.4g} {unit}")
            break
        fit = new
        if fit_without is not None:
            for name in list(added):
                cur = float(error(fit))
                out = fit_without(fit, name)
                e = float(error(out))
                if e <= (1.0 + min_gain) * cur:
                    r["removed"].append({"effect": name, "before": cur, "after": e})
                    added.remove(name)
                    dropped.add(name)
                    fit = out
                    if progress:
                        progress(f"round {k}: removing {name} ({cur:.4g} -> {e:.4g} {unit})")
        added.append(top)
    else:
        if rounds:
            rounds[-1]["stop"] = rounds[-1]["stop"] or f"max_rounds = {max_rounds} reached"
    return fit, rounds


def round_line(r: dict) -> str:
    """One line of a recorded round, for the CLI."""
    fl = r.get("noise_floor")
    head = f"round {r['round']}: verdict {r['verdict']}"
    if r.get("added"):
        ci = r.get("improvement_ci95") or [None, None]
        imp = r.get("improvement")
        head += (f", + {r['added']} ({100 * imp:.0f} %" if imp is not None else
                 f", + {r['added']} (") + (
            f", 95 % CI {100 * ci[0]:+.0f} ... {100 * ci[1]:+.0f} %)" if None not in ci else ")")
        if r.get("after") is not None:
            head += (f", held-out {r['before']:.4g} -> {r['after']:.4g} {r['unit']}, "
                     + ("kept" if r["kept"] else "not kept"))
    else:
        head += f", held-out {r['before']:.4g} {r['unit']}"
    if fl is not None:
        head += f" (floor {fl:.4g})"
    for x in r.get("removed") or []:
        head += (f", - {x['effect']} (held-out {x['before']:.4g} -> {x['after']:.4g} "
                 f"{r['unit']} without it)")
    return head + (f"; stop: {r['stop']}" if r.get("stop") else "")


__all__ = ["forward_select", "round_line", "ROUND_KEYS"]
