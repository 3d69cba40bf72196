"""Measurement logs: one canonical table plus a JSON sidecar, and importers for raw formats.

Canonical log (``LOG.csv`` + ``LOG.json``):

- CSV columns: ``t_s`` (time since the first sample, s), ``u1..uN`` (commanded pressures, bar,
  sent at ``t_s``), and ``<role>_x_mm, <role>_y_mm, <role>_z_mm`` for every tracked point, in the
  base sensor's frame (mm). Roles for the flagship: ``proximal_tip``, ``distal_tip``.
- A row's measurement is read at ``t_s``; a command in the same row is sent at that instant (with
  no delay a measurement sees it at once; real rigs show the delay effect).
- Sidecar: ``{"format": "softenvs-log/1", "env": ..., "units": {...}, "roles": [...],
  "source": ..., "base_sensor": ..., "notes": ...}``.

Everything downstream (replay, compare, calibrate, diagnose, agents) reads only this form.
``load_log`` detects the raw EM format of data/korn2026 (``time, p1..p6, ks, 0A_*, 0B_*, 0C_*``)
by its header and imports it; errors name the file, row and column in one line.
"""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

FORMAT = "softenvs-log/1"


class LogError(ValueError):
    """A log that cannot be read; the message names file, row and column."""


@dataclass
class Log:
    t: np.ndarray  # (N,) s
    u: np.ndarray  # (N, nu) bar
    pos: dict[str, np.ndarray]  # role -> (N, 3) mm, base sensor frame
    meta: dict = field(default_factory=dict)

    @property
    def roles(self) -> list[str]:
        return list(self.pos)

    def __len__(self) -> int:
        return len(self.t)

    def positions(self) -> np.ndarray:
        """(N, n_roles, 3) mm in role order."""
        return np.stack([self.pos[r] for r in self.roles], axis=1)

    def command_index(self) -> np.ndarray:
        """Index of the command block each sample belongs to (increments when u changes)."""
        ch = np.r_[True, np.any(np.abs(np.diff(self.u, axis=0)) > 1e-9, axis=1)]
        return np.cumsum(ch) - 1

    def samples_since_change(self) -> np.ndarray:
        idx = self.command_index()
        out = np.zeros(len(idx), int)
        for k in range(1, len(idx)):
            out[k] = 0 if idx[k] != idx[k - 1] else out[k - 1] + 1
        return out

    def save(self, path) -> Path:
        """Write the CSV at exactly ``path`` (the extension as given) and the JSON sidecar beside
        it (``path`` with suffix ``.json``), both atomically; returns ``path``."""
        return write_log(path, *self._table(), self._sidecar())

    def _table(self) -> tuple[list[str], np.ndarray]:
        header = ["t_s"] + [f"u{i + 1}" for i in range(self.u.shape[1])]
        for r in self.roles:
            header += [f"{r}_{a}_mm" for a in "xyz"]
        return header, np.column_stack([self.t, self.u] + [self.pos[r] for r in self.roles])

    def _sidecar(self) -> dict:
        return {"format": FORMAT, "units": {"t_s": "s", "u": "bar", "positions": "mm"},
                "roles": self.roles, **{k: v for k, v in self.meta.items() if k != "roles"}}

    def subset(self, mask) -> "Log":
        return Log(self.t[mask], self.u[mask], {r: p[mask] for r, p in self.pos.items()},
                   dict(self.meta))


def write_log(path, header, rows, meta: dict) -> Path:
    """A log's CSV (``header``, then ``rows`` with 6 decimals) at exactly ``path`` and its sidecar
    ``meta`` beside it (softenvs.outputs.log_files), written atomically; returns ``path``."""
    from .outputs import atomic_paths, log_files

    path, side = log_files(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_paths(path, side) as (tmp_csv, tmp_side):
        with tmp_csv.open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow(header)
            for row in rows:
                w.writerow([f"{v:.6f}" for v in row])
        tmp_side.write_text(json.dumps(meta, indent=2))
    return path


def read_robot_csv(path, want, env_id: str, min_rows: int = 1, period: float | None = None):
    """A robot log's CSV and JSON sidecar, checked cell by cell (the PAUL, trunk and DTPM logs).

    ``want``: the expected header (list), or a callable ``(header, meta) -> list`` when it depends
    on the sidecar (e.g. the trunk's roles). Returns (csv path, data (N, C) float, meta dict).
    One-line ValueErrors name the file, and the row and column where there is one: missing file,
    bad header, wrong column count, non-numeric or non-finite cells, decreasing or (without
    ``period``) repeated ``t_s`` (softenvs.timestamps.check_time), invalid sidecar JSON or
    another env's sidecar. ``period`` (s): ``t_s`` becomes ``index * period``;
    ``meta["time_stamps"]`` describes the stamps as read.
    """
    path = Path(path)
    if path.suffix != ".csv" and (path.suffix == ".json" or not path.is_file()):
        path = path.with_suffix(".csv")  # LOG or LOG.json names LOG.csv; LOG.txt is read as named
    if not path.is_file():
        raise ValueError(f"{path}: no such log file")
    rows = [r for r in csv.reader(io.StringIO(read_text(path), newline="")) if r]
    if len(rows) < 1 + min_rows:
        raise ValueError(f"{path}: needs a header and at least {min_rows} row(s)")
    _check_separator(path, rows[0])
    meta = {}
    side = path.with_suffix(".json")
    if side.is_file():
        meta = read_sidecar(side, env_id)
    header = [h.strip() for h in rows[0]]
    want = list(want(header, meta) if callable(want) else want)
    if header != want:
        raise ValueError(f"{path}: header must be {','.join(want)}, got {','.join(header)}")
    data = np.zeros((len(rows) - 1, len(want)))
    for i, row in enumerate(rows[1:], start=2):
        if len(row) != len(want):
            raise ValueError(f"{path}: row {i} has {len(row)} columns, expected {len(want)}")
        for j, v in enumerate(row):
            try:
                x = float(v)
            except ValueError:
                raise ValueError(f"{path}: row {i} column {want[j]}: not a number: {v!r}") \
                    from None
            if not np.isfinite(x):
                raise ValueError(f"{path}: row {i} column {want[j]}: not finite: {v!r}")
            data[i - 2, j] = x
    from .timestamps import check_time

    data[:, 0], ts = check_time(path, data[:, 0], "t_s", period, LogError)
    meta["time_stamps"] = ts.as_dict("t_s")
    meta.setdefault("env", env_id)
    return path, data, meta


def check_command_range(path, u, lo: float, hi: float, what: str, unit: str,
                        names=None) -> None:
    """ValueError naming the first row and column of ``u`` (N, nu) outside [lo, hi]."""
    out = np.argwhere((u < lo - 1e-6) | (u > hi + 1e-6))
    if len(out):
        r, c = out[0]
        col = names[c] if names is not None else f"u{c + 1}"
        raise ValueError(f"{path}: row {r + 2} column {col}: {what} {u[r, c]} {unit} outside "
                         f"[{lo:g}, {hi:g}]")




def read_text(path, error: type[Exception] = LogError) -> str:
    """A text file's content as UTF-8 (a leading BOM dropped); a one-line ``error`` naming the
    file otherwise (unreadable, or not UTF-8, e.g. latin-1: the byte and its offset). Logs,
    sidecars and model files are all read through it."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise error(f"{path}: cannot read ({exc.strerror or exc})") from None
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise error(f"{path}: not UTF-8 text (byte {raw[exc.start]:#04x} at offset "
                    f"{exc.start}); save it as UTF-8") from None


def _check_separator(path, header_cells) -> None:
    if len(header_cells) == 1 and ";" in header_cells[0]:
        raise LogError(f"{path}: row 1: cells separated by ';'; a log's separator is ','")


def read_sidecar(side, env_id: str | None = None, units_env: str | None = None) -> dict:
    """A log's JSON sidecar, checked: a JSON object; ``format`` (if given) softenvs-log/1;
    ``env`` (if given) a known env id and, when ``env_id`` is given, that env; ``units`` (if
    given) a mapping whose t_s/u/positions entries agree with the env's columns (registration.log_units
    of ``units_env``, else of the env: the first word of each entry must match, so a sidecar
    saying kPa beside a CSV in bar is refused). One-line LogError naming the sidecar otherwise."""
    from .registration import ENVS, log_units

    side = Path(side)
    try:
        meta = json.loads(read_text(side))
    except json.JSONDecodeError as exc:
        raise LogError(f"{side}: invalid JSON sidecar ({exc.msg}, line {exc.lineno})") from None
    if not isinstance(meta, dict):
        raise LogError(f"{side}: a sidecar must hold a JSON object, got a JSON "
                       f"{type(meta).__name__}")
    if meta.get("format", FORMAT) != FORMAT:
        raise LogError(f"{side}: format={meta.get('format')!r}, expected {FORMAT!r}")
    env = meta.get("env")
    if env is not None and (not isinstance(env, str) or env not in ENVS):
        raise LogError(f"{side}: env={env!r} is not a known env; known: {', '.join(ENVS)}")
    if env_id is not None and env is not None and env != env_id:
        raise LogError(f"{side}: env={env!r} contradicts {env_id} (the env this log is read as)")
    units = meta.get("units")
    if units is not None:
        if not isinstance(units, dict):
            raise LogError(f"{side}: units must be a mapping, got {units!r}")
        want = log_units(units_env or env_id or env)
        for col, unit in want.items():
            got = units.get(col)
            if got is None:
                continue
            first = str(got).replace(",", " ").split()[:1]
            if first != [unit]:
                raise LogError(f"{side}: units.{col}={got!r} contradicts the log's columns "
                               f"(in {unit})")
    return meta


def _read_table(path: Path) -> tuple[list[str], np.ndarray]:
    text = read_text(path)
    lines = [ln for ln in text.splitlines() if ln.strip()]
    if not lines:
        raise LogError(f"{path}: empty file")
    _check_separator(path, lines[0].split(","))
    header = [h.strip() for h in lines[0].split(",")]
    if len(lines) < 2:
        raise LogError(f"{path}: no data rows after the header")
    data = np.empty((len(lines) - 1, len(header)))
    for i, ln in enumerate(lines[1:], start=2):
        cells = ln.split(",")
        if len(cells) != len(header):
            raise LogError(f"{path}: row {i}: {len(cells)} cells, header has {len(header)}")
        for j, c in enumerate(cells):
            try:
                v = float(c)
            except ValueError:
                raise LogError(f"{path}: row {i}, column {header[j]!r}: not a number: "
                               f"{c.strip()!r}") from None
            if not math.isfinite(v):
                raise LogError(f"{path}: row {i}, column {header[j]!r}: {c.strip()} is not finite")
            data[i - 2, j] = v
    return header, data


def _need(path, header, cols):
    missing = [c for c in cols if c not in header]
    if missing:
        raise LogError(f"{path}: missing column(s) {', '.join(missing)}")


def _check_time(path, header, t, col, period=None):
    """(time, its meta entry): softenvs.timestamps.check_time on column ``col``."""
    from .timestamps import check_time

    t2, ts = check_time(path, t, col, period, LogError)
    return t2, ts.as_dict(col)


def _check_pressure(path, header, data, cols, p_max):
    if p_max is None:  # the caller checks the robot's own range (softenvs.logcheck)
        return
    for c in cols:
        j = header.index(c)
        bad = np.nonzero((data[:, j] < -1e-6) | (data[:, j] > p_max + 1e-6))[0]
        if bad.size:
            k = int(bad[0])
            raise LogError(f"{path}: row {k + 2}, column {c!r}: pressure {data[k, j]} bar outside "
                           f"[0, {p_max}]")


def _quat_to_mat_scalar_last(q: np.ndarray) -> np.ndarray:
    x, y, z, w = q / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


KORN_SENSOR_FIELDS = ["pos_x", "pos_y", "pos_z", "orient_x", "orient_y", "orient_z", "orient_w"]


def is_korn_raw(header: list[str]) -> bool:
    return "time" in header and "p1" in header and any(h.endswith("_pos_x") for h in header)


def import_korn_raw(path, header, data, p_max: float = 1.8, period: float | None = None) -> Log:
    """Raw EM logs of the flagship (data/korn2026): roles from the data, not the letters.

    The sensor that barely moves is the base; of the others the nearer (mean distance) is the
    proximal tip and the farther the distal tip. Positions become mm in the base sensor's mean
    frame (its quaternion is scalar-last); the remaining mounting transform is fitted later.
    ``period`` (s): the time is ``index * period`` instead of the ``time`` stamps (load_log).
    """
    path = Path(path)
    pcols = sorted((h for h in header if h[:1] == "p" and h[1:].isdigit()), key=lambda h: int(h[1:]))
    _need(path, header, ["time"] + pcols)
    sensors = sorted({h[:-len("_pos_x")] for h in header if h.endswith("_pos_x")})
    for s in sensors:
        _need(path, header, [f"{s}_{f}" for f in KORN_SENSOR_FIELDS])
    if len(sensors) < 2:
        raise LogError(f"{path}: needs a base sensor and at least one tip sensor, found {sensors}")
    t = data[:, header.index("time")]
    t_rel, stamps = _check_time(path, header, t, "time", period)
    if period is None:
        t_rel = t_rel - t[0]  # seconds since the first sample; meta keeps the unix time
    _check_pressure(path, header, data, pcols, p_max)
    P = {s: data[:, [header.index(f"{s}_pos_{a}") for a in "xyz"]] for s in sensors}
    motion = {s: float(np.linalg.norm(P[s].std(axis=0))) for s in sensors}
    base = min(motion, key=motion.get)
    tips = [s for s in sensors if s != base]
    for s in tips:
        if motion[s] < 0.05:
            raise LogError(f"{path}: column {s + '_pos_x'!r}: sensor {s} never moves "
                           f"(std {motion[s]:.3f} mm); a tip sensor must follow the robot")
    if motion[base] > 1.0:
        raise LogError(f"{path}: column {base + '_pos_x'!r}: no static base sensor (the stillest, "
                       f"{base}, moves {motion[base]:.2f} mm)")
    qb = data[:, [header.index(f"{base}_orient_{a}") for a in "xyzw"]]
    qm = qb.mean(axis=0)
    Rb = _quat_to_mat_scalar_last(qm)
    pb = P[base].mean(axis=0)
    dist = {s: float(np.linalg.norm(P[s] - pb, axis=1).mean()) for s in tips}
    order = sorted(tips, key=dist.get)
    roles = (["distal_tip"] if len(order) == 1 else
             ["proximal_tip", "distal_tip"] if len(order) == 2 else
             [f"tip{i + 1}" for i in range(len(order))])
    pos = {r: (P[s] - pb) @ Rb for r, s in zip(roles, order)}
    u = data[:, [header.index(c) for c in pcols]]
    meta = {"env": "SoftPneumatic2Seg-v0" if len(pcols) == 6 else "SoftPneumatic1Seg-v0",
            "source": str(path), "source_format": "korn-raw",
            "sensor_roles": {"base": base, **{r: s for r, s in zip(roles, order)}},
            "base_sensor_motion_mm": motion[base], "t0_unix_s": float(t[0]),
            "time_stamps": stamps}
    return Log(t_rel, u, pos, meta)


def load_log(path, p_max: float | None = 1.8, env: str | None = None,
             period: float | None = None) -> Log:
    """Read a canonical log or a raw korn2026 EM log (detected by its header). p_max: pressures
    outside [0, p_max] bar are refused; None leaves the range to the caller (softenvs.logcheck).
    env: the env the log is read as; a sidecar naming another env is refused (read_sidecar).
    period: the sampling period (s) that replaces the time stamps by ``index * period``; without
    it, repeated stamps are refused (softenvs.timestamps); ``meta["time_stamps"]`` describes
    the stamps as read."""
    path = Path(path)
    if not path.exists():
        raise LogError(f"{path}: no such file")
    header, data = _read_table(path)
    if is_korn_raw(header):
        return import_korn_raw(path, header, data, p_max, period)
    _need(path, header, ["t_s"])
    ucols = [h for h in header if h[:1] == "u" and h[1:].isdigit()]
    if not ucols:
        raise LogError(f"{path}: missing command columns u1..uN")
    roles = [h[:-len("_x_mm")] for h in header if h.endswith("_x_mm")]
    if not roles:
        raise LogError(f"{path}: missing measured columns <role>_x_mm/_y_mm/_z_mm")
    for r in roles:
        _need(path, header, [f"{r}_{a}_mm" for a in "xyz"])
    t, stamps = _check_time(path, header, data[:, header.index("t_s")], "t_s", period)
    _check_pressure(path, header, data, ucols, p_max)
    meta = {}
    side = path.with_suffix(".json")
    if side.exists():
        meta = read_sidecar(side, env, units_env="SoftPneumatic2Seg-v0")  # columns in bar, mm
    meta["time_stamps"] = stamps
    pos = {r: data[:, [header.index(f"{r}_{a}_mm") for a in "xyz"]] for r in roles}
    for r in roles:
        if np.linalg.norm(pos[r].std(axis=0)) < 1e-4:
            raise LogError(f"{path}: column {r + '_x_mm'!r}: tracked point {r} never moves")
    return Log(t, data[:, [header.index(c) for c in ucols]], pos, meta)


def save_korn_raw(log: Log, path, base_offset_mm=(-6.0, -49.4, -217.9)) -> Path:
    """Write a log in the raw korn2026 EM format (letters shuffled as in the real files)."""
    path = Path(path)
    letters = {"distal_tip": "0A", "base": "0B", "proximal_tip": "0C"}
    header = ["time"] + [f"p{i + 1}" for i in range(log.u.shape[1])] + ["ks"]
    sensors = ["0A", "0B", "0C"]
    for s in sensors:
        header += [f"{s}_{f}" for f in KORN_SENSOR_FIELDS]
    off = np.asarray(base_offset_mm, float)
    from .outputs import atomic_paths

    with atomic_paths(path) as tmp, tmp.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for k in range(len(log)):
            row = [1.7626e9 + log.t[k]] + list(log.u[k]) + [1.0]
            for s in sensors:
                role = {v: r for r, v in letters.items()}[s]
                p = off if role == "base" else off + log.pos[role][k]
                row += list(p) + [0.0, 0.0, 0.0, 1.0]
            w.writerow([repr(float(v)) for v in row])
    return path
