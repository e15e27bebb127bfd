import itertools
import os
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
# Test this checkout's package even if the venv's editable install points at another clone.
SRC = HERE.parent / "src"
sys.path.insert(0, str(SRC))
sys.path.insert(0, str(HERE))
os.environ["PYTHONPATH"] = os.pathsep.join(
    [str(SRC)] + ([os.environ["PYTHONPATH"]] if os.environ.get("PYTHONPATH") else []))

from fake_ecu import FakeEcu  # noqa: E402

_counter = itertools.count()


@pytest.fixture
def channel():
    """A virtual-bus channel of its own for each test."""
    return f"wc-test-{os.getpid()}-{next(_counter)}"


@pytest.fixture
def ecu(channel):
    with FakeEcu(channel) as fake:
        yield fake


@pytest.fixture
def bench(channel):
    import wetclutch

    with wetclutch.Bench(interface="virtual", channel=channel, status_timeout_s=1.0) as b:
        yield b


@pytest.fixture
def link(channel):
    """(BusLink on ``channel``, the ECU side's bus, the DBC): a receiving link to feed frames to."""
    import can

    from wetclutch import dbc as wdbc
    from wetclutch.link import BusLink

    db = wdbc.load()
    with can.Bus(interface="virtual", channel=channel) as ecu_side:
        lk = BusLink(can.Bus(interface="virtual", channel=channel), db=db).start()
        yield lk, ecu_side, db
        lk.close()
