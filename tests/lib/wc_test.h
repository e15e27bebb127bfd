// Shared helpers of the library's cmocka suites: tolerances per precision, a closeness assertion that
// prints both values, a deterministic PRNG, and small scenario builders.
#ifndef WC_TEST_H
#define WC_TEST_H

#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "wetclutch.h"

// Relative tolerances: TOL_EXACT for a closed-form evaluation (a few roundings), TOL_ACC for long
// accumulations (thousands of steps). float has 24 bits (6e-8), double 53 bits.
#ifdef WC_REAL_DOUBLE
#define TOL_EXACT 1e-12
#define TOL_ACC 1e-9
#define WCT_PRECISION "double"
#else
#define TOL_EXACT 2e-6
#define TOL_ACC 2e-4
#define WCT_PRECISION "float"
#endif

static inline void wct_close(double actual, double expected, double rel, double abs_tol, const char *what,
                             const char *file, int line) {
    const double tol = abs_tol + rel * fabs(expected);
    if (!(fabs(actual - expected) <= tol)) {
        print_error("%s = %.10g, expected %.10g (|diff| %.3g > tol %.3g)\n", what, actual, expected,
                    fabs(actual - expected), tol);
        _fail(file, line);
    }
}
#define assert_close(actual, expected, rel, abs_tol)                                                   \
    wct_close((double)(actual), (double)(expected), (rel), (abs_tol), #actual, __FILE__, __LINE__)

static inline void wct_finite_out(const wc_out_t *o, const char *file, int line) {
    const double v[] = {o->pressure_kPa, o->force_N, o->contact_pressure_kPa, o->speed_in_rpm, o->speed_out_rpm,
                        o->slip_rpm, o->slip_rad_s, o->sliding_speed_m_s, o->mu, o->mu_static, o->torque_Nm,
                        o->friction_torque_Nm, o->drag_torque_Nm, o->capacity_Nm, o->heat_W,
                        o->energy_engagement_J, o->energy_total_J, o->temp_C, o->temp_max_C, o->hot_radius_m,
                        o->oil_temp_C, o->eta_Pa_s, o->hersey, o->wear_energy_J_m2, o->wear_depth_m,
                        o->lining_remaining};
    for (size_t i = 0; i < sizeof v / sizeof v[0]; i++) {
        if (!isfinite(v[i])) {
            print_error("output field #%zu is not finite (%g)\n", i, v[i]);
            _fail(file, line);
        }
    }
}
#define assert_out_finite(o) wct_finite_out((o), __FILE__, __LINE__)

// xorshift64*: deterministic, seedable.
typedef struct {
    uint64_t s;
} wct_rng_t;
static inline uint64_t wct_next(wct_rng_t *r) {
    r->s ^= r->s >> 12;
    r->s ^= r->s << 25;
    r->s ^= r->s >> 27;
    return r->s * 0x2545F4914F6CDD1DULL;
}
static inline double wct_uniform(wct_rng_t *r, double lo, double hi) {
    return lo + (hi - lo) * ((double)(wct_next(r) >> 11) * (1.0 / 9007199254740992.0));
}
static inline int wct_int(wct_rng_t *r, int lo, int hi) { // inclusive
    return lo + (int)(wct_next(r) % (uint64_t)(hi - lo + 1));
}

// The actuation of a model without fill and centrifugal force: the pack always closed at the kiss point
// of the spring's force there, the pressure only lagged; for the tests whose closed forms predate them.
static inline void wct_no_fill(wc_params_t *p) {
    p->clutch.spring_force_N += p->clutch.spring_rate_N_m * p->clutch.stroke_m;
    p->clutch.spring_rate_N_m = WC_R(0.0);
    p->clutch.stroke_m = WC_R(0.0);
    p->clutch.dam_fraction = WC_R(1.0);
}

#define RPM2RAD (2.0 * 3.14159265358979323846 / 60.0)
#define PI_D 3.14159265358979323846

#endif // WC_TEST_H
