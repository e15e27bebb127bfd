"""Pressure profiles: ``step:KPA``, ``ramp:KPA:SECONDS`` or a CSV file of ``t_s,pressure_kPa``.

A CSV file means what it means to ``wetclutch-ecu --offline``: each row's pressure is held
until the next row, so the same file commands the same pressure on the bus and offline.
A ramp rises linearly."""
from __future__ import annotations

import bisect
import csv
import math
from pathlib import Path
from typing import Sequence

from .errors import UsageError

PRESSURE_MIN_kPa = 0.0
PRESSURE_MAX_kPa = 3000.0  # DBC PressureCmd.Pressure_kPa range


def check_pressure(pressure_kPa: float, where: str = "pressure",
                   limits: tuple[float, float] = (PRESSURE_MIN_kPa, PRESSURE_MAX_kPa)) -> float:
    lo, hi = limits
    if not math.isfinite(pressure_kPa) or not lo <= pressure_kPa <= hi:
        raise UsageError(f"{where} {pressure_kPa:g} kPa out of range [{lo:g}, {hi:g}] kPa "
                         "(DBC PressureCmd.Pressure_kPa)")
    return float(pressure_kPa)


class Profile:
    """Pressure against time since the start of the apply, through its points: held from
    each point to the next (``hold``, as CSV rows are) or linear between them.

    0 before the first point, the last value held after the end.
    """

    def __init__(self, times_s: Sequence[float], pressures_kPa: Sequence[float], name: str,
                 hold: bool = False) -> None:
        if len(times_s) != len(pressures_kPa) or not times_s:
            raise UsageError(f"profile {name}: needs at least one (t_s, pressure_kPa) point")
        self.times_s = tuple(float(t) for t in times_s)
        self.pressures_kPa = tuple(float(p) for p in pressures_kPa)
        self.name = name
        self.hold = hold

    def __call__(self, t_s: float) -> float:
        ts, ps = self.times_s, self.pressures_kPa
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
    def peak_kPa(self) -> float:
        return max(self.pressures_kPa)

    def __repr__(self) -> str:
        return f"Profile({self.name})"


def step(pressure_kPa: float) -> Profile:
    check_pressure(pressure_kPa, "step pressure")
    return Profile([0.0], [pressure_kPa], f"step:{pressure_kPa:g}")


def ramp(pressure_kPa: float, ramp_s: float) -> Profile:
    check_pressure(pressure_kPa, "ramp pressure")
    if not math.isfinite(ramp_s) or ramp_s <= 0:
        raise UsageError(f"ramp time {ramp_s:g} s must be positive")
    return Profile([0.0, ramp_s], [0.0, pressure_kPa], f"ramp:{pressure_kPa:g}:{ramp_s:g}")


def _number(text: str, where: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise UsageError(f"{where}: {text.strip()!r} is not a number") from None
    if not math.isfinite(value):
        raise UsageError(f"{where}: {text.strip()!r} is not a finite number")
    return value


def from_csv(path: str | Path) -> Profile:
    """Reads ``t_s,pressure_kPa`` rows (an optional header line, ``#`` comments allowed);
    each pressure holds until the next row."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise UsageError(f"cannot read profile {path}: {getattr(exc, 'strerror', None) or exc}") from None
    times: list[float] = []
    pressures: list[float] = []
    for lineno, row in enumerate(csv.reader(text.splitlines()), start=1):
        if not row or not "".join(row).strip() or row[0].lstrip().startswith("#"):
            continue
        where = f"profile {path} line {lineno}"
        if len(row) != 2:
            raise UsageError(f"{where}: expected 2 columns t_s,pressure_kPa, got {len(row)}")
        if not times and lineno == 1 and not _looks_numeric(row[0]):
            if [c.strip() for c in row] != ["t_s", "pressure_kPa"]:
                raise UsageError(f"{where}: header must be 't_s,pressure_kPa', got {','.join(row)!r}")
            continue
        t_s, p_kPa = _number(row[0], where), _number(row[1], where)
        if t_s < 0:
            raise UsageError(f"{where}: time {t_s:g} s is negative")
        if times and t_s <= times[-1]:
            raise UsageError(f"{where}: time {t_s:g} s does not increase (previous {times[-1]:g} s)")
        check_pressure(p_kPa, f"{where}: pressure")
        times.append(t_s)
        pressures.append(p_kPa)
    if not times:
        raise UsageError(f"profile {path}: no data rows (expected t_s,pressure_kPa)")
    return Profile(times, pressures, str(path), hold=True)


def _looks_numeric(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


def parse(spec: str) -> Profile:
    """``step:KPA``, ``ramp:KPA:SECONDS`` or a path to a CSV file."""
    parts = spec.split(":")
    kind = parts[0].lower()
    if kind == "step":
        if len(parts) != 2:
            raise UsageError(f"bad profile {spec!r}: expected step:KPA")
        return step(_number(parts[1], f"profile {spec!r}"))
    if kind == "ramp":
        if len(parts) != 3:
            raise UsageError(f"bad profile {spec!r}: expected ramp:KPA:SECONDS")
        return ramp(_number(parts[1], f"profile {spec!r}"), _number(parts[2], f"profile {spec!r}"))
    if spec.lower().endswith(".csv") or Path(spec).exists():
        return from_csv(spec)
    raise UsageError(f"bad profile {spec!r}: expected step:KPA, ramp:KPA:SECONDS or FILE.csv")
