"""Output safety for the command lines: a pre-flight check of every output, and atomic writers.

``plan_outputs`` runs before any work: it refuses (``OutputError``, one line) an output that is an
input (same resolved path or same inode: a hard link or symlink to the measured log, its
sidecar, the model file), two outputs on one path, an existing file unless ``force``, a
directory where a file goes, and a parent directory that is missing or not writable. It creates
nothing. The writers (``atomic_paths``, ``write_text``) write into temporary files in the
target's directory, fsync them and ``os.replace`` them into place, so a crash leaves the old file
or none, never a half-written one.
"""

from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

FORCE_HELP = "overwrite existing output files"


class OutputError(ValueError):
    """An output path refused before any work (one line: which option, which path, why)."""


def log_files(path) -> tuple[Path, Path]:
    """(table, sidecar) a log saved at ``path`` writes: the table at exactly ``path`` (its
    extension as given), the JSON sidecar beside it (``path`` with suffix ``.json``)."""
    p = Path(path)
    if not p.name or p.name in (".", ".."):
        raise OutputError(f"{path}: not a file name")
    side = p.with_suffix(".json")
    if side == p:
        raise OutputError(f"{p}: a log cannot end in .json (that is the name of its sidecar)")
    return p, side


def log_outputs(label: str, path) -> list[tuple[str, Path]]:
    """The (label, path) outputs of a log written at ``path``: its table and its sidecar."""
    if path is None:
        return []
    try:
        table, side = log_files(path)
    except OutputError as e:
        raise OutputError(f"{label} {e}") from None
    return [(label, table), (f"{label} (its sidecar)", side)]


def log_inputs(path) -> list[Path]:
    """The files a log named ``path`` is read from: the path and its ``.json`` sidecar (and, where
    the path does not exist, its ``.csv``, which the robot readers read instead)."""
    if path is None:
        return []
    p = Path(path)
    out = [p]
    try:
        out.append(p.with_suffix(".json"))
        if not p.exists():  # the robot readers read LOG.csv for LOG
            out.append(p.with_suffix(".csv"))
    except ValueError:  # a name with no stem
        pass
    return out


def _resolve(p) -> Path:
    return Path(os.path.abspath(os.path.expanduser(str(p)))).resolve()


def _same(a: Path, b: Path) -> bool:
    if a == b:
        return True
    try:
        return os.path.samefile(a, b)  # hard links, bind mounts
    except OSError:  # either one does not exist
        return False


def plan_outputs(outputs, inputs=(), force: bool = False, new_dirs=()) -> list[Path]:
    """Check every output before any work; returns their resolved paths, in order.

    ``outputs``: (label, path) pairs (None paths skipped; include companion files, e.g.
    ``log_outputs``); ``inputs``: paths read (None skipped; missing ones ignored); ``force``:
    existing files may be replaced; ``new_dirs``: directories the command creates (outputs may go
    into them; their own parent must exist and be writable). Raises OutputError.
    """
    ins = [(str(p), _resolve(p)) for p in inputs if p is not None]
    made = {_resolve(d) for d in new_dirs}
    seen: list[tuple[str, str, Path]] = []
    out = []
    for label, p in outputs:
        if p is None:
            continue
        r = _resolve(p)
        for name, q in ins:
            if _same(r, q):
                raise OutputError(f"{label} {p} is the input {name}; write the output elsewhere")
        for other, op, q in seen:
            if _same(r, q):
                raise OutputError(f"{label} {p} is also {other} {op}; give them different paths")
        if r.is_dir():
            raise OutputError(f"{label} {p} is a directory, not a file")
        if os.path.lexists(r) and not force:
            raise OutputError(f"{label} {p} exists already; pass --force to overwrite it")
        _check_dir(label, p, r.parent, made)
        seen.append((label, str(p), r))
        out.append(r)
    return out


def _check_dir(label, p, d: Path, made) -> None:
    if d in made and not d.exists():
        _check_dir(label, p, d.parent, made)
        return
    if not d.exists():
        raise OutputError(f"{label} {p}: directory {d} does not exist")
    if not d.is_dir():
        raise OutputError(f"{label} {p}: {d} is not a directory")
    if not os.access(d, os.W_OK | os.X_OK):
        raise OutputError(f"{label} {p}: directory {d} is not writable")


def check_new_dir(label: str, d, inputs=()) -> Path:
    """A directory a command creates or fills (``demo --out``): not a file, not an input, and
    it or its parent writable. Returns it resolved."""
    r = _resolve(d)
    for p in inputs:
        if p is not None and _same(r, _resolve(p)):
            raise OutputError(f"{label} {d} is the input {p}; write the output elsewhere")
    if r.exists() and not r.is_dir():
        raise OutputError(f"{label} {d} is a file, not a directory")
    _check_dir(label, d, r if r.exists() else r.parent, set())
    return r


def _umask() -> int:
    m = os.umask(0)
    os.umask(m)
    return m


def fsync_dir(d: Path) -> None:
    """fsync a directory (a rename in it is then durable); errors ignored (not every FS can)."""
    try:
        fd = os.open(d, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextmanager
def atomic_paths(*paths):
    """Temporary paths (one per target, in the target's directory, with its extension) to write;
    on a clean exit each is fsynced and renamed onto its target, on an exception all are removed
    and the targets are left as they were (an OSError becomes a one-line OutputError)."""
    targets = [Path(p) for p in paths]
    temps: list[Path] = []
    try:
        for t in targets:
            fd, tmp = tempfile.mkstemp(dir=t.parent, prefix=f".{t.stem}.", suffix=f".tmp{t.suffix}")
            os.close(fd)
            temps.append(Path(tmp))
        yield temps if len(temps) != 1 else temps[0]
        mode = 0o666 & ~_umask()
        for tmp in temps:
            with open(tmp, "rb+") as f:
                os.fsync(f.fileno())
            os.chmod(tmp, mode)
        for tmp, t in zip(temps, targets):
            os.replace(tmp, t)
        for d in {t.parent for t in targets}:
            fsync_dir(d)
    except OSError as e:  # disk full, permissions changed meanwhile: one line, not a traceback
        where = e.filename or ", ".join(map(str, targets))
        raise OutputError(f"cannot write {where}: {e.strerror or e}") from None
    finally:
        for tmp in temps:
            try:
                os.unlink(tmp)
            except FileNotFoundError:
                pass


def write_text(path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (temporary file, fsync, rename)."""
    with atomic_paths(path) as tmp:
        tmp.write_text(text)
    return Path(path)


__all__ = ["OutputError", "plan_outputs", "check_new_dir", "log_files", "log_outputs",
           "log_inputs", "atomic_paths", "write_text", "FORCE_HELP"]
