"""Engagement series from the offline ECU for trying and checking ``wetclutch fit``: a clutch with
given ("hidden") parameters, one SAE No. 2-style engagement per oil temperature and speed, logged
at every model step like a 1 kHz torque channel, with measurement noise on torque and temperature
and frames dropped at random."""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from ..outfile import open_output
from .common import copy_config, load_config, set_value, write_config
from .sweep import run_offline


@dataclass(frozen=True)
class Engagement:
    oil_C: float
    speed_rpm: float
    pressure_kPa: float
    #: the pack's temperature at the start (None: the oil's), e.g. still warm from an earlier one
    pack_C: float | None = None


def series(oils: Sequence[float], speed_rpm: float = 3000.0, count: int = 5,
           pressure_kPa: Sequence[float] = (500.0, 550.0, 600.0, 650.0, 700.0)) -> list[Engagement]:
    """``count`` engagements cycling through the oil temperatures and the apply pressures."""
    return [Engagement(float(oils[i % len(oils)]), speed_rpm, float(pressure_kPa[i % len(pressure_kPa)]))
            for i in range(count)]


def make_logs(base_ini: str | os.PathLike[str], hidden: Mapping[str, float], engagements: Sequence[Engagement],
              out_dir: str | os.PathLike[str], torque_noise_Nm: float = 1.0, temp_noise_K: float = 0.2,
              drop: float = 0.1, gap_s: float = 0.03, duration_s: float = 1.5, seed: int = 1,
              ecu: str | os.PathLike[str] | None = None) -> list[Path]:
    """One noisy trace per engagement in out_dir (log00.csv, ...): the ECU's trace with Gaussian
    noise on torque_Nm and temp_C, a share ``drop`` of its rows removed at random and one gap of
    ``gap_s`` in the middle of the slip (a burst of lost frames)."""
    rng = np.random.default_rng(seed)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    cfg = load_config(base_ini)
    paths = []
    for i, e in enumerate(engagements):
        c = copy_config(cfg)
        for k, v in hidden.items():
            set_value(c, k, v)
        # oil.temp_C is the ECU's initial pack temperature; the oil's own is the profile's column
        set_value(c, "oil.temp_C", e.oil_C if e.pack_C is None else e.pack_C)
        set_value(c, "rig.speed_in_rpm", e.speed_rpm)
        from .common import Profile

        prof = Profile((0.0, 0.05), (0.0, e.pressure_kPa), "step", (("oil_temp_C", e.oil_C),))
        tr = run_offline(c, prof, duration_s, ecu=ecu)
        n = len(tr["t_s"])
        keep = rng.random(n) >= drop
        keep[0] = True
        slipping = np.flatnonzero(tr["state"] == 1)
        if gap_s > 0 and len(slipping):
            mid = tr["t_s"][slipping[len(slipping) // 2]]
            keep &= ~((tr["t_s"] > mid) & (tr["t_s"] <= mid + gap_s))
        cols = list(tr)
        noisy = {k: np.asarray(v) for k, v in tr.items()}
        noisy["torque_Nm"] = tr["torque_Nm"] + rng.normal(0.0, torque_noise_Nm, n)
        noisy["temp_C"] = tr["temp_C"] + rng.normal(0.0, temp_noise_K, n)
        path = out / f"log{i:02d}.csv"
        with open_output(path) as fh:
            fh.write(",".join(cols) + "\n")
            for j in np.flatnonzero(keep):
                fh.write(",".join(repr(float(noisy[k][j])) for k in cols) + "\n")
        paths.append(path)
    return paths


def hidden_config(base_ini: str | os.PathLike[str], hidden: Mapping[str, float], path: str | os.PathLike[str]) -> None:
    """The base config with the hidden values (to compare a fitted INI with)."""
    c = copy_config(load_config(base_ini))
    for k, v in hidden.items():
        set_value(c, k, v)
    write_config(c, path)
