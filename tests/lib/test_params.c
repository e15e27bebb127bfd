// Suite "params": defaults are valid and physical, every invalid parameter is rejected naming its field,
// NaN/Inf in every real field is rejected, init refuses invalid sets and NULLs.
#include "wc_test.h"

static const wc_real_t v3[3] = {WC_R(0.0), WC_R(1.0), WC_R(5.0)};
static const wc_real_t v_bad_order[3] = {WC_R(0.0), WC_R(5.0), WC_R(1.0)};
static const wc_real_t t2[2] = {WC_R(40.0), WC_R(120.0)};
static const wc_real_t mu6[6] = {WC_R(0.10), WC_R(0.08), WC_R(0.12), WC_R(0.10), WC_R(0.14), WC_R(0.11)};
static const wc_real_t mu6_low[6] = {WC_R(0.10), WC_R(0.01), WC_R(0.12), WC_R(0.10), WC_R(0.14), WC_R(0.11)};
static const wc_real_t mu6_big[6] = {WC_R(0.10), WC_R(1.5), WC_R(0.12), WC_R(0.10), WC_R(0.14), WC_R(0.11)};
static const wc_mu_table_t tab_ok = {v3, t2, mu6, 3, 2};
static const wc_mu_table_t tab_order = {v_bad_order, t2, mu6, 3, 2};
static const wc_mu_table_t tab_low = {v3, t2, mu6_low, 3, 2};
static const wc_mu_table_t tab_big = {v3, t2, mu6_big, 3, 2};
static const wc_mu_table_t tab_dim = {v3, t2, mu6, 1, 2};
static const wc_mu_table_t tab_null = {v3, NULL, mu6, 3, 2};

static void defaults_valid_and_physical(void **st) {
    (void)st;
    wc_params_t p;
    wc_params_default(&p);
    wc_field_t bad = WC_FIELD_COUNT_;
    assert_int_equal(wc_params_validate(&p, &bad), WC_OK);
    assert_int_equal(bad, WC_FIELD_NONE);
    assert_int_equal(p.friction.model, WC_MU_STRIBECK);
    assert_true(p.friction.mu_static < p.friction.mu_kinetic); // rising (anti-shudder) curve
    assert_true(p.oil.drag_gap_m > WC_R(0.0));                 // drag on
    assert_close(wc_kiss_point_kPa(p.clutch.piston_area_m2, p.clutch.spring_force_N), 100.0, TOL_EXACT, 0.0);
    // Facing pressure at 1000 kPa stays below ~0.6 MPa.
    const wc_real_t w = wc_axial_force_N(WC_R(1000.0), p.clutch.piston_area_m2, p.clutch.spring_force_N);
    assert_true(wc_contact_pressure_kPa(w, wc_contact_area_m2(p.clutch.r_inner_m, p.clutch.r_outer_m)) < WC_R(600.0));
    wc_params_paper_example(&p);
    assert_int_equal(wc_params_validate(&p, &bad), WC_OK);
    assert_int_equal(p.clutch.faces, 6);
    assert_int_equal(p.thermal.rings, 0);
    wc_rig_params_t r;
    wc_rig_params_default(&r);
    assert_int_equal(wc_rig_params_validate(&r, &p, &bad), WC_OK);
    assert_int_equal(r.type, WC_RIG_INERTIA_STOP);
    wc_params_default(NULL);
    wc_params_paper_example(NULL);
    wc_rig_params_default(NULL);
}

// Case k: mutate a valid default set so that exactly one field is invalid; returns false past the end.
static bool mutate(wc_params_t *p, int k, wc_field_t *f) {
    wc_params_default(p);
    switch (k) {
    case 0: p->clutch.faces = 0; *f = WC_FIELD_CLUTCH_FACES; return true;
    case 1: p->clutch.faces = -2; *f = WC_FIELD_CLUTCH_FACES; return true;
    case 2: p->clutch.faces = 65; *f = WC_FIELD_CLUTCH_FACES; return true;
    case 3: p->clutch.r_inner_m = WC_R(0.0); *f = WC_FIELD_CLUTCH_R_INNER_M; return true;
    case 4: p->clutch.r_inner_m = WC_R(-0.05); *f = WC_FIELD_CLUTCH_R_INNER_M; return true;
    case 5: p->clutch.r_inner_m = WC_R(0.085); *f = WC_FIELD_CLUTCH_R_OUTER_M; return true; // Ri == Ro
    case 6: p->clutch.r_inner_m = WC_R(0.09); *f = WC_FIELD_CLUTCH_R_OUTER_M; return true;  // Ri > Ro
    case 7: p->clutch.r_outer_m = WC_R(2.0); *f = WC_FIELD_CLUTCH_R_OUTER_M; return true;
    case 8: p->clutch.pressure_law = (wc_pressure_law_t)7; *f = WC_FIELD_CLUTCH_PRESSURE_LAW; return true;
    case 9: p->clutch.piston_area_m2 = WC_R(0.0); *f = WC_FIELD_CLUTCH_PISTON_AREA_M2; return true;
    case 10: p->clutch.spring_force_N = WC_R(-1.0); *f = WC_FIELD_CLUTCH_SPRING_FORCE_N; return true;
    case 11: p->clutch.pressure_lag_s = WC_R(-0.01); *f = WC_FIELD_CLUTCH_PRESSURE_LAG_S; return true;
    case 12: p->clutch.lock_slip_rpm = WC_R(-1.0); *f = WC_FIELD_CLUTCH_LOCK_SLIP_RPM; return true;
    case 13: p->clutch.max_pressure_kPa = WC_R(0.0); *f = WC_FIELD_CLUTCH_MAX_PRESSURE_KPA; return true;
    case 14: p->clutch.max_speed_rpm = WC_R(-5.0); *f = WC_FIELD_CLUTCH_MAX_SPEED_RPM; return true;
    case 15: p->friction.model = (wc_friction_model_t)9; *f = WC_FIELD_FRICTION_MODEL; return true;
    case 16: p->friction.model = WC_MU_CONSTANT; p->friction.mu0 = WC_R(0.0); *f = WC_FIELD_FRICTION_MU0; return true;
    case 17: p->friction.model = WC_MU_LINEAR_TEMP; p->friction.mu0 = WC_R(1.2); *f = WC_FIELD_FRICTION_MU0; return true;
    case 18: p->friction.k_per_C = WC_R(0.2); *f = WC_FIELD_FRICTION_K_PER_C; return true;
    case 19: p->friction.t_ref_C = WC_R(900.0); *f = WC_FIELD_FRICTION_T_REF_C; return true;
    case 20: p->friction.mu_min = WC_R(-0.01); *f = WC_FIELD_FRICTION_MU_MIN; return true;
    case 21: p->friction.mu_min = WC_R(0.12); *f = WC_FIELD_FRICTION_MU_MIN; return true; // > mu_static 0.11
    case 22:
        p->friction.model = WC_MU_LINEAR_TEMP;
        p->friction.mu_min = WC_R(0.13); // > mu0 0.12
        *f = WC_FIELD_FRICTION_MU_MIN;
        return true;
    case 23: p->friction.mu_static = WC_R(0.0); *f = WC_FIELD_FRICTION_MU_STATIC; return true;
    case 24: p->friction.mu_kinetic = WC_R(1.5); *f = WC_FIELD_FRICTION_MU_KINETIC; return true;
    case 25: p->friction.v_stribeck_m_s = WC_R(0.0); *f = WC_FIELD_FRICTION_V_STRIBECK_M_S; return true;
    case 26: p->friction.delta = WC_R(0.0); *f = WC_FIELD_FRICTION_DELTA; return true;
    case 27: p->friction.delta = WC_R(11.0); *f = WC_FIELD_FRICTION_DELTA; return true;
    case 28: p->friction.viscous_s_per_m = WC_R(0.5); *f = WC_FIELD_FRICTION_VISCOUS_S_PER_M; return true;
    case 29: p->friction.hersey_mixed = WC_R(0.0); *f = WC_FIELD_FRICTION_HERSEY_MIXED; return true;
    case 30: p->friction.hersey_hydro = WC_R(1e-8); *f = WC_FIELD_FRICTION_HERSEY_HYDRO; return true;
    case 31: p->friction.model = WC_MU_TABLE; p->friction.table = NULL; *f = WC_FIELD_FRICTION_TABLE; return true;
    case 32: p->friction.model = WC_MU_TABLE; p->friction.table = &tab_order; *f = WC_FIELD_FRICTION_TABLE; return true;
    case 33: p->friction.model = WC_MU_TABLE; p->friction.table = &tab_low; *f = WC_FIELD_FRICTION_MU_MIN; return true;
    case 34: p->friction.model = WC_MU_TABLE; p->friction.table = &tab_big; *f = WC_FIELD_FRICTION_TABLE; return true;
    case 35: p->friction.model = WC_MU_TABLE; p->friction.table = &tab_dim; *f = WC_FIELD_FRICTION_TABLE; return true;
    case 36: p->friction.model = WC_MU_TABLE; p->friction.table = &tab_null; *f = WC_FIELD_FRICTION_TABLE; return true;
    case 37: p->thermal.mass_kg = WC_R(-0.6); *f = WC_FIELD_THERMAL_MASS_KG; return true;
    case 38: p->thermal.mass_kg = WC_R(0.0); *f = WC_FIELD_THERMAL_MASS_KG; return true;
    case 39: p->thermal.cp_J_kgK = WC_R(0.0); *f = WC_FIELD_THERMAL_CP_J_KGK; return true;
    case 40: p->thermal.h_W_m2K = WC_R(-1.0); *f = WC_FIELD_THERMAL_H_W_M2K; return true;
    case 41: p->thermal.cool_area_m2 = WC_R(-0.1); *f = WC_FIELD_THERMAL_COOL_AREA_M2; return true;
    case 42: p->thermal.rings = -1; *f = WC_FIELD_THERMAL_RINGS; return true;
    case 43: p->thermal.rings = WC_MAX_RINGS + 1; *f = WC_FIELD_THERMAL_RINGS; return true;
    case 44:
        if (WC_MAX_RINGS < 2) {
            p->thermal.rings = 99;
            *f = WC_FIELD_THERMAL_RINGS;
            return true;
        }
        p->thermal.rings = 2;
        p->thermal.conductivity_W_mK = WC_R(0.0);
        *f = WC_FIELD_THERMAL_CONDUCTIVITY_W_MK;
        return true;
    case 45:
        if (WC_MAX_RINGS < 2) {
            p->thermal.rings = 99;
            *f = WC_FIELD_THERMAL_RINGS;
            return true;
        }
        p->thermal.rings = 2;
        p->thermal.thickness_m = WC_R(0.0);
        *f = WC_FIELD_THERMAL_THICKNESS_M;
        return true;
    case 46: p->thermal.warn_C = WC_R(-500.0); *f = WC_FIELD_THERMAL_WARN_C; return true;
    case 47: p->thermal.crit_C = WC_R(100.0); *f = WC_FIELD_THERMAL_CRIT_C; return true; // crit < warn
    case 48: p->oil.temp_C = WC_R(300.0); *f = WC_FIELD_OIL_TEMP_C; return true;
    case 49: p->oil.drag_gap_m = WC_R(-1e-4); *f = WC_FIELD_OIL_DRAG_GAP_M; return true;
    case 50: p->oil.walther_a = WC_R(0.0); *f = WC_FIELD_OIL_WALTHER_A; return true;
    case 51: p->oil.walther_b = WC_R(-3.0); *f = WC_FIELD_OIL_WALTHER_B; return true;
    case 52: p->oil.density_kg_m3 = WC_R(0.0); *f = WC_FIELD_OIL_DENSITY_KG_M3; return true;
    case 53: p->wear.coeff_m3_J = WC_R(-1e-15); *f = WC_FIELD_WEAR_COEFF_M3_J; return true;
    case 54: p->wear.allowance_m = WC_R(0.0); *f = WC_FIELD_WEAR_ALLOWANCE_M; return true;
    default: return false;
    }
}

static void every_invalid_parameter_rejected(void **st) {
    (void)st;
    wc_params_t p;
    wc_field_t expect = WC_FIELD_NONE;
    int n = 0;
    for (int k = 0; mutate(&p, k, &expect); k++) {
        wc_field_t bad = WC_FIELD_NONE;
        const wc_status_t s = wc_params_validate(&p, &bad);
        if (s != WC_ERR_PARAM || bad != expect) {
            print_error("case %d: status %d field %s, expected %s\n", k, (int)s, wc_field_name(bad),
                        wc_field_name(expect));
            fail();
        }
        // init refuses it too and leaves the state unusable.
        wc_clutch_t c;
        memset(&c, 0, sizeof c);
        assert_int_equal(wc_clutch_init(&c, &p, WC_R(0.001), &bad), WC_ERR_PARAM);
        assert_int_equal(bad, expect);
        const wc_clutch_in_t in = {WC_R(100.0), WC_R(100.0), WC_R(0.0), WC_R(80.0)};
        wc_out_t o;
        assert_int_equal(wc_clutch_step(&c, &in, &o), WC_ERR_NOT_INIT);
        n++;
    }
    assert_int_equal(n, 55);
    // The valid table passes.
    wc_params_default(&p);
    p.friction.model = WC_MU_TABLE;
    p.friction.table = &tab_ok;
    assert_int_equal(wc_params_validate(&p, NULL), WC_OK);
}

// Every real field set to NaN, +Inf and -Inf is rejected naming that field.
static void nonfinite_fields_rejected(void **st) {
    (void)st;
    const wc_real_t bad_vals[3] = {(wc_real_t)NAN, (wc_real_t)INFINITY, -(wc_real_t)INFINITY};
    for (int b = 0; b < 3; b++) {
        wc_params_t p;
        wc_params_default(&p);
        if (WC_MAX_RINGS >= 2) {
            p.thermal.rings = 2; // so conductivity/thickness are checked
        }
        struct {
            wc_real_t *ptr;
            wc_field_t field;
        } f[] = {
            {&p.clutch.r_inner_m, WC_FIELD_CLUTCH_R_INNER_M},
            {&p.clutch.r_outer_m, WC_FIELD_CLUTCH_R_OUTER_M},
            {&p.clutch.piston_area_m2, WC_FIELD_CLUTCH_PISTON_AREA_M2},
            {&p.clutch.spring_force_N, WC_FIELD_CLUTCH_SPRING_FORCE_N},
            {&p.clutch.pressure_lag_s, WC_FIELD_CLUTCH_PRESSURE_LAG_S},
            {&p.clutch.lock_slip_rpm, WC_FIELD_CLUTCH_LOCK_SLIP_RPM},
            {&p.clutch.max_pressure_kPa, WC_FIELD_CLUTCH_MAX_PRESSURE_KPA},
            {&p.clutch.max_speed_rpm, WC_FIELD_CLUTCH_MAX_SPEED_RPM},
            {&p.friction.k_per_C, WC_FIELD_FRICTION_K_PER_C},
            {&p.friction.t_ref_C, WC_FIELD_FRICTION_T_REF_C},
            {&p.friction.mu_min, WC_FIELD_FRICTION_MU_MIN},
            {&p.friction.mu_static, WC_FIELD_FRICTION_MU_STATIC},
            {&p.friction.mu_kinetic, WC_FIELD_FRICTION_MU_KINETIC},
            {&p.friction.v_stribeck_m_s, WC_FIELD_FRICTION_V_STRIBECK_M_S},
            {&p.friction.delta, WC_FIELD_FRICTION_DELTA},
            {&p.friction.viscous_s_per_m, WC_FIELD_FRICTION_VISCOUS_S_PER_M},
            {&p.friction.hersey_mixed, WC_FIELD_FRICTION_HERSEY_MIXED},
            {&p.friction.hersey_hydro, WC_FIELD_FRICTION_HERSEY_HYDRO},
            {&p.thermal.mass_kg, WC_FIELD_THERMAL_MASS_KG},
            {&p.thermal.cp_J_kgK, WC_FIELD_THERMAL_CP_J_KGK},
            {&p.thermal.h_W_m2K, WC_FIELD_THERMAL_H_W_M2K},
            {&p.thermal.cool_area_m2, WC_FIELD_THERMAL_COOL_AREA_M2},
            {&p.thermal.conductivity_W_mK, WC_FIELD_THERMAL_CONDUCTIVITY_W_MK},
            {&p.thermal.thickness_m, WC_FIELD_THERMAL_THICKNESS_M},
            {&p.thermal.warn_C, WC_FIELD_THERMAL_WARN_C},
            {&p.thermal.crit_C, WC_FIELD_THERMAL_CRIT_C},
            {&p.oil.temp_C, WC_FIELD_OIL_TEMP_C},
            {&p.oil.drag_gap_m, WC_FIELD_OIL_DRAG_GAP_M},
            {&p.oil.walther_a, WC_FIELD_OIL_WALTHER_A},
            {&p.oil.walther_b, WC_FIELD_OIL_WALTHER_B},
            {&p.oil.density_kg_m3, WC_FIELD_OIL_DENSITY_KG_M3},
            {&p.wear.coeff_m3_J, WC_FIELD_WEAR_COEFF_M3_J},
            {&p.wear.allowance_m, WC_FIELD_WEAR_ALLOWANCE_M},
        };
        for (size_t i = 0; i < sizeof f / sizeof f[0]; i++) {
            if (WC_MAX_RINGS < 2 &&
                (f[i].field == WC_FIELD_THERMAL_CONDUCTIVITY_W_MK || f[i].field == WC_FIELD_THERMAL_THICKNESS_M)) {
                continue;
            }
            const wc_real_t keep = *f[i].ptr;
            *f[i].ptr = bad_vals[b];
            wc_field_t got = WC_FIELD_NONE;
            if (wc_params_validate(&p, &got) != WC_ERR_PARAM || got != f[i].field) {
                print_error("value %d in %s: got field %s\n", b, wc_field_name(f[i].field), wc_field_name(got));
                fail();
            }
            *f[i].ptr = keep;
        }
        assert_int_equal(wc_params_validate(&p, NULL), WC_OK);
    }
    // mu0 only matters for constant/linear_temp.
    wc_params_t p;
    wc_params_default(&p);
    p.friction.model = WC_MU_LINEAR_TEMP;
    p.friction.mu0 = (wc_real_t)NAN;
    wc_field_t got;
    assert_int_equal(wc_params_validate(&p, &got), WC_ERR_PARAM);
    assert_int_equal(got, WC_FIELD_FRICTION_MU0);
}

static void rig_and_dt_validation(void **st) {
    (void)st;
    wc_params_t p;
    wc_params_default(&p);
    wc_rig_params_t r;
    wc_field_t bad;
    wc_rig_params_default(&r);
    r.type = (wc_rig_type_t)5;
    assert_int_equal(wc_rig_params_validate(&r, &p, &bad), WC_ERR_PARAM);
    assert_int_equal(bad, WC_FIELD_RIG_TYPE);
    wc_rig_params_default(&r);
    r.j_in_kgm2 = WC_R(0.0);
    assert_int_equal(wc_rig_params_validate(&r, &p, &bad), WC_ERR_PARAM);
    assert_int_equal(bad, WC_FIELD_RIG_J_IN_KGM2);
    wc_rig_params_default(&r);
    r.type = WC_RIG_TWO_INERTIA;
    r.j_out_kgm2 = (wc_real_t)NAN;
    assert_int_equal(wc_rig_params_validate(&r, &p, &bad), WC_ERR_PARAM);
    assert_int_equal(bad, WC_FIELD_RIG_J_OUT_KGM2);
    r.type = WC_RIG_INERTIA_STOP; // j_out unused there
    assert_int_equal(wc_rig_params_validate(&r, &p, &bad), WC_OK);
    wc_rig_params_default(&r);
    r.speed_in_rpm = WC_R(20000.0); // > max_speed_rpm 10000
    assert_int_equal(wc_rig_params_validate(&r, &p, &bad), WC_ERR_PARAM);
    assert_int_equal(bad, WC_FIELD_RIG_SPEED_IN_RPM);
    wc_rig_params_default(&r);
    r.speed_out_rpm = (wc_real_t)INFINITY;
    assert_int_equal(wc_rig_params_validate(&r, &p, &bad), WC_ERR_PARAM);
    assert_int_equal(bad, WC_FIELD_RIG_SPEED_OUT_RPM);
    wc_rig_params_default(&r);
    // dt.
    wc_clutch_t c;
    const wc_real_t dts[] = {WC_R(0.0), WC_R(-0.001), WC_R(2.0), (wc_real_t)NAN};
    for (size_t i = 0; i < 4; i++) {
        assert_int_equal(wc_clutch_init(&c, &p, dts[i], &bad), WC_ERR_PARAM);
        assert_int_equal(bad, WC_FIELD_SIM_DT_S);
    }
    wc_engage_t e;
    assert_int_equal(wc_engage_init(&e, &p, &r, WC_R(0.0), &bad), WC_ERR_PARAM);
    assert_int_equal(bad, WC_FIELD_SIM_DT_S);
    r.j_in_kgm2 = WC_R(-1.0);
    assert_int_equal(wc_engage_init(&e, &p, &r, WC_R(0.001), &bad), WC_ERR_PARAM);
    assert_int_equal(bad, WC_FIELD_RIG_J_IN_KGM2);
    wc_engage_in_t ein;
    memset(&ein, 0, sizeof ein);
    wc_out_t o;
    assert_int_equal(wc_engage_step(&e, &ein, &o), WC_ERR_NOT_INIT);
}

static void null_arguments(void **st) {
    (void)st;
    wc_params_t p;
    wc_params_default(&p);
    wc_rig_params_t r;
    wc_rig_params_default(&r);
    wc_field_t bad;
    wc_clutch_t c;
    wc_engage_t e;
    wc_out_t o;
    assert_int_equal(wc_params_validate(NULL, &bad), WC_ERR_NULL);
    assert_int_equal(wc_rig_params_validate(NULL, &p, &bad), WC_ERR_NULL);
    assert_int_equal(wc_clutch_init(NULL, &p, WC_R(0.001), &bad), WC_ERR_NULL);
    assert_int_equal(wc_clutch_init(&c, NULL, WC_R(0.001), &bad), WC_ERR_NULL);
    assert_int_equal(wc_engage_init(&e, &p, NULL, WC_R(0.001), &bad), WC_ERR_NULL);
    assert_int_equal(wc_clutch_init(&c, &p, WC_R(0.001), NULL), WC_OK);
    const wc_clutch_in_t in = {WC_R(0.0), WC_R(0.0), WC_R(0.0), WC_R(80.0)};
    assert_int_equal(wc_clutch_step(&c, NULL, &o), WC_ERR_NULL);
    assert_int_equal(wc_clutch_step(&c, &in, NULL), WC_ERR_NULL);
    assert_int_equal(wc_clutch_step(NULL, &in, &o), WC_ERR_NULL);
    assert_int_equal(wc_clutch_reset(NULL), WC_ERR_NULL);
    assert_int_equal(wc_engage_step(NULL, NULL, NULL), WC_ERR_NULL);
    wc_steady_out_t so;
    assert_int_equal(wc_steady_solve(&p, NULL, &so), WC_ERR_NULL);
    assert_close(wc_clutch_temp_bulk_C(NULL), 0.0, 0.0, 0.0);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(defaults_valid_and_physical),
        cmocka_unit_test(every_invalid_parameter_rejected),
        cmocka_unit_test(nonfinite_fields_rejected),
        cmocka_unit_test(rig_and_dt_validation),
        cmocka_unit_test(null_arguments),
    };
    return cmocka_run_group_tests_name("params (" WCT_PRECISION ")", tests, NULL, NULL);
}
