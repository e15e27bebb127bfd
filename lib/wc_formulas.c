// wetclutch -- pure helpers: one function per formula.
#include "wc_internal.h"

#define WC_LN10 WC_R(2.302585092994046)

wc_real_t wc_contact_area_m2(wc_real_t ri_m, wc_real_t ro_m) {
    return (ro_m > ri_m) ? WC_PI * (ro_m * ro_m - ri_m * ri_m) : WC_R(0.0);
}

wc_real_t wc_mean_radius_uniform_wear_m(wc_real_t ri_m, wc_real_t ro_m) { return WC_R(0.5) * (ro_m + ri_m); }

wc_real_t wc_mean_radius_uniform_pressure_m(wc_real_t ri_m, wc_real_t ro_m) {
    if (!(ro_m > ri_m)) {
        return WC_R(0.5) * (ro_m + ri_m);
    }
    // (Ro^3-Ri^3)/(Ro^2-Ri^2) = (Ro^2+Ro*Ri+Ri^2)/(Ro+Ri): no cancellation for close radii.
    return WC_R(2.0) / WC_R(3.0) * (ro_m * ro_m + ro_m * ri_m + ri_m * ri_m) / (ro_m + ri_m);
}

wc_real_t wc_mean_radius_m(wc_pressure_law_t law, wc_real_t ri_m, wc_real_t ro_m) {
    return (law == WC_LAW_UNIFORM_PRESSURE) ? wc_mean_radius_uniform_pressure_m(ri_m, ro_m)
                                            : wc_mean_radius_uniform_wear_m(ri_m, ro_m);
}

wc_real_t wc_axial_force_N(wc_real_t pressure_kPa, wc_real_t piston_area_m2, wc_real_t spring_force_N) {
    return wc__axial_force_N(pressure_kPa, piston_area_m2, spring_force_N);
}

wc_real_t wc_kiss_point_kPa(wc_real_t piston_area_m2, wc_real_t spring_force_N) {
    return (piston_area_m2 > WC_R(0.0)) ? spring_force_N / piston_area_m2 / WC_R(1000.0) : WC_R(0.0);
}

wc_real_t wc_contact_pressure_kPa(wc_real_t force_N, wc_real_t area_m2) { return wc__contact_pressure_kPa(force_N, area_m2); }

wc_real_t wc_rpm_to_rad_s(wc_real_t rpm) { return wc__rpm_to_rad_s(rpm); }
wc_real_t wc_rad_s_to_rpm(wc_real_t rad_s) { return wc__rad_s_to_rpm(rad_s); }

wc_real_t wc_slip_rad_s(wc_real_t speed_in_rpm, wc_real_t speed_out_rpm) {
    return wc_rpm_to_rad_s(speed_in_rpm - speed_out_rpm);
}

wc_real_t wc_sliding_speed_m_s(wc_real_t radius_m, wc_real_t omega_rad_s) { return radius_m * omega_rad_s; }

wc_real_t wc_torque_Nm(int faces, wc_real_t mu, wc_real_t force_N, wc_real_t rm_m) {
    return (wc_real_t)faces * mu * force_N * rm_m;
}

wc_real_t wc_friction_force_per_pair_N(wc_real_t torque_Nm, int faces, wc_real_t rm_m) {
    if (faces < 1 || !(rm_m > WC_R(0.0))) {
        return WC_R(0.0);
    }
    return torque_Nm / ((wc_real_t)faces * rm_m);
}

wc_real_t wc_friction_force_total_N(wc_real_t torque_Nm, int faces, wc_real_t rm_m) {
    return (wc_real_t)faces * wc_friction_force_per_pair_N(torque_Nm, faces, rm_m);
}

wc_real_t wc_mu_linear_temp(wc_real_t mu0, wc_real_t k_per_C, wc_real_t temp_C, wc_real_t t_ref_C) {
    return mu0 * (WC_R(1.0) - k_per_C * (temp_C - t_ref_C));
}

wc_real_t wc_mu_stribeck(wc_real_t v_m_s, wc_real_t mu_static, wc_real_t mu_kinetic,
                         wc_real_t v_stribeck_m_s, wc_real_t delta, wc_real_t viscous_s_per_m) {
    return wc__stribeck(v_m_s, mu_static, mu_kinetic, v_stribeck_m_s, delta, viscous_s_per_m);
}

// Index i and weight w with x between a[i] and a[i+1] (clamped to the ends); n >= 2.
static WC_ALWAYS_INLINE void wc__bracket(const wc_real_t *a, int n, wc_real_t x, int *idx, wc_real_t *w) {
    if (!(x > a[0])) {
        *idx = 0;
        *w = WC_R(0.0);
        return;
    }
    if (!(x < a[n - 1])) {
        *idx = n - 2;
        *w = WC_R(1.0);
        return;
    }
    int i = 0;
    for (int k = 1; k < WC_TABLE_MAX_DIM - 1; k++) {
        if (k >= n - 1 || x < a[k]) {
            break;
        }
        i = k;
    }
    *idx = i;
    *w = (x - a[i]) / (a[i + 1] - a[i]);
}

wc_real_t wc_mu_table(const wc_mu_table_t *t, wc_real_t v_m_s, wc_real_t temp_C) {
    if (t == NULL || t->mu == NULL || t->v_m_s == NULL || t->temp_C == NULL || t->n_v < 2u || t->n_temp < 2u ||
        t->n_v > (uint16_t)WC_TABLE_MAX_DIM || t->n_temp > (uint16_t)WC_TABLE_MAX_DIM) {
        return WC_R(0.0);
    }
    const int nv = (int)t->n_v, nt = (int)t->n_temp;
    int iv, it;
    wc_real_t wv, wt;
    wc__bracket(t->v_m_s, nv, WC_FABS(v_m_s), &iv, &wv);
    wc__bracket(t->temp_C, nt, temp_C, &it, &wt);
    const wc_real_t m00 = t->mu[iv * nt + it], m01 = t->mu[iv * nt + it + 1];
    const wc_real_t m10 = t->mu[(iv + 1) * nt + it], m11 = t->mu[(iv + 1) * nt + it + 1];
    const wc_real_t m0 = m00 + wt * (m01 - m00);
    const wc_real_t m1 = m10 + wt * (m11 - m10);
    return m0 + wv * (m1 - m0);
}

wc_real_t wc_mu(const wc_friction_params_t *f, wc_real_t v_m_s, wc_real_t temp_C) { return wc__mu(f, v_m_s, temp_C); }

wc_real_t wc_mu_static(const wc_friction_params_t *f, wc_real_t temp_C) { return wc__mu_static(f, temp_C); }

wc_real_t wc_heat_W(wc_real_t torque_Nm, wc_real_t omega_rad_s) { return WC_FABS(torque_Nm * omega_rad_s); }

wc_real_t wc_temp_rise_rate_K_s(wc_real_t heat_W, wc_real_t mass_kg, wc_real_t cp_J_kgK) {
    const wc_real_t c = mass_kg * cp_J_kgK;
    return (c > WC_R(0.0)) ? heat_W / c : WC_R(0.0);
}

wc_real_t wc_walther_cSt(wc_real_t walther_a, wc_real_t walther_b, wc_real_t temp_C) {
    const wc_real_t tk = wc__clamp(temp_C, WC_R(-40.0), WC_R(300.0)) + WC_R(273.15);
    // log10(log10(nu + 0.7)) = A - B log10(T); the inner exponent is bounded so nu stays finite.
    const wc_real_t x = wc__clamp(walther_a - walther_b * WC_LOG10(tk), WC_R(-10.0), WC_R(1.5));
    const wc_real_t y = WC_EXP(WC_LN10 * x);
    return WC_EXP(WC_LN10 * y) - WC_R(0.7);
}

wc_real_t wc_oil_viscosity_Pa_s(const wc_oil_params_t *oil, wc_real_t temp_C) {
    return wc_walther_cSt(oil->walther_a, oil->walther_b, temp_C) * WC_R(1.0e-6) * oil->density_kg_m3;
}

wc_real_t wc_drag_torque_Nm(int faces, wc_real_t eta_Pa_s, wc_real_t omega_rad_s, wc_real_t ri_m, wc_real_t ro_m,
                            wc_real_t gap_m) {
    if (!(gap_m > WC_R(0.0))) {
        return WC_R(0.0);
    }
    const wc_real_t r4 = ro_m * ro_m * ro_m * ro_m - ri_m * ri_m * ri_m * ri_m;
    return (wc_real_t)faces * WC_PI * eta_Pa_s * omega_rad_s * r4 / (WC_R(2.0) * gap_m);
}

wc_real_t wc_hersey(wc_real_t eta_Pa_s, wc_real_t omega_rad_s, wc_real_t pressure_kPa) {
    return wc__hersey(eta_Pa_s, omega_rad_s, pressure_kPa);
}

wc_regime_t wc_regime(const wc_friction_params_t *f, wc_real_t hersey) { return wc__regime(f, hersey); }

wc_real_t wc_radial_torque_Nm(const wc_params_t *p, int rings, wc_real_t force_N, wc_real_t omega_rad_s,
                              const wc_real_t *ring_temp_C, wc_real_t uniform_temp_C) {
    const int n = (rings < 1) ? 1 : ((rings > WC_MAX_RINGS) ? WC_MAX_RINGS : rings);
    const wc_real_t aw = WC_FABS(omega_rad_s);
    wc_real_t sum = WC_R(0.0);
    for (int i = 0; i < WC_MAX_RINGS; i++) {
        if (i >= n) {
            break;
        }
        wc__ring_t g;
        wc__ring(&p->clutch, n, i, &g);
        const wc_real_t t = (ring_temp_C != NULL) ? ring_temp_C[i] : uniform_temp_C;
        sum += wc__mu(&p->friction, g.r_eff * aw, t) * g.arm;
    }
    return (wc_real_t)p->clutch.faces * force_N * sum;
}
