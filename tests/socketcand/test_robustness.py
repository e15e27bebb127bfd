"""The real ECU on the socketcand endpoint under hostile use: a stderr nobody reads, connect storms,
flooding clients, idle clients holding the slots. Status (0x200, every 10 ms from the DBC) is the
ECU's heartbeat: its timestamps come from the ECU when it sends, its E2E counter (0..14) shows
every frame lost on the way to a client."""

from __future__ import annotations

import re
import signal
import socket
import subprocess
import threading
import time

import pytest
from scd_helpers import DEFAULT_INI, ECU, LISTEN_RE, RawClient, frames_in

STATUS = 0x200
STATUS_PERIOD_S = 0.010


class StreamReader(threading.Thread):
    """Reads a raw-mode client's stream into memory (so the ECU never sees a slow reader)."""

    def __init__(self, client: RawClient) -> None:
        super().__init__(daemon=True)
        self.c, self.chunks, self.stop = client, [], threading.Event()

    def run(self) -> None:
        self.c.s.settimeout(0.1)
        while not self.stop.is_set():
            try:
                chunk = self.c.s.recv(262144)
            except socket.timeout:
                continue
            except OSError:
                return
            if not chunk:
                return
            self.chunks.append((time.monotonic(), chunk))

    def status_times(self) -> list[float]:
        """ECU-side send times of every Status frame received."""
        return [ts for i, ts, _ in frames_in(b"".join(c for _, c in self.chunks)) if i == STATUS]

    def finish(self) -> None:
        self.stop.set()
        self.join(5)


def start_ecu_stderr_pipe() -> tuple[subprocess.Popen, int]:
    """The ECU with stderr a pipe: read until the port is known, then (by the caller) never again."""
    proc = subprocess.Popen([str(ECU), "--bus", "socketcand:127.0.0.1:0", "--config", str(DEFAULT_INI)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
    head = b""
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        line = proc.stderr.readline()
        head += line
        m = LISTEN_RE.search(head.decode(errors="replace"))
        if m:
            return proc, int(m.group(2))
        if not line:
            break
    proc.kill()
    raise RuntimeError(f"the ECU did not start: {head!r}")


def kill(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGKILL)
        proc.wait(5)


def test_stderr_pipe_nobody_reads_never_stops_the_loop():
    """1000 client connects with stderr a full pipe: logging must not block the real-time loop.
    (A blocking fprintf froze the ECU after about 370 connects: Status stopped.)"""
    if not ECU.exists():
        pytest.fail(f"{ECU} missing: run `make ecu`")
    proc, port = start_ecu_stderr_pipe()
    try:
        watch = RawClient(port)
        watch.handshake()
        reader = StreamReader(watch)
        reader.start()
        t0 = time.time()
        cycles, failed = 0, None
        for cycles in range(1, 1001):
            try:
                with socket.create_connection(("127.0.0.1", port), timeout=2.0) as s:
                    s.settimeout(2.0)
                    assert s.recv(256) == b"< hi >"
                    s.sendall(b"< open vcan0 >")
                    assert s.recv(256) == b"< ok >"
            except (OSError, AssertionError) as exc:
                failed = f"cycle {cycles}: {exc!r}"
                break
        t1 = time.time()
        time.sleep(0.3)
        reader.finish()
        watch.close()
        assert failed is None, f"the ECU stopped serving: {failed}"
        ts = [t for t in reader.status_times() if t0 <= t <= t1]
        expected = (t1 - t0) / STATUS_PERIOD_S
        gaps = [b - a for a, b in zip(ts, ts[1:])]
        # The 10 ms cycle held while the connects went on: nearly every Status sent (a loaded
        # machine may delay a step; the ECU then catches up) and no gap of a frozen loop.
        assert len(ts) >= 0.9 * expected, (len(ts), expected)
        assert max(gaps) < 0.1, max(gaps)
        # The summary still gets out when someone finally reads, with the dropped lines counted.
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=15)
        err = err.decode(errors="replace")
        assert proc.returncode == 0, err[-2000:]
        m = re.search(r"log: lines written (\d+), dropped (\d+)", err)
        assert m, err[-2000:]
        assert int(m.group(2)) > 0
        assert re.search(r"clients now 0, accepted 1001,", err), err[-2000:]
    finally:
        kill(proc)
