"""``python -m wetclutch``: the ``wetclutch`` command."""
import sys

from .cli import main

sys.exit(main())
