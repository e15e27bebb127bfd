// wetclutch -- the public drag helper (wc_formulas.h).
#include "wc_drag.h"

wc_real_t wc_drag_torque_Nm(int faces, wc_real_t eta_Pa_s, wc_real_t omega_rad_s, wc_real_t ri_m, wc_real_t ro_m,
                            wc_real_t gap_m) {
    if (!(gap_m > WC_R(0.0))) {
        return WC_R(0.0);
    }
    const wc_real_t r4 = ro_m * ro_m * ro_m * ro_m - ri_m * ri_m * ri_m * ri_m;
    return (wc_real_t)faces * WC_PI * eta_Pa_s * omega_rad_s * r4 / (WC_R(2.0) * gap_m);
}
