"""Self-contained HTML reports (plots embedded as PNG) for compare and diagnose."""

from __future__ import annotations

import base64
import html
import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def _png(fig) -> str:
    """The figure as an embedded PNG. The report's figures are made with matplotlib's
    constrained layout engine (labels, titles, legends and colour bars kept apart)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    plt.close(fig)
    return "<img src='data:image/png;base64," + base64.b64encode(buf.getvalue()).decode() + "'/>"


def shade_heldout(ax, t, train) -> None:
    """Shade the held-out samples (``train`` False) of a time axis, labelled once."""
    if train is None or np.all(train):
        return
    held = ~np.asarray(train, bool)
    edges = np.flatnonzero(np.diff(np.r_[0, held.astype(int), 0]))
    for k, (a, b) in enumerate(zip(edges[::2], edges[1::2])):
        ax.axvspan(t[a], t[min(b, len(t) - 1)], color="0.85", zorder=0,
                   label="held out" if k == 0 else None)


def fig_time(log, sim_pos, title="measured vs simulated", train=None):
    """Measured (solid) vs simulated (dashed) x, y per tracked point; held-out samples
    (``train`` False) shaded."""
    roles = log.roles
    fig, axes = plt.subplots(len(roles), 1, figsize=(10, 2.6 * len(roles)), squeeze=False,
                             sharex=True, layout="constrained")
    meas = log.positions()
    for i, r in enumerate(roles):
        ax = axes[i, 0]
        for a, c in zip(range(2), ("C0", "C1")):
            ax.plot(log.t, meas[:, i, a], c, lw=0.8, label=f"measured {'xy'[a]}")
            ax.plot(log.t, sim_pos[:, i, a], c + "--", lw=0.8, label=f"simulated {'xy'[a]}")
        shade_heldout(ax, log.t, train)
        ax.set_ylabel(f"{r} (mm)")
        ax.legend(loc="upper right", fontsize=7, ncol=5)
    axes[-1, 0].set_xlabel("time (s)")
    fig.suptitle(title)
    return fig


def fig_workspace_error(log, sim_pos):
    meas = log.positions()
    err = np.linalg.norm(sim_pos - meas, axis=-1)
    fig, axes = plt.subplots(1, len(log.roles), figsize=(5 * len(log.roles), 4), squeeze=False,
                             layout="constrained")
    for i, r in enumerate(log.roles):
        ax = axes[0, i]
        sc = ax.scatter(meas[:, i, 0], meas[:, i, 1], c=err[:, i], s=6, cmap="viridis")
        fig.colorbar(sc, ax=ax, label="error (mm)")
        ax.set_title(f"{r}: error over the workspace")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        ax.set_aspect("equal", "datalim")
    return fig


def fig_within_hold(log, residual):
    since = log.samples_since_change()
    fig, ax = plt.subplots(figsize=(5, 3.5), layout="constrained")
    for i, r in enumerate(log.roles):
        e = np.linalg.norm(residual[:, i], axis=-1)
        ks = sorted(set(since.tolist()))[:8]
        ax.plot(ks, [e[since == k].mean() for k in ks], "o-", label=r)
    ax.set_xlabel("samples since the command changed")
    ax.set_ylabel("mean |residual| (mm)")
    ax.set_title("residual within holds (creep, delay)")
    ax.legend()
    return fig


def fig_over_time(log, residual):
    fig, ax = plt.subplots(figsize=(5, 3.5), layout="constrained")
    for i, r in enumerate(log.roles):
        ax.plot(log.t, np.linalg.norm(residual[:, i], axis=-1), lw=0.5, label=r)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("|residual| (mm)")
    ax.set_title("residual over time (drift)")
    ax.legend()
    return fig


def fig_other_segment(log, residual, robot):
    from .diagnose import moments

    m = moments(log.u, robot)
    fig, ax = plt.subplots(figsize=(5, 3.5), layout="constrained")
    if robot.n_segments > 1:
        ax.scatter(np.linalg.norm(m[:, 1], axis=1), np.linalg.norm(residual[:, 0], axis=-1), s=4,
                   label="proximal residual vs distal command")
        ax.scatter(np.linalg.norm(m[:, 0], axis=1), np.linalg.norm(residual[:, 1], axis=-1), s=4,
                   label="distal residual vs proximal command")
        ax.legend(fontsize=7)
    ax.set_xlabel("other segment's bending command |sum p d| (bar)")
    ax.set_ylabel("|residual| (mm)")
    ax.set_title("crosstalk signature")
    return fig


def fig_loops(log, residual, robot):
    """Residual against the segment's own command, coloured by loading / unloading."""
    from .diagnose import moments

    m = moments(log.u, robot)
    fig, ax = plt.subplots(figsize=(5, 3.5), layout="constrained")
    s = robot.n_segments - 1
    mag = np.linalg.norm(m[:, s], axis=1)
    dm = np.r_[0, np.diff(mag)]
    e = residual[:, -1, 0]
    ax.scatter(mag[dm > 0], e[dm > 0], s=4, c="C3", label="loading")
    ax.scatter(mag[dm < 0], e[dm < 0], s=4, c="C0", label="unloading")
    ax.set_xlabel("distal-segment command magnitude (bar)")
    ax.set_ylabel("distal residual x (mm)")
    ax.set_title("hysteresis signature")
    ax.legend()
    return fig


def fig_correlations(corr):
    fig, ax = plt.subplots(figsize=(5, 3.5), layout="constrained")
    ax.stem(corr["lags"], corr["autocorrelation"], linefmt="C0-", markerfmt="C0o",
            label="residual autocorrelation")
    ax.plot(corr["lags"], corr["cross_correlation"], "C1s-", label="residual x |command change|")
    for b in (corr["band95"], -corr["band95"]):
        ax.axhline(b, color="k", ls=":", lw=0.8)
    ax.set_xlabel("lag (samples)")
    ax.legend(fontsize=7)
    ax.set_title("correlation with 95 % bands")
    return fig


def page(title: str, sections: list[tuple[str, str]]) -> str:
    body = "".join(f"<h2>{html.escape(h)}</h2>{c}" for h, c in sections)
    return (f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
            "<style>body{font-family:sans-serif;max-width:1100px;margin:auto}table{border-collapse:"
            "collapse}td,th{border:1px solid #ccc;padding:3px 8px}img{max-width:100%}"
            # a command line (long paths, --plugin FILE) wraps instead of widening the page
            "pre{white-space:pre-wrap;overflow-wrap:anywhere}</style>"
            f"</head><body><h1>{html.escape(title)}</h1>{body}</body></html>")


def table(rows: list[dict], cols: list[str]) -> str:
    head = "".join(f"<th>{html.escape(c)}</th>" for c in cols)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(r.get(c, '')))}</td>" for c in cols)
                   + "</tr>" for r in rows)
    return f"<table><tr>{head}</tr>{body}</table>"
