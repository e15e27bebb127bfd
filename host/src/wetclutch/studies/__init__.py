"""Parameter studies on the wetclutch model: sweeps over the offline ECU (``sweep``), the paper's
iterative steady-state method (``steady``) and mu-v curves (``stribeck``), the latter two calling
the real C library through ctypes (``clib``). CLI hook: :func:`wetclutch.studies.cli.add_subcommands`.
"""
from .common import StudyError

__all__ = ["StudyError"]
