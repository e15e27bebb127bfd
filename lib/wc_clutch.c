// wetclutch -- the clutch model: actuation, friction evaluation, thermal step, clutch-only step,
// steady-state solver.
#include "wc_core.h"

static wc_status_t wc__init(wc_clutch_t *s, const wc_params_t *p, wc_real_t dt_s) {
    const wc_clutch_params_t *c = &p->clutch;
    // Written field by field: no state-sized copy on the stack.
    s->params = p;
    s->dt_s = dt_s;
    for (int i = 0; i < WC_MAX_RINGS; i++) {
        s->temp_C[i] = p->oil.temp_C;
    }
    s->pressure_kPa = WC_R(0.0);
    s->energy_total_J = WC_R(0.0);
    s->energy_engagement_J = WC_R(0.0);
    s->wear_energy_J_m2 = WC_R(0.0);
    s->eta_temp_C = p->oil.temp_C;
    s->eta_Pa_s = wc_oil_viscosity_Pa_s(&p->oil, p->oil.temp_C);
    s->rm_m = wc_mean_radius_m(c->pressure_law, c->r_inner_m, c->r_outer_m);
    s->area_m2 = wc_contact_area_m2(c->r_inner_m, c->r_outer_m);
    s->lag_alpha = dt_s / (c->pressure_lag_s + dt_s);
    s->drag_coef_m3 = WC_R(0.0);
    if (p->oil.drag_gap_m > WC_R(0.0)) {
        const wc_real_t ri = c->r_inner_m, ro = c->r_outer_m;
        s->drag_coef_m3 = (wc_real_t)c->faces * WC_PI * (ro * ro * ro * ro - ri * ri * ri * ri) /
                         (WC_R(2.0) * p->oil.drag_gap_m);
    }
    s->last_in[0] = WC_R(0.0);
    s->last_in[1] = WC_R(0.0);
    s->last_in[2] = WC_R(0.0);
    s->last_in[3] = p->oil.temp_C;
    s->engagements = 0u;
    s->faults_nonfinite = 0u;
    s->faults_range = 0u;
    s->initialised = WC_INIT_MAGIC;
    s->engaged = 0u;
    s->state = (uint8_t)WC_STATE_OPEN;
    s->reserved_ = 0u;
    for (int i = 0; i < WC_MAX_RINGS; i++) {
        s->scratch_[i] = WC_R(0.0);
    }
    return WC_OK;
}

wc_status_t wc_clutch_init(wc_clutch_t *s, const wc_params_t *p, wc_real_t dt_s, wc_field_t *bad_field) {
    wc_field_t dummy = WC_FIELD_NONE;
    wc_field_t *bad = (bad_field != NULL) ? bad_field : &dummy;
    *bad = WC_FIELD_NONE;
    if (s == NULL || p == NULL) {
        return WC_ERR_NULL;
    }
    s->initialised = 0u;
    const wc_status_t st = wc_params_validate(p, bad);
    if (st != WC_OK) {
        return st;
    }
    if (!(wc__fin(dt_s) && dt_s > WC_R(0.0) && dt_s <= WC_R(1.0))) {
        *bad = WC_FIELD_SIM_DT_S;
        return WC_ERR_PARAM;
    }
    return wc__init(s, p, dt_s);
}

wc_status_t wc_clutch_reset(wc_clutch_t *s) {
    if (s == NULL) {
        return WC_ERR_NULL;
    }
    if (s->initialised != WC_INIT_MAGIC || s->params == NULL) {
        return WC_ERR_NOT_INIT;
    }
    return wc__init(s, s->params, s->dt_s);
}

// ---- out-of-line evaluations (declared in wc_core.h) ----

void wc__eval_lumped_ool(const wc_clutch_t *s, wc_real_t force_N, wc_real_t omega_rad_s, wc_real_t *share, wc__eval_t *e) {
    wc__eval_lumped(s, force_N, omega_rad_s, share, e);
}

// ---- radial-model paths (declared in wc_core.h) ----
#if WC_RADIAL

void wc__eval_rings(const wc_clutch_t *s, wc_real_t force_N, wc_real_t omega_rad_s, wc_real_t *share, wc__eval_t *e) {
    const wc_params_t *p = s->params;
    const wc_friction_params_t *f = &p->friction;
    const int n = p->thermal.rings;
    const wc_real_t aw = WC_FABS(omega_rad_s);
    wc__rgeo_t q;
    wc__rgeo(&p->clutch, n, &q);
    // Pass 1: the kinetic mu of every ring into share[] (few values live across the libm calls).
    // Stribeck with uniform wear and delta 1 or 2: the ring speeds are equally spaced, so the factors
    // exp(-(v_i/v_s)^delta) follow an exact geometric recurrence: one exp per step, not per ring.
    //   delta 1: x_i = x_0 + i*h   ->  E_(i+1) = E_i * exp(-h)
    //   delta 2: E_(i+1) = E_i * R_i, R_i = exp(-(2 x_0 h + h^2 (2i+1))), R_(i+1) = R_i * exp(-2 h^2)
    const bool d1 = wc__eq(f->delta, WC_R(1.0)), d2 = wc__eq(f->delta, WC_R(2.0));
    if (f->model == WC_MU_STRIBECK && !q.up && (d1 || d2)) {
        const wc_real_t x0 = (q.ri + WC_R(0.5) * q.dr) * aw / f->v_stribeck_m_s;
        const wc_real_t hx = q.dr * aw / f->v_stribeck_m_s;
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
            const wc_real_t v = (q.ri + ((wc_real_t)i + WC_R(0.5)) * q.dr) * aw;
            const wc_real_t fac = WC_R(1.0) - f->k_per_C * (s->temp_C[i] - f->t_ref_C);
            share[i] = wc__max(f->mu_min, (f->mu_kinetic + (f->mu_static - f->mu_kinetic) * ex + f->viscous_s_per_m * v) * fac);
            ex *= rt;
            rt *= qq;
        }
    } else {
        for (int i = 0; i < WC_MAX_RINGS; i++) {
            if (i >= n) {
                break;
            }
            wc__ring_t g;
            wc__ring_at(&q, i, &g);
            share[i] = wc__mu(f, g.r_eff * aw, s->temp_C[i]);
        }
    }
    // Pass 2 (no calls): ring torques and the static capacity.
    const wc_real_t nw = (wc_real_t)p->clutch.faces * force_N;
    wc_real_t sum = WC_R(0.0), sums = WC_R(0.0);
    for (int i = 0; i < WC_MAX_RINGS; i++) {
        if (i >= n) {
            break;
        }
        wc__ring_t g;
        wc__ring_at(&q, i, &g);
        const wc_real_t mu = share[i];
        share[i] = nw * mu * g.arm;
        sum += mu * g.arm;
        sums += wc__mu_static(f, s->temp_C[i]) * g.arm;
    }
    e->mu_eff = sum / s->rm_m;
    e->mu_static = sums / s->rm_m;
    e->tf_Nm = nw * sum;
    e->cap_Nm = nw * sums;
    e->drag_c_Nms = (force_N > WC_R(0.0)) ? WC_R(0.0) : s->drag_coef_m3 * s->eta_Pa_s;
}

void wc__thermal_rings(wc_clutch_t *s, wc_real_t *share, wc_real_t scale, wc_real_t drag_heat_W, wc_real_t oil_C) {
    const wc_params_t *p = s->params;
    const wc_thermal_params_t *th = &p->thermal;
    const int n = th->rings;
    const wc_real_t c_dt = th->mass_kg * th->cp_J_kgK / s->dt_s; // heat capacity / dt, W/K
    const wc_real_t ha = th->h_W_m2K * th->cool_area_m2;          // convective conductance, W/K
    wc__rgeo_t q;
    wc__rgeo(&p->clutch, n, &q);
    const wc_real_t ri = q.ri, ro = q.ro;
    // Drag heat is spread like the drag torque, ~ (r_hi^4 - r_lo^4).
    const bool drag = drag_heat_W > WC_R(0.0);
    const wc_real_t dq = drag ? drag_heat_W / (ro * ro * ro * ro - ri * ri * ri * ri) : WC_R(0.0);
    // Conductance between neighbours at boundary radius r_b: k * (2 pi r_b * thickness) / dr.
    const wc_real_t gk = (n >= 2) ? th->conductivity_W_mK * th->thickness_m * WC_R(2.0) * WC_PI / q.dr : WC_R(0.0);
    // Backward Euler, tridiagonal (Thomas) solve. Forward sweep writes c' into share[] (consumed in the
    // same iteration) and d' into temp_C[]; the back substitution then yields the new temperatures.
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
        wc_real_t qi = share[i] * scale;
        if (drag) {
            const wc_real_t lo2 = g.r_lo * g.r_lo, hi2 = g.r_hi * g.r_hi;
            qi += dq * (hi2 - lo2) * (hi2 + lo2);
        }
        const wc_real_t d = ci * s->temp_C[i] + qi + hi * oil_C;
        const wc_real_t inv_m = WC_R(1.0) / (ci + hi + g_prev + gi + g_prev * cp_prev); // b_i - a_i c'_(i-1)
        const wc_real_t cpi = -gi * inv_m;
        const wc_real_t dpi = (d + g_prev * dp_prev) * inv_m;
        share[i] = cpi;
        s->temp_C[i] = dpi;
        g_prev = gi;
        cp_prev = cpi;
        dp_prev = dpi;
    }
    for (int i = WC_MAX_RINGS - 2; i >= 0; i--) {
        if (i <= n - 2) {
            s->temp_C[i] -= share[i] * s->temp_C[i + 1];
        }
    }
}

void wc__out_rings(const wc_clutch_t *s, wc_out_t *out) {
    const wc_params_t *p = s->params;
    const int n = p->thermal.rings;
    wc__rgeo_t q;
    wc__rgeo(&p->clutch, n, &q);
    // Bulk = area-weighted mean (ring masses are proportional to their areas); hottest ring.
    int hot = 0;
    wc_real_t bulk = WC_R(0.0);
    for (int i = 0; i < WC_MAX_RINGS; i++) {
        if (i >= n) {
            break;
        }
        const wc_real_t r_lo = q.ri + (wc_real_t)i * q.dr;
        const wc_real_t r_hi = (i == n - 1) ? q.ro : q.ri + (wc_real_t)(i + 1) * q.dr;
        bulk += (r_hi - r_lo) * (r_hi + r_lo) * q.inv_a2 * s->temp_C[i];
        if (s->temp_C[i] > s->temp_C[hot]) {
            hot = i;
        }
    }
    wc__ring_t g;
    wc__ring_at(&q, hot, &g);
    out->temp_C = bulk;
    out->temp_max_C = s->temp_C[hot];
    out->hot_radius_m = g.r_eff;
}

#endif // WC_RADIAL

wc_real_t wc_clutch_temp_bulk_C(const wc_clutch_t *s) {
    if (s == NULL || s->initialised != WC_INIT_MAGIC || s->params == NULL) {
        return WC_R(0.0);
    }
    const wc_params_t *p = s->params;
    const int n = p->thermal.rings;
    if (n <= 1) {
        return s->temp_C[0];
    }
    wc_real_t sum = WC_R(0.0);
    for (int i = 0; i < WC_MAX_RINGS; i++) {
        if (i >= n) {
            break;
        }
        wc__ring_t g;
        wc__ring(&p->clutch, n, i, &g);
        sum += g.afrac * s->temp_C[i];
    }
    return sum;
}

wc_status_t wc_clutch_step(wc_clutch_t *s, const wc_clutch_in_t *in, wc_out_t *out) {
    if (s == NULL || in == NULL || out == NULL) {
        return WC_ERR_NULL;
    }
    if (s->initialised != WC_INIT_MAGIC || s->params == NULL) {
        return WC_ERR_NOT_INIT;
    }
    const wc_params_t *p = s->params;
    const wc_real_t vmax = p->clutch.max_speed_rpm;
    unsigned flags = 0u;
    const wc_real_t cmd = wc__sanitize(in->pressure_kPa, WC_R(0.0), p->clutch.max_pressure_kPa, &s->last_in[0], &flags);
    const wc_real_t n1 = wc__sanitize(in->speed_in_rpm, -vmax, vmax, &s->last_in[1], &flags);
    const wc_real_t n2 = wc__sanitize(in->speed_out_rpm, -vmax, vmax, &s->last_in[2], &flags);
    const wc_real_t oil = wc__sanitize(in->oil_temp_C, WC_OIL_MIN_C, WC_OIL_MAX_C, &s->last_in[3], &flags);
    wc__count_faults(s, flags);
    // The step's values go to *out as soon as they are known and are read back from there after each
    // out-of-line call (the radial model's): no floating-point value stays live across those calls,
    // which keeps this frame, and so the deepest call chain of the radial step, small.
    out->speed_in_rpm = n1;
    out->speed_out_rpm = n2;
    out->slip_rpm = n1 - n2;
    out->slip_rad_s = wc__rpm_to_rad_s(out->slip_rpm);
    out->oil_temp_C = oil;
    out->force_N = wc__actuate(s, cmd, oil);
    wc__eval_t e;
    wc__eval(s, out->force_N, out->slip_rad_s, s->scratch_, &e);

    const wc_real_t w = out->force_N, omega = out->slip_rad_s;
    wc_clutch_state_t st;
    wc_real_t tf = WC_R(0.0), td = WC_R(0.0), scale = WC_R(0.0);
    if (!(w > WC_R(0.0))) {
        st = WC_STATE_OPEN;
        td = e.drag_c_Nms * omega;
    } else if (WC_FABS(out->slip_rpm) <= p->clutch.lock_slip_rpm) {
        st = WC_STATE_LOCKED;
    } else {
        st = WC_STATE_SLIPPING;
        tf = wc__sgn(omega) * e.tf_Nm;
        scale = WC_FABS(omega);
    }
    const wc_real_t qf = e.tf_Nm * scale; // friction heat rate, W (0 unless slipping)
    const wc_real_t qd = td * omega;      // drag heat rate, W (>= 0)
    s->state = (uint8_t)st;
    out->state = st;
    out->sliding_speed_m_s = s->rm_m * WC_FABS(omega);
    out->friction_torque_Nm = tf;
    out->drag_torque_Nm = td;
    out->torque_Nm = tf + td;
    out->heat_W = qf + qd;
    out->input_fault = flags != 0u;
    wc__account(s, qf * s->dt_s, qd * s->dt_s);
    wc__thermal(s, s->scratch_, scale, qd, out->oil_temp_C);
    wc__fill_out(s, out->force_N, out->slip_rad_s, &e, out->oil_temp_C, out);
    return wc__flags_status(flags);
}

wc_status_t wc_steady_solve(const wc_params_t *p, const wc_steady_in_t *in, wc_steady_out_t *out) {
    if (p == NULL || in == NULL || out == NULL) {
        return WC_ERR_NULL;
    }
    out->mu = WC_R(0.0);
    out->torque_Nm = WC_R(0.0);
    out->heat_W = WC_R(0.0);
    out->temp_C = WC_R(0.0);
    out->iterations = 0;
    out->converged = false;
    wc_field_t bad = WC_FIELD_NONE;
    if (wc_params_validate(p, &bad) != WC_OK) {
        return WC_ERR_PARAM;
    }
    if (!wc__fin(in->force_N) || !wc__fin(in->slip_rpm) || !wc__fin(in->oil_temp_C) || !wc__fin(in->tol_C) ||
        !wc__fin(in->relax)) {
        return WC_ERR_NONFINITE;
    }
    const wc_real_t ha = p->thermal.h_W_m2K * p->thermal.cool_area_m2;
    if (!(ha > WC_R(0.0)) || in->force_N < WC_R(0.0) || !(in->tol_C > WC_R(0.0)) || in->max_iter < 1 ||
        in->max_iter > WC_STEADY_MAX_ITER || !(in->relax > WC_R(0.0)) || in->relax > WC_R(1.0) ||
        in->oil_temp_C < WC_OIL_MIN_C || in->oil_temp_C > WC_OIL_MAX_C ||
        WC_FABS(in->slip_rpm) > p->clutch.max_speed_rpm * WC_R(2.0)) {
        return WC_ERR_PARAM;
    }
    const wc_clutch_params_t *c = &p->clutch;
    const wc_real_t rm = wc_mean_radius_m(c->pressure_law, c->r_inner_m, c->r_outer_m);
    const wc_real_t omega = WC_FABS(wc__rpm_to_rad_s(in->slip_rpm));
    const wc_real_t v = rm * omega;
    const wc_real_t k = (wc_real_t)c->faces * in->force_N * rm; // torque per unit mu
    // Steps 1-6 of the paper: assume mu, torque, heat, temperature, update mu(T), repeat until stable.
    wc_real_t t = in->oil_temp_C;
    wc_real_t mu = wc__mu(&p->friction, v, t);
    bool conv = false;
    int used = 0;
    for (int it = 0; it < WC_STEADY_MAX_ITER; it++) {
        if (it >= in->max_iter) {
            break;
        }
        const wc_real_t q = k * mu * omega;
        const wc_real_t g = wc__clamp(in->oil_temp_C + q / ha, WC_R(-273.0), WC_R(1.0e6));
        const wc_real_t tn = t + in->relax * (g - t);
        used = it + 1;
        mu = wc__mu(&p->friction, v, tn);
        const wc_real_t dt = WC_FABS(tn - t);
        t = tn;
        if (dt <= in->tol_C) {
            conv = true;
            break;
        }
    }
    out->mu = mu;
    out->torque_Nm = k * mu;
    out->heat_W = k * mu * omega;
    out->temp_C = t;
    out->iterations = used;
    out->converged = conv;
    return conv ? WC_OK : WC_ERR_NOT_CONVERGED;
}
