"""The command lines' last line of defence: expected errors as one line, the rest as a crash log.

``softenvs`` and ``softenvs-hw`` call :func:`expected_message` for the errors bad input causes
(ValueError and its kin, OS errors on files, YAML errors, bad encodings: exit 2) and
:func:`report_unexpected` for anything else: one line
``PROG: internal error: TYPE: MESSAGE (traceback written to PATH)`` on stderr, the full traceback
in a crash log under ``$XDG_STATE_HOME/softenvs/`` (default ``~/.local/state/softenvs/``; the
system temp folder if that cannot be written), named ``PROG-crash-YYYYmmddTHHMMSS-PID.log``.
A bare traceback never reaches the terminal.
"""

from __future__ import annotations

import datetime
import os
import sys
import tempfile
import traceback
from pathlib import Path

#: exit code of an internal error (BSD sysexits EX_SOFTWARE)
EXIT_INTERNAL = 70


def _expected_types() -> tuple[type[BaseException], ...]:
    types: list[type[BaseException]] = [ValueError, OSError, UnicodeError]
    try:
        import yaml

        types.append(yaml.YAMLError)
    except ImportError:  # pragma: no cover - yaml is a core dependency
        pass
    from .effects.base import PluginError  # a plugin the user named that fails: their input

    types.append(PluginError)
    return tuple(types)


#: errors that bad input (arguments, files) causes: one line, exit 2
EXPECTED = _expected_types()


def first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def expected_message(exc: BaseException) -> str:
    """One line for an expected error; an OS error names its file."""
    if isinstance(exc, OSError) and getattr(exc, "filename", None) and exc.strerror:
        return f"{exc.filename}: {exc.strerror}"
    if isinstance(exc, UnicodeDecodeError):
        return (f"not UTF-8 text (byte {exc.object[exc.start]:#04x} at offset {exc.start}); "
                "save it as UTF-8")
    return first_line(exc)


def crash_dir() -> Path:
    """Folder of the crash logs: $XDG_STATE_HOME/softenvs (default ~/.local/state/softenvs)."""
    base = os.environ.get("XDG_STATE_HOME") or os.path.join(os.path.expanduser("~"), ".local",
                                                             "state")
    return Path(base) / "softenvs"


def write_crash_log(prog: str, exc: BaseException, argv=None) -> Path:
    """Write ``exc``'s full traceback (with the command line and versions); returns the path."""
    stamp = datetime.datetime.now().strftime("%Y%m%dT%H%M%S")
    name = f"{prog}-crash-{stamp}-{os.getpid()}.log"
    args = sys.argv[1:] if argv is None else list(argv)
    body = (f"{prog} {' '.join(map(str, args))}\npython {sys.version.split()[0]}, "
            f"{datetime.datetime.now().isoformat(timespec='seconds')}\n\n"
            + "".join(traceback.format_exception(type(exc), exc, exc.__traceback__)))
    for folder in (crash_dir(), Path(tempfile.gettempdir()) / "softenvs"):
        try:
            folder.mkdir(parents=True, exist_ok=True)
            path = folder / name
            path.write_text(body)
            return path
        except OSError:
            continue
    raise OSError("no writable folder for the crash log")  # pragma: no cover


def report_unexpected(prog: str, exc: BaseException, argv=None) -> int:
    """Print the one-line internal-error message with the crash log's path; EXIT_INTERNAL."""
    try:
        where = f"traceback written to {write_crash_log(prog, exc, argv)}"
    except OSError:
        where = "no crash log could be written"
    print(f"{prog}: internal error: {type(exc).__name__}: {first_line(exc)} ({where})",
          file=sys.stderr, flush=True)
    return EXIT_INTERNAL


__all__ = ["EXPECTED", "EXIT_INTERNAL", "expected_message", "first_line", "crash_dir",
           "write_crash_log", "report_unexpected"]
