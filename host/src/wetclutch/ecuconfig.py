"""The ECU's INI file read as wetclutch-ecu reads it (inih as Debian builds it).

Full-line ``;`` and ``#`` comments only: a value keeps whatever follows ``=`` (so
``faces = 8 ; note`` is the value ``8 ; note``, which wetclutch-ecu rejects as a number, and so
does every reader here); no interpolation; a repeated section or key is an error.
``wetclutch engage --config`` and the studies both read configs through this.

Keys: wetclutch-ecu matches them case-insensitively. ``keep_case=False`` does the same (lookups
fold case); the studies keep the case (``keep_case=True``) because they write configs back and
map keys onto the library's field names, so they need a key spelled as in
firmware_sim/config/default.ini and say so when it is not.
"""
from __future__ import annotations

import configparser
import os
from pathlib import Path


class ConfigReadError(Exception):
    """A config that cannot be read or parsed (one line, naming the file)."""


def new_parser(keep_case: bool = True) -> configparser.ConfigParser:
    cp = configparser.ConfigParser(comment_prefixes=(";", "#"), inline_comment_prefixes=None,
                                   interpolation=None, strict=True)
    if keep_case:
        cp.optionxform = str  # type: ignore[assignment,method-assign]
    return cp


def read(path: str | os.PathLike[str], keep_case: bool = True) -> configparser.ConfigParser:
    p = Path(path)
    if not p.is_file():
        raise ConfigReadError(f"config file not found: {p}")
    cp = new_parser(keep_case)
    try:
        with p.open(encoding="utf-8") as fh:
            cp.read_file(fh, source=str(p))
    except OSError as exc:
        raise ConfigReadError(f"cannot read config {p}: {exc.strerror or exc}") from None
    except (configparser.Error, UnicodeDecodeError) as exc:
        raise ConfigReadError(f"cannot parse config {p}: {str(exc).splitlines()[0]}") from None
    return cp
