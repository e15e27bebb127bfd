"""The bus link: one python-can bus, its receive thread, the E2E receive checks, the clock
mapping of frame timestamps, and sending single frames.

Threads and what they own:
  * the receive thread (``wetclutch-rx``) is the only writer of the receive counters
    (``frames_received``, ``unknown_frames``, ``malformed_frames``, ``error_frames``,
    ``rejected_total``), of ``rejections``, of the last E2E state per message and of
    ``_rx_error``; the latest trusted signals are written by it under ``_cond`` (read by every
    waiter);
  * the clock offset is updated by ``frame_time()`` (the receive thread, or a caller) under
    ``_clock_lock``;
  * ``send()`` may be called from any thread: the bus write and the transmit counters
    (``frames_sent``, ``tx_failures``, ``last_tx_error``) are under ``_tx_lock``;
  * the listener lists are replaced (never mutated) under ``_cond``, so a thread that is
    calling them holds a consistent list.
"""
from __future__ import annotations

import collections
import errno
import logging
import threading
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Optional, cast

from . import dbc as _dbc
from .errors import BusError, NoResponseError, UsageError
from .protection import E2EReceiver, E2ESender, E2EStats, E2EStatus

if TYPE_CHECKING:
    import can

log = logging.getLogger("wetclutch")

#: ``listener(msg)`` for every frame received or sent (sent ones have ``is_rx=False``).
FrameListener = Callable[["can.Message"], None]
#: ``listener(message_name, signals, t_frame_s)`` for every trusted, decoded frame.
DecodedListener = Callable[[str, dict[str, float], float], None]
Signals = dict[str, float]

_SEND_ATTEMPTS = 4


@dataclass
class Rejection:
    """A received E2E frame that was not trusted."""

    t_s: float         # host monotonic time of reception
    message: str
    status: E2EStatus


@dataclass
class Latest:
    t_rx_s: float      # host monotonic time of reception (for waits and ages)
    t_frame_s: float   # the frame's own timestamp on the host's wall clock (for analysis)
    signals: Signals


def is_no_buffer_space(exc: BaseException) -> bool:
    """ENOBUFS (a full transmit queue) in a python-can error or the OSError behind it."""
    seen: set[int] = set()
    e: Optional[BaseException] = exc
    while e is not None and id(e) not in seen:
        seen.add(id(e))
        if isinstance(e, OSError) and e.errno == errno.ENOBUFS:
            return True
        if getattr(e, "error_code", None) == errno.ENOBUFS:   # can.CanOperationError
            return True
        e = e.__cause__ or e.__context__
    return False


def first_line(exc: BaseException) -> str:
    """An exception as one line (python-can puts whole tracebacks into some messages)."""
    text = str(exc).split("Traceback (most recent call last)", 1)[0].strip()
    line = text.splitlines()[0].strip() if text else type(exc).__name__
    return line[:300]


class BusLink:
    """A CAN bus seen through the DBC: every received frame is checked (E2E where the DBC asks
    for it, decodable by the DBC) and the latest trusted signals of each message are kept.

    ``bus`` is an open ``can.BusABC``; with ``own_bus`` it is shut down by ``close()``.
    """

    def __init__(self, bus: can.BusABC, *, db: Any = None, own_bus: bool = True,
                 status_timeout_s: float = 2.0) -> None:
        self.db = db if db is not None else _dbc.load()
        self.bus = bus
        self.own_bus = own_bus
        self.status_timeout_s = status_timeout_s
        self._by_id = {(m.frame_id, bool(m.is_extended_frame)): m for m in self.db.messages}
        self._receivers: dict[str, E2EReceiver] = {}
        self._senders: dict[str, E2ESender] = {}
        for m in self.db.messages:
            data_id = _dbc.e2e_data_id(m)
            if data_id is not None:
                self._receivers[m.name] = E2EReceiver(data_id)
                self._senders[m.name] = E2ESender(data_id)

        self._cond = threading.Condition()
        self._latest: dict[str, Latest] = {}
        self._listeners: list[FrameListener] = []
        self._rx_listeners: list[FrameListener] = []
        self._decoded_listeners: list[DecodedListener] = []
        # written by the receive thread only
        self.rejections: collections.deque[Rejection] = collections.deque(maxlen=1000)
        self.rejected_total = 0
        self.frames_received = 0
        self.unknown_frames = 0
        self.malformed_frames = 0
        self.error_frames = 0
        self._last_e2e: dict[str, E2EStatus] = {}
        self._rx_error: Optional[BaseException] = None
        self._clock_lock = threading.Lock()
        self._clock_offset_s: Optional[float] = None
        # written under _tx_lock
        self._tx_lock = threading.Lock()
        self.frames_sent = 0
        self.tx_failures = 0
        self.last_tx_error: Optional[BaseException] = None

        self._stop = threading.Event()
        self._rx_thread: Optional[threading.Thread] = None

    # ---------------------------------------------------------------- lifecycle
    def start(self) -> BusLink:
        """Starts the receive thread (once)."""
        if self._rx_thread is None:
            self._stop.clear()
            self._rx_thread = threading.Thread(target=self._rx_loop, name="wetclutch-rx",
                                               daemon=True)
            self._rx_thread.start()
        return self

    def close(self) -> None:
        """Stops the receive thread; shuts the bus down if this link owns it."""
        self._stop.set()
        if self._rx_thread is not None:
            self._rx_thread.join(2.0)
            self._rx_thread = None
        if self.own_bus:
            try:
                self.bus.shutdown()
            except Exception as exc:  # a bus already gone has nothing left to shut down
                log.debug("bus shutdown: %s", exc)

    @property
    def channel_info(self) -> str:
        return str(getattr(self.bus, "channel_info", None) or "the bus")

    @property
    def failed(self) -> bool:
        """True once receiving failed for good (see check())."""
        return self._rx_error is not None

    def check(self) -> None:
        """Raises BusError (one line) if the receive thread has stopped on an error."""
        if self._rx_error is not None:
            raise BusError(f"CAN receive failed on {self.channel_info}: "
                           f"{first_line(self._rx_error)}")

    # ---------------------------------------------------------------- listeners
    def add_listener(self, listener: FrameListener) -> None:
        """``listener(msg)`` for every frame received or sent (sent ones have is_rx=False),
        called in the thread that received or sent it."""
        with self._cond:
            self._listeners = [*self._listeners, listener]

    def remove_listener(self, listener: FrameListener) -> None:
        with self._cond:
            self._listeners = [x for x in self._listeners if x is not listener]

    def add_rx_listener(self, listener: FrameListener) -> None:
        """``listener(msg)`` for every frame received, called in the receive thread only."""
        with self._cond:
            self._rx_listeners = [*self._rx_listeners, listener]

    def remove_rx_listener(self, listener: FrameListener) -> None:
        with self._cond:
            self._rx_listeners = [x for x in self._rx_listeners if x is not listener]

    def add_decoded_listener(self, listener: DecodedListener) -> None:
        """``t_frame_s`` is the frame's timestamp on the host's wall clock (see frame_time)."""
        with self._cond:
            self._decoded_listeners = [*self._decoded_listeners, listener]

    def remove_decoded_listener(self, listener: DecodedListener) -> None:
        with self._cond:
            self._decoded_listeners = [x for x in self._decoded_listeners if x is not listener]

    # ---------------------------------------------------------------- receive
    def _rx_loop(self) -> None:
        import can

        while not self._stop.is_set():
            try:
                msg = self.bus.recv(timeout=0.05)
            except (can.CanError, OSError, ValueError) as exc:
                self._rx_error = exc
                log.debug("receive failed: %s", first_line(exc))
                with self._cond:
                    self._cond.notify_all()
                return
            if msg is None:
                continue
            self._handle(msg, time.monotonic())

    def frame_time(self, msg: can.Message) -> float:
        """The frame's timestamp on the host wall clock (time.time()).

        socketcan, virtual and socketcand on this host stamp frames with the wall clock, so
        the frame's own timestamp (free of this process's scheduling delays) is used. Another
        clock (a remote socketcand, an interface counting from 0) is mapped with the smallest
        observed reception delay."""
        wall = time.time()
        delay = wall - float(msg.timestamp)
        with self._clock_lock:
            est = self._clock_offset_s
            # running minimum that relaxes slowly (0.1 ms per frame) to follow a changed clock
            offset = delay if est is None else min(est + 1e-4, delay)
            self._clock_offset_s = offset
        return float(msg.timestamp) + (offset if abs(offset) > 0.5 else 0.0)

    def _handle(self, msg: can.Message, t_rx_s: float) -> None:
        self.frames_received += 1
        for listener in self._listeners:
            listener(msg)
        for listener in self._rx_listeners:
            listener(msg)
        if msg.is_error_frame:
            self.error_frames += 1
            return
        m = self._by_id.get((msg.arbitration_id, bool(msg.is_extended_id)))
        if m is None or msg.is_remote_frame:
            self.unknown_frames += 1
            return
        receiver = self._receivers.get(m.name)
        if receiver is not None:
            status = receiver.check(bytes(msg.data))
            self._last_e2e[m.name] = status
            if not status.accepted:
                self.rejections.append(Rejection(t_rx_s, m.name, status))
                self.rejected_total += 1
                if self.rejected_total <= 5 or self.rejected_total % 100 == 0:
                    log.warning("%s frame rejected: %s (%d rejected so far)", m.name,
                                status.value, self.rejected_total)
                return
        try:
            signals = cast(Signals, m.decode(bytes(msg.data), decode_choices=False))
        except Exception:  # wrong length or bits the DBC cannot decode
            self.malformed_frames += 1
            return
        t_frame = self.frame_time(msg)
        with self._cond:
            listeners = self._decoded_listeners
        # listeners first: whoever wait_for() wakes may remove a listener, which by then has
        # seen the frame that satisfied the wait
        for dl in listeners:
            dl(m.name, signals, t_frame)
        with self._cond:
            self._latest[m.name] = Latest(t_rx_s, t_frame, signals)
            self._cond.notify_all()

    def latest(self, message: str) -> Optional[Latest]:
        with self._cond:
            return self._latest.get(message)

    def snapshot(self) -> dict[str, Latest]:
        with self._cond:
            return dict(self._latest)

    def status(self) -> Optional[Signals]:
        """The last trusted Status signals (None before the first)."""
        latest = self.latest(_dbc.STATUS)
        return None if latest is None else dict(latest.signals)

    def last_e2e_status(self, message: str) -> Optional[E2EStatus]:
        """The E2E state of the last ``message`` frame received (None: none yet, or the
        message is not protected)."""
        return self._last_e2e.get(message)

    def e2e_stats(self) -> dict[str, E2EStats]:
        """Receiver counts per E2E-protected message (Status on this bus)."""
        return {name: r.snapshot() for name, r in self._receivers.items()}

    def wait_for(self, message: str, predicate: Callable[[Signals], bool], timeout_s: float,
                 after_s: Optional[float] = None) -> Optional[Signals]:
        """Waits for a trusted ``message`` (received after ``after_s``, monotonic) whose signals
        satisfy ``predicate``; returns them, or None on timeout."""
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while True:
                self.check()
                latest = self._latest.get(message)
                if latest is not None and (after_s is None or latest.t_rx_s > after_s) \
                        and predicate(latest.signals):
                    return dict(latest.signals)
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    return None
                self._cond.wait(min(remaining, 0.05))

    def wait_status(self, timeout_s: Optional[float] = None) -> Signals:
        """Waits for a fresh trusted Status; NoResponseError names what was seen instead."""
        timeout_s = self.status_timeout_s if timeout_s is None else timeout_s
        got = self.wait_for(_dbc.STATUS, lambda s: True, timeout_s, after_s=time.monotonic())
        if got is None:
            st = self._receivers[_dbc.STATUS].snapshot()
            raise NoResponseError(
                f"no valid Status frame (0x200) within {timeout_s:g} s on {self.channel_info}: "
                f"is wetclutch-ecu running on this bus? ({self.frames_received} frames received, "
                f"{st.rejected} Status frames rejected by E2E: {st.text()})")
        return got

    def sleep(self, duration_s: float) -> None:
        """Sleeps, raising BusError as soon as receiving fails."""
        end = time.monotonic() + duration_s
        while True:
            self.check()
            remaining = end - time.monotonic()
            if remaining <= 0:
                return
            self._stop.wait(min(remaining, 0.01))

    # ---------------------------------------------------------------- transmit
    def payload(self, message: str, signals: Signals) -> bytes:
        """The DBC encoding of ``signals`` (unnamed signals 0), before E2E protection."""
        m = self.db.get_message_by_name(message)
        full: dict[str, float] = {s.name: 0 for s in m.signals}
        full.update(signals)
        try:
            return bytes(m.encode(full, scaling=True, strict=True))
        except Exception as exc:
            raise UsageError(f"cannot encode {message}: {first_line(exc)}") from None

    def message(self, message: str, data: bytes) -> can.Message:
        """A ``can.Message`` of the DBC message ``message`` carrying ``data``."""
        import can

        m = self.db.get_message_by_name(message)
        return can.Message(arbitration_id=m.frame_id, is_extended_id=bool(m.is_extended_frame),
                           data=data, is_rx=False)

    def e2e_data_id(self, message: str) -> Optional[int]:
        sender = self._senders.get(message)
        return None if sender is None else sender.data_id

    def e2e_sender(self, message: str) -> Optional[E2ESender]:
        """The alive counter of ``message`` (None for an unprotected one): a sender that
        protects frames itself continues it, so a receiver never sees a counter repeated."""
        return self._senders.get(message)

    def encode(self, message: str, signals: Signals) -> can.Message:
        """A ``can.Message`` with the next E2E counter and its CRC if the DBC asks for them."""
        data = self.payload(message, signals)
        sender = self._senders.get(message)
        if sender is not None:
            data = sender.next(data)
        return self.message(message, data)

    def send(self, msg: can.Message) -> bool:
        """Sends one frame (retrying a full transmit queue a few times); False if the bus
        refused it (counted in ``tx_failures``, the error in ``last_tx_error``)."""
        import can

        with self._tx_lock:
            for attempt in range(_SEND_ATTEMPTS):
                try:
                    self.bus.send(msg, timeout=0.05)
                    break
                except (can.CanError, OSError) as exc:
                    self.last_tx_error = exc
                    if not is_no_buffer_space(exc) or attempt == _SEND_ATTEMPTS - 1:
                        self.tx_failures += 1
                        return False
                    # python-can does not retry a full queue (its issue 2004)
                    time.sleep(0.001 * (attempt + 1))
            self.frames_sent += 1
            msg.timestamp = time.time()
            listeners = self._listeners
        for listener in listeners:
            listener(msg)
        return True

    def send_signals(self, message: str, signals: Signals) -> None:
        """Encodes and sends one frame of ``message``; BusError if the bus refused it."""
        if not self.send(self.encode(message, signals)):
            raise BusError(f"cannot send {message} on {self.channel_info}: "
                           f"{first_line(self.last_tx_error or OSError('refused'))}")
