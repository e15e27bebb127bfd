"""``wetclutch monitor``: a live table of every DBC message on the bus, like cantools' monitor but
E2E-aware: the measured period against the DBC's ``GenMsgCycleTime``, the E2E state of the last
frame, the latest trusted signals with units (choices by name) and the Status fault bits by name.

Rendered with rich; ``render_text()`` gives the same table as plain text (no terminal needed).

Threads: the per-message timing (``_timing``) is written by the link's receive thread only
(an rx listener) under ``_lock``; the table is built from a copy in the caller's thread.
"""
from __future__ import annotations

import collections
import io
import sys
import threading
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Optional

from . import dbc as _dbc
from .link import BusLink

if TYPE_CHECKING:
    import can
    from rich.console import Console, RenderableType

#: frames per message over which the period is measured
PERIOD_WINDOW = 50
#: a cyclic message whose measured period is off its cycle time by more than this is flagged
PERIOD_TOLERANCE = 0.25
#: ... and one not seen for this many cycle times is stale
STALE_CYCLES = 5.0


@dataclass
class Timing:
    """Reception times (host monotonic) of one message's last frames."""

    count: int = 0
    t_rx_s: collections.deque[float] = field(
        default_factory=lambda: collections.deque(maxlen=PERIOD_WINDOW))

    def period_s(self) -> Optional[float]:
        t = self.t_rx_s
        return (t[-1] - t[0]) / (len(t) - 1) if len(t) >= 2 else None


def value_text(sig: Any, value: float) -> str:
    """A signal value with its unit, or its choice name."""
    if sig.choices and int(value) in sig.choices:
        return f"{sig.choices[int(value)]} ({int(value)})"
    text = f"{value:.6g}"
    return f"{text} {sig.unit}" if sig.unit else text


def faults_line(status: dict[str, float]) -> str:
    active = [f"{name} ({why})" for name, why in _dbc.FAULT_BITS if status.get(name) == 1]
    return "faults: " + (", ".join(active) if active else "none")


class Monitor:
    """The table's data: per-message timing from the link's receive thread."""

    def __init__(self, link: BusLink) -> None:
        self.link = link
        self._by_id = {(m.frame_id, bool(m.is_extended_frame)): m.name for m in link.db.messages}
        self._lock = threading.Lock()
        self._timing: dict[str, Timing] = {}
        link.add_rx_listener(self._on_frame)

    def close(self) -> None:
        self.link.remove_rx_listener(self._on_frame)

    def _on_frame(self, msg: can.Message) -> None:
        name = self._by_id.get((msg.arbitration_id, bool(msg.is_extended_id)))
        if name is None or msg.is_error_frame:
            return
        now = time.monotonic()
        with self._lock:
            t = self._timing.setdefault(name, Timing())
            t.count += 1
            t.t_rx_s.append(now)

    def timing(self) -> dict[str, Timing]:
        with self._lock:
            return {k: Timing(v.count, collections.deque(v.t_rx_s, maxlen=PERIOD_WINDOW))
                    for k, v in self._timing.items()}

    def table(self, now_s: Optional[float] = None) -> RenderableType:
        """The rich renderable: a header, the fault line and one row per message seen; ages
        are against ``now_s`` (default: the moment the timing is read)."""
        from rich.console import Group
        from rich.table import Table
        from rich.text import Text

        link = self.link
        snap = link.snapshot()
        timing = self.timing()
        now_s = time.monotonic() if now_s is None else now_s
        head = Text(f"wetclutch monitor on {link.channel_info}: {link.frames_received} frames, "
                    f"{link.unknown_frames} unknown, {link.rejected_total} rejected by E2E, "
                    f"{link.malformed_frames} malformed, {link.error_frames} error frames")
        status = snap.get(_dbc.STATUS)
        faults = Text(faults_line(status.signals) if status else "faults: (no Status frame yet)",
                      style="bold red" if status and any(
                          status.signals.get(n) == 1 for n, _ in _dbc.FAULT_BITS) else "")
        t = Table(show_lines=False, expand=False, pad_edge=False)
        for col, justify in (("message", "left"), ("id", "right"), ("cycle ms", "right"),
                             ("period ms", "right"), ("frames", "right"), ("age ms", "right"),
                             ("timing", "left"), ("E2E", "left"), ("signals", "left")):
            t.add_column(col, justify=justify)  # type: ignore[arg-type]
        stats = link.e2e_stats()
        for m in link.db.messages:
            tm = timing.get(m.name)
            if tm is None:
                continue
            cycle = _dbc.cycle_time_s(m)
            period = tm.period_s()
            age_s = now_s - tm.t_rx_s[-1]
            verdict, style = _timing_verdict(cycle, period, age_s)
            e2e = ""
            st = link.last_e2e_status(m.name)
            if st is not None:
                counts = stats[m.name]
                e2e = st.value + ("" if not counts.rejected and not counts.lost_frames
                                  else f" ({counts.text()})")
            latest = snap.get(m.name)
            sigs = "-" if latest is None else "  ".join(
                f"{s.name}={value_text(s, latest.signals[s.name])}" for s in m.signals
                if not (s.name.endswith("_CRC") or s.name.endswith("_Counter")))
            t.add_row(m.name, f"0x{m.frame_id:03X}", "event" if cycle is None else
                      f"{cycle * 1e3:g}", "-" if period is None else f"{period * 1e3:.1f}",
                      str(tm.count), f"{age_s * 1e3:.0f}", Text(verdict, style=style),
                      Text(e2e, style="" if st is None or st.accepted else "red"), sigs)
        parts: list[RenderableType] = [head]
        for name, counts in stats.items():
            if counts.ok or counts.rejected:
                parts.append(Text(f"E2E {name}: {counts.ok} ok, {counts.text()}"))
        parts += [faults, t]
        if not timing:
            parts.append(Text("(no frames of the DBC yet)"))
        return Group(*parts)


def _timing_verdict(cycle_s: Optional[float], period_s: Optional[float],
                    age_s: float) -> tuple[str, str]:
    if cycle_s is None:
        return "event", ""
    if age_s > STALE_CYCLES * cycle_s:
        return "STALE", "bold red"
    if period_s is None:
        return "-", ""
    if abs(period_s - cycle_s) > PERIOD_TOLERANCE * cycle_s:
        return "OFF", "yellow"
    return "ok", "green"


def render_text(view: Monitor, width: int = 200, now_s: Optional[float] = None) -> str:
    """The table as plain text (for files, pipes and tests)."""
    from rich.console import Console

    console = Console(record=True, file=io.StringIO(), width=width, color_system=None)
    console.print(view.table(now_s))
    return console.export_text()


def run(view: Monitor, duration_s: Optional[float], interval_s: float,
        console: Optional[Console] = None) -> None:
    """Shows the table, refreshed every ``interval_s``, until ``duration_s`` or Ctrl-C; without
    a terminal, prints it once at the end."""
    from rich.console import Console
    from rich.live import Live

    console = console or Console()
    live = Live(view.table(), console=console, auto_refresh=False) if console.is_terminal \
        else None
    end = None if duration_s is None else time.monotonic() + duration_s
    try:
        if live is not None:
            live.start()
        while end is None or time.monotonic() < end:
            view.link.check()
            if live is not None:
                live.update(view.table(), refresh=True)
            remaining = interval_s if end is None else min(interval_s, end - time.monotonic())
            time.sleep(max(0.0, remaining))
    finally:
        view.close()
        if live is not None:
            live.update(view.table(), refresh=True)
            live.stop()
        else:
            sys.stdout.write(render_text(view, width=max(console.width, 160)))
            sys.stdout.flush()
