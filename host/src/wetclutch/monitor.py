"""A live decoded view: the latest value of every signal, fault bits spelled out."""
from __future__ import annotations

import time
from typing import Any

from . import dbc as _dbc


def _value_text(sig: Any, value: float) -> str:
    if sig.choices and int(value) in sig.choices:
        return f"{sig.choices[int(value)]} ({int(value)})"
    text = f"{value:.6g}"
    return f"{text} {sig.unit}" if sig.unit else text


def faults_line(status: dict[str, float]) -> str:
    active = [f"{name} ({why})" for name, why in _dbc.FAULT_BITS if status.get(name) == 1]
    return "faults: " + (", ".join(active) if active else "none")


def render(bench: Any, now_s: float | None = None) -> str:
    """A text screen of the bench's latest trusted frames and its receive counters."""
    now_s = time.monotonic() if now_s is None else now_s
    snap = bench.snapshot()
    lines = [f"wetclutch monitor on {bench.channel_info}: {bench.frames_received} frames received, "
             f"{bench.unknown_frames} unknown, {bench.rejected_total} rejected by E2E, "
             f"{bench.malformed_frames} malformed"]
    for name, st in bench.e2e_stats().items():
        if st.ok or st.rejected:
            lines.append(f"  E2E {name}: {st.ok} ok, {st.crc_errors} bad CRC, {st.repeated} "
                         f"repeated, {st.bad_counter} bad counter, {st.lost} lost")
    status = snap.get(_dbc.STATUS)
    lines.append(faults_line(status.signals) if status else "faults: (no Status frame yet)")
    for m in bench.db.messages:
        latest = snap.get(m.name)
        if latest is None:
            continue
        age_ms = (now_s - latest.t_rx_s) * 1000.0
        lines.append(f"{m.name} (0x{m.frame_id:03X}, {age_ms:.0f} ms ago)")
        for sig in m.signals:
            if sig.name.endswith("_CRC") or sig.name.endswith("_Counter"):
                continue
            lines.append(f"  {sig.name:<20} {_value_text(sig, latest.signals[sig.name])}")
    if len(snap) == 0:
        lines.append("(no frames decoded yet)")
    return "\n".join(lines)
