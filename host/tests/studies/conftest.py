"""Fixtures of the studies tests. They run the real offline ECU (build/ecu/wetclutch-ecu) and the
real C library (build/lib/libwetclutch_py.so); `make test-studies` builds both first."""
from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
CONFIG_DIR = ROOT / "firmware_sim" / "config"


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def default_ini() -> Path:
    return CONFIG_DIR / "default.ini"


@pytest.fixture(scope="session")
def paper_ini() -> Path:
    return CONFIG_DIR / "paper_example.ini"


@pytest.fixture(scope="session")
def ecu() -> Path:
    path = Path(os.environ.get("WETCLUTCH_ECU", ROOT / "build" / "ecu" / "wetclutch-ecu"))
    assert path.is_file(), f"{path} missing: run `make ecu` (make test-studies does)"
    return path


@pytest.fixture(scope="session")
def pylib() -> Path:
    path = Path(os.environ.get("WETCLUTCH_PYLIB", ROOT / "build" / "lib" / "libwetclutch_py.so"))
    assert path.is_file(), f"{path} missing: run `make pylib` (make test-studies does)"
    return path
