"""``python -m wetclutch.studies ARGS``: the same as ``wetclutch ARGS``."""
from ..cli import run

run()
