"""The real virtual ECU (build/ecu/wetclutch-ecu) on the socketcand endpoint, driven by
python-can's own socketcand client. Frames are built from the DBC with cantools and protected
with autosar-e2e (independent of the ECU's C code); the ECU's replies are checked the same way.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable

import can
import e2e.p01
import pytest
from traffic import DBC, MSG, data_id, protected_bytes

def protected(name: str, counter: int, corrupt: bool = False, **signals: float) -> can.Message:
    return can.Message(arbitration_id=MSG[name].frame_id, data=protected_bytes(name, counter, corrupt, **signals),
                       is_extended_id=False)


def connect(port: int) -> can.BusABC:
    return can.Bus(interface="socketcand", host="127.0.0.1", port=port, channel="vcan0")


def collect(bus: can.BusABC, seconds: float) -> list[can.Message]:
    out = []
    end = time.monotonic() + seconds
    while (left := end - time.monotonic()) > 0:
        m = bus.recv(timeout=min(left, 0.1))
        if m is not None:
            out.append(m)
    return out


def wait_decoded(bus: can.BusABC, name: str, pred: Callable[[dict], bool], timeout_s: float) -> dict | None:
    """The first `name` frame whose decoded signals satisfy pred, or None after timeout_s."""
    fid = MSG[name].frame_id
    end = time.monotonic() + timeout_s
    while (left := end - time.monotonic()) > 0:
        m = bus.recv(timeout=min(left, 0.1))
        if m is not None and m.arbitration_id == fid:
            sig = DBC.decode_message(fid, m.data, decode_choices=False)
            if pred(sig):
                return sig
    return None


class CyclicPressure:
    """PressureCmd every 10 ms from a thread (E2E counter advancing), like a TCU."""

    def __init__(self, bus: can.BusABC, pressure_kPa: float, corrupt: bool = False) -> None:
        self.bus, self.p, self.corrupt = bus, pressure_kPa, corrupt
        self.sent = 0
        self._stop = threading.Event()
        self._t = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        nxt = time.monotonic()
        while not self._stop.is_set():
            self.bus.send(protected("PressureCmd", self.sent, self.corrupt, Pressure_kPa=self.p))
            self.sent += 1
            nxt += 0.01
            self._stop.wait(max(0.0, nxt - time.monotonic()))

    def __enter__(self) -> CyclicPressure:
        self._t.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._t.join(timeout=2)


@pytest.fixture(autouse=True)
def _quiet_python_can():
    logging.getLogger("can").setLevel(logging.ERROR)


def test_handshake_and_cyclic_frames(ecu):
    bus = connect(ecu.port)
    try:
        collect(bus, 0.2)
        frames = collect(bus, 2.0)
    finally:
        bus.shutdown()
    by_id: dict[int, list[can.Message]] = {}
    for m in frames:
        by_id.setdefault(m.arbitration_id, []).append(m)
    st = by_id.get(0x200, [])
    # 10 ms cycles: ~200 in 2 s; 100 ms: ~20; 1000 ms: 2. The lower bounds allow for a machine so
    # loaded that the ECU skips steps; the transport itself must lose nothing (counters below).
    n_st = len(st)
    assert 100 <= n_st <= 210, n_st
    assert abs(len(by_id.get(0x201, [])) - n_st) <= 2
    for slow in (0x210, 0x211):
        assert 10 <= len(by_id.get(slow, [])) <= 22
    for diag in (0x700, 0x701, 0x702):
        assert 1 <= len(by_id.get(diag, [])) <= 3
    # Every Status passes an independent E2E check and its counter runs 0..14 without gaps.
    for m in st:
        assert e2e.p01.e2e_p01_check(bytearray(m.data), data_id("Status")), m
    counters = [m.data[1] & 0x0F for m in st]
    assert all(b == (a + 1) % 15 for a, b in zip(counters, counters[1:])), counters
    # No command yet: the safe state.
    sig = DBC.decode_message(0x200, st[-1].data, decode_choices=False)
    assert sig["SafeState"] == 1 and sig["FaultCmdTimeout"] == 1
    sp = DBC.decode_message(0x201, by_id[0x201][-1].data, decode_choices=False)
    assert sp["PressureAct_kPa"] == 0 and sp["Force_N"] == 0  # open clutch (drag torque only)
    ts = [m.timestamp for m in st]
    assert abs(ts[-1] - time.time()) < 5.0, "wall-clock timestamps"
    assert 0.008 < (ts[-1] - ts[0]) / (len(ts) - 1) < 0.02


def test_valid_pressure_cmd_engages_then_timeout_restores_safe_state(ecu):
    bus = connect(ecu.port)
    try:
        with CyclicPressure(bus, 800.0):
            sig = wait_decoded(bus, "Status", lambda s: s["SafeState"] == 0 and s["ClutchState"] == 1, 3.0)
            assert sig is not None, "no slipping engagement under a valid PressureCmd"
            assert sig["FaultCmdTimeout"] == 0 and sig["FaultE2E"] == 0
            window = collect(bus, 0.3)
        # Torque over the bus against the paper's T = n mu W Rm (uniform wear, Rm = (Ro+Ri)/2)
        # from the same cycle's Status (Mu) and Speeds (Force_N), plus at most the open-clutch drag.
        n_faces, rm_m = 8, (0.064 + 0.085) / 2  # default.ini [clutch]
        checked = 0
        for a, b in zip(window, window[1:]):
            if a.arbitration_id == 0x200 and b.arbitration_id == 0x201:
                st = DBC.decode_message(0x200, a.data, decode_choices=False)
                sp = DBC.decode_message(0x201, b.data, decode_choices=False)
                if st["ClutchState"] != 1 or sp["Force_N"] < 1000:
                    continue
                t_paper = n_faces * st["Mu"] * sp["Force_N"] * rm_m
                assert abs(st["Torque_Nm"] - t_paper) < 0.1 * t_paper + 15.0, (st, sp, t_paper)
                checked += 1
        assert checked >= 5, "too few slipping cycles with clamp force"
        t_stop = time.monotonic()
        sig = wait_decoded(bus, "Status", lambda s: s["SafeState"] == 1, 2.0)
        assert sig is not None and sig["FaultCmdTimeout"] == 1
        assert time.monotonic() - t_stop < 0.5  # 5 missed cycles = 50 ms, plus transport
        rx = wait_decoded(bus, "DiagRx", lambda s: True, 2.5)
        assert rx is not None and rx["CrcErrors"] == 0 and rx["Timeouts"] >= 1
    finally:
        bus.shutdown()


def test_bad_crc_is_rejected_and_counted(ecu):
    bus = connect(ecu.port)
    try:
        with CyclicPressure(bus, 800.0, corrupt=True) as tx:
            sig = wait_decoded(bus, "Status", lambda s: s["FaultE2E"] == 1, 2.0)
            assert sig is not None and sig["SafeState"] == 1, "a corrupted command must not be applied"
            time.sleep(0.5)
        sent = tx.sent
        # DiagRx comes once a second: wait for one that has seen every corrupted frame.
        rx = wait_decoded(bus, "DiagRx", lambda s: s["CrcErrors"] >= sent, 3.0)
        assert rx is not None and rx["CrcErrors"] == sent, (rx, sent)
        st = wait_decoded(bus, "Status", lambda s: True, 1.0)
        assert st is not None and st["SafeState"] == 1
        sp = wait_decoded(bus, "Speeds", lambda s: True, 1.0)
        assert sp is not None and sp["PressureAct_kPa"] == 0 and sp["Force_N"] == 0, "never applied"
    finally:
        bus.shutdown()


def test_two_clients_share_the_bus(ecu):
    a, b = connect(ecu.port), connect(ecu.port)
    try:
        collect(b, 0.2)
        with CyclicPressure(a, 600.0):
            frames_b = collect(b, 1.0)
        cmds = [m for m in frames_b if m.arbitration_id == MSG["PressureCmd"].frame_id]
        # B sees A's commands (echoed by the endpoint) with their E2E intact ...
        assert len(cmds) >= 50
        assert all(e2e.p01.e2e_p01_check(bytearray(m.data), data_id("PressureCmd")) for m in cmds)
        # ... and the ECU's response to them.
        status = [DBC.decode_message(0x200, m.data, decode_choices=False) for m in frames_b if m.arbitration_id == 0x200]
        assert any(s["SafeState"] == 0 for s in status)
        diag = wait_decoded(a, "DiagBus", lambda s: True, 2.5)
        assert diag is not None and diag["NetClients"] == 2
    finally:
        a.shutdown()
        b.shutdown()


def test_garbage_and_mid_frame_disconnect_are_counted(ecu, raw_clients):
    watch = connect(ecu.port)
    try:
        base = wait_decoded(watch, "DiagBus", lambda s: True, 2.5)
        assert base is not None
        g = raw_clients(ecu.port)
        g.handshake()
        junk = [b"< send 100 9 1 2 3 4 5 6 7 8 9 >", b"< send 10Z 0 >", b"< send 100 1 xyz >",
                b"<" + b"B" * 500 + b">", b"utter junk ", b"< nonsense >"]
        for j in junk:
            g.send(j)
        time.sleep(0.1)
        cut = raw_clients(ecu.port)
        cut.handshake()
        cut.send(b"< send 100 8 1 2 3")
        time.sleep(0.1)
        cut.close()
        want = base["NetGarbage"] + len(junk) + 1
        diag = wait_decoded(watch, "DiagBus", lambda s: s["NetGarbage"] >= want, 3.5)
        assert diag is not None and diag["NetGarbage"] == want
        assert diag["NetClients"] == 2  # watch + g; the cut one is gone
        # the ECU kept its 10 ms cycle throughout
        st = [m for m in collect(watch, 0.5) if m.arbitration_id == 0x200]
        assert len(st) >= 35
    finally:
        watch.shutdown()
    assert "disconnected in the middle of an element" in ecu.log()


def test_client_that_never_reads(ecu, raw_clients):
    """A client that never reads fills its buffers and is dropped; the ECU never waits for it and
    every other client keeps receiving every Status frame."""
    lazy = raw_clients(ecu.port, rcvbuf=4096)
    lazy.handshake()
    good = connect(ecu.port)
    flood = connect(ecu.port)
    try:
        collect(good, 0.2)
        # Frames from `flood` are echoed to `lazy` too, which fills its buffers in a moment.
        filler = can.Message(arbitration_id=0x7FF, data=bytes(8), is_extended_id=False)
        t0 = time.monotonic()
        status = []
        flooded = 0
        while time.monotonic() - t0 < 7.0 and "not reading" not in ecu.log():
            if flooded < 20000:
                for _ in range(500):
                    flood.send(filler)
                flooded += 500
            status += [m for m in collect(good, 0.05) if m.arbitration_id == 0x200]
        assert "not reading" in ecu.log(), "the non-reading client was not dropped"
        status += [m for m in collect(good, 0.3) if m.arbitration_id == 0x200]
        counters = [m.data[1] & 0x0F for m in status]
        assert len(status) > 200
        assert all(b == (a + 1) % 15 for a, b in zip(counters, counters[1:])), "Status frames lost"
        assert lazy.read_until_eof(5.0)
        diag = wait_decoded(good, "DiagBus", lambda s: s["NetClients"] == 2, 2.5)
        assert diag is not None and diag["TxDropped"] > 0
    finally:
        good.shutdown()
        flood.shutdown()


def test_sigterm_exits_cleanly(ecu):
    bus = connect(ecu.port)
    try:
        collect(bus, 0.2)
    finally:
        bus.shutdown()
    assert ecu.stop() == 0
    log = ecu.log()
    assert "Traceback" not in log and "listening on 127.0.0.1:" in log
