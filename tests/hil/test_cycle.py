"""The ECU's transmit schedule on a real vcan0: DBC cycle times, Status E2E, start-up safe state."""
from __future__ import annotations

import time

import e2e.p01

from conftest import DB, IN_VM, SLACK_S, WAIT_S, data_id

#: Relative tolerance on a mean period measured over the window (TCG guest: noisy clock).
PERIOD_TOL = 0.25 if IN_VM else 0.03
WINDOW_S = 4.0


def test_status_frames_at_dbc_periods_with_valid_e2e(ecu, monitor):
    time.sleep(1.2)                      # one full 1000 ms diag cycle after start
    t0 = time.time()
    time.sleep(WINDOW_S)
    t1 = time.time()
    assert ecu.alive()
    report = []
    for msg in DB.messages:
        if "ECU" not in msg.senders:
            continue
        period_s = msg.cycle_time / 1000.0
        ts = [f.t for f in monitor.since(t0, msg.name) if f.t <= t1]
        expected = WINDOW_S / period_s
        # Count: within the tolerance of the nominal number (+-1 for the window edges).
        assert abs(len(ts) - expected) <= expected * PERIOD_TOL + 1, \
            f"{msg.name}: {len(ts)} frames in {WINDOW_S} s, DBC cycle {msg.cycle_time} ms -> {expected:.0f}"
        if len(ts) >= 3:
            mean_s = (ts[-1] - ts[0]) / (len(ts) - 1)
            gap_s = max(b - a for a, b in zip(ts, ts[1:]))
            report.append(f"{msg.name} {len(ts)} mean {mean_s*1e3:.2f} ms max gap {gap_s*1e3:.1f} ms")
            assert abs(mean_s - period_s) <= period_s * PERIOD_TOL, \
                f"{msg.name}: mean period {mean_s*1e3:.2f} ms vs DBC {msg.cycle_time} ms (tol {PERIOD_TOL:.0%})"
            # No stall: the longest gap stays within one period plus twice the stated slack.
            assert gap_s <= period_s + 2 * SLACK_S, f"{msg.name}: gap of {gap_s*1e3:.1f} ms"
    print("; ".join(report))

    status = [f for f in monitor.since(t0, "Status") if f.t <= t1]
    bad_crc = [f.data.hex() for f in status if not e2e.p01.e2e_p01_check(bytearray(f.data), data_id("Status"))]
    assert not bad_crc, f"{len(bad_crc)} of {len(status)} Status frames fail the E2E P01 CRC: {bad_crc[:3]}"
    counters = [f.data[1] & 0x0F for f in status]
    assert max(counters) <= 14, f"Status counter outside 0..14: {sorted(set(counters))}"
    steps = [(b - a) % 15 for a, b in zip(counters, counters[1:])]
    assert steps.count(0) == 0, "Status alive counter repeated"
    assert steps.count(1) >= 0.99 * len(steps), f"Status counter jumped: steps {sorted(set(steps))}"


def test_starts_in_safe_state_without_commands(ecu, monitor):
    first = monitor.wait_for("Status", lambda _d: True, WAIT_S, after=ecu.t_started - 1.0).decode()
    assert first["SafeState"] == 1 and first["FaultCmdTimeout"] == 1, first
    time.sleep(0.5)
    st = monitor.last("Status").decode()
    sp = monitor.last("Speeds").decode()
    assert st["SafeState"] == 1 and st["FaultCmdTimeout"] == 1, st
    assert sp["PressureAct_kPa"] == 0 and sp["Force_N"] == 0, sp
    # Start-up safe state is not a timeout (supervisor contract).
    assert monitor.diag(time.time())["Timeouts"] == 0
