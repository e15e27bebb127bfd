"""Reading offline-ECU traces (``wetclutch-ecu --offline ... --out TRACE.csv``) and summarising an
engagement into the figures a sweep reports."""
from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass

import numpy as np

from .common import StudyError

#: ClutchState values (dbc/wetclutch.dbc value table; the trace may hold the number or the name).
STATE_CODES = {"OPEN": 0, "SLIPPING": 1, "LOCKED": 2}

REQUIRED_COLUMNS = ("t_s", "pressure_kPa", "force_N", "state", "speed_in_rpm", "speed_out_rpm",
                    "slip_rpm", "mu", "torque_Nm", "heat_W", "energy_J", "temp_C", "temp_max_C")


def read_trace(path: str | os.PathLike[str]) -> dict[str, np.ndarray]:
    """All columns of a trace as float arrays (the state column as its numeric code)."""
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.reader(fh)
        try:
            header = [h.strip() for h in next(reader)]
        except StopIteration:
            raise StudyError(f"trace {path} is empty") from None
        rows = [r for r in reader if r]
    missing = [c for c in REQUIRED_COLUMNS if c not in header]
    if missing:
        raise StudyError(f"trace {path} lacks columns {', '.join(missing)}")
    if not rows:
        raise StudyError(f"trace {path} has no data rows")
    out: dict[str, np.ndarray] = {}
    for j, name in enumerate(header):
        col = [r[j].strip() if j < len(r) else "" for r in rows]
        if name == "state":
            out[name] = np.array([STATE_CODES.get(v.upper(), None) if not _isnum(v) else float(v)
                                  for v in col], dtype=float)
            continue
        try:
            out[name] = np.array([float(v) for v in col])
        except ValueError:
            out[name] = np.array(col, dtype=object)
    return out


def _isnum(s: str) -> bool:
    try:
        float(s)
        return True
    except ValueError:
        return False


@dataclass(frozen=True)
class EngagementSummary:
    lockup_time_s: float      # lock-up instant (nan if it never locks), see summarise()
    peak_torque_Nm: float     # max |torque|
    mean_mu: float            # mean mu while SLIPPING
    peak_heat_W: float        # max heat power
    energy_J: float           # energy at the end of the trace
    temp_rise_C: float        # max bulk temperature minus the initial one
    hotspot_rise_C: float     # max hot-spot temperature minus the initial bulk one
    final_temp_C: float
    duration_s: float

    def as_dict(self) -> dict[str, float]:
        return dict(self.__dict__)


METRICS = ("lockup_time_s", "peak_torque_Nm", "mean_mu", "peak_heat_W", "energy_J",
           "temp_rise_C", "hotspot_rise_C", "final_temp_C", "duration_s")


def summarise(tr: dict[str, np.ndarray]) -> EngagementSummary:
    t = tr["t_s"]
    state = tr["state"]
    locked = np.nonzero(state == STATE_CODES["LOCKED"])[0]
    slipping = state == STATE_CODES["SLIPPING"]
    # a lock-up is the first LOCKED row after the clutch has been slipping; the instant itself
    # lies between that row and the previous one, where the slip reaches zero: extrapolate the
    # slip of the last two slipping rows linearly (exact for a constant torque, which is what
    # the library holds over a step), capped to that interval
    lock_t = math.nan
    if slipping.any():
        first_slip = int(np.argmax(slipping))
        after = locked[locked > first_slip]
        if after.size:
            k = int(after[0])
            lock_t = float(t[k])
            if k >= 2 and slipping[k - 1] and slipping[k - 2]:
                s1, s2 = abs(float(tr["slip_rpm"][k - 1])), abs(float(tr["slip_rpm"][k - 2]))
                rate = (s2 - s1) / float(t[k - 1] - t[k - 2])
                if rate > 0:
                    lock_t = min(lock_t, float(t[k - 1]) + s1 / rate)
    t0_C = float(tr["temp_C"][0])
    return EngagementSummary(
        lockup_time_s=lock_t,
        peak_torque_Nm=float(np.max(np.abs(tr["torque_Nm"]))),
        mean_mu=float(np.mean(tr["mu"][slipping])) if slipping.any() else math.nan,
        peak_heat_W=float(np.max(tr["heat_W"])),
        energy_J=float(tr["energy_J"][-1]),
        temp_rise_C=float(np.max(tr["temp_C"]) - t0_C),
        hotspot_rise_C=float(np.max(tr["temp_max_C"]) - t0_C),
        final_temp_C=float(tr["temp_C"][-1]),
        duration_s=float(t[-1]),
    )
