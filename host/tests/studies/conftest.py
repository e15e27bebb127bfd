"""Fixtures of the studies tests. They run the real offline ECU (build/ecu/wetclutch-ecu) and the
real C library (build/lib/libwetclutch_py.so), found (and built when missing) as the studies find
them; `make test-studies` builds both first and names them in WETCLUTCH_ECU/WETCLUTCH_PYLIB."""
from __future__ import annotations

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
    from wetclutch.studies.common import find_ecu

    return find_ecu()


@pytest.fixture(scope="session")
def pylib() -> Path:
    from wetclutch.studies.common import find_pylib

    return find_pylib()
