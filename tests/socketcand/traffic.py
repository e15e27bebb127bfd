"""Traffic for the socketcand endpoint: raw-mode clients that flood, a Status watcher, and the
DBC-built command frames (cantools + autosar-e2e, independent of the ECU's C code). Used by
test_robustness.py and by soak.py (`make soak`)."""

from __future__ import annotations

import random
import selectors
import socket
import threading
import time

import e2e.p01
from scd_helpers import ROOT, RawClient, frames_in

import cantools

DBC = cantools.database.load_file(str(ROOT / "dbc" / "wetclutch.dbc"))
MSG = {m.name: m for m in DBC.messages}
STATUS_ID = MSG["Status"].frame_id
STATUS_PERIOD_S = MSG["Status"].cycle_time / 1000.0


def data_id(name: str) -> int:
    return int(MSG[name].dbc.attributes["E2E_DataID"].value)


def protected_bytes(name: str, counter: int, corrupt: bool = False, **signals: float) -> bytes:
    """The 8 data bytes of an E2E-protected command frame (counter taken modulo 15)."""
    msg = MSG[name]
    values = {s.name: 0 for s in msg.signals}
    values.update(signals)
    values[f"{name}_CRC"] = 0
    values[f"{name}_Counter"] = counter % 15
    data = bytearray(msg.encode(values))
    e2e.p01.e2e_p01_protect(data, data_id(name), increment_counter=False)
    if corrupt:
        data[0] ^= 0xFF
    return bytes(data)


def send_element(can_id: int, data: bytes) -> bytes:
    return f"< send {can_id:X} {len(data)} {' '.join(f'{b:02X}' for b in data)} >".encode()


def status_counter_losses(counters: list[int]) -> int:
    """Frames missing from a run of E2E counters (0..14, +1 per frame)."""
    return sum((b - a) % 15 - 1 for a, b in zip(counters, counters[1:]))


class Flooders(threading.Thread):
    """n raw-mode clients in one thread, each sending `element` back to back as fast as the
    endpoint takes it and reading (and discarding) everything it is sent, so none is dropped
    for not reading. Counts the elements the kernel accepted from each."""

    def __init__(self, port: int, n: int, element: bytes, elements_per_send: int = 500) -> None:
        super().__init__(daemon=True)
        self.socks = []
        for _ in range(n):
            c = RawClient(port)
            c.handshake()
            c.s.setblocking(False)
            self.socks.append(c)
        self.blob = element * elements_per_send
        self.elem_len = len(element)
        self.sent_bytes = [0] * n
        self.recv_bytes = 0
        self.closed = 0
        self._halt = threading.Event()

    def run(self) -> None:
        sel = selectors.DefaultSelector()
        for i, c in enumerate(self.socks):
            sel.register(c.s, selectors.EVENT_READ | selectors.EVENT_WRITE, i)
        offs = [0] * len(self.socks)
        while not self._halt.is_set() and sel.get_map():
            for key, mask in sel.select(0.05):
                i, s = key.data, key.fileobj
                try:
                    if mask & selectors.EVENT_READ:
                        chunk = s.recv(262144)
                        if not chunk:
                            sel.unregister(s)
                            self.closed += 1
                            continue
                        self.recv_bytes += len(chunk)
                    if mask & selectors.EVENT_WRITE:
                        n = s.send(self.blob[offs[i]:])
                        self.sent_bytes[i] += n
                        offs[i] = (offs[i] + n) % len(self.blob)
                except (BlockingIOError, InterruptedError):
                    pass
                except OSError:
                    sel.unregister(s)
                    self.closed += 1
        sel.close()

    def elements_sent(self) -> list[int]:
        return [b // self.elem_len for b in self.sent_bytes]

    def stop(self) -> None:
        self._halt.set()
        self.join(5)
        for c in self.socks:
            c.close()


class Watcher(threading.Thread):
    """One raw-mode client reading everything, keeping the frames of the given IDs (default: the
    ECU's own) with the ECU's send timestamps; the rest (relayed floods) is parsed and dropped as
    it comes, so a long run holds little."""

    def __init__(self, port: int, ids: set[int] | None = None) -> None:
        super().__init__(daemon=True)
        self.c = RawClient(port)
        self.c.handshake()
        self.ids = ids if ids is not None else {m.frame_id for m in DBC.messages if "ECU" in m.senders}
        self.kept: list[tuple[int, float, bytes]] = []
        self.eof = False
        self._halt = threading.Event()

    def run(self) -> None:
        self.c.s.settimeout(0.1)
        pending = b""
        while not self._halt.is_set():
            try:
                chunk = self.c.s.recv(262144)
            except socket.timeout:
                continue
            except OSError:
                break
            if not chunk:
                break
            pending += chunk
            cut = pending.rfind(b">") + 1
            self.kept += [f for f in frames_in(pending[:cut]) if f[0] in self.ids]
            pending = pending[cut:]
        self.eof = not self._halt.is_set()

    def frames(self) -> list[tuple[int, float, bytes]]:
        return list(self.kept)

    def status(self, t0: float = 0.0, t1: float = float("inf")) -> list[tuple[float, int]]:
        """(ECU send time, E2E counter) of every Status frame sent in [t0, t1]: 8 bytes that pass
        the E2E check (autosar-e2e), so a client's frame with the same ID is not taken for one."""
        did = data_id("Status")
        return [(ts, p[1] & 0x0F) for i, ts, p in self.kept
                if i == STATUS_ID and t0 <= ts <= t1 and len(p) == 8 and e2e.p01.e2e_p01_check(bytearray(p), did)]

    def stop(self) -> None:
        self._halt.set()
        self.join(5)
        self.c.close()


def mixed_elements(rng: random.Random, n: int) -> bytes:
    """n elements of mixed legal and illegal traffic: valid RigLoadCmd (oil 80 C), PressureCmd
    with a wrong CRC, a repeated counter or an out-of-range pressure, unknown IDs, wrong DLCs,
    extended IDs, malformed elements and junk."""
    out = []
    for k in range(n):
        r = rng.random()
        if r < 0.2:
            out.append(send_element(MSG["RigLoadCmd"].frame_id,
                                    protected_bytes("RigLoadCmd", k, OilTempCmd_C=80.0)))
        elif r < 0.35:
            out.append(send_element(MSG["PressureCmd"].frame_id,
                                    protected_bytes("PressureCmd", k, corrupt=True, Pressure_kPa=500.0)))
        elif r < 0.45:
            out.append(send_element(MSG["PressureCmd"].frame_id,
                                    protected_bytes("PressureCmd", 3, Pressure_kPa=500.0)))
        elif r < 0.55:
            raw = bytearray(protected_bytes("PressureCmd", k, Pressure_kPa=0.0))
            raw[2:4] = b"\xff\xff"  # pressure far beyond the DBC range; CRC redone
            e2e.p01.e2e_p01_protect(raw, data_id("PressureCmd"), increment_counter=False)
            out.append(send_element(MSG["PressureCmd"].frame_id, bytes(raw)))
        elif r < 0.7:
            out.append(send_element(rng.randrange(0x7FF), bytes(rng.randrange(256) for _ in range(rng.randrange(9)))))
        elif r < 0.8:
            out.append(send_element(MSG["PressureCmd"].frame_id, bytes(rng.randrange(8))))  # DLC != 8
        elif r < 0.88:
            out.append(f"< send {rng.randrange(1 << 29):08X} 2 01 02 >".encode())  # extended
        elif r < 0.95:
            out.append(rng.choice([b"< send 12G 1 00 >", b"< bogus >", b"<>", b"< send 123 9 >", b"junk "]))
        else:
            out.append(bytes(rng.randrange(256) for _ in range(rng.randrange(1, 40))))
    return b"".join(out)


def now() -> float:
    return time.time()


def listen_python_can(port: int, seconds: float) -> dict:
    """python-can's socketcand client for `seconds`: Status (ECU send time, E2E counter) and
    DiagRt (ECU send time, Overruns) of everything it receives."""
    import logging

    import can

    logging.getLogger("can").setLevel(logging.ERROR)
    rt = MSG["DiagRt"].frame_id
    status, diag_rt = [], []
    bus = can.Bus(interface="socketcand", host="127.0.0.1", port=port, channel="vcan0")
    try:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            m = bus.recv(0.1)
            if m is None:
                continue
            if m.arbitration_id == STATUS_ID:
                status.append((m.timestamp, m.data[1] & 0x0F))
            elif m.arbitration_id == rt:
                diag_rt.append((m.timestamp, DBC.decode_message(rt, m.data, decode_choices=False)["Overruns"]))
    finally:
        bus.shutdown()
    return {"status": status, "diag_rt": diag_rt}


def main() -> int:
    """`traffic.py flood PORT N SECONDS [ELEMENT]`: Flooders for SECONDS, then one JSON line
    {"sent": [...], "closed": k, "recv_bytes": b} on stdout.
    `traffic.py listen PORT SECONDS`: python-can's client for SECONDS, then one JSON line
    {"status": [[t, counter], ...], "diag_rt": [[t, overruns], ...]}.
    Both print {"ready": true} first, once connected. Run them under `nice`, so the load
    generators take as little CPU as possible from what they measure."""
    import json
    import sys

    if len(sys.argv) < 5 and not (len(sys.argv) == 4 and sys.argv[1] == "listen"):
        print(main.__doc__, file=sys.stderr)
        return 2
    if sys.argv[1] == "listen":
        print(json.dumps({"ready": True}), flush=True)
        print(json.dumps(listen_python_can(int(sys.argv[2]), float(sys.argv[3]))), flush=True)
        return 0
    port, n, seconds = int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4])
    element = sys.argv[5].encode() if len(sys.argv) > 5 else b"< send 123 8 11 22 33 44 55 66 77 88 >"
    f = Flooders(port, n, element)
    f.start()
    print(json.dumps({"ready": True}), flush=True)
    time.sleep(seconds)
    f.stop()
    print(json.dumps({"sent": f.elements_sent(), "closed": f.closed, "recv_bytes": f.recv_bytes}), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
