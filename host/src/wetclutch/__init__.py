"""wetclutch: bench tooling for the wetclutch ECU on python-can, cantools and autosar-e2e.

    import wetclutch
    with wetclutch.Bench(interface="socketcan", channel="vcan0") as bench:
        result = bench.engage(wetclutch.profile.parse("step:800"), speed_rpm=2000)

Importing the package is cheap: python-can, cantools and matplotlib load on first use.
"""
from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

_LAZY = {
    "Bench": ("wetclutch.bench", "Bench"),
    "EngagementResult": ("wetclutch.engagement", "EngagementResult"),
    "summary_table": ("wetclutch.engagement", "summary_table"),
    "series_table": ("wetclutch.engagement", "series_table"),
    "Profile": ("wetclutch.profile", "Profile"),
    "E2EStats": ("wetclutch.protection", "E2EStats"),
    "E2EStatus": ("wetclutch.protection", "E2EStatus"),
    "FrameLogger": ("wetclutch.logio", "FrameLogger"),
    "read_frames": ("wetclutch.logio", "read_frames"),
    "decode_frames": ("wetclutch.decode", "decode_frames"),
    "open_bus": ("wetclutch.bus", "open_bus"),
    "WetclutchError": ("wetclutch.errors", "WetclutchError"),
    "UsageError": ("wetclutch.errors", "UsageError"),
    "BusError": ("wetclutch.errors", "BusError"),
    "NoResponseError": ("wetclutch.errors", "NoResponseError"),
}
_SUBMODULES = ("bench", "bus", "cli", "dbc", "decode", "engagement", "errors", "logio",
               "monitor", "plot", "profile", "protection")

__all__ = sorted(_LAZY) + list(_SUBMODULES)


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        module, attr = _LAZY[name]
        value = getattr(importlib.import_module(module), attr)
        globals()[name] = value
        return value
    if name in _SUBMODULES:
        return importlib.import_module(f"wetclutch.{name}")
    raise AttributeError(f"module 'wetclutch' has no attribute {name!r}")
