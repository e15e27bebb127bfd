#!/usr/bin/env python3
"""Manual check of wetclutch-ecu on a real SocketCAN vcan0 (run it where vcan0 exists, e.g. in the
HIL guest: tests/hil/vm/run.sh -q -r $PWD/build/ecu/vm -- $PWD/.venv/bin/python
tests/ecu/vcan_manual.py $PWD/build/ecu/vm ; the results directory must not be under /tmp).

Starts the ECU on socketcan:vcan0, then with a raw CAN socket (stdlib only, plus autosar-e2e for
the CRC, so it starts fast under emulation):
  1. Status arrives about every 10 ms, E2E-valid, SafeState=1 before any command;
  2. PressureCmd 800 kPa every 10 ms -> SafeState=0 and torque > 50 N m;
  3. a bad CRC, a wrong DLC and an unknown ID are counted in DiagRx (CrcErrors, Malformed);
  4. `ip link set vcan0 down` / `up` and `ip link del` / re-add are logged and survived: Status
     frames come back; the summary after SIGTERM counts the recovery.
Prints PASS/FAIL lines; exit status 0 only if every check passed. ARG: a directory for logs."""
import os
import signal
import socket
import struct
import subprocess
import sys
import time

from e2e import p01

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
ECU = os.environ.get("WETCLUTCH_ECU", os.path.join(ROOT, "build", "ecu", "wetclutch-ecu"))
CONFIG = os.path.join(ROOT, "firmware_sim", "config", "default.ini")
FMT = "=IB3x8s"
failures = []


def check(ok, what):
    print(("PASS " if ok else "FAIL ") + what, flush=True)
    if not ok:
        failures.append(what)


def open_sock():
    s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
    # only the ECU's frames (0x200-0x21F, 0x700-0x70F): a flood elsewhere must not slow this script
    flt = b"".join(struct.pack("=II", i, 0x7F0 | socket.CAN_EFF_FLAG | socket.CAN_RTR_FLAG)
                   for i in (0x200, 0x210, 0x700))
    s.setsockopt(socket.SOL_CAN_RAW, socket.CAN_RAW_FILTER, flt)
    s.bind(("vcan0",))
    s.settimeout(0.002)
    return s


def recv_for(s, seconds, on_frame=None):
    frames = []
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        try:
            raw = s.recv(16)
        except socket.timeout:
            continue
        except OSError:
            time.sleep(0.01)
            continue
        can_id, dlc, data = struct.unpack(FMT, raw)
        frames.append((time.monotonic(), can_id & 0x7FF, data[:dlc]))
        if on_frame:
            on_frame(frames[-1])
    return frames


def status_fields(data):
    state = (data[1] >> 4) & 0x3
    torque = struct.unpack_from("<h", data, 2)[0] * 0.05
    safe = data[7] >> 7
    return state, torque, safe


def pressure_frame(counter, kPa, clear=0):
    buf = bytearray(8)
    buf[1] = (counter % 15) | (clear << 4)
    struct.pack_into("<H", buf, 2, int(round(kPa * 10)))
    p01.e2e_p01_protect(buf, 0x1100, increment_counter=False)
    return bytes(buf)


def send(s, can_id, data):
    s.send(struct.pack(FMT, can_id, len(data), data.ljust(8, b"\0")))


def main():
    logdir = sys.argv[1] if len(sys.argv) > 1 else "/tmp"
    log = open(os.path.join(logdir, "ecu_stderr.log"), "w")
    ecu = subprocess.Popen([ECU, "--bus", "socketcan:vcan0", "--config", CONFIG], stderr=log)
    time.sleep(1.0)
    s = open_sock()

    frames = recv_for(s, 2.0)
    st = [f for f in frames if f[1] == 0x200]
    check(len(st) >= 100, f"Status frames in 2 s: {len(st)} (expect ~200 at 10 ms; emulated guest is slow)")
    if len(st) > 2:
        dt = (st[-1][0] - st[0][0]) / (len(st) - 1)
        check(0.007 < dt < 0.02, f"mean Status interval {dt * 1000:.2f} ms")
    check(all(p01.e2e_p01_check(bytearray(f[2]), 0x1200) for f in st), "every Status passes the E2E check")
    check(bool(st) and all(status_fields(f[2])[2] == 1 for f in st), "SafeState=1 before any command")
    ids = {f[1] for f in frames}
    check({0x200, 0x201, 0x210, 0x211, 0x700, 0x701, 0x702} <= ids, f"all cyclic IDs seen: {sorted(hex(i) for i in ids)}")

    # pressure commands every 10 ms
    seen = []
    counter = 0
    end = time.monotonic() + 2.0
    next_t = time.monotonic()
    while time.monotonic() < end:
        if time.monotonic() >= next_t:
            send(s, 0x100, pressure_frame(counter, 800.0))
            counter += 1
            next_t += 0.01
        for f in recv_for(s, 0.003):
            if f[1] == 0x200:
                seen.append(status_fields(f[2]))
    normal = [t for state, t, safe in seen if safe == 0]
    check(bool(normal), f"SafeState=0 after PressureCmd ({len(normal)} of {len(seen)} Status frames)")
    check(bool(normal) and max(normal) > 50.0, f"torque after pressure: max {max(normal) if normal else 0:.1f} N m")

    # bad frames, keep the valid stream alive meanwhile
    bad = bytearray(pressure_frame(counter, 800.0))
    bad[3] ^= 0x10
    send(s, 0x100, bytes(bad))
    send(s, 0x100, pressure_frame(counter + 1, 800.0)[:7])
    send(s, 0x123, bytes(8))
    diag = []
    end = time.monotonic() + 2.5
    while time.monotonic() < end:
        for f in recv_for(s, 0.01):
            if f[1] == 0x700:
                diag.append(struct.unpack("<4H", f[2]))
    check(bool(diag) and diag[-1][0] >= 1 and diag[-1][3] >= 2,
          f"DiagRx counts CrcErrors >= 1 and Malformed >= 2: {diag[-1] if diag else None}")

    # a flood of unrelated IDs must not starve the commands (kernel-filtered command socket)
    # (10000 frames/s: a flood for the ECU; -g 0 would also starve this script's own sending)
    flood = subprocess.Popen(["cangen", "vcan0", "-g", "0.1", "-I", "555", "-L", "8", "-D", "r"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    seen = []
    diag = []
    sent_t = []
    counter = 0
    end = time.monotonic() + 3.0
    next_t = time.monotonic()
    while time.monotonic() < end:
        if time.monotonic() >= next_t:
            send(s, 0x100, pressure_frame(counter, 600.0))
            sent_t.append(time.monotonic())
            counter += 1
            next_t += 0.01
        for f in recv_for(s, 0.003):
            if f[1] == 0x200:
                seen.append((f[0], status_fields(f[2])))
            elif f[1] == 0x700:
                diag.append(struct.unpack("<4H", f[2]))
    flood.terminate()
    flood.wait()
    gap = max(b - a for a, b in zip(sent_t, sent_t[1:]))
    print(f"     (largest gap between this script's PressureCmd frames during the flood: {gap * 1000:.1f} ms)")
    late = [st for t, st in seen if t > seen[0][0] + 0.3] if seen else []
    check(len(late) > 50 and all(st[2] == 0 for st in late),
          f"no safe state under a cangen flood: {sum(st[2] for st in late)} of {len(late)} Status frames safe")
    check(len(diag) >= 2 and diag[-1][3] - diag[0][3] > 100, f"flood counted as Malformed: {diag[:1]} -> {diag[-1:]}")

    # interface down/up, then deleted and re-created
    subprocess.run(["ip", "link", "set", "vcan0", "down"], check=True)
    time.sleep(1.0)
    subprocess.run(["ip", "link", "set", "vcan0", "up"], check=True)
    s.close()
    s = open_sock()
    st = [f for f in recv_for(s, 2.0) if f[1] == 0x200]
    check(len(st) > 20, f"Status back after down/up: {len(st)} frames in 2 s")
    s.close()
    subprocess.run(["ip", "link", "del", "vcan0"], check=True)
    time.sleep(1.0)
    subprocess.run(["ip", "link", "add", "dev", "vcan0", "type", "vcan"], check=True)
    subprocess.run(["ip", "link", "set", "vcan0", "up"], check=True)
    s = open_sock()
    st = [f for f in recv_for(s, 2.5) if f[1] == 0x200]
    check(len(st) > 20, f"Status back after the interface was deleted and re-created: {len(st)} frames")
    diag_bus = [struct.unpack_from("<H", f[2], 2)[0] for f in recv_for(s, 1.5) if f[1] == 0x702]
    check(bool(diag_bus) and diag_bus[-1] >= 2, f"DiagBus BusRecoveries >= 2: {diag_bus}")

    ecu.send_signal(signal.SIGTERM)
    rc = ecu.wait(timeout=20)
    log.close()
    text = open(os.path.join(logdir, "ecu_stderr.log")).read()
    print(text, flush=True)
    check(rc == 0, f"ECU exit status {rc} after SIGTERM")
    check("lost" in text and "back; socket reopened" in text, "loss and reopen logged")
    check("SIGTERM after" in text and "recoveries" in text, "summary printed")
    print("RESULT:", "PASS" if not failures else f"FAIL ({len(failures)}): " + "; ".join(failures))
    return 0 if not failures else 1


if __name__ == "__main__":
    sys.exit(main())
