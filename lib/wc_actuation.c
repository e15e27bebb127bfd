// wetclutch -- actuation's derived constant and the public actuation helpers (wc_formulas.h).
#include "wc_actuation.h"

wc_real_t wc__centrifugal_coef(const wc_params_t *p) {
    const wc_clutch_params_t *c = &p->clutch;
    const wc_real_t a = c->piston_area_m2;
    const wc_real_t ri = c->piston_r_inner_m, r0 = c->oil_r0_m;
    return (WC_R(1.0) - c->dam_fraction) * p->oil.density_kg_m3 * a * WC_R(0.25) *
           (a / WC_PI + WC_R(2.0) * (ri * ri - r0 * r0));
}

wc_real_t wc_centrifugal_force_N(const wc_params_t *p, wc_real_t omega_rad_s) {
    return (p != NULL) ? wc__centrifugal_coef(p) * omega_rad_s * omega_rad_s : WC_R(0.0);
}

wc_real_t wc_axial_force_N(wc_real_t pressure_kPa, wc_real_t piston_area_m2, wc_real_t spring_force_N) {
    return wc__axial_force_N(pressure_kPa, piston_area_m2, spring_force_N);
}

wc_real_t wc_kiss_point_kPa(wc_real_t piston_area_m2, wc_real_t spring_force_N) {
    return (piston_area_m2 > WC_R(0.0)) ? spring_force_N / piston_area_m2 / WC_R(1000.0) : WC_R(0.0);
}

wc_real_t wc_contact_pressure_kPa(wc_real_t force_N, wc_real_t area_m2) {
    return wc__contact_pressure_kPa(force_N, area_m2);
}
