// wetclutch -- the friction table lookup and the public friction helpers (wc_formulas.h).
#include "wc_friction.h"

// Index i and weight w with x between a[i] and a[i+1] (clamped to the ends); n >= 2.
static void wc__bracket(const wc_real_t *a, int n, wc_real_t x, int *idx, wc_real_t *w) {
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

wc_real_t wc_mu_linear_temp(wc_real_t mu0, wc_real_t k_per_C, wc_real_t temp_C, wc_real_t t_ref_C) {
    return mu0 * (WC_R(1.0) - k_per_C * (temp_C - t_ref_C));
}

wc_real_t wc_mu_stribeck(wc_real_t v_m_s, wc_real_t mu_static, wc_real_t mu_kinetic, wc_real_t v_stribeck_m_s,
                         wc_real_t delta, wc_real_t viscous_s_per_m) {
    return wc__stribeck(v_m_s, mu_static, mu_kinetic, v_stribeck_m_s, delta, viscous_s_per_m, WC_EXP_CUT);
}

wc_real_t wc__stribeck_cut(const wc_friction_params_t *f) {
#ifdef WC_REAL_DOUBLE
    const wc_real_t half_ulp_of_1e3 = 1.1102230246251565e-16 * 1.0e-3; // 2^-53 * 1e-3
#else
    const wc_real_t half_ulp_of_1e3 = 5.9604645e-8f * 1.0e-3f; // 2^-24 * 1e-3
#endif
    const wc_real_t d = WC_FABS(f->mu_static - f->mu_kinetic);
    if (!(d > WC_R(0.0))) {
        return WC_R(0.0); // no Stribeck term at all
    }
    return wc__min(WC_EXP_CUT, WC_LOG(d / half_ulp_of_1e3));
}

wc_real_t wc_mu(const wc_friction_params_t *f, wc_real_t v_m_s, wc_real_t temp_C) { return wc__mu(f, v_m_s, temp_C); }

wc_real_t wc_mu_static(const wc_friction_params_t *f, wc_real_t temp_C) { return wc__mu_static(f, temp_C); }

wc_real_t wc_hersey(wc_real_t eta_Pa_s, wc_real_t omega_rad_s, wc_real_t pressure_kPa) {
    return wc__hersey(eta_Pa_s, omega_rad_s, pressure_kPa);
}

wc_regime_t wc_regime(const wc_friction_params_t *f, wc_real_t hersey) { return wc__regime(f, hersey); }
