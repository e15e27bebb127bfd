// wetclutch -- actuation: the applied pressure behind the actuator lag, and the axial force after the
// return spring. Internal.
#ifndef WC_ACTUATION_H
#define WC_ACTUATION_H

#include "wc_math.h"

static inline wc_real_t wc__axial_force_N(wc_real_t pressure_kPa, wc_real_t piston_area_m2, wc_real_t spring_force_N) {
    const wc_real_t w = pressure_kPa * WC_R(1000.0) * piston_area_m2 - spring_force_N;
    return (w > WC_R(0.0)) ? w : WC_R(0.0);
}

static inline wc_real_t wc__contact_pressure_kPa(wc_real_t force_N, wc_real_t area_m2) {
    return (area_m2 > WC_R(0.0)) ? force_N / area_m2 / WC_R(1000.0) : WC_R(0.0);
}

// Weight of the command in one step of the first-order lag: the exact discrete pole 1 - exp(-dt/tau) of a
// command held over the step (1 for no lag).
static inline wc_real_t wc__lag_alpha(wc_real_t dt_s, wc_real_t lag_s) {
    return (lag_s > WC_R(0.0)) ? -WC_EXPM1(-dt_s / lag_s) : WC_R(1.0);
}

// Advances the applied pressure *p_kPa one step toward cmd_kPa and returns the axial force.
static inline wc_real_t wc__actuate(const wc_clutch_params_t *c, wc_real_t alpha, wc_real_t cmd_kPa, wc_real_t *p_kPa) {
    *p_kPa += alpha * (cmd_kPa - *p_kPa);
    return wc__axial_force_N(*p_kPa, c->piston_area_m2, c->spring_force_N);
}

#endif // WC_ACTUATION_H
