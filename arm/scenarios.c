/* The golden scenarios: the paper example, an inertia stop (lumped), a radial-ring engagement
 * (16 rings) and the clutch-only estimator step of a TCU (8 rings, measured speeds). */
#include "scenarios.h"

#include <stddef.h>

static const char *const names[SC_COUNT] = {
    "paper_example", "inertia_stop_lumped", "radial_rings16", "estimator_rings8"};
static const int steps[SC_COUNT] = {500, 1200, 1200, 1000};
static const char *const columns[SC_NOUT] = {
    "state", "pressure_kPa", "force_N", "speed_in_rpm", "speed_out_rpm", "mu", "torque_Nm", "heat_W",
    "energy_total_J", "temp_C", "temp_max_C", "hot_radius_m", "eta_Pa_s", "wear_depth_m"};

const char *sc_name(int scenario)
{
    return (scenario >= 0 && scenario < SC_COUNT) ? names[scenario] : "?";
}

int sc_steps(int scenario)
{
    return (scenario >= 0 && scenario < SC_COUNT) ? steps[scenario] : 0;
}

const char *sc_column_name(int column)
{
    return (column >= 0 && column < SC_NOUT) ? columns[column] : "?";
}

static void to_row(const wc_out_t *o, float row[SC_NOUT])
{
    row[SC_STATE] = (float)o->state;
    row[SC_PRESSURE_KPA] = (float)o->pressure_kPa;
    row[SC_FORCE_N] = (float)o->force_N;
    row[SC_SPEED_IN_RPM] = (float)o->speed_in_rpm;
    row[SC_SPEED_OUT_RPM] = (float)o->speed_out_rpm;
    row[SC_MU] = (float)o->mu;
    row[SC_TORQUE_NM] = (float)o->torque_Nm;
    row[SC_HEAT_W] = (float)o->heat_W;
    row[SC_ENERGY_TOTAL_J] = (float)o->energy_total_J;
    row[SC_TEMP_C] = (float)o->temp_C;
    row[SC_TEMP_MAX_C] = (float)o->temp_max_C;
    row[SC_HOT_RADIUS_M] = (float)o->hot_radius_m;
    row[SC_ETA_PA_S] = (float)o->eta_Pa_s;
    row[SC_WEAR_DEPTH_M] = (float)o->wear_depth_m;
}

/* Engagement on the inertia_stop rig: input coasting from rig.speed_in_rpm, output held at 0. */
static int run_engage(const wc_params_t *p, const wc_rig_params_t *r, int scenario, sc_sink_t sink, void *ctx)
{
    wc_engage_t s;
    wc_field_t bad = WC_FIELD_NONE;
    const wc_status_t st = wc_engage_init(&s, p, r, WC_R(0.001), &bad);
    if (st != WC_OK) {
        return (int)st;
    }
    const int n = steps[scenario];
    for (int k = 0; k < n; ++k) {
        wc_engage_in_t in = {0};
        in.oil_temp_C = p->oil.temp_C;
        if (scenario == 0) {
            /* paper example: 400 kPa on a 0.01 m^2 piston = 4000 N from step 10 */
            in.pressure_kPa = (k >= 10) ? WC_R(400.0) : WC_R(0.0);
        } else if (scenario == 1) {
            /* 50 steps open (drag), a 200 ms ramp to 600 kPa, hold */
            const int kr = k - 50;
            in.pressure_kPa = (kr <= 0) ? WC_R(0.0)
                              : (kr >= 200) ? WC_R(600.0)
                                            : WC_R(600.0) * (wc_real_t)kr / WC_R(200.0);
        } else {
            /* a 500 kPa step through the 20 ms actuator lag; oil 10 K warmer from step 600 */
            in.pressure_kPa = (k >= 20) ? WC_R(500.0) : WC_R(0.0);
            if (k >= 600) {
                in.oil_temp_C = p->oil.temp_C + WC_R(10.0);
            }
        }
        wc_out_t out;
        if (wc_engage_step(&s, &in, &out) != WC_OK) {
            return -100 - k;
        }
        float row[SC_NOUT];
        to_row(&out, row);
        sink(ctx, k, row);
    }
    return 0;
}

/* TCU estimator: measured speeds converge, pressure steps 0 -> 300 -> 700 kPa -> 0. */
static int run_estimator(const wc_params_t *p, sc_sink_t sink, void *ctx)
{
    wc_clutch_t c;
    wc_field_t bad = WC_FIELD_NONE;
    const wc_status_t st = wc_clutch_init(&c, p, WC_R(0.001), &bad);
    if (st != WC_OK) {
        return (int)st;
    }
    const int n = steps[3];
    for (int k = 0; k < n; ++k) {
        wc_clutch_in_t in;
        const wc_real_t kf = (wc_real_t)k;
        in.pressure_kPa = (k < 100) ? WC_R(0.0) : (k < 300) ? WC_R(300.0) : (k < 900) ? WC_R(700.0) : WC_R(0.0);
        in.speed_out_rpm = WC_R(1000.0) + WC_R(0.5) * kf;
        in.speed_in_rpm = (k < 700) ? WC_R(2500.0) - WC_R(1.5) * kf : WC_R(1000.0) + WC_R(0.5) * kf;
        in.oil_temp_C = p->oil.temp_C + WC_R(0.01) * kf;
        wc_out_t out;
        if (wc_clutch_step(&c, &in, &out) != WC_OK) {
            return -100 - k;
        }
        float row[SC_NOUT];
        to_row(&out, row);
        sink(ctx, k, row);
    }
    return 0;
}

int sc_run(int scenario, sc_sink_t sink, void *ctx)
{
    wc_params_t p;
    wc_rig_params_t r;
    wc_rig_params_default(&r);
    switch (scenario) {
    case 0:
        wc_params_paper_example(&p);
        r.type = WC_RIG_INERTIA_STOP;
        r.j_in_kgm2 = WC_R(0.5);
        r.speed_in_rpm = WC_R(1000.0);
        r.speed_out_rpm = WC_R(0.0);
        return run_engage(&p, &r, scenario, sink, ctx);
    case 1:
        wc_params_default(&p);
        p.thermal.rings = 0;
        return run_engage(&p, &r, scenario, sink, ctx);
    case 2:
        wc_params_default(&p);
        p.thermal.rings = 16;
        return run_engage(&p, &r, scenario, sink, ctx);
    case 3:
        wc_params_default(&p);
        return run_estimator(&p, sink, ctx);
    default:
        return -1000;
    }
}
