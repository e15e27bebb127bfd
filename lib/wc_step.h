// wetclutch -- the parts of one step that the clutch-only step (wc_clutch.c) and the engagement step
// (wc_engage.c) share, in the order a step uses them: input checks, actuation and the engagement
// bookkeeping, oil viscosity, torque, heat into the thermal model, energy and wear, outputs. Internal;
// inline, so that each step compiles into one straight function (the radial paths are calls: their
// per-ring work dwarfs a call).
#ifndef WC_STEP_H
#define WC_STEP_H

#include "wc_actuation.h"
#include "wc_drag.h"
#include "wc_thermal.h"
#include "wc_torque.h"

#define WC_INIT_MAGIC 0xA5u
#define WC_TORQUE_MAX_NM WC_R(1.0e5)

#define WC_FAULT_NONFINITE 1u
#define WC_FAULT_RANGE 2u

// One input: NaN/Inf -> *last (flagged), out of [lo, hi] -> clamped (flagged); a valid value becomes *last.
static inline wc_real_t wc__sanitize(wc_real_t x, wc_real_t lo, wc_real_t hi, wc_real_t *last, unsigned *flags) {
    if (x >= lo && x <= hi) { // the common case; false for NaN
        *last = x;
        return x;
    }
    if (!wc__fin(x)) {
        *flags |= WC_FAULT_NONFINITE;
        return *last;
    }
    *flags |= WC_FAULT_RANGE;
    x = (x < lo) ? lo : hi;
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

// Actuation of one step: applied pressure and axial force; an engagement starts where the force rises
// from 0. Also refreshes the cached viscosity when the oil temperature changed.
static inline wc_real_t wc__actuate_step(wc_clutch_t *s, wc_real_t cmd_kPa, wc_real_t oil_C) {
    const wc_real_t w = wc__actuate(&s->params->clutch, s->lag_alpha, cmd_kPa, &s->pressure_kPa);
    if (w > WC_R(0.0)) {
        if (s->engaged == 0u) {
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

// Friction torque and capacity at the slip omega and the temperatures at the start of the step;
// ring_Nm[] receives the torque of each ring (lumped: [0]).
static inline void wc__torque(const wc_clutch_t *s, wc_real_t force_N, wc_real_t omega_rad_s, wc_real_t *ring_Nm,
                              wc__torque_t *e) {
#if WC_RADIAL
    if (s->params->thermal.rings != 0) {
        wc__torque_rings(s->params, s->rm_m, s->temp_C, force_N, omega_rad_s, ring_Nm, e);
        return;
    }
#endif
    wc__torque_lumped(s->params, s->rm_m, s->temp_C[0], force_N, omega_rad_s, ring_Nm, e);
}

// Drag torque per slip rad/s of the open pack, N m s (0 while the force is > 0 or drag is off).
static inline wc_real_t wc__drag_c_Nms(const wc_clutch_t *s, wc_real_t force_N) {
    return (force_N > WC_R(0.0)) ? WC_R(0.0) : s->drag_coef_m3 * s->eta_Pa_s;
}

// Heat of the step into the thermal model: ring_Nm[i] * scale_rad_s of friction, drag_W of drag.
static inline void wc__heat(wc_clutch_t *s, const wc_real_t *ring_Nm, wc_real_t scale_rad_s, wc_real_t drag_W,
                            wc_real_t oil_C) {
#if WC_RADIAL
    if (s->params->thermal.rings != 0) {
        wc__thermal_rings(s->params, s->dt_s, s->temp_C, ring_Nm, scale_rad_s, drag_W, oil_C);
        return;
    }
#endif
    s->temp_C[0] = wc__thermal_lumped(&s->params->thermal, s->dt_s, s->temp_C[0], ring_Nm[0] * scale_rad_s + drag_W,
                                      oil_C);
}

// Energies and wear of the step.
static inline void wc__account(wc_clutch_t *s, wc_real_t friction_J, wc_real_t drag_J) {
    const wc_real_t e = friction_J + drag_J;
    s->energy_total_J += e;
    if (s->engaged != 0u) {
        s->energy_engagement_J += e;
    }
    s->wear_energy_J_m2 += friction_J / ((wc_real_t)s->params->clutch.faces * s->area_m2);
}

// The outputs that follow from the state and the step's evaluation (the caller has written the
// speeds, slip, torques, heat and state).
static inline void wc__outputs(const wc_clutch_t *s, wc_real_t force_N, wc_real_t omega_rad_s, const wc__torque_t *e,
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
        wc__thermal_summary(p, s->temp_C, &out->temp_C, &out->temp_max_C, &out->hot_radius_m);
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

#endif // WC_STEP_H
