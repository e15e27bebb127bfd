"""AUTOSAR E2E Profile 1 for wetclutch frames, on top of the ``autosar-e2e`` package.

CRC-8 SAE J1850 in byte 0 over the data ID (mode BOTH) and bytes 1..7; the alive counter
counts 0..14 in the low nibble of byte 1. A receiver rejects (and counts) a wrong CRC, a
repeated counter or an invalid counter (15); a counter jump is accepted and the skipped frames
are counted as lost. The counts carry the ECU's names (its DiagRx/DiagRt signals).
"""
from __future__ import annotations

import dataclasses
import enum
import threading

import e2e.p01 as _p01

COUNTER_MODULO = 15  # Profile 1 alive counter 0..14
FRAME_LENGTH = 8


def protect(data: bytes | bytearray, data_id: int, counter: int) -> bytes:
    """Returns ``data`` (8 bytes) with ``counter`` in byte 1's low nibble and the CRC in byte 0."""
    if not 0 <= counter < COUNTER_MODULO:
        raise ValueError(f"E2E counter {counter} outside 0..14")
    buf = bytearray(data)
    if len(buf) != FRAME_LENGTH:
        raise ValueError(f"E2E frame must have {FRAME_LENGTH} bytes, got {len(buf)}")
    buf[1] = (buf[1] & 0xF0) | counter
    _p01.e2e_p01_protect(buf, data_id, data_id_mode=_p01.E2E_P01_DATAID_BOTH,
                         increment_counter=False)
    return bytes(buf)


def crc_ok(data: bytes | bytearray, data_id: int) -> bool:
    """Whether byte 0 is the Profile 1 CRC of the rest, whatever the counter (autosar-e2e's
    own check also fails on counter 15; the ECU tells the two apart, so do we)."""
    buf = bytearray(data)
    _p01.e2e_p01_protect(buf, data_id, data_id_mode=_p01.E2E_P01_DATAID_BOTH,
                         increment_counter=False)
    return buf[0] == data[0]


class E2EStatus(enum.Enum):
    """AUTOSAR Profile 1 receiver states (plus MALFORMED for a frame of the wrong length)."""

    OK = "OK"
    INITIAL = "INITIAL"            # first frame seen, accepted
    OK_SOME_LOST = "OKSOMELOST"    # counter jumped, accepted
    REPEATED = "REPEATED"          # same counter again, rejected
    WRONG_CRC = "WRONGCRC"         # rejected
    BAD_COUNTER = "BADCOUNTER"     # counter 15 under a valid CRC, rejected
    MALFORMED = "MALFORMED"        # wrong length, rejected

    @property
    def accepted(self) -> bool:
        return self in (E2EStatus.OK, E2EStatus.INITIAL, E2EStatus.OK_SOME_LOST)


#: The ECU's names for the same counts (its DiagRx / DiagRt signals in the DBC), so that a bad
#: frame is called the same on both ends: field of E2EStats -> (DBC message, signal).
ECU_COUNTER_NAMES = {
    "crc_errors": ("DiagRx", "CrcErrors"),
    "seq_errors": ("DiagRx", "SeqErrors"),
    "malformed": ("DiagRx", "Malformed"),
    "lost_frames": ("DiagRt", "LostFrames"),
}


@dataclasses.dataclass
class E2EStats:
    """Counts of one receiver since it was created, classified as wetclutch-ecu classifies the
    frames it receives: a wrong CRC is a CrcError whatever the counter says; a repeated counter
    is a SeqError; a wrong length or the invalid counter 15 is Malformed; a counter jump is
    accepted and the skipped counters are LostFrames."""

    ok: int = 0
    crc_errors: int = 0
    seq_errors: int = 0
    malformed: int = 0
    lost_frames: int = 0

    @property
    def rejected(self) -> int:
        return self.crc_errors + self.seq_errors + self.malformed

    def minus(self, other: E2EStats) -> E2EStats:
        return E2EStats(*(getattr(self, f.name) - getattr(other, f.name)
                          for f in dataclasses.fields(self)))

    def text(self) -> str:
        """``CrcErrors 1, SeqErrors 0, Malformed 0, LostFrames 3`` (the ECU's names)."""
        return ", ".join(f"{sig} {getattr(self, field)}"
                         for field, (_, sig) in ECU_COUNTER_NAMES.items())


class E2ESender:
    """Alive counter state of one transmitted message."""

    def __init__(self, data_id: int, first_counter: int = 0) -> None:
        self.data_id = data_id
        self._counter = first_counter % COUNTER_MODULO
        self._lock = threading.Lock()

    def next(self, data: bytes | bytearray) -> bytes:
        with self._lock:
            out = protect(data, self.data_id, self._counter)
            self._counter = (self._counter + 1) % COUNTER_MODULO
            return out

    @property
    def counter(self) -> int:
        """The counter of the next frame."""
        with self._lock:
            return self._counter

    def advance(self, frames: int) -> None:
        """Counts ``frames`` frames sent by someone else (the kernel) with successive counters
        from ``counter`` on."""
        with self._lock:
            self._counter = (self._counter + frames) % COUNTER_MODULO


class E2EReceiver:
    """Profile 1 receiver check of one message (thread-safe)."""

    def __init__(self, data_id: int) -> None:
        self.data_id = data_id
        self.stats = E2EStats()
        self._last: int | None = None
        self._lock = threading.Lock()

    def check(self, data: bytes | bytearray) -> E2EStatus:
        """The frame's state; counts it (the checks in wetclutch-ecu's order: length, CRC,
        counter)."""
        with self._lock:
            if len(data) != FRAME_LENGTH:
                self.stats.malformed += 1
                return E2EStatus.MALFORMED
            if not crc_ok(data, self.data_id):
                self.stats.crc_errors += 1
                return E2EStatus.WRONG_CRC
            counter = data[1] & 0x0F
            if counter >= COUNTER_MODULO:
                self.stats.malformed += 1
                return E2EStatus.BAD_COUNTER
            last, self._last = self._last, counter
            if last is None:
                self.stats.ok += 1
                return E2EStatus.INITIAL
            delta = (counter - last) % COUNTER_MODULO
            if delta == 0:
                self.stats.seq_errors += 1
                return E2EStatus.REPEATED
            self.stats.ok += 1
            if delta == 1:
                return E2EStatus.OK
            self.stats.lost_frames += delta - 1
            return E2EStatus.OK_SOME_LOST

    def snapshot(self) -> E2EStats:
        with self._lock:
            return dataclasses.replace(self.stats)
