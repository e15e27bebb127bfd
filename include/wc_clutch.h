/// wetclutch -- the clutch model: fixed-step state, the clutch-only step (firmware use), and the
/// paper's iterative steady-state solver.
///
/// Usage (firmware, e.g. every 10 ms):
///     static const wc_params_t P = { ... };          // or wc_params_default() at start-up
///     wc_clutch_t c;  wc_field_t bad;
///     if (wc_clutch_init(&c, &P, 0.01f, &bad) != WC_OK) { report(wc_field_name(bad)); }
///     wc_clutch_in_t in = { .pressure_kPa = p, .speed_in_rpm = n1, .speed_out_rpm = n2, .oil_temp_C = t };
///     wc_out_t out;  (void)wc_clutch_step(&c, &in, &out);   // out.torque_Nm, out.temp_max_C, ...
///
/// Sign convention: slip = speed_in - speed_out; torque_Nm is the torque the clutch applies to the
/// output (and minus it to the input), positive when the input is faster.
/// Heat: all friction and drag heat goes into the pack's thermal model. Energies are non-negative.
/// Engagement: an engagement starts in the step where the axial force rises from 0 to > 0 (the applied,
/// lagged pressure crosses the kiss point); energy_engagement_J is reset to 0 there and accumulates the
/// heat of every following step while the force stays > 0; it keeps its value after the release until
/// the next engagement starts. `engagements` counts the starts.
#ifndef WC_CLUTCH_H
#define WC_CLUTCH_H

#include "wc_config.h"
#include "wc_params.h"

#ifdef __cplusplus
extern "C" {
#endif

/// Clutch-model state. Caller-owned, transparent, do not modify (read-only fields are documented).
/// It is plain data: copying it (memcpy or assignment) copies the whole model state, and a copy
/// continues bit-identically. sizeof with float: 80 B + 8 B*WC_MAX_RINGS on a 32-bit target
/// (WC_MAX_RINGS=1: 88 B, 16: 208 B; Cortex-M4F); on x86-64 88 B + 8 B*WC_MAX_RINGS (96 B / 216 B).
typedef struct {
    const wc_params_t *params;        ///< the validated parameter set (must outlive the state)
    wc_real_t dt_s;                   ///< fixed step period, s
    wc_real_t temp_C[WC_MAX_RINGS];   ///< ring temperatures, inner to outer, degC (lumped: temp_C[0])
    wc_real_t pressure_kPa;           ///< applied (lagged) pressure, kPa
    wc_real_t energy_total_J;         ///< heat generated since init (friction + drag), J
    wc_real_t energy_engagement_J;    ///< heat of the current/last engagement, J
    wc_real_t wear_energy_J_m2;       ///< friction energy per unit area of one face since init, J/m^2
    wc_real_t eta_Pa_s;               ///< cached oil viscosity at eta_temp_C
    wc_real_t eta_temp_C;             ///< oil temperature of the cached viscosity
    wc_real_t rm_m;                   ///< mean friction radius of the pressure law (derived at init)
    wc_real_t area_m2;                ///< contact area of one face (derived at init)
    wc_real_t lag_alpha;              ///< dt/(pressure_lag_s + dt) (derived at init)
    wc_real_t drag_coef_m3;           ///< n*pi*(Ro^4-Ri^4)/(2h), 0 = drag off (derived at init)
    wc_real_t last_in[4];             ///< last valid inputs: pressure, speed in, speed out, oil temperature
    wc_real_t scratch_[WC_MAX_RINGS]; ///< per-step work area (ring torques, tridiagonal sweep); no meaning
                                      ///< between steps, kept here to bound the stack of the step functions
    uint32_t engagements;             ///< engagement starts since init
    uint32_t faults_nonfinite;        ///< steps with a NaN/Inf input (saturating)
    uint32_t faults_range;            ///< steps with a finite out-of-range input (saturating)
    uint8_t initialised;              ///< set by init; steps on an uninitialised state fail
    uint8_t engaged;                  ///< 1 while the axial force is > 0
    uint8_t state;                    ///< wc_clutch_state_t of the last step
    uint8_t reserved_;
} wc_clutch_t;

/// Inputs of one clutch-only step (all measured/commanded values of this step).
typedef struct {
    wc_real_t pressure_kPa;   ///< commanded pressure, kPa, [0, clutch.max_pressure_kPa]
    wc_real_t speed_in_rpm;   ///< input (drive-side) speed, rpm, |.| <= clutch.max_speed_rpm
    wc_real_t speed_out_rpm;  ///< output speed, rpm, |.| <= clutch.max_speed_rpm
    wc_real_t oil_temp_C;     ///< oil (sump/coolant) temperature, degC, [-40, 200]
} wc_clutch_in_t;

/// Outputs of a step (shared by wc_clutch_step and wc_engage_step). Always finite.
typedef struct {
    wc_clutch_state_t state;      ///< OPEN / SLIPPING / LOCKED
    wc_regime_t regime;           ///< lubrication regime (see wc_regime_t)
    wc_real_t pressure_kPa;       ///< applied (lagged) pressure, kPa
    wc_real_t force_N;            ///< axial force W = max(0, p*A_piston - F_spring), N
    wc_real_t contact_pressure_kPa; ///< W / A, kPa
    wc_real_t speed_in_rpm;       ///< input speed at the end of the step, rpm
    wc_real_t speed_out_rpm;      ///< output speed at the end of the step, rpm
    wc_real_t slip_rpm;           ///< speed_in - speed_out at the end of the step, rpm
    wc_real_t slip_rad_s;         ///< the same in rad/s
    wc_real_t sliding_speed_m_s;  ///< |slip| * Rm, m/s
    wc_real_t mu;                 ///< effective kinetic mu = friction torque/(n W Rm) (radial model) or the
                                  ///< lumped mu; evaluated at the slip at the start of the step
    wc_real_t mu_static;          ///< effective static mu = capacity/(n W Rm)
    wc_real_t torque_Nm;          ///< friction + drag torque on the output, signed, N m
    wc_real_t friction_torque_Nm; ///< friction part, signed, N m
    wc_real_t drag_torque_Nm;     ///< viscous drag part (open clutch only), signed, N m
    wc_real_t capacity_Nm;        ///< static torque capacity n*mu_static*W*Rm, N m
    wc_real_t heat_W;             ///< mean heat rate into the pack over the step, W
    wc_real_t energy_engagement_J;///< see the engagement definition above, J
    wc_real_t energy_total_J;     ///< total heat since init, J
    wc_real_t temp_C;             ///< bulk (mass-weighted mean) pack temperature, degC
    wc_real_t temp_max_C;         ///< hottest ring temperature (lumped: = temp_C), degC
    wc_real_t hot_radius_m;       ///< mean friction radius of the hottest ring (lumped: Rm), m
    wc_real_t oil_temp_C;         ///< oil temperature used in this step, degC
    wc_real_t eta_Pa_s;           ///< oil dynamic viscosity at oil_temp_C, Pa s
    wc_real_t hersey;             ///< Hersey number eta*|omega|/p (1e30 when p = 0)
    wc_real_t wear_energy_J_m2;   ///< accumulated friction energy per unit area of one face, J/m^2
    wc_real_t wear_depth_m;       ///< Archard wear depth = wear.coeff_m3_J * wear_energy_J_m2, m
    wc_real_t lining_remaining;   ///< max(0, 1 - wear_depth/allowance), fraction [0, 1]
    bool temp_warn;               ///< temp_max_C >= thermal.warn_C
    bool temp_crit;               ///< temp_max_C >= thermal.crit_C
    bool input_fault;             ///< an input of this step was replaced or clamped
    uint32_t engagements;         ///< copy of the state's engagement count
} wc_out_t;

/// Validates *p (see wc_params_validate; dt_s must be finite, within (0, 1] s, else bad field
/// WC_FIELD_SIM_DT_S) and initialises *s: every ring and the cached oil temperature at p->oil.temp_C,
/// applied pressure 0, energies and wear 0, counters 0. Keeps the pointer p. On error *s is left
/// uninitialised (steps return WC_ERR_NOT_INIT). bad_field may be NULL. Cost: O(rings) + one viscosity.
wc_status_t wc_clutch_init(wc_clutch_t *s, const wc_params_t *p, wc_real_t dt_s, wc_field_t *bad_field);

/// Restores the state of a fresh init with the same parameters and dt (keeps nothing else).
wc_status_t wc_clutch_reset(wc_clutch_t *s);

/// One fixed step of the clutch model with measured speeds (the speeds do not evolve here). *out must
/// not overlap *s or *in.
/// 1. inputs checked: NaN/Inf -> the last valid value of that input (faults_nonfinite += 1, returns
///    WC_ERR_NONFINITE); finite but out of range -> clamped (faults_range += 1, WC_ERR_RANGE);
///    the step is still computed and *out is fully written and finite in every case;
/// 2. applied pressure follows the command with the first-order lag (backward Euler, exact for lag 0);
/// 3. force, mu (at the slip and the temperatures at the start of the step), friction torque
///    (lumped n*mu*W*Rm or the radial integral), drag (only when the force is 0), capacity;
/// 4. state: OPEN if force = 0, LOCKED if |slip| <= lock_slip_rpm (friction torque then reported 0: the
///    transmitted torque of a locked clutch is set by the drivetrain, not by the clutch), else SLIPPING;
/// 5. heat = |torque * omega|, temperatures by backward Euler (lumped: closed form; rings: one tridiagonal
///    solve), energies, wear, warn/crit flags.
/// Returns WC_OK, WC_ERR_NONFINITE, WC_ERR_RANGE, WC_ERR_NULL or WC_ERR_NOT_INIT (*out untouched for the
/// last two). The regime and mu use the slip of this step's inputs.
/// Cost: lumped O(1): at most one exp (Stribeck, skipped where (v/v_s)^delta > 24), one Walther
/// evaluation only in steps where the oil temperature changed; measured (default parameters, x86-64 gcc
/// -O2, callgrind, libm included): 372-382 instructions, ~570 when the oil temperature changes every
/// step. Radial O(rings): one mu per ring (for Stribeck with uniform wear and delta 1 or 2 the ring
/// factors use an exact recurrence: one exp per step), one tridiagonal solve; 16 rings: ~3200-3500
/// instructions. Worst-case stack on Cortex-M4F (-Os, through the call graph, libm included): 220 B
/// (156 B in the -DWC_MAX_RINGS=1 build).
wc_status_t wc_clutch_step(wc_clutch_t *s, const wc_clutch_in_t *in, wc_out_t *out);

/// Bulk (mass-weighted) temperature of the state, degC. NaN-free; 0 for NULL/uninitialised.
wc_real_t wc_clutch_temp_bulk_C(const wc_clutch_t *s);

/// Request of the steady-state continuous-slip solver (the paper's iterative method, lumped model).
typedef struct {
    wc_real_t force_N;     ///< axial force, N, >= 0
    wc_real_t slip_rpm;    ///< constant slip, rpm (sign ignored)
    wc_real_t oil_temp_C;  ///< oil temperature, degC
    wc_real_t tol_C;       ///< convergence when |T_k+1 - T_k| <= tol_C, degC, > 0
    int max_iter;          ///< iteration bound, 1..WC_STEADY_MAX_ITER
    wc_real_t relax;       ///< under-relaxation (0, 1]: T_k+1 = T_k + relax*(g(T_k) - T_k); 1 = plain
} wc_steady_in_t;

/// Result of the steady-state solver.
typedef struct {
    wc_real_t mu;          ///< friction coefficient at the final temperature
    wc_real_t torque_Nm;   ///< n*mu*W*Rm, N m
    wc_real_t heat_W;      ///< torque * omega, W
    wc_real_t temp_C;      ///< steady pack temperature T = T_oil + Q/(h*A_cool), degC
    int iterations;        ///< iterations used
    bool converged;
} wc_steady_out_t;

/// Steady state of continuous slip: assume mu (at the oil temperature) -> torque -> heat -> steady
/// temperature T_oil + Q/(h*A_cool) -> mu(T) -> repeat, until converged or max_iter. Speed-dependent
/// laws use the sliding speed at Rm. Requires h_W_m2K*cool_area_m2 > 0 (else WC_ERR_PARAM with
/// WC_FIELD_THERMAL_H_W_M2K). Returns WC_OK (converged), WC_ERR_NOT_CONVERGED (out holds the last
/// iterate), WC_ERR_PARAM (invalid p or request), WC_ERR_NONFINITE (NaN/Inf in the request), WC_ERR_NULL.
/// Cost: O(max_iter) mu evaluations.
wc_status_t wc_steady_solve(const wc_params_t *p, const wc_steady_in_t *in, wc_steady_out_t *out);

#ifdef __cplusplus
}
#endif

#endif // WC_CLUTCH_H
