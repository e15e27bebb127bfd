"""The bench: a python-can bus, the DBC, E2E protection, cyclic commands and decoded status.

    with wetclutch.Bench(interface="socketcan", channel="vcan0") as bench:
        result = bench.engage(wetclutch.profile.step(800.0), speed_rpm=2000.0)
        print(result.lockup_time_s, result.energy_J)
"""
from __future__ import annotations

import collections
import errno
import logging
import math
import threading
import time
from dataclasses import dataclass
from typing import Any, Callable, Optional

from . import dbc as _dbc
from .bus import DEFAULT_CONNECT_TIMEOUT_S, open_bus
from .errors import BusError, NoResponseError, UsageError
from .profile import Profile, check_pressure
from .protection import COUNTER_MODULO, E2EReceiver, E2ESender, E2EStats, E2EStatus, protect

log = logging.getLogger("wetclutch")

RIG_HOLD, RIG_SPIN_UP, RIG_COAST, RIG_SPEED_CONTROL = 0, 1, 2, 3
RIG_MODES = {"hold": RIG_HOLD, "spin_up": RIG_SPIN_UP, "coast": RIG_COAST,
             "speed_control": RIG_SPEED_CONTROL}

FrameListener = Callable[[Any], None]  # called with every can.Message received or sent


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
    signals: dict[str, float]


class Bench:
    """A test bench on one CAN bus (a context manager).

    ``interface``/``channel``/``bitrate``/``host``/``port`` and further keyword arguments go to
    ``can.Bus`` (python-can's config files and environment fill in what is None). Pass an
    already open ``bus`` instead to use any ``can.BusABC`` (it is not shut down on close).

    The cyclic PressureCmd: on python-can's ``socketcan`` interface (and ``kernel_cyclic``) the
    Linux broadcast manager (BCM) sends it, 15 frames carrying the alive counters 0..14, so
    a stall of this process never lets the ECU time out; this process only reloads the frames
    when the commanded pressure changes (a ramp follows at this process's pace, within one
    period when it is not stalled). Sent frames are then counted and logged from their local
    echo on the bus. Other interfaces send it from a Python thread.
    """

    def __init__(self, interface: Optional[str] = None, channel: Optional[str] = None,
                 bitrate: Optional[int] = None, *, host: Optional[str] = None,
                 port: Optional[int] = None, bus: Any = None, dbc: Optional[str] = None,
                 connect_timeout_s: float = DEFAULT_CONNECT_TIMEOUT_S,
                 status_timeout_s: float = 2.0, kernel_cyclic: bool = True,
                 **bus_kwargs: Any) -> None:
        self.db = _dbc.load(dbc)
        self._bus_args = dict(interface=interface, channel=channel, bitrate=bitrate, host=host,
                              port=port, connect_timeout_s=connect_timeout_s, **bus_kwargs)
        self.status_timeout_s = status_timeout_s
        self.bus = bus
        self._own_bus = bus is None
        self._by_id = {(m.frame_id, bool(m.is_extended_frame)): m for m in self.db.messages}
        self._receivers: dict[str, E2EReceiver] = {}
        self._senders: dict[str, E2ESender] = {}
        for m in self.db.messages:
            data_id = _dbc.e2e_data_id(m)
            if data_id is not None:
                self._receivers[m.name] = E2EReceiver(data_id)
                self._senders[m.name] = E2ESender(data_id)
        self._pressure_msg = self.db.get_message_by_name(_dbc.PRESSURE_CMD)
        self.pressure_period_s = _dbc.cycle_time_s(self._pressure_msg) or 0.01
        self.pressure_limits_kPa = _dbc.signal_range(self._pressure_msg, "Pressure_kPa")

        self._cond = threading.Condition()
        self._latest: dict[str, Latest] = {}
        self._listeners: list[FrameListener] = []
        self._decoded_listeners: list[Callable[[str, dict, float], None]] = []  # (name, sig, t_frame)
        self.rejections: collections.deque[Rejection] = collections.deque(maxlen=1000)  # newest
        self.rejected_total = 0
        self.frames_received = 0
        self.frames_sent = 0
        self.unknown_frames = 0
        self.malformed_frames = 0
        self.error_frames = 0
        self.tx_failures = 0
        self.tx_worst_late_s = 0.0   # worst lateness of a cyclic PressureCmd against its slot
        self.last_tx_error: Optional[Exception] = None
        self._rx_error: Optional[Exception] = None
        self._clock_offset_s: Optional[float] = None
        self._stop = threading.Event()
        self._rx_thread: Optional[threading.Thread] = None

        self._tx_lock = threading.Lock()
        self._p_lock = threading.Lock()
        self._pressure_fn: Optional[Callable[[float], float]] = None
        self._pressure_t0 = 0.0
        self._profile_pending = False
        self._profile_started = threading.Event()
        self.profile_t0_wall_s = 0.0
        self._clear_faults_cycles = 0
        self.pressure_cmd_kPa = 0.0
        self._tx_thread: Optional[threading.Thread] = None
        self._tx_stop = threading.Event()
        self.kernel_cyclic = kernel_cyclic
        self.cyclic_mode = "none"      # "kernel BCM" or "python thread" once commands run
        self._k_lock = threading.Lock()
        self._k_task: Any = None
        self._k_frames: frozenset[bytes] = frozenset()   # the 15 payloads the kernel sends now
        self._k_prev: frozenset[bytes] = frozenset()     # ... and before the last reload
        self._k_start: Optional[tuple[float, frozenset[bytes]]] = None  # (wall mark, payloads)

    # ---------------------------------------------------------------- lifecycle
    def open(self) -> "Bench":
        if self.bus is None:
            self.bus = open_bus(**self._bus_args)
        if self._rx_thread is None:
            self._stop.clear()
            self._rx_thread = threading.Thread(target=self._rx_loop, name="wetclutch-rx",
                                               daemon=True)
            self._rx_thread.start()
        return self

    def close(self) -> None:
        """Commands 0 kPa for a few cycles, stops the threads and shuts the bus down."""
        if self._tx_thread is not None and self._rx_error is None:
            try:
                self.set_pressure(0.0)
                deadline = time.monotonic() + 0.5
                while self.pressure_cmd_kPa != 0.0 and time.monotonic() < deadline:
                    time.sleep(0.002)   # the command thread has taken the 0 kPa
                sent = self.frames_sent
                while self.frames_sent < sent + 3 and time.monotonic() < deadline:
                    time.sleep(0.002)
            except Exception:  # closing must not fail on a broken bus
                pass
        self.stop_pressure()
        self._stop.set()
        if self._rx_thread is not None:
            self._rx_thread.join(2.0)
            self._rx_thread = None
        if self.bus is not None and self._own_bus:
            try:
                self.bus.shutdown()
            finally:
                self.bus = None

    def __enter__(self) -> "Bench":
        return self.open()

    def __exit__(self, *exc: Any) -> None:
        self.close()

    @property
    def channel_info(self) -> str:
        return str(getattr(self.bus, "channel_info", None) or self._bus_args.get("channel"))

    # ---------------------------------------------------------------- listeners
    def add_listener(self, listener: FrameListener) -> None:
        """``listener(msg)`` for every frame received or sent (sent ones have is_rx=False)."""
        with self._cond:
            self._listeners = self._listeners + [listener]

    def remove_listener(self, listener: FrameListener) -> None:
        with self._cond:
            self._listeners = [x for x in self._listeners if x is not listener]

    def add_decoded_listener(self, listener: Callable[[str, dict, float], None]) -> None:
        """``listener(message_name, signals, t_frame_s)`` for every trusted, decoded frame;
        ``t_frame_s`` is the frame's timestamp on the host's wall clock (see frame_time)."""
        with self._cond:
            self._decoded_listeners = self._decoded_listeners + [listener]

    def remove_decoded_listener(self, listener: Callable[[str, dict, float], None]) -> None:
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
                log.error("receive failed: %s", exc)
                with self._cond:
                    self._cond.notify_all()
                return
            if msg is None:
                continue
            self._handle(msg, time.monotonic())

    def frame_time(self, msg: Any) -> float:
        """The frame's timestamp on the host wall clock (time.time()).

        socketcan, virtual and socketcand on this host stamp frames with the wall clock, so
        the frame's own timestamp (free of this process's scheduling delays) is used. Another
        clock (a remote socketcand, an interface counting from 0) is mapped with the smallest
        observed reception delay."""
        wall = time.time()
        delay = wall - float(msg.timestamp)
        est = self._clock_offset_s
        # running minimum that relaxes slowly (0.1 ms per frame) to follow a changed clock
        self._clock_offset_s = delay if est is None else min(est + 1e-4, delay)
        offset = self._clock_offset_s
        return float(msg.timestamp) + (offset if abs(offset) > 0.5 else 0.0)

    def _handle(self, msg: Any, t_rx_s: float) -> None:
        self.frames_received += 1
        for listener in self._listeners:
            listener(msg)
        if msg.is_error_frame:
            self.error_frames += 1
            return
        m = self._by_id.get((msg.arbitration_id, bool(msg.is_extended_id)))
        if m is None or msg.is_remote_frame:
            self.unknown_frames += 1
            return
        if self._k_task is not None and m.name == _dbc.PRESSURE_CMD:
            self._own_cyclic_echo(msg)
        receiver = self._receivers.get(m.name)
        if receiver is not None:
            status = receiver.check(bytes(msg.data))
            if not status.accepted:
                self.rejections.append(Rejection(t_rx_s, m.name, status))
                self.rejected_total += 1
                if self.rejected_total <= 5 or self.rejected_total % 100 == 0:
                    log.warning("%s frame rejected: %s (%d rejected so far)", m.name,
                                status.value, self.rejected_total)
                return
        try:
            signals = m.decode(bytes(msg.data), decode_choices=False)
        except Exception:  # wrong length or bits the DBC cannot decode
            self.malformed_frames += 1
            return
        t_frame = self.frame_time(msg)
        with self._cond:
            self._latest[m.name] = Latest(t_rx_s, t_frame, signals)
            listeners = self._decoded_listeners
            self._cond.notify_all()
        for listener in listeners:
            listener(m.name, signals, t_frame)

    def _own_cyclic_echo(self, msg: Any) -> None:
        """The local echo of a PressureCmd: counts the kernel's sends of ours and marks the
        profile's t = 0 at the first frame sent after the profile's frames were loaded."""
        data = bytes(msg.data)
        with self._k_lock:
            if data not in self._k_frames and data not in self._k_prev:
                return
            self.frames_sent += 1
            start = self._k_start
            if start is None or data not in start[1]:
                return
            t_frame = self.frame_time(msg)
            if t_frame < start[0]:
                return
            self._k_start = None
            self.profile_t0_wall_s = t_frame
        self._profile_started.set()

    def _check_rx(self) -> None:
        if self._rx_error is not None:
            raise BusError(f"CAN receive failed on {self.channel_info}: {self._rx_error}")

    def latest(self, message: str) -> Optional[Latest]:
        with self._cond:
            return self._latest.get(message)

    def snapshot(self) -> dict[str, Latest]:
        with self._cond:
            return dict(self._latest)

    def status(self) -> Optional[dict[str, float]]:
        """The last trusted Status signals (None before the first)."""
        latest = self.latest(_dbc.STATUS)
        return None if latest is None else dict(latest.signals)

    def e2e_stats(self) -> dict[str, E2EStats]:
        """Receiver counts per E2E-protected message received (Status on this bus)."""
        return {name: r.snapshot() for name, r in self._receivers.items()}

    def wait_for(self, message: str, predicate: Callable[[dict], bool], timeout_s: float,
                 after_s: Optional[float] = None) -> Optional[dict]:
        """Waits for a trusted ``message`` (received after ``after_s``, monotonic) whose signals
        satisfy ``predicate``; returns them, or None on timeout."""
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while True:
                self._check_rx()
                latest = self._latest.get(message)
                if latest is not None and (after_s is None or latest.t_rx_s > after_s) \
                        and predicate(latest.signals):
                    return dict(latest.signals)
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    return None
                self._cond.wait(min(remaining, 0.05))

    def wait_status(self, timeout_s: Optional[float] = None) -> dict:
        """Waits for a fresh trusted Status; NoResponseError names what was seen instead."""
        timeout_s = self.status_timeout_s if timeout_s is None else timeout_s
        got = self.wait_for(_dbc.STATUS, lambda s: True, timeout_s, after_s=time.monotonic())
        if got is None:
            stats = self._receivers[_dbc.STATUS].snapshot()
            raise NoResponseError(
                f"no valid Status frame (0x200) within {timeout_s:g} s on {self.channel_info}: "
                f"is wetclutch-ecu running on this bus? ({self.frames_received} frames received, "
                f"{stats.rejected} Status frames rejected by E2E)")
        return got

    # ---------------------------------------------------------------- transmit
    def _send(self, msg: Any) -> bool:
        import can

        for attempt in range(4):
            try:
                with self._tx_lock:
                    self.bus.send(msg, timeout=0.05)
                break
            except (can.CanError, OSError) as exc:
                self.last_tx_error = exc
                no_buffers = getattr(exc, "errno", None) == errno.ENOBUFS or \
                    getattr(exc, "error_code", None) == errno.ENOBUFS or "105" in str(exc)
                if not no_buffers or attempt == 3:
                    self.tx_failures += 1
                    return False
                time.sleep(0.001 * (attempt + 1))  # python-can does not retry ENOBUFS (#2004)
        self.frames_sent += 1
        msg.timestamp = time.time()
        for listener in self._listeners:
            listener(msg)
        return True

    def _payload(self, message: str, signals: dict[str, float]) -> bytes:
        """The DBC encoding of ``signals`` (unnamed signals 0), before E2E protection."""
        m = self.db.get_message_by_name(message)
        full = {s.name: 0 for s in m.signals}
        full.update(signals)
        try:
            return m.encode(full, scaling=True, strict=True)
        except Exception as exc:
            raise UsageError(f"cannot encode {message}: {exc}") from None

    def _message(self, message: str, data: bytes) -> Any:
        import can

        m = self.db.get_message_by_name(message)
        return can.Message(arbitration_id=m.frame_id, is_extended_id=bool(m.is_extended_frame),
                           data=data, is_rx=False)

    def encode(self, message: str, signals: dict[str, float]) -> Any:
        """A ``can.Message`` for ``message`` with E2E counter and CRC if the DBC asks for it."""
        data = self._payload(message, signals)
        sender = self._senders.get(message)
        if sender is not None:
            data = sender.next(data)
        return self._message(message, data)

    def send(self, message: str, signals: dict[str, float]) -> bool:
        """Sends one frame of ``message`` (E2E added); False if the bus refused it."""
        if self.bus is None:
            raise BusError("bench is not open")
        return self._send(self.encode(message, signals))

    def _pressure_loop(self) -> None:
        period = self.pressure_period_s
        next_due = time.monotonic()
        kernel = self._k_task is not None
        while not self._tx_stop.is_set():
            now = time.monotonic()
            with self._p_lock:
                starting = self._profile_pending
                if starting:  # the profile's t = 0 is this frame
                    self._pressure_t0, self._profile_pending = now, False
                fn, t0 = self._pressure_fn, self._pressure_t0
                clear = self._clear_faults_cycles > 0
                if clear:
                    self._clear_faults_cycles -= 1
            p = 0.0 if fn is None else fn(now - t0)
            lo, hi = self.pressure_limits_kPa
            p = min(max(p, lo), hi)
            signals = {"Pressure_kPa": p, "ClearFaults": 1 if clear else 0}
            if kernel:
                self._load_kernel_cyclic(signals, starting)
            else:
                msg = self.encode(_dbc.PRESSURE_CMD, signals)
                if starting:
                    self.profile_t0_wall_s = time.time()
                self._send(msg)
                if starting:
                    self._profile_started.set()
            self.pressure_cmd_kPa = p
            late = now - next_due
            if late > self.tx_worst_late_s:
                self.tx_worst_late_s = late
            next_due += period
            delay = next_due - time.monotonic()
            if delay < -period:  # fell behind (a stalled process): restart the grid
                next_due = time.monotonic()
                delay = 0.0
            if delay > 0:
                self._tx_stop.wait(delay)

    def _kernel_frames(self, signals: dict[str, float]) -> tuple[bytes, ...]:
        """The PressureCmd payload protected with each alive counter 0..14 in turn."""
        data = self._payload(_dbc.PRESSURE_CMD, signals)
        data_id = self._senders[_dbc.PRESSURE_CMD].data_id
        return tuple(protect(data, data_id, c) for c in range(COUNTER_MODULO))

    def _messages(self, frames: tuple[bytes, ...]) -> list[Any]:
        return [self._message(_dbc.PRESSURE_CMD, f) for f in frames]

    def _new_kernel_task(self, messages: list[Any]) -> Any:
        """A BCM cyclic task sending ``messages`` in turn, or None off python-can's socketcan."""
        try:
            from can.interfaces.socketcan import SocketcanBus
        except ImportError:  # not Linux
            return None
        if not isinstance(self.bus, SocketcanBus):
            return None
        return self.bus.send_periodic(messages, self.pressure_period_s, store_task=False)

    def _start_kernel_cyclic(self) -> bool:
        """Starts the kernel's cyclic PressureCmd (at 0 kPa) where the bus offers one."""
        if not self.kernel_cyclic or _dbc.PRESSURE_CMD not in self._senders:
            return False
        frames = self._kernel_frames({"Pressure_kPa": 0.0, "ClearFaults": 0})
        try:
            task = self._new_kernel_task(self._messages(frames))
        except Exception as exc:  # a BCM the kernel refuses: the thread sends instead
            log.warning("the kernel broadcast manager refused the cyclic PressureCmd (%s); "
                        "sending it from a Python thread", exc)
            return False
        if task is None:
            return False
        with self._k_lock:
            self._k_task, self._k_frames, self._k_prev = task, frozenset(frames), frozenset()
        return True

    def _load_kernel_cyclic(self, signals: dict[str, float], starting: bool) -> None:
        frames = self._kernel_frames(signals)
        new = frozenset(frames)
        with self._k_lock:
            changed = new != self._k_frames
            if starting:
                self._k_start = (time.time(), new)
            if changed:
                self._k_prev, self._k_frames = self._k_frames, new
        if changed:
            try:
                self._k_task.modify_data(self._messages(frames))   # on the BCM's own socket
            except Exception as exc:
                self.last_tx_error = exc
                self.tx_failures += 1
                log.error("cannot reload the cyclic PressureCmd in the kernel: %s", exc)

    def _ensure_pressure_thread(self) -> None:
        if self.bus is None:
            raise BusError("bench is not open")
        if self._tx_thread is None:
            self._tx_stop.clear()
            self.cyclic_mode = "kernel BCM" if self._start_kernel_cyclic() else "python thread"
            self._tx_thread = threading.Thread(target=self._pressure_loop,
                                               name="wetclutch-pressure", daemon=True)
            self._tx_thread.start()

    def set_pressure(self, pressure_kPa: float) -> None:
        """Commands a constant pressure, sent cyclically at the DBC period from now on."""
        p = check_pressure(pressure_kPa, "pressure", self.pressure_limits_kPa)
        with self._p_lock:
            self._pressure_fn = lambda _t: p
            self._pressure_t0 = time.monotonic()
        self._ensure_pressure_thread()

    def apply_profile(self, profile: Callable[[float], float]) -> float:
        """Follows ``profile(t_s)`` (kPa); t = 0 is the next cyclic frame. Waits for that frame
        and returns its wall-clock send time (also in ``profile_t0_wall_s``)."""
        if isinstance(profile, Profile):
            for p in profile.pressures_kPa:
                check_pressure(p, f"profile {profile.name}: pressure", self.pressure_limits_kPa)
        self._profile_started.clear()
        with self._p_lock:
            self._pressure_fn, self._profile_pending = profile, True
        self._ensure_pressure_thread()
        if not self._profile_started.wait(1.0 + 10 * self.pressure_period_s):
            with self._k_lock:
                start, self._k_start = self._k_start, None
            if start is None:
                raise BusError(f"the pressure command thread stalled on {self.channel_info}")
            # the kernel sends it, but no echo came back (local loopback off): t = 0 is the
            # reload, at most one period early
            log.warning("no local echo of the cyclic PressureCmd on %s: profile times count "
                        "from the reload", self.channel_info)
            self.profile_t0_wall_s = start[0]
        return self.profile_t0_wall_s

    def clear_faults(self, cycles: int = 3) -> None:
        """Sets ClearFaults in the next ``cycles`` pressure commands."""
        with self._p_lock:
            self._clear_faults_cycles = cycles
        if self._tx_thread is None:
            self.set_pressure(0.0)

    def stop_pressure(self) -> None:
        """Stops the cyclic PressureCmd (the ECU goes to its safe state after 50 ms)."""
        if self._tx_thread is not None:
            self._tx_stop.set()
            self._tx_thread.join(2.0)
            self._tx_thread = None
        with self._k_lock:
            task, self._k_task, self._k_start = self._k_task, None, None
        if task is not None:
            try:
                task.stop()
            except Exception as exc:  # a bus already gone has no task left to stop
                log.debug("stopping the BCM task: %s", exc)

    def rig(self, mode: int | str, speed_in_rpm: float = 0.0, speed_out_rpm: float = 0.0,
            repeats: int = 2) -> None:
        """Sends RigCmd. It is event-driven, so it goes out ``repeats`` times with successive
        counters: a receiver that saw this counter value last (a previous session) still
        accepts the second one."""
        if isinstance(mode, str):
            if mode.lower() not in RIG_MODES:
                raise UsageError(f"unknown rig mode {mode!r} (use {', '.join(RIG_MODES)})")
            mode = RIG_MODES[mode.lower()]
        for name, v in (("RigSpeedIn_rpm", speed_in_rpm), ("RigSpeedOut_rpm", speed_out_rpm)):
            lo, hi = _dbc.signal_range(self.db.get_message_by_name(_dbc.RIG_CMD), name)
            if not math.isfinite(v) or not lo <= v <= hi:
                raise UsageError(f"{name} {v:g} rpm out of range [{lo:g}, {hi:g}] rpm")
        for i in range(max(1, repeats)):
            if i:
                time.sleep(0.002)
            if not self.send(_dbc.RIG_CMD, {"RigMode": mode, "RigSpeedIn_rpm": speed_in_rpm,
                                            "RigSpeedOut_rpm": speed_out_rpm}):
                raise BusError(f"cannot send RigCmd on {self.channel_info}: {self.last_tx_error}")

    def rig_load(self, drive_torque_Nm: float = 0.0, load_torque_Nm: float = 0.0,
                 oil_temp_C: float = 40.0, repeats: int = 2) -> None:
        """Sends RigLoadCmd (drive/load torque of the two-inertia rig, oil temperature)."""
        m = self.db.get_message_by_name(_dbc.RIG_LOAD_CMD)
        values = {"DriveTorque_Nm": drive_torque_Nm, "LoadTorque_Nm": load_torque_Nm,
                  "OilTempCmd_C": oil_temp_C}
        for name, v in values.items():
            lo, hi = _dbc.signal_range(m, name)
            if not math.isfinite(v) or not lo <= v <= hi:
                raise UsageError(f"{name} {v:g} out of range [{lo:g}, {hi:g}]")
        for i in range(max(1, repeats)):
            if i:
                time.sleep(0.002)
            if not self.send(_dbc.RIG_LOAD_CMD, values):
                raise BusError(f"cannot send RigLoadCmd on {self.channel_info}: "
                               f"{self.last_tx_error}")

    # ---------------------------------------------------------------- engagement
    def engage(self, profile: Profile, speed_rpm: float, timeout_s: float = 10.0,
               spinup_timeout_s: float = 15.0, post_lock_s: float = 0.2,
               speed_tolerance_rpm: Optional[float] = None, clear_faults: bool = True,
               index: int = 1) -> "EngagementResult":
        """One SAE No. 2-style engagement: pressure 0 with the ECU out of its safe state,
        RigCmd SPIN_UP to ``speed_rpm``, wait for SpeedIn, RigCmd COAST, then the pressure
        ``profile`` until ClutchState == LOCKED (or ``timeout_s``), ``post_lock_s`` more of
        recording, pressure back to 0."""
        from .engagement import EngagementRecorder

        if not math.isfinite(speed_rpm) or speed_rpm <= 0:
            raise UsageError(f"engagement speed {speed_rpm:g} rpm must be positive")
        tol = speed_tolerance_rpm if speed_tolerance_rpm is not None else max(5.0, 0.01 * speed_rpm)
        self.open()
        self.wait_status()
        self.set_pressure(0.0)
        if clear_faults:
            self.clear_faults()
        t_ready = time.monotonic()
        ok = self.wait_for(_dbc.STATUS, lambda s: s["SafeState"] == 0
                           and s["FaultCmdTimeout"] == 0, max(2.0, self.status_timeout_s),
                           after_s=t_ready + 3 * self.pressure_period_s)
        if ok is None:
            st = self.status() or {}
            raise NoResponseError(
                "the ECU stays in its safe state despite valid pressure commands (SafeState="
                f"{st.get('SafeState')}, FaultCmdTimeout={st.get('FaultCmdTimeout')}); "
                "check the E2E data IDs / DBC")
        self.rig(RIG_SPIN_UP, speed_rpm)
        reached = self.wait_for(_dbc.SPEEDS, lambda s: abs(s["SpeedIn_rpm"] - speed_rpm) <= tol,
                                spinup_timeout_s, after_s=time.monotonic())
        if reached is None:
            sp = self.latest(_dbc.SPEEDS)
            now = "no Speeds frame" if sp is None else f"now {sp.signals['SpeedIn_rpm']:g} rpm"
            raise NoResponseError(f"input speed did not reach {speed_rpm:g} rpm (+-{tol:g}) "
                                  f"within {spinup_timeout_s:g} s ({now})")
        recorder = EngagementRecorder(self, profile, speed_rpm, index=index)
        try:
            self.add_decoded_listener(recorder.on_decoded)
            self.rig(RIG_COAST, 0.0)
            t_apply = time.monotonic()
            recorder.start(self.apply_profile(profile))
            locked = self.wait_for(_dbc.STATUS, lambda s: s["ClutchState"] == _dbc.CLUTCH_LOCKED,
                                   timeout_s, after_s=t_apply)
            if locked is not None:
                end = time.monotonic() + post_lock_s
                while time.monotonic() < end:
                    self._check_rx()
                    time.sleep(0.01)
        finally:
            self.remove_decoded_listener(recorder.on_decoded)
            if self._rx_error is None and self.bus is not None:
                self.set_pressure(0.0)
        return recorder.result()


from .engagement import EngagementResult  # noqa: E402  (re-export for type hints and users)
