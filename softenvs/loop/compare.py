"""``softenvs compare`` for the channel-loop robots: per-channel error of a model against a log.

Every channel's RMS error (simulated minus measured) is given in the channel's unit and in noise
units (divided by its group's ``sigma``, softenvs.loop.generic), over all samples and over the
held-out blocks of a calibration split (``train_fraction``: the model file's, else 0.8). Group
rows give ``generic.group_rmse`` (3D / planar norm for position groups) and the weighted score
(noise units, as calibrate reports it). The HTML report reuses softenvs.report's page, table
and PNG embedding: measured vs simulated per group, and the per-channel errors in noise units.
"""

from __future__ import annotations

import numpy as np

from . import generic


def _rms(e) -> float:
    return float(np.sqrt(np.mean(np.square(e)))) if np.size(e) else float("nan")


def compare(log, adapter, nominal: dict, effects, train_fraction: float = 0.8):
    """(doc, pred, meas): the error table of ``adapter.simulate(nominal, effects, log)``."""
    adapter.check_log(log)
    meas = np.asarray(adapter.measured(log), float)
    pred = np.asarray(adapter.simulate(nominal, effects, log), float)
    err = pred - meas
    try:
        held = ~generic.split_mask(log, adapter, train_fraction)
    except ValueError:  # too few blocks to split: report all samples only
        held = None
    names = adapter.channel_names()
    channels, groups = [], {}
    for g in adapter.groups:
        for c in g.columns:
            row = {"channel": names[c], "group": g.name, "unit": g.unit, "sigma": g.sigma,
                   "rmse": _rms(err[:, c]), "rmse_noise": _rms(err[:, c]) / g.sigma}
            if held is not None:
                row["heldout_rmse"] = _rms(err[held, c])
                row["heldout_rmse_noise"] = row["heldout_rmse"] / g.sigma
            channels.append(row)
        gd = {"unit": g.unit, "sigma": g.sigma, "rmse": generic.group_rmse(err, g),
              "score": generic.score(err, [g])}
        if held is not None:
            gd["heldout_rmse"] = generic.group_rmse(err[held], g)
            gd["heldout_score"] = generic.score(err[held], [g])
        groups[g.key] = gd
    doc = {"env": adapter.env_id, "score": generic.score(err, adapter.groups),
           "heldout_score": (generic.score(err[held], adapter.groups) if held is not None
                             else None),
           "train_fraction": float(train_fraction) if held is not None else None,
           "rmse_mm": generic.group_rmse(err, next(g for g in adapter.groups
                                                   if g.name == adapter.primary)),
           "groups": groups, "channels": channels}
    return doc, pred, meas


def fig_channels(log, adapter, pred, meas, title="measured vs simulated", train_fraction=None):
    """One panel per channel group: measured (solid) and simulated (dashed) over time; the
    held-out blocks of ``train_fraction`` shaded."""
    from ..report import plt, shade_heldout

    try:
        train = (generic.split_mask(log, adapter, train_fraction) if train_fraction else None)
    except ValueError:  # too few blocks to split
        train = None

    names = adapter.channel_names()
    G = len(adapter.groups)
    fig, axes = plt.subplots(G, 1, figsize=(10, 2.8 * G), squeeze=False, sharex=True,
                             layout="constrained")
    t = np.asarray(log.t, float)
    for ax, g in zip(axes[:, 0], adapter.groups):
        for k, c in enumerate(g.columns):
            col = f"C{k % 10}"
            ax.plot(t, meas[:, c], col, lw=0.8, label=f"{names[c]} measured")
            ax.plot(t, pred[:, c], col + "--", lw=0.8)
        shade_heldout(ax, t, train)
        ax.set_ylabel(f"{g.name} ({g.unit})")
        ax.legend(loc="upper right", fontsize=6, ncol=min(6, len(g.columns)))
    axes[-1, 0].set_xlabel("time (s); dashed: simulated")
    fig.suptitle(title)
    return fig


def fig_noise_units(doc):
    """Per-channel RMS error in noise units (all samples and held-out)."""
    from ..report import plt

    rows = doc["channels"]
    x = np.arange(len(rows))
    fig, ax = plt.subplots(figsize=(max(5, 0.45 * len(rows)), 3.5), layout="constrained")
    ax.bar(x - 0.2, [r["rmse_noise"] for r in rows], 0.4, label="all samples")
    if doc["heldout_score"] is not None:
        ax.bar(x + 0.2, [r["heldout_rmse_noise"] for r in rows], 0.4, label="held-out")
    ax.axhline(1.0, color="k", ls=":", lw=0.8)
    ax.set_xticks(x, [r["channel"] for r in rows], rotation=60, fontsize=7)
    ax.set_ylabel("RMS error / sensor noise")
    ax.set_yscale("log")
    ax.set_title("per-channel error in noise units (1: right up to the noise)")
    ax.legend(fontsize=7)
    return fig


def report_html(log, adapter, doc, pred, meas, title: str) -> str:
    from .. import report as rp

    fmt = lambda v: "" if v is None else f"{v:.4g}"  # noqa: E731
    cols = ["channel", "unit", "rmse", "rmse_noise", "heldout_rmse", "heldout_rmse_noise"]
    rows = [{k: (fmt(r.get(k)) if k not in ("channel", "unit") else r[k]) for k in cols}
            for r in doc["channels"]]
    grows = [{"group": k, **{c: fmt(v.get(c)) for c in ("rmse", "score", "heldout_rmse",
                                                         "heldout_score")}}
             for k, v in doc["groups"].items()]
    return rp.page(title, [
        ("summary", f"<p>weighted score (noise units) {fmt(doc['score'])} over all samples, "
                    f"{fmt(doc['heldout_score'])} over the held-out blocks</p>"),
        ("groups (rmse in the group's unit; score in noise units)",
         rp.table(grows, ["group", "rmse", "score", "heldout_rmse", "heldout_score"])),
        ("channels", rp.table(rows, cols)),
        ("measured vs simulated", rp._png(fig_channels(log, adapter, pred, meas,
                                                       train_fraction=doc["train_fraction"]))),
        ("error in noise units", rp._png(fig_noise_units(doc)))])


__all__ = ["compare", "report_html", "fig_channels", "fig_noise_units"]
