"""``python -m wetclutch``: the ``wetclutch`` command."""
from .cli import run

run()
