"""Bus robustness of the ECU on a real vcan0: a cangen flood of unrelated IDs, vcan0 down and up."""
from __future__ import annotations

import subprocess
import time

from conftest import CHANNEL, IN_VM, SLACK_S, WAIT_S, PressureCycle, pressure_frames, reach_normal, run

P_kPa = 300.0
#: Share of the nominal 10 ms Status frames that must arrive while the flood runs
#: (the emulated guest shares 2 vCPUs between cangen, the ECU and this test).
STATUS_SHARE = 0.6 if IN_VM else 0.95
FLOOD_S = 3.0


def _status_window(monitor, t0: float, t1: float):
    frames = [f for f in monitor.since(t0, "Status") if f.t <= t1]
    return frames, [f.decode() for f in frames]


def test_cangen_flood_of_unrelated_ids(ecu, monitor, bus):
    cyc = PressureCycle(bus, P_kPa)
    reach_normal(monitor, P_kPa, ecu.t_started)
    d0 = monitor.diag(time.time())
    # Full rate (-g 0), ENOBUFS ignored (-i), random 29-bit IDs (never a command ID).
    floods = [subprocess.Popen(["cangen", CHANNEL, "-g", "0", "-i", "-e", "-I", "r", "-L", "8", "-D", "r"],
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)]
    t0 = time.time()
    try:
        time.sleep(FLOOD_S)
        alive = [p.poll() is None for p in floods]
    finally:
        for p in floods:
            p.terminate()
        for p in floods:
            try:
                p.wait(10)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(5)
    t1 = time.time()
    assert all(alive), f"cangen stopped early: {[p.stderr.read().decode() for p in floods]}"
    assert ecu.alive(), f"wetclutch-ecu died under the flood: {ecu.stderr()[-2000:]}"

    frames, status = _status_window(monitor, t0 + 0.1, t1 - 0.05)
    window = (t1 - 0.05) - (t0 + 0.1)
    expected = window / 0.010
    d1 = monitor.diag(t1 + 0.05)
    n_safe = sum(s["SafeState"] for s in status)
    gaps = [b.t - a.t for a, b in zip(frames, frames[1:])]
    diag = {k: (d0[k], d1[k]) for k in d0 if d0[k] != d1[k]}
    print(f"flood {window:.2f} s: {len(frames)} Status frames of {expected:.0f}, max gap {max(gaps)*1e3:.0f} ms, "
          f"{n_safe} in the safe state; diag changes {diag}")
    assert len(frames) >= STATUS_SHARE * expected, \
        f"status cycle broke under the flood: {len(frames)} Status frames in {window:.2f} s (>= {STATUS_SHARE:.0%} of {expected:.0f})"
    assert max(gaps) <= 0.010 + 2 * SLACK_S, f"Status gap of {max(gaps)*1e3:.0f} ms under the flood"
    counters = [f.data[1] & 0x0F for f in frames]
    assert all((b - a) % 15 == 1 for a, b in zip(counters, counters[1:])), "Status counter skipped or repeated"
    # Commands must still get through. Natively: not one is lost. In the emulated guest a stall
    # of the ECU process > 50 ms reads as a command timeout whatever the ECU does, so there at
    # most 10 % of the window may be spent in the safe state (a few stall-induced timeouts).
    if IN_VM:
        assert n_safe <= 0.1 * len(status), \
            f"commands did not get through the flood: {n_safe} of {len(status)} Status frames in the safe state, diag {diag}"
    else:
        assert n_safe == 0 and d1["Timeouts"] == d0["Timeouts"], \
            f"commands were lost in the flood: {n_safe} Status frames in the safe state, diag {diag}"
    assert d1["Malformed"] - d0["Malformed"] >= 100, \
        f"the ECU did not see the flood (Malformed {d0['Malformed']} -> {d1['Malformed']})"
    assert d1["CrcErrors"] == d0["CrcErrors"] and d1["SeqErrors"] == d0["SeqErrors"]
    assert d1["Uptime_s"] >= d0["Uptime_s"] + int(FLOOD_S) - 1, "the ECU stopped stepping"
    reach_normal(monitor, P_kPa, t1)   # still obeying the command after the flood
    cyc.stop()


def test_vcan_down_and_up_while_running(ecu, monitor, bus):
    cyc = PressureCycle(bus, P_kPa)
    reach_normal(monitor, P_kPa, ecu.t_started)
    d0 = monitor.diag(time.time())
    pid = ecu.proc.pid
    frames = pressure_frames(P_kPa)
    cyc.stop()
    r = run(["ip", "link", "set", CHANNEL, "down"], timeout_s=WAIT_S)
    assert r.returncode == 0, r.stderr
    t_down = time.time()
    time.sleep(0.8)
    t_up = time.time()          # before `ip link set up`: frames may follow it at once
    r = run(["ip", "link", "set", CHANNEL, "up"], timeout_s=WAIT_S)
    assert r.returncode == 0, r.stderr
    during = [f.t - t_down for f in monitor.since(t_down + 0.05, "Status") if f.t < t_up]
    assert not during, f"Status frames while vcan0 was down (at +{during} s)"
    assert ecu.alive() and ecu.proc.pid == pid, f"wetclutch-ecu exited while vcan0 was down: {ecu.stderr()[-2000:]}"
    cyc = PressureCycle(bus, P_kPa, frames=frames)
    # The backend checks the link every 100 ms and retries every 200 ms: 1 s plus slack is generous.
    first = monitor.wait_for("Status", lambda _d: True, 1.0 + 2 * SLACK_S + (5.0 if IN_VM else 0.0), after=t_up,
                             what="any content after vcan0 came back up")
    print(f"Status back {(first.t - t_up)*1e3:.0f} ms after vcan0 up")
    reach_normal(monitor, P_kPa, t_up)
    d1 = monitor.diag(time.time())
    cyc.stop()
    assert ecu.alive() and ecu.proc.pid == pid, "the ECU was restarted"
    assert d1["BusRecoveries"] >= d0["BusRecoveries"] + 1, f"no bus recovery counted: {d0} -> {d1}"
    # At least the one while down (more only if the emulated guest stalled > 50 ms on its own).
    assert d1["Timeouts"] >= d0["Timeouts"] + 1, f"no command timeout while down: {d0} -> {d1}"
    assert d1["Uptime_s"] >= d0["Uptime_s"] + 1, "uptime did not run on (restart?)"
    assert "lost" in ecu.stderr().lower() or "down" in ecu.stderr().lower(), \
        f"the ECU logged no interface loss: {ecu.stderr()[-1000:]}"
