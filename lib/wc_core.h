// wetclutch -- the step kernels shared by the clutch-only step (wc_clutch.c) and the engagement step
// (wc_engage.c). static inline so that each step compiles into one straight function: on x86-64 every
// call spills the floating-point registers, and the instruction budget of a step is a few hundred.
#ifndef WC_CORE_H
#define WC_CORE_H

#include "wc_internal.h"

#define WC_FAULT_NONFINITE 1u
#define WC_FAULT_RANGE 2u

static inline wc_real_t wc__sanitize(wc_real_t x, wc_real_t lo, wc_real_t hi, wc_real_t *last, unsigned *flags) {
    if (x >= lo && x <= hi) { // the common case; false for NaN
        *last = x;
        return x;
    }
    if (!wc__fin(x)) {
        *flags |= WC_FAULT_NONFINITE;
        return *last;
    }
    if (x < lo) {
        *flags |= WC_FAULT_RANGE;
        x = lo;
    } else if (x > hi) {
        *flags |= WC_FAULT_RANGE;
        x = hi;
    }
    *last = x;
    return x;
}

static inline wc_status_t wc__flags_status(unsigned flags) {
    if ((flags & WC_FAULT_NONFINITE) != 0u) {
        return WC_ERR_NONFINITE;
    }
    return ((flags & WC_FAULT_RANGE) != 0u) ? WC_ERR_RANGE : WC_OK;
}

static inline void wc__count_faults(wc_clutch_t *s, unsigned flags) {
    if ((flags & WC_FAULT_NONFINITE) != 0u && s->faults_nonfinite < UINT32_MAX) {
        s->faults_nonfinite++;
    }
    if ((flags & WC_FAULT_RANGE) != 0u && s->faults_range < UINT32_MAX) {
        s->faults_range++;
    }
}

static inline wc_real_t wc__actuate(wc_clutch_t *s, wc_real_t cmd_kPa, wc_real_t oil_C) {
    const wc_clutch_params_t *c = &s->params->clutch;
    s->pressure_kPa += s->lag_alpha * (cmd_kPa - s->pressure_kPa);
    const wc_real_t w = wc__axial_force_N(s->pressure_kPa, c->piston_area_m2, c->spring_force_N);
    if (w > WC_R(0.0)) {
        if (s->engaged == 0u) {
            // Engagement start: the force rises from 0 in this step.
            s->engaged = 1u;
            s->energy_engagement_J = WC_R(0.0);
            if (s->engagements < UINT32_MAX) {
                s->engagements++;
            }
        }
    } else {
        s->engaged = 0u;
    }
    if (oil_C < s->eta_temp_C || oil_C > s->eta_temp_C) { // oil_C is finite here
        s->eta_temp_C = oil_C;
        s->eta_Pa_s = wc_oil_viscosity_Pa_s(&s->params->oil, oil_C);
    }
    return w;
}

// Radial-model paths: out of line (one copy for both steps; their per-ring cost dwarfs a call).
// WC_RADIAL: with WC_MAX_RINGS = 1 the radial code is compiled out and rings = 1 runs the lumped model
// (the same model: one ring has Rm as its friction radius and the whole mass), which keeps a lumped-only
// firmware image small and its stack shallow.
#define WC_RADIAL (WC_MAX_RINGS > 1)
void wc__eval_rings(const wc_clutch_t *s, wc_real_t force_N, wc_real_t omega_rad_s, wc_real_t *share, wc__eval_t *e);
void wc__thermal_rings(wc_clutch_t *s, wc_real_t *share, wc_real_t scale, wc_real_t drag_heat_W, wc_real_t oil_C);
void wc__out_rings(const wc_clutch_t *s, wc_out_t *out);

// wc__eval_lumped out of line (the engagement step uses it: one copy of the friction law in flash).
void wc__eval_lumped_ool(const wc_clutch_t *s, wc_real_t force_N, wc_real_t omega_rad_s, wc_real_t *share, wc__eval_t *e);

// Lumped evaluation: mu at Rm*|omega| and the bulk temperature.
static inline void wc__eval_lumped(const wc_clutch_t *s, wc_real_t force_N, wc_real_t omega_rad_s, wc_real_t *share,
                                   wc__eval_t *e) {
    const wc_params_t *p = s->params;
    const wc_friction_params_t *f = &p->friction;
    const wc_real_t nw = (wc_real_t)p->clutch.faces * force_N;
    const wc_real_t t = s->temp_C[0];
    const wc_real_t mu = wc__mu(f, s->rm_m * WC_FABS(omega_rad_s), t);
    const wc_real_t mus = wc__mu_static(f, t);
    e->mu_eff = mu;
    e->mu_static = mus;
    e->tf_Nm = nw * mu * s->rm_m;
    e->cap_Nm = nw * mus * s->rm_m;
    share[0] = e->tf_Nm;
    e->drag_c_Nms = (force_N > WC_R(0.0)) ? WC_R(0.0) : s->drag_coef_m3 * s->eta_Pa_s;
}

static inline void wc__eval(const wc_clutch_t *s, wc_real_t force_N, wc_real_t omega_rad_s, wc_real_t *share, wc__eval_t *e) {
#if WC_RADIAL
    if (s->params->thermal.rings != 0) {
        wc__eval_rings(s, force_N, omega_rad_s, share, e);
        return;
    }
#endif
    wc__eval_lumped(s, force_N, omega_rad_s, share, e);
}

static inline void wc__thermal(wc_clutch_t *s, wc_real_t *share, wc_real_t scale, wc_real_t drag_heat_W, wc_real_t oil_C) {
    const wc_thermal_params_t *th = &s->params->thermal;
#if WC_RADIAL
    if (th->rings != 0) {
        wc__thermal_rings(s, share, scale, drag_heat_W, oil_C);
        return;
    }
#endif
    // Lumped backward Euler, closed form.
    const wc_real_t c_dt = th->mass_kg * th->cp_J_kgK / s->dt_s; // heat capacity / dt, W/K
    const wc_real_t ha = th->h_W_m2K * th->cool_area_m2;          // convective conductance, W/K
    const wc_real_t q = share[0] * scale + drag_heat_W;
    s->temp_C[0] = (c_dt * s->temp_C[0] + q + ha * oil_C) / (c_dt + ha);
}

static inline void wc__account(wc_clutch_t *s, wc_real_t friction_J, wc_real_t drag_J) {
    const wc_real_t e = friction_J + drag_J;
    s->energy_total_J += e;
    if (s->engaged != 0u) {
        s->energy_engagement_J += e;
    }
    s->wear_energy_J_m2 += friction_J / ((wc_real_t)s->params->clutch.faces * s->area_m2);
}

static inline void wc__fill_out(const wc_clutch_t *s, wc_real_t force_N, wc_real_t omega_rad_s, const wc__eval_t *e,
                  wc_real_t oil_C, wc_out_t *out) {
    const wc_params_t *p = s->params;
    out->pressure_kPa = s->pressure_kPa;
    out->force_N = force_N;
    out->contact_pressure_kPa = wc__contact_pressure_kPa(force_N, s->area_m2);
    out->mu = e->mu_eff;
    out->mu_static = e->mu_static;
    out->capacity_Nm = e->cap_Nm;
    out->oil_temp_C = oil_C;
    out->eta_Pa_s = s->eta_Pa_s;
    out->hersey = wc__hersey(s->eta_Pa_s, omega_rad_s, out->contact_pressure_kPa);
    out->regime = wc__regime(&p->friction, out->hersey);
    out->energy_engagement_J = s->energy_engagement_J;
    out->energy_total_J = s->energy_total_J;
#if WC_RADIAL
    if (p->thermal.rings != 0) {
        wc__out_rings(s, out);
    } else
#endif
    {
        out->temp_C = s->temp_C[0];
        out->temp_max_C = s->temp_C[0];
        out->hot_radius_m = s->rm_m;
    }
    out->wear_energy_J_m2 = s->wear_energy_J_m2;
    out->wear_depth_m = p->wear.coeff_m3_J * s->wear_energy_J_m2;
    out->lining_remaining = wc__clamp(WC_R(1.0) - out->wear_depth_m / p->wear.allowance_m, WC_R(0.0), WC_R(1.0));
    out->temp_warn = out->temp_max_C >= p->thermal.warn_C;
    out->temp_crit = out->temp_max_C >= p->thermal.crit_C;
    out->engagements = s->engagements;
}


#endif // WC_CORE_H
