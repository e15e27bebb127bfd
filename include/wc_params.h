/// wetclutch -- parameter sets, defaults and validation.
///
/// The sub-structs are named after the sections of the ECU's INI file and their fields are named
/// exactly like the INI keys ([clutch] faces -> p.clutch.faces). All structs are plain data: they can be
/// `const` and live in ROM. A parameter set is validated once, by wc_params_validate() (wc_clutch_init()
/// calls it); the step functions then trust it, so do not modify a parameter set while a state built on
/// it is in use (the state keeps a pointer to it).
#ifndef WC_PARAMS_H
#define WC_PARAMS_H

#include "wc_config.h"

#ifdef __cplusplus
extern "C" {
#endif

/// Pressure distribution over the face, used for the mean radius and the radial integral.
typedef enum {
    WC_LAW_UNIFORM_WEAR = 0,    ///< p(r)*r = const (worn clutch, the paper's choice): Rm = (Ro+Ri)/2
    WC_LAW_UNIFORM_PRESSURE = 1 ///< p(r) = const (new clutch): Rm = 2/3 (Ro^3-Ri^3)/(Ro^2-Ri^2)
} wc_pressure_law_t;

/// Friction-coefficient model (INI [friction] model = constant|linear_temp|stribeck|table).
typedef enum {
    WC_MU_CONSTANT = 0,    ///< mu = mu0 (no speed or temperature dependence)
    WC_MU_LINEAR_TEMP = 1, ///< mu = max(mu_min, mu0 * (1 - k_per_C*(T - t_ref_C)))      (the paper's)
    WC_MU_STRIBECK = 2,    ///< mu = max(mu_min, mu_v(v) * (1 - k_per_C*(T - t_ref_C))),
                           ///< mu_v = mu_kinetic + (mu_static-mu_kinetic)*exp(-(|v|/v_stribeck_m_s)^delta)
                           ///<        + viscous_s_per_m*|v|
    WC_MU_TABLE = 3        ///< mu = max(mu_min, table(|v|, T) * (1 - k_per_C*(T - t_ref_C))), bilinear,
                           ///< clamped at the table ends (set k_per_C = 0 if the table covers temperature)
} wc_friction_model_t;

/// Test-rig type of the engagement-dynamics module (INI [rig] type).
typedef enum {
    WC_RIG_INERTIA_STOP = 0,    ///< SAE No. 2 style: free input inertia, output held (imposed speed)
    WC_RIG_TWO_INERTIA = 1,     ///< input inertia + drive torque, output inertia + load torque
    WC_RIG_SPEED_CONTROLLED = 2 ///< both speeds are inputs every step (TCU estimator with measured speeds)
} wc_rig_type_t;

/// A 2-D friction table mu[v][T] in const memory. Breakpoints strictly ascending; 2..WC_TABLE_MAX_DIM
/// per axis; mu is row-major: mu[i_v * n_temp + i_temp].
typedef struct {
    const wc_real_t *v_m_s;  ///< sliding-speed breakpoints, m/s, >= 0, ascending (|v| is looked up)
    const wc_real_t *temp_C; ///< temperature breakpoints, degC, ascending
    const wc_real_t *mu;     ///< n_v * n_temp values, each in [mu_min, 1]
    uint16_t n_v;
    uint16_t n_temp;
} wc_mu_table_t;

/// [clutch] geometry and actuation.
typedef struct {
    int faces;                     ///< number of friction faces (surfaces) n, 1..64
    wc_real_t r_inner_m;           ///< inner radius Ri, m, > 0
    wc_real_t r_outer_m;           ///< outer radius Ro, m, > Ri, <= 1
    wc_pressure_law_t pressure_law;
    wc_real_t piston_area_m2;      ///< piston area, m^2, > 0
    wc_real_t spring_force_N;      ///< return-spring force, N, >= 0 (kiss point = spring_force_N/piston_area_m2)
    wc_real_t pressure_lag_s;      ///< first-order actuator time constant, s, >= 0 (0 = no lag)
    wc_real_t lock_slip_rpm;       ///< |slip| at or below this counts as zero slip where speeds are
                                   ///< measured/imposed (clutch-only step, speed_controlled), rpm, >= 0
    wc_real_t max_pressure_kPa;    ///< valid pressure input range [0, max]; larger inputs are clamped, > 0
    wc_real_t max_speed_rpm;       ///< valid |speed| input range; larger inputs are clamped, > 0
} wc_clutch_params_t;

/// [friction] friction-coefficient law and lubrication-regime thresholds.
typedef struct {
    wc_friction_model_t model;
    wc_real_t mu0;              ///< constant / linear_temp coefficient, (0, 1]
    wc_real_t k_per_C;          ///< temperature coefficient, 1/degC, |k| <= 0.05 (applies to all but constant)
    wc_real_t t_ref_C;          ///< reference temperature of the temperature factor, degC
    wc_real_t mu_min;           ///< lower clamp of mu, [0, every mu value of the chosen model]
    wc_real_t mu_static;        ///< Stribeck mu at v = 0, (0, 1]; may be < mu_kinetic (rising curve)
    wc_real_t mu_kinetic;       ///< Stribeck mu at large v (before the viscous term), (0, 1]
    wc_real_t v_stribeck_m_s;   ///< Stribeck speed, m/s, > 0
    wc_real_t delta;            ///< Stribeck exponent, (0, 10]; 1 and 2 avoid a pow() per evaluation
    wc_real_t viscous_s_per_m;  ///< viscous slope b of mu_v, s/m, |b| <= 0.1
    wc_real_t hersey_mixed;     ///< Hersey number where boundary becomes mixed lubrication, > 0
    wc_real_t hersey_hydro;     ///< Hersey number where mixed becomes hydrodynamic, > hersey_mixed
    const wc_mu_table_t *table; ///< required for model = table, else ignored (may be NULL)
} wc_friction_params_t;

/// [thermal] heat capacity, cooling and the radial model.
typedef struct {
    wc_real_t mass_kg;            ///< thermal mass of the pack (plates heated by friction), kg, > 0
    wc_real_t cp_J_kgK;           ///< specific heat, J/(kg K), > 0
    wc_real_t h_W_m2K;            ///< convective coefficient to the oil, W/(m^2 K), >= 0 (0 = adiabatic)
    wc_real_t cool_area_m2;       ///< wetted cooling area, m^2, >= 0
    int rings;                    ///< 0 = lumped model (torque n*mu*W*Rm, one temperature);
                                  ///< 1..WC_MAX_RINGS = radial model (torque by the radial integral)
    wc_real_t conductivity_W_mK;  ///< radial conductivity, W/(m K), > 0 when rings >= 2
    wc_real_t thickness_m;        ///< summed thickness of the radially conducting plates, m, > 0 when rings >= 2
    wc_real_t warn_C;             ///< warning threshold on the hottest temperature, degC
    wc_real_t crit_C;             ///< critical threshold, degC, > warn_C
} wc_thermal_params_t;

/// [oil] fluid properties. Viscosity by Walther: log10(log10(nu_cSt + 0.7)) = walther_a - walther_b*log10(T_K).
typedef struct {
    wc_real_t temp_C;         ///< initial oil and pack temperature used by wc_clutch_init, degC, [-40, 200]
    wc_real_t drag_gap_m;     ///< film gap h per face for open-clutch drag, m, >= 0 (0 = drag off)
    wc_real_t walther_a;      ///< Walther A, > 0
    wc_real_t walther_b;      ///< Walther B, > 0
    wc_real_t density_kg_m3;  ///< oil density, kg/m^3, > 0 (eta = nu * density)
} wc_oil_params_t;

/// [wear] Archard-type energy wear.
typedef struct {
    wc_real_t coeff_m3_J;     ///< wear volume per unit friction energy dissipated on one face, m^3/J, >= 0
    wc_real_t allowance_m;    ///< lining wear allowance (depth), m, > 0
} wc_wear_params_t;

/// Complete clutch-model parameter set.
typedef struct {
    wc_clutch_params_t clutch;
    wc_friction_params_t friction;
    wc_thermal_params_t thermal;
    wc_oil_params_t oil;
    wc_wear_params_t wear;
} wc_params_t;

/// [rig] parameters of the engagement-dynamics module (wc_engage_*).
typedef struct {
    wc_rig_type_t type;
    wc_real_t j_in_kgm2;      ///< input inertia, kg m^2, > 0 (inertia_stop, two_inertia)
    wc_real_t j_out_kgm2;     ///< output inertia, kg m^2, > 0 (two_inertia)
    wc_real_t speed_in_rpm;   ///< initial input speed, rpm, |.| <= clutch.max_speed_rpm
    wc_real_t speed_out_rpm;  ///< initial output speed, rpm (inertia_stop holds the output at it)
} wc_rig_params_t;

/// Identifies a parameter field (for error messages). wc_field_name() gives "section.key".
typedef enum {
    WC_FIELD_NONE = 0,
    WC_FIELD_CLUTCH_FACES,
    WC_FIELD_CLUTCH_R_INNER_M,
    WC_FIELD_CLUTCH_R_OUTER_M,
    WC_FIELD_CLUTCH_PRESSURE_LAW,
    WC_FIELD_CLUTCH_PISTON_AREA_M2,
    WC_FIELD_CLUTCH_SPRING_FORCE_N,
    WC_FIELD_CLUTCH_PRESSURE_LAG_S,
    WC_FIELD_CLUTCH_LOCK_SLIP_RPM,
    WC_FIELD_CLUTCH_MAX_PRESSURE_KPA,
    WC_FIELD_CLUTCH_MAX_SPEED_RPM,
    WC_FIELD_FRICTION_MODEL,
    WC_FIELD_FRICTION_MU0,
    WC_FIELD_FRICTION_K_PER_C,
    WC_FIELD_FRICTION_T_REF_C,
    WC_FIELD_FRICTION_MU_MIN,
    WC_FIELD_FRICTION_MU_STATIC,
    WC_FIELD_FRICTION_MU_KINETIC,
    WC_FIELD_FRICTION_V_STRIBECK_M_S,
    WC_FIELD_FRICTION_DELTA,
    WC_FIELD_FRICTION_VISCOUS_S_PER_M,
    WC_FIELD_FRICTION_HERSEY_MIXED,
    WC_FIELD_FRICTION_HERSEY_HYDRO,
    WC_FIELD_FRICTION_TABLE,
    WC_FIELD_THERMAL_MASS_KG,
    WC_FIELD_THERMAL_CP_J_KGK,
    WC_FIELD_THERMAL_H_W_M2K,
    WC_FIELD_THERMAL_COOL_AREA_M2,
    WC_FIELD_THERMAL_RINGS,
    WC_FIELD_THERMAL_CONDUCTIVITY_W_MK,
    WC_FIELD_THERMAL_THICKNESS_M,
    WC_FIELD_THERMAL_WARN_C,
    WC_FIELD_THERMAL_CRIT_C,
    WC_FIELD_OIL_TEMP_C,
    WC_FIELD_OIL_DRAG_GAP_M,
    WC_FIELD_OIL_WALTHER_A,
    WC_FIELD_OIL_WALTHER_B,
    WC_FIELD_OIL_DENSITY_KG_M3,
    WC_FIELD_WEAR_COEFF_M3_J,
    WC_FIELD_WEAR_ALLOWANCE_M,
    WC_FIELD_SIM_DT_S,
    WC_FIELD_RIG_TYPE,
    WC_FIELD_RIG_J_IN_KGM2,
    WC_FIELD_RIG_J_OUT_KGM2,
    WC_FIELD_RIG_SPEED_IN_RPM,
    WC_FIELD_RIG_SPEED_OUT_RPM,
    WC_FIELD_COUNT_ ///< number of enumerators (not a field)
} wc_field_t;

/// "section.key" of a field, e.g. "clutch.r_inner_m"; "none" for WC_FIELD_NONE, "unknown" if out of
/// range. Static string, never NULL. Cost: O(WC_FIELD_COUNT_) (meant for error messages).
const char *wc_field_name(wc_field_t field);

/// Short English text for a status code ("ok", "invalid parameter", ...). Static string, never NULL.
const char *wc_status_str(wc_status_t status);

/// Fills *p with realistic defaults: a paper-based lining on steel in ATF (Dexron-VI-like), 8 faces at
/// Ri/Ro 64/85 mm, uniform wear, piston 0.006 m^2 with a 600 N spring (kiss point 100 kPa), 20 ms lag,
/// Stribeck friction with a rising mu-v curve (mu_static 0.11 < mu_kinetic 0.13, v_s 0.5 m/s, delta 1,
/// b 0.0005 s/m, k 0.0005 /C at t_ref 80 C, mu_min 0.05), 0.6 kg of steel (cp 480), h 400 W/(m^2 K) on
/// 0.0787 m^2, 8 radial rings (k 45 W/(m K), 8 mm conducting steel), warn 150 C, crit 200 C, oil at 80 C,
/// drag on with a 0.1 mm gap, Walther A 8.472 B 3.326, 850 kg/m^3, wear 5e-15 m^3/J with 0.2 mm allowance.
/// firmware_sim/config/default.ini mirrors these values. (rings is 0 when WC_MAX_RINGS < 8.)
/// NULL is ignored. Cost: O(1).
void wc_params_default(wc_params_t *p);

/// Fills *p with the seed paper's worked example: n = 6, Ri 0.06 m, Ro 0.09 m, uniform wear, constant
/// mu 0.08, lumped thermal model (rings = 0), no drag, no lag, piston 0.01 m^2 and no spring, so that
/// 400 kPa gives the example's 4000 N; thermal values (2 kg, cp 460, h 200 on 0.05 m^2) are not in the
/// paper and only make the thermal part runnable. NULL is ignored. Cost: O(1).
void wc_params_paper_example(wc_params_t *p);

/// Fills *r with the default rig: inertia_stop, j_in 0.2 kg m^2, j_out 0.1 kg m^2, input at 3000 rpm,
/// output at 0 rpm. NULL is ignored.
void wc_rig_params_default(wc_rig_params_t *r);

/// Checks every field of *p (ranges above, finiteness, Ri < Ro, mu_min <= every mu value of the chosen
/// model, table shape/order/values, rings within 0..WC_MAX_RINGS, crit > warn, ...). Returns WC_OK,
/// WC_ERR_NULL (p NULL) or WC_ERR_PARAM; *bad_field (may be NULL) receives the first offending field
/// (WC_FIELD_NONE when valid). Cost: O(1), plus O(table size) for the table model.
wc_status_t wc_params_validate(const wc_params_t *p, wc_field_t *bad_field);

/// Checks a rig parameter set against a (valid) clutch parameter set (speeds within max_speed_rpm).
/// Same return convention as wc_params_validate().
wc_status_t wc_rig_params_validate(const wc_rig_params_t *r, const wc_params_t *p, wc_field_t *bad_field);

#ifdef __cplusplus
}
#endif

#endif // WC_PARAMS_H
