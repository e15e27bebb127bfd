"""The ``wetclutch`` command line: python-can style bus options, one subcommand per task.

Every error is one line on stderr and a non-zero exit code (2 usage, 1 data, 4 bus,
5 no answer from the ECU, 130 interrupted); never a traceback.
"""
from __future__ import annotations

import argparse
import logging
import signal
import sys
import threading
import time
from pathlib import Path
from typing import Any, Callable, Optional, Sequence

from . import cli_xcp as _xcp
from .argtypes import finite as _finite, positive as _positive
from .errors import UsageError, WetclutchError

PROG = "wetclutch"
EXAMPLES = """examples:
  wetclutch -i socketcan -c vcan0 engage --profile step:800 --speed-rpm 2000 --log run.blf --plot run.png
  wetclutch -i socketcand -c vcan0 --host 127.0.0.1 --port 29536 monitor --duration 2
  wetclutch -i socketcan -c vcan0 send --pressure-kpa 300          (until Ctrl-C)
  wetclutch -i socketcan -c vcan0 log run.asc                      (until Ctrl-C)
  wetclutch decode run.blf -o run.csv ; wetclutch plot run.csv -o run.svg
  wetclutch -i socketcan -c vcan0 cal set friction.mu0 0.13
  wetclutch -i socketcan -c vcan0 daq --signals torque_Nm,temp_max_C --duration-s 2 -o run.csv
"""


def _bus_arg(text: str) -> tuple[str, Any]:
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"--bus-arg expects KEY=VALUE, got {text!r}")
    key, value = text.split("=", 1)
    for conv in (int, float):
        try:
            return key, conv(value)
        except ValueError:
            pass
    if value.lower() in ("true", "false"):
        return key, value.lower() == "true"
    return key, value


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2 (argparse prints usage too)
        self.exit(2, f"{self.prog}: error: {message}\n")


def _bus_options(parser: argparse.ArgumentParser, suppress: bool) -> None:
    d = argparse.SUPPRESS if suppress else None
    g = parser.add_argument_group("bus (python-can; missing values come from ~/.canrc, can.ini "
                                  "or CAN_INTERFACE/CAN_CHANNEL)")
    g.add_argument("-i", "--interface", default=d, help="python-can interface: socketcan, "
                   "socketcand, virtual, pcan, vector, kvaser, ...")
    g.add_argument("-c", "--channel", default=d, help="channel, e.g. vcan0")
    g.add_argument("--bitrate", type=_positive(int, "--bitrate"), default=d, help="bit/s")
    g.add_argument("--host", default=d, help="socketcand server host (default 127.0.0.1)")
    g.add_argument("--port", type=_positive(int, "--port"), default=d,
                   help="socketcand server port (default 29536)")
    g.add_argument("--bus-arg", action="append", type=_bus_arg, default=d, metavar="KEY=VALUE",
                   help="extra keyword argument for can.Bus (repeatable)")
    g.add_argument("--connect-timeout-s", type=_positive(float, "--connect-timeout-s"),
                   default=d, help="time to open the bus (default 5)")
    g.add_argument("--status-timeout-s", type=_positive(float, "--status-timeout-s"),
                   default=d, help="time to wait for the first ECU Status frame (default 2)")


STUDY_COMMANDS = ("sweep", "steady", "stribeck")  # wetclutch.studies (imports numpy)


def _add_study_commands(sub: Any) -> None:
    try:
        from .studies.cli import add_subcommands
    except ImportError:
        return
    add_subcommands(sub)


def build_parser(with_studies: bool = True) -> argparse.ArgumentParser:
    from . import __version__

    p = _Parser(prog=PROG, description="Bench tooling for the wetclutch ECU over python-can.",
                epilog=EXAMPLES, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    p.add_argument("--dbc", help="DBC file (default: the package's wetclutch.dbc or $WETCLUTCH_DBC)")
    p.add_argument("-v", "--verbose", action="count", default=0, help="log more (repeatable)")
    _bus_options(p, suppress=False)
    sub = p.add_subparsers(dest="command", metavar="SUBCOMMAND", parser_class=_Parser)
    sub.required = True

    def add(name: str, help_text: str) -> argparse.ArgumentParser:
        sp = sub.add_parser(name, help=help_text, description=help_text)
        _bus_options(sp, suppress=True)
        return sp

    e = add("engage", "SAE No. 2-style engagement test(s): spin up, coast, apply pressure "
                      "until lock-up; summary table, log and plot")
    e.add_argument("--config", help="the ECU's config INI: default --speed-rpm from [rig] "
                   "speed_in_rpm, pressure limit, 1/2 J w^2 check, mu-v plot in m/s")
    e.add_argument("--profile", default="step:1000",
                   help="step:KPA, ramp:KPA:SECONDS (linear) or FILE.csv of t_s,pressure_kPa "
                        "(each row held until the next, as wetclutch-ecu --offline does; "
                        "default step:1000)")
    e.add_argument("--speed-rpm", type=_positive(float, "--speed-rpm"),
                   help="input speed before the apply")
    e.add_argument("--timeout-s", type=_positive(float, "--timeout-s"), default=10.0,
                   help="per engagement, from the apply to lock-up (default 10)")
    e.add_argument("--spinup-timeout-s", type=_positive(float, "--spinup-timeout-s"),
                   default=15.0, help="to reach --speed-rpm (default 15)")
    e.add_argument("--post-lock-s", type=_positive(float, "--post-lock-s", True), default=0.2,
                   help="recording after lock-up (default 0.2)")
    e.add_argument("--repeat", type=_positive(int, "--repeat"), default=1,
                   help="number of engagements in the series (default 1)")
    e.add_argument("--pause-s", type=_positive(float, "--pause-s", True), default=0.5,
                   help="released time between engagements (default 0.5)")
    e.add_argument("--log", help="log file of all frames; the suffix picks the format")
    e.add_argument("--plot", help="plot file (.png, .svg, .pdf)")
    e.add_argument("--results", help="CSV file of the per-engagement summary")
    e.add_argument("--no-clear-faults", action="store_true",
                   help="do not set ClearFaults before the first engagement")
    e.add_argument("--daq", nargs="?", const="", metavar="FILE",
                   help="also record the engagement over XCP DAQ at the model step (the plot then "
                        "uses it); FILE (.csv/.mf4) keeps the samples")
    _xcp.xcp_options(e)

    s = add("send", "cyclic PressureCmd with E2E counter/CRC at the DBC period until Ctrl-C "
                    "(optionally a RigCmd/RigLoadCmd first)")
    grp = s.add_mutually_exclusive_group()
    grp.add_argument("--pressure-kpa", type=_finite, help="constant pressure (default 0)")
    grp.add_argument("--profile", help="step:KPA, ramp:KPA:SECONDS or FILE.csv (rows held)")
    s.add_argument("--duration", type=_positive(float, "--duration"),
                   help="stop after S seconds instead of Ctrl-C")
    s.add_argument("--clear-faults", action="store_true", help="set ClearFaults for 3 cycles")
    s.add_argument("--rig", choices=("hold", "spin_up", "coast", "speed_control"),
                   help="send this RigCmd first")
    s.add_argument("--rig-speed-in-rpm", type=_finite, default=0.0)
    s.add_argument("--rig-speed-out-rpm", type=_finite, default=0.0)
    s.add_argument("--drive-torque-nm", type=_finite, help="send RigLoadCmd with this drive torque")
    s.add_argument("--load-torque-nm", type=_finite, help="send RigLoadCmd with this load torque")
    s.add_argument("--oil-temp-c", type=_finite, help="send RigLoadCmd with this oil temperature")
    s.add_argument("--log", help="also log all frames to this file")

    lg = add("log", "record every frame to a file; the suffix picks the format "
                    "(.asc .blf .csv .db .log .trc .txt, .mf4 with asammdf, + .gz)")
    lg.add_argument("output", help="log file")
    lg.add_argument("--duration", type=_positive(float, "--duration"),
                    help="stop after S seconds (default: Ctrl-C)")
    lg.add_argument("--max-frames", type=_positive(int, "--max-frames"), help="stop after N frames")

    d = add("decode", "decode a log (any python-can format, candump output) via the DBC")
    d.add_argument("input", help="log file")
    d.add_argument("-o", "--output", help="decoded CSV file (default: a table on stdout)")
    d.add_argument("--format", choices=("csv", "table"),
                   help="output format (default: csv with -o, table otherwise)")
    d.add_argument("--allow-unknown", action="store_true",
                   help="frames unknown to the DBC are a warning, not an error")

    pl = add("plot", "plot a log or decoded CSV: time panels and a mu-v scatter")
    pl.add_argument("input", help="log file or decoded CSV")
    pl.add_argument("-o", "--output", help="plot file .png/.svg/.pdf (default INPUT.png)")
    pl.add_argument("--title")
    pl.add_argument("--config", help="the ECU's config INI: mu over the sliding speed in m/s "
                    "(mean radius from [clutch] r_inner_m, r_outer_m, pressure_law)")

    m = add("monitor", "live decoded view of every signal's latest value, fault bits spelled out")
    m.add_argument("--duration", type=_positive(float, "--duration"),
                   help="stop after S seconds (default: Ctrl-C); without a terminal the view "
                        "is printed once at the end")
    m.add_argument("--interval-s", type=_positive(float, "--interval-s"), default=0.25,
                   help="refresh period (default 0.25)")
    _xcp.add_subcommands(sub, add)
    if with_studies:
        _add_study_commands(sub)
    return p


def _bench_from_args(args: argparse.Namespace):
    from .bench import Bench

    kwargs = dict(getattr(args, "bus_arg", None) or [])
    return Bench(interface=args.interface, channel=args.channel, bitrate=args.bitrate,
                 host=args.host, port=args.port, dbc=args.dbc,
                 connect_timeout_s=args.connect_timeout_s or 5.0,
                 status_timeout_s=args.status_timeout_s or 2.0, **kwargs)


def _read_ecu_config(path: str) -> dict[str, Any]:
    from . import ecuconfig

    try:
        cp = ecuconfig.read(path, keep_case=False)   # keys match case-insensitively, as in the ECU
    except ecuconfig.ConfigReadError as exc:
        raise UsageError(str(exc)) from None

    def num(section: str, key: str) -> Optional[float]:
        if not cp.has_option(section, key):
            return None
        text = cp.get(section, key)
        try:
            return float(text)
        except ValueError:
            raise UsageError(f"bad config {path}: [{section}] {key} = {text!r} is not a number")\
                from None

    ri, ro = num("clutch", "r_inner_m"), num("clutch", "r_outer_m")
    rm = None
    if ri is not None and ro is not None:
        from .plot import mean_radius_m
        try:
            rm = mean_radius_m(ri, ro, cp.get("clutch", "pressure_law", fallback="uniform_wear"))
        except UsageError as exc:
            raise UsageError(f"bad config {path}: {exc}") from None
    return {"speed_in_rpm": num("rig", "speed_in_rpm"), "j_in_kgm2": num("rig", "j_in_kgm2"),
            "rig_type": cp.get("rig", "type", fallback=None),
            "max_pressure_kPa": num("clutch", "max_pressure_kPa"), "mean_radius_m": rm}


def cmd_engage(args: argparse.Namespace) -> int:
    from . import engagement, logio, profile
    from . import plot as _plot

    prof = profile.parse(args.profile)
    cfg = _read_ecu_config(args.config) if args.config else {}
    max_p = cfg.get("max_pressure_kPa")
    if max_p is not None and prof.peak_kPa > max_p:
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
        with _bench_from_args(args) as bench:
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
                    time.sleep(args.pause_s)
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
        print(f"{PROG}: error: no lock-up within {args.timeout_s:g} s in engagement(s) "
              f"{', '.join(map(str, unlocked))}", file=sys.stderr)
        return 3
    return 0 if len(results) == args.repeat else 130


def _write_results(path: str, results: list) -> None:
    import csv

    rows = [r.as_dict() for r in results]
    try:
        with open(path, "w", newline="", encoding="utf-8") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    except OSError as exc:
        raise WetclutchError(f"cannot write {path}: {exc.strerror or exc}") from None


def _wait(duration: Optional[float], tick: Callable[[], bool], period_s: float = 0.1) -> None:
    """Calls ``tick`` every period until it returns False, ``duration`` passes or Ctrl-C."""
    end = None if duration is None else time.monotonic() + duration
    while end is None or time.monotonic() < end:
        if not tick():
            return
        remaining = period_s if end is None else min(period_s, end - time.monotonic())
        if remaining > 0:
            time.sleep(remaining)


def cmd_send(args: argparse.Namespace) -> int:
    from . import logio, profile

    prof = profile.parse(args.profile) if args.profile else None
    if args.pressure_kpa is not None:
        profile.check_pressure(args.pressure_kpa)
    if args.log:
        logio.check_writable(args.log)
    logger = None
    bench = _bench_from_args(args)
    interrupted = False
    try:
        bench.open()
        if args.log:
            logger = logio.FrameLogger(args.log)
            bench.add_listener(logger)
        if args.rig:
            bench.rig(args.rig, args.rig_speed_in_rpm, args.rig_speed_out_rpm)
        if any(v is not None for v in (args.drive_torque_nm, args.load_torque_nm, args.oil_temp_c)):
            bench.rig_load(args.drive_torque_nm or 0.0, args.load_torque_nm or 0.0,
                           40.0 if args.oil_temp_c is None else args.oil_temp_c)
        if prof is not None:
            bench.apply_profile(prof)
        else:
            bench.set_pressure(args.pressure_kpa or 0.0)
        if args.clear_faults:
            bench.clear_faults()
        print(f"sending PressureCmd every {bench.pressure_period_s * 1000:g} ms on "
              f"{bench.channel_info} ({bench.cyclic_mode})"
              + ("" if args.duration else " (Ctrl-C to stop)"),
              file=sys.stderr)

        def tick() -> bool:
            bench._check_rx()
            return True
        try:
            _wait(args.duration, tick)
        except KeyboardInterrupt:
            interrupted = True
    finally:
        sent = bench.frames_sent
        failed = bench.tx_failures
        bench.close()
        if logger is not None:
            logger.close()
    print(f"sent {sent} frames ({failed} failed)" + (", stopped by Ctrl-C" if interrupted else ""),
          file=sys.stderr)
    return 0 if failed == 0 else 4


def cmd_log(args: argparse.Namespace) -> int:
    from . import logio
    from .bus import open_bus

    out = logio.check_writable(args.output)
    bus = open_bus(interface=args.interface, channel=args.channel, bitrate=args.bitrate,
                   host=args.host, port=args.port,
                   connect_timeout_s=args.connect_timeout_s or 5.0, **dict(args.bus_arg or []))
    tty = sys.stderr.isatty()
    interrupted = False
    logger = None
    try:
        logger = logio.FrameLogger(out)
        print(f"logging {bus.channel_info} to {out}" + ("" if args.duration else
              " (Ctrl-C to stop)"), file=sys.stderr)
        end = None if args.duration is None else time.monotonic() + args.duration
        last_show = 0.0
        # Ctrl-C only sets a flag: a KeyboardInterrupt raised inside on_frame could leave a
        # frame half-written, or written but not counted.
        stop = threading.Event()
        old_handler = None
        if threading.current_thread() is threading.main_thread():
            old_handler = signal.signal(signal.SIGINT, lambda _sig, _frame: stop.set())
        try:
            while (end is None or time.monotonic() < end) and not stop.is_set():
                msg = bus.recv(timeout=0.05)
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
    return 0


def cmd_decode(args: argparse.Namespace) -> int:
    from . import dbc, decode, logio

    db = dbc.load(args.dbc)
    decoded = decode.decode_frames(logio.iter_frames(args.input), db)
    if decoded.frames == 0:
        raise WetclutchError(f"cannot read log {args.input}: no CAN frames in it")
    fmt = args.format or ("csv" if args.output else "table")
    if fmt == "csv":
        decode.write_csv(decoded, args.output or sys.stdout, db)
    else:
        text = decode.format_table(decoded, db)
        if args.output:
            try:
                Path(args.output).write_text(text + "\n", encoding="utf-8")
            except OSError as exc:
                raise WetclutchError(f"cannot write {args.output}: {exc.strerror or exc}") from None
        elif text:
            print(text)
    rejected = sum(decoded.rejected.values())
    print(f"decoded {len(decoded.rows)} of {decoded.frames} frames"
          + (f"; E2E rejected {rejected}: " + ", ".join(f"{n} {s} x{c}" for (n, s), c in
                                                        sorted(decoded.rejected.items()))
             if rejected else "")
          + (f"; {sum(decoded.malformed.values())} malformed" if decoded.malformed else "")
          + (f"; written to {args.output}" if args.output else ""), file=sys.stderr)
    if decoded.unknown:
        n = sum(decoded.unknown.values())
        text = f"{n} frame(s) with IDs unknown to the DBC: {decoded.unknown_text()}"
        if not args.allow_unknown:
            raise WetclutchError(text + " (--allow-unknown to accept)")
        print(f"{PROG}: warning: {text}", file=sys.stderr)
    if decoded.malformed:
        raise WetclutchError(f"{sum(decoded.malformed.values())} frame(s) could not be decoded "
                             "(wrong length): " + ", ".join(f"{k} x{v}" for k, v in
                                                            decoded.malformed.items()))
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    from . import plot as _plot

    out = args.output or str(Path(args.input).with_suffix(".png"))
    _plot.check_output(out)
    rm = _read_ecu_config(args.config)["mean_radius_m"] if args.config else None
    series = _plot.series_from_file(args.input)
    _plot.save(series, out, title=args.title or Path(args.input).name, mean_radius_m=rm)
    print(f"plot: {out}", file=sys.stderr)
    return 0


def cmd_monitor(args: argparse.Namespace) -> int:
    from . import monitor

    tty = sys.stdout.isatty()
    with _bench_from_args(args) as bench:
        def tick() -> bool:
            bench._check_rx()
            if tty:
                sys.stdout.write("\x1b[H\x1b[2J" + monitor.render(bench) + "\n")
                sys.stdout.flush()
            return True
        try:
            _wait(args.duration, tick, args.interval_s)
        except KeyboardInterrupt:
            pass
        if not tty:
            print(monitor.render(bench))
        if bench.frames_received == 0:
            from .errors import NoResponseError
            raise NoResponseError(f"no frames received on {bench.channel_info}: is the ECU "
                                  "running on this bus?")
    return 0


COMMANDS = {"engage": cmd_engage, "send": cmd_send, "log": cmd_log, "decode": cmd_decode,
            "plot": cmd_plot, "monitor": cmd_monitor, **_xcp.COMMANDS}


def main(argv: Optional[Sequence[str]] = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    # The study subcommands pull in numpy: register them only when they can be meant.
    first = next((a for a in argv if a in COMMANDS or a in STUDY_COMMANDS), None)
    parser = build_parser(with_studies=first is None or first in STUDY_COMMANDS)
    args = parser.parse_args(argv)
    if args.command not in COMMANDS:
        return int(args.func(args))
    for name in ("interface", "channel", "bitrate", "host", "port", "bus_arg",
                 "connect_timeout_s", "status_timeout_s"):
        if not hasattr(args, name):
            setattr(args, name, None)
    logging.basicConfig(level=logging.WARNING if args.verbose == 0 else
                        logging.INFO if args.verbose == 1 else logging.DEBUG,
                        format=f"{PROG}: %(levelname)s: %(message)s")
    if args.verbose == 0:
        logging.getLogger("can").setLevel(logging.ERROR)  # e.g. socketcand connect retries
    try:
        return COMMANDS[args.command](args)
    except WetclutchError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 1


if __name__ == "__main__":
    sys.exit(main())
