"""can-utils interop on a real vcan0: cansend commands the ECU, candump -L output decodes with the DBC."""
from __future__ import annotations

import re
import time

import e2e.p01

from conftest import CHANNEL, DB, WAIT_S, PressureCycle, data_id, e2e_payload, run

CANDUMP_LINE = re.compile(r"^\((\d+\.\d+)\) (\S+) ([0-9A-F]{3}|[0-9A-F]{8})#([0-9A-F]*)$")


def test_cansend_valid_e2e_rig_command_is_obeyed(ecu, monitor):
    n_in_rpm, n_out_rpm = 1234.5, -321.0          # both on the 0.5 rpm grid of the DBC
    payload = e2e_payload("RigCmd", 0, RigMode=3, RigSpeedIn_rpm=n_in_rpm, RigSpeedOut_rpm=n_out_rpm)
    rig_id = DB.get_message_by_name("RigCmd").frame_id
    d0 = monitor.diag(time.time())
    t_send = time.time()
    r = run(["cansend", CHANNEL, f"{rig_id:03X}#{payload.hex().upper()}"], timeout_s=WAIT_S)
    assert r.returncode == 0, f"cansend failed: {r.stderr}"
    sp = monitor.wait_for("Speeds", lambda d: abs(d["SpeedIn_rpm"] - n_in_rpm) <= 0.5
                          and abs(d["SpeedOut_rpm"] - n_out_rpm) <= 0.5, WAIT_S, after=t_send,
                          what=f"SPEED_CONTROL speeds {n_in_rpm}/{n_out_rpm} rpm from the cansend frame")
    st = monitor.wait_for("Status", lambda _d: True, WAIT_S, after=sp.t).decode()
    assert abs(st["Slip_rpm"] - (n_in_rpm - n_out_rpm)) <= 1.0, st
    d1 = monitor.diag(sp.t + 0.01)
    assert (d1["CrcErrors"], d1["SeqErrors"], d1["Malformed"]) == (d0["CrcErrors"], d0["SeqErrors"], d0["Malformed"])

    # The same frame with one payload bit flipped (CRC now wrong) must not be obeyed.
    bad = bytearray(e2e_payload("RigCmd", 1, RigMode=3, RigSpeedIn_rpm=2000.0, RigSpeedOut_rpm=0.0))
    bad[0] ^= 0x01
    t_bad = time.time()
    r = run(["cansend", CHANNEL, f"{rig_id:03X}#{bad.hex().upper()}"], timeout_s=WAIT_S)
    assert r.returncode == 0, r.stderr
    d2 = monitor.diag(t_bad + 0.05)
    assert d2["CrcErrors"] == d1["CrcErrors"] + 1, (d1, d2)
    speeds = [f.decode()["SpeedIn_rpm"] for f in monitor.since(t_bad, "Speeds")]
    assert speeds and all(abs(s - n_in_rpm) <= 0.5 for s in speeds), "a wrong-CRC RigCmd changed the speed"


def test_candump_log_decodes_with_the_dbc(ecu, monitor, bus):
    cyc = PressureCycle(bus, 250.0)
    n_frames = 600
    r = run(["candump", "-L", "-n", str(n_frames), CHANNEL], timeout_s=WAIT_S + 10)
    cyc.stop()
    assert r.returncode == 0, f"candump failed: {r.stderr}"
    lines = r.stdout.splitlines()
    assert len(lines) == n_frames, f"{len(lines)} lines from candump -n {n_frames}"
    per_name: dict[str, list[dict]] = {}
    for line in lines:
        m = CANDUMP_LINE.match(line)
        assert m, f"not a candump -L line: {line!r}"
        assert m.group(2) == CHANNEL
        fid, data = int(m.group(3), 16), bytes.fromhex(m.group(4))
        msg = DB.get_message_by_frame_id(fid)        # KeyError for an ID outside the DBC
        assert len(data) == msg.length, f"{msg.name}: DLC {len(data)} in {line!r}"
        if msg.name in ("Status", "PressureCmd"):
            assert e2e.p01.e2e_p01_check(bytearray(data), data_id(msg.name)), f"bad E2E CRC: {line}"
        per_name.setdefault(msg.name, []).append(DB.decode_message(fid, data, decode_choices=False))
    counts = {k: len(v) for k, v in per_name.items()}
    assert {"Status", "Speeds", "PressureCmd", "Thermal"} <= set(counts), counts
    # Status and Speeds (10 ms) outnumber Thermal (100 ms) about ten to one.
    assert counts["Status"] >= 5 * counts["Thermal"], counts
    assert all(s["ClutchState"] in (0, 1, 2) and 0.0 <= s["Mu"] <= 0.51 for s in per_name["Status"])
    assert {round(p["Pressure_kPa"], 1) for p in per_name["PressureCmd"]} == {250.0}
    # The dump holds the bus as our own socket saw it: every dumped Status frame was captured.
    ours = {f.data for f in monitor.since(0.0, "Status")}
    dumped = [bytes.fromhex(CANDUMP_LINE.match(ln).group(4)) for ln in lines
              if CANDUMP_LINE.match(ln).group(3) == f"{DB.get_message_by_name('Status').frame_id:03X}"]
    assert set(dumped) <= ours, "candump shows Status frames our socket never received"
