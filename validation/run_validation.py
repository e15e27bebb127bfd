#!/usr/bin/env python3
"""`make validate`: regenerate docs/validation.md and docs/figures/*.png.

Everything in the report is computed here, now: the offline ECU (build/ecu/wetclutch-ecu, the
firmware's float model), the C library through ctypes (build/lib/libwetclutch_py.so) and an
independent double-precision SciPy integration of the same equations (wetclutch.reference).
Each claim is a Check with a number and a tolerance; the script exits 1 if any check fails, after
writing the report (which then says FAIL next to it).
"""
from __future__ import annotations

import argparse
import configparser
import os
import ctypes as C
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT / "host" / "src"))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from wetclutch import reference as ref  # noqa: E402
from wetclutch.studies import clib  # noqa: E402
from wetclutch.studies.common import (Profile, copy_config, get_float, get_str,  # noqa: E402
                                      load_config, parse_profile, set_value)
from wetclutch.studies.steady import run_steady  # noqa: E402
from wetclutch.studies.stribeck import plot_stribeck, stribeck_curves  # noqa: E402
from wetclutch.studies.sweep import plot_sweep, run_offline, run_sweep  # noqa: E402
from wetclutch.studies.trace import STATE_CODES, summarise  # noqa: E402

RPM = 2.0 * math.pi / 60.0
LOCKED = STATE_CODES["LOCKED"]
SLIPPING = STATE_CODES["SLIPPING"]
ROUNDINGS_PER_STEP = 4     # roundings of a temperature per step (update + tridiagonal solve)


# ------------------------------------------------------------------------------ report plumbing

@dataclass
class Check:
    section: str
    name: str
    expected: float
    got: float
    tol_rel: float
    note: str = ""

    @property
    def err(self) -> float:
        if self.expected == 0:
            return abs(self.got)
        return abs(self.got - self.expected) / abs(self.expected)

    @property
    def ok(self) -> bool:
        return math.isfinite(self.got) and self.err <= self.tol_rel


class Report:
    def __init__(self, out_dir: Path):
        self.out_dir = out_dir
        self.fig_dir = out_dir / "figures"
        self.fig_dir.mkdir(parents=True, exist_ok=True)
        self.lines: list[str] = []
        self.checks: list[Check] = []

    def h(self, text: str, level: int = 2) -> None:
        self.lines += ["", "#" * level + " " + text, ""]

    def p(self, text: str = "") -> None:
        """A paragraph (followed by a blank line)."""
        if text:
            self.lines += [text, ""]
        elif self.lines and self.lines[-1] != "":
            self.lines.append("")

    def table(self, head: list[str], rows: list[list[str]]) -> None:
        if self.lines and self.lines[-1] != "":
            self.lines.append("")
        self.lines.append("| " + " | ".join(head) + " |")
        self.lines.append("|" + "|".join("---" for _ in head) + "|")
        for r in rows:
            self.lines.append("| " + " | ".join(r) + " |")
        self.lines.append("")

    def check(self, section: str, name: str, expected: float, got: float, tol_rel: float,
              note: str = "") -> Check:
        c = Check(section, name, float(expected), float(got), tol_rel, note)
        self.checks.append(c)
        return c

    def check_rows(self, checks: list[Check], unit_fmt: str = "{:.6g}") -> None:
        self.table(["quantity", "expected", "model", "rel. error", "tolerance", ""],
                   [[c.name, unit_fmt.format(c.expected), unit_fmt.format(c.got),
                     f"{c.err:.2e}", f"{c.tol_rel:.0e}", "ok" if c.ok else "**FAIL**"]
                    for c in checks])

    def fig(self, fig, name: str, caption: str) -> None:  # type: ignore[no-untyped-def]
        path = self.fig_dir / name
        fig.savefig(path, dpi=100)
        plt.close(fig)
        self.lines += [f"![{caption}](figures/{name})", "", f"*Figure: {caption}*", ""]

    def fig_file(self, name: str, caption: str) -> None:
        self.lines += [f"![{caption}](figures/{name})", "", f"*Figure: {caption}*", ""]


def fmt(x: float, digits: int = 5) -> str:
    return "—" if not math.isfinite(x) else f"{x:.{digits}g}"


# ----------------------------------------------------------------------------------- helpers

class Env:
    def __init__(self, ecu: str | None, lib: str | None):
        self.ecu = ecu
        self.lib = clib.load(lib)
        dbl = os.environ.get("WETCLUTCH_PYLIB_DOUBLE",
                             str(ROOT / "build" / "lib" / "libwetclutch_py_double.so"))
        self.lib_double = clib.load(dbl) if Path(dbl).is_file() else None
        self.default = load_config(ROOT / "firmware_sim" / "config" / "default.ini")
        self.paper = load_config(ROOT / "firmware_sim" / "config" / "paper_example.ini")
        self.dt_s = get_float(self.default, "sim.dt_s")
        self.ecu_runs = 0

    def cfg(self, base: configparser.ConfigParser, **over: object) -> configparser.ConfigParser:
        c = copy_config(base)
        set_value(c, "sim.dt_s", over.pop("dt_s", self.dt_s))
        for k, v in over.items():
            sec, key = k.split("__")
            set_value(c, f"{sec}.{key}", v)
        return c

    def classic(self, base: configparser.ConfigParser, **over: object) -> configparser.ConfigParser:
        """``base`` with ``over``, as the paper's model: the terms added for a transmission
        controller at the values where the full model reduces to the reference
        (wetclutch.reference.REDUCED: an ideal actuator after the kiss point, one thermal mass, a
        fixed h*A, a flooded pack, surface = bulk). The closed forms of sections 2-4 hold for it;
        the added terms are checked in section 5 and in the C tests (tests/lib)."""
        return ref.reduced(self.cfg(base, **over))

    def run(self, cfg: configparser.ConfigParser, profile: str | Profile, duration_s: float,
            every: int = 1) -> dict[str, np.ndarray]:
        self.ecu_runs += 1
        return run_offline(cfg, profile, duration_s, every=every, ecu=self.ecu)


def lock_time(tr: dict[str, np.ndarray]) -> float:
    """First trace time in the LOCKED state (resolved to one trace row)."""
    slipping = np.nonzero(tr["state"] == SLIPPING)[0]
    locked = np.nonzero(tr["state"] == LOCKED)[0]
    after = locked[locked > slipping[0]] if slipping.size else locked[:0]
    return float(tr["t_s"][after[0]]) if after.size else math.nan


def lock_time_interp(tr: dict[str, np.ndarray]) -> float:
    """Lock-up instant inside the step (the sweep summary's lockup_time_s): the library locks
    exactly where the slip, linear in time within a step, reaches zero; it is recovered from the
    last two slipping rows, t = t[k-1] + slip[k-1]/(slip[k-2] - slip[k-1]) * dt."""
    return summarise(tr).lockup_time_s


def ref_params(cfg: configparser.ConfigParser) -> ref.Params:
    return ref.params_from_config(cfg)


def profile_arrays(prof: Profile) -> tuple[np.ndarray, np.ndarray]:
    return np.array(prof.t_s), np.array(prof.pressure_kPa)


# ------------------------------------------------------------------------ 1. worked example

def section_paper(R: Report, E: Env) -> None:
    R.h("1. The paper's worked example, value by value")
    L, d = E.lib, E.lib.dll
    ri, ro, n, mu, F = 0.06, 0.09, 6, 0.08, 4000.0
    A = float(d.wc_contact_area_m2(ri, ro))
    rm = float(d.wc_mean_radius_m(0, ri, ro))
    T = float(d.wc_torque_Nm(n, mu, F, rm))
    ff = float(d.wc_friction_force_per_pair_N(T, n, rm))
    ft = float(d.wc_friction_force_total_N(T, n, rm))
    P = float(d.wc_contact_pressure_kPa(F, A))
    R.p("Seed paper: n = 6 faces, F = 4000 N, mu = 0.08, Ri = 0.06 m, Ro = 0.09 m, uniform wear. "
        "The library's helper functions (float build, as in the firmware) give:")
    R.p()
    cs = [R.check("paper", "mean radius Rm = (Ro+Ri)/2 [m]", 0.075, rm, 1e-6),
          R.check("paper", "torque T = n mu F Rm [N m]", 144.0, T, 1e-6),
          R.check("paper", "friction force per pair F_f = T/(n Rm) [N]", 320.0, ff, 1e-6),
          R.check("paper", "total friction force n F_f [N]", 1920.0, ft, 1e-6),
          R.check("paper", "contact area A = pi(Ro²-Ri²) [m²]", 0.014137, A, 5e-5,
                  "paper rounds to 5 digits"),
          R.check("paper", "contact pressure P = W/A [kPa]", 282.9, P, 2e-4,
                  "paper rounds to 4 digits")]
    R.check_rows(cs)
    # the same through the running model
    cfg = E.cfg(E.paper)
    A_p = get_float(cfg, "clutch.piston_area_m2")
    Fs = get_float(cfg, "clutch.spring_force_N")
    p_kPa = (F + Fs) / A_p / 1e3
    tr = E.run(cfg, f"step:{p_kPa!r}", 1.5)
    slip = tr["state"] == SLIPPING
    tq = tr["torque_Nm"][slip]
    w0 = get_float(cfg, "rig.speed_in_rpm") * RPM
    R.p(f"Running `firmware_sim/config/paper_example.ini` in the offline ECU with a step of "
        f"{p_kPa:g} kPa (W = p·A_piston − F_spring = 4000 N), the input at "
        f"{get_float(cfg, 'rig.speed_in_rpm'):g} rpm stopped by the clutch:")
    R.p()
    cs = [R.check("paper", "ECU axial force while slipping [N]", 4000.0,
                  float(np.median(tr["force_N"][slip])), 1e-5),
          R.check("paper", "ECU torque while slipping, min [N m]", 144.0, float(tq.min()), 1e-5),
          R.check("paper", "ECU torque while slipping, max [N m]", 144.0, float(tq.max()), 1e-5),
          R.check("paper", "ECU mu while slipping", 0.08, float(np.median(tr["mu"][slip])), 1e-5),
          R.check("paper", "sliding speed V = Rm ω at the start [m/s]", 0.075 * w0,
                  float(d.wc_sliding_speed_m_s(rm, w0)), 1e-6),
          R.check("paper", "heat Q = T ω in the first step [W]", 144.0 * w0,
                  float(tr["heat_W"][1]), 2 * E.dt_s * 144.0 / (get_float(cfg, "rig.j_in_kgm2")
                                                                 * w0),
                  "heat is the step mean; ω falls by T·dt/J within the step")]
    R.check_rows(cs)
    R.p(f"({int(slip.sum())} slipping trace rows; the torque is constant at 144 N m until lock-up, "
        "because mu is constant in this config.)")


# ------------------------------------------------------------------------- 2. exact checks

def float_bound(tr: dict[str, np.ndarray], mcp_J_K: float, steps: int | None = None) -> float:
    """Energy error of storing the temperatures in float: ROUNDINGS_PER_STEP roundings of half a
    float step (at the hottest temperature) per model step, all of one sign, times m*cp."""
    n_steps = steps if steps is not None else int(tr["t_s"].size - 1)
    ulp = float(np.spacing(np.float32(max(abs(tr["temp_C"]).max(), abs(tr["temp_max_C"]).max()))))
    return n_steps * mcp_J_K * 0.5 * ulp * ROUNDINGS_PER_STEP


def section_exact(R: Report, E: Env) -> None:
    R.h("2. Exact checks at the default step size")
    R.p(f"Default step: dt = {E.dt_s:g} s (`[sim] dt_s` of default.ini), used for every run below. "
        "The trace is written after every step, so its first LOCKED row resolves the lock-up to one "
        "step; the library locks exactly where the slip (linear in time within a step) reaches "
        "zero, and that instant is recovered from the last two slipping rows (\"inside the "
        "step\").")

    # 2a inertia stop at constant torque
    R.h("2a. Inertia stopped by a constant torque (paper example config)", 3)
    cfg = E.cfg(E.paper, thermal__h_W_m2K=0.0)
    J = get_float(cfg, "rig.j_in_kgm2")
    w0 = get_float(cfg, "rig.speed_in_rpm") * RPM
    m, cp = get_float(cfg, "thermal.mass_kg"), get_float(cfg, "thermal.cp_J_kgK")
    tr = E.run(cfg, "step:400", 2.0)
    T = 144.0
    e_cf = 0.5 * J * w0**2
    cs = [R.check("exact", "lock-up time t = J ω0/T [s] (row of the trace)", J * w0 / T,
                  lock_time(tr), 1.01 * E.dt_s / (J * w0 / T), "resolved to one step"),
          R.check("exact", "lock-up time t = J ω0/T [s] (inside the step)", J * w0 / T,
                  lock_time_interp(tr), 1e-5),
          R.check("exact", "energy E = ½ J ω0² [J]", e_cf, float(tr["energy_J"][-1]), 1e-5),
          R.check("exact", "adiabatic rise ΔT = E/(m cp) [K] (h = 0)", e_cf / (m * cp),
                  float(tr["temp_C"][-1] - tr["temp_C"][0]),
                  max(1e-5, float_bound(tr, m * cp) / e_cf), "float rounding bound")]
    R.check_rows(cs)

    # 2b two free inertias
    R.h("2b. Two free inertias (two_inertia rig, no drive or load torque)", 3)
    cfg = E.cfg(E.paper, rig__type="two_inertia", thermal__h_W_m2K=0.0)
    J1, J2 = get_float(cfg, "rig.j_in_kgm2"), get_float(cfg, "rig.j_out_kgm2")
    w_out0 = get_float(cfg, "rig.speed_out_rpm") * RPM if cfg.has_option("rig", "speed_out_rpm") else 0.0
    dw = w0 - w_out0
    tr = E.run(cfg, "step:400", 2.0)
    e2 = 0.5 * J1 * J2 / (J1 + J2) * dw**2
    t2 = dw / (T * (1.0 / J1 + 1.0 / J2))
    w_final = (J1 * w0 + J2 * w_out0) / (J1 + J2)
    cs = [R.check("exact", "energy E = ½ J1J2/(J1+J2) Δω0² [J]", e2, float(tr["energy_J"][-1]), 1e-5),
          R.check("exact", "lock-up time Δω0/(T(1/J1+1/J2)) [s] (inside the step)", t2,
                  lock_time_interp(tr), 1e-5),
          R.check("exact", "common final speed (J1ω1+J2ω2)/(J1+J2) [rpm]", w_final / RPM,
                  float(tr["speed_out_rpm"][-1]), 1e-5)]
    R.check_rows(cs)

    # 2c energy conservation and adiabatic rise on the full default model
    R.h("2c. Energy conservation and adiabatic rise with the full default model", 3)
    R.p("Default config: Stribeck friction with temperature factor, actuator lag, kiss point, "
        f"open-clutch drag, {get_str(E.default, 'thermal.rings')} radial rings.")
    cfg = E.classic(E.default, thermal__h_W_m2K=0.0)
    J = get_float(cfg, "rig.j_in_kgm2")
    w0 = get_float(cfg, "rig.speed_in_rpm") * RPM
    m, cp = get_float(cfg, "thermal.mass_kg"), get_float(cfg, "thermal.cp_J_kgK")
    tr = E.run(cfg, "step:800", 1.5)
    w_end = float(tr["speed_in_rpm"][-1]) * RPM
    e_kin = 0.5 * J * (w0**2 - w_end**2)
    cs = [R.check("exact", "heat = loss of kinetic energy ½J(ω0²−ω²) [J]", e_kin,
                  float(tr["energy_J"][-1]), 1e-4),
          R.check("exact", "bulk rise = E/(m cp) [K] (h = 0)", float(tr["energy_J"][-1]) / (m * cp),
                  float(tr["temp_C"][-1] - tr["temp_C"][0]),
                  float_bound(tr, m * cp) / float(tr["energy_J"][-1]), "float rounding bound")]
    # heat balance with cooling: m cp ΔT + Σ hA (T - T_oil) dt = E (backward Euler sums at step end)
    cfg = E.classic(E.default, thermal__rings=0)
    hA = get_float(cfg, "thermal.h_W_m2K") * get_float(cfg, "thermal.cool_area_m2")
    oil = get_float(cfg, "oil.temp_C")
    tr = E.run(cfg, "step:800", 3.0)
    t = tr["t_s"]
    loss = float(np.sum(hA * (tr["temp_C"][1:] - oil) * np.diff(t)))
    stored = m * cp * float(tr["temp_C"][-1] - tr["temp_C"][0])
    resid = m * cp * np.diff(tr["temp_C"]) - (tr["heat_W"][1:] * np.diff(t)
                                              - hA * (tr["temp_C"][1:] - oil) * np.diff(t))
    cs.append(R.check("exact", "lumped heat balance m cp ΔT + Σ hA(T−T_oil)dt = E [J]",
                      float(tr["energy_J"][-1]), stored + loss, 1e-3,
                      "cooling summed at step ends, as backward Euler does"))
    R.check_rows(cs)
    ulp = float(np.spacing(np.float32(tr["temp_C"].max())))
    R.p(f"The lumped balance closes to {abs(stored + loss - tr['energy_J'][-1]):.2f} J of "
        f"{tr['energy_J'][-1]:.0f} J. The residual is float rounding, not a modelling error: a float "
        f"temperature near {tr['temp_C'].max():.0f} °C has a resolution of {ulp:.1e} K, and with "
        f"m·cp = {m * cp:g} J/K each step's rounding is worth up to {m * cp * ulp / 2:.1e} J; the "
        f"largest per-step residual of the trace is {np.abs(resid).max():.1e} J and they add up to "
        f"{resid.sum():.2f} J over {resid.size} steps (the cooling decrement is nearly the same every "
        "step, so the rounding does not average out).")
    # the same adiabatic engagement for several ring counts
    rows = []
    lost: dict[int, float] = {}
    bounds: dict[int, float] = {}
    for rings in (0, 1, 2, 4, 8, 16):
        c = E.classic(E.default, thermal__h_W_m2K=0.0, thermal__rings=rings)
        trr = E.run(c, "step:800", 1.5, every=10)
        e_ = float(trr["energy_J"][-1])
        dT_ = float(trr["temp_C"][-1] - trr["temp_C"][0])
        lost[rings] = e_ - m * cp * dT_
        bound = float_bound(trr, m * cp, steps=int(round(1.5 / E.dt_s)))
        R.check("exact", f"adiabatic: m cp ΔT_bulk = E, rings = {rings} [J]", e_, m * cp * dT_,
                max(1e-6, bound / e_), "float rounding bound")
        bounds[rings] = bound
        rows.append([str(rings), f"{e_:.1f}", f"{e_ / (m * cp):.4f}", f"{dT_:.4f}",
                     f"{lost[rings]:+.2f}", f"{bound:.2f}"])
    R.p("Adiabatic (h = 0) engagement of the default clutch by thermal model, 1.5 s. The float "
        f"rounding bound is steps × m·cp × {ROUNDINGS_PER_STEP} × ½ float resolution at the hottest "
        "temperature: the update and the tridiagonal solve round each temperature a few times per "
        "step, and a nearly constant increment rounds the same way every step.")
    R.table(["rings", "heat E [J]", "E/(m cp) [K]", "bulk rise [K]", "E − m cp ΔT [J]",
             "float rounding bound [J]"], rows)
    # the same C code in float and in double: continuous adiabatic slip, clutch step via ctypes
    if E.lib_double is not None:
        rows = []
        for rings in (0, 8, 16):
            cells = [str(rings)]
            for L in (E.lib, E.lib_double):
                c = E.classic(E.default, thermal__h_W_m2K=0.0, thermal__rings=rings)
                model = clib.ClutchModel(L, L.params_from_config(c), E.dt_s)
                t0_C = get_float(c, "oil.temp_C")
                for _ in range(int(round(1.5 / E.dt_s))):
                    out = model.step(800.0, 300.0, 0.0, t0_C)
                e_ = float(out.energy_total_J)
                lost_ = e_ - m * cp * (float(out.temp_C) - t0_C)
                cells += [f"{lost_:+.3g}", f"{abs(lost_) / e_:.1e}"]
                if L is E.lib_double:
                    R.check("exact", f"double build, 1.5 s adiabatic slip, rings = {rings}: "
                            "E − m cp ΔT_bulk [J]", e_, m * cp * (float(out.temp_C) - t0_C), 1e-9)
            rows.append(cells)
        R.p("The same C sources built in double (`-DWC_REAL_DOUBLE`) and driven through the clutch "
            "step (ctypes), 1.5 s of adiabatic slip at 300 rpm and 800 kPa:")
        R.table(["rings", "float: E − m cp ΔT [J]", "float: relative", "double: E − m cp ΔT [J]",
                 "double: relative"], rows)
        R.p("In double the radial model conserves energy to rounding (≤ 1e-9 relative); the float "
            "residuals are the per-step rounding of the temperatures, of the size of the bound "
            "above.")

    # 2d cooling time constant
    R.h("2d. Cooling time constant τ = m cp/(h A)", 3)
    rows = []
    for rings in (0, int(get_float(E.default, "thermal.rings"))):
        cfg = E.classic(E.default, thermal__rings=rings)
        m, cp = get_float(cfg, "thermal.mass_kg"), get_float(cfg, "thermal.cp_J_kgK")
        hA = get_float(cfg, "thermal.h_W_m2K") * get_float(cfg, "thermal.cool_area_m2")
        tau = m * cp / hA
        oil = get_float(cfg, "oil.temp_C")
        tr = E.run(cfg, "step:800", 0.5 + 3.0 * tau, every=10)
        tl = lock_time_interp(tr)
        sel = (tr["t_s"] > tl + 0.5) & (tr["t_s"] < tl + 2.5 * tau)
        excess = tr["temp_C"][sel] - oil
        if np.all(excess > 0):
            tau_fit = -1.0 / np.polyfit(tr["t_s"][sel], np.log(excess), 1)[0]
        else:
            tau_fit = math.nan
            R.p(f"rings = {rings}: the bulk temperature falls below the oil's "
                f"({float(excess.min()):+.2f} K) — heat is lost, see 2c.")
        c = R.check("exact", f"τ fitted to ln(T_bulk−T_oil) after lock-up, rings = {rings} [s]",
                    tau, tau_fit, 5e-3)
        rows.append(c)
    R.check_rows(rows)
    # the same decay in float32 and float64 arithmetic, emulated here
    cdt = np.float32(m) * np.float32(cp) / np.float32(E.dt_s)
    ha32 = np.float32(hA)
    fits = {}
    for dtype in (np.float32, np.float64):
        T = dtype(oil + 34.0)
        c_, h_, o_ = dtype(cdt), dtype(ha32), dtype(oil)
        hist = np.empty(int(2.5 * tau / E.dt_s))
        for k in range(hist.size):
            T = (c_ * T + h_ * o_) / (c_ + h_)
            hist[k] = T
        tt = (np.arange(hist.size) + 1) * E.dt_s
        fits[dtype.__name__] = -1.0 / np.polyfit(tt, np.log(hist - oil), 1)[0]
    R.p("Backward Euler decays by 1/(1+dt/τ) per step, an apparent τ of dt/ln(1+dt/τ) ≈ τ + dt/2: "
        f"an error of {E.dt_s / 2 / tau:.1e}. The larger error of the lumped fit is float "
        "rounding again: the same update T ← (m·cp/dt·T + hA·T_oil)/(m·cp/dt + hA) replayed here "
        f"in float32 gives τ = {fits['float32']:.4f} s and in float64 τ = {fits['float64']:.4f} s "
        f"(exact {tau:.4f} s). At dt = {E.dt_s:g} s each step changes T by only a few hundred "
        "float steps, so the rounding biases slow processes by ~0.2 %; storing the rise above "
        "the oil temperature instead of the absolute temperature would cut it by an order of "
        "magnitude.")

    # 2e steady state vs closed form, ring model vs lumped
    R.h("2e. Steady state and ring model", 3)
    cfg = E.cfg(E.paper, friction__model="linear_temp", friction__k_per_C=0.002,
                friction__t_ref_C=40.0, friction__mu_min=0.02)
    run = run_steady(cfg, slip_rpm=20.0, force_N=4000.0, tol_C=1e-5, max_iter=200, lib=None)
    assert run.closed_form_C is not None
    cs = [R.check("exact", "steady T, paper iteration in Python on lib helpers [°C]",
                  run.closed_form_C, run.temp_C, 1e-5),
          R.check("exact", "steady T, library wc_steady_solve [°C]", run.closed_form_C,
                  run.lib_temp_C, 1e-5)]
    cfg0 = E.cfg(E.paper, thermal__rings=0)
    cfg1 = E.cfg(E.paper, thermal__rings=1)
    a, b = E.run(cfg0, "step:400", 1.5, every=5), E.run(cfg1, "step:400", 1.5, every=5)
    rise_a = float(a["temp_C"].max() - a["temp_C"][0])
    cs.append(R.check("exact", "one ring = lumped: max |ΔT| / rise", 0.0,
                      float(np.max(np.abs(a["temp_C"] - b["temp_C"]))) / rise_a,
                      float_bound(a, 1.0, steps=int(round(1.5 / E.dt_s))) / rise_a,
                      "float rounding bound"))
    cs.append(R.check("exact", "one ring = lumped: torque [N m]", float(np.max(a["torque_Nm"])),
                      float(np.max(b["torque_Nm"])), 1e-5))
    R.check_rows(cs)
    R.p(f"Linear-temperature law on the paper example (k = 0.002 /°C, T_ref = 40 °C) at 20 rpm "
        f"continuous slip: closed form T = {run.closed_form_C:.4f} °C, reached in "
        f"{len(run.iterations)} iterations (contraction factor G·mu0·k = {run.contraction:.3f}). "
        "`wetclutch steady` prints every iteration:")
    R.p()
    import io
    from wetclutch.studies.steady import print_iterations
    buf = io.StringIO()
    print_iterations(run, buf)
    R.lines.append("```")
    R.lines.append("$ wetclutch steady --config <paper_example.ini, friction linear_temp k 0.002 T_ref 40> "
        "--slip-rpm 20 --force-N 4000 --tol-C 1e-5")
    R.lines += buf.getvalue().rstrip().splitlines()
    R.lines += ["```", ""]


# -------------------------------------------------------------------------------- 3. trends

def section_trends(R: Report, E: Env) -> None:
    R.h("3. The paper's trends, each shown by a sweep")
    R.p("On default.ini as the paper's model (one thermal mass, fixed h·A, ideal actuator, flooded "
        "pack: the added terms switched off as in section 2).")
    D = E.classic(E.default)
    J = get_float(D, "rig.j_in_kgm2")
    w0 = get_float(D, "rig.speed_in_rpm") * RPM

    # 3a temperature
    R.h("3a. mu and torque fall as temperature rises", 3)
    res = run_sweep(D, [("oil.temp_C", "20:140:7")], profile="step:800", duration_s=1.5,
                    every=5, ecu=E.ecu, progress=False)
    E.ecu_runs += len(res.rows)
    temps = res.column("oil.temp_C")
    mu_m = res.column("mean_mu")
    tq = res.column("peak_torque_Nm")
    tl = res.column("lockup_time_s")
    res.write_csv(R.fig_dir / "sweep_oil_temp.csv")
    curves = stribeck_curves(D, [40.0, 80.0, 120.0], v_max_m_s=20.0, points=300)
    plot_stribeck(curves, R.fig_dir / "stribeck_default.png",
                  "default lining: μ-v at 40/80/120 °C (rising curve, anti-shudder)")
    fig, axs = plt.subplots(1, 3, figsize=(13, 3.8), constrained_layout=True)
    axs[0].plot(temps, mu_m, "o-")
    axs[0].set_ylabel("mean μ while slipping [-]")
    axs[1].plot(temps, tq, "o-")
    axs[1].set_ylabel("peak torque [N m]")
    axs[2].plot(temps, tl, "o-")
    axs[2].set_ylabel("lock-up time [s]")
    for ax in axs:
        ax.set_xlabel("oil = initial pack temperature [°C]")
        ax.grid(alpha=0.3)
    fig.suptitle("sweep oil.temp_C 20..140 °C, default config, step 800 kPa")
    R.fig(fig, "trend_temperature.png", "temperature sweep: μ and torque fall, lock-up takes longer")
    mono = bool(np.all(np.diff(mu_m) < 0) and np.all(np.diff(tq) < 0))
    R.check("trend", "mean μ and peak torque strictly fall from 20 to 140 °C (1 = yes)", 1.0,
            1.0 if mono else 0.0, 0.0)
    kf = get_float(D, "friction.k_per_C")
    R.p(f"Over 20 → 140 °C the mean μ falls from {mu_m[0]:.4f} to {mu_m[-1]:.4f} "
        f"({(mu_m[-1] / mu_m[0] - 1) * 100:+.1f} %), the peak torque from {tq[0]:.1f} to "
        f"{tq[-1]:.1f} N m and the lock-up time grows from {tl[0]:.3f} to {tl[-1]:.3f} s. "
        f"The default temperature factor is k = {kf:g} /°C, so 120 K of heating costs "
        f"{kf * 120 * 100:.0f} % of μ by construction; the check is that the whole chain "
        "(factor → torque → slower lock-up) shows it. "
        "The paper's own linear law mu0(1 − kT) gives the same direction (section 2e).")
    R.fig_file("stribeck_default.png", "`wetclutch stribeck` on default.ini: μ-v at three "
               "temperatures with the lubrication regimes")

    # 3b faces
    R.h("3b. More plates carry more torque and make more heat", 3)
    R.p("The paper varies n alone, at the same thermal mass: the lumped model (rings = 0, which "
        "needs no plate thickness, so the separator mass is not checked against n plates).")
    Dn = E.cfg(D, thermal__rings=0, thermal__plate_thickness_m=0.0)
    res = run_sweep(Dn, [("clutch.faces", "2:12:6")], profile="step:800", duration_s=2.0,
                    every=5, ecu=E.ecu, progress=False)
    E.ecu_runs += len(res.rows)
    res.write_csv(R.fig_dir / "sweep_faces.csv")
    plot_sweep(res, R.fig_dir / "sweep_faces.png",
               "sweep clutch.faces 2..12 (default config as the paper's model, lumped, inertia stop, step 800 kPa)")
    n = res.column("clutch.faces")
    tq = res.column("peak_torque_Nm")
    q = res.column("peak_heat_W")
    e = res.column("energy_J")
    R.fig_file("sweep_faces.png", "`wetclutch sweep --vary clutch.faces=2:12:6`: torque and heat "
               "power grow with n; the energy of an inertia stop does not")
    lin = np.polyfit(n, tq, 1)
    R.check("trend", "inertia stop: peak torque and peak heat power rise with n (1 = yes)", 1.0,
            1.0 if (np.all(np.diff(tq) > 0) and np.all(np.diff(q) > 0)) else 0.0, 0.0)
    R.check("trend", "inertia-stop energy independent of n: E(12)/E(2)", 1.0, e[-1] / e[0], 1e-3)
    R.p(f"Peak torque rises from {tq[0]:.1f} N m (2 faces) to {tq[-1]:.1f} N m (12 faces), "
        f"{lin[0]:.2f} N m per face; the peak heat power from {q[0] / 1e3:.1f} to {q[-1] / 1e3:.1f} kW. "
        f"In an inertia stop the heat is the inertia's energy, ½Jω0² = {0.5 * J * w0**2:.0f} J, "
        f"for every n — more faces only release it faster. Torque(12)/torque(2) = {tq[-1] / tq[0]:.2f} "
        f"and Q(12)/Q(2) = {q[-1] / q[0]:.2f}, less than 12/2 = 6: with 12 faces the clutch locks "
        "within a few lag time constants, before the applied pressure is complete and after the "
        "slip has already fallen. \"More heat\" in the paper's sense holds per unit time, and per "
        "engagement under continuous slip, where the proportionality is clean:")
    # continuous slip at an imposed speed
    slip_rpm = 200.0
    res2 = run_sweep(Dn, [("clutch.faces", "2:12:6")],
                     profile=parse_profile("step:800").with_constant(speed_in_rpm=slip_rpm,
                                                                       speed_out_rpm=0.0),
                     duration_s=2.0, every=10, ecu=E.ecu, progress=False)
    E.ecu_runs += len(res2.rows)
    e2 = res2.column("energy_J")
    dT2 = res2.column("temp_rise_C")
    R.check("trend", "continuous slip 2 s: E(12)/E(2) (6 less μ(T) of the hotter pack)", 6.0,
            e2[-1] / e2[0], 0.05)
    R.check("trend", "continuous slip: bulk rise grows with n (1 = yes)", 1.0,
            1.0 if np.all(np.diff(dT2) > 0) else 0.0, 0.0)
    fig, axs = plt.subplots(1, 2, figsize=(10, 3.6), constrained_layout=True)
    axs[0].plot(n, e2 / 1e3, "o-")
    axs[0].set_ylabel("heat in 2 s [kJ]")
    axs[1].plot(n, dT2, "o-")
    axs[1].set_ylabel("bulk temperature rise [K]")
    for ax in axs:
        ax.set_xlabel("friction faces n")
        ax.grid(alpha=0.3)
    fig.suptitle(f"continuous slip at {slip_rpm:g} rpm imposed (profile speed columns), 800 kPa, 2 s")
    R.fig(fig, "trend_faces_slip.png", "continuous slip: heat and temperature rise grow with n")
    R.p(f"At {slip_rpm:g} rpm imposed slip for 2 s the heat grows from {e2[0] / 1e3:.2f} kJ (2 faces) to "
        f"{e2[-1] / 1e3:.2f} kJ (12 faces) and the bulk rise from {dT2[0]:.1f} to {dT2[-1]:.1f} K.")

    # 3c hot spot
    section_hotspot(R, E)

    # 3d rise then fall
    R.h("3d. Temperature first rises, then falls, during a long slip with cooling", 3)
    base = E.classic(E.default, rig__j_in_kgm2=2.0, rig__speed_in_rpm=1500.0)
    fig, ax = plt.subplots(figsize=(9, 4.5), constrained_layout=True)
    rows = []
    import tempfile
    from wetclutch.studies.trace import read_trace
    keep = Path(tempfile.mkdtemp(prefix="wetclutch-validate-"))
    hsweep = run_sweep(base, [("thermal.h_W_m2K", "0,400,1000,2500")], profile="step:300",
                       duration_s=12.0, every=20, ecu=E.ecu, progress=False, keep_traces=keep)
    E.ecu_runs += len(hsweep.rows)
    for row in hsweep.rows:
        h = float(row["thermal.h_W_m2K"])  # type: ignore[arg-type]
        tr = read_trace(hsweep.traces[int(row["point"])])  # type: ignore[arg-type]
        t, T = tr["t_s"], tr["temp_C"]
        i = int(np.argmax(T))
        tlk = lock_time_interp(tr)
        ax.plot(t, T, label=f"h = {h:g} W/(m² K)")
        if math.isfinite(tlk):
            ax.axvline(tlk, color=ax.lines[-1].get_color(), ls=":", lw=1)
        falls = float(T[i] - T[-1]) > 0.01
        rows.append([f"{h:g}", fmt(tlk, 4), fmt(float(t[i]), 4) if falls else "— (no fall)",
                     fmt(float(T[i]), 4), fmt(float(T[-1]), 4)])
        if h > 0:
            R.check("trend", f"h = {h:g}: peak inside the run, then a fall of > 1 K (1 = yes)", 1.0,
                    1.0 if (0 < i < len(T) - 1 and T[i] - T[-1] > 1.0) else 0.0, 0.0)
        else:
            R.check("trend", "h = 0: no fall (final = max) (1 = yes)", 1.0,
                    1.0 if T[-1] >= T.max() - 1e-3 else 0.0, 0.0)
    import shutil
    shutil.rmtree(keep, ignore_errors=True)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("bulk pack temperature [°C]")
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title("sweep thermal.h_W_m2K = 0, 400, 1000, 2500 (traces kept)\n"
                 "inertia stop, J = 2 kg m² from 1500 rpm, 300 kPa; dotted: lock-up", fontsize=10)
    R.fig(fig, "trend_rise_fall.png", "long slip: the temperature peaks and falls once cooling "
          "outweighs the falling friction power")
    R.table(["h [W/(m² K)]", "lock-up [s]", "peak at [s]", "peak [°C]", "at 12 s [°C]"], rows)
    R.p("The friction power n·μ·W·Rm·ω falls with the slip speed while the convective loss grows "
        "with the temperature; the maximum sits where they are equal, before lock-up when cooling "
        "is strong, and the pack then cools towards the oil with τ = m·cp/(h·A).")
    h0 = [c for c in R.checks if c.name.startswith("h = 0")][-1]
    if h0.ok:
        R.p("Without cooling (h = 0) the temperature only rises, to E/(m cp).")
    else:
        R.p("Without cooling (h = 0) the temperature should only rise, to E/(m cp); here it falls "
            "after lock-up — the radial model's energy loss of section 2c, not physics.")

    # 3e pressure and speed (two-key sweep)
    R.h("3e. Operating parameters: apply pressure and initial speed (a two-key sweep)", 3)
    res = run_sweep(D, [("profile.pressure_kPa", "400:1400:6"), ("rig.speed_in_rpm", "1500,3000,4500")],
                    profile="step:800", duration_s=2.0, every=10, ecu=E.ecu, progress=False)
    E.ecu_runs += len(res.rows)
    res.write_csv(R.fig_dir / "sweep_pressure_speed.csv")
    plot_sweep(res, R.fig_dir / "sweep_pressure_speed.png",
               "sweep profile.pressure_kPa × rig.speed_in_rpm (default config)")
    R.fig_file("sweep_pressure_speed.png", "`wetclutch sweep --vary profile.pressure_kPa=400:1400:6 "
               "--vary rig.speed_in_rpm=1500,3000,4500`")
    by = {(r["profile.pressure_kPa"], r["rig.speed_in_rpm"]): r for r in res.rows}
    pmin, pmax = 400.0, 1400.0
    R.check("trend", "energy ∝ ω0²: E(4500)/E(1500) at 1400 kPa", 9.0,
            by[(pmax, 4500.0)]["energy_J"] / by[(pmax, 1500.0)]["energy_J"], 2e-3)
    R.check("trend", "higher pressure, earlier lock-up: t(1400)/t(400) < 1 at 3000 rpm (1 = yes)",
            1.0, 1.0 if by[(pmax, 3000.0)]["lockup_time_s"] < by[(pmin, 3000.0)]["lockup_time_s"]
            else 0.0, 0.0)
    r_lo, r_hi = by[(pmin, 3000.0)], by[(pmax, 3000.0)]
    R.p(f"At 3000 rpm, raising the apply pressure from {pmin:g} to {pmax:g} kPa raises the peak "
        f"torque from {r_lo['peak_torque_Nm']:.0f} to {r_hi['peak_torque_Nm']:.0f} N m and the peak "
        f"heat power from {r_lo['peak_heat_W'] / 1e3:.1f} to {r_hi['peak_heat_W'] / 1e3:.1f} kW, and "
        f"shortens the lock-up from {r_lo['lockup_time_s']:.3f} to {r_hi['lockup_time_s']:.3f} s; the "
        f"energy stays {r_lo['energy_J']:.0f} J vs {r_hi['energy_J']:.0f} J: it is set by the inertia "
        "and the speed (∝ ω0²), not by the pressure. Tripling the speed multiplies it by "
        f"{by[(pmax, 4500.0)]['energy_J'] / by[(pmax, 1500.0)]['energy_J']:.3f}.")

    # 3f speed: rising and falling mu-v
    R.h("3f. mu against sliding speed: rising and falling linings", 3)
    fcfg = E.cfg(E.default, friction__mu_static=0.15, friction__mu_kinetic=0.10,
                 friction__viscous_s_per_m=0.0)
    fcurves = stribeck_curves(fcfg, [40.0, 80.0, 120.0], v_max_m_s=20.0, points=300)
    plot_stribeck(fcurves, R.fig_dir / "stribeck_falling.png",
                  "falling lining (μ_static 0.15 > μ_kinetic 0.10): μ falls with speed")
    R.fig_file("stribeck_falling.png", "a falling μ-v curve, the behaviour the paper reports")
    d_mu = curves.curves[1].mu
    f_mu = fcurves.curves[1].mu
    R.check("trend", "falling lining: μ(20 m/s) < μ(0.001 m/s) at 80 °C (1 = yes)", 1.0,
            1.0 if f_mu[-1] < f_mu[0] else 0.0, 0.0)
    R.p(f"The paper says friction falls with speed \"for that material\". The default lining of "
        f"this project is a good paper lining with a rising curve (μ from {d_mu[0]:.3f} near rest to "
        f"{d_mu[-1]:.3f} at 20 m/s at 80 °C), which resists shudder; a falling lining "
        f"(μ_static > μ_kinetic) gives the paper's trend ({f_mu[0]:.3f} → {f_mu[-1]:.3f}). Both are "
        "one config change apart; the model takes either.")


def section_hotspot(R: Report, E: Env) -> None:
    R.h("3c. The hot spot sits at the outer radius under uniform pressure", 3)
    L = E.lib
    rows = []
    fig, ax = plt.subplots(figsize=(8, 4.2), constrained_layout=True)
    slip_rpm, p_kPa, dur = 300.0, 600.0, 2.0
    for law in ("uniform_pressure", "uniform_wear"):
        cfg = E.cfg(E.default, clutch__pressure_law=law)
        p = L.params_from_config(cfg)
        model = clib.ClutchModel(L, p, E.dt_s)
        oil = get_float(cfg, "oil.temp_C")
        out = None
        for _ in range(int(round(dur / E.dt_s))):
            out = model.step(p_kPa, slip_rpm, 0.0, oil)
        assert out is not None
        temps = np.array(model.ring_temps_C())
        N = len(temps)
        ri, ro = get_float(cfg, "clutch.r_inner_m"), get_float(cfg, "clutch.r_outer_m")
        r_c = ri + (np.arange(N) + 0.5) * (ro - ri) / N
        ax.plot(r_c * 1e3, temps, "o-", label=f"{law}")
        rows.append([law, fmt(float(out.temp_C), 5), fmt(float(out.temp_max_C), 5),
                     fmt(float(out.hot_radius_m) * 1e3, 4), fmt(float(r_c[-1]) * 1e3, 4)])
        if law == "uniform_pressure":
            R.check("trend", "uniform pressure: hottest ring is the outermost (hot radius / outer "
                    "ring centre)", float(r_c[-1]), float(out.hot_radius_m), 1e-4)
            R.check("trend", "uniform pressure: ring temperatures rise with radius (1 = yes)", 1.0,
                    1.0 if np.all(np.diff(temps) > 0) else 0.0, 0.0)
            up_spread = float(temps[-1] - temps[0])
        else:
            uw_spread = float(temps.max() - temps.min())
    ax.set_xlabel("ring centre radius [mm]")
    ax.set_ylabel("ring temperature [°C]")
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title(f"radial model, {slip_rpm:g} rpm continuous slip at {p_kPa:g} kPa, after {dur:g} s")
    R.fig(fig, "trend_hotspot.png", "ring temperatures: uniform pressure heats the outer radius most")
    R.table(["pressure law", "bulk [°C]", "hottest [°C]", "hot radius [mm]", "outer ring centre [mm]"],
            rows)
    lsweep = run_sweep(E.cfg(E.default), [("clutch.pressure_law", "uniform_wear,uniform_pressure")],
                       profile=parse_profile(f"step:{p_kPa:g}").with_constant(
                           speed_in_rpm=slip_rpm, speed_out_rpm=0.0),
                       duration_s=dur, every=10, ecu=E.ecu, progress=False)
    E.ecu_runs += len(lsweep.rows)
    excess = {r["clutch.pressure_law"]: float(r["hotspot_rise_C"]) - float(r["temp_rise_C"])  # type: ignore[arg-type]
              for r in lsweep.rows}
    R.check("trend", "offline ECU sweep over the pressure law: hot-spot excess over bulk larger "
            "under uniform pressure (1 = yes)", 1.0,
            1.0 if excess["uniform_pressure"] > excess["uniform_wear"] else 0.0, 0.0)
    R.p("The offline ECU gives the same through `wetclutch sweep --vary "
        "clutch.pressure_law=uniform_wear,uniform_pressure` (same slip, imposed by the profile's "
        f"speed columns): the hot spot runs {excess['uniform_pressure']:.2f} K above the bulk under "
        f"uniform pressure and {excess['uniform_wear']:.2f} K under uniform wear.")
    R.p("With uniform pressure the local heat flux p·μ·v(r) grows with r, so the outer ring is the "
        f"hottest (outer − inner ring: {up_spread:.2f} K; Li et al. 2017 report the maximum at the "
        "outer radius). Under uniform wear p(r)·r is constant, the flux is uniform and the "
        f"profile nearly flat (spread {uw_spread:.2f} K) — the worn-clutch assumption hides the hot "
        "spot. Computed with the C library's clutch step (ctypes), "
        f"{int(get_float(E.default, 'thermal.rings'))} rings.")


# ---------------------------------------------------------------------- 4. SciPy reference

def section_reference(R: Report, E: Env) -> None:
    R.h("4. Agreement with an independent double-precision reference (SciPy)")
    R.p("`wetclutch.reference` (host/src/wetclutch/reference.py, the project's one Python reference "
        "model) integrates the paper's model equations with "
        "`solve_ivp` (DOP853, rtol 1e-11), one profile segment at a time, with events at the kiss "
        "point, zero slip and breakaway. It shares no code with the C library. The lumped thermal "
        "model (rings = 0) is compared, on default.ini as the paper's model (the terms of section 5 "
        "switched off, as in section 2); the ECU runs at the default step in float.")
    P = E.paper
    cases = [
        ("E1 paper example, constant μ", E.cfg(P, thermal__rings=0), "step:400", 1.5),
        ("E2 paper example, linear_temp μ, cooling", E.cfg(
            P, thermal__rings=0, friction__model="linear_temp", friction__k_per_C=0.003,
            friction__t_ref_C=40.0, friction__mu_min=0.02), "step:400", 2.0),
        ("E3 default: Stribeck, lag, kiss point, drag", E.classic(E.default, thermal__rings=0),
         "step:800", 1.5),
        ("E4 default, falling μ-v, ramp 0→1000 kPa in 0.3 s", E.classic(
            E.default, thermal__rings=0, friction__mu_static=0.15, friction__mu_kinetic=0.10,
            friction__viscous_s_per_m=0.0), "ramp:1000:0.3", 1.5),
        ("E5 default, two_inertia rig", E.classic(E.default, thermal__rings=0, rig__type="two_inertia"),
         "step:700", 1.5),
    ]
    rows = []
    worst = 0.0
    overlay = None
    for name, cfg, prof_s, dur in cases:
        prof = parse_profile(prof_s)
        tr = E.run(cfg, prof, dur)
        rp = ref_params(cfg)
        w_out0 = get_float(cfg, "rig.speed_out_rpm") if cfg.has_option("rig", "speed_out_rpm") else 0.0
        rr = ref.simulate(rp, *profile_arrays(prof), dur, speed_out_rpm=w_out0,
                          sample_dt_s=E.dt_s)
        s = summarise(tr)
        rise_ref = rr.peak_temp_C - rp.oil_temp_C
        t = tr["t_s"]
        # the trace's torque of step k uses the pressure the actuator reached at the end of the
        # step (the actuator is stepped first) and the slip at its start: sample the reference
        # at the same instants before comparing the peaks
        slipping = (tr["state"] == SLIPPING) & (t > 0)
        t1, t0 = t[slipping], t[slipping] - E.dt_s
        v0 = np.abs(rr.at("speed_in_rpm", t0) - rr.at("speed_out_rpm", t0)) * RPM * rp.rm_m
        ref_peak = float(np.max(rp.faces * rp.mu(v0, rr.at("temp_C", t0)) * rr.at("force_N", t1)
                                * rp.rm_m))
        dT = np.max(np.abs(tr["temp_C"] - rr.at("temp_C", t))) / rise_ref
        dw = np.max(np.abs(tr["speed_in_rpm"] - rr.at("speed_in_rpm", t))) / rp.speed_in_rpm
        errs = [abs(lock_time_interp(tr) - rr.lockup_time_s) / rr.lockup_time_s,
                abs(s.energy_J - rr.energy_J[-1]) / rr.energy_J[-1],
                abs(s.peak_torque_Nm - ref_peak) / ref_peak,
                abs(float(tr["temp_C"].max()) - rr.peak_temp_C) / rise_ref,
                abs(float(tr["temp_C"][-1]) - float(rr.temp_C[-1])) / rise_ref,
                dT, dw]
        worst = max(worst, max(errs))
        rows.append([name] + [f"{x:.1e}" for x in errs])
        # The pressure of each step is the one the actuator reached at its end, so the apply
        # leads the continuous one by up to one step: a first-order error of the lock-up time
        # bounded by dt/t_lock (at least 3e-3). 4a shows the order: it halves with dt.
        tol_lock = max(3e-3, E.dt_s / rr.lockup_time_s)
        # A peak sampled once per step is resolved to the torque change of one step; a falling
        # lining peaks at lock-up, where the torque rises fastest: at least 2e-2.
        tq_slip = np.abs(tr["torque_Nm"][slipping])
        tol_peak = max(2e-2, float(np.max(np.abs(np.diff(tq_slip[-3:])))) / s.peak_torque_Nm)
        for label, x, tol in zip(("lock-up time", "energy", "peak torque", "peak temperature rise",
                                  "final temperature", "trace temperature", "trace speed"),
                                 errs, (tol_lock, 1e-3, tol_peak, 3e-3, 3e-3, 1e-2, 1e-2)):
            R.check("reference", f"{name}: {label}", 0.0, x, tol)
        if name.startswith("E3"):
            overlay = (tr, rr)
    R.table(["engagement", "lock-up time", "energy", "peak torque", "peak ΔT", "final T (÷rise)",
             "max trace |ΔT| ÷ rise", "max trace |Δn| ÷ n0"], rows)
    R.p(f"Worst relative error over all engagements and measures: {worst:.1e}. Temperatures are "
        "compared as a fraction of the temperature rise, speeds as a fraction of the initial speed. "
        "The lock-up time is the instant inside the step (section 2). The "
        "ECU's torque is held over each step from its start, so the peak torque is compared with "
        "the reference sampled at the step starts (a falling lining's μ jumps towards μ_static "
        "within the last step before lock-up, which no step-start sample sees).")
    if overlay is not None:
        tr, rr = overlay
        fig, axs = plt.subplots(1, 3, figsize=(13, 3.8), constrained_layout=True)
        axs[0].plot(rr.t_s, rr.speed_in_rpm, "k-", lw=3, alpha=0.35, label="SciPy reference")
        axs[0].plot(tr["t_s"], tr["speed_in_rpm"], "C0--", label="offline ECU (float)")
        axs[0].set_ylabel("input speed [rpm]")
        axs[1].plot(rr.t_s, rr.torque_Nm, "k-", lw=3, alpha=0.35)
        axs[1].plot(tr["t_s"], tr["torque_Nm"], "C1--")
        axs[1].set_ylabel("torque [N m]")
        axs[2].plot(rr.t_s, rr.temp_C, "k-", lw=3, alpha=0.35)
        axs[2].plot(tr["t_s"], tr["temp_C"], "C3--")
        axs[2].set_ylabel("bulk temperature [°C]")
        for ax in axs:
            ax.set_xlabel("time [s]")
            ax.grid(alpha=0.3)
        axs[0].set_xlim(0, 1.5 * rr.lockup_time_s)
        axs[1].set_xlim(0, 1.5 * rr.lockup_time_s)
        axs[0].legend()
        fig.suptitle("E3: default config (lumped), ECU vs reference")
        R.fig(fig, "reference_overlay.png", "E3: the ECU trace on top of the SciPy reference")

    # convergence in dt
    R.h("4a. Convergence with the step size", 3)
    cfg_b = E.classic(E.default, thermal__rings=0)
    prof = parse_profile("step:800")
    rp = ref_params(cfg_b)
    rr = ref.simulate(rp, *profile_arrays(prof), 1.0, sample_dt_s=1e-4)
    dts = [E.dt_s * f for f in (8, 4, 2, 1)]
    if E.dt_s / 2 >= 1e-5:
        dts.append(E.dt_s / 2)
    errs_T, errs_e = [], []
    for dt in dts:
        c = copy_config(cfg_b)
        set_value(c, "sim.dt_s", dt)
        tr = E.run(c, prof, 1.0)
        errs_T.append(abs(float(tr["temp_C"].max()) - rr.peak_temp_C) / (rr.peak_temp_C - rp.oil_temp_C))
        errs_e.append(abs(lock_time_interp(tr) - rr.lockup_time_s) / rr.lockup_time_s)
    order = [math.log2(a / b) if b > 0 and a > 0 else math.nan for a, b in zip(errs_e, errs_e[1:])]
    R.table(["dt [s]", "peak ΔT error ÷ rise", "lock-up time error", "observed order (lock-up)"],
            [[f"{dt:g}", f"{a:.2e}", f"{b:.2e}", fmt(o, 3) if i > 0 else ""]
             for i, (dt, a, b, o) in enumerate(zip(dts, errs_T, errs_e, [math.nan] + order))])
    fig, ax = plt.subplots(figsize=(6.5, 4), constrained_layout=True)
    ax.loglog(dts, errs_T, "o-", label="peak temperature rise")
    ax.loglog(dts, errs_e, "s-", label="lock-up time")
    ax.loglog(dts, [errs_e[0] * dt / dts[0] for dt in dts], "k:", label="first order")
    ax.set_xlabel("step dt [s]")
    ax.set_ylabel("relative error vs reference")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    ax.set_title("E3 (default, lumped): error against step size")
    R.fig(fig, "reference_convergence.png", "error against dt: first order, as expected of "
          "backward Euler with the friction torque held over each step")
    good = [o for o in order if math.isfinite(o)]
    if good:
        R.check("reference", "observed order of the lock-up time error (coarsest steps)", 1.0,
                good[0], 0.3, "first-order scheme")
    R.p("The lock-up time error halves with the step: first order, as expected of a scheme that "
        "holds the friction torque of the step start over the step and lags the pressure by "
        "backward Euler. The peak-temperature error is small at every step (it is an integral "
        "of the heat, which is conserved step by step) and reaches the float floor near 4e-5 of "
        "the rise.")


# ------------------------------------------------------------------------- 5. limits

def slab_surface_lead(t_s: np.ndarray, flux_W_m2: np.ndarray, half_thickness_m: float, k: float,
                      rho: float, cp: float, nodes: int = 200) -> np.ndarray:
    """1-D transient conduction through a plate heated equally on both faces (half-thickness L,
    flux q''(t) into x = 0, insulated mid-plane), no cooling; implicit finite volumes on `nodes`
    cells. Returns the surface temperature minus the plate's mean at each t: what the surface
    leads the bulk by."""
    from scipy.linalg import solve_banded

    dx = half_thickness_m / nodes
    alpha = k / (rho * cp)
    T = np.zeros(nodes)
    out = np.zeros(t_s.size)
    for i in range(1, t_s.size):
        dt = t_s[i] - t_s[i - 1]
        r = alpha * dt / dx**2
        ab = np.zeros((3, nodes))
        ab[1, :] = 1 + 2 * r
        ab[1, 0] = 1 + r
        ab[1, -1] = 1 + r
        ab[0, 1:] = -r
        ab[2, :-1] = -r
        rhs = T.copy()
        rhs[0] += flux_W_m2[i] * dt / (rho * cp * dx)
        T = solve_banded((1, 1), ab, rhs)
        # the surface by the half-cell extrapolation of the flux boundary
        out[i] = T[0] + flux_W_m2[i] * dx / (2 * k) - T.mean()
    return out


def section_fit(R: Report, E: Env) -> None:
    """One `wetclutch fit` end to end (validation/fit_example.py): recovered against the hidden values."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import fit_example

    R.h("6. A parameter fit from logged engagements, end to end")
    results: list = []
    R.lines += fit_example.section(R.fig_dir, results).rstrip().splitlines() + [""]
    res = results[0]
    cs = []
    for e in res.estimates:
        hidden = fit_example.HIDDEN[e.name]
        cs.append(R.check("fit", f"{e.name}: hidden value inside the 95 % interval (1 = yes)", 1.0,
                          1.0 if e.lo <= hidden <= e.hi else 0.0, 0.0))
        if e.name in ("friction.mu_static", "friction.mu_kinetic"):
            cs.append(R.check("fit", f"{e.name}: estimate against the hidden value", hidden, e.value, 0.03))
        cs.append(R.check("fit", f"{e.name}: flagged identifiable (1 = yes)", 1.0, 1.0 if e.identifiable else 0.0,
                          0.0))
    R.check_rows(cs)
    E.ecu_runs += 5


def section_limits(R: Report, E: Env) -> None:
    R.h("5. Open clutch, surface temperature, and where the model stops")
    L, d = E.lib, E.lib.dll
    D = E.cfg(E.default)
    p = L.params_from_config(D)
    n = int(p.clutch.faces)
    ri, ro, gap = float(p.clutch.r_inner_m), float(p.clutch.r_outer_m), float(p.oil.drag_gap_m)
    flow = float(p.oil.flow_l_min)

    R.h("5a. Open-clutch drag against speed: the rise, the peak and the fall", 3)
    speeds = [0.0, 250.0, 500.0, 750.0, 1000.0, 1250.0, 1500.0, 2000.0, 2500.0, 3000.0, 4000.0, 5000.0, 6000.0]
    fine = np.linspace(0.0, 6000.0, 241)
    curves: dict[float, np.ndarray] = {}
    films: dict[float, np.ndarray] = {}
    rows = []
    for T_oil in (40.0, 80.0):
        eta = float(d.wc_oil_viscosity_Pa_s(C.byref(p.oil), T_oil))
        film = C.c_float(0.0) if L.real is C.c_float else C.c_double(0.0)
        tq, fl = [], []
        for rpm in fine:
            tq.append(float(d.wc_open_drag_torque_Nm(C.byref(p), eta, rpm * RPM, gap, C.byref(film))))
            fl.append(float(film.value))
        curves[T_oil], films[T_oil] = np.array(tq), np.array(fl)
        for rpm in speeds:
            i = int(round(rpm / 25.0))
            full = float(d.wc_drag_torque_Nm(n, eta, rpm * RPM, ri, ro, gap))
            rows.append([f"{T_oil:g}", f"{rpm:g}", fmt(curves[T_oil][i], 4), fmt(films[T_oil][i], 3),
                         fmt(full, 4), fmt(curves[T_oil][i] * rpm * RPM, 4)])
    R.table(["oil [°C]", "slip [rpm]", "drag [N m]", "film share of the face", "full film [N m]",
             "drag heat [W]"], rows)
    checks = []
    for T_oil in (40.0, 80.0):
        c = curves[T_oil]
        ipk = int(np.argmax(c))
        checks.append(R.check("drag", f"{T_oil:g} °C: peak drag within 0.5-15 N m (1 = yes)", 1.0,
                              1.0 if 0.5 <= c[ipk] <= 15.0 else 0.0, 0.0))
        checks.append(R.check("drag", f"{T_oil:g} °C: drag at 6000 rpm below 60 % of the peak (1 = yes)", 1.0,
                              1.0 if c[-1] < 0.6 * c[ipk] else 0.0, 0.0))
    c40, c80 = curves[40.0], curves[80.0]
    pk40, pk80 = int(np.argmax(c40)), int(np.argmax(c80))
    R.check_rows(checks, "{:.0f}")
    fig, ax = plt.subplots(figsize=(7.0, 3.8))
    for T_oil, style in ((40.0, "-"), (80.0, "--")):
        ax.plot(fine, curves[T_oil], style, label=f"{T_oil:g} °C oil")
    ax.set_xlabel("slip speed [rpm]")
    ax.set_ylabel("open-clutch drag [N m]")
    ax.set_title(f"default pack: {n} faces, {ri * 1e3:g}/{ro * 1e3:g} mm, gap {gap * 1e3:g} mm, "
                 f"lube {flow:g} l/min", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    R.fig(fig, "drag_vs_speed.png", "open-clutch drag of the default pack against slip speed")
    R.p(f"The open pack's drag is the Couette shear of the oil film, T = n·π·η·ω·(Ro⁴−Ri⁴)/(2h) for a "
        f"full film, over the part of the face that the lube flow keeps wetted: a film spun outwards "
        f"needs a flow that grows with the speed, so above a critical speed the supplied "
        f"{flow:g} l/min wets only an inner ring of the face and the drag falls (the film radius of "
        "Yuan, Liu, Hill and Zou, 'An improved hydrodynamic model for open wet transmission "
        "clutches', J. Fluids Eng. 129 (2007), and the aeration that Iqbal et al. (2013) measured in "
        "high-speed drag tests). The viscosity is taken at the film temperature, midway between "
        "the plates and the oil. At 40 °C the drag peaks at "
        f"{c40[pk40]:.2f} N m near {fine[pk40]:.0f} rpm and falls to {c40[-1]:.2f} N m "
        f"({c40[-1] / c40[pk40] * 100:.0f} % of the peak) at 6000 rpm; at 80 °C, with the thinner oil, "
        f"the peak is {c80[pk80]:.2f} N m near {fine[pk80]:.0f} rpm. The full-film column is the "
        "flooded-pack limit (oil.flow_l_min at its maximum); it grows linearly without bound.")
    R.p("What this is compared with: the shape and the order of magnitude of the drag curves in "
        "those two papers (a rise with the shear, a peak of a few N m for a car-size pack between "
        "about 1000 and 2000 rpm, a fall as the film breaks up). Their packs, oils and flows are "
        "not this one's; no point-by-point comparison with their measurements is claimed, and "
        "the critical speed here follows from the flow balance alone (no grooves, no "
        "plate wobble, no surface tension).")

    R.h("5b. The open clutch at 3000 rpm slip for 600 s: the temperature a TCU sees", 3)
    rows = []
    for T_oil in (40.0, 80.0):
        cfg = E.cfg(E.default, rig__type="speed_controlled", oil__temp_C=T_oil)
        prof = parse_profile("step:0").with_constant(speed_in_rpm=3000.0, speed_out_rpm=0.0)
        tr = E.run(cfg, prof, 600.0, every=1000)
        end = {k: float(v[-1]) for k, v in tr.items()}
        warn = float(np.max(tr["temp_max_C"])) >= get_float(D, "thermal.warn_C")
        rows.append([f"{T_oil:g}", fmt(end["drag_torque_Nm"], 4), fmt(end["heat_W"], 4),
                     fmt(end["heat_to_oil_W"], 4), fmt(end["oil_out_C"], 4), fmt(end["temp_C"], 4),
                     fmt(end["temp_surface_C"], 4), fmt(end["temp_max_C"], 4), "yes" if warn else "no"])
        R.check("open", f"{T_oil:g} °C oil: bulk within 15 K of the oil after 600 s (1 = yes)", 1.0,
                1.0 if end["temp_C"] - T_oil <= 15.0 and end["temp_max_C"] - T_oil <= 15.0 and not warn else 0.0,
                0.0)
        R.check("open", f"{T_oil:g} °C oil: the drag heat leaves with the oil once warm", end["heat_W"],
                end["heat_to_oil_W"], 1e-3)
    R.table(["oil [°C]", "drag [N m]", "drag heat [W]", "heat to the oil [W]", "oil outlet [°C]",
             "bulk [°C]", "surface [°C]", "hot spot [°C]", "warn flag"], rows)
    R.p("Offline ECU, default.ini with a speed-controlled rig, pressure 0, 3000 rpm slip, 600 s. The "
        "drag heat goes mostly straight into the oil (oil.drag_heat_to_plates of it into the "
        "plates), the plates are cooled by the lube flow through the effectiveness of the flow "
        "(NTU), and the oil's energy balance gives its outlet temperature: in the steady state all "
        "the drag heat leaves with the oil, and the plates sit a few kelvin above it.")

    R.h("5c. The surface leads the bulk during an engagement: against 1-D conduction", 3)
    th = p.thermal
    k_steel = float(th.conductivity_W_mK)
    rho = float(th.steel_density_kg_m3)
    cp = float(th.cp_J_kgK)
    half = 0.5 * float(th.plate_thickness_m)
    alpha = k_steel / (rho * cp)
    f_sep = float(d.wc_heat_share_separators(C.byref(th)))
    A = float(d.wc_contact_area_m2(ri, ro))
    rows = []
    worst = 0.0
    lumped = E.cfg(E.default, thermal__rings=0)
    cases = [(f"{pk:g} kPa", lumped, f"step:{pk:g}") for pk in (400.0, 700.0, 1500.0, 3000.0)]
    short = E.cfg(lumped, clutch__pressure_lag_s=0.0, rig__j_in_kgm2=0.04, rig__speed_in_rpm=6000.0)
    cases.append(("3000 kPa, J 0.04 kg m² from 6000 rpm", short, "step:3000"))
    fig, ax = plt.subplots(figsize=(7.0, 3.8))
    for label, cfg, prof in cases:
        tr = E.run(cfg, prof, 1.2)
        t = tr["t_s"]
        q = f_sep * np.abs(tr["friction_torque_Nm"] * tr["slip_rpm"] * RPM) / (n * A)
        ref_lead = slab_surface_lead(t, q, half, k_steel, rho, cp)
        model_lead = tr["temp_surface_C"] - tr["temp_C"]
        pk_ref, pk_model = float(ref_lead.max()), float(model_lead.max())
        s = summarise(tr)
        fo = alpha * s.lockup_time_s / half**2
        err = abs(pk_model - pk_ref) / pk_ref
        worst = max(worst, err)
        rows.append([label, fmt(s.lockup_time_s, 3), fmt(float(q.max()) / 1e6, 3), fmt(fo, 3),
                     fmt(pk_ref, 4), fmt(pk_model, 4), f"{err * 100:.1f} %",
                     fmt(float(tr["temp_C"].max() - tr["temp_C"][0]), 4)])
        if label.startswith("700"):
            ax.plot(t, ref_lead, "-", label="1-D conduction (SciPy, 200 cells)")
            ax.plot(t, model_lead, "--", label="model: surface − bulk")
    R.table(["engagement (lumped)", "lock-up [s]", "peak flux [MW/m²]", "Fourier α·t/L²",
             "peak lead, 1-D [K]", "peak lead, model [K]", "difference", "bulk rise [K]"], rows)
    R.check("surface", "peak surface lead within 25 % of 1-D conduction (worst engagement)", 0.0, worst, 0.25,
            "one node through the thickness: the early lead of a sudden flux is under-resolved")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("surface − bulk [K]")
    ax.set_title("default clutch, 700 kPa step (lumped)", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    R.fig(fig, "surface_lead.png", "surface lead over the bulk: model against 1-D conduction")
    R.p(f"The model's surface temperature is the bulk of the separators plus a lead that follows "
        f"q·L/(3k) (the parabolic profile of a plate of half-thickness L heated on both faces) with the "
        f"slab's slowest time constant L²/(π²α); the reference solves the same plate's transient "
        f"conduction with 200 cells (L = {half * 1e3:.2g} mm, k = {k_steel:g} W/(m K), ρ = {rho:g} kg/m³, "
        f"cp = {cp:g} J/(kg K)), driven by the model's own friction heat, of which the separators take "
        f"the effusivity share {f_sep:.3f}. Both are differences to the plate's mean, so cooling "
        f"(slow against the engagement) drops out. The worst peak difference over these engagements "
        f"is {worst * 100:.0f} %: one node is a lag, where the real surface responds to a sudden flux "
        "as √t at first.")

    R.h("5d. What has not been compared with measured data", 3)
    R.p("- No figure in this report is a comparison with a measurement of a real clutch. The checks "
        "compare the model with closed forms, with an independent SciPy integration of the same "
        "equations, and with 1-D conduction; the drag curve is compared with the shape the "
        "literature reports, not with its data.")
    R.p("- The default parameters (lining, oil, geometry, flows, heat-transfer coefficients) are "
        "typical values from the literature and handbooks, not measured on one clutch: fit them "
        "to bench logs before trusting absolute temperatures.")
    R.p("- Uniform wear or uniform pressure are the two limits of the real pressure distribution; "
        "the real one depends on plate stiffness and thermal distortion, and moves between them. "
        "Under uniform wear the contact pressure falls as 1/r, the heat flux p·v per area is the "
        "same at every radius, and the rings stay flat (no hot spot): that is why the default, a "
        "new clutch, is uniform pressure, where the outer rings run hotter.")
    R.p("- μ depends only on sliding speed and temperature (and the table model); pressure "
        "dependence, groove patterns, running-in and the ageing of the ATF are not modelled.")
    R.p("- The Hersey-number regime is a label with fixed thresholds; it does not change μ.")
    R.p("- The steady-state solver uses the lumped model and the sliding speed at Rm.")


# ------------------------------------------------------------------------------------- main

def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out-dir", default=str(ROOT / "docs"))
    ap.add_argument("--ecu", default=None)
    ap.add_argument("--lib", default=None)
    args = ap.parse_args(argv)
    t0 = time.monotonic()
    out_dir = Path(args.out_dir)
    R = Report(out_dir)
    E = Env(args.ecu, args.lib)
    body = Report(out_dir)
    for sec in (section_paper, section_exact, section_trends, section_reference, section_limits, section_fit):
        sec(body, E)
        print(f"validate: {sec.__name__} done ({time.monotonic() - t0:.0f} s)", file=sys.stderr)
    R.checks = body.checks
    n_ok = sum(c.ok for c in R.checks)
    R.p("# Validation report")
    R.p()
    R.p("Generated by `make validate` (validation/run_validation.py); do not edit by hand. Every "
        "number and figure below was produced by that command from this checkout: the offline "
        "ECU `build/ecu/wetclutch-ecu` (the firmware's float model), the C library through "
        "ctypes (`build/lib/libwetclutch_py.so`, float) and an independent SciPy reference.")
    R.p()
    real = "double" if E.lib.is_double else "float"
    R.p(f"**{n_ok} of {len(R.checks)} checks pass.** Library real type: {real}; default step "
        f"dt = {E.dt_s:g} s; {E.ecu_runs} offline-ECU runs.")
    failed = [c for c in R.checks if not c.ok]
    if failed:
        R.p()
        R.p("Failing checks:")
        for c in failed:
            R.p(f"- **FAIL** [{c.section}] {c.name}: expected {c.expected:.6g}, got {c.got:.6g} "
                f"(rel. error {c.err:.2e} > {c.tol_rel:.0e})")
    R.p()
    R.p("Contents: 1. the paper's worked example · 2. exact checks · 3. the paper's trends · "
        "4. agreement with a SciPy reference · 5. where the assumptions stop holding · "
        "6. all checks.")
    R.lines += body.lines
    R.h("7. All checks")
    R.table(["section", "check", "expected", "got", "rel. error", "tolerance", ""],
            [[c.section, c.name, f"{c.expected:.6g}", f"{c.got:.6g}", f"{c.err:.1e}",
              f"{c.tol_rel:.0e}", "ok" if c.ok else "**FAIL**"] for c in R.checks])
    R.p("Rows \"(1 = yes)\" are yes/no claims: expected 1, got 1 or 0, tolerance 0.")
    (out_dir / "validation.md").write_text("\n".join(R.lines).rstrip() + "\n", encoding="utf-8")
    print(f"validate: wrote {out_dir / 'validation.md'}: {n_ok}/{len(R.checks)} checks pass, "
          f"{E.ecu_runs} ECU runs, {time.monotonic() - t0:.0f} s", file=sys.stderr)
    return 0 if not failed else 1


if __name__ == "__main__":
    sys.exit(main())
