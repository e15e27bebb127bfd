// wetclutch -- parameter defaults, validation and names.
#include <string.h>

#include "wc_internal.h"

// All names in field order, NUL-separated, in one string: no pointer table (which would need
// relocations / .data.rel.ro in PIC builds) and no fixed-width padding (flash).
static const char wc__field_names[] =
    "none\0"  // WC_FIELD_NONE
    "clutch.faces\0"  // WC_FIELD_CLUTCH_FACES
    "clutch.r_inner_m\0"  // WC_FIELD_CLUTCH_R_INNER_M
    "clutch.r_outer_m\0"  // WC_FIELD_CLUTCH_R_OUTER_M
    "clutch.pressure_law\0"  // WC_FIELD_CLUTCH_PRESSURE_LAW
    "clutch.piston_area_m2\0"  // WC_FIELD_CLUTCH_PISTON_AREA_M2
    "clutch.spring_force_N\0"  // WC_FIELD_CLUTCH_SPRING_FORCE_N
    "clutch.pressure_lag_s\0"  // WC_FIELD_CLUTCH_PRESSURE_LAG_S
    "clutch.lock_slip_rpm\0"  // WC_FIELD_CLUTCH_LOCK_SLIP_RPM
    "clutch.max_pressure_kPa\0"  // WC_FIELD_CLUTCH_MAX_PRESSURE_KPA
    "clutch.max_speed_rpm\0"  // WC_FIELD_CLUTCH_MAX_SPEED_RPM
    "friction.model\0"  // WC_FIELD_FRICTION_MODEL
    "friction.mu0\0"  // WC_FIELD_FRICTION_MU0
    "friction.k_per_C\0"  // WC_FIELD_FRICTION_K_PER_C
    "friction.t_ref_C\0"  // WC_FIELD_FRICTION_T_REF_C
    "friction.mu_min\0"  // WC_FIELD_FRICTION_MU_MIN
    "friction.mu_static\0"  // WC_FIELD_FRICTION_MU_STATIC
    "friction.mu_kinetic\0"  // WC_FIELD_FRICTION_MU_KINETIC
    "friction.v_stribeck_m_s\0"  // WC_FIELD_FRICTION_V_STRIBECK_M_S
    "friction.delta\0"  // WC_FIELD_FRICTION_DELTA
    "friction.viscous_s_per_m\0"  // WC_FIELD_FRICTION_VISCOUS_S_PER_M
    "friction.hersey_mixed\0"  // WC_FIELD_FRICTION_HERSEY_MIXED
    "friction.hersey_hydro\0"  // WC_FIELD_FRICTION_HERSEY_HYDRO
    "friction.table\0"  // WC_FIELD_FRICTION_TABLE
    "thermal.mass_kg\0"  // WC_FIELD_THERMAL_MASS_KG
    "thermal.cp_J_kgK\0"  // WC_FIELD_THERMAL_CP_J_KGK
    "thermal.h_W_m2K\0"  // WC_FIELD_THERMAL_H_W_M2K
    "thermal.cool_area_m2\0"  // WC_FIELD_THERMAL_COOL_AREA_M2
    "thermal.rings\0"  // WC_FIELD_THERMAL_RINGS
    "thermal.conductivity_W_mK\0"  // WC_FIELD_THERMAL_CONDUCTIVITY_W_MK
    "thermal.thickness_m\0"  // WC_FIELD_THERMAL_THICKNESS_M
    "thermal.warn_C\0"  // WC_FIELD_THERMAL_WARN_C
    "thermal.crit_C\0"  // WC_FIELD_THERMAL_CRIT_C
    "oil.temp_C\0"  // WC_FIELD_OIL_TEMP_C
    "oil.drag_gap_m\0"  // WC_FIELD_OIL_DRAG_GAP_M
    "oil.walther_a\0"  // WC_FIELD_OIL_WALTHER_A
    "oil.walther_b\0"  // WC_FIELD_OIL_WALTHER_B
    "oil.density_kg_m3\0"  // WC_FIELD_OIL_DENSITY_KG_M3
    "wear.coeff_m3_J\0"  // WC_FIELD_WEAR_COEFF_M3_J
    "wear.allowance_m\0"  // WC_FIELD_WEAR_ALLOWANCE_M
    "sim.dt_s\0"  // WC_FIELD_SIM_DT_S
    "rig.type\0"  // WC_FIELD_RIG_TYPE
    "rig.j_in_kgm2\0"  // WC_FIELD_RIG_J_IN_KGM2
    "rig.j_out_kgm2\0"  // WC_FIELD_RIG_J_OUT_KGM2
    "rig.speed_in_rpm\0"  // WC_FIELD_RIG_SPEED_IN_RPM
    "rig.speed_out_rpm\0"  // WC_FIELD_RIG_SPEED_OUT_RPM
;

const char *wc_field_name(wc_field_t field) {
    if ((unsigned)field >= (unsigned)WC_FIELD_COUNT_) {
        return "unknown";
    }
    const char *q = wc__field_names;
    for (int k = 0; k < (int)WC_FIELD_COUNT_; k++) {
        if (k == (int)field) {
            break;
        }
        for (int j = 0; j < 64 && *q != '\0'; j++) { // names are < 64 characters
            q++;
        }
        q++;
    }
    return q;
}

const char *wc_status_str(wc_status_t status) {
    switch (status) {
    case WC_OK: return "ok";
    case WC_ERR_NULL: return "null pointer argument";
    case WC_ERR_PARAM: return "invalid parameter";
    case WC_ERR_NONFINITE: return "non-finite input";
    case WC_ERR_RANGE: return "input out of range";
    case WC_ERR_NOT_CONVERGED: return "not converged";
    case WC_ERR_NOT_INIT: return "state not initialised";
    default: return "unknown status";
    }
}

// The defaults as data (flash: a copy is smaller than the code that would store each field).
static const wc_params_t wc__defaults = {
    .clutch = {.faces = 8,
               .r_inner_m = WC_R(0.064),
               .r_outer_m = WC_R(0.085),
               .pressure_law = WC_LAW_UNIFORM_WEAR,
               .piston_area_m2 = WC_R(0.006),
               .spring_force_N = WC_R(600.0),
               .pressure_lag_s = WC_R(0.02),
               .lock_slip_rpm = WC_R(1.0),
               .max_pressure_kPa = WC_R(3000.0),
               .max_speed_rpm = WC_R(10000.0)},
    .friction = {.model = WC_MU_STRIBECK,
                 .mu0 = WC_R(0.12),
                 .k_per_C = WC_R(0.0005),
                 .t_ref_C = WC_R(80.0),
                 .mu_min = WC_R(0.05),
                 .mu_static = WC_R(0.11),
                 .mu_kinetic = WC_R(0.13),
                 .v_stribeck_m_s = WC_R(0.5),
                 .delta = WC_R(1.0),
                 .viscous_s_per_m = WC_R(0.0005),
                 .hersey_mixed = WC_R(1.0e-7),
                 .hersey_hydro = WC_R(1.0e-5),
                 .table = NULL},
    .thermal = {.mass_kg = WC_R(0.6),
                .cp_J_kgK = WC_R(480.0),
                .h_W_m2K = WC_R(400.0),
                .cool_area_m2 = WC_R(0.0787),
                .rings = (WC_MAX_RINGS >= 8) ? 8 : 0,
                .conductivity_W_mK = WC_R(45.0),
                .thickness_m = WC_R(0.008),
                .warn_C = WC_R(150.0),
                .crit_C = WC_R(200.0)},
    .oil = {.temp_C = WC_R(80.0),
            .drag_gap_m = WC_R(0.0001),
            .walther_a = WC_R(8.472),
            .walther_b = WC_R(3.326),
            .density_kg_m3 = WC_R(850.0)},
    .wear = {.coeff_m3_J = WC_R(5.0e-15), .allowance_m = WC_R(0.0002)},
};

void wc_params_default(wc_params_t *p) {
    if (p != NULL) {
        *p = wc__defaults;
    }
}

void wc_params_paper_example(wc_params_t *p) {
    if (p == NULL) {
        return;
    }
    wc_params_default(p);
    p->clutch.faces = 6;
    p->clutch.r_inner_m = WC_R(0.06);
    p->clutch.r_outer_m = WC_R(0.09);
    p->clutch.pressure_law = WC_LAW_UNIFORM_WEAR;
    p->clutch.piston_area_m2 = WC_R(0.01);
    p->clutch.spring_force_N = WC_R(0.0);
    p->clutch.pressure_lag_s = WC_R(0.0);
    p->friction.model = WC_MU_CONSTANT;
    p->friction.mu0 = WC_R(0.08);
    p->friction.k_per_C = WC_R(0.0);
    p->friction.mu_min = WC_R(0.0);
    p->friction.mu_static = WC_R(0.08);
    p->friction.mu_kinetic = WC_R(0.08);
    p->thermal.mass_kg = WC_R(2.0);
    p->thermal.cp_J_kgK = WC_R(460.0);
    p->thermal.h_W_m2K = WC_R(200.0);
    p->thermal.cool_area_m2 = WC_R(0.05);
    p->thermal.rings = 0;
    p->oil.drag_gap_m = WC_R(0.0);
}

void wc_rig_params_default(wc_rig_params_t *r) {
    if (r == NULL) {
        return;
    }
    r->type = WC_RIG_INERTIA_STOP;
    r->j_in_kgm2 = WC_R(0.2);
    r->j_out_kgm2 = WC_R(0.1);
    r->speed_in_rpm = WC_R(3000.0);
    r->speed_out_rpm = WC_R(0.0);
}

// x finite and lo <= x <= hi.
static bool wc__in(wc_real_t x, wc_real_t lo, wc_real_t hi) { return wc__fin(x) && x >= lo && x <= hi; }

#define WC_CHECK(cond, field)                                                                      \
    do {                                                                                           \
        if (!(cond)) {                                                                             \
            *bad = (field);                                                                        \
            return WC_ERR_PARAM;                                                                   \
        }                                                                                          \
    } while (0)

static wc_status_t wc__validate_table(const wc_friction_params_t *f, wc_field_t *bad) {
    const wc_mu_table_t *t = f->table;
    WC_CHECK(t != NULL && t->v_m_s != NULL && t->temp_C != NULL && t->mu != NULL, WC_FIELD_FRICTION_TABLE);
    WC_CHECK(t->n_v >= 2u && t->n_v <= (uint16_t)WC_TABLE_MAX_DIM, WC_FIELD_FRICTION_TABLE);
    WC_CHECK(t->n_temp >= 2u && t->n_temp <= (uint16_t)WC_TABLE_MAX_DIM, WC_FIELD_FRICTION_TABLE);
    for (int i = 0; i < WC_TABLE_MAX_DIM; i++) {
        if (i >= (int)t->n_v) {
            break;
        }
        WC_CHECK(wc__in(t->v_m_s[i], WC_R(0.0), WC_R(1.0e3)), WC_FIELD_FRICTION_TABLE);
        WC_CHECK(i == 0 || t->v_m_s[i] > t->v_m_s[i - 1], WC_FIELD_FRICTION_TABLE);
    }
    for (int i = 0; i < WC_TABLE_MAX_DIM; i++) {
        if (i >= (int)t->n_temp) {
            break;
        }
        WC_CHECK(wc__in(t->temp_C[i], WC_R(-100.0), WC_R(1000.0)), WC_FIELD_FRICTION_TABLE);
        WC_CHECK(i == 0 || t->temp_C[i] > t->temp_C[i - 1], WC_FIELD_FRICTION_TABLE);
    }
    for (int i = 0; i < WC_TABLE_MAX_DIM * WC_TABLE_MAX_DIM; i++) {
        if (i >= (int)t->n_v * (int)t->n_temp) {
            break;
        }
        WC_CHECK(wc__in(t->mu[i], WC_R(0.0), WC_R(1.0)), WC_FIELD_FRICTION_TABLE);
        WC_CHECK(t->mu[i] >= f->mu_min, WC_FIELD_FRICTION_MU_MIN);
    }
    return WC_OK;
}

// Range checks as data: one row per real field, [lo, hi] inclusive, finite. cond selects the rows
// that apply to the chosen friction model / ring count. (A table, not code: it keeps the flash small.)
enum { WC_C_ALL, WC_C_NOT_CONST, WC_C_MU0, WC_C_STRIBECK, WC_C_RINGS2 };
typedef struct {
    uint16_t off;
    uint8_t field;
    uint8_t cond;
    wc_real_t lo, hi;
} wc__range_t;
#define WC_RANGE(member, fld, cond, lo, hi) {(uint16_t)offsetof(wc_params_t, member), (uint8_t)(fld), (cond), WC_R(lo), WC_R(hi)}
static const wc__range_t wc__ranges[] = {
    WC_RANGE(clutch.r_inner_m, WC_FIELD_CLUTCH_R_INNER_M, WC_C_ALL, 1.0e-4, 1.0),
    WC_RANGE(clutch.r_outer_m, WC_FIELD_CLUTCH_R_OUTER_M, WC_C_ALL, 1.0e-4, 1.0),
    WC_RANGE(clutch.piston_area_m2, WC_FIELD_CLUTCH_PISTON_AREA_M2, WC_C_ALL, 1.0e-6, 1.0),
    WC_RANGE(clutch.spring_force_N, WC_FIELD_CLUTCH_SPRING_FORCE_N, WC_C_ALL, 0.0, 1.0e6),
    WC_RANGE(clutch.pressure_lag_s, WC_FIELD_CLUTCH_PRESSURE_LAG_S, WC_C_ALL, 0.0, 10.0),
    WC_RANGE(clutch.lock_slip_rpm, WC_FIELD_CLUTCH_LOCK_SLIP_RPM, WC_C_ALL, 0.0, 1000.0),
    WC_RANGE(clutch.max_pressure_kPa, WC_FIELD_CLUTCH_MAX_PRESSURE_KPA, WC_C_ALL, 1.0, 1.0e5),
    WC_RANGE(clutch.max_speed_rpm, WC_FIELD_CLUTCH_MAX_SPEED_RPM, WC_C_ALL, 1.0, 1.0e5),
    WC_RANGE(friction.mu0, WC_FIELD_FRICTION_MU0, WC_C_MU0, 1.0e-6, 1.0),
    WC_RANGE(friction.k_per_C, WC_FIELD_FRICTION_K_PER_C, WC_C_NOT_CONST, -0.05, 0.05),
    WC_RANGE(friction.t_ref_C, WC_FIELD_FRICTION_T_REF_C, WC_C_NOT_CONST, -100.0, 500.0),
    WC_RANGE(friction.mu_min, WC_FIELD_FRICTION_MU_MIN, WC_C_ALL, 0.0, 1.0),
    WC_RANGE(friction.mu_static, WC_FIELD_FRICTION_MU_STATIC, WC_C_STRIBECK, 1.0e-6, 1.0),
    WC_RANGE(friction.mu_kinetic, WC_FIELD_FRICTION_MU_KINETIC, WC_C_STRIBECK, 1.0e-6, 1.0),
    WC_RANGE(friction.v_stribeck_m_s, WC_FIELD_FRICTION_V_STRIBECK_M_S, WC_C_STRIBECK, 1.0e-6, 1.0e3),
    WC_RANGE(friction.delta, WC_FIELD_FRICTION_DELTA, WC_C_STRIBECK, 0.01, 10.0),
    WC_RANGE(friction.viscous_s_per_m, WC_FIELD_FRICTION_VISCOUS_S_PER_M, WC_C_STRIBECK, -0.1, 0.1),
    WC_RANGE(friction.hersey_mixed, WC_FIELD_FRICTION_HERSEY_MIXED, WC_C_ALL, 1.0e-15, 1.0),
    WC_RANGE(friction.hersey_hydro, WC_FIELD_FRICTION_HERSEY_HYDRO, WC_C_ALL, 1.0e-15, 1.0),
    WC_RANGE(thermal.mass_kg, WC_FIELD_THERMAL_MASS_KG, WC_C_ALL, 1.0e-4, 1.0e4),
    WC_RANGE(thermal.cp_J_kgK, WC_FIELD_THERMAL_CP_J_KGK, WC_C_ALL, 1.0, 1.0e5),
    WC_RANGE(thermal.h_W_m2K, WC_FIELD_THERMAL_H_W_M2K, WC_C_ALL, 0.0, 1.0e6),
    WC_RANGE(thermal.cool_area_m2, WC_FIELD_THERMAL_COOL_AREA_M2, WC_C_ALL, 0.0, 100.0),
    WC_RANGE(thermal.conductivity_W_mK, WC_FIELD_THERMAL_CONDUCTIVITY_W_MK, WC_C_RINGS2, 1.0e-3, 1.0e4),
    WC_RANGE(thermal.thickness_m, WC_FIELD_THERMAL_THICKNESS_M, WC_C_RINGS2, 1.0e-6, 1.0),
    WC_RANGE(thermal.warn_C, WC_FIELD_THERMAL_WARN_C, WC_C_ALL, -100.0, 2000.0),
    WC_RANGE(thermal.crit_C, WC_FIELD_THERMAL_CRIT_C, WC_C_ALL, -100.0, 2000.0),
    WC_RANGE(oil.temp_C, WC_FIELD_OIL_TEMP_C, WC_C_ALL, -40.0, 200.0),
    WC_RANGE(oil.drag_gap_m, WC_FIELD_OIL_DRAG_GAP_M, WC_C_ALL, 0.0, 0.01),
    WC_RANGE(oil.walther_a, WC_FIELD_OIL_WALTHER_A, WC_C_ALL, 0.1, 20.0),
    WC_RANGE(oil.walther_b, WC_FIELD_OIL_WALTHER_B, WC_C_ALL, 0.1, 10.0),
    WC_RANGE(oil.density_kg_m3, WC_FIELD_OIL_DENSITY_KG_M3, WC_C_ALL, 100.0, 5000.0),
    WC_RANGE(wear.coeff_m3_J, WC_FIELD_WEAR_COEFF_M3_J, WC_C_ALL, 0.0, 1.0e-6),
    WC_RANGE(wear.allowance_m, WC_FIELD_WEAR_ALLOWANCE_M, WC_C_ALL, 1.0e-6, 0.1),
};
#define WC_N_RANGES ((int)(sizeof wc__ranges / sizeof wc__ranges[0]))

static wc_status_t wc__validate(const wc_params_t *p, wc_field_t *bad) {
    const wc_clutch_params_t *c = &p->clutch;
    const wc_friction_params_t *f = &p->friction;
    const wc_thermal_params_t *t = &p->thermal;
    // Integer and enum fields first: the conditions of the range table depend on them.
    WC_CHECK(c->faces >= 1 && c->faces <= 64, WC_FIELD_CLUTCH_FACES);
    WC_CHECK(c->pressure_law == WC_LAW_UNIFORM_WEAR || c->pressure_law == WC_LAW_UNIFORM_PRESSURE,
             WC_FIELD_CLUTCH_PRESSURE_LAW);
    WC_CHECK(f->model == WC_MU_CONSTANT || f->model == WC_MU_LINEAR_TEMP || f->model == WC_MU_STRIBECK ||
                 f->model == WC_MU_TABLE,
             WC_FIELD_FRICTION_MODEL);
    WC_CHECK(t->rings >= 0 && t->rings <= WC_MAX_RINGS, WC_FIELD_THERMAL_RINGS);
    const bool on[5] = {true, f->model != WC_MU_CONSTANT, f->model == WC_MU_CONSTANT || f->model == WC_MU_LINEAR_TEMP,
                        f->model == WC_MU_STRIBECK, t->rings >= 2};
    for (int i = 0; i < WC_N_RANGES; i++) {
        const wc__range_t *r = &wc__ranges[i];
        wc_real_t x;
        memcpy(&x, (const unsigned char *)p + r->off, sizeof x);
        WC_CHECK(!on[r->cond] || wc__in(x, r->lo, r->hi), (wc_field_t)r->field);
    }
    // Relations between fields.
    WC_CHECK(c->r_outer_m > c->r_inner_m * WC_R(1.0001), WC_FIELD_CLUTCH_R_OUTER_M);
    if (on[WC_C_MU0]) {
        WC_CHECK(f->mu_min <= f->mu0, WC_FIELD_FRICTION_MU_MIN);
    } else if (f->model == WC_MU_STRIBECK) {
        WC_CHECK(f->mu_min <= f->mu_static && f->mu_min <= f->mu_kinetic, WC_FIELD_FRICTION_MU_MIN);
    } else {
        const wc_status_t st = wc__validate_table(f, bad);
        if (st != WC_OK) {
            return st;
        }
    }
    WC_CHECK(f->hersey_hydro > f->hersey_mixed, WC_FIELD_FRICTION_HERSEY_HYDRO);
    WC_CHECK(t->crit_C > t->warn_C, WC_FIELD_THERMAL_CRIT_C);
    return WC_OK;
}

wc_status_t wc_params_validate(const wc_params_t *p, wc_field_t *bad_field) {
    wc_field_t dummy = WC_FIELD_NONE;
    wc_field_t *bad = (bad_field != NULL) ? bad_field : &dummy;
    *bad = WC_FIELD_NONE;
    if (p == NULL) {
        return WC_ERR_NULL;
    }
    return wc__validate(p, bad);
}

wc_status_t wc_rig_params_validate(const wc_rig_params_t *r, const wc_params_t *p, wc_field_t *bad_field) {
    wc_field_t dummy = WC_FIELD_NONE;
    wc_field_t *bad = (bad_field != NULL) ? bad_field : &dummy;
    *bad = WC_FIELD_NONE;
    if (r == NULL || p == NULL) {
        return WC_ERR_NULL;
    }
    const wc_real_t vmax = p->clutch.max_speed_rpm;
    WC_CHECK(wc__fin(vmax) && vmax > WC_R(0.0), WC_FIELD_CLUTCH_MAX_SPEED_RPM);
    WC_CHECK(r->type == WC_RIG_INERTIA_STOP || r->type == WC_RIG_TWO_INERTIA || r->type == WC_RIG_SPEED_CONTROLLED,
             WC_FIELD_RIG_TYPE);
    if (r->type != WC_RIG_SPEED_CONTROLLED) {
        WC_CHECK(wc__in(r->j_in_kgm2, WC_R(1.0e-6), WC_R(1.0e4)), WC_FIELD_RIG_J_IN_KGM2);
    }
    if (r->type == WC_RIG_TWO_INERTIA) {
        WC_CHECK(wc__in(r->j_out_kgm2, WC_R(1.0e-6), WC_R(1.0e4)), WC_FIELD_RIG_J_OUT_KGM2);
    }
    WC_CHECK(wc__in(r->speed_in_rpm, -vmax, vmax), WC_FIELD_RIG_SPEED_IN_RPM);
    WC_CHECK(wc__in(r->speed_out_rpm, -vmax, vmax), WC_FIELD_RIG_SPEED_OUT_RPM);
    return WC_OK;
}
