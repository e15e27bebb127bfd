"""Opening a python-can bus the way python-can users expect, with errors that say what to do.

``interface``/``channel`` left as None are resolved by python-can itself
(``can.util.load_config``: ~/.canrc or can.ini, CAN_INTERFACE/CAN_CHANNEL/CAN_BITRATE).
"""
from __future__ import annotations

import errno
import socket
import threading
import time
from typing import Any, Optional

from .errors import BusError, UsageError

SOCKETCAND_DEFAULT_PORT = 29536
DEFAULT_CONNECT_TIMEOUT_S = 5.0
NO_INTERFACE = ("no CAN interface given: pass -i/--interface and -c/--channel "
                "(e.g. -i socketcan -c vcan0), or set CAN_INTERFACE/CAN_CHANNEL or ~/.canrc")


def vcan_hint(channel: Optional[str]) -> str:
    ch = channel or "vcan0"
    return (f"create a virtual CAN bus with: sudo modprobe vcan && "
            f"sudo ip link add dev {ch} type vcan && sudo ip link set up {ch}")


def resolve_config(interface: Optional[str], channel: Optional[str]) -> dict[str, Any]:
    """python-can's own resolution of interface/channel/bitrate (explicit values win)."""
    import can

    given = {k: v for k, v in (("interface", interface), ("channel", channel)) if v is not None}
    try:
        cfg = can.util.load_config(config=given)
    except can.CanInterfaceNotImplementedError as exc:
        if interface is None and '"None"' in str(exc):
            raise UsageError(NO_INTERFACE) from None
        raise UsageError(f"unknown python-can interface: {exc}") from None
    except Exception as exc:  # a malformed ~/.canrc, for instance
        raise UsageError(f"cannot read python-can configuration: {exc}") from None
    if not cfg.get("interface"):
        raise UsageError(NO_INTERFACE)
    return cfg


def _wait_for_tcp(host: str, port: int, timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    last: Exception | None = None
    while True:
        remaining = deadline - time.monotonic()
        if remaining <= 0:
            break
        try:
            with socket.create_connection((host, port), timeout=max(0.05, remaining)):
                return
        except OSError as exc:
            last = exc
            time.sleep(min(0.1, max(0.0, deadline - time.monotonic())))
    raise BusError(
        f"cannot connect to socketcand at {host}:{port} within {timeout_s:g} s ({last}); "
        f"is wetclutch-ecu running with --bus socketcand:{host}:{port}?")


def _explain_os_error(iface: str, channel: Optional[str], exc: OSError) -> str:
    code = exc.errno
    if iface == "socketcan":
        if code == errno.EAFNOSUPPORT:
            return ("this kernel has no SocketCAN support (AF_CAN: address family not supported); "
                    "on a CAN-capable Linux " + vcan_hint(channel))
        if code in (errno.ENODEV, errno.ENXIO):
            return f"no CAN network interface {channel!r}: " + vcan_hint(channel)
        if code == errno.ENETDOWN:
            return f"CAN interface {channel!r} is down: sudo ip link set up {channel}"
    return f"cannot open {iface} channel {channel!r}: {exc}"


def open_bus(interface: Optional[str] = None, channel: Optional[str] = None,
             bitrate: Optional[int] = None, host: Optional[str] = None,
             port: Optional[int] = None,
             connect_timeout_s: float = DEFAULT_CONNECT_TIMEOUT_S, **kwargs: Any):
    """Opens ``can.Bus``; raises BusError/UsageError with a one-line, actionable message."""
    import can

    cfg = resolve_config(interface, channel)
    iface = str(cfg["interface"])
    chan = cfg.get("channel")
    bus_kwargs: dict[str, Any] = dict(kwargs)
    if bitrate is not None:
        if bitrate <= 0:
            raise UsageError(f"bitrate {bitrate} must be positive")
        bus_kwargs["bitrate"] = bitrate
    if iface == "socketcand":
        host = host or str(cfg.get("host") or "127.0.0.1")
        port = int(port or cfg.get("port") or SOCKETCAND_DEFAULT_PORT)
        if not chan:
            raise UsageError("socketcand needs the CAN channel served by the daemon: -c vcan0")
        bus_kwargs["host"], bus_kwargs["port"] = host, port
        _wait_for_tcp(host, port, connect_timeout_s)
        import logging
        quiet = logging.getLogger("can.socketcand")
        if quiet.level == logging.NOTSET:  # it warns on every frame split across TCP segments
            quiet.setLevel(logging.ERROR)
    elif host is not None or port is not None:
        raise UsageError(f"--host/--port apply to -i socketcand only (interface is {iface})")
    if iface == "socketcan" and not chan:
        raise UsageError("socketcan needs a channel: -c vcan0 (" + vcan_hint(None) + ")")

    for attempt in range(3):
        result: dict[str, Any] = {}

        def _open() -> None:
            try:
                result["bus"] = can.Bus(interface=iface, channel=chan, **bus_kwargs)
            except BaseException as exc:  # handed to the caller's thread
                result["exc"] = exc

        # Some clients (socketcand's handshake) block without a timeout: open in a worker.
        worker = threading.Thread(target=_open, name="wetclutch-open-bus", daemon=True)
        worker.start()
        worker.join(connect_timeout_s + 2.0)
        if worker.is_alive():
            raise BusError(f"opening {iface} channel {chan!r} did not finish within "
                           f"{connect_timeout_s + 2.0:g} s (no handshake from the server?)")
        exc = result.get("exc")
        if exc is None:
            return result["bus"]
        # python-can's socketcand client compares one recv() to exactly "< ok >"; a frame in
        # the same TCP segment fails the handshake although the server is fine: try again
        if not (iface == "socketcand" and isinstance(exc, can.CanError)
                and "Expected '<" in str(exc)) or attempt == 2:
            break
        time.sleep(0.1)
    if isinstance(exc, can.CanInterfaceNotImplementedError):
        raise UsageError(f"python-can interface {iface!r} is not available: {exc}") from None
    if isinstance(exc, OSError):
        raise BusError(_explain_os_error(iface, chan, exc)) from None
    cause = exc.__cause__ if isinstance(exc.__cause__, OSError) else None
    if cause is not None:
        raise BusError(_explain_os_error(iface, chan, cause)) from None
    if isinstance(exc, (can.CanError, ValueError, TypeError)):
        raise BusError(f"cannot open {iface} channel {chan!r}: {exc}") from None
    raise exc
