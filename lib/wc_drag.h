// wetclutch -- open-clutch drag: a film in each gap that the lube flow can only partly fill.
//
// Per gap (one per face), a full film of gap h between a rotating and a still face pumps oil outward by
// its centrifugal force; with ambient pressure at both radii it needs the flow (Yuan et al. 2007)
//     q_full = pi rho omega^2 h^3 (Ro^2 - Ri^2) / (40 eta ln(Ro/Ri)).
// The supply q = flow / faces fills the share phi = min(1, q / q_full) of the face, from Ri outward (the
// oil enters at the inner radius): r_e^2 = Ri^2 + phi (Ro^2 - Ri^2). The film drags like a full film,
// the aerated rest (Iqbal et al.'s two-phase region) like drag_aerated_frac of one:
//     T = faces pi eta omega / (2 h) [(r_e^4 - Ri^4) + drag_aerated_frac (Ro^4 - r_e^4)].
// At low speed phi = 1 and T is the full-film formula n pi eta omega (Ro^4 - Ri^4) / (2h) (a flooded
// pack, or a very large flow, keeps it); above the speed where q_full = q the drag falls roughly as
// 1/omega. eta is the viscosity at the film temperature. Internal.
#ifndef WC_DRAG_H
#define WC_DRAG_H

#include "wc_math.h"

// The flow a full film needs per omega^2 h^3 / eta, m: pi rho (Ro^2 - Ri^2) / (40 ln(Ro/Ri)).
static inline wc_real_t wc__drag_qfull_coef(const wc_params_t *p) {
    const wc_real_t ri = p->clutch.r_inner_m, ro = p->clutch.r_outer_m;
    return WC_PI * p->oil.density_kg_m3 * (ro * ro - ri * ri) / (WC_R(40.0) * WC_LOG(ro / ri));
}

// The lube flow per gap q, m^3/s.
static inline wc_real_t wc__drag_supply_m3_s(const wc_params_t *p) {
    return p->oil.flow_l_min * (WC_R(1.0) / WC_R(60000.0)) / (wc_real_t)p->clutch.faces;
}

// Drag torque per slip rad/s, N m s, at gap gap_m (> 0) and film viscosity eta; qfull_coef_m is
// wc__drag_qfull_coef(p) (a caller stepping one parameter set keeps it); *film receives phi.
static inline wc_real_t wc__drag_c_Nms(const wc_params_t *p, wc_real_t qfull_coef_m, wc_real_t gap_m, wc_real_t eta,
                                       wc_real_t omega_rad_s, wc_real_t *film) {
    const wc_clutch_params_t *c = &p->clutch;
    const wc_real_t ri2 = c->r_inner_m * c->r_inner_m, ro2 = c->r_outer_m * c->r_outer_m;
    const wc_real_t q_eta = wc__drag_supply_m3_s(p) * eta;
    const wc_real_t need = qfull_coef_m * omega_rad_s * omega_rad_s * gap_m * gap_m * gap_m; // q_full * eta
    const wc_real_t phi = (need <= q_eta) ? WC_R(1.0) : q_eta / need;
    const wc_real_t re2 = ri2 + phi * (ro2 - ri2);
    const wc_real_t wet = re2 * re2 - ri2 * ri2, dry = ro2 * ro2 - re2 * re2;
    *film = phi;
    const wc_real_t faces_pi_half = (wc_real_t)c->faces * WC_PI * WC_R(0.5);
    return faces_pi_half * eta * (wet + p->oil.drag_aerated_frac * dry) / gap_m;
}

#endif // WC_DRAG_H
