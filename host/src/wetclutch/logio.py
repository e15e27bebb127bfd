"""Log files: writing with ``can.Logger`` (the suffix picks the format) and reading any
python-can format plus the text output of ``candump`` (with or without ``-t a``) and
``candump -L``."""
from __future__ import annotations

import re
import threading
from pathlib import Path
from typing import Iterator, Optional

from .errors import UsageError, WetclutchError

WRITE_SUFFIXES = (".asc", ".blf", ".csv", ".db", ".log", ".mf4", ".trc", ".txt")
READ_SUFFIXES = (".asc", ".blf", ".csv", ".db", ".log", ".mf4", ".trc")
_NO_GZIP = (".blf", ".db", ".mf4")

# `candump vcan0` and `candump -t a vcan0`:  (1700000000.123456)  vcan0  200   [8]  12 34 ...
_CANDUMP_TEXT = re.compile(
    r"^\s*(?:\((?P<ts>\d+(?:\.\d+)?)\)\s+)?(?P<iface>[A-Za-z][\w.-]*)\s+(?P<id>[0-9A-Fa-f]{1,8})"
    r"\s+\[(?P<dlc>\d)\]\s*(?P<rest>.*)$")
# `candump -L`:  (1700000000.123456) vcan0 200#1122334455667788
_CANDUMP_L = re.compile(
    r"^\s*\((?P<ts>\d+(?:\.\d+)?)\)\s+(?P<iface>\S+)\s+(?P<id>[0-9A-Fa-f]{1,8})#(?P<data>R?[0-9A-Fa-f]*)\s*$")


def _suffixes(path: Path) -> tuple[str, bool]:
    sfx = [s.lower() for s in path.suffixes]
    if sfx and sfx[-1] == ".gz":
        return (sfx[-2] if len(sfx) >= 2 else ""), True
    return (sfx[-1] if sfx else ""), False


def _mf4_available() -> bool:
    try:
        import asammdf  # noqa: F401
    except ImportError:
        return False
    return True


def check_writable(path: str | Path) -> Path:
    """Validates the log suffix before anything is opened; returns the path."""
    p = Path(path)
    suffix, gz = _suffixes(p)
    if suffix not in WRITE_SUFFIXES:
        raise UsageError(f"cannot write log {p}: unknown suffix {suffix or '(none)'!r}; use one of "
                         + " ".join(WRITE_SUFFIXES) + " (optionally + .gz)")
    if gz and suffix in _NO_GZIP:
        raise UsageError(f"cannot write log {p}: python-can cannot gzip {suffix} files")
    if suffix == ".mf4" and not _mf4_available():
        raise UsageError(f"cannot write log {p}: .mf4 needs python-can's optional dependency "
                         "asammdf (pip install 'python-can[mf4]'); use .blf or .asc instead")
    if not p.parent.exists():
        raise UsageError(f"cannot write log {p}: directory {p.parent} does not exist")
    return p


class FrameLogger:
    """A thread-safe wrapper around ``can.Logger``; call ``on_frame`` for every frame, then close."""

    def __init__(self, path: str | Path) -> None:
        import can

        self.path = check_writable(path)
        try:
            self._writer = can.Logger(str(self.path))
        except (OSError, ValueError, NotImplementedError) as exc:
            raise WetclutchError(f"cannot write log {self.path}: {exc}") from None
        self._lock = threading.Lock()
        self.frames = 0
        self._closed = False

    def on_frame(self, msg) -> None:
        with self._lock:
            if self._closed:
                return
            self._writer.on_message_received(msg)
            self.frames += 1

    __call__ = on_frame

    def close(self) -> None:
        with self._lock:
            if not self._closed:
                self._closed = True
                self._writer.stop()

    def __enter__(self) -> "FrameLogger":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _first_line(path: Path, gz: bool) -> Optional[str]:
    import gzip

    opener = gzip.open if gz else open
    try:
        with opener(path, "rt", encoding="utf-8", errors="replace") as fh:  # type: ignore[operator]
            for _ in range(50):
                line = fh.readline()
                if not line:
                    return None
                if line.strip():
                    return line
    except (OSError, EOFError):
        return None
    return None


def sniff(path: str | Path) -> str:
    """'candump' (text output), 'candump-L', a python-can suffix such as '.blf', or raises."""
    p = Path(path)
    if not p.exists():
        raise WetclutchError(f"cannot read log {p}: no such file")
    if p.is_dir():
        raise WetclutchError(f"cannot read log {p}: is a directory")
    suffix, gz = _suffixes(p)
    if suffix in ("", ".log", ".txt", ".dump", ".candump"):
        line = _first_line(p, gz)
        if line is not None:
            if _CANDUMP_L.match(line):
                return "candump-L"
            if _CANDUMP_TEXT.match(line):
                return "candump"
    if suffix in READ_SUFFIXES:
        if suffix == ".mf4" and not _mf4_available():
            raise WetclutchError(f"cannot read log {p}: .mf4 needs python-can's optional "
                                 "dependency asammdf (pip install 'python-can[mf4]')")
        return suffix
    raise WetclutchError(f"cannot read log {p}: unknown format (expected "
                         + " ".join(READ_SUFFIXES) + " or candump output)")


def _parse_candump(path: Path, gz: bool, long_form: bool) -> Iterator:
    import gzip

    import can

    pattern = _CANDUMP_L if long_form else _CANDUMP_TEXT
    opener = gzip.open if gz else open
    with opener(path, "rt", encoding="utf-8", errors="strict") as fh:  # type: ignore[operator]
        for lineno, line in enumerate(fh, start=1):
            if not line.strip():
                continue
            m = pattern.match(line)
            if not m:
                raise WetclutchError(f"cannot read log {path} line {lineno}: not candump output: "
                                     f"{line.strip()[:60]!r}")
            id_text = m.group("id")
            ts = float(m.group("ts")) if m.group("ts") else 0.0
            remote = False
            if long_form:
                data_text = m.group("data")
                remote = data_text.startswith("R")
                data = b"" if remote else bytes.fromhex(data_text)
                dlc = len(data)
            else:
                dlc = int(m.group("dlc"))
                rest = m.group("rest").strip()
                if "remote request" in rest:
                    remote, data = True, b""
                else:
                    hex_bytes = rest.split()[:dlc]
                    try:
                        data = bytes(int(b, 16) for b in hex_bytes)
                    except ValueError:
                        raise WetclutchError(f"cannot read log {path} line {lineno}: bad data "
                                             f"bytes {rest[:40]!r}") from None
                    if len(data) != dlc:
                        raise WetclutchError(f"cannot read log {path} line {lineno}: [{dlc}] but "
                                             f"{len(data)} data bytes")
            yield can.Message(timestamp=ts, arbitration_id=int(id_text, 16),
                              is_extended_id=len(id_text) == 8, is_remote_frame=remote,
                              dlc=dlc, data=data, channel=m.group("iface"))


def iter_frames(path: str | Path) -> Iterator:
    """Yields ``can.Message`` objects; any read problem becomes a one-line WetclutchError."""
    import can

    p = Path(path)
    kind = sniff(p)
    _, gz = _suffixes(p)
    try:
        if kind in ("candump", "candump-L"):
            yield from _parse_candump(p, gz, kind == "candump-L")
            return
        reader = can.LogReader(str(p))
        try:
            for msg in reader:
                yield msg
        finally:
            reader.stop()
    except WetclutchError:
        raise
    except Exception as exc:  # each python-can reader raises its own types on bad input
        detail = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise WetclutchError(f"cannot read log {p}: {detail[:160]}") from None


def read_frames(path: str | Path) -> list:
    return list(iter_frames(path))
