// wetclutch -- the radial torque integral and the public torque helpers (wc_formulas.h).
#include "wc_torque.h"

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

wc_real_t wc_radial_torque_Nm(const wc_params_t *p, int rings, wc_real_t force_N, wc_real_t omega_rad_s,
                              const wc_real_t *ring_temp_C, wc_real_t uniform_temp_C) {
    const int n = (rings < 1) ? 1 : ((rings > WC_MAX_RINGS) ? WC_MAX_RINGS : rings);
    const wc_real_t aw = WC_FABS(omega_rad_s);
    wc__rings_t q;
    wc__rings(&p->clutch, n, &q);
    wc_real_t sum = WC_R(0.0);
    for (int i = 0; i < WC_MAX_RINGS; i++) {
        if (i >= n) {
            break;
        }
        wc__ring_t g;
        wc__ring_at(&q, i, &g);
        const wc_real_t t = (ring_temp_C != NULL) ? ring_temp_C[i] : uniform_temp_C;
        sum += wc__mu(&p->friction, g.r_eff * aw, t) * g.arm;
    }
    return (wc_real_t)p->clutch.faces * force_N * sum;
}

#if WC_RADIAL
void wc__torque_rings(const wc_params_t *p, const wc_rings_t *rg, wc_real_t rm_m, wc_real_t mu_cut, wc_real_t base_C,
                      const wc_real_t *rise_K, const wc_real_t *lead_K, wc_real_t force_N, wc_real_t omega_rad_s,
                      wc_real_t *ring_Nm, wc__torque_t *e) {
    const wc_friction_params_t *f = &p->friction;
    const int n = p->thermal.rings;
    const wc_real_t aw = WC_FABS(omega_rad_s);
    // Pass 1: the kinetic mu of every ring into ring_Nm[] (few values live across the libm calls).
    // Stribeck with uniform wear and delta 1 or 2: the ring speeds are equally spaced, so the factors
    // exp(-(v_i/v_s)^delta) follow an exact geometric recurrence: one exp per step, not per ring.
    //   delta 1: x_i = x_0 + i*h   ->  E_(i+1) = E_i * exp(-h)
    //   delta 2: E_(i+1) = E_i * R_i, R_i = exp(-(2 x_0 h + h^2 (2i+1))), R_(i+1) = R_i * exp(-2 h^2)
    const bool d1 = wc__eq(f->delta, WC_R(1.0)), d2 = wc__eq(f->delta, WC_R(2.0));
    if (f->model == WC_MU_STRIBECK && p->clutch.pressure_law == WC_LAW_UNIFORM_WEAR && (d1 || d2)) {
        const wc_real_t dr = (p->clutch.r_outer_m - p->clutch.r_inner_m) / (wc_real_t)n;
        const wc_real_t x0 = (p->clutch.r_inner_m + WC_R(0.5) * dr) * aw / f->v_stribeck_m_s;
        const wc_real_t hx = dr * aw / f->v_stribeck_m_s;
        wc_real_t ex, rt, qq;
        if (d1) {
            ex = WC_EXP(-x0);
            rt = WC_EXP(-hx);
            qq = WC_R(1.0);
        } else {
            ex = WC_EXP(-x0 * x0);
            rt = WC_EXP(-(WC_R(2.0) * x0 * hx + hx * hx));
            qq = WC_EXP(-WC_R(2.0) * hx * hx);
        }
        for (int i = 0; i < WC_MAX_RINGS; i++) {
            if (i >= n) {
                break;
            }
            const wc_real_t v = rg->r_eff_m[i] * aw;
            const wc_real_t mv = f->mu_kinetic + (f->mu_static - f->mu_kinetic) * ex + f->viscous_s_per_m * v;
            ring_Nm[i] = wc__max(f->mu_min, mv * wc__temp_factor(f, base_C + rise_K[i] + lead_K[i]));
            ex *= rt;
            rt *= qq;
        }
    } else {
        for (int i = 0; i < WC_MAX_RINGS; i++) {
            if (i >= n) {
                break;
            }
            ring_Nm[i] = wc__mu_cut(f, rg->r_eff_m[i] * aw, base_C + rise_K[i] + lead_K[i], mu_cut);
        }
    }
    // Pass 2 (no calls): ring torques and the static capacity.
    const wc_real_t nw = (wc_real_t)p->clutch.faces * force_N;
    wc_real_t sum = WC_R(0.0), sums = WC_R(0.0);
    for (int i = 0; i < WC_MAX_RINGS; i++) {
        if (i >= n) {
            break;
        }
        const wc_real_t mu = ring_Nm[i];
        ring_Nm[i] = nw * mu * rg->arm_m[i];
        sum += mu * rg->arm_m[i];
        sums += wc__mu_static(f, base_C + rise_K[i] + lead_K[i]) * rg->arm_m[i];
    }
    e->mu_eff = sum / rm_m;
    e->mu_static = sums / rm_m;
    e->tf_Nm = nw * sum;
    e->cap_Nm = nw * sums;
}
#endif
