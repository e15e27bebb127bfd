"""E2E receive protection and command supervision of the ECU on a real vcan0.

Bad frames are interleaved into the kernel (BCM) command cycle itself, so their position in the
stream is deterministic regardless of Python's timing in the emulated guest; the bus capture
counts exactly which bad frames went out, and DiagRx must count the same numbers.
"""
from __future__ import annotations

import time

import can
import e2e.p01

from conftest import (CHANNEL, CMD_PERIOD_S, DB, SLACK_S, WAIT_S, PressureCycle, cmd_frame, data_id,
                      pressure_frames, reach_normal)

P_GOOD_kPa = 500.0
P_BAD_kPa = 2500.0        # in the DBC range: only the E2E/DLC checks can reject it
PRESSURE_ID = DB.get_message_by_name("PressureCmd").frame_id


def _bad_crc(counter: int) -> can.Message:
    m = cmd_frame("PressureCmd", counter, Pressure_kPa=P_BAD_kPa)
    data = bytearray(m.data)
    data[0] ^= 0x5A
    m.data = data
    return m


def _short(counter: int) -> can.Message:
    m = cmd_frame("PressureCmd", counter, Pressure_kPa=P_BAD_kPa)
    m.data = bytearray(m.data[:7])
    m.dlc = 7
    return m


def _classify(data: bytes) -> str:
    if len(data) != 8:
        return "dlc"
    if not e2e.p01.e2e_p01_check(bytearray(data), data_id("PressureCmd")):
        return "crc"
    p = DB.decode_message(PRESSURE_ID, data)["Pressure_kPa"]
    return "repeat" if abs(p - P_BAD_kPa) < 0.5 else "valid"


def _bad_sequence(clean: list[can.Message]) -> list[can.Message]:
    """15 valid frames in counter order plus: a 7-byte frame after counter 3, a repeat of
    counter 7 (valid CRC, other content) after 7, a wrong-CRC frame carrying the next counter
    (11) after 10. Sent at 15/18 of the cycle, so valid frames still come every ~10 ms."""
    seq: list[can.Message] = []
    for i, m in enumerate(clean):
        seq.append(m)
        if i == 3:
            seq.append(_short(4))
        if i == 7:
            seq.append(cmd_frame("PressureCmd", 7, Pressure_kPa=P_BAD_kPa))
        if i == 10:
            seq.append(_bad_crc(11))
    return seq


def test_wrong_crc_repeated_counter_wrong_dlc_ignored_and_counted(ecu, monitor, bus):
    bad_bus = can.Bus(interface="socketcan", channel=CHANNEL)   # its own BCM socket
    try:
        for attempt in range(3):
            cyc = PressureCycle(bus, P_GOOD_kPa)
            reach_normal(monitor, P_GOOD_kPa, time.time() - 0.5)
            d0_frame = monitor.wait_for("DiagRx", lambda _d: True, WAIT_S, after=time.time())
            d0 = monitor.diag(d0_frame.t - 0.5)
            status_before = monitor.last("Status").decode()
            seq = _bad_sequence(cyc.frames(P_GOOD_kPa))
            clean = pressure_frames(P_GOOD_kPa)
            t_bad = time.time()
            cyc.stop()
            task = bad_bus.send_periodic(seq, CMD_PERIOD_S * 15 / len(seq))
            time.sleep(2.5)
            task.stop()
            cyc = PressureCycle(bus, P_GOOD_kPa, frames=clean)   # clean again (counter restarts: a jump)
            t_clean = time.time()
            d1_frame = monitor.wait_for("DiagRx", lambda _d: True, WAIT_S, after=t_clean + 0.1)
            d1 = monitor.diag(d1_frame.t - 0.5)
            cyc.stop()
            delta = {k: d1[k] - d0[k] for k in ("CrcErrors", "SeqErrors", "Malformed", "Timeouts")}
            if delta["Timeouts"] == 0:
                break
            # A command timeout (the emulated guest stalled > 50 ms) resynchronises the counter,
            # after which a repeat is legitimately accepted: the precondition failed, run again.
            print(f"attempt {attempt}: {delta['Timeouts']} command timeouts during the run; retrying")
            monitor.wait_for("Status", lambda d: d["SafeState"] == 1, WAIT_S, after=time.time())
            time.sleep(1.1)                            # let the latched FaultE2E expire
        else:
            raise AssertionError(f"the valid command cycle timed out in 3 attempts: {delta}")
    finally:
        bad_bus.shutdown()
    assert status_before["FaultE2E"] == 0, f"FaultE2E set before any bad frame: {status_before}"

    sent = [_classify(f.data) for f in monitor.since(t_bad, "PressureCmd") if f.t <= t_clean]
    n = {k: sent.count(k) for k in ("crc", "repeat", "dlc", "valid")}
    # What the ECU must have counted between the two DiagRx snapshots: the receive checks
    # (firmware_sim/README.md, 3/4/6) walked over every PressureCmd on the bus in between. Beyond
    # the injected frames this includes a switch of sender whose first counter equals the last
    # accepted one (the BCM task stopped on counter 0 and the next starts at 0): a real repeat.
    window = monitor.since(d0_frame.t - 1.0, "PressureCmd")
    before = [f for f in window if f.t < d0_frame.t]
    last = before[-1].data[1] & 0x0F if before else None
    expect = {"CrcErrors": 0, "SeqErrors": 0, "Malformed": 0}
    for f in window:
        if not d0_frame.t <= f.t < d1_frame.t:
            continue
        if len(f.data) != 8:
            expect["Malformed"] += 1
        elif not e2e.p01.e2e_p01_check(bytearray(f.data), data_id("PressureCmd")):
            expect["CrcErrors"] += 1
        elif (f.data[1] & 0x0F) == last:
            expect["SeqErrors"] += 1
        else:
            last = f.data[1] & 0x0F
    print(f"bad frames on the bus {n}; expected counts {expect}; DiagRx deltas {delta}")
    assert n["crc"] >= 5 and n["repeat"] >= 5 and n["dlc"] >= 5, f"bad frames on the bus: {n}"
    # (n counts the injected kinds by content; expect is what reached the ECU, the only exact one)
    assert min(expect.values()) >= 5 and expect["SeqErrors"] <= n["repeat"] + 2, (expect, n)
    assert delta["CrcErrors"] == expect["CrcErrors"], f"wrong-CRC frames sent {n['crc']}, counted {delta}"
    assert delta["SeqErrors"] == expect["SeqErrors"], \
        f"repeated-counter frames on the bus {expect['SeqErrors']} ({n['repeat']} injected), counted {delta}"
    assert delta["Malformed"] == expect["Malformed"], f"7-byte frames sent {n['dlc']}, counted {delta}"

    # Ignored: none of the 2500 kPa frames reached the actuator, normal operation held.
    applied = [f.decode()["PressureAct_kPa"] for f in monitor.since(t_bad, "Speeds") if f.t <= t_clean]
    assert applied and max(applied) <= P_GOOD_kPa * 1.02 + 1.0, \
        f"a rejected 2500 kPa command was applied: max PressureAct {max(applied):.1f} kPa"
    status = [f.decode() for f in monitor.since(t_bad + 0.05, "Status") if f.t <= t_clean]
    assert all(s["SafeState"] == 0 for s in status), "safe state entered although valid frames kept coming"
    assert any(s["FaultE2E"] == 1 for s in status), "FaultE2E never set while bad frames arrived"


def test_counter_jump_accepted_and_lost_frames_counted(ecu, monitor, bus):
    cyc = PressureCycle(bus, P_GOOD_kPa)
    reach_normal(monitor, P_GOOD_kPa, ecu.t_started)
    d0_frame = monitor.wait_for("DiagRt", lambda _d: True, WAIT_S, after=time.time())
    d0 = monitor.diag(d0_frame.t - 0.5)
    t_jump = time.time()
    p2_kPa = 700.0
    cyc.task.modify_data(cyc.frames(p2_kPa, shift=4))      # counters jump by 5 once, then run on
    reach_normal(monitor, p2_kPa, t_jump)                   # the jumped frames were accepted
    d1_frame = monitor.wait_for("DiagRt", lambda _d: True, WAIT_S, after=time.time() + 0.05)
    d1 = monitor.diag(d1_frame.t - 0.5)
    cyc.stop()
    cmds = [f for f in monitor.since(d0_frame.t, "PressureCmd") if f.t <= d1_frame.t - 0.02]
    counters = [f.data[1] & 0x0F for f in cmds]
    expected_lost = sum(((b - a) % 15) - 1 for a, b in zip(counters, counters[1:]) if (b - a) % 15 > 1)
    assert expected_lost >= 4, f"counter stream on the bus shows no jump: {counters}"
    assert d1["LostFrames"] - d0["LostFrames"] == expected_lost, \
        f"LostFrames {d0['LostFrames']} -> {d1['LostFrames']}, bus shows {expected_lost} skipped counters"
    assert d1["SeqErrors"] == d0["SeqErrors"] and d1["CrcErrors"] == d0["CrcErrors"]


def test_commands_stop_safe_state_in_50ms_and_recovery_after_3_valid(ecu, monitor, bus):
    step_s = 0.001
    cyc = PressureCycle(bus, P_GOOD_kPa)
    reach_normal(monitor, P_GOOD_kPa, ecu.t_started)
    t0_diag = monitor.diag(time.time())
    t_stop = cyc.stop()
    time.sleep(0.2)
    last_cmd = [f for f in monitor.since(t_stop - 1.0, "PressureCmd")]
    assert last_cmd, "no PressureCmd seen on the bus before stopping"
    t_last = last_cmd[-1].t
    safe = monitor.wait_for("Status", lambda d: d["SafeState"] == 1, WAIT_S, after=t_last,
                            what="SafeState=1 after the commands stopped")
    dt = safe.t - t_last
    upper = 0.050 + step_s + 0.010 + SLACK_S   # 5 cycles + one step + next Status slot + slack
    print(f"safe state seen {dt*1e3:.1f} ms after the last command (bound {upper*1e3:.0f} ms)")
    assert 0.045 <= dt <= upper, f"safe state {dt*1e3:.1f} ms after the last command, expected 50 ms..{upper*1e3:.0f} ms"
    d = safe.decode()
    assert d["FaultCmdTimeout"] == 1, d
    before = [f.decode() for f in monitor.since(t_last + 0.002, "Status") if f.t < t_last + 0.040]
    assert all(s["SafeState"] == 0 for s in before), "safe state entered before 4 cycles had passed"
    monitor.wait_for("Speeds", lambda s: s["PressureAct_kPa"] <= 0.5, WAIT_S, after=safe.t,
                     what="PressureAct 0 in the safe state")

    # Recovery: two valid frames are not enough, the third restores normal operation.
    first3 = [cmd_frame("PressureCmd", c, Pressure_kPa=P_GOOD_kPa) for c in range(3)]
    rest = pressure_frames(P_GOOD_kPa, first_counter=3)
    for attempt in range(3):
        t_a = time.time()
        bus.send(first3[0])
        time.sleep(CMD_PERIOD_S)
        bus.send(first3[1])
        time.sleep(0.02)
        bus.send(first3[2])
        cyc = PressureCycle(bus, P_GOOD_kPa, frames=rest)       # counter 3 onwards, 10 ms cycle
        time.sleep(0.3)
        cmds = monitor.since(t_a, "PressureCmd")[:4]
        gaps = [b.t - a.t for a, b in zip(cmds, cmds[1:])]
        if len(cmds) == 4 and max(gaps) < 0.045:
            break
        # Python stalled (emulated guest): the run of 3 was legitimately restarted; try again.
        print(f"attempt {attempt}: command gaps {[round(g * 1e3) for g in gaps]} ms; retrying")
        cyc.stop()
        monitor.wait_for("Status", lambda d: d["SafeState"] == 1, WAIT_S, after=time.time())
        time.sleep(0.2)
    else:
        raise AssertionError(f"could not send 3 frames within 45 ms of each other: gaps {gaps}")
    t2 = cmds[1].t
    t3 = cmds[2].t
    after2 = [f.decode() for f in monitor.since(t2 + 0.003, "Status") if f.t < t3]
    assert after2, f"no Status frame between the 2nd and 3rd valid frame ({(t3 - t2)*1e3:.1f} ms apart)"
    assert all(d["SafeState"] == 1 for d in after2), "normal operation after only 2 valid frames"
    ok = monitor.wait_for("Status", lambda d: d["SafeState"] == 0 and d["FaultCmdTimeout"] == 0,
                          WAIT_S, after=t2 + 0.001, what="SafeState=0 after the 3rd valid frame")
    assert ok.t >= t3, f"normal operation {(t3 - ok.t)*1e3:.1f} ms before the 3rd valid frame"
    assert ok.t - t3 <= step_s + 0.010 + SLACK_S, f"recovered {(ok.t - t3)*1e3:.1f} ms after the 3rd frame"
    reach_normal(monitor, P_GOOD_kPa, ok.t)
    d_end = monitor.diag(time.time())
    cyc.stop()
    # One timeout per stop (more only if the emulated guest stalled for > 50 ms on its own).
    assert d_end["Timeouts"] - t0_diag["Timeouts"] >= attempt + 1, (t0_diag, d_end)
    print(f"recovery after attempt {attempt}; timeouts {t0_diag['Timeouts']} -> {d_end['Timeouts']}")
    assert d_end["CrcErrors"] == t0_diag["CrcErrors"] and d_end["Malformed"] == t0_diag["Malformed"]
