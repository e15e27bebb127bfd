"""XCP on CAN over a real SocketCAN vcan0: the real pyxcp master (wetclutch.xcp) against the ECU,
with candump recording the XCP traffic. The same checks as the socketcand tier: GET_ID is the A2L's
name, a 1 s DAQ at the model step (>= 990 samples, strictly increasing timestamps) equals the
offline ECU on the recorded inputs, a mu0 write while slipping scales the next Status torque by the
model's ratio, an out-of-range write is refused and changes nothing."""
from __future__ import annotations

import csv
import re
import struct
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import CHANNEL, DEFAULT_INI, ECU_BIN, ROOT, SLACK_S, WAIT_S, PressureCycle, reach_normal

sys.path.insert(0, str(ROOT / "host" / "src"))
from wetclutch import xcp  # noqa: E402

A2L = ROOT / "build" / "gen" / "wetclutch.a2l"
DT_S = 0.001
CANDUMP_LINE = re.compile(r"^\((\d+\.\d+)\) (\S+) ([0-9A-F]{3})#([0-9A-F]*)$")


def slip_ini(tmp_path: Path) -> Path:
    """default.ini with a linear-temperature clutch on a speed-controlled rig (200 rpm slip) and a
    strong oil cooling (the pack temperature settles within ~0.1 s)."""
    repl = {"model": "linear_temp", "type": "speed_controlled", "speed_in_rpm": "200", "h_W_m2K": "100000"}
    out = []
    for line in DEFAULT_INI.read_text().splitlines():
        m = re.match(r"(\w+) = ", line)
        if m and m.group(1) in repl:
            line = f"{m.group(1)} = {repl.pop(m.group(1))}"
        out.append(line)
    assert not repl, repl
    p = tmp_path / "slip.ini"
    p.write_text("\n".join(out) + "\n")
    return p


def offline_trace(tmp_path: Path, ini: Path, changes: list[tuple[int, float]], n_steps: int) -> dict[int, dict]:
    prof = tmp_path / "applied.csv"
    prof.write_text("t_s,pressure_kPa\n" + "".join(f"{(k - 1) * DT_S!r},{p!r}\n" for k, p in changes))
    trace = tmp_path / "trace.csv"
    r = subprocess.run([str(ECU_BIN), "--offline", str(prof), "--out", str(trace), "--config", str(ini),
                        "--duration", repr(n_steps * DT_S)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    with open(trace) as fh:
        return {round(float(row["t_s"]) / DT_S): row for row in csv.DictReader(fh)}


def test_xcp_session_daq_and_calibration_over_vcan0_with_candump(ecu_factory, monitor, bus, tmp_path):
    a2l = xcp.read_a2l(A2L)
    ini = slip_ini(tmp_path)
    e = ecu_factory(ini)
    monitor.wait_for("Status", lambda _d: True, WAIT_S, after=e.t_started - 1.0, what="any content")
    dump = subprocess.Popen(["candump", "-L", f"{CHANNEL},{a2l.can_id_master:03X}:7FF,{a2l.can_id_slave:03X}:7FF"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    names = ["steps[0]", "pressure_cmd_kPa", "torque_Nm", "temp_max_C"]
    try:
        with xcp.XcpClient(a2l, "socketcan", CHANNEL, timeout_s=2.0 + 10 * SLACK_S) as c:
            assert c.identifier(1) == a2l.name == A2L.stem
            # 1 s DAQ at the model step; the first PressureCmd comes 0.15 s into it
            rec = xcp.DaqRecording(c, [a2l.measurement(n) for n in names], "step")
            rec.start()
            time.sleep(0.15)
            cyc = PressureCycle(bus, 400.0)
            time.sleep(0.85)
            rec.stop()
            samples = rec.samples()
            reach_normal(monitor, 400.0, after=cyc.t_started)
            time.sleep(0.5 + SLACK_S)
            mu0 = a2l.characteristics["friction.mu0"]
            with pytest.raises(xcp.WetclutchError, match="ERR_OUT_OF_RANGE"):
                c.write_raw(mu0.address, struct.pack("<f", 2.0))
            assert c.get("friction.mu0") == pytest.approx(0.12)
            t_send = time.time()
            mu_new = c.set("friction.mu0", 0.15)
            t_done = time.time()
            time.sleep(0.3 + SLACK_S)
            cyc.stop()
    finally:
        dump.terminate()
        out, _ = dump.communicate(timeout=10)
    # candump shows the session: CONNECT and its answer, the refused and the accepted DOWNLOAD, DTOs
    lines = [CANDUMP_LINE.match(ln) for ln in out.splitlines()]
    assert all(lines), out[:2000]
    frames = [(int(m.group(3), 16), bytes.fromhex(m.group(4))) for m in lines]
    cmds = [d for fid, d in frames if fid == a2l.can_id_master]
    res = [d for fid, d in frames if fid == a2l.can_id_slave]
    assert bytes([0xFF, 0x00]) in cmds and any(d[:3] == bytes([0xFF, 0x05, 0x80]) for d in res)
    assert bytes([0xF0, 4]) + struct.pack("<f", 2.0) in cmds and bytes([0xFE, 0x22]) in res
    assert bytes([0xF0, 4]) + struct.pack("<f", 0.15) in cmds
    assert sum(1 for d in res if len(d) == 5 and d[0] == 0) >= 990, "DTOs of ODT 0 (the timestamp) in the dump"

    # DAQ: >= 990 samples, strictly increasing timestamps = model time, equal to the offline ECU
    assert len(samples) >= 990, len(samples)
    ts = [s.t_s for s in samples]
    assert all(b > a for a, b in zip(ts, ts[1:]))
    steps = [int(s.values[0]) for s in samples]
    assert all(abs((t - ts[0]) - (k - steps[0]) * DT_S) < 1.5e-6 for t, k in zip(ts, steps))
    cmd = {k: s.values[1] for k, s in zip(steps, samples)}
    changes, last = [(1, 0.0)], 0.0
    for a, b in zip(steps, steps[1:]):
        if cmd[b] != last:
            assert b == a + 1, f"the command changed inside a gap of the record (steps {a}..{b})"
            changes.append((b, cmd[b]))
            last = cmd[b]
    assert cmd[steps[0]] == 0.0 and any(p > 0 for _, p in changes)
    trace = offline_trace(tmp_path, ini, changes, steps[-1])
    for k, s in zip(steps, samples):
        for v, col, dec in ((s.values[2], "torque_Nm", 4), (s.values[3], "temp_max_C", 5)):
            assert abs(v - float(trace[k][col])) <= 0.5 * 10 ** -dec + abs(v) * 2 ** -23, (k, col, v, trace[k][col])

    # The next Status after the write: torque x mu0'/mu0 (linear_temp, equal temperatures), within
    # the 0.05 N m rounding of both frames; the frames around the write are told apart by the
    # kernel's receive times with the tier's scheduling slack.
    st = [(f.t, f.decode()) for f in monitor.since(t_send - 1.0, "Status")]
    old = [d for t, d in st if t < t_send][-1]
    new = [d for t, d in st if t > t_done + 0.015 + SLACK_S][0]
    ratio = float(mu_new) / 0.12
    tol = (ratio + 1.0) * 0.025 / old["Torque_Nm"] + 2e-4
    assert old["ClutchState"] == new["ClutchState"] == 1 and new["SafeState"] == 0, (old, new)
    assert abs(new["Torque_Nm"] / old["Torque_Nm"] - ratio) < tol, (old, new, ratio)
