// wetclutch -- the radial thermal model and the public heat helpers (wc_formulas.h).
#include "wc_thermal.h"

wc_real_t wc_heat_W(wc_real_t torque_Nm, wc_real_t omega_rad_s) { return WC_FABS(torque_Nm * omega_rad_s); }

wc_real_t wc_temp_rise_rate_K_s(wc_real_t heat_W, wc_real_t mass_kg, wc_real_t cp_J_kgK) {
    const wc_real_t c = mass_kg * cp_J_kgK;
    return (c > WC_R(0.0)) ? heat_W / c : WC_R(0.0);
}

#if WC_RADIAL
void wc__thermal_rings(const wc_params_t *p, wc_real_t dt_s, wc_real_t *temp_C, const wc_real_t *ring_Nm,
                       wc_real_t scale_rad_s, wc_real_t drag_heat_W, wc_real_t oil_C) {
    const wc_thermal_params_t *th = &p->thermal;
    const int n = th->rings;
    const wc_real_t c_dt = th->mass_kg * th->cp_J_kgK / dt_s; // heat capacity / dt, W/K
    const wc_real_t ha = th->h_W_m2K * th->cool_area_m2;       // convective conductance, W/K
    wc__rings_t q;
    wc__rings(&p->clutch, n, &q);
    const wc_real_t ri = q.ri, ro = q.ro;
    const bool drag = drag_heat_W > WC_R(0.0);
    const wc_real_t dq = drag ? drag_heat_W / (ro * ro * ro * ro - ri * ri * ri * ri) : WC_R(0.0);
    // Conductance between neighbours at boundary radius r_b: k * (2 pi r_b * thickness) / dr.
    const wc_real_t gk = (n >= 2) ? th->conductivity_W_mK * th->thickness_m * WC_R(2.0) * WC_PI / q.dr : WC_R(0.0);
    // Forward sweep: c' into cp[], d' into temp_C[]; the back substitution yields the new temperatures.
    wc_real_t cp[WC_MAX_RINGS];
    wc_real_t g_prev = WC_R(0.0), cp_prev = WC_R(0.0), dp_prev = WC_R(0.0);
    for (int i = 0; i < WC_MAX_RINGS; i++) {
        if (i >= n) {
            break;
        }
        wc__ring_t g;
        wc__ring_at(&q, i, &g);
        const wc_real_t ci = c_dt * g.afrac;
        const wc_real_t hi = ha * g.afrac;
        const wc_real_t gi = (i < n - 1) ? gk * g.r_hi : WC_R(0.0);
        wc_real_t qi = ring_Nm[i] * scale_rad_s;
        if (drag) {
            const wc_real_t lo2 = g.r_lo * g.r_lo, hi2 = g.r_hi * g.r_hi;
            qi += dq * (hi2 - lo2) * (hi2 + lo2);
        }
        const wc_real_t d = ci * temp_C[i] + qi + hi * oil_C;
        const wc_real_t inv_m = WC_R(1.0) / (ci + hi + g_prev + gi + g_prev * cp_prev); // b_i - a_i c'_(i-1)
        const wc_real_t cpi = -gi * inv_m;
        const wc_real_t dpi = (d + g_prev * dp_prev) * inv_m;
        cp[i] = cpi;
        temp_C[i] = dpi;
        g_prev = gi;
        cp_prev = cpi;
        dp_prev = dpi;
    }
    for (int i = WC_MAX_RINGS - 2; i >= 0; i--) {
        if (i <= n - 2) {
            // cp[i] for i <= n - 2 was written by the forward sweep (the analyzer cannot pair the bounds).
            temp_C[i] -= cp[i] * temp_C[i + 1]; // NOLINT(clang-analyzer-core.UndefinedBinaryOperatorResult)
        }
    }
}

void wc__thermal_summary(const wc_params_t *p, const wc_real_t *temp_C, wc_real_t *bulk_C, wc_real_t *max_C,
                         wc_real_t *hot_radius_m) {
    const int n = p->thermal.rings;
    wc__rings_t q;
    wc__rings(&p->clutch, n, &q);
    int hot = 0;
    wc_real_t bulk = WC_R(0.0);
    for (int i = 0; i < WC_MAX_RINGS; i++) {
        if (i >= n) {
            break;
        }
        const wc_real_t r_lo = q.ri + (wc_real_t)i * q.dr;
        const wc_real_t r_hi = (i == n - 1) ? q.ro : q.ri + (wc_real_t)(i + 1) * q.dr;
        bulk += (r_hi - r_lo) * (r_hi + r_lo) * q.inv_a2 * temp_C[i];
        if (temp_C[i] > temp_C[hot]) {
            hot = i;
        }
    }
    wc__ring_t g;
    wc__ring_at(&q, hot, &g);
    *bulk_C = bulk;
    *max_C = temp_C[hot];
    *hot_radius_m = g.r_eff;
}
#endif
