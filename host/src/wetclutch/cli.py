"""The ``wetclutch`` command line: one subcommand per task; the subcommands that use a bus take
python-can's own bus options (see wetclutch.bus).

Every error is one line on stderr (``--debug`` adds the traceback) and an exit code from
wetclutch.errors.EXIT_CODES; never a traceback by default.
"""
from __future__ import annotations

import argparse
import logging
import signal
import sys
import threading
import time
import traceback
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, NoReturn, Optional, Sequence

from . import argtypes
from . import cli_xcp as _xcp
from .argtypes import finite, output_path, positive
from .errors import (
    EXIT_BROKEN_PIPE,
    EXIT_FAILED,
    EXIT_INTERNAL,
    EXIT_INTERRUPTED,
    EXIT_OK,
    InputError,
    UsageError,
    WetclutchError,
)
from .outfile import open_output

if TYPE_CHECKING:
    from .bench import Bench
    from .commands import ClutchCommand
    from .engagement import EngagementResult

PROG = "wetclutch"
EXAMPLES = """examples:
  wetclutch engage -i socketcan -c vcan0 --profile step:800 --speed-rpm 2000 --log run.blf --plot run.png
  wetclutch monitor -i socketcand -c vcan0 --bus-kwargs host=127.0.0.1 port=29536 --duration-s 2
  wetclutch send -i socketcan -c vcan0 --pressure-kPa 300           (until Ctrl-C)
  wetclutch log -i socketcan -c vcan0 -o run.asc                    (until Ctrl-C)
  wetclutch decode run.blf -o run.csv ; wetclutch plot run.csv -o run.svg
  wetclutch steady --config firmware_sim/config/default.ini --slip-rpm 100 --pressure-kPa 300
  wetclutch cal set friction.mu0 0.13 -i socketcan -c vcan0
  wetclutch daq -i socketcan -c vcan0 --signals torque_Nm,temp_max_C --duration-s 2 -o run.csv
"""

BUS_COMMANDS = ("engage", "send", "log", "monitor", "cal", "daq")
DEFAULT_PROFILE = "step:1000"
ADAPT_MODES = ("learn", "freeze", "reset")   # TorqueCmd AdaptMode (the DBC's value names)
STUDY_COMMANDS = ("sweep", "fit", "steady", "stribeck")  # wetclutch.studies (imports numpy)


class _Parser(argparse.ArgumentParser):
    """One spelling per option (no abbreviations) and one-line errors."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> NoReturn:  # one line, exit 2 (argparse prints usage too)
        prefix = "unrecognized arguments: "
        if message.startswith(prefix):
            message += _suggestion(self, message[len(prefix):].split())
        self.exit(2, f"{self.prog}: error: {argtypes.printable(message)}\n")


def _option_strings(parser: argparse.ArgumentParser) -> set[str]:
    """Every option string of ``parser`` and its subcommands."""
    out: set[str] = set()
    for action in parser._actions:
        out.update(action.option_strings)
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                out |= _option_strings(sub)
    return out


def _suggestion(parser: argparse.ArgumentParser, unknown: list[str]) -> str:
    import difflib

    known = sorted(_option_strings(parser))
    hints = []
    for arg in unknown:
        if arg.startswith("--"):
            close = difflib.get_close_matches(arg.split("=", 1)[0], known, n=1, cutoff=0.6)
            if close:
                hints.append(f"{arg.split('=', 1)[0]} -> {close[0]}")
    return f" (did you mean: {', '.join(hints)}?)" if hints else ""


def _adapt_option(sp: argparse.ArgumentParser) -> None:
    sp.add_argument("--adapt", choices=ADAPT_MODES, default=None,
                    help="TorqueCmd AdaptMode: learn (adapt the friction scale and kiss point "
                         "while slipping; the default), freeze (keep them), reset (back to the "
                         "model's, then learn); torque commands only")


def _add_study_commands(sub: Any) -> None:
    try:
        from .studies.cli import add_subcommands
    except ImportError:  # numpy or scipy missing: the other commands still work
        return
    add_subcommands(sub)


def build_parser(with_studies: bool = True) -> argparse.ArgumentParser:
    from . import __version__
    from .bus import add_bus_arguments

    p = _Parser(prog=PROG, description="Bench tooling for the wetclutch ECU over python-can.",
                epilog=EXAMPLES, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    p.add_argument("--dbc", help="DBC file (default: the package's wetclutch.dbc or $WETCLUTCH_DBC)")
    p.add_argument("-v", "--verbose", action="count", default=0, help="log more (repeatable)")
    p.add_argument("--debug", action="store_true", help="show the traceback of an error")
    sub = p.add_subparsers(dest="command", metavar="SUBCOMMAND", parser_class=_Parser)
    sub.required = True

    def add(name: str, help_text: str, bus: bool = False) -> argparse.ArgumentParser:
        sp: argparse.ArgumentParser = sub.add_parser(name, help=help_text, description=help_text)
        if bus:
            add_bus_arguments(sp)
        return sp

    out = output_path
    e = add("engage", "SAE No. 2-style engagement test(s): spin up, coast, apply pressure "
                      "until lock-up; summary table, log and plot", bus=True)
    e.add_argument("--status-timeout-s", type=positive(float, "--status-timeout-s"),
                   default=2.0, help="time to wait for the first ECU Status frame (default 2)")
    e.add_argument("--config", help="the ECU's config INI: default --speed-rpm from [rig] "
                   "speed_in_rpm, pressure limit, 1/2 J w^2 check, mu-v plot in m/s")
    eg = e.add_mutually_exclusive_group()
    eg.add_argument("--profile",
                    help="step:KPA, ramp:KPA:SECONDS (linear) or FILE.csv of t_s,pressure_kPa "
                         "(each row held until the next, as wetclutch-ecu --offline does; "
                         f"default {DEFAULT_PROFILE})")
    eg.add_argument("--torque-profile",
                    help="step:NM, ramp:NM:SECONDS (linear) or FILE.csv of t_s,torque_Nm (rows "
                         "held): TorqueCmd from the apply on, turned into pressure by the ECU's "
                         "inverse model, instead of a pressure profile")
    _adapt_option(e)
    e.add_argument("--speed-rpm", type=positive(float, "--speed-rpm"),
                   help="input speed before the apply")
    e.add_argument("--timeout-s", type=positive(float, "--timeout-s"), default=10.0,
                   help="per engagement, from the apply to lock-up (default 10)")
    e.add_argument("--spinup-timeout-s", type=positive(float, "--spinup-timeout-s"),
                   default=15.0, help="to reach --speed-rpm (default 15)")
    e.add_argument("--post-lock-s", type=positive(float, "--post-lock-s", True), default=0.2,
                   help="recording after lock-up (default 0.2)")
    e.add_argument("--repeat", type=positive(int, "--repeat"), default=1,
                   help="number of engagements in the series (default 1)")
    e.add_argument("--pause-s", type=positive(float, "--pause-s", True), default=0.5,
                   help="released time between engagements (default 0.5)")
    e.add_argument("--log", type=out("--log"),
                   help="log file of all frames; the suffix picks the format")
    e.add_argument("--plot", type=out("--plot"), help="plot file (.png, .svg, .pdf)")
    e.add_argument("--results", type=out("--results"),
                   help="CSV file of the per-engagement summary")
    e.add_argument("--no-clear-faults", action="store_true",
                   help="do not set ClearFaults before the first engagement")
    e.add_argument("--daq", nargs="?", const="", metavar="FILE",
                   help="also record the engagement over XCP DAQ at the model step (the plot then "
                        "uses it); FILE (.csv/.mf4) keeps the samples")
    _xcp.xcp_options(e)

    s = add("send", "cyclic PressureCmd with E2E counter/CRC at the DBC period until Ctrl-C "
                    "(optionally a RigCmd/RigLoadCmd first)", bus=True)
    grp = s.add_mutually_exclusive_group()
    grp.add_argument("--pressure-kPa", type=finite("--pressure-kPa"),
                     help="constant pressure (default 0)")
    grp.add_argument("--profile", help="step:KPA, ramp:KPA:SECONDS or FILE.csv (rows held)")
    grp.add_argument("--torque-Nm", type=finite("--torque-Nm"),
                     help="constant torque target: TorqueCmd (E2E, DBC period) instead of "
                          "PressureCmd")
    s.add_argument("--duration-s", type=positive(float, "--duration-s"),
                   help="stop after S seconds instead of Ctrl-C")
    s.add_argument("--clear-faults", action="store_true", help="set ClearFaults for 3 cycles")
    _adapt_option(s)
    s.add_argument("--rig", choices=("hold", "spin_up", "coast", "speed_control"),
                   help="send this RigCmd first")
    s.add_argument("--rig-speed-in-rpm", type=finite("--rig-speed-in-rpm"), default=0.0)
    s.add_argument("--rig-speed-out-rpm", type=finite("--rig-speed-out-rpm"), default=0.0)
    s.add_argument("--drive-torque-Nm", type=finite("--drive-torque-Nm"),
                   help="send RigLoadCmd with this drive torque")
    s.add_argument("--load-torque-Nm", type=finite("--load-torque-Nm"),
                   help="send RigLoadCmd with this load torque")
    s.add_argument("--oil-temp-C", type=finite("--oil-temp-C"),
                   help="send RigLoadCmd with this oil temperature")
    s.add_argument("--log", type=out("--log"), help="also log all frames to this file")

    lg = add("log", "record every frame to a file; the suffix picks the format "
                    "(.asc .blf .csv .db .log .trc .txt, .mf4 with the mdf extra, + .gz)",
             bus=True)
    lg.add_argument("-o", "--out", type=out("-o/--out"), required=True, help="log file")
    lg.add_argument("--duration-s", type=positive(float, "--duration-s"),
                    help="stop after S seconds (default: Ctrl-C)")
    lg.add_argument("--max-frames", type=positive(int, "--max-frames"), help="stop after N frames")

    d = add("decode", "decode a log (any python-can format, candump output) via the DBC")
    d.add_argument("input", help="log file")
    d.add_argument("-o", "--out", type=out("-o/--out"),
                   help="output file: .csv (decoded rows), .mf4 (signals with units, the mdf "
                        "extra), anything else a table (default: a table on stdout)")
    d.add_argument("--format", choices=("csv", "table", "mf4"),
                   help="output format (default: from the -o/--out suffix)")
    d.add_argument("--allow-unknown", action="store_true",
                   help="frames unknown to the DBC are a warning, not an error")

    pl = add("plot", "plot a log or decoded CSV: time panels and a mu-v scatter")
    pl.add_argument("input", help="log file or decoded CSV")
    pl.add_argument("-o", "--out", type=out("-o/--out"),
                    help="plot file .png/.svg/.pdf (default INPUT.png)")
    pl.add_argument("--title")
    pl.add_argument("--config", help="the ECU's config INI: mu over the sliding speed in m/s "
                    "(mean radius from [clutch] r_inner_m, r_outer_m, pressure_law)")

    m = add("monitor", "live table of every message: measured period against the DBC cycle "
                       "time, E2E status, latest signals, fault bits by name", bus=True)
    m.add_argument("--duration-s", type=positive(float, "--duration-s"),
                   help="stop after S seconds (default: Ctrl-C); without a terminal the table "
                        "is printed once at the end")
    m.add_argument("--interval-s", type=positive(float, "--interval-s"), default=0.25,
                   help="refresh period (default 0.25)")
    _xcp.add_subcommands(sub, add)
    if with_studies:
        _add_study_commands(sub)
    return p


# ------------------------------------------------------------------------------------ helpers
def _open_bench(args: argparse.Namespace) -> Bench:
    from .bench import Bench
    from .bus import open_bus_from_args

    bus = open_bus_from_args(args)
    return Bench(bus=bus, own_bus=True, dbc=args.dbc,
                 status_timeout_s=getattr(args, "status_timeout_s", 2.0))


def _read_ecu_config(path: str) -> dict[str, Any]:
    from . import ecuconfig

    try:
        cp = ecuconfig.read(path, keep_case=False)   # keys match case-insensitively, as in the ECU
    except ecuconfig.ConfigReadError as exc:
        raise InputError(str(exc)) from None

    def num(section: str, key: str) -> Optional[float]:
        if not cp.has_option(section, key):
            return None
        text = cp.get(section, key)
        try:
            return float(text)
        except ValueError:
            raise InputError(f"bad config {path}: [{section}] {key} = {text!r} is not a "
                             "number") from None

    ri, ro = num("clutch", "r_inner_m"), num("clutch", "r_outer_m")
    rm = None
    if ri is not None and ro is not None:
        from .plot import mean_radius_m
        try:
            rm = mean_radius_m(ri, ro, cp.get("clutch", "pressure_law", fallback="uniform_wear"))
        except UsageError as exc:
            raise InputError(f"bad config {path}: {exc}") from None
    return {"speed_in_rpm": num("rig", "speed_in_rpm"), "j_in_kgm2": num("rig", "j_in_kgm2"),
            "rig_type": cp.get("rig", "type", fallback=None),
            "max_pressure_kPa": num("clutch", "max_pressure_kPa"), "mean_radius_m": rm}


def _wait(duration_s: Optional[float], tick: Callable[[], bool], period_s: float = 0.1) -> None:
    """Calls ``tick`` every period until it returns False, ``duration_s`` passes or Ctrl-C."""
    end = None if duration_s is None else time.monotonic() + duration_s
    while end is None or time.monotonic() < end:
        if not tick():
            return
        remaining = period_s if end is None else min(period_s, end - time.monotonic())
        if remaining > 0:
            time.sleep(remaining)


def _write_results(path: str, results: list[EngagementResult]) -> None:
    import csv

    rows = [r.as_dict() for r in results]
    with open_output(path, newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


# ---------------------------------------------------------------------------------- commands
def cmd_engage(args: argparse.Namespace) -> int:
    from . import engagement, logio, profile
    from . import plot as _plot

    if args.torque_profile is not None:
        prof = profile.parse(args.torque_profile, profile.TORQUE)
    else:
        prof = profile.parse(args.profile or DEFAULT_PROFILE)
        if args.adapt is not None:
            raise UsageError("--adapt goes with --torque-profile (a TorqueCmd field)")
    cfg = _read_ecu_config(args.config) if args.config else {}
    max_p = cfg.get("max_pressure_kPa")
    if max_p is not None and prof.quantity is profile.PRESSURE and prof.peak_kPa > max_p:
        raise UsageError(f"profile {prof.name}: pressure {prof.peak_kPa:g} kPa above the ECU's "
                         f"[clutch] max_pressure_kPa {max_p:g} kPa ({args.config})")
    speed = args.speed_rpm if args.speed_rpm is not None else cfg.get("speed_in_rpm")
    if speed is None or speed <= 0:
        raise UsageError("give --speed-rpm N (or --config with a positive [rig] speed_in_rpm)")
    if args.log:
        logio.check_writable(args.log)
    if args.plot:
        _plot.check_output(args.plot)
    results: list[engagement.EngagementResult] = []
    logger = None
    cyclic = ""
    daq = _xcp.EngageDaq(args) if args.daq is not None else None
    try:
        with _open_bench(args) as bench:
            if args.adapt is not None:
                bench.torque.adapt_mode = args.adapt
            if daq is not None:
                daq.start()
            if args.log:
                logger = logio.FrameLogger(args.log)
                bench.add_listener(logger)
            progress = None
            if args.repeat > 1:
                from tqdm import tqdm
                progress = tqdm(total=args.repeat, desc="engagements", unit="eng",
                                file=sys.stderr, disable=None)
            for i in range(1, args.repeat + 1):
                if i > 1 and args.pause_s:
                    bench.link.sleep(args.pause_s)
                r = bench.engage(prof, speed, timeout_s=args.timeout_s,
                                 spinup_timeout_s=args.spinup_timeout_s,
                                 post_lock_s=args.post_lock_s,
                                 clear_faults=not args.no_clear_faults and i == 1, index=i)
                results.append(r)
                if progress is not None:
                    progress.update(1)
                    progress.set_postfix_str(
                        f"lock-up {r.lockup_time_s:.3f} s" if r.locked else "no lock-up")
            if progress is not None:
                progress.close()
            cyclic = f"PressureCmd every {bench.pressure_period_s * 1000:g} ms by {bench.cyclic_mode}"
            if prof.quantity is profile.TORQUE:
                cyclic += (f"; TorqueCmd (AdaptMode {bench.torque.adapt_mode.upper()}) every "
                           f"{bench.torque.period_s * 1000:g} ms by {bench.torque.mode}")
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted after {len(results)} engagement(s)", file=sys.stderr)
        if not results:
            raise
    finally:
        if logger is not None:
            logger.close()
        if daq is not None:
            daq.stop()
    for r in results:
        print(engagement.summary_table(r))
        if cfg.get("j_in_kgm2") and (cfg.get("rig_type") or "").strip() == "inertia_stop":
            e_ref = 0.5 * cfg["j_in_kgm2"] * (speed * engagement.RPM_TO_RAD_S) ** 2
            print(f"{'energy 1/2 J w0^2':<18}  {e_ref:.4g} J (config check)")
        print()
    if len(results) > 1:
        print(engagement.series_table(results))
    if args.results:
        _write_results(args.results, results)
    if results and cyclic:
        print(cyclic)
    if args.log and logger is not None:
        print(f"log: {args.log} ({logger.frames} frames)")
    if args.plot and results:
        series = _plot.series_from_samples(results)
        if daq is not None and len(results) == 1:
            series.update(daq.series())
        _plot.save(series, args.plot,
                   title=f"wetclutch engagement {prof.name} from {speed:g} rpm",
                   mean_radius_m=cfg.get("mean_radius_m"))
        print(f"plot: {args.plot}")
    unlocked = [r.index for r in results if not r.locked]
    if unlocked:
        print(f"{PROG} engage: no lock-up within {args.timeout_s:g} s in engagement(s) "
              f"{', '.join(map(str, unlocked))}", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK if len(results) == args.repeat else EXIT_INTERRUPTED


def cmd_send(args: argparse.Namespace) -> int:
    from . import logio, profile

    prof = profile.parse(args.profile) if args.profile else None
    if args.pressure_kPa is not None:
        profile.check_pressure(args.pressure_kPa)
    if args.torque_Nm is not None:
        profile.TORQUE.check(args.torque_Nm, "--torque-Nm")
    elif args.adapt is not None:
        raise UsageError("--adapt goes with --torque-Nm (a TorqueCmd field)")
    if args.log:
        logio.check_writable(args.log)
    logger = None
    interrupted = False
    bench = _open_bench(args)
    try:
        bench.open()
        if args.log:
            logger = logio.FrameLogger(args.log)
            bench.add_listener(logger)
        if args.rig:
            bench.rig(args.rig, args.rig_speed_in_rpm, args.rig_speed_out_rpm)
        if any(v is not None for v in (args.drive_torque_Nm, args.load_torque_Nm, args.oil_temp_C)):
            bench.rig_load(args.drive_torque_Nm or 0.0, args.load_torque_Nm or 0.0,
                           40.0 if args.oil_temp_C is None else args.oil_temp_C)
        command: ClutchCommand = bench.pressure
        if prof is not None:
            bench.apply_profile(prof)
        elif args.torque_Nm is not None:
            bench.set_torque(args.torque_Nm, args.adapt)
            command = bench.torque
        else:
            bench.set_pressure(args.pressure_kPa or 0.0)
        if args.clear_faults:
            bench.clear_faults()
        what = command.message + ("" if command is bench.pressure else
                                  f" (AdaptMode {bench.torque.adapt_mode.upper()})")
        print(f"sending {what} every {command.period_s * 1000:g} ms on "
              f"{bench.channel_info} ({command.mode})"
              + ("" if args.duration_s else " (Ctrl-C to stop)"), file=sys.stderr)
        link = bench.link

        def tick() -> bool:
            link.check()
            return True
        try:
            _wait(args.duration_s, tick)
        except KeyboardInterrupt:
            interrupted = True
        sent, failed = bench.frames_sent, bench.tx_failures
    finally:
        bench.close()
        if logger is not None:
            logger.close()
    print(f"sent {sent} frames ({failed} failed)" + (", stopped by Ctrl-C" if interrupted else ""),
          file=sys.stderr)
    if failed:
        from .errors import BusError
        raise BusError(f"{failed} frame(s) could not be sent")
    return EXIT_OK


def cmd_log(args: argparse.Namespace) -> int:
    from . import logio
    from .bus import open_bus_from_args
    from .link import first_line

    out = logio.check_writable(args.out)
    bus = open_bus_from_args(args)
    tty = sys.stderr.isatty()
    interrupted = False
    logger = None
    try:
        logger = logio.FrameLogger(out)
        print(f"logging {bus.channel_info} to {out}" + ("" if args.duration_s else
              " (Ctrl-C to stop)"), file=sys.stderr)
        end = None if args.duration_s is None else time.monotonic() + args.duration_s
        last_show = 0.0
        # Ctrl-C only sets a flag: a KeyboardInterrupt raised inside on_frame could leave a
        # frame half-written, or written but not counted.
        stop = threading.Event()
        old_handler = None
        if threading.current_thread() is threading.main_thread():
            old_handler = signal.signal(signal.SIGINT, lambda _sig, _frame: stop.set())
        try:
            import can
            while (end is None or time.monotonic() < end) and not stop.is_set():
                try:
                    msg = bus.recv(timeout=0.05)
                except (can.CanError, OSError, ValueError) as exc:
                    from .errors import BusError
                    raise BusError(f"CAN receive failed on {bus.channel_info}: "
                                   f"{first_line(exc)}") from None
                if msg is not None:
                    logger.on_frame(msg)
                    if args.max_frames and logger.frames >= args.max_frames:
                        break
                now = time.monotonic()
                if tty and now - last_show >= 0.25:
                    print(f"\r{logger.frames} frames", end="", file=sys.stderr, flush=True)
                    last_show = now
        finally:
            if old_handler is not None:
                signal.signal(signal.SIGINT, old_handler)
        interrupted = stop.is_set()
    finally:
        if logger is not None:
            logger.close()
        bus.shutdown()
    if tty:
        print(file=sys.stderr)
    frames = logger.frames if logger else 0
    print(f"{frames} frames written to {out}" + (" (stopped by Ctrl-C)" if interrupted else ""),
          file=sys.stderr)
    return EXIT_OK


def _decode_format(args: argparse.Namespace) -> str:
    if args.format:
        return str(args.format)
    suffix = Path(args.out).suffix.lower() if args.out else ""
    return {".csv": "csv", ".mf4": "mf4"}.get(suffix, "table")


def cmd_decode(args: argparse.Namespace) -> int:
    from . import dbc, decode, logio

    fmt = _decode_format(args)
    if fmt == "mf4" and not args.out:
        raise UsageError("--format mf4 needs -o/--out FILE.mf4")
    if fmt == "mf4":
        from . import mdf
        mdf.check_available(args.out)
    db = dbc.load(args.dbc)
    decoded = decode.decode_frames(logio.iter_frames(args.input), db)
    if decoded.frames == 0:
        raise InputError(f"cannot read log {args.input}: no CAN frames in it")
    if fmt == "csv":
        decode.write_csv(decoded, args.out or sys.stdout, db)
    elif fmt == "mf4":
        from . import mdf
        mdf.write_decoded(decoded, args.out, db)
    else:
        text = decode.format_table(decoded, db)
        if args.out:
            with open_output(args.out) as fh:
                fh.write(text + "\n")
        elif text:
            print(text)
    rejected = sum(decoded.rejected.values())
    print(f"decoded {len(decoded.rows)} of {decoded.frames} frames"
          + (f"; E2E rejected {rejected}: " + ", ".join(f"{n} {s} x{c}" for (n, s), c in
                                                        sorted(decoded.rejected.items()))
             if rejected else "")
          + (f"; {sum(decoded.malformed.values())} malformed" if decoded.malformed else "")
          + (f"; written to {args.out}" if args.out else ""), file=sys.stderr)
    if decoded.unknown:
        n = sum(decoded.unknown.values())
        text = f"{n} frame(s) with IDs unknown to the DBC: {decoded.unknown_text()}"
        if not args.allow_unknown:
            raise InputError(text + " (--allow-unknown to accept)")
        print(f"{PROG} decode: warning: {text}", file=sys.stderr)
    if decoded.malformed:
        raise InputError(f"{sum(decoded.malformed.values())} frame(s) could not be decoded "
                         "(wrong length): " + ", ".join(f"{k} x{v}" for k, v in
                                                        decoded.malformed.items()))
    return EXIT_OK


def cmd_plot(args: argparse.Namespace) -> int:
    from . import plot as _plot

    out = args.out or str(Path(args.input).with_suffix(".png"))
    _plot.check_output(out)
    rm = _read_ecu_config(args.config)["mean_radius_m"] if args.config else None
    series = _plot.series_from_file(args.input)
    _plot.save(series, out, title=args.title or Path(args.input).name, mean_radius_m=rm)
    print(f"plot: {out}", file=sys.stderr)
    return EXIT_OK


def cmd_monitor(args: argparse.Namespace) -> int:
    from . import monitor
    from .errors import NoResponseError

    with _open_bench(args) as bench:
        view = monitor.Monitor(bench.link)
        try:
            monitor.run(view, args.duration_s, args.interval_s)
        except KeyboardInterrupt:
            pass
        if bench.link.frames_received == 0:
            raise NoResponseError(f"no frames received on {bench.channel_info}: is the ECU "
                                  "running on this bus?")
    return EXIT_OK


COMMANDS: dict[str, Callable[[argparse.Namespace], int]] = {
    "engage": cmd_engage, "send": cmd_send, "log": cmd_log, "decode": cmd_decode,
    "plot": cmd_plot, "monitor": cmd_monitor, **_xcp.COMMANDS}


# -------------------------------------------------------------------------------------- main
def _misplaced_bus_option(argv: list[str]) -> Optional[str]:
    """A bus option given before the subcommand (they belong to the subcommands that use a
    bus): the one-line explanation, or None."""
    from .bus import BUS_FLAGS

    names = set(COMMANDS) | set(STUDY_COMMANDS)
    for i, a in enumerate(argv):
        if a in names:
            return None
        flag = a.split("=", 1)[0]
        if flag in BUS_FLAGS:
            sub = next((x for x in argv[i:] if x in names), None)
            where = f"{PROG} {sub} {flag} ..." if sub else f"{PROG} monitor {flag} ..."
            return (f"{flag} is a bus option of the subcommand that uses the bus: give it after "
                    f"the subcommand ({where}); only {', '.join(BUS_COMMANDS)} take bus options")
    return None


def _configure_logging(verbose: int) -> None:
    from .bus import SOCKETCAND_LOGGER

    logging.basicConfig(level=logging.WARNING if verbose == 0 else
                        logging.INFO if verbose == 1 else logging.DEBUG,
                        format=f"{PROG}: %(levelname)s: %(message)s")
    # python-can logs (with tracebacks) what is reported here as one line; -v shows it
    can_level = logging.CRITICAL if verbose == 0 else logging.WARNING if verbose == 1 \
        else logging.DEBUG
    logging.getLogger("can").setLevel(can_level)
    logging.getLogger(SOCKETCAND_LOGGER).setLevel(can_level)


def _quiet_unraisable(debug: bool) -> None:
    """Exceptions in finalizers (asammdf's MDF4.__del__ after a failed open, for instance)
    print a traceback at exit; the error was already reported in one line. --debug keeps it."""
    if debug:
        return
    log = logging.getLogger(PROG)

    def hook(unraisable: Any) -> None:
        log.debug("ignored in %r: %r", unraisable.object, unraisable.exc_value)
    sys.unraisablehook = hook


def _error(command: str, message: str) -> None:
    prefix = f"{PROG} {command}" if command else PROG
    print(f"{prefix}: error: {argtypes.printable(message)}", file=sys.stderr)


def main(argv: Optional[Sequence[str]] = None) -> int:
    args_list = list(sys.argv[1:] if argv is None else argv)
    misplaced = _misplaced_bus_option(args_list)
    if misplaced is not None:
        _error("", misplaced)
        return 2
    # The study subcommands pull in numpy: register them only when they can be meant.
    first = next((a for a in args_list if a in COMMANDS or a in STUDY_COMMANDS), None)
    parser = build_parser(with_studies=first is None or first in STUDY_COMMANDS)
    args = parser.parse_args(args_list)
    _configure_logging(args.verbose)
    _quiet_unraisable(args.debug)
    handler = COMMANDS.get(args.command) or args.func
    try:
        return int(handler(args))
    except WetclutchError as exc:
        if args.debug:
            traceback.print_exc()
        _error(args.command, str(exc))
        return exc.exit_code
    except KeyboardInterrupt:
        print(f"{PROG} {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # the reader went away: say nothing more, and keep Python from complaining at exit
        import os
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
    except OSError as exc:   # a file the command writes or reads, not already explained
        if args.debug:
            traceback.print_exc()
        name = f" {exc.filename}" if exc.filename else ""
        _error(args.command, f"cannot access{name}: {exc.strerror or exc}")
        return 2
    except Exception as exc:  # a bug: still one line, the traceback on request
        if args.debug:
            traceback.print_exc()
        from .link import first_line
        _error(args.command, f"internal error: {type(exc).__name__}: {first_line(exc)} "
                             "(--debug shows the traceback)")
        return EXIT_INTERNAL


def _skip_mdf_unless_named(argv: Sequence[str]) -> None:
    """python-can imports asammdf (and pandas with it) when ``can`` is imported, only to offer
    .mf4 files: over a second of every start here, and tens of seconds in an emulated guest.
    A command line that names no .mf4 file does not need it, so this process does without
    (a None in sys.modules makes `import asammdf` raise ImportError)."""
    if "asammdf" not in sys.modules and not any(a.lower().endswith(".mf4") for a in argv):
        sys.modules["asammdf"] = None  # type: ignore[assignment]


def run() -> None:
    """The ``wetclutch`` program (console script and ``python -m wetclutch``)."""
    _skip_mdf_unless_named(sys.argv[1:])
    sys.exit(main())


if __name__ == "__main__":
    run()
