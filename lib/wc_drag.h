// wetclutch -- open-clutch viscous drag. Internal.
#ifndef WC_DRAG_H
#define WC_DRAG_H

#include "wc_math.h"

// Full-film drag per unit viscosity and slip, n*pi*(Ro^4 - Ri^4)/(2h), m^3; 0 when the gap is 0 (drag
// off). Drag torque = this * eta * omega.
static inline wc_real_t wc__drag_coef_m3(const wc_params_t *p) {
    const wc_clutch_params_t *c = &p->clutch;
    if (!(p->oil.drag_gap_m > WC_R(0.0))) {
        return WC_R(0.0);
    }
    const wc_real_t ri = c->r_inner_m, ro = c->r_outer_m;
    return (wc_real_t)c->faces * WC_PI * (ro * ro * ro * ro - ri * ri * ri * ri) / (WC_R(2.0) * p->oil.drag_gap_m);
}

#endif // WC_DRAG_H
