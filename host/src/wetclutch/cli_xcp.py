"""The XCP subcommands of ``wetclutch``: ``cal get|set`` and ``daq`` (see wetclutch.xcp).

add_subcommands(sub, add) registers them on the main parser; the main CLI dispatches through
COMMANDS. The bus options are python-can's, after the subcommand (wetclutch.bus).
"""
from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING, Any, Callable

from .argtypes import output_path, positive
from .errors import UsageError

if TYPE_CHECKING:
    from .xcp import Sample, XcpClient


def xcp_options(p: argparse.ArgumentParser) -> None:
    """The options every XCP session takes (also used by ``engage --daq``)."""
    g = p.add_argument_group("XCP (defaults from the A2L's IF_DATA XCP_ON_CAN)")
    g.add_argument("--a2l", help="the ECU's A2L (default: build/gen/wetclutch.a2l or $WETCLUTCH_A2L)")
    g.add_argument("--xcp-key", type=int, help="the ECU's [xcp] key, to unlock CAL/PAG and DAQ by seed and key")
    g.add_argument("--xcp-cmd-id", type=lambda s: int(s, 0), help="CAN ID master -> ECU (e.g. 0x6F0)")
    g.add_argument("--xcp-res-id", type=lambda s: int(s, 0), help="CAN ID ECU -> master (e.g. 0x6F1)")
    g.add_argument("--xcp-timeout-s", type=positive(float, "--xcp-timeout-s"), default=2.0,
                   help="time to wait for each XCP response (default 2)")


def add_subcommands(sub: Any, add: Callable[..., argparse.ArgumentParser]) -> None:
    c = add("cal", "read or change a parameter of the running ECU over XCP (checked by the ECU: "
                   "a value outside its range or an invalid set is refused and nothing changes)", bus=True)
    c.add_argument("action", choices=("get", "set"))
    c.add_argument("key", nargs="?", help="section.key as in the ECU's INI, e.g. friction.mu0 "
                   "(get without KEY lists every parameter)")
    c.add_argument("value", nargs="?", help="the new value (set): a number, or a name for an enum")
    xcp_options(c)

    d = add("daq", "record ECU signals over XCP DAQ at an ECU event (step = every model step, "
                   "10ms); timestamps are the ECU's model time", bus=True)
    d.add_argument("--signals", required=True,
                   help="comma-separated A2L measurements, e.g. torque_Nm,temp_max_C,ring_temp_C[7]")
    d.add_argument("--event", default="step", help="step (every model step) or 10ms (default step)")
    d.add_argument("--duration-s", type=positive(float, "--duration-s"), required=True)
    d.add_argument("-o", "--out", type=output_path("-o/--out"), required=True,
                   help="output file: .csv, or .mf4 (needs asammdf)")
    xcp_options(d)


def client_from_args(args: argparse.Namespace) -> XcpClient:
    from . import xcp
    from .bus import open_bus_from_args

    a2l = xcp.read_a2l(args.a2l)
    return xcp.XcpClient(a2l, key=args.xcp_key, cmd_id=args.xcp_cmd_id, res_id=args.xcp_res_id,
                         timeout_s=args.xcp_timeout_s, open_bus=lambda: open_bus_from_args(args))


def cmd_cal(args: argparse.Namespace) -> int:
    if args.action == "set" and (args.key is None or args.value is None):
        raise UsageError("cal set needs KEY and VALUE, e.g. cal set friction.mu0 0.13")
    if args.action == "get" and args.value is not None:
        raise UsageError("cal get takes no VALUE")
    client = client_from_args(args)
    with client:
        if args.action == "get":
            names = [args.key] if args.key else list(client.a2l.characteristics)
            for name in names:
                item = client.characteristic(name)
                unit = "" if item.unit in ("-", "") else f" {item.unit}"
                print(f"{name} = {item.show(client.read(item))}{unit}")
            return 0
        item = client.characteristic(args.key)
        value = item.parse(args.value)
        old = client.read(item)
        new = client.set(args.key, value)
        unit = "" if item.unit in ("-", "") else f" {item.unit}"
        print(f"{args.key} = {item.show(new)}{unit} (was {item.show(old)})")
    return 0


def cmd_daq(args: argparse.Namespace) -> int:
    from . import xcp

    names = [s.strip() for s in args.signals.split(",") if s.strip()]
    if not names:
        raise UsageError("--signals: give at least one signal")
    xcp.check_output(args.out)
    client = client_from_args(args)
    with client:
        samples = client.record(names, args.event, args.duration_s)
    xcp.write_samples(args.out, names, samples)
    span = f"{samples[-1].t_s - samples[0].t_s:.3f} s" if samples else "no samples"
    print(f"daq: {len(samples)} samples of {len(names)} signal(s) at event {args.event} ({span}) -> {args.out}",
          file=sys.stderr)
    if not samples:
        from .errors import NoResponseError
        raise NoResponseError("the DAQ list delivered no samples: is the ECU stepping?")
    return 0


COMMANDS = {"cal": cmd_cal, "daq": cmd_daq}


class EngageDaq:
    """``engage --daq``: a DAQ list of the engagement signals at the model step, running from before
    the first apply to after the last lock-up; its samples replace the 10 ms Status values in the
    plot (time 0 = the first step with a non-zero pressure command, which is when the ECU applied
    the profile's first PressureCmd)."""

    def __init__(self, args: argparse.Namespace) -> None:
        from . import xcp

        self.path = args.daq or None
        if self.path is not None:
            xcp.check_output(self.path)
        self.names = list(xcp.ENGAGE_SIGNALS)
        self.client = client_from_args(args)
        self.rec: Any = None
        self.samples: list[Sample] = []

    def start(self) -> None:
        from . import xcp

        self.client.open(daq=True)
        try:
            self.rec = xcp.DaqRecording(self.client, [self.client.a2l.measurement(n) for n in self.names], "step")
            self.rec.start()
        except BaseException:
            self.client.close()
            raise

    def stop(self) -> None:
        if self.rec is None:
            return
        try:
            self.rec.stop()
            self.samples = self.rec.samples()
        finally:
            self.rec = None
            self.client.close()
        if self.path:
            from . import xcp
            xcp.write_samples(self.path, self.names, self.samples)
            print(f"daq: {self.path} ({len(self.samples)} samples at the model step)")

    def series(self) -> dict[str, tuple[list[float], list[float]]]:
        from . import xcp

        cmd = self.names.index("pressure_cmd_kPa")
        t0 = next((s.t_s for s in self.samples if s.values[cmd] > 0.0), None)
        if t0 is None:
            return {}
        return xcp.series(self.names, self.samples, t0)
