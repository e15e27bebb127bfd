// wetclutch -- the pack's temperatures: a lumped mass, or equal-width rings that conduct radially, each
// heated by its own friction torque and cooled by convection to the oil (backward Euler). Internal.
#ifndef WC_THERMAL_H
#define WC_THERMAL_H

#include "wc_geometry.h"
#include "wc_torque.h"

// Lumped backward Euler, closed form: the new temperature after dt with heat q_W in.
static inline wc_real_t wc__thermal_lumped(const wc_thermal_params_t *th, wc_real_t dt_s, wc_real_t temp_C, wc_real_t q_W,
                                           wc_real_t oil_C) {
    const wc_real_t c_dt = th->mass_kg * th->cp_J_kgK / dt_s; // heat capacity / dt, W/K
    const wc_real_t ha = th->h_W_m2K * th->cool_area_m2;       // convective conductance, W/K
    return (c_dt * temp_C + q_W + ha * oil_C) / (c_dt + ha);
}

// Rings: ring i receives ring_Nm[i] * scale_rad_s of friction heat and its share of drag_heat_W (spread
// like the drag torque, ~ r_hi^4 - r_lo^4); temp_C[] is advanced by one tridiagonal (Thomas) solve.
void wc__thermal_rings(const wc_params_t *p, wc_real_t dt_s, wc_real_t *temp_C, const wc_real_t *ring_Nm,
                       wc_real_t scale_rad_s, wc_real_t drag_heat_W, wc_real_t oil_C);

// Rings: bulk (area-weighted mean, ring masses are proportional to their areas), hottest ring, its radius.
void wc__thermal_summary(const wc_params_t *p, const wc_real_t *temp_C, wc_real_t *bulk_C, wc_real_t *max_C,
                         wc_real_t *hot_radius_m);

#endif // WC_THERMAL_H
