"""Recording one engagement and summarising it (lock-up time, torque, mu, energy, temperatures)."""
from __future__ import annotations

import math
import threading
from dataclasses import dataclass, field
from typing import Any, Optional

from . import dbc as _dbc
from .protection import E2EStats

RPM_TO_RAD_S = 2.0 * math.pi / 60.0

# Columns of a sample: one per trusted Status frame, other messages zero-order held.
SAMPLE_SIGNALS = (
    "Pressure_kPa",                                   # commanded (host side)
    "PressureAct_kPa", "Force_N", "Torque_Nm", "Slip_rpm", "SpeedIn_rpm", "SpeedOut_rpm",
    "Mu", "ClutchState", "Regime", "TempBulk_C", "TempHot_C", "OilTemp_C", "HeatPower_W",
    "EnergyEngage_kJ",
) + tuple(name for name, _ in _dbc.FAULT_BITS)


@dataclass
class EngagementResult:
    """One engagement. Times are seconds since the pressure profile started (host clock)."""

    index: int
    profile: str
    speed_rpm: float
    locked: bool
    lockup_time_s: Optional[float]
    peak_torque_Nm: float
    mean_torque_Nm: float
    mu_min: float
    mu_max: float
    energy_J: float                 # host integral of Torque * slip speed over the record
                                    # (torque held over each sample interval, speed linear)
    ecu_energy_J: Optional[float]   # the ECU's EnergyEngage at the end
    temp_start_C: Optional[float]
    temp_rise_C: Optional[float]    # max bulk temperature minus the value at the start
    peak_hot_C: Optional[float]     # peak hot-spot temperature
    faults: tuple[str, ...]         # Status fault bits seen set during the record
    e2e: E2EStats                   # Status frames rejected/lost during the record
    samples: dict[str, list[float]] = field(repr=False, default_factory=dict)

    SUMMARY_FIELDS = (
        ("lock-up time", "lockup_time_s", "s"),
        ("peak torque", "peak_torque_Nm", "N m"),
        ("mean torque", "mean_torque_Nm", "N m"),
        ("mu min", "mu_min", "-"),
        ("mu max", "mu_max", "-"),
        ("energy", "energy_J", "J"),
        ("energy (ECU)", "ecu_energy_J", "J"),
        ("temperature rise", "temp_rise_C", "K"),
        ("peak hot-spot temp", "peak_hot_C", "degC"),
    )

    def faults_text(self) -> str:
        parts = list(self.faults)
        if self.e2e.rejected or self.e2e.lost:
            parts.append(f"E2E: {self.e2e.crc_errors} bad CRC, {self.e2e.repeated} repeated, "
                         f"{self.e2e.lost} lost")
        return ", ".join(parts) if parts else "none"

    def as_dict(self) -> dict[str, Any]:
        d = {k: getattr(self, k) for _, k, _ in self.SUMMARY_FIELDS}
        d.update(index=self.index, profile=self.profile, speed_rpm=self.speed_rpm,
                 locked=self.locked, faults=self.faults_text())
        return d


def _fmt(value: Any, digits: int = 3) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if isinstance(value, float):
        return f"{value:.{digits}g}" if abs(value) < 1e4 else f"{value:.0f}"
    return str(value)


def summary_table(result: EngagementResult) -> str:
    rows = [("engagement", f"#{result.index} {result.profile} from {result.speed_rpm:g} rpm", "")]
    for label, key, unit in EngagementResult.SUMMARY_FIELDS:
        value = getattr(result, key)
        if key == "lockup_time_s" and not result.locked:
            rows.append((label, "not locked (timeout)", ""))
            continue
        rows.append((label, _fmt(value, 4), unit))
    rows.append(("faults seen", result.faults_text(), ""))
    w0 = max(len(r[0]) for r in rows)
    return "\n".join(f"{a:<{w0}}  {b} {c}".rstrip() for a, b, c in rows)


SERIES_COLUMNS = (
    ("#", "index", ""), ("lock-up s", "lockup_time_s", ""), ("peak Nm", "peak_torque_Nm", ""),
    ("mean Nm", "mean_torque_Nm", ""), ("mu min", "mu_min", ""), ("mu max", "mu_max", ""),
    ("energy J", "energy_J", ""), ("dT K", "temp_rise_C", ""), ("hot degC", "peak_hot_C", ""),
)


def series_table(results: list[EngagementResult]) -> str:
    header = [c[0] for c in SERIES_COLUMNS] + ["faults"]
    rows = []
    for r in results:
        cells = []
        for _, key, _ in SERIES_COLUMNS:
            v = getattr(r, key)
            cells.append("-" if key == "lockup_time_s" and not r.locked else _fmt(v, 4))
        rows.append(cells + [r.faults_text()])
    widths = [max(len(header[i]), *(len(row[i]) for row in rows)) for i in range(len(header))]
    lines = ["  ".join(h.rjust(w) if i < len(header) - 1 else h
                       for i, (h, w) in enumerate(zip(header, widths)))]
    for row in rows:
        lines.append("  ".join(c.rjust(w) if i < len(row) - 1 else c
                               for i, (c, w) in enumerate(zip(row, widths))))
    return "\n".join(lines)


class EngagementRecorder:
    """Samples the bench at every trusted Status frame while recording."""

    def __init__(self, bench: Any, profile: Any, speed_rpm: float, index: int = 1) -> None:
        self.bench = bench
        self.profile = profile
        self.speed_rpm = speed_rpm
        self.index = index
        self._lock = threading.Lock()
        self._t0: Optional[float] = None
        self._held: dict[str, float] = {}
        self.samples: dict[str, list[float]] = {"t_s": []}
        for name in SAMPLE_SIGNALS:
            self.samples[name] = []
        self._e2e_start = E2EStats()
        self._temp_start: Optional[float] = None

    def start(self, t0: float) -> None:
        with self._lock:
            thermal = self.bench.latest(_dbc.THERMAL)
            self._temp_start = None if thermal is None else thermal.signals["TempBulk_C"]
            for name in (_dbc.SPEEDS, _dbc.THERMAL, _dbc.ENERGY_WEAR):
                latest = self.bench.latest(name)
                if latest is not None:
                    self._held.update(latest.signals)
            self._e2e_start = self.bench.e2e_stats()[_dbc.STATUS]
            self._t0 = t0

    def on_decoded(self, message: str, signals: dict, t_rx_s: float) -> None:
        with self._lock:
            if message != _dbc.STATUS:
                self._held.update(signals)
                return
            if self._t0 is None or t_rx_s < self._t0:
                return
            row = dict(self._held)
            row.update(signals)
            row["Pressure_kPa"] = self.bench.pressure_cmd_kPa
            self.samples["t_s"].append(t_rx_s - self._t0)
            for name in SAMPLE_SIGNALS:
                self.samples[name].append(float(row.get(name, math.nan)))

    def result(self) -> EngagementResult:
        with self._lock:
            e2e = self.bench.e2e_stats()[_dbc.STATUS].minus(self._e2e_start)
            return summarise(self.samples, index=self.index,
                             profile=getattr(self.profile, "name", str(self.profile)),
                             speed_rpm=self.speed_rpm, temp_start_C=self._temp_start, e2e=e2e)


def _finite(values: list[float]) -> list[float]:
    return [v for v in values if math.isfinite(v)]


def summarise(samples: dict[str, list[float]], *, index: int = 1, profile: str = "",
              speed_rpm: float = math.nan, temp_start_C: Optional[float] = None,
              e2e: Optional[E2EStats] = None) -> EngagementResult:
    """The engagement summary from samples (columns ``t_s`` + SAMPLE_SIGNALS)."""
    t = samples.get("t_s", [])
    n = len(t)
    col = {k: samples.get(k, [math.nan] * n) for k in SAMPLE_SIGNALS}
    state = col["ClutchState"]
    lock_i = next((i for i, s in enumerate(state) if s == _dbc.CLUTCH_LOCKED), None)
    end = lock_i if lock_i is not None else n - 1
    torque = col["Torque_Nm"]
    slip_rad_s = [s * RPM_TO_RAD_S for s in col["Slip_rpm"]]

    energy_J = 0.0
    torque_area = 0.0
    slip_time = 0.0
    for i in range(1, n):
        dt = t[i] - t[i - 1]
        # The ECU reports the torque of the step just finished and the speed at its end: hold
        # the torque over the interval, take the speed linear (the model's own Euler scheme).
        power_W = torque[i] * 0.5 * (slip_rad_s[i - 1] + slip_rad_s[i])
        if math.isfinite(power_W):
            energy_J += power_W * dt
        # mean torque over the slipping interval up to lock-up
        if i <= end and state[i - 1] == _dbc.CLUTCH_SLIPPING and math.isfinite(torque[i - 1]):
            torque_area += 0.5 * (torque[i - 1] + torque[i]) * dt
            slip_time += dt
    window = torque[: end + 1] if n else []
    peak = max((abs(x) for x in _finite(window)), default=math.nan)
    mean = torque_area / slip_time if slip_time > 0 else math.nan
    mu_slip = _finite([m for m, s in zip(col["Mu"], state) if s == _dbc.CLUTCH_SLIPPING])
    bulk = _finite(col["TempBulk_C"])
    hot = _finite(col["TempHot_C"])
    if temp_start_C is None and bulk:
        temp_start_C = bulk[0]
    faults = tuple(name for name, _ in _dbc.FAULT_BITS if any(v == 1 for v in col[name]))
    ecu_energy = _finite(col["EnergyEngage_kJ"])
    return EngagementResult(
        index=index, profile=profile, speed_rpm=speed_rpm, locked=lock_i is not None,
        lockup_time_s=t[lock_i] if lock_i is not None else None,
        peak_torque_Nm=peak, mean_torque_Nm=mean,
        mu_min=min(mu_slip, default=math.nan), mu_max=max(mu_slip, default=math.nan),
        energy_J=energy_J,
        ecu_energy_J=ecu_energy[-1] * 1000.0 if ecu_energy else None,
        temp_start_C=temp_start_C,
        temp_rise_C=(max(bulk) - temp_start_C) if bulk and temp_start_C is not None else None,
        peak_hot_C=max(hot) if hot else None,
        faults=faults, e2e=e2e or E2EStats(), samples=samples)
