"""Command profiles: ``step:KPA``, ``ramp:KPA:SECONDS`` or a CSV file of ``t_s,pressure_kPa``;
the same for a torque target (``step:NM``, ``ramp:NM:SECONDS``, ``t_s,torque_Nm``).

A CSV file means what it means to ``wetclutch-ecu --offline``: each row's value is held
until the next row, so the same file commands the same pressure on the bus and offline.
A ramp rises linearly."""
from __future__ import annotations

import bisect
import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Optional, Sequence

from .argtypes import echo
from .errors import InputError, UsageError

PRESSURE_MIN_kPa = 0.0
PRESSURE_MAX_kPa = 3000.0  # DBC PressureCmd.Pressure_kPa range


def check_pressure(pressure_kPa: float, where: str = "pressure",
                   limits: tuple[float, float] = (PRESSURE_MIN_kPa, PRESSURE_MAX_kPa)) -> float:
    lo, hi = limits
    if not math.isfinite(pressure_kPa) or not lo <= pressure_kPa <= hi:
        raise UsageError(f"{where} {pressure_kPa:g} kPa out of range [{lo:g}, {hi:g}] kPa "
                         "(DBC PressureCmd.Pressure_kPa)")
    return float(pressure_kPa)


@dataclass(frozen=True)
class Quantity:
    """What a profile commands: its CSV column, unit, and the DBC signal that carries it."""

    name: str
    column: str
    unit: str
    message: str
    signal: str

    def limits(self) -> tuple[float, float]:
        """The signal's range in the DBC."""
        from . import dbc as _dbc

        return _dbc.signal_range(_dbc.load().get_message_by_name(self.message), self.signal)

    def check(self, value: float, where: str,
              limits: Optional[tuple[float, float]] = None) -> float:
        if self.name == "pressure":
            return check_pressure(value, where, limits or (PRESSURE_MIN_kPa, PRESSURE_MAX_kPa))
        lo, hi = limits or self.limits()
        if not math.isfinite(value) or not lo <= value <= hi:
            raise UsageError(f"{where} {value:g} {self.unit} out of range [{lo:g}, {hi:g}] "
                             f"{self.unit} (DBC {self.message}.{self.signal})")
        return float(value)


PRESSURE = Quantity("pressure", "pressure_kPa", "kPa", "PressureCmd", "Pressure_kPa")
TORQUE = Quantity("torque", "torque_Nm", "N m", "TorqueCmd", "TorqueTarget_Nm")


class Profile:
    """A commanded value (pressure, or a torque target: ``quantity``) against time since the
    start of the apply, through its points: held from each point to the next (``hold``, as CSV
    rows are) or linear between them.

    0 before the first point, the last value held after the end.
    """

    def __init__(self, times_s: Sequence[float], values: Sequence[float], name: str,
                 hold: bool = False, quantity: Quantity = PRESSURE) -> None:
        if len(times_s) != len(values) or not times_s:
            raise UsageError(f"profile {name}: needs at least one (t_s, {quantity.column}) point")
        self.times_s = tuple(float(t) for t in times_s)
        self.values = tuple(float(p) for p in values)
        self.name = name
        self.hold = hold
        self.quantity = quantity

    @property
    def pressures_kPa(self) -> tuple[float, ...]:
        """The values of a pressure profile (of a torque profile: its targets in N m)."""
        return self.values

    def __call__(self, t_s: float) -> float:
        ts, ps = self.times_s, self.values
        if t_s < ts[0]:
            return 0.0  # nothing commanded before the first point
        if t_s >= ts[-1]:
            return ps[-1]
        i = bisect.bisect_right(ts, t_s)
        t0, t1, p0, p1 = ts[i - 1], ts[i], ps[i - 1], ps[i]
        if self.hold:
            return p0
        return p0 + (p1 - p0) * (t_s - t0) / (t1 - t0)

    @property
    def duration_s(self) -> float:
        return self.times_s[-1]

    @property
    def peak(self) -> float:
        return max(self.values)

    @property
    def peak_kPa(self) -> float:
        return self.peak

    def __repr__(self) -> str:
        return f"Profile({self.name})"


def step(pressure_kPa: float, quantity: Quantity = PRESSURE) -> Profile:
    quantity.check(pressure_kPa, f"step {quantity.name}")
    return Profile([0.0], [pressure_kPa], f"step:{pressure_kPa:g}", quantity=quantity)


def ramp(pressure_kPa: float, ramp_s: float, quantity: Quantity = PRESSURE) -> Profile:
    quantity.check(pressure_kPa, f"ramp {quantity.name}")
    if not math.isfinite(ramp_s) or ramp_s <= 0:
        raise UsageError(f"ramp time {ramp_s:g} s must be positive")
    return Profile([0.0, ramp_s], [0.0, pressure_kPa], f"ramp:{pressure_kPa:g}:{ramp_s:g}",
                   quantity=quantity)


def _number(text: str, where: str, error: type[UsageError] = UsageError) -> float:
    try:
        value = float(text)
    except ValueError:
        raise error(f"{where}: {echo(text.strip())} is not a number") from None
    if not math.isfinite(value):
        raise error(f"{where}: {echo(text.strip())} is not a finite number")
    return value


#: a profile is a short table; a longer file is not one
MAX_PROFILE_BYTES = 16 * 1024 * 1024


def from_csv(path: str | Path, quantity: Quantity = PRESSURE) -> Profile:
    """Reads ``t_s,pressure_kPa`` rows (``t_s,torque_Nm`` for a torque profile; an optional
    header line, ``#`` comments allowed, a UTF-8 byte order mark ignored); each value holds
    until the next row."""
    col = quantity.column
    p = Path(path)
    try:
        if p.is_dir():
            raise InputError(f"cannot read profile {path}: is a directory")
        if p.stat().st_size > MAX_PROFILE_BYTES:
            raise InputError(f"cannot read profile {path}: larger than "
                             f"{MAX_PROFILE_BYTES // (1024 * 1024)} MiB, not a profile table")
        raw = p.read_bytes()
    except OSError as exc:
        raise InputError(f"cannot read profile {path}: {exc.strerror or exc}") from None
    try:
        text = raw.decode("utf-8-sig")   # a BOM (spreadsheet exports) is not part of the header
    except UnicodeDecodeError as exc:
        bad_line = raw[:exc.start].count(b"\n") + 1
        raise InputError(f"profile {path} line {bad_line}: not UTF-8 text (byte "
                         f"0x{raw[exc.start]:02X})") from None
    times: list[float] = []
    pressures: list[float] = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        if "\0" in line:
            raise InputError(f"profile {path} line {lineno}: a NUL byte (binary data, not CSV "
                             "text)")
        row = next(csv.reader([line]), [])
        if not row or not "".join(row).strip() or row[0].lstrip().startswith("#"):
            continue
        where = f"profile {path} line {lineno}"
        if len(row) != 2:
            raise InputError(f"{where}: expected 2 columns t_s,{col}, got {len(row)}")
        if not times and lineno == 1 and not _looks_numeric(row[0]):
            if [c.strip() for c in row] != ["t_s", col]:
                raise InputError(f"{where}: header must be 't_s,{col}', got "
                                 f"{echo(','.join(row))}")
            continue
        t_s = _number(row[0], where, InputError)
        p_kPa = _number(row[1], where, InputError)
        if t_s < 0:
            raise InputError(f"{where}: time {t_s:g} s is negative")
        if times and t_s <= times[-1]:
            raise InputError(f"{where}: time {t_s:g} s does not increase (previous "
                             f"{times[-1]:g} s)")
        try:
            quantity.check(p_kPa, f"{where}: {quantity.name}")
        except UsageError as exc:
            raise InputError(str(exc)) from None
        times.append(t_s)
        pressures.append(p_kPa)
    if not times:
        raise InputError(f"profile {path}: no data rows (expected t_s,{col})")
    return Profile(times, pressures, str(path), hold=True, quantity=quantity)


def _looks_numeric(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


def parse(spec: str, quantity: Quantity = PRESSURE) -> Profile:
    """``step:KPA``, ``ramp:KPA:SECONDS`` or a path to a CSV file (for a torque profile:
    ``step:NM``, ``ramp:NM:SECONDS``, a CSV file of ``t_s,torque_Nm``)."""
    v = "KPA" if quantity is PRESSURE else "NM"
    parts = spec.split(":")
    kind = parts[0].lower()
    if kind == "step":
        if len(parts) != 2:
            raise UsageError(f"bad profile {echo(spec)}: expected step:{v}")
        return step(_number(parts[1], f"profile {echo(spec)}"), quantity)
    if kind == "ramp":
        if len(parts) != 3:
            raise UsageError(f"bad profile {echo(spec)}: expected ramp:{v}:SECONDS")
        where = f"profile {echo(spec)}"
        return ramp(_number(parts[1], where), _number(parts[2], where), quantity)
    if spec.lower().endswith(".csv") or Path(spec).exists():
        return from_csv(spec, quantity)
    raise UsageError(f"bad profile {echo(spec)}: expected step:{v}, ramp:{v}:SECONDS or "
                     "FILE.csv")
