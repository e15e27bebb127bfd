"""Exceptions of the wetclutch package. The CLI turns each into one line on stderr."""


class WetclutchError(Exception):
    """A problem the user can act on; ``str(err)`` is a complete one-line explanation."""

    exit_code = 1


class UsageError(WetclutchError):
    """Bad command-line input, a bad profile or an out-of-range command value."""

    exit_code = 2


class BusError(WetclutchError):
    """The CAN interface could not be opened or failed while in use."""

    exit_code = 4


class NoResponseError(WetclutchError):
    """The ECU did not answer (no status frames, did not reach a speed, ...)."""

    exit_code = 5
