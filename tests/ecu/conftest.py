"""Shared fixtures for the ECU pytest tier (offline mode, CLI, C vs Python packing)."""
import configparser
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
CONFIG_DIR = ROOT / "firmware_sim" / "config"
DBC = ROOT / "dbc" / "wetclutch.dbc"


def _exe(env: str, default: str) -> pathlib.Path:
    path = pathlib.Path(os.environ.get(env, ROOT / "build" / "ecu" / default))
    if not path.is_file():
        pytest.fail(f"{path} is missing: run `make ecu` (or `make test-ecu`)")
    return path


@pytest.fixture(scope="session")
def ecu_bin() -> pathlib.Path:
    return _exe("WETCLUTCH_ECU", "wetclutch-ecu")


@pytest.fixture(scope="session")
def pack_bin() -> pathlib.Path:
    return _exe("WETCLUTCH_PACK", "pack_stdin")


def read_ini(path: pathlib.Path) -> configparser.ConfigParser:
    """The INI as the Python side reads it (strict configparser, case-preserving keys)."""
    cp = configparser.ConfigParser(interpolation=None, strict=True)
    cp.optionxform = str  # keep cp_J_kgK etc.
    with open(path, encoding="utf-8") as f:
        cp.read_file(f)
    return cp


def write_ini(cp: configparser.ConfigParser, path: pathlib.Path) -> pathlib.Path:
    with open(path, "w", encoding="utf-8") as f:
        cp.write(f)
    return path


@pytest.fixture()
def run_ecu(ecu_bin):
    def run(*args, check_rc=None, timeout=60):
        p = subprocess.run([str(ecu_bin), *map(str, args)], capture_output=True, text=True, timeout=timeout)
        if check_rc is not None:
            assert p.returncode == check_rc, f"rc {p.returncode}, stderr:\n{p.stderr}"
        return p
    return run
