// wetclutch -- public geometry and kinematics helpers (wc_formulas.h).
#include "wc_geometry.h"

wc_real_t wc_contact_area_m2(wc_real_t ri_m, wc_real_t ro_m) { return wc__area_m2(ri_m, ro_m); }

wc_real_t wc_mean_radius_uniform_wear_m(wc_real_t ri_m, wc_real_t ro_m) { return WC_R(0.5) * (ro_m + ri_m); }

wc_real_t wc_mean_radius_uniform_pressure_m(wc_real_t ri_m, wc_real_t ro_m) {
    return wc__rm_uniform_pressure_m(ri_m, ro_m);
}

wc_real_t wc_mean_radius_m(wc_pressure_law_t law, wc_real_t ri_m, wc_real_t ro_m) { return wc__rm_m(law, ri_m, ro_m); }

void wc__rings_derive(const wc_clutch_params_t *c, int n, wc_rings_t *out) {
    wc__rings_t q;
    wc__rings(c, (n < 1) ? 1 : n, &q);
    for (int i = 0; i < WC_MAX_RINGS; i++) {
        wc__ring_t g;
        wc__ring_at(&q, (i < q.n) ? i : q.n - 1, &g);
        out->arm_m[i] = (i < q.n) ? g.arm : WC_R(0.0);
        out->r_eff_m[i] = g.r_eff;
        out->afrac[i] = (i < q.n) ? g.afrac : WC_R(0.0);
    }
}

// Kinematics of the face.
wc_real_t wc_rpm_to_rad_s(wc_real_t rpm) { return wc__rpm_to_rad_s(rpm); }
wc_real_t wc_rad_s_to_rpm(wc_real_t rad_s) { return wc__rad_s_to_rpm(rad_s); }
wc_real_t wc_slip_rad_s(wc_real_t speed_in_rpm, wc_real_t speed_out_rpm) {
    return wc__rpm_to_rad_s(speed_in_rpm - speed_out_rpm);
}
wc_real_t wc_sliding_speed_m_s(wc_real_t radius_m, wc_real_t omega_rad_s) { return radius_m * omega_rad_s; }
