"""Output files that are never left half-written, and never replace what is not a file.

The rule is the ECU's for its ``--out`` trace: a new path or a regular file is written to a
temporary file beside it and renamed over it once complete, so an error or Ctrl-C leaves the
previous file as it was; a FIFO or a character device (``/dev/null``, ``/dev/stdout``) is
written in place, because renaming over it would replace the device with a regular file (as
root: ``/dev/null`` itself); a symbolic link stays and its target is written under the same
rule; anything else (a directory, a socket, a dangling link) is refused.
"""
from __future__ import annotations

import os
import secrets
import stat
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any, Iterator, Optional

from .errors import InputError


def _create_beside(target: Path) -> tuple[int, Path]:
    """A new file beside ``target`` (hidden, same suffix), created 0666 so the kernel applies the
    umask as for any new file (mkstemp's 0600 would not)."""
    for _ in range(100):
        tmp = target.with_name(f".{target.name}.{secrets.token_hex(4)}.tmp{target.suffix}")
        try:
            return os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_CLOEXEC, 0o666), tmp
        except FileExistsError:
            continue
        except OSError as exc:
            raise _error(target, exc) from None
    raise InputError(f"cannot write {target}: no free temporary name beside it")


def _kind(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISSOCK(mode):
        return "a socket"
    if stat.S_ISBLK(mode):
        return "a block device"
    return "not a regular file"


def _error(path: Path, exc: OSError) -> InputError:
    return InputError(f"cannot write {path}: {exc.strerror or exc}")


def _classify(path: str | os.PathLike[str]) -> tuple[Path, Optional[os.stat_result]]:
    """The file to write (a link's target) and its stat (None: a new file), or InputError."""
    target = Path(path)
    if target.is_symlink():
        real = Path(os.path.realpath(target))
        if not real.exists():
            raise InputError(f"cannot write {target}: it is a dangling link (to {real})")
        target = real
    try:
        st = os.stat(target)
    except FileNotFoundError:
        if not target.parent.is_dir():
            raise InputError(f"cannot write {target}: directory {target.parent} does not exist") from None
        return target, None
    except OSError as exc:
        raise _error(target, exc) from None
    if not (stat.S_ISREG(st.st_mode) or stat.S_ISFIFO(st.st_mode) or stat.S_ISCHR(st.st_mode)):
        raise InputError(f"cannot write {target}: it is {_kind(st.st_mode)}")
    return target, st


def check(path: str | os.PathLike[str]) -> Path:
    """``path`` checked under the rule above before anything is written (commands check their
    outputs with it before the work): the file that will be written, or InputError."""
    return _classify(path)[0]


@contextmanager
def staged_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """The path to write ``path``'s content to, for writers that take a path (matplotlib,
    asammdf). A temporary file beside it keeps the suffix (writers choose the format by it)
    and replaces ``path`` when the block completes; on any exception it is removed."""
    target, old = _classify(path)
    if old is not None and not stat.S_ISREG(old.st_mode):   # a FIFO or a character device
        try:
            yield target
        except OSError as exc:
            raise _error(target, exc) from None
        return
    fd, tmp = _create_beside(target)
    try:
        if old is not None:   # a replaced file keeps its mode
            os.fchmod(fd, stat.S_IMODE(old.st_mode))
        os.close(fd)
        yield tmp
        os.replace(tmp, target)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise _error(target, exc) from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


@contextmanager
def open_output(path: str | os.PathLike[str], *, binary: bool = False,
                newline: Optional[str] = None) -> Iterator[IO[Any]]:
    """``open(path, "w")`` under the rule above (text in UTF-8 unless ``binary``)."""
    with staged_path(path) as p:
        try:
            fh = open(p, "wb") if binary else open(p, "w", encoding="utf-8", newline=newline)
        except OSError as exc:
            raise _error(Path(path), exc) from None
        with fh:
            yield fh
