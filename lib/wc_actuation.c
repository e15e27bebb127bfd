// wetclutch -- public actuation helpers (wc_formulas.h).
#include "wc_actuation.h"

wc_real_t wc_axial_force_N(wc_real_t pressure_kPa, wc_real_t piston_area_m2, wc_real_t spring_force_N) {
    return wc__axial_force_N(pressure_kPa, piston_area_m2, spring_force_N);
}

wc_real_t wc_kiss_point_kPa(wc_real_t piston_area_m2, wc_real_t spring_force_N) {
    return (piston_area_m2 > WC_R(0.0)) ? spring_force_N / piston_area_m2 / WC_R(1000.0) : WC_R(0.0);
}

wc_real_t wc_contact_pressure_kPa(wc_real_t force_N, wc_real_t area_m2) {
    return wc__contact_pressure_kPa(force_N, area_m2);
}
