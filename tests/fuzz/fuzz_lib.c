/* The wetclutch library: random parameter sets through wc_params_validate, then steps with
 * NaN/Inf/huge/subnormal inputs, and the steady-state solver.
 *
 * Input: perturbations of wc_params_default() / wc_rig_params_default() through the public
 * structs (a field, a special or scaled value), the step dt, then segments of steps, each with
 * its own inputs held for up to 4096 steps (so a release can be held long enough to decay).
 * Properties, for a parameter set the validator accepts and an init that succeeds:
 *   lib.finite          every output of every step (any status but NULL/NOT_INIT) and of an
 *                       OK/NOT_CONVERGED steady solve is finite ("every output stays finite,
 *                       always, or the call returns an error"); reported as lib.finite.tiny_dt
 *                       for a dt below 1e-30 s, as lib.viscosity when the viscosity is outside
 *                       its range below, lib.finite.hersey when only the Hersey number is not
 *                       finite, lib.finite.steady for the steady-state solver
 *   lib.energy          energies and the heat rate are >= 0
 *   lib.lining          lining_remaining is within [0, 1]
 *   lib.release         after the command has been 0 for 120 pressure-lag time constants (and
 *                       at least 2 steps) the applied pressure and the force are exactly 0, so
 *                       the next apply is a new engagement (e^-120 takes any pressure the model
 *                       accepts below the smallest float)
 *   lib.viscosity       the oil viscosity of every step is within [1e-5, 1e3] Pa s: what liquid
 *                       lubricants span between -40 and 200 degC (light oils near 1e-3 Pa s
 *                       hot, heavy gear oils near 1e2 Pa s cold); a value outside means the
 *                       Walther coefficients describe no oil
 */
#include <float.h>
#include <math.h>

#include "fuzz_common.h"
#include "wetclutch.h"

static wc_real_t special(fz_in_t *in, wc_real_t base)
{
    const uint8_t sel = fz_u8(in);
    const uint32_t raw = fz_u32(in);
    switch (sel % 20u) {
    case 0: return (wc_real_t)NAN;
    case 1: return (wc_real_t)INFINITY;
    case 2: return -(wc_real_t)INFINITY;
    case 3: return WC_R(0.0);
    case 4: return -WC_R(0.0);
    case 5: return (wc_real_t)1e-40f;                /* float subnormal */
    case 6: return (wc_real_t)FLT_MIN;
    case 7: return (wc_real_t)1e30f;
    case 8: return (wc_real_t)FLT_MAX;
    case 9: return -base;
    case 10: return (wc_real_t)1e-38f;
    case 11: {                                       /* any float bit pattern */
        float f;
        memcpy(&f, &raw, sizeof f);
        return (wc_real_t)f;
    }
    default: {                                       /* the base scaled by 2^(-16..+16) */
        const int e = (int)(raw % 33u) - 16;
        return base * (wc_real_t)ldexp(1.0, e) * (wc_real_t)(0.5 + (double)(raw >> 16) / 65536.0);
    }
    }
}

/* The real fields a perturbation can hit. */
static wc_real_t *real_field(wc_params_t *p, wc_rig_params_t *r, unsigned k)
{
    wc_real_t *const f[] = {
        &p->clutch.r_inner_m, &p->clutch.r_outer_m, &p->clutch.piston_area_m2, &p->clutch.spring_force_N,
        &p->clutch.pressure_lag_s, &p->clutch.lock_slip_rpm, &p->clutch.max_pressure_kPa, &p->clutch.max_speed_rpm,
        &p->friction.mu0, &p->friction.k_per_C, &p->friction.t_ref_C, &p->friction.mu_min, &p->friction.mu_static,
        &p->friction.mu_kinetic, &p->friction.v_stribeck_m_s, &p->friction.delta, &p->friction.viscous_s_per_m,
        &p->friction.hersey_mixed, &p->friction.hersey_hydro, &p->thermal.mass_kg, &p->thermal.cp_J_kgK,
        &p->thermal.h_W_m2K, &p->thermal.cool_area_m2, &p->thermal.conductivity_W_mK, &p->thermal.thickness_m,
        &p->thermal.warn_C, &p->thermal.crit_C, &p->oil.temp_C, &p->oil.drag_gap_m, &p->oil.walther_a,
        &p->oil.walther_b, &p->oil.density_kg_m3, &p->wear.coeff_m3_J, &p->wear.allowance_m, &r->j_in_kgm2,
        &r->j_out_kgm2, &r->speed_in_rpm, &r->speed_out_rpm,
    };
    return f[k % (sizeof f / sizeof f[0])];
}

static wc_real_t table_v[3] = {WC_R(0.0), WC_R(1.0), WC_R(10.0)};
static wc_real_t table_t[3] = {WC_R(20.0), WC_R(80.0), WC_R(150.0)};
static wc_real_t table_mu[9] = {WC_R(0.12), WC_R(0.11), WC_R(0.10), WC_R(0.13), WC_R(0.12),
                                WC_R(0.11), WC_R(0.14), WC_R(0.13), WC_R(0.12)};
static wc_mu_table_t table = {table_v, table_t, table_mu, 3, 3};

static void perturb(fz_in_t *in, wc_params_t *p, wc_rig_params_t *r)
{
    const uint8_t what = fz_u8(in);
    const uint8_t v = fz_u8(in);
    switch (what % 8u) {
    case 0: p->clutch.faces = (int)(int8_t)v; return;
    case 1: p->thermal.rings = (int)(v % 20u) - 1; return;
    case 2: p->clutch.pressure_law = (wc_pressure_law_t)(v % 3u); return;
    case 3:
        p->friction.model = (wc_friction_model_t)(v % 5u);
        p->friction.table = (v & 0x80u) ? NULL : &table;
        return;
    case 4: r->type = (wc_rig_type_t)(v % 4u); return;
    case 5: table_mu[v % 9u] = special(in, table_mu[v % 9u]); return;
    default: {
        wc_real_t *f = real_field(p, r, v);
        *f = special(in, *f);
        return;
    }
    }
}

static bool finite_out(const wc_out_t *o)
{
    const wc_real_t v[] = {o->pressure_kPa, o->force_N, o->contact_pressure_kPa, o->speed_in_rpm, o->speed_out_rpm,
                           o->slip_rpm, o->slip_rad_s, o->sliding_speed_m_s, o->mu, o->mu_static, o->torque_Nm,
                           o->friction_torque_Nm, o->drag_torque_Nm, o->capacity_Nm, o->heat_W,
                           o->energy_engagement_J, o->energy_total_J, o->temp_C, o->temp_max_C, o->hot_radius_m,
                           o->oil_temp_C, o->eta_Pa_s, o->hersey, o->wear_energy_J_m2, o->wear_depth_m,
                           o->lining_remaining};
    for (size_t i = 0; i < sizeof v / sizeof v[0]; ++i) {
        if (!isfinite(v[i])) {
            return false;
        }
    }
    return true;
}

typedef struct {
    double zero_cmd_s;   /* how long the command has been 0 */
    unsigned zero_steps;
} release_t;

/* lib.finite, named by the input's kind where a known defect has one (open.txt): a step dt
 * below 1e-30 s, a viscosity outside lib.viscosity's range (then the non-finite output is its
 * consequence), or the Hersey number the only output that is not finite. */
static const char *finite_property(double dt, const wc_out_t *o)
{
    if (dt < 1e-30) {
        return "lib.finite.tiny_dt";
    }
    if (!(o->eta_Pa_s >= WC_R(1e-5) && o->eta_Pa_s <= WC_R(1e3))) {
        return "lib.viscosity";   /* what follows from a viscosity no oil has */
    }
    wc_out_t h = *o;
    h.hersey = WC_R(0.0);
    return finite_out(&h) ? "lib.finite.hersey" : "lib.finite";
}

static void check_out(const wc_params_t *p, double dt, wc_real_t cmd, const wc_out_t *o, release_t *rel)
{
    if (!finite_out(o)) {
        fz_violation(finite_property(dt, o), "a non-finite output (dt %g s: torque %g, temp %g, hersey %g, eta %g)", dt,
                     (double)o->torque_Nm, (double)o->temp_max_C, (double)o->hersey, (double)o->eta_Pa_s);
        return;   /* the other properties compare numbers */
    }
    FZ_CHECK("lib.energy", o->energy_total_J >= 0 && o->energy_engagement_J >= 0 && o->heat_W >= 0,
             "a negative energy: total %g, engagement %g, heat %g W", (double)o->energy_total_J,
             (double)o->energy_engagement_J, (double)o->heat_W);
    FZ_CHECK("lib.lining", o->lining_remaining >= 0 && o->lining_remaining <= 1, "lining_remaining %g",
             (double)o->lining_remaining);
    FZ_CHECK("lib.viscosity", !(o->eta_Pa_s < WC_R(1e-5) || o->eta_Pa_s > WC_R(1e3)),
             "viscosity %g Pa s at %g degC (Walther A %g, B %g)", (double)o->eta_Pa_s, (double)o->oil_temp_C,
             (double)p->oil.walther_a, (double)p->oil.walther_b);
    if (cmd == WC_R(0.0)) {
        rel->zero_cmd_s += dt;
        ++rel->zero_steps;
    } else {
        rel->zero_cmd_s = 0.0;
        rel->zero_steps = 0;
    }
    if (rel->zero_steps >= 2u && rel->zero_cmd_s >= 120.0 * (double)p->clutch.pressure_lag_s) {
        FZ_CHECK("lib.release", o->pressure_kPa == WC_R(0.0) && o->force_N == WC_R(0.0),
                 "released for %g s (lag %g s): applied pressure %g kPa, force %g N, state %d", rel->zero_cmd_s,
                 (double)p->clutch.pressure_lag_s, (double)o->pressure_kPa, (double)o->force_N, (int)o->state);
    }
}

/* FUZZ_TRACE=1: print what an input does (for triage of a saved input). */
static bool tracing(void)
{
    static int t = -1;
    if (t < 0) {
        t = getenv("FUZZ_TRACE") != NULL;
    }
    return t != 0;
}

static void trace_params(const wc_params_t *p, const wc_rig_params_t *r, wc_real_t dt, bool engage)
{
    wc_params_t d;
    wc_rig_params_t dr;
    wc_params_default(&d);
    wc_rig_params_default(&dr);
    for (unsigned k = 0; k < 38u; ++k) {
        const wc_real_t a = *real_field((wc_params_t *)(uintptr_t)p, (wc_rig_params_t *)(uintptr_t)r, k);
        const wc_real_t b = *real_field(&d, &dr, k);
        if (memcmp(&a, &b, sizeof a) != 0) {
            fprintf(stderr, "trace: real field %u = %.9g (default %.9g)\n", k, (double)a, (double)b);
        }
    }
    fprintf(stderr, "trace: faces %d rings %d law %d model %d rig %d dt %.9g %s\n", p->clutch.faces, p->thermal.rings,
            (int)p->clutch.pressure_law, (int)p->friction.model, (int)r->type, (double)dt, engage ? "engage" : "clutch");
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fz_begin(data, size);
    fz_in_t in = {data, size};
    wc_params_t p;
    wc_rig_params_t r;
    wc_params_default(&p);
    wc_rig_params_default(&r);
    table_mu[0] = WC_R(0.12);
    const unsigned n_perturb = fz_u8(&in) % 9u;
    for (unsigned i = 0; i < n_perturb; ++i) {
        perturb(&in, &p, &r);
    }
    const wc_real_t dt = (fz_u8(&in) & 1u) ? special(&in, WC_R(0.001)) : WC_R(0.001);
    const bool engage = (fz_u8(&in) & 1u) != 0u;

    /* The steady-state solver takes the parameters unvalidated (it validates them). */
    wc_steady_in_t sq = {special(&in, WC_R(4000.0)), special(&in, WC_R(100.0)), special(&in, WC_R(80.0)),
                         special(&in, WC_R(0.01)), (int)(fz_u8(&in) % 250u), special(&in, WC_R(1.0))};
    wc_steady_out_t so;
    const wc_status_t ss = wc_steady_solve(&p, &sq, &so);
    if (ss == WC_OK || ss == WC_ERR_NOT_CONVERGED) {
        FZ_CHECK("lib.finite.steady", isfinite(so.mu) && isfinite(so.torque_Nm) && isfinite(so.heat_W) && isfinite(so.temp_C),
                 "steady solve status %d: mu %g, torque %g, heat %g, temp %g", (int)ss, (double)so.mu,
                 (double)so.torque_Nm, (double)so.heat_W, (double)so.temp_C);
    }

    if (tracing()) {
        trace_params(&p, &r, dt, engage);
    }
    if (wc_params_validate(&p, NULL) != WC_OK) {
        return 0;
    }
    static wc_engage_t e;
    static wc_clutch_t c;
    const wc_status_t st = engage ? wc_engage_init(&e, &p, &r, dt, NULL) : wc_clutch_init(&c, &p, dt, NULL);
    if (st != WC_OK) {
        return 0;
    }
    release_t rel = {0.0, 0};
    unsigned total = 0;
    const unsigned n_seg = fz_u8(&in) % 17u;
    for (unsigned s = 0; s < n_seg && total < 4000u; ++s) {
        const wc_real_t cmd = (fz_u8(&in) & 1u) ? WC_R(0.0) : special(&in, WC_R(800.0));
        const wc_real_t n_in = special(&in, WC_R(3000.0));
        const wc_real_t n_out = special(&in, WC_R(0.0));
        const wc_real_t oil = special(&in, WC_R(80.0));
        const wc_real_t t_drive = special(&in, WC_R(0.0));
        const uint8_t flags = fz_u8(&in);
        const unsigned steps = (1u + fz_u8(&in)) * ((flags & 0x80u) ? 16u : 1u);
        if (tracing()) {
            fprintf(stderr, "trace: %u steps: cmd %g, in %g, out %g rpm, oil %g, drive %g, flags %02x\n", steps,
                    (double)cmd, (double)n_in, (double)n_out, (double)oil, (double)t_drive, flags);
        }
        for (unsigned k = 0; k < steps && total < 4000u; ++k, ++total) {
            wc_out_t o;
            wc_status_t rs;
            if (engage) {
                const wc_engage_in_t ei = {cmd, oil, t_drive, WC_R(0.0), (flags & 1u) != 0u, (flags & 2u) != 0u,
                                           n_in, n_out};
                rs = wc_engage_step(&e, &ei, &o);
            } else {
                const wc_clutch_in_t ci = {cmd, n_in, n_out, oil};
                rs = wc_clutch_step(&c, &ci, &o);
            }
            FZ_CHECK("lib.status", rs != WC_ERR_NULL && rs != WC_ERR_NOT_INIT, "step status %d after a good init",
                     (int)rs);
            check_out(&p, (double)dt, cmd, &o, &rel);
        }
    }
    return 0;
}
