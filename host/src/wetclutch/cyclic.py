"""A cyclic message (PressureCmd) sent at its DBC period, behind one interface with two
implementations:

* ``KernelCyclic``: the Linux broadcast manager (BCM) sends it. On python-can's ``socketcan``
  interface the 15 frames of one alive-counter cycle (counters 0..14 with their CRCs) are handed
  to the kernel, which sends them in turn, so a stall of this process never lets the ECU time
  out; this process only reloads the frames when the payload changes. Frames sent are counted
  from their local echo on the bus.
* ``ThreadCyclic``: a Python thread encodes (next counter, CRC) and sends each frame.

Both poll a *source* once per period, in their own thread (``wetclutch-cyclic``): the source
returns the payload of the next frame(s), optionally with a ``SendMark`` that records when the
first frame carrying that payload went out (a profile's t = 0).

Threads and what they own:
  * the period thread writes ``worst_late_s``, ``reload_failures`` and (ThreadCyclic)
    ``frames_sent``;
  * KernelCyclic's ``frames_sent`` is written by the link's receive thread (the echo), the
    loaded frame sets and the pending mark are under ``_lock`` (period thread and receive
    thread).
"""
from __future__ import annotations

import abc
import logging
import threading
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Optional

from .link import BusLink, Signals, first_line
from .protection import COUNTER_MODULO, protect

if TYPE_CHECKING:
    import can

log = logging.getLogger("wetclutch")


class SendMark:
    """When the first frame carrying a marked payload went out (wall clock, time.time()).

    ``t_loaded_wall_s``: when the payload was handed over (to the bus or the kernel);
    ``wait()`` returns the send time once it is known (None on timeout)."""

    def __init__(self) -> None:
        self._event = threading.Event()
        self.t_sent_wall_s: Optional[float] = None
        self.t_loaded_wall_s: Optional[float] = None

    def loaded(self, t_wall_s: float) -> None:
        self.t_loaded_wall_s = t_wall_s

    def sent(self, t_wall_s: float) -> None:
        if not self._event.is_set():
            self.t_sent_wall_s = t_wall_s
            self._event.set()

    def wait(self, timeout_s: float) -> Optional[float]:
        return self.t_sent_wall_s if self._event.wait(timeout_s) else None


@dataclass
class Payload:
    """The next frame(s): the message's signals (E2E fields are filled in by the sender)."""

    signals: Signals
    mark: Optional[SendMark] = None


#: Called once per period in the sender's thread with time.monotonic().
Source = Callable[[float], Payload]


class CyclicSender(abc.ABC):
    """One message every ``period_s``, its payload polled from ``source`` each period."""

    mode = "none"
    #: whether the frames go through BusLink.send (and so are in its counters)
    through_link = False

    def __init__(self, link: BusLink, message: str, period_s: float) -> None:
        self.link = link
        self.message = message
        self.period_s = period_s
        self.worst_late_s = 0.0    # worst lateness of a period against its slot
        self.reload_failures = 0
        self._source: Optional[Source] = None
        self._stop = threading.Event()
        self._thread: Optional[threading.Thread] = None

    @property
    @abc.abstractmethod
    def frames_sent(self) -> int:
        """Frames of this message that went out."""

    @abc.abstractmethod
    def _emit(self, payload: Payload) -> None:
        """Puts one period's payload on its way (in the period thread)."""

    def _begin(self, initial: Signals) -> None:  # noqa: B027  (an optional hook)
        """Before the period thread starts (``initial``: what to send until the first poll)."""

    def _end(self) -> None:  # noqa: B027  (an optional hook)
        """After the period thread has stopped."""

    def start(self, source: Source, initial: Signals) -> None:
        """Starts sending; the first poll of ``source`` follows at once."""
        if self._thread is not None:
            raise RuntimeError("cyclic sender already started")
        self._source = source
        self._stop.clear()
        self._begin(initial)
        self._thread = threading.Thread(target=self._loop, name="wetclutch-cyclic", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        if self._thread is not None:
            self._stop.set()
            self._thread.join(2.0)
            self._thread = None
        self._end()

    @property
    def running(self) -> bool:
        return self._thread is not None

    def _loop(self) -> None:
        assert self._source is not None
        period = self.period_s
        next_due = time.monotonic()
        while not self._stop.is_set():
            now = time.monotonic()
            self._emit(self._source(now))
            late = now - next_due
            if late > self.worst_late_s:
                self.worst_late_s = late
            next_due += period
            delay = next_due - time.monotonic()
            if delay < -period:  # fell behind (a stalled process): restart the grid
                next_due = time.monotonic()
                delay = 0.0
            if delay > 0:
                self._stop.wait(delay)


class ThreadCyclic(CyclicSender):
    """Each frame encoded and sent by the period thread."""

    mode = "python thread"
    through_link = True

    def __init__(self, link: BusLink, message: str, period_s: float) -> None:
        super().__init__(link, message, period_s)
        self._sent = 0   # period thread only

    @property
    def frames_sent(self) -> int:
        return self._sent

    def _emit(self, payload: Payload) -> None:
        msg = self.link.encode(self.message, payload.signals)
        if payload.mark is not None:
            payload.mark.loaded(time.time())
        if self.link.send(msg):
            self._sent += 1
            if payload.mark is not None:
                payload.mark.sent(float(msg.timestamp))


def new_kernel_task(bus: can.BusABC, messages: list[can.Message], period_s: float) -> Any:
    """A BCM cyclic task sending ``messages`` in turn, or None where the bus has no BCM
    (anything but python-can's socketcan interface on Linux)."""
    try:
        from can.interfaces.socketcan import SocketcanBus
    except ImportError:  # not Linux
        return None
    if not isinstance(bus, SocketcanBus):
        return None
    return bus.send_periodic(messages, period_s, store_task=False)


class KernelCyclic(CyclicSender):
    """The kernel's broadcast manager sends the 15 frames of a counter cycle in turn."""

    mode = "kernel BCM"

    def __init__(self, link: BusLink, message: str, period_s: float) -> None:
        super().__init__(link, message, period_s)
        data_id = link.e2e_data_id(message)
        if data_id is None:
            raise ValueError(f"{message} has no E2E data ID: the kernel cannot send it cyclically")
        self._data_id = data_id
        m = link.db.get_message_by_name(message)
        self._frame_key = (m.frame_id, bool(m.is_extended_frame))
        self._lock = threading.Lock()
        self._task: Any = None
        self._frames: frozenset[bytes] = frozenset()   # the payloads the kernel sends now
        self._prev: frozenset[bytes] = frozenset()     # ... and before the last reload
        self._mark: Optional[tuple[SendMark, float, frozenset[bytes]]] = None
        self._echoes = 0   # receive thread only
        # the counter cycle starts where the link's counter of this message stands (where the
        # last sender of it stopped), so a receiver that saw that sender sees no repeat
        self._e2e = link.e2e_sender(message)
        self._first_counter = self._e2e.counter if self._e2e is not None else 0

    @property
    def frames_sent(self) -> int:
        return self._echoes

    def _frames_of(self, signals: Signals) -> tuple[bytes, ...]:
        data = self.link.payload(self.message, signals)
        return tuple(protect(data, self._data_id, (self._first_counter + i) % COUNTER_MODULO)
                     for i in range(COUNTER_MODULO))

    def _messages(self, frames: tuple[bytes, ...]) -> list[can.Message]:
        return [self.link.message(self.message, f) for f in frames]

    def _begin(self, initial: Signals) -> None:
        frames = self._frames_of(initial)
        task = new_kernel_task(self.link.bus, self._messages(frames), self.period_s)
        if task is None:
            raise NotImplementedError("no broadcast manager on this bus")
        with self._lock:
            self._task, self._frames, self._prev = task, frozenset(frames), frozenset()
        self.link.add_rx_listener(self._on_frame)

    def _emit(self, payload: Payload) -> None:
        frames = self._frames_of(payload.signals)
        new = frozenset(frames)
        with self._lock:
            changed = new != self._frames
            if payload.mark is not None:
                now = time.time()
                payload.mark.loaded(now)
                self._mark = (payload.mark, now, new)
            if changed:
                self._prev, self._frames = self._frames, new
            task = self._task
        if changed and task is not None:
            try:
                task.modify_data(self._messages(frames))   # on the BCM's own socket
            except Exception as exc:
                self.reload_failures += 1
                log.error("cannot reload the cyclic %s in the kernel: %s", self.message,
                          first_line(exc))

    def _on_frame(self, msg: can.Message) -> None:
        """The local echo of a frame (receive thread): counts the kernel's sends of ours and
        marks the first frame of a marked payload sent after it was loaded."""
        if (msg.arbitration_id, bool(msg.is_extended_id)) != self._frame_key:
            return
        data = bytes(msg.data)
        with self._lock:
            if data not in self._frames and data not in self._prev:
                return
            self._echoes += 1
            pending = self._mark
            if pending is None or data not in pending[2]:
                return
            t_frame = self.link.frame_time(msg)
            if t_frame < pending[1]:
                return
            self._mark = None
        pending[0].sent(t_frame)

    def _end(self) -> None:
        self.link.remove_rx_listener(self._on_frame)
        with self._lock:
            task, self._task, self._mark = self._task, None, None
            # The next sender of this message goes on after the last frame seen. One more:
            # the echo of the last frame may still be on its way, and to the receiver a
            # skipped counter is a lost frame (accepted), a repeated one an error (rejected).
            if self._e2e is not None:
                self._e2e.advance(self._echoes + 1)
        if task is not None:
            try:
                task.stop()
            except Exception as exc:  # a bus already gone has no task left to stop
                log.debug("stopping the BCM task: %s", first_line(exc))


def start_cyclic(link: BusLink, message: str, period_s: float, source: Source,
                 initial: Signals, kernel: bool = True) -> CyclicSender:
    """The kernel's sender where the bus offers one (and ``kernel``), else the thread."""
    if kernel and link.e2e_data_id(message) is not None:
        sender: CyclicSender = KernelCyclic(link, message, period_s)
        try:
            sender.start(source, initial)
            return sender
        except NotImplementedError:
            pass
        except Exception as exc:  # a BCM the kernel refuses: the thread sends instead
            log.warning("the kernel broadcast manager refused the cyclic %s (%s); sending it "
                        "from a Python thread", message, first_line(exc))
    sender = ThreadCyclic(link, message, period_s)
    sender.start(source, initial)
    return sender
