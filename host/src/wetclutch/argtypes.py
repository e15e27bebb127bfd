"""argparse value types shared by the wetclutch CLIs: each rejects non-numbers, NaN/Inf,
out-of-range values and empty file names with a one-line message naming the option; and
``printable``, which every message passes through before it reaches the terminal."""
from __future__ import annotations

import argparse
import math
import os
from typing import Callable, TypeVar

from . import outfile
from .errors import InputError

T = TypeVar("T", int, float)

_MAX_ECHO = 120


def printable(text: str, limit: int = 2000) -> str:
    """``text`` with control characters, NULs and undecodable bytes shown as escapes (so
    binary junk from a file never reaches the terminal raw), on one line, bounded."""
    out = []
    for ch in text:
        if ch == "\n":
            out.append(" ")
        elif ch.isprintable() or ch == " ":
            out.append(ch)
        else:
            out.append(ascii(ch)[1:-1])
    s = "".join(out)
    return s if len(s) <= limit else s[: limit - 3] + "..."


def echo(text: str, limit: int = _MAX_ECHO) -> str:
    """A piece of user data quoted for a message: repr-style, escapes for anything not
    printable, at most ``limit`` characters."""
    short = text if len(text) <= limit else text[:limit] + "..."
    return repr(short)


def positive(kind: Callable[[str], T], name: str,
             allow_zero: bool = False) -> Callable[[str], T]:
    def parse(text: str) -> T:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {echo(text)}") from None
        if isinstance(value, float) and not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{name} must be finite, got {echo(text)}")
        if value < 0 or (value == 0 and not allow_zero):
            raise argparse.ArgumentTypeError(f"{name} must be {'>= 0' if allow_zero else '> 0'}, "
                                             f"got {echo(text)}")
        return value
    return parse


def finite(name: str) -> Callable[[str], float]:
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} expects a number, got {echo(text)}") \
                from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{name} expects a finite number, got {echo(text)}")
        return value
    return parse


def output_path(name: str) -> Callable[[str], str]:
    """A file to write, checked before the command's work (wetclutch.outfile.check: a new file
    in an existing directory, a regular file, a FIFO or a character device)."""
    def parse(text: str) -> str:
        if not text.strip():
            raise argparse.ArgumentTypeError(f"{name} needs a file name, got {echo(text)}")
        try:
            outfile.check(text)
        except InputError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
        return text
    return parse


def output_dir(name: str) -> Callable[[str], str]:
    """A directory to write files into: an existing one, or a new one (created by the command)."""
    def parse(text: str) -> str:
        if not text.strip():
            raise argparse.ArgumentTypeError(f"{name} needs a directory name, got {echo(text)}")
        if os.path.exists(text) and not os.path.isdir(text):
            raise argparse.ArgumentTypeError(f"{printable(text)} exists and is not a directory")
        return text
    return parse
