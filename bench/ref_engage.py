#!/usr/bin/env python3
"""Independent NumPy/SciPy reference of a wet-clutch engagement on the inertia_stop rig.

Written from the equations of the issue and the seed paper (not from lib/*.c), in double precision,
as a plain time-stepping loop, the way an analyst would write it in Python:

  axial force      W = max(0, p_applied * A_piston - F_spring), first-order lag on the pressure
                   (backward Euler: p += dt/(tau+dt) * (p_cmd - p))
  mean radius      uniform wear (Ro+Ri)/2, uniform pressure 2/3 (Ro^3-Ri^3)/(Ro^2-Ri^2)
  friction         Stribeck mu_v(v) = mu_k + (mu_s-mu_k) exp(-(|v|/v_s)^delta) + b|v|, times the
                   temperature factor (1 - k (T - T_ref)), clamped below at mu_min (or constant /
                   the paper's linear law)
  torque           lumped: T = n mu W Rm; rings: T = n sum 2 pi r^2 p(r) mu(r) dr over equal-width rings,
                   each ring at its own sliding speed and temperature
  drag (open)      T = n pi eta(T_oil) omega (Ro^4-Ri^4) / (2 h), eta from Walther, implicit in omega
  dynamics         J dw_in/dt = -T, output held still; lock-up exactly at zero slip inside the step
  heat             Q = T * mean slip over the step; energy E = sum Q dt
  thermal          lumped m cp dT/dt = Q - h A (T - T_oil); rings: the same per ring (mass and cooling
                   area by ring area) plus radial conduction k (2 pi r t) dT/dr, backward Euler with a
                   banded solve (scipy.linalg.solve_banded)

usage: ref_engage.py --config default.ini [--rings N] [--pressure-kPa P] [--t-end S] [--dt S]
                     [--compare TRACE.csv] [--repeat N]
Prints `key: value` lines (results, time per engagement).
"""
import argparse
import configparser
import csv
import math
import sys
import time

import numpy as np
from scipy.linalg import solve_banded


class Model:
    def __init__(self, cfg, rings=None, dt=None):
        c, f, th, oil, rig = (cfg['clutch'], cfg['friction'], cfg['thermal'], cfg['oil'], cfg['rig'])
        g = lambda s, k, d=None: float(s.get(k, d)) if s.get(k, d) is not None else None
        self.n = int(c['faces'])
        self.ri, self.ro = g(c, 'r_inner_m'), g(c, 'r_outer_m')
        self.law = c.get('pressure_law', 'uniform_wear').strip()
        self.a_piston, self.f_spring = g(c, 'piston_area_m2'), g(c, 'spring_force_N', 0.0)
        self.tau = g(c, 'pressure_lag_s', 0.0)
        self.model = f.get('model', 'constant').strip()
        self.mu0, self.k, self.tref = g(f, 'mu0', 0.1), g(f, 'k_per_C', 0.0), g(f, 't_ref_C', 0.0)
        self.mu_min, self.mu_s, self.mu_k = g(f, 'mu_min', 0.0), g(f, 'mu_static', 0.1), g(f, 'mu_kinetic', 0.1)
        self.vs, self.delta, self.b = g(f, 'v_stribeck_m_s', 1.0), g(f, 'delta', 1.0), g(f, 'viscous_s_per_m', 0.0)
        self.m, self.cp = g(th, 'mass_kg'), g(th, 'cp_J_kgK')
        self.h, self.a_cool = g(th, 'h_W_m2K', 0.0), g(th, 'cool_area_m2', 0.0)
        self.rings = int(th.get('rings', 0)) if rings is None else rings
        self.kc, self.thick = g(th, 'conductivity_W_mK', 45.0), g(th, 'thickness_m', 0.008)
        self.t_oil, self.gap = g(oil, 'temp_C'), g(oil, 'drag_gap_m', 0.0)
        self.wa, self.wb = g(oil, 'walther_a', 8.472), g(oil, 'walther_b', 3.326)
        self.rho = g(oil, 'density_kg_m3', 850.0)
        self.j_in = g(rig, 'j_in_kgm2')
        self.w0 = g(rig, 'speed_in_rpm') * 2.0 * math.pi / 60.0
        self.dt = dt if dt is not None else float(cfg['sim'].get('dt_s', 0.001)) if 'sim' in cfg else 0.001
        ri, ro = self.ri, self.ro
        self.rm = (ro + ri) / 2 if self.law == 'uniform_wear' else \
            2.0 / 3.0 * (ro ** 3 - ri ** 3) / (ro ** 2 - ri ** 2)
        # rings: equal width, area fractions, ring mean friction radii, torque weights per unit mu
        nr = max(self.rings, 1)
        e = np.linspace(ri, ro, nr + 1)
        self.edges = e
        self.frac = (e[1:] ** 2 - e[:-1] ** 2) / (ro ** 2 - ri ** 2)
        if self.law == 'uniform_wear':
            # p(r) r = C, W = 2 pi C (Ro - Ri) per face; torque per face of a ring / W
            self.tw = (e[1:] ** 2 - e[:-1] ** 2) / 2.0 / (ro - ri)
            self.r_ring = (e[1:] + e[:-1]) / 2.0
        else:
            self.tw = (e[1:] ** 3 - e[:-1] ** 3) / 3.0 * 2.0 / (ro ** 2 - ri ** 2)
            self.r_ring = 2.0 / 3.0 * (e[1:] ** 3 - e[:-1] ** 3) / (e[1:] ** 2 - e[:-1] ** 2)
        self.drag_w = (e[1:] ** 4 - e[:-1] ** 4) / (ro ** 4 - ri ** 4)
        self.cap = self.m * self.cp * self.frac
        self.hA = self.h * self.a_cool * self.frac
        centres = (e[1:] + e[:-1]) / 2.0
        self.g_cond = self.kc * 2.0 * math.pi * e[1:-1] * self.thick / np.diff(centres)

    def eta(self, temp_c):
        nu_cst = 10.0 ** (10.0 ** (self.wa - self.wb * math.log10(temp_c + 273.15))) - 0.7
        return nu_cst * 1e-6 * self.rho

    def mu(self, v, temp_c):
        v = np.abs(v)
        if self.model == 'constant':
            return np.full_like(np.asarray(v, dtype=float), self.mu0)
        if self.model == 'linear_temp':
            base = self.mu0
        else:
            base = self.mu_k + (self.mu_s - self.mu_k) * np.exp(-(v / self.vs) ** self.delta) + self.b * v
        return np.maximum(self.mu_min, base * (1.0 - self.k * (temp_c - self.tref)))

    def run(self, p_cmd_kpa, t_end):
        dt, n_steps = self.dt, int(round(t_end / self.dt))
        nr = max(self.rings, 1)
        temp = np.full(nr, self.t_oil)
        w, p_a, energy = self.w0, 0.0, 0.0
        locked = False
        alpha = dt / (self.tau + dt)
        drag_coef = 0.0 if self.gap <= 0 else \
            self.n * math.pi * (self.ro ** 4 - self.ri ** 4) / (2.0 * self.gap)
        eta = self.eta(self.t_oil)
        out = {k: np.zeros(n_steps) for k in ('t', 'torque', 'speed', 'temp', 'temp_max', 'energy', 'state')}
        ab = np.zeros((3, nr))
        for k in range(n_steps):
            p_a += alpha * (p_cmd_kpa(k * dt) - p_a)
            force = max(0.0, p_a * 1e3 * self.a_piston - self.f_spring)
            if force <= 0.0:
                locked = False
                w_new = w / (1.0 + dt * drag_coef * eta / self.j_in)
                torque = drag_coef * eta * w_new
                q_energy = torque * 0.5 * (w + w_new) * dt
                q_ring = q_energy / dt * self.drag_w
                w, state = w_new, 0
            elif locked or w == 0.0:
                locked, torque, q_energy, q_ring, state = True, 0.0, 0.0, np.zeros(nr), 2
                w = 0.0
            else:
                v = self.r_ring * abs(w) if self.rings > 0 else self.rm * abs(w)
                mu = self.mu(v, temp)
                if self.rings > 0:
                    t_ring = self.n * force * self.tw * mu
                else:
                    t_ring = np.array([self.n * float(mu[0]) * force * self.rm])
                torque = float(t_ring.sum())
                dw = torque / self.j_in * dt
                if dw >= abs(w):
                    t_star = abs(w) * self.j_in / torque
                    q_energy = torque * 0.5 * abs(w) * t_star
                    w, locked, state = 0.0, True, 2
                else:
                    w_new = w - math.copysign(dw, w)
                    q_energy = torque * 0.5 * (abs(w) + abs(w_new)) * dt
                    w, state = w_new, 1
                q_ring = q_energy / dt * t_ring / torque
            energy += q_energy
            # backward Euler thermal step
            if self.rings > 0:
                ab[:] = 0.0
                ab[1] = self.cap / dt + self.hA
                ab[1, :-1] += self.g_cond
                ab[1, 1:] += self.g_cond
                ab[0, 1:] = -self.g_cond
                ab[2, :-1] = -self.g_cond
                rhs = self.cap / dt * temp + q_ring + self.hA * self.t_oil
                temp = solve_banded((1, 1), ab, rhs)
            else:
                c_tot, ha = self.m * self.cp, self.h * self.a_cool
                temp = np.array([(c_tot / dt * temp[0] + q_energy / dt + ha * self.t_oil) / (c_tot / dt + ha)])
            out['t'][k] = (k + 1) * dt
            out['torque'][k] = torque
            out['speed'][k] = w * 60.0 / (2.0 * math.pi)
            out['temp'][k] = float(np.dot(self.frac, temp)) if self.rings > 0 else temp[0]
            out['temp_max'][k] = float(temp.max())
            out['energy'][k] = energy
            out['state'][k] = state
        return out


def summary(o):
    lock = np.nonzero(o['state'] == 2)[0]
    return {
        'lock_time_s': float(o['t'][lock[0]]) if len(lock) else float('nan'),
        'energy_J': float(o['energy'][-1]),
        'peak_torque_Nm': float(o['torque'].max()),
        'temp_end_C': float(o['temp'][-1]),
        'temp_max_peak_C': float(o['temp_max'].max()),
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--config', required=True)
    ap.add_argument('--rings', type=int)
    ap.add_argument('--pressure-kPa', type=float, default=500.0)
    ap.add_argument('--step-at-s', type=float, default=0.02)
    ap.add_argument('--t-end', type=float, default=1.5)
    ap.add_argument('--dt', type=float)
    ap.add_argument('--repeat', type=int, default=1)
    ap.add_argument('--prefix', default='py_')
    args = ap.parse_args()
    cfg = configparser.ConfigParser(inline_comment_prefixes=('#', ';'))
    if not cfg.read(args.config):
        print(f'ref_engage: cannot read {args.config}', file=sys.stderr)
        return 2
    model = Model(cfg, rings=args.rings, dt=args.dt)
    profile = lambda t: args.pressure_kPa if t >= args.step_at_s - 1e-12 else 0.0
    best = float('inf')
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        out = model.run(profile, args.t_end)
        best = min(best, time.perf_counter() - t0)
    for key, val in summary(out).items():
        print(f'{args.prefix}{key}: {val:.9g}')
    print(f'{args.prefix}rings: {model.rings}')
    print(f'{args.prefix}steps: {len(out["t"])}')
    print(f'{args.prefix}seconds_per_engagement: {best:.6g}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
