"""The study subcommands of ``wetclutch``: sweep, fit, steady, stribeck.

Hook into the main CLI with::

    from wetclutch.studies.cli import add_subcommands
    add_subcommands(subparsers)          # subparsers = parser.add_subparsers(...)
    ...
    args = parser.parse_args(argv)
    return args.func(args)               # each handler returns the exit code

Each handler takes the parsed ``argparse.Namespace`` and returns an exit code of
wetclutch.errors.EXIT_CODES (0 ok, 1 some sweep points failed or no convergence); bad input
raises StudyError (a WetclutchError), which ``wetclutch.cli.main`` prints as one line (exit 2).
``python -m wetclutch.studies ARGS`` is ``wetclutch ARGS``.
"""
from __future__ import annotations

import argparse
import math
import sys
from typing import Callable, Sequence

from ..argtypes import finite, output_dir, output_path, positive
from ..errors import EXIT_FAILED, EXIT_OK
from .common import StudyError

Handler = Callable[[argparse.Namespace], int]


# ------------------------------------------------------------------------------------------ sweep

def _cmd_sweep(args: argparse.Namespace) -> int:
    from .sweep import run_sweep

    if not args.vary:
        raise StudyError("give one or two --vary SECTION.KEY=VALUES")
    if len(args.vary) > 2:
        raise StudyError(f"at most two --vary keys, got {len(args.vary)}")
    axes = []
    for item in args.vary:
        if "=" not in item:
            raise StudyError(f"bad --vary '{item}': expected SECTION.KEY=VALUES, "
                             "e.g. clutch.faces=2:12:6")
        key, spec = item.split("=", 1)
        axes.append((key.strip(), spec.strip()))
    overrides = []
    for item in args.set or []:
        if "=" not in item:
            raise StudyError(f"bad --set '{item}': expected SECTION.KEY=VALUE")
        key, value = item.split("=", 1)
        overrides.append((key.strip(), value.strip()))
    res = run_sweep(args.config, axes, profile=args.profile, duration_s=args.duration_s,
                    every=args.every, overrides=overrides, ecu=args.ecu, jobs=args.jobs,
                    progress=not args.no_progress, keep_traces=args.keep_traces,
                    scheduler=args.scheduler)
    res.write_csv(args.out)
    if args.plot:
        res.plot(args.plot)
    _print_sweep_table(res)
    print(f"wrote {args.out}" + (f" and {args.plot}" if args.plot else ""))
    if res.failed:
        for r in res.failed:
            print(f"wetclutch sweep: point {r['point']} failed: {r['error']}", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


def _print_sweep_table(res) -> None:  # type: ignore[no-untyped-def]
    cols = [*res.keys, "lockup_time_s", "peak_torque_Nm", "energy_J", "temp_rise_C",
            "hotspot_rise_C"]
    heads = [c for c in cols]
    widths = [max(12, len(h)) for h in heads]
    print("  ".join(h.rjust(w) for h, w in zip(heads, widths)))
    for r in res.rows:
        cells = []
        for c, w in zip(cols, widths):
            v = r[c]
            if isinstance(v, float):
                s = "-" if math.isnan(v) else f"{v:.5g}"
            else:
                s = str(v)
            cells.append(s.rjust(w))
        print("  ".join(cells) + (f"  ERROR: {r['error']}" if r["error"] else ""))


# -------------------------------------------------------------------------------------------- fit

def _delay_ms(text: str) -> float | None:
    """--command-delay-ms: ``auto`` (None) or a finite number of milliseconds."""
    if text.strip().lower() == "auto":
        return None
    try:
        v = float(text)
    except ValueError:
        v = math.nan
    if not math.isfinite(v) or abs(v) > 1e4:
        raise argparse.ArgumentTypeError(f"'{text}' is not auto or a delay in ms (|delay| <= 10000)")
    return v


def _cmd_fit(args: argparse.Namespace) -> int:
    from contextlib import nullcontext

    from .executor import executor
    from .fit import FitOptions, fitted_header, mu_vs_temperature, plot_fit, run_fit, write_ini_atomic

    free = [k.strip() for k in args.free.split(",") if k.strip()]
    channels = None if args.channels == "auto" else ("temp" in args.channels.split(","))
    opts = FitOptions(loss=args.loss, use_temp=channels, starts=args.starts,
                      command_delay_s=None if args.command_delay_ms is None else args.command_delay_ms / 1e3)
    ctx = executor(args.scheduler, args.jobs, args.starts) if args.starts > 1 else nullcontext(None)
    with ctx as pool:
        res = run_fit(args.logs, args.config, free, opts, lib=args.lib, executor=pool,
                      progress=not args.no_progress)
    print(res.table_text())
    law = None
    if args.temperature_law:
        law = mu_vs_temperature(res)
        print("friction against temperature:")
        print(law.table_text())
    write_ini_atomic(res.config, args.out, fitted_header(res, [str(x) for x in args.logs]))
    wrote = [str(args.out)]
    if args.plots:
        wrote += [str(p) for p in plot_fit(res, args.plots, law=law)]
    for w in res.warnings:
        print(f"wetclutch fit: warning: {w}", file=sys.stderr)
    print("wrote " + ", ".join(wrote))
    return EXIT_OK if res.converged else EXIT_FAILED


# ----------------------------------------------------------------------------------------- steady

def _cmd_steady(args: argparse.Namespace) -> int:
    from .steady import print_iterations, run_steady

    run = run_steady(args.config, slip_rpm=args.slip_rpm, pressure_kPa=args.pressure_kPa,
                     force_N=args.force_N, oil_temp_C=args.oil_temp_C, tol_C=args.tol_C,
                     max_iter=args.max_iter, relax=args.relax, lib=args.lib)
    print_iterations(run, sys.stdout)
    return EXIT_OK if run.converged else EXIT_FAILED


# --------------------------------------------------------------------------------------- stribeck

def _cmd_stribeck(args: argparse.Namespace) -> int:
    from .stribeck import parse_temps, plot_stribeck, stribeck_curves, write_curves_csv

    temps = parse_temps(args.temps)
    curves = stribeck_curves(args.config, temps, v_max_m_s=args.v_max_m_s, points=args.points,
                             pressure_kPa=args.pressure_kPa, lib=args.lib)
    plot_stribeck(curves, args.out)
    if args.csv:
        write_curves_csv(curves, args.csv)
    for c in curves.curves:
        print(f"T = {c.temp_C:6.1f} C: mu {min(c.mu):.4f} .. {max(c.mu):.4f}; "
              + ", ".join(f"{name} {lo:.3g}-{hi:.3g} m/s" for name, lo, hi in c.regime_spans()))
    print(f"wrote {args.out}" + (f" and {args.csv}" if args.csv else ""))
    return EXIT_OK


def add_subcommands(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Register ``sweep``, ``fit``, ``steady`` and ``stribeck`` on an argparse subparsers object; each
    subparser gets ``func`` (the handler, returning the exit code) via set_defaults."""
    fmt = argparse.RawDescriptionHelpFormatter

    sp = subparsers.add_parser(
        "sweep", help="vary config keys, run the offline ECU per point, write CSV + plots",
        formatter_class=fmt,
        description="Vary one or two config keys over a range or list, run the offline ECU for each "
                    "point in parallel and write a tidy CSV (one row per point) and a plot of lock-up "
                    "time, peak torque, energy, heat power and temperature rises.",
        epilog="value specs: START:STOP:COUNT | lin:START:STOP:COUNT | log:START:STOP:COUNT | A,B,C\n"
               "pseudo-key: profile.pressure_kPa scales the pressure profile\n\n"
               "examples:\n"
               "  wetclutch sweep --config firmware_sim/config/default.ini --vary clutch.faces=2:12:6 \\\n"
               "      --profile step:800 --duration-s 3 --out faces.csv --plot faces.png\n"
               "  wetclutch sweep --config default.ini --vary oil.temp_C=20:120:6 \\\n"
               "      --vary thermal.h_W_m2K=log:100:1000:3 --out grid.csv --plot grid.png")
    sp.add_argument("--config", required=True, help="base ECU INI file")
    sp.add_argument("--vary", action="append", metavar="SECTION.KEY=VALUES",
                    help="a swept key and its values (give once or twice)")
    sp.add_argument("--set", action="append", metavar="SECTION.KEY=VALUE",
                    help="a fixed override applied to every point")
    sp.add_argument("--profile", default="step:800",
                    help="step:KPA | ramp:KPA:SECONDS | FILE.csv (default step:800)")
    sp.add_argument("--duration-s", type=positive(float, "--duration-s"), default=3.0,
                    help="simulated time per point (default 3)")
    sp.add_argument("--every", type=positive(int, "--every"), default=1,
                    help="keep every Nth step in the traces (default 1)")
    sp.add_argument("--jobs", type=positive(int, "--jobs"), default=None,
                    help="parallel runs (default: the number of CPUs)")
    sp.add_argument("--ecu", default=None, help="path of wetclutch-ecu (default build/ecu/)")
    sp.add_argument("--keep-traces", metavar="DIR", type=output_dir("--keep-traces"),
                    default=None, help="copy each point's trace to DIR")
    sp.add_argument("-o", "--out", type=output_path("-o/--out"), default="sweep.csv",
                    help="CSV to write (default sweep.csv)")
    sp.add_argument("--plot", type=output_path("--plot"), default=None,
                    help="PNG/SVG figure to write")
    sp.add_argument("--no-progress", action="store_true", help="no progress bar")
    sp.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                    help="run the points on this Dask cluster (default: local processes)")
    sp.set_defaults(func=_cmd_sweep)

    ft = subparsers.add_parser(
        "fit", help="identify model parameters from logged engagements (torque, temperature)",
        formatter_class=fmt,
        description="Replay the logged pressure, speeds and oil temperature through the C library and "
                    "fit the free parameters (within the parameter table's ranges) to the logged torque "
                    "and, with thermal parameters, the bulk temperature. Prints each estimate with its "
                    "95 % interval and the correlations, flags parameters the logs do not determine, "
                    "writes the fitted INI and, with --plots, the figures.",
        epilog="logs: offline ECU traces (--every 1), `wetclutch daq` CSVs, decoded CSVs, any python-can\n"
               "log or candump text (Status, Speeds, Thermal and PressureCmd frames)\n\n"
               "example:\n"
               "  wetclutch fit run40.csv run80.csv run120.csv --config firmware_sim/config/default.ini \\\n"
               "      --free friction.mu_static,friction.mu_kinetic,friction.v_stribeck_m_s,friction.k_per_C \\\n"
               "      --temperature-law -o fitted.ini --plots figs/")
    ft.add_argument("logs", nargs="+", help="logged engagements (one replay each)")
    ft.add_argument("--config", required=True, help="base ECU INI file (the start and the fixed values)")
    ft.add_argument("--free", required=True, metavar="SECTION.KEY,...",
                    help="the parameters to fit, comma separated")
    ft.add_argument("--loss", choices=("linear", "soft_l1", "huber", "cauchy"), default="linear",
                    help="robust loss against outliers (default linear)")
    ft.add_argument("--channels", choices=("auto", "torque", "torque,temp", "temp"), default="auto",
                    help="compared quantities (default auto: the temperature too when a thermal "
                         "parameter is free)")
    ft.add_argument("--starts", type=positive(int, "--starts"), default=1,
                    help="multi-start: solves from this many starts, the best kept (default 1)")
    ft.add_argument("--jobs", type=positive(int, "--jobs"), default=None,
                    help="parallel solves of a multi-start (default: the number of CPUs)")
    ft.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                    help="run a multi-start's solves on this Dask cluster")
    ft.add_argument("--command-delay-ms", type=_delay_ms, default=None, metavar="auto|MS",
                    help="CAN logs: the time from a PressureCmd's stamp to its effect (default auto: "
                         "estimated per log from the torque's response)")
    ft.add_argument("--temperature-law", action="store_true",
                    help="also report mu per oil temperature and the law mu0 (1 - k T)")
    ft.add_argument("-o", "--out", type=output_path("-o/--out"), default="fitted.ini",
                    help="fitted INI to write (default fitted.ini)")
    ft.add_argument("--plots", metavar="DIR", type=output_dir("--plots"), default=None,
                    help="write the figures (torque, temperature, mu surface, mu(T)) into DIR")
    ft.add_argument("--lib", default=None, help="path of libwetclutch_py.so (default build/lib/)")
    ft.add_argument("--no-progress", action="store_true", help="no progress bar")
    ft.set_defaults(func=_cmd_fit)

    st = subparsers.add_parser(
        "steady", help="the paper's iterative steady-state method for continuous slip",
        formatter_class=fmt,
        description="Continuous slip at a fixed slip speed and axial force: iterate the paper's "
                    "method (mu -> torque -> heat -> temperature -> mu(T)) with the C library's "
                    "functions, print every iteration and stop when the temperature changes by less "
                    "than --tol-C between iterations.",
        epilog="example:\n  wetclutch steady --config firmware_sim/config/default.ini "
               "--slip-rpm 100 --pressure-kPa 300")
    st.add_argument("--config", required=True, help="ECU INI file")
    st.add_argument("--slip-rpm", type=finite("--slip-rpm"), required=True,
                    help="imposed slip speed")
    grp = st.add_mutually_exclusive_group()
    grp.add_argument("--pressure-kPa", type=finite("--pressure-kPa"), default=None,
                     help="apply pressure (force = p*A_piston - F_spring)")
    grp.add_argument("--force-N", type=finite("--force-N"), default=None,
                     help="axial force directly")
    st.add_argument("--oil-temp-C", type=finite("--oil-temp-C"), default=None,
                    help="oil temperature (default: [oil] temp_C)")
    st.add_argument("--tol-C", type=positive(float, "--tol-C"), default=1e-4,
                    help="convergence: |T_k - T_k-1| < tol (default 1e-4 K)")
    st.add_argument("--max-iter", type=positive(int, "--max-iter"), default=100, help="iteration bound (default 100)")
    st.add_argument("--relax", type=positive(float, "--relax"), default=1.0,
                    help="under-relaxation in (0, 1] (default 1: the plain iteration)")
    st.add_argument("--lib", default=None, help="path of libwetclutch_py.so (default build/lib/)")
    st.set_defaults(func=_cmd_steady)

    sb = subparsers.add_parser(
        "stribeck", help="plot the configured mu-v curve at several temperatures",
        formatter_class=fmt,
        description="Evaluate the configured friction law with the C library over sliding speed at "
                    "several temperatures and mark the lubrication regimes (boundary / mixed / "
                    "hydrodynamic, from the Hersey number eta*omega/p).",
        epilog="example:\n  wetclutch stribeck --config firmware_sim/config/default.ini "
               "--temps 40,80,120 --out stribeck.png")
    sb.add_argument("--config", required=True, help="ECU INI file")
    sb.add_argument("--temps", default="40,80,120", help="temperatures in C, comma separated")
    sb.add_argument("--v-max-m-s", type=positive(float, "--v-max-m-s"), default=20.0,
                    help="highest sliding speed (default 20 m/s)")
    sb.add_argument("--points", type=positive(int, "--points"), default=400, help="points per curve")
    sb.add_argument("--pressure-kPa", type=positive(float, "--pressure-kPa"), default=None,
                    help="contact (face) pressure for the regime (default 300 kPa)")
    sb.add_argument("-o", "--out", type=output_path("-o/--out"), default="stribeck.png",
                    help="figure to write (PNG/SVG)")
    sb.add_argument("--csv", type=output_path("--csv"), default=None,
                    help="also write the curves as CSV")
    sb.add_argument("--lib", default=None, help="path of libwetclutch_py.so (default build/lib/)")
    sb.set_defaults(func=_cmd_stribeck)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m wetclutch.studies ARGS``: the same as ``wetclutch ARGS``."""
    from ..cli import main as wetclutch_main

    return wetclutch_main(argv)
