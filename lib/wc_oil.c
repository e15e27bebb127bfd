// wetclutch -- oil viscosity (Walther) and its public helpers (wc_formulas.h).
#include "wc_math.h"

#define WC_LN10 WC_R(2.302585092994046)

wc_real_t wc_walther_cSt(wc_real_t walther_a, wc_real_t walther_b, wc_real_t temp_C) {
    const wc_real_t tk = wc__clamp(temp_C, (wc_real_t)WC_OIL_TEMP_MIN_C, (wc_real_t)WC_VISC_TEMP_MAX_C) + WC_R(273.15);
    // log10(log10(nu + 0.7)) = A - B log10(T); the inner exponent is bounded so nu stays finite.
    const wc_real_t x = wc__clamp(walther_a - walther_b * WC_LOG10(tk), WC_R(-10.0), WC_R(1.5));
    const wc_real_t y = WC_EXP(WC_LN10 * x);
    return WC_EXP(WC_LN10 * y) - WC_R(0.7);
}

wc_real_t wc_oil_viscosity_Pa_s(const wc_oil_params_t *oil, wc_real_t temp_C) {
    return wc_walther_cSt(oil->walther_a, oil->walther_b, temp_C) * WC_R(1.0e-6) * oil->density_kg_m3;
}
