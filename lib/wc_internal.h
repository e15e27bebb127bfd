// wetclutch -- internal declarations shared by lib/*.c (not installed, not part of the API).
#ifndef WC_INTERNAL_H
#define WC_INTERNAL_H

#include <math.h>
#include <stddef.h>

#include "wetclutch.h"

#ifdef WC_REAL_DOUBLE
#define WC_EXP exp
#define WC_POW pow
#define WC_LOG10 log10
#define WC_FABS fabs
#else
#define WC_EXP expf
#define WC_POW powf
#define WC_LOG10 log10f
#define WC_FABS fabsf
#endif

#define WC_INIT_MAGIC 0xA5u
#define WC_OIL_MIN_C WC_R(-40.0)
#define WC_OIL_MAX_C WC_R(200.0)
#define WC_TORQUE_MAX_NM WC_R(1.0e5)
#define WC_HERSEY_OPEN WC_R(1.0e30)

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

// Geometry of ring i of n equal-width rings (exact integrals over the ring):
//   arm   = ring contribution to the mean friction radius: ring torque = faces * mu_i * W * arm,
//           sum over the rings = Rm of the pressure law;
//   r_eff = the ring's own mean friction radius (its sliding speed is r_eff*|omega|);
//   afrac = the ring's share of the face area (and of the mass and cooling area).
typedef struct {
    wc_real_t r_lo, r_hi, arm, r_eff, afrac;
} wc__ring_t;

static inline void wc__ring(const wc_clutch_params_t *c, int n, int i, wc__ring_t *g) {
    const wc_real_t ri = c->r_inner_m, ro = c->r_outer_m;
    const wc_real_t dr = (ro - ri) / (wc_real_t)n;
    g->r_lo = ri + (wc_real_t)i * dr;
    g->r_hi = (i == n - 1) ? ro : ri + (wc_real_t)(i + 1) * dr;
    const wc_real_t d2 = g->r_hi * g->r_hi - g->r_lo * g->r_lo;
    const wc_real_t a2 = ro * ro - ri * ri;
    g->afrac = d2 / a2;
    if (c->pressure_law == WC_LAW_UNIFORM_PRESSURE) {
        const wc_real_t d3 = g->r_hi * g->r_hi * g->r_hi - g->r_lo * g->r_lo * g->r_lo;
        g->arm = WC_R(2.0) / WC_R(3.0) * d3 / a2;
        g->r_eff = g->arm / g->afrac;
    } else {
        g->arm = d2 / (WC_R(2.0) * (ro - ri));
        g->r_eff = WC_R(0.5) * (g->r_lo + g->r_hi);
    }
}

// Result of evaluating the friction pack at one slip (start of a step).
typedef struct {
    wc_real_t tf_Nm;      // kinetic friction torque magnitude at |omega|, N m
    wc_real_t cap_Nm;     // static capacity, N m
    wc_real_t mu_eff;     // tf / (n W Rm) (or the lumped mu), also valid when W = 0
    wc_real_t mu_static;  // static mu at the bulk temperature
    wc_real_t drag_c_Nms; // drag torque per slip rad/s (0 unless W = 0 and drag on), N m s
} wc__eval_t;

// Sanitises one input: NaN/Inf -> *last (flags bit 0), out of [lo, hi] -> clamped (bit 1); stores the
// accepted value in *last.
wc_real_t wc__sanitize(wc_real_t x, wc_real_t lo, wc_real_t hi, wc_real_t *last, unsigned *flags);

// Advances the applied pressure with the lag, handles the engagement-start bookkeeping and the cached
// oil viscosity. Returns the axial force, N.
wc_real_t wc__actuate(wc_clutch_t *s, wc_real_t cmd_kPa, wc_real_t oil_C);

// Evaluates friction at slip omega for axial force W. share[i] receives ring i's friction torque
// magnitude (lumped: share[0] = tf). share must hold WC_MAX_RINGS values.
void wc__eval(const wc_clutch_t *s, wc_real_t force_N, wc_real_t omega_rad_s, wc_real_t *share,
              wc__eval_t *e);

// Thermal step: ring i gets share[i]*scale + drag_heat_W*(its drag fraction); share is clobbered
// (used as the tridiagonal scratch). Then energies and wear: friction_J and drag_J of this step.
void wc__thermal(wc_clutch_t *s, wc_real_t *share, wc_real_t scale, wc_real_t drag_heat_W, wc_real_t oil_C);
void wc__account(wc_clutch_t *s, wc_real_t friction_J, wc_real_t drag_J);

// Fills the thermal/energy/wear part of *out from the state.
void wc__fill_out(const wc_clutch_t *s, wc_real_t force_N, wc_real_t omega_rad_s, const wc__eval_t *e,
                  wc_real_t oil_C, wc_out_t *out);

wc_status_t wc__flags_status(unsigned flags);
void wc__count_faults(wc_clutch_t *s, unsigned flags);

#endif // WC_INTERNAL_H
