"""mu-v (Stribeck) curves of the configured friction law at several temperatures, evaluated by the C
library (wc_mu), with the lubrication regime of each point from the library's Hersey number
(wc_hersey: eta(T)*|omega|/p, omega = v/Rm, thresholds friction.hersey_mixed/hersey_hydro).

Each curve is one temperature T of both the pack (the temperature factor of mu) and the oil (the
viscosity in the Hersey number), i.e. a steady bath at T."""
from __future__ import annotations

import configparser
import csv
import ctypes as C
import os
from dataclasses import dataclass

import numpy as np

from ..outfile import open_output, staged_path
from . import clib
from .common import StudyError, load_config

REGIME_COLOURS = {"boundary": "#d95f02", "mixed": "#7570b3", "hydrodynamic": "#1b9e77"}


@dataclass
class Curve:
    temp_C: float
    v_m_s: np.ndarray
    mu: np.ndarray
    hersey: np.ndarray
    regime: list[str]

    def regime_spans(self) -> list[tuple[str, float, float]]:
        spans: list[tuple[str, float, float]] = []
        start = 0
        for i in range(1, len(self.regime) + 1):
            if i == len(self.regime) or self.regime[i] != self.regime[start]:
                spans.append((self.regime[start], float(self.v_m_s[start]),
                              float(self.v_m_s[i - 1])))
                start = i
        return spans


@dataclass
class Curves:
    curves: list[Curve]
    contact_pressure_kPa: float
    rm_m: float
    model: str
    hersey_mixed: float
    hersey_hydro: float
    source: str


def parse_temps(spec: str) -> list[float]:
    out = []
    for tok in spec.split(","):
        tok = tok.strip()
        try:
            t = float(tok)
        except ValueError:
            raise StudyError(f"bad --temps '{spec}': '{tok}' is not a number") from None
        if not -40.0 <= t <= 300.0:
            raise StudyError(f"bad --temps '{spec}': {t:g} C is outside -40..300 C")
        out.append(t)
    if not out:
        raise StudyError("no temperatures given")
    return out


def stribeck_curves(config: str | os.PathLike[str] | configparser.ConfigParser,
                    temps_C: list[float], v_max_m_s: float = 20.0, points: int = 400,
                    pressure_kPa: float | None = None, v_min_m_s: float = 1e-3,
                    lib: str | os.PathLike[str] | None = None) -> Curves:
    """mu(v, T) over v in [v_min, v_max] (log-spaced) for each T. ``pressure_kPa`` is the contact
    (face) pressure used for the regime, default 300 kPa (a mid facing pressure; typical facings
    see up to ~600 kPa)."""
    if v_max_m_s <= v_min_m_s:
        raise StudyError(f"--v-max-m-s must exceed {v_min_m_s:g} m/s")
    if points < 2:
        raise StudyError("need at least 2 points per curve")
    cfg = load_config(config) if not isinstance(config, configparser.ConfigParser) else config
    L = clib.load(lib)
    p = L.params_from_config(cfg)
    d = L.dll
    rm = float(d.wc_mean_radius_m(p.clutch.pressure_law, p.clutch.r_inner_m, p.clutch.r_outer_m))
    pc = 300.0 if pressure_kPa is None else float(pressure_kPa)
    v = np.geomspace(v_min_m_s, v_max_m_s, points)
    fr = C.byref(p.friction)
    out = []
    for T in temps_C:
        mu = np.array([d.wc_mu(fr, float(x), T) for x in v])
        eta = float(d.wc_oil_viscosity_Pa_s(C.byref(p.oil), T))
        hs = np.array([d.wc_hersey(eta, float(x) / rm, pc) for x in v])
        reg = [clib.REGIMES[int(d.wc_regime(fr, float(h)))] for h in hs]
        out.append(Curve(T, v, mu, hs, reg))
    model = {v_: k for k, v_ in clib.FRICTION_MODELS.items()}[int(p.friction.model)]
    return Curves(out, pc, rm, model, float(p.friction.hersey_mixed),
                  float(p.friction.hersey_hydro), str(config) if not isinstance(
                      config, configparser.ConfigParser) else "config")


def write_curves_csv(curves: Curves, path: str | os.PathLike[str]) -> None:
    with open_output(path, newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["temp_C", "v_m_s", "mu", "hersey", "regime"])
        for c in curves.curves:
            for v, m, h, r in zip(c.v_m_s, c.mu, c.hersey, c.regime):
                w.writerow([f"{c.temp_C:g}", f"{v:.6g}", f"{m:.6g}", f"{h:.6g}", r])


def plot_stribeck(curves: Curves, path: str | os.PathLike[str], title: str | None = None) -> None:
    import matplotlib.pyplot as plt

    fig = make_stribeck_figure(curves, title)
    with staged_path(path) as out:
        fig.savefig(out, dpi=110)
    plt.close(fig)


def make_stribeck_figure(curves: Curves, title: str | None = None):  # type: ignore[no-untyped-def]
    """Top: mu against sliding speed (log axis), one curve per temperature, a dot where the regime
    changes. Bottom: the regime along v for each temperature."""
    import matplotlib
    if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg", "ps", "cairo"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    n = len(curves.curves)
    fig, (ax, axr) = plt.subplots(2, 1, figsize=(9, 6.5 + 0.25 * n), sharex=True,
                                  gridspec_kw={"height_ratios": [3, max(1.0, 0.35 * n)]},
                                  constrained_layout=True)
    cmap = plt.get_cmap("plasma")
    for i, c in enumerate(curves.curves):
        col = cmap(0.1 + 0.75 * i / max(1, n - 1))
        ax.plot(c.v_m_s, c.mu, color=col, lw=2, label=f"T = {c.temp_C:g} °C")
        # mark where the regime changes along the curve
        for j in range(1, len(c.regime)):
            if c.regime[j] != c.regime[j - 1]:
                ax.plot(c.v_m_s[j], c.mu[j], "o", color=col, ms=6, mec="k")
        for name, lo, hi in c.regime_spans():
            axr.barh(i, hi - lo, left=lo, height=0.7, color=REGIME_COLOURS[name], edgecolor="none")
    ax.set_xscale("log")
    ax.set_ylabel("friction coefficient μ [-]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(title="pack and oil temperature", fontsize=9)
    ax.set_title(title or f"μ-v curve ({curves.model} model), regimes at contact pressure "
                 f"{curves.contact_pressure_kPa:g} kPa; ● = regime change")
    axr.set_yticks(range(n), [f"{c.temp_C:g} °C" for c in curves.curves])
    axr.set_xlabel("sliding speed v at the mean radius [m/s]")
    axr.set_title(f"lubrication regime (Hersey η·ω/p: mixed ≥ {curves.hersey_mixed:g}, "
                  f"hydrodynamic ≥ {curves.hersey_hydro:g})", fontsize=10)
    axr.legend(handles=[Patch(color=v, label=k) for k, v in REGIME_COLOURS.items()],
               loc="upper left", fontsize=8, ncol=3)
    axr.set_ylim(-0.6, n - 0.4 + 0.8)
    return fig
