// wetclutch -- internal declarations shared by lib/*.c (not installed, not part of the API).
#ifndef WC_INTERNAL_H
#define WC_INTERNAL_H

#include <math.h>
#include <stddef.h>

#include "wetclutch.h"

#ifdef WC_REAL_DOUBLE
#define WC_EXP exp
#define WC_LOG log
#define WC_LOG10 log10
#define WC_FABS fabs
#else
#define WC_EXP expf
#define WC_LOG logf
#define WC_LOG10 log10f
#define WC_FABS fabsf
#endif

#define WC_INIT_MAGIC 0xA5u
#define WC_OIL_MIN_C WC_R(-40.0)
#define WC_OIL_MAX_C WC_R(200.0)
#define WC_TORQUE_MAX_NM WC_R(1.0e5)
#define WC_HERSEY_OPEN WC_R(1.0e30)
#ifdef WC_REAL_DOUBLE
#define WC_EXP_CUT 50.0
#else
#define WC_EXP_CUT 24.0f
#endif

#if defined(__GNUC__) || defined(__clang__)
#define WC_ALWAYS_INLINE inline __attribute__((always_inline))
#define WC_NOINLINE __attribute__((noinline))
#else
#define WC_ALWAYS_INLINE inline
#define WC_NOINLINE
#endif

// Exact equality without tripping -Wfloat-equal; false if either is NaN.
static inline bool wc__eq(wc_real_t a, wc_real_t b) {
    return !(a < b) && !(a > b) && !isnan(a) && !isnan(b);
}
static inline bool wc__fin(wc_real_t x) { return isfinite(x) != 0; }
static inline wc_real_t wc__clamp(wc_real_t x, wc_real_t lo, wc_real_t hi) {
    return (x < lo) ? lo : ((x > hi) ? hi : x);
}
static inline wc_real_t wc__max(wc_real_t a, wc_real_t b) { return (a > b) ? a : b; }
static inline wc_real_t wc__sgn(wc_real_t x) { return (x > WC_R(0.0)) ? WC_R(1.0) : ((x < WC_R(0.0)) ? WC_R(-1.0) : WC_R(0.0)); }

// ---- Formula kernels, inlined into the step code (the public wc_* helpers wrap them) ----

static inline wc_real_t wc__rpm_to_rad_s(wc_real_t rpm) { return rpm * (WC_R(2.0) * WC_PI / WC_R(60.0)); }
static inline wc_real_t wc__rad_s_to_rpm(wc_real_t rad_s) { return rad_s * (WC_R(60.0) / (WC_R(2.0) * WC_PI)); }

static inline wc_real_t wc__axial_force_N(wc_real_t pressure_kPa, wc_real_t piston_area_m2, wc_real_t spring_force_N) {
    const wc_real_t w = pressure_kPa * WC_R(1000.0) * piston_area_m2 - spring_force_N;
    return (w > WC_R(0.0)) ? w : WC_R(0.0);
}

static inline wc_real_t wc__contact_pressure_kPa(wc_real_t force_N, wc_real_t area_m2) {
    return (area_m2 > WC_R(0.0)) ? force_N / area_m2 / WC_R(1000.0) : WC_R(0.0);
}

static inline wc_real_t wc__hersey(wc_real_t eta_Pa_s, wc_real_t omega_rad_s, wc_real_t pressure_kPa) {
    if (!(pressure_kPa > WC_R(0.0))) {
        return WC_HERSEY_OPEN;
    }
    return eta_Pa_s * WC_FABS(omega_rad_s) / (pressure_kPa * WC_R(1000.0));
}

static inline wc_regime_t wc__regime(const wc_friction_params_t *f, wc_real_t hersey) {
    if (hersey >= f->hersey_hydro) {
        return WC_REGIME_HYDRODYNAMIC;
    }
    return (hersey >= f->hersey_mixed) ? WC_REGIME_MIXED : WC_REGIME_BOUNDARY;
}

static inline wc_real_t wc__stribeck(wc_real_t v_m_s, wc_real_t mu_static, wc_real_t mu_kinetic,
                                     wc_real_t v_stribeck_m_s, wc_real_t delta, wc_real_t viscous_s_per_m) {
    const wc_real_t av = WC_FABS(v_m_s);
    if (!(v_stribeck_m_s > WC_R(0.0))) {
        return mu_kinetic + viscous_s_per_m * av;
    }
    const wc_real_t x = av / v_stribeck_m_s;
    wc_real_t xd;
    if (!(delta < WC_R(1.0) || delta > WC_R(1.0))) { // delta == 1 (finite, validated)
        xd = x;
    } else if (!(delta < WC_R(2.0) || delta > WC_R(2.0))) {
        xd = x * x;
    } else {
        // x^delta as exp(delta ln x) (x > 0): same accuracy here, and libm's pow costs ~2 KiB of
        // flash and ~100 B of stack on a Cortex-M.
        xd = (x > WC_R(0.0)) ? WC_EXP(delta * WC_LOG(x)) : WC_R(0.0);
    }
    // Beyond WC_EXP_CUT the Stribeck term (|mu_s - mu_k| < 1 times exp(-cut): < 4e-11 in float, < 2e-22
    // in double) is below the rounding of any mu >= 1e-3: skip the exp, the result is the same number.
    if (xd > WC_EXP_CUT) {
        return mu_kinetic + viscous_s_per_m * av;
    }
    return mu_kinetic + (mu_static - mu_kinetic) * WC_EXP(-xd) + viscous_s_per_m * av;
}


static inline wc_real_t wc__mu(const wc_friction_params_t *f, wc_real_t v_m_s, wc_real_t temp_C) {
    wc_real_t mv;
    switch (f->model) {
    case WC_MU_CONSTANT: return f->mu0;
    case WC_MU_LINEAR_TEMP: mv = f->mu0; break;
    case WC_MU_STRIBECK:
        mv = wc__stribeck(v_m_s, f->mu_static, f->mu_kinetic, f->v_stribeck_m_s, f->delta, f->viscous_s_per_m);
        break;
    case WC_MU_TABLE: mv = wc_mu_table(f->table, v_m_s, temp_C); break;
    default: return f->mu_min;
    }
    return wc__max(f->mu_min, mv * (WC_R(1.0) - f->k_per_C * (temp_C - f->t_ref_C)));
}

static inline wc_real_t wc__mu_static(const wc_friction_params_t *f, wc_real_t temp_C) {
    switch (f->model) {
    case WC_MU_CONSTANT: return f->mu0;
    case WC_MU_LINEAR_TEMP:
        return wc__max(f->mu_min, f->mu0 * (WC_R(1.0) - f->k_per_C * (temp_C - f->t_ref_C)));
    case WC_MU_STRIBECK: // mu_v(0) = mu_static exactly: no exp
        return wc__max(f->mu_min, f->mu_static * (WC_R(1.0) - f->k_per_C * (temp_C - f->t_ref_C)));
    case WC_MU_TABLE: return wc__mu(f, WC_R(0.0), temp_C);
    default: return f->mu_min;
    }
}

// Geometry of ring i of n equal-width rings (exact integrals over the ring):
//   arm   = ring contribution to the mean friction radius: ring torque = faces * mu_i * W * arm,
//           sum over the rings = Rm of the pressure law;
//   r_eff = the ring's own mean friction radius (its sliding speed is r_eff*|omega|);
//   afrac = the ring's share of the face area (and of the mass and cooling area).
typedef struct {
    wc_real_t r_lo, r_hi, arm, r_eff, afrac;
} wc__ring_t;

// Per-call constants of the ring layout, so that each ring costs a few multiplications.
typedef struct {
    wc_real_t ri, ro, dr, inv_a2, inv_2w;
    int n;
    bool up; // uniform pressure
} wc__rgeo_t;

static WC_ALWAYS_INLINE void wc__rgeo(const wc_clutch_params_t *c, int n, wc__rgeo_t *q) {
    q->ri = c->r_inner_m;
    q->ro = c->r_outer_m;
    q->n = n;
    q->dr = (q->ro - q->ri) / (wc_real_t)n;
    q->inv_a2 = WC_R(1.0) / ((q->ro - q->ri) * (q->ro + q->ri));
    q->inv_2w = WC_R(1.0) / (WC_R(2.0) * (q->ro - q->ri));
    q->up = c->pressure_law == WC_LAW_UNIFORM_PRESSURE;
}

static WC_ALWAYS_INLINE void wc__ring_at(const wc__rgeo_t *q, int i, wc__ring_t *g) {
    g->r_lo = q->ri + (wc_real_t)i * q->dr;
    g->r_hi = (i == q->n - 1) ? q->ro : q->ri + (wc_real_t)(i + 1) * q->dr;
    const wc_real_t d2 = (g->r_hi - g->r_lo) * (g->r_hi + g->r_lo);
    g->afrac = d2 * q->inv_a2;
    if (q->up) {
        const wc_real_t d3 = (g->r_hi - g->r_lo) * (g->r_hi * g->r_hi + g->r_hi * g->r_lo + g->r_lo * g->r_lo);
        g->arm = WC_R(2.0) / WC_R(3.0) * d3 * q->inv_a2;
        g->r_eff = g->arm / g->afrac;
    } else {
        g->arm = d2 * q->inv_2w;
        g->r_eff = WC_R(0.5) * (g->r_lo + g->r_hi);
    }
}

static inline void wc__ring(const wc_clutch_params_t *c, int n, int i, wc__ring_t *g) {
    wc__rgeo_t q;
    wc__rgeo(c, n, &q);
    wc__ring_at(&q, i, g);
}

// Result of evaluating the friction pack at one slip (start of a step).
typedef struct {
    wc_real_t tf_Nm;      // kinetic friction torque magnitude at |omega|, N m
    wc_real_t cap_Nm;     // static capacity, N m
    wc_real_t mu_eff;     // tf / (n W Rm) (or the lumped mu), also valid when W = 0
    wc_real_t mu_static;  // static mu at the bulk temperature
    wc_real_t drag_c_Nms; // drag torque per slip rad/s (0 unless W = 0 and drag on), N m s
} wc__eval_t;

#endif // WC_INTERNAL_H
