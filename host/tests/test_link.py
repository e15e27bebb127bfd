"""BusLink.send against a bus that refuses frames: a full transmit queue (ENOBUFS, by errno,
however python-can wraps it) is retried, anything else is counted as a failure."""
import errno

import can
import pytest

from wetclutch.link import BusLink, is_no_buffer_space


class RefusingBus(can.BusABC):
    """Raises the given errors on the first sends, then accepts."""

    def __init__(self, errors):
        super().__init__(channel="refusing")
        self.errors = list(errors)
        self.sent = []

    def send(self, msg, timeout=None):
        if self.errors:
            raise self.errors.pop(0)
        self.sent.append(msg)

    def _recv_internal(self, timeout):
        return None, False


def enobufs_os():
    return OSError(errno.ENOBUFS, "No buffer space available")


def enobufs_can():
    # python-can's socketcan interface: CanOperationError(message, error_code=errno)
    return can.CanOperationError("Failed to transmit: No buffer space available", errno.ENOBUFS)


def enobufs_wrapped():
    try:
        try:
            raise enobufs_os()
        except OSError as inner:
            raise can.CanOperationError("Failed to transmit") from inner
    except can.CanOperationError as outer:
        return outer


@pytest.mark.parametrize("make", [enobufs_os, enobufs_can, enobufs_wrapped])
def test_a_full_queue_is_retried(make):
    assert is_no_buffer_space(make())
    bus = RefusingBus([make(), make()])
    link = BusLink(bus, own_bus=True)
    assert link.send(link.encode("RigCmd", {"RigMode": 1}))
    assert (len(bus.sent), link.frames_sent, link.tx_failures) == (1, 1, 0)
    link.close()


def test_other_errors_and_a_queue_that_stays_full_fail():
    assert not is_no_buffer_space(can.CanOperationError("Failed to transmit", errno.EPERM))
    assert not is_no_buffer_space(can.CanOperationError("Failed to transmit: 105 frames"))
    bus = RefusingBus([can.CanOperationError("Failed to transmit", errno.EPERM)]
                      + [enobufs_can() for _ in range(4)])
    link = BusLink(bus, own_bus=True)
    msg = link.encode("RigCmd", {"RigMode": 1})
    assert not link.send(msg)                  # EPERM: no retry
    assert not link.send(msg)                  # ENOBUFS four times: given up
    assert (bus.sent, link.frames_sent, link.tx_failures) == ([], 0, 2)
    assert is_no_buffer_space(link.last_tx_error)
    link.close()
