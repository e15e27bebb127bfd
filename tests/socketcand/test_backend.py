"""The socketcand backend (firmware_sim/bus_socketcand.c) behind the scd_echo test driver.

scd_echo sends a heartbeat on 0x7F0 (8-byte big-endian sequence number) every period and sends
every frame it receives back with ID + 1, so both directions and the bus semantics can be checked
exactly, independent of the ECU's logic. The counters are read from its final stats line.
"""

from __future__ import annotations

import socket
import subprocess
import threading
import time

import can
import pytest
from scd_helpers import SCD_ECHO, Proc, frames_in

HB_ID = 0x7F0


def socketcand_bus(port: int) -> can.BusABC:
    return can.Bus(interface="socketcand", host="127.0.0.1", port=port, channel="vcan0")


def recv_until(bus: can.BusABC, pred, timeout_s: float) -> can.Message | None:
    end = time.monotonic() + timeout_s
    while (left := end - time.monotonic()) > 0:
        m = bus.recv(timeout=left)
        if m is not None and pred(m):
            return m
    return None


def heartbeat_seq(payload: bytes) -> int:
    return int.from_bytes(payload, "big")


def test_handshake_replies_are_alone_and_frames_follow(start_driver, raw_clients):
    """Each handshake reply is the only thing in the stream until the client answers, even with
    the driver sending a heartbeat every millisecond (python-can compares one recv to '< ok >')."""
    drv = start_driver("--period-us", "1000")
    c = raw_clients(drv.port)
    time.sleep(0.3)
    assert c.recv_once() == b"< hi >"
    c.send("< open vcan0 >")
    time.sleep(0.3)
    assert c.recv_once() == b"< ok >"
    c.send("< rawmode >")
    time.sleep(0.05)  # inside the server's grace period: still nothing behind the ok
    assert c.recv_once() == b"< ok >"
    data = c.read_for(0.5)
    fr = frames_in(data)
    assert len(fr) > 100, data[:200]
    assert data.count(b"<") == len(fr), "only frame elements after the handshake"
    seqs = [heartbeat_seq(p) for i, _, p in fr if i == HB_ID]
    assert seqs == list(range(seqs[0], seqs[0] + len(seqs))), "heartbeats in order, none lost"
    now = time.time()
    assert all(abs(ts - now) < 5.0 for _, ts, _ in fr), "timestamps are wall-clock seconds.useconds"
    assert drv.driver_stats()["net_dropped"] == 0


def test_python_can_frames_both_directions(start_driver):
    drv = start_driver("--period-us", "10000")
    bus = socketcand_bus(drv.port)
    try:
        hb = [recv_until(bus, lambda m: m.arbitration_id == HB_ID, 2.0) for _ in range(5)]
        assert all(m is not None and m.dlc == 8 and not m.is_extended_id for m in hb)
        seqs = [heartbeat_seq(bytes(m.data)) for m in hb]
        assert seqs == list(range(seqs[0], seqs[0] + 5))
        # ~10 ms apart
        gaps = [b.timestamp - a.timestamp for a, b in zip(hb, hb[1:])]
        assert all(0.002 < g < 0.1 for g in gaps), gaps

        sent = [
            can.Message(arbitration_id=0x123, data=[1, 2, 0xAB], is_extended_id=False),
            can.Message(arbitration_id=0x7FE, data=[], is_extended_id=False),  # DLC 0
            can.Message(arbitration_id=0x1ABCDEF0, data=bytes(range(8)), is_extended_id=True),
            can.Message(arbitration_id=0x5, data=[0xFF] * 8, is_extended_id=True),
        ]
        for m in sent:
            bus.send(m)
        for m in sent:
            want = m.arbitration_id + 1
            r = recv_until(bus, lambda x, w=want: x.arbitration_id == w and x.arbitration_id != HB_ID, 2.0)
            assert r is not None, f"no reply to {m}"
            assert r.is_extended_id == m.is_extended_id
            assert bytes(r.data) == bytes(m.data) and r.dlc == m.dlc
    finally:
        bus.shutdown()
    st = drv.driver_stats()
    assert st["rx_frames"] == 4 and st["net_garbage"] == 0 and st["rx_overflow"] == 0


def test_two_clients_see_each_other_as_on_a_bus(start_driver):
    drv = start_driver("--period-us", "5000")
    a, b = socketcand_bus(drv.port), socketcand_bus(drv.port)
    try:
        time.sleep(0.2)  # both past their grace period
        a.send(can.Message(arbitration_id=0x300, data=[0xA], is_extended_id=False))
        b.send(can.Message(arbitration_id=0x310, data=[0xB], is_extended_id=False))
        got = {"a": [], "b": []}
        for name, bus in (("a", a), ("b", b)):
            end = time.monotonic() + 1.0
            while time.monotonic() < end:
                m = bus.recv(0.1)
                if m is not None and m.arbitration_id != HB_ID:
                    got[name].append((m.arbitration_id, bytes(m.data)))
        # A sees B's frame (bus echo) and both ECU replies, never its own frame back.
        assert sorted(got["a"]) == [(0x301, b"\x0a"), (0x310, b"\x0b"), (0x311, b"\x0b")]
        assert sorted(got["b"]) == [(0x300, b"\x0a"), (0x301, b"\x0a"), (0x311, b"\x0b")]
    finally:
        a.shutdown()
        b.shutdown()
    st = drv.driver_stats()
    assert st["net_accepted"] == 2 and st["rx_frames"] == 2


GARBAGE = [
    b"< send 123 9 1 2 3 4 5 6 7 8 9 >",  # dlc > 8
    b"< send 123 F >",  # dlc 15
    b"< send 12G 1 00 >",  # bad hex id
    b"< send 123 2 zz 01 >",  # bad hex byte
    b"< send 123 2 01 >",  # fewer bytes than the dlc
    b"< send 123 1 01 02 >",  # more bytes than the dlc
    b"< send 800 0 >",  # standard id above 0x7FF
    b"< send 3FFFFFFF 0 >",  # extended id above 29 bits
    b"< send 123 1 100 >",  # a byte of three digits
    b"< send >",
    b"< bogus >",
    b"< >",
    b"hello world ",  # junk between elements: one count per run
    b"<" + b"A" * 1000 + b">",  # oversized element
    b"< send 123 1 \x01 >",  # control character
    b"< send 123 1 \xff >",  # non-ASCII byte
    b"< frame 123 1.000000 00 >",  # a server element from the client
    b"< add 1 0 123 8 11 22 33 44 55 66 77 88 >",  # BCM job: not served
    b"< send 1 2 3 4 5 6 7 8 9 10 11 12 13 >",  # too many tokens
    b"< send 123 1 ff",  # unterminated: the next '<' resynchronises
]


def test_garbage_is_counted_and_survived(start_driver, raw_clients):
    drv = start_driver("--period-us", "2000", "--burst", "0")
    c = raw_clients(drv.port)
    c.handshake()
    for g in GARBAGE:
        c.send(g)
    c.send(b"\n\t  < send 321 1 ff >\r\n")  # whitespace between elements is fine
    c.send(b"<send 654 2 1 a>")  # and around tokens
    data = c.read_for(0.6)
    assert frames_in(data) == [(0x322, pytest.approx(time.time(), abs=5), b"\xff"),
                               (0x655, pytest.approx(time.time(), abs=5), b"\x01\x0a")]
    assert b"< error" not in data, "no error elements in raw mode (python-can would choke)"
    st = drv.driver_stats()
    assert st["net_garbage"] == len(GARBAGE)
    assert st["rx_frames"] == 2 and st["net_dropped"] == 0


def test_vanishing_and_mid_frame_disconnects(start_driver, raw_clients):
    drv = start_driver("--period-us", "2000")
    v = raw_clients(drv.port)  # connects and vanishes before opening a bus
    v.close()
    m = raw_clients(drv.port)  # disconnects in the middle of an element
    m.handshake()
    m.send(b"< send 123 2 01")
    time.sleep(0.1)
    m.close()
    r = raw_clients(drv.port)  # leaves with unread frames: RST, python-can's ordinary way out
    r.handshake()
    time.sleep(0.2)
    r.s.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, b"\x01\x00\x00\x00\x00\x00\x00\x00")
    r.close()
    ok = raw_clients(drv.port)  # leaves cleanly between elements: not a fault
    ok.handshake()
    ok.send(b"< send 100 0 >")
    time.sleep(0.2)
    ok.close()
    bus = socketcand_bus(drv.port)  # the bus still works for everyone else
    try:
        bus.send(can.Message(arbitration_id=0x42, data=[7], is_extended_id=False))
        assert recv_until(bus, lambda x: x.arbitration_id == 0x43, 2.0) is not None
    finally:
        bus.shutdown()
    time.sleep(0.1)
    st = drv.driver_stats()
    assert st["net_accepted"] == 5
    assert st["net_dropped"] == 2, drv.log()  # the vanished one and the mid-element one
    assert st["net_garbage"] == 1  # the cut element
    assert st["rx_frames"] == 2 and st["net_clients"] == 0


def test_never_reading_client_is_dropped_others_keep_every_frame(start_driver, raw_clients):
    # 5 heartbeats per ms: the non-reader's buffers fill in well under a second.
    drv = start_driver("--period-us", "1000", "--burst", "5")
    lazy = raw_clients(drv.port, rcvbuf=4096)
    lazy.handshake()
    good = raw_clients(drv.port)
    good.handshake()
    t0 = time.monotonic()
    stream = b""
    dropped_at = None
    while time.monotonic() - t0 < 8.0:
        stream += good.read_for(0.2)
        if dropped_at is None and "not reading" in drv.log():
            dropped_at = time.monotonic() - t0
        if dropped_at is not None and time.monotonic() - t0 > dropped_at + 0.5:
            break
    assert dropped_at is not None, "the non-reading client was never dropped"
    assert 2.5 < dropped_at < 7.0, dropped_at  # stall timeout 3 s after its buffer filled
    seqs = [heartbeat_seq(p) for i, _, p in frames_in(stream) if i == HB_ID]
    assert len(seqs) > 10000
    assert seqs == list(range(seqs[0], seqs[0] + len(seqs))), "the reading client lost nothing"
    assert lazy.read_until_eof(5.0), "the server closed the non-reader"
    st = drv.driver_stats()
    assert st["net_dropped"] == 1 and st["tx_dropped"] > 0
    assert st["send_dropped"] > 0  # send() reported DROPPED while the lazy client was full


def test_client_sending_faster_than_the_ecu_reads(start_driver, raw_clients):
    """The driver takes 1 frame per ms; a client sends 20000 at once. Nothing blocks, every frame
    is either handed to the ECU or counted as an RX overflow."""
    drv = start_driver("--period-us", "1000", "--burst", "0", "--rx-budget", "1")
    c = raw_clients(drv.port)
    c.handshake()
    n = 20000
    replies = []

    def reader() -> None:
        replies.append(c.read_for(3.0))

    t = threading.Thread(target=reader)
    t.start()
    t_send = time.monotonic()
    c.send(b"".join(b"< send 123 2 %x %x >" % (i & 0xFF, i >> 8) for i in range(n)))
    t_send = time.monotonic() - t_send
    t.join(timeout=10)
    got = frames_in(replies[0])
    assert t_send < 2.0, "the server kept reading while the ECU lagged"
    st = drv.driver_stats()
    assert st["rx_overflow"] > 0
    assert st["rx_frames"] + st["rx_overflow"] == n
    assert len(got) == st["rx_frames"] and all(i == 0x124 for i, _, _ in got)
    # What reached the ECU is in order.
    idx = [p[0] | p[1] << 8 for _, _, p in got]
    assert idx == sorted(idx) and idx[0] == 0


def test_client_slots_full(start_driver, raw_clients):
    drv = start_driver("--period-us", "2000")
    held = [raw_clients(drv.port) for _ in range(16)]
    for h in held:
        assert h.recv_once() == b"< hi >"
    extra = raw_clients(drv.port)
    assert extra.read_until_eof(2.0), "the 17th client is refused"
    held[0].close()
    time.sleep(0.1)
    again = raw_clients(drv.port)
    again.handshake()
    assert frames_in(again.read_for(0.4))
    st = drv.driver_stats()
    assert st["net_accepted"] == 18 and st["net_clients"] == 16
    assert st["net_dropped"] == 2  # the refused one and the one that left before `open`


def test_handshake_timeout(start_driver, raw_clients):
    drv = start_driver("--period-us", "2000")
    c = raw_clients(drv.port)
    assert c.recv_once() == b"< hi >"
    t0 = time.monotonic()
    assert c.read_until_eof(8.0)
    assert 4.5 < time.monotonic() - t0 < 7.5
    assert drv.driver_stats()["net_dropped"] == 1


def test_open_errors_bcm_mode_and_echo(start_driver, raw_clients):
    drv = start_driver("--period-us", "2000")
    bad = raw_clients(drv.port)
    assert bad.recv_once() == b"< hi >"
    bad.send("< open this_name_is_too_long_for_a_bus >")
    assert bad.recv_once() == b"< error could not open bus >"
    assert bad.read_until_eof(2.0)

    other = raw_clients(drv.port)
    other.handshake()
    c = raw_clients(drv.port)
    assert c.recv_once() == b"< hi >"
    c.send("< rawmode >")  # before open: refused
    assert c.recv_once() == b"< error unknown command >"
    c.send("< open can0 >")
    assert c.recv_once() == b"< ok >"
    c.send("< echo >")
    assert c.recv_once() == b"< echo >"
    c.send("< subscribe 0 0 123 >")  # BCM mode: not served
    assert c.recv_once() == b"< error unknown command >"
    c.send("< send 155 1 5 >")  # send works in BCM mode, but no frames come back in it
    assert c.read_for(0.3) == b""
    assert (0x156, pytest.approx(time.time(), abs=5), b"\x05") in frames_in(other.read_for(0.3))
    c.send("< rawmode >")
    assert c.recv_once() == b"< ok >"
    assert frames_in(c.read_for(0.3))
    c.send("< bcmmode >")
    tail = c.read_for(0.3)
    assert tail.endswith(b"< ok >") or b"< ok >" in tail
    assert c.read_for(0.3) == b"", "no frames in BCM mode"
    st = drv.driver_stats()
    assert st["net_garbage"] == 3  # bad open, rawmode before open, subscribe
    assert st["net_dropped"] == 1


@pytest.mark.parametrize("spec", ["127.0.0.1", "127.0.0.1:99999", "127.0.0.1:ab", "[::1", "a:b:c", "127.0.0.1:"])
def test_bad_spec_is_a_usage_error(spec):
    r = subprocess.run([str(SCD_ECHO), spec], capture_output=True, text=True, timeout=10)
    assert r.returncode == 2
    assert "HOST:PORT" in r.stderr and "Traceback" not in r.stderr


def test_bind_failure_is_a_bus_error():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        r = subprocess.run([str(SCD_ECHO), f"127.0.0.1:{port}"], capture_output=True, text=True, timeout=10)
    assert r.returncode == 4 and "cannot bind" in r.stderr
    r = subprocess.run([str(SCD_ECHO), "no-such-host.invalid:0"], capture_output=True, text=True, timeout=30)
    assert r.returncode == 4 and "cannot resolve" in r.stderr


def test_ipv6_loopback(tmp_path):
    try:
        with socket.socket(socket.AF_INET6) as s:
            s.bind(("::1", 0))
    except OSError:
        pytest.skip("no IPv6 loopback on this machine")
    p = Proc([str(SCD_ECHO), "[::1]:0"], tmp_path / "v6.log")
    try:
        assert "listening on [::1]:" in p.log()
        with socket.create_connection(("::1", p.port), timeout=5) as s:
            assert s.recv(256) == b"< hi >"
    finally:
        p.kill()


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_random_bytes_never_break_the_endpoint(start_driver, raw_clients, seed):
    """64 KiB of random bytes biased towards the protocol's own characters, before and after the
    handshake: the endpoint stays up, counts garbage and still serves a well-behaved client."""
    import random

    rng = random.Random(seed)
    alphabet = b"<> sendframeopnrawmodechobcm0123456789abcdefABCDEF\t\r\n\x00\xff"
    blob = bytes(rng.choice(alphabet) if rng.random() < 0.9 else rng.randrange(256) for _ in range(65536))
    drv = start_driver("--period-us", "1000", "--burst", "0")
    pre = raw_clients(drv.port)
    pre.recv_once()
    pre.send(blob)  # before `open`: replies and maybe a close, never a crash
    post = raw_clients(drv.port)
    post.handshake()
    post.send(blob)
    post.send(b"> < send 111 1 11 >")  # resynchronised by the next complete element
    bus = socketcand_bus(drv.port)
    try:
        bus.send(can.Message(arbitration_id=0x222, data=[0x22], is_extended_id=False))
        assert recv_until(bus, lambda m: m.arbitration_id == 0x223, 3.0) is not None
    finally:
        bus.shutdown()
    time.sleep(0.3)
    st = drv.driver_stats()
    assert st["net_garbage"] > 10 and st["up"] == 1
