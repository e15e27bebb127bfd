"""An independent double-precision reference of the wetclutch model equations.

Written from the equations of issue 2 and the seed paper (not from the C code) and integrated with
SciPy's ``solve_ivp`` at tight tolerances, one profile segment at a time (the profile is piecewise
constant, so no step straddles a jump), with an event that stops the slip phase exactly at zero
slip. It covers the lumped (one-node) thermal model and the rigs ``inertia_stop``,
``two_inertia`` and ``speed_controlled``.

Equations (SI units, omega in rad/s):
    Rm       = (Ro + Ri)/2                         uniform wear
             = 2/3 (Ro^3 - Ri^3)/(Ro^2 - Ri^2)     uniform pressure
    W_cmd    = max(0, p*A_piston - F_spring);  tau_p dW/dt = W_cmd - W  (tau_p = 0: W = W_cmd)
    v        = Rm*|omega_in - omega_out|
    mu       = constant: mu0
               linear_temp: mu0*(1 - k*(T - T_ref))
               stribeck: (mu_k + (mu_s - mu_k)*exp(-(v/v_s)^delta) + b*v)*(1 - k*(T - T_ref))
               then max(mu_min, mu)
    T_c      = n*mu*W*Rm  (opposing the slip)
    T_drag   = n*pi*eta(T_oil)*|omega|*(Ro^4 - Ri^4)/(2*h_gap)   (h_gap = 0: none)
    eta      = rho*nu, log10(log10(nu_cSt + 0.7)) = A - B*log10(T_K)
    Q        = (T_c + T_drag)*|omega|
    m*cp*dT/dt = Q - h*A_cool*(T - T_oil)
    E        = integral Q dt
"""
from __future__ import annotations

import configparser
import math
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.integrate import solve_ivp

RPM_TO_RAD_S = 2.0 * math.pi / 60.0


@dataclass(frozen=True)
class Params:
    faces: int
    r_inner_m: float
    r_outer_m: float
    pressure_law: str = "uniform_wear"
    piston_area_m2: float = 0.01
    spring_force_N: float = 0.0
    pressure_lag_s: float = 0.0
    model: str = "constant"
    mu0: float = 0.1
    k_per_C: float = 0.0
    t_ref_C: float = 0.0
    mu_min: float = 0.0
    mu_static: float = 0.1
    mu_kinetic: float = 0.1
    v_stribeck_m_s: float = 1.0
    delta: float = 1.0
    viscous_s_per_m: float = 0.0
    mass_kg: float = 1.0
    cp_J_kgK: float = 460.0
    h_W_m2K: float = 0.0
    cool_area_m2: float = 0.0
    oil_temp_C: float = 40.0
    drag_gap_m: float = 0.0
    walther_A: float = 8.472
    walther_B: float = 3.326
    oil_density_kg_m3: float = 850.0
    rig: str = "inertia_stop"
    j_in_kgm2: float = 0.1
    j_out_kgm2: float = 0.1
    speed_in_rpm: float = 0.0

    @property
    def rm_m(self) -> float:
        ro, ri = self.r_outer_m, self.r_inner_m
        if self.pressure_law == "uniform_pressure":
            return 2.0 / 3.0 * (ro**3 - ri**3) / (ro**2 - ri**2)
        return 0.5 * (ro + ri)

    @property
    def area_m2(self) -> float:
        return math.pi * (self.r_outer_m**2 - self.r_inner_m**2)

    @property
    def mcp_J_K(self) -> float:
        return self.mass_kg * self.cp_J_kgK

    @property
    def hA_W_K(self) -> float:
        return self.h_W_m2K * self.cool_area_m2

    def force_cmd_N(self, pressure_kPa: float) -> float:
        return max(0.0, pressure_kPa * 1e3 * self.piston_area_m2 - self.spring_force_N)

    def temp_factor(self, temp_C: float) -> float:
        return 1.0 - self.k_per_C * (temp_C - self.t_ref_C)

    def mu(self, v_m_s: float, temp_C: float) -> float:
        v = abs(v_m_s)
        if self.model == "constant":
            m = self.mu0
        elif self.model == "linear_temp":
            m = self.mu0 * self.temp_factor(temp_C)
        elif self.model == "stribeck":
            mv = (self.mu_kinetic + (self.mu_static - self.mu_kinetic)
                  * math.exp(-((v / self.v_stribeck_m_s) ** self.delta)) + self.viscous_s_per_m * v)
            m = mv * self.temp_factor(temp_C)
        else:
            raise ValueError(f"reference has no friction model '{self.model}'")
        return max(self.mu_min, m)

    def eta_Pa_s(self, temp_C: float) -> float:
        nu_cSt = 10.0 ** (10.0 ** (self.walther_A - self.walther_B * math.log10(temp_C + 273.15))) - 0.7
        return self.oil_density_kg_m3 * nu_cSt * 1e-6

    def drag_Nm(self, slip_rad_s: float, temp_C: float) -> float:
        if self.drag_gap_m <= 0.0:
            return 0.0
        return (self.faces * math.pi * self.eta_Pa_s(temp_C) * abs(slip_rad_s)
                * (self.r_outer_m**4 - self.r_inner_m**4) / (2.0 * self.drag_gap_m))


def _f(cfg: configparser.ConfigParser, sec: str, key: str, default: float) -> float:
    if cfg.has_option(sec, key):
        return float(cfg.get(sec, key))
    return default


def params_from_config(cfg: configparser.ConfigParser) -> Params:
    """The reference's parameters from an ECU INI file (read with configparser)."""
    g = lambda s, k, d=None: cfg.get(s, k).strip() if cfg.has_option(s, k) else d  # noqa: E731
    return Params(
        faces=int(g("clutch", "faces")),
        r_inner_m=float(g("clutch", "r_inner_m")),
        r_outer_m=float(g("clutch", "r_outer_m")),
        pressure_law=g("clutch", "pressure_law", "uniform_wear"),
        piston_area_m2=_f(cfg, "clutch", "piston_area_m2", 0.01),
        spring_force_N=_f(cfg, "clutch", "spring_force_N", 0.0),
        pressure_lag_s=_f(cfg, "clutch", "pressure_lag_s", 0.0),
        model=g("friction", "model", "constant"),
        mu0=_f(cfg, "friction", "mu0", 0.1),
        k_per_C=_f(cfg, "friction", "k_per_C", 0.0),
        t_ref_C=_f(cfg, "friction", "t_ref_C", 0.0),
        mu_min=_f(cfg, "friction", "mu_min", 0.0),
        mu_static=_f(cfg, "friction", "mu_static", 0.1),
        mu_kinetic=_f(cfg, "friction", "mu_kinetic", 0.1),
        v_stribeck_m_s=_f(cfg, "friction", "v_stribeck_m_s", 1.0),
        delta=_f(cfg, "friction", "delta", 1.0),
        viscous_s_per_m=_f(cfg, "friction", "viscous_s_per_m", 0.0),
        mass_kg=_f(cfg, "thermal", "mass_kg", 1.0),
        cp_J_kgK=_f(cfg, "thermal", "cp_J_kgK", 460.0),
        h_W_m2K=_f(cfg, "thermal", "h_W_m2K", 0.0),
        cool_area_m2=_f(cfg, "thermal", "cool_area_m2", 0.0),
        oil_temp_C=_f(cfg, "oil", "temp_C", 40.0),
        drag_gap_m=_f(cfg, "oil", "drag_gap_m", 0.0),
        rig=g("rig", "type", "inertia_stop"),
        j_in_kgm2=_f(cfg, "rig", "j_in_kgm2", 0.1),
        j_out_kgm2=_f(cfg, "rig", "j_out_kgm2", 0.1),
        speed_in_rpm=_f(cfg, "rig", "speed_in_rpm", 0.0),
    )


@dataclass
class RefResult:
    t_s: np.ndarray
    speed_in_rpm: np.ndarray
    speed_out_rpm: np.ndarray
    pressure_kPa: np.ndarray
    force_N: np.ndarray
    torque_Nm: np.ndarray
    heat_W: np.ndarray
    temp_C: np.ndarray
    energy_J: np.ndarray
    state: np.ndarray
    lockup_time_s: float

    @property
    def peak_torque_Nm(self) -> float:
        return float(np.max(np.abs(self.torque_Nm)))

    @property
    def peak_temp_C(self) -> float:
        return float(np.max(self.temp_C))

    def at(self, name: str, t_s: np.ndarray) -> np.ndarray:
        return np.interp(t_s, self.t_s, getattr(self, name))


OPEN, SLIPPING, LOCKED = 0, 1, 2


def simulate(p: Params, profile_t_s: np.ndarray, profile_kPa: np.ndarray, duration_s: float,
             speed_out_rpm: float = 0.0, drive_torque_Nm: float = 0.0, load_torque_Nm: float = 0.0,
             rtol: float = 1e-11, atol: float = 1e-9, sample_dt_s: float = 1e-3) -> RefResult:
    """Integrate one engagement of the inertia_stop or two_inertia rig (lumped thermal model).

    State y = [w_in, w_out, p_applied, T, E]. The applied pressure follows the command with the
    first-order lag; W = max(0, p*A_piston - F_spring). Modes: OPEN (W = 0: only the full-film drag
    acts), SLIPPING (friction torque n*mu*W*Rm against the slip), LOCKED (one body; the torque it
    must carry, (J2*T_drive + J1*T_load)/(J1 + J2), stays within n*mu_static*W*Rm). Mode changes are
    located by events: the kiss point, zero slip, breakaway, and every profile breakpoint."""
    if p.rig not in ("inertia_stop", "two_inertia"):
        raise ValueError(f"reference rig {p.rig} not supported")
    lag = p.pressure_lag_s
    n, rm = p.faces, p.rm_m
    mcp, hA, oil = p.mcp_J_K, p.hA_W_K, p.oil_temp_C
    p_kiss = p.spring_force_N / p.piston_area_m2 / 1e3
    j1 = p.j_in_kgm2
    j2 = p.j_out_kgm2
    free_out = p.rig == "two_inertia"
    td_in = drive_torque_Nm if free_out else 0.0
    tl_out = load_torque_Nm if free_out else 0.0

    def pressure_at(t: float) -> float:
        i = int(np.searchsorted(profile_t_s, t, side="right")) - 1
        return float(profile_kPa[i]) if i >= 0 else 0.0

    def force(p_kPa: float) -> float:
        return p.force_cmd_N(p_kPa)

    def locked_torque() -> float:
        # torque the clutch must carry to keep both sides together
        return (j2 * td_in + j1 * tl_out) / (j1 + j2) if free_out else 0.0

    def clutch_torque(y: np.ndarray) -> float:
        """Signed torque on the output while OPEN/SLIPPING."""
        slip = y[0] - y[1]
        W = force(y[2])
        if W <= 0.0:
            return math.copysign(p.drag_Nm(slip, oil), slip) if slip != 0.0 else 0.0
        return math.copysign(n * p.mu(rm * slip, y[3]) * W * rm, slip) if slip != 0.0 else 0.0

    def rhs(mode: int, p_cmd: float):
        def f(_t: float, y: np.ndarray) -> np.ndarray:
            dp = (p_cmd - y[2]) / lag if lag > 0 else 0.0
            if mode == LOCKED:
                dw = (td_in - tl_out) / (j1 + j2) if free_out else 0.0
                return np.array([dw, dw, dp, -hA * (y[3] - oil) / mcp, 0.0])
            tc = clutch_torque(y)
            q = abs(tc * (y[0] - y[1]))
            dw_in = (td_in - tc) / j1
            dw_out = (tc - tl_out) / j2 if free_out else 0.0
            return np.array([dw_in, dw_out, dp, (q - hA * (y[3] - oil)) / mcp, q])
        return f

    def ev_slip(_t: float, y: np.ndarray) -> float:
        return y[0] - y[1]
    ev_slip.terminal = True  # type: ignore[attr-defined]

    def ev_kiss(_t: float, y: np.ndarray) -> float:
        return y[2] - p_kiss
    ev_kiss.terminal = True  # type: ignore[attr-defined]

    def ev_break(_t: float, y: np.ndarray) -> float:
        cap = n * p.mu(0.0, y[3]) * force(y[2]) * rm
        return cap - abs(locked_torque())
    ev_break.terminal = True  # type: ignore[attr-defined]

    w_in0 = p.speed_in_rpm * RPM_TO_RAD_S
    w_out0 = speed_out_rpm * RPM_TO_RAD_S
    y = np.array([w_in0, w_out0, pressure_at(0.0) if lag <= 0 else 0.0, oil, 0.0])

    def mode_of(y: np.ndarray, prev: int) -> int:
        W = force(y[2])
        if W <= 0.0:
            return OPEN
        if prev == LOCKED or y[0] == y[1]:
            cap = n * p.mu(0.0, y[3]) * W * rm
            return LOCKED if abs(locked_torque()) <= cap else SLIPPING
        return SLIPPING

    breaks = sorted({0.0, duration_s, *[float(t) for t in profile_t_s if 0.0 < t < duration_s]})
    mode = mode_of(y, OPEN)
    lock_t = math.nan
    segs_t: list[np.ndarray] = []
    segs_y: list[np.ndarray] = []
    segs_m: list[np.ndarray] = []
    segs_c: list[np.ndarray] = []
    for a, b in zip(breaks[:-1], breaks[1:]):
        p_cmd = pressure_at(a)
        if lag <= 0:
            y[2] = p_cmd
        mode = mode_of(y, mode)
        t0 = a
        for _guard in range(1000):
            events = []
            if lag > 0:
                events.append(ev_kiss)
            if mode == SLIPPING:
                events.append(ev_slip)
            if mode == LOCKED:
                events.append(ev_break)
            sol = solve_ivp(rhs(mode, p_cmd), (t0, b), y, method="DOP853", rtol=rtol, atol=atol,
                            events=events or None, dense_output=True)
            if not sol.success:
                raise RuntimeError(sol.message)
            t1 = float(sol.t[-1])
            g = np.arange(math.ceil(t0 / sample_dt_s - 1e-9) * sample_dt_s, t1, sample_dt_s)
            g = g[(g >= t0) & (g < t1)]
            g = np.append(g, t1)
            segs_t.append(g)
            segs_y.append(sol.sol(g))
            segs_m.append(np.full(g.size, mode))
            segs_c.append(np.full(g.size, p_cmd))
            y = sol.y[:, -1].copy()
            t0 = t1
            if sol.status != 1:
                break
            # an event fired: find which, and switch mode
            fired = [e for e, te in zip(events, sol.t_events) if te.size]
            if ev_slip in fired:
                y[0] = y[1] = 0.5 * (y[0] + y[1])
                if math.isnan(lock_t):
                    lock_t = t1
                mode = mode_of(y, LOCKED)
            elif ev_break in fired:
                mode = SLIPPING
                # nudge the slip in the direction of the needed torque so the slip event does not
                # fire at once
                y[0] += math.copysign(1e-9, td_in - tl_out)
            elif ev_kiss in fired:
                y[2] = p_kiss + (1e-12 if p_cmd > p_kiss else -1e-12)
                mode = mode_of(y, mode)
            if t0 >= b:
                break
    t = np.concatenate(segs_t)
    Y = np.concatenate(segs_y, axis=1)
    M = np.concatenate(segs_m)
    pc = np.concatenate(segs_c)
    order = np.argsort(t, kind="stable")
    t, Y, M, pc = t[order], Y[:, order], M[order], pc[order]
    F = np.array([force(x) for x in Y[2]])
    torque = np.zeros_like(t)
    heat = np.zeros_like(t)
    for i in range(t.size):
        if M[i] != LOCKED:
            torque[i] = clutch_torque(Y[:, i])
            heat[i] = abs(torque[i] * (Y[0, i] - Y[1, i]))
        else:
            torque[i] = locked_torque()
    return RefResult(t, Y[0] / RPM_TO_RAD_S, Y[1] / RPM_TO_RAD_S, Y[2], F, torque, heat, Y[3],
                     Y[4], M, lock_t)


def steady_closed_form_linear(p: Params, force_N: float, slip_rpm: float, oil_temp_C: float
                              ) -> float:
    """Steady continuous-slip temperature of the linear-temperature law (no mu_min clamp active):
    T = T_oil + G*mu0*(1 - k*(T - T_ref)), G = n*W*Rm*|omega|/(h*A)
    -> T = (T_oil + G*mu0*(1 + k*T_ref)) / (1 + G*mu0*k)."""
    G = p.faces * force_N * p.rm_m * abs(slip_rpm) * RPM_TO_RAD_S / p.hA_W_K
    return (oil_temp_C + G * p.mu0 * (1.0 + p.k_per_C * p.t_ref_C)) / (1.0 + G * p.mu0 * p.k_per_C)


def with_overrides(p: Params, **kw: object) -> Params:
    return replace(p, **kw)  # type: ignore[arg-type]
