"""Decoding logged frames with the DBC (and checking E2E frames as a receiver would)."""
from __future__ import annotations

import collections
import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Optional

from . import dbc as _dbc
from .errors import WetclutchError
from .protection import E2EReceiver

DECODED_HEADER = ("timestamp", "arbitration_id", "message", "e2e")


@dataclass
class Decoded:
    rows: list[dict[str, Any]] = field(default_factory=list)
    unknown: collections.Counter = field(default_factory=collections.Counter)    # id -> count
    malformed: collections.Counter = field(default_factory=collections.Counter)  # name -> count
    rejected: collections.Counter = field(default_factory=collections.Counter)   # (name, status)
    error_frames: int = 0
    frames: int = 0

    def unknown_text(self) -> str:
        return ", ".join(f"0x{i:X} x{n}" for i, n in sorted(self.unknown.items()))


def signal_columns(db) -> list[str]:
    return [s.name for m in db.messages for s in m.signals]


def decode_frames(frames: Iterable[Any], db=None) -> Decoded:
    db = db if db is not None else _dbc.load()
    by_id = {(m.frame_id, bool(m.is_extended_frame)): m for m in db.messages}
    receivers = {m.name: E2EReceiver(did) for m in db.messages
                 if (did := _dbc.e2e_data_id(m)) is not None}
    out = Decoded()
    for msg in frames:
        out.frames += 1
        if msg.is_error_frame:
            out.error_frames += 1
            continue
        m = by_id.get((msg.arbitration_id, bool(msg.is_extended_id)))
        if m is None or msg.is_remote_frame:
            out.unknown[msg.arbitration_id] += 1
            continue
        data = bytes(msg.data)
        status = ""
        if m.name in receivers:
            st = receivers[m.name].check(data)
            status = st.value
            if not st.accepted:
                out.rejected[(m.name, st.value)] += 1
        try:
            signals = m.decode(data, decode_choices=False)
        except Exception:
            out.malformed[m.name] += 1
            continue
        row: dict[str, Any] = {"timestamp": float(msg.timestamp),
                               "arbitration_id": f"0x{msg.arbitration_id:03X}",
                               "message": m.name, "e2e": status}
        row.update(signals)
        out.rows.append(row)
    return out


def write_csv(decoded: Decoded, path: Any, db=None) -> None:
    """Writes the decoded rows (one per frame, a column per DBC signal) to a path or file."""
    db = db if db is not None else _dbc.load()
    columns = list(DECODED_HEADER) + signal_columns(db)

    def write(fh: Any) -> None:
        w = csv.DictWriter(fh, fieldnames=columns, extrasaction="ignore")
        w.writeheader()
        for row in decoded.rows:
            w.writerow({k: (f"{v:.6f}" if k == "timestamp" else v) for k, v in row.items()})

    if hasattr(path, "write"):
        write(path)
        return
    try:
        with open(path, "w", newline="", encoding="utf-8") as fh:
            write(fh)
    except OSError as exc:
        raise WetclutchError(f"cannot write {path}: {exc.strerror or exc}") from None


def format_table(decoded: Decoded, db=None) -> str:
    """One line per frame: time, message, ``signal=value unit`` (choices by name)."""
    db = db if db is not None else _dbc.load()
    lines = []
    t_first = decoded.rows[0]["timestamp"] if decoded.rows else 0.0
    for row in decoded.rows:
        m = db.get_message_by_name(row["message"])
        parts = []
        for s in m.signals:
            v = row[s.name]
            if s.choices and int(v) in s.choices:
                text = str(s.choices[int(v)])
            else:
                text = f"{v:g}" + (f" {s.unit}" if s.unit else "")
            parts.append(f"{s.name}={text}")
        e2e = f" [{row['e2e']}]" if row["e2e"] not in ("", "OK", "INITIAL") else ""
        lines.append(f"{row['timestamp'] - t_first:10.4f}  {row['arbitration_id']:>5}  "
                     f"{row['message']:<11}{e2e} " + " ".join(parts))
    return "\n".join(lines)


def is_decoded_csv(path: str | Path) -> bool:
    try:
        with open(path, encoding="utf-8", errors="replace") as fh:
            first = fh.readline().strip()
    except OSError:
        return False
    return first.split(",")[: len(DECODED_HEADER)] == list(DECODED_HEADER)


def read_decoded_csv(path: str | Path) -> list[dict[str, Any]]:
    rows = []
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            for lineno, raw in enumerate(csv.DictReader(fh), start=2):
                row: dict[str, Any] = {}
                for k, v in raw.items():
                    if k in ("arbitration_id", "message", "e2e"):
                        row[k] = v
                    elif v not in (None, ""):
                        try:
                            row[k] = float(v)
                        except ValueError:
                            raise WetclutchError(f"cannot read {path} line {lineno}: column {k} "
                                                 f"value {v!r} is not a number") from None
                rows.append(row)
    except OSError as exc:
        raise WetclutchError(f"cannot read {path}: {exc.strerror or exc}") from None
    return rows


def series(rows: Iterable[dict[str, Any]], t0: Optional[float] = None
           ) -> dict[str, tuple[list[float], list[float]]]:
    """signal -> (time since the first frame in s, values), trusted frames only."""
    out: dict[str, tuple[list[float], list[float]]] = {}
    rows = list(rows)
    if t0 is None:
        t0 = rows[0]["timestamp"] if rows else 0.0
    for row in rows:
        if row.get("e2e") not in (None, "", "OK", "INITIAL", "OKSOMELOST"):
            continue
        t = row["timestamp"] - t0
        for k, v in row.items():
            if k in DECODED_HEADER or not isinstance(v, (int, float)) or not math.isfinite(v):
                continue
            ts, vs = out.setdefault(k, ([], []))
            ts.append(t)
            vs.append(float(v))
    return out
