"""The Bench's kernel-sent cyclic PressureCmd (BCM), against a stand-in for the kernel.

python-can's socketcan interface hands the 15 frames (alive counters 0..14) to the Linux
broadcast manager, which sends them in turn every period and keeps its frame index when the
content is reloaded; the bus then echoes each sent frame to the other local sockets. This host
has no AF_CAN, so FakeBcm plays that part on a virtual bus (the HIL tier runs the real BCM on a
real vcan0). What is checked here is the Bench's side: the frames it loads, how it follows the
pressure, counts what was sent and finds the profile's t = 0 from the echo.
"""
import threading
import time

import can
import pytest

import wetclutch
from wetclutch import cyclic, profile
from wetclutch import dbc as wdbc
from wetclutch.protection import E2EReceiver, E2EStatus

PERIOD_S = 0.010


class FakeBcm:
    """A cyclic task like the kernel's: frame i of the list every period, index kept on reload."""

    def __init__(self, channel: str, messages: list) -> None:
        self.bus = can.Bus(interface="virtual", channel=channel, receive_own_messages=False)
        self.messages = list(messages)
        self.reloads = 0
        self.index = 0
        self.stopped = threading.Event()
        self.sent: list[tuple[float, bytes]] = []
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        nxt = time.monotonic() + PERIOD_S
        while not self.stopped.wait(max(0.0, nxt - time.monotonic())):
            with self._lock:
                m = self.messages[self.index]
                self.index = (self.index + 1) % len(self.messages)
            out = can.Message(arbitration_id=m.arbitration_id, is_extended_id=m.is_extended_id,
                              data=bytes(m.data), timestamp=time.time())
            self.bus.send(out)
            self.sent.append((out.timestamp, bytes(out.data)))
            nxt += PERIOD_S

    def modify_data(self, messages: list) -> None:
        assert len(messages) == len(self.messages), "the BCM keeps its frame count"
        with self._lock:
            self.messages = list(messages)
            self.reloads += 1

    def stop(self) -> None:
        self.stopped.set()
        self._thread.join(1.0)
        self.bus.shutdown()


@pytest.fixture
def kernel(monkeypatch, channel):
    made: list[FakeBcm] = []

    def new_task(bus, messages, period_s):
        assert period_s == pytest.approx(PERIOD_S)
        made.append(FakeBcm(channel, messages))
        return made[-1]

    monkeypatch.setattr(cyclic, "new_kernel_task", new_task)
    yield made
    for t in made:
        if not t.stopped.is_set():
            t.stop()


def _pressure(data: bytes) -> float:
    db = wdbc.load()
    return db.get_message_by_name(wdbc.PRESSURE_CMD).decode(data)["Pressure_kPa"]


def test_the_kernel_sends_a_continuous_valid_counter_through_reloads(kernel, channel):
    db = wdbc.load()
    data_id = wdbc.e2e_data_id(db.get_message_by_name(wdbc.PRESSURE_CMD))
    with wetclutch.Bench(interface="virtual", channel=channel) as bench:
        bench.set_pressure(100.0)
        assert bench.cyclic_mode == "kernel BCM"
        time.sleep(0.12)
        bench.set_pressure(250.0)
        time.sleep(0.12)
    (task,) = kernel
    assert task.stopped.is_set(), "close() must delete the kernel's task"
    assert task.reloads >= 2                       # 0 -> 100 -> 250 -> 0 kPa (close)
    rx = E2EReceiver(data_id)
    statuses = [rx.check(d) for _, d in task.sent]
    assert statuses[0] == E2EStatus.INITIAL
    assert all(s == E2EStatus.OK for s in statuses[1:]), statuses
    seen = [_pressure(d) for _, d in task.sent]
    assert 100.0 in seen and 250.0 in seen and seen[-1] == 0.0, seen
    # nothing else sent PressureCmd: every frame the bench counted is one the kernel sent
    assert len(task.sent) - 2 <= bench.frames_sent <= len(task.sent), (bench.frames_sent, len(task.sent))


def test_constant_pressure_is_not_reloaded_every_period(kernel, channel):
    with wetclutch.Bench(interface="virtual", channel=channel) as bench:
        bench.set_pressure(300.0)
        time.sleep(0.3)
        (task,) = kernel
        assert task.reloads == 1, "a constant command needs one reload, the kernel does the rest"
        assert len(task.sent) >= 15


def test_profile_time_zero_is_the_first_sent_frame_of_the_profile(kernel, channel):
    with wetclutch.Bench(interface="virtual", channel=channel) as bench:
        bench.set_pressure(0.0)
        time.sleep(0.05)
        t_call = time.time()
        t0 = bench.apply_profile(profile.step(400.0))
        (task,) = kernel
        first = next(t for t, d in task.sent if _pressure(d) == 400.0)
        assert t0 == pytest.approx(first, abs=1e-3)   # the virtual bus restamps; frames are 10 ms apart
        assert t_call <= t0 <= t_call + 0.5


def test_without_a_kernel_task_the_thread_sends(channel, monkeypatch):
    monkeypatch.setattr(cyclic, "new_kernel_task", lambda bus, messages, period_s: None)
    seen: list[bytes] = []
    with can.Bus(interface="virtual", channel=channel) as spy, \
            wetclutch.Bench(interface="virtual", channel=channel) as bench:
        bench.set_pressure(50.0)
        assert bench.cyclic_mode == "python thread"
        deadline = time.monotonic() + 2.0
        while len(seen) < 5 and time.monotonic() < deadline:
            m = spy.recv(0.1)
            if m is not None and m.arbitration_id == 0x100:
                seen.append(bytes(m.data))
    assert len(seen) >= 5 and all(_pressure(d) == 50.0 for d in seen[1:])


def test_a_refused_kernel_task_falls_back_to_the_thread(channel, monkeypatch):
    def refuse(bus, messages, period_s):
        raise can.CanOperationError("BCM: operation not permitted")

    monkeypatch.setattr(cyclic, "new_kernel_task", refuse)
    with wetclutch.Bench(interface="virtual", channel=channel) as bench:
        bench.set_pressure(10.0)
        assert bench.cyclic_mode == "python thread"
        time.sleep(0.05)
        assert bench.frames_sent >= 1
