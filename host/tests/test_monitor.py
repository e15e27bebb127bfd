"""The monitor's table without a terminal (rich Console(record=True)): measured periods against
the DBC cycle times, E2E states, fault bits by name."""
import time

import can
import pytest

from wetclutch import dbc as wdbc
from wetclutch import monitor
from wetclutch.protection import protect


def frame(db, name, counter=0, bad_crc=False, **signals):
    m = db.get_message_by_name(name)
    data = bytearray(m.encode({s.name: 0 for s in m.signals} | signals, scaling=True))
    did = wdbc.e2e_data_id(m)
    if did is not None:
        data = bytearray(protect(bytes(data), did, counter))
        if bad_crc:
            data[0] ^= 0xFF
    return can.Message(arbitration_id=m.frame_id, data=bytes(data), is_extended_id=False)


def cells(text, name):
    row = next(ln for ln in text.splitlines() if ln.startswith(f"│{name} "))
    return [c.strip() for c in row.split("│")[1:-1]]


def test_periods_e2e_and_faults(link):
    lk, ecu, db = link
    view = monitor.Monitor(lk)
    monitor.render_text(view)                 # rich imported before the clock matters
    t_next = time.monotonic()
    for i in range(30):                       # Status every 10 ms (its cycle), Speeds every 20
        ecu.send(frame(db, "Status", i % 15, FaultTempWarn=1, ClutchState=1))
        if i % 2 == 0:
            ecu.send(frame(db, "Speeds", SpeedIn_rpm=1500.0))
        t_next += 0.010
        time.sleep(max(0.0, t_next - time.monotonic()))
    ecu.send(frame(db, "Status", 2, bad_crc=True))       # rejected: WRONGCRC, CrcErrors 1
    deadline = time.monotonic() + 2.0
    while lk.e2e_stats()["Status"].crc_errors == 0 and time.monotonic() < deadline:
        time.sleep(0.01)
    text = monitor.render_text(view)
    status = cells(text, "Status")
    assert 0 <= float(status[5]) < 50         # age of the last frame, ms
    assert status[:3] == ["Status", "0x200", "10"]
    assert float(status[3]) == pytest.approx(10.0, abs=3.0)   # measured, not the DBC value
    assert status[4] == "31" and status[6] == "ok", text
    assert status[7].startswith("WRONGCRC (CrcErrors 1, SeqErrors 0, Malformed 0")
    speeds = cells(text, "Speeds")
    assert float(speeds[3]) == pytest.approx(20.0, abs=5.0) and speeds[6] == "OFF"
    assert "SpeedIn_rpm=1500 rpm" in speeds[8]
    assert "faults: FaultTempWarn (hot spot above warning)" in text
    assert "ClutchState=SLIPPING (1)" in text
    # a second later without frames: stale
    later = monitor.render_text(view, now_s=time.monotonic() + 1.0)
    assert cells(later, "Status")[6] == "STALE"
    view.close()


def test_event_messages_and_an_empty_bus(link):
    lk, ecu, db = link
    view = monitor.Monitor(lk)
    assert "(no frames of the DBC yet)" in monitor.render_text(view)
    ecu.send(frame(db, "RigCmd", 0, RigMode=1))
    deadline = time.monotonic() + 2.0
    while lk.frames_received == 0 and time.monotonic() < deadline:
        time.sleep(0.01)
    rig = cells(monitor.render_text(view), "RigCmd")
    assert rig[2] == "event" and rig[6] == "event"
    view.close()
