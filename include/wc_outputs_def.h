/// wetclutch -- the output table: every field of wc_out_t, described once.
///
/// Each row is X(name, kind, ctype, unit, doc); kind is REAL, ENUM, BOOL or U32. wc_out_t is generated
/// from it in this order, and so are the Python view of the outputs and the A2L measurements
/// (through build/gen/wc_params.json). Every REAL output is finite after every step.
#ifndef WC_OUTPUTS_DEF_H
#define WC_OUTPUTS_DEF_H

#define WC_OUTPUTS(X)                                                                                      \
    X(state, ENUM, wc_clutch_state_t, "-", "OPEN / SLIPPING / LOCKED")                                    \
    X(regime, ENUM, wc_regime_t, "-", "lubrication regime from the Hersey number")                        \
    X(pressure_kPa, REAL, wc_real_t, "kPa", "applied (lagged) pressure")                                   \
    X(pressure_eff_kPa, REAL, wc_real_t, "kPa", "effective piston pressure: applied plus the centrifugal force's share") \
    X(stroke_fraction, REAL, wc_real_t, "-", "piston stroke from released (0) to the kiss point (1)")       \
    X(filled, BOOL, bool, "-", "the piston is at the kiss point: the pack is closed")                       \
    X(force_N, REAL, wc_real_t, "N", "axial force W = max(0, p A_piston + F_centrifugal - F_spring)")       \
    X(contact_pressure_kPa, REAL, wc_real_t, "kPa", "W / A")                                               \
    X(speed_in_rpm, REAL, wc_real_t, "rpm", "input speed at the end of the step")                          \
    X(speed_out_rpm, REAL, wc_real_t, "rpm", "output speed at the end of the step")                        \
    X(slip_rpm, REAL, wc_real_t, "rpm", "speed_in - speed_out at the end of the step")                     \
    X(slip_rad_s, REAL, wc_real_t, "rad/s", "the same in rad/s")                                           \
    X(sliding_speed_m_s, REAL, wc_real_t, "m/s", "|slip| Rm")                                              \
    X(mu, REAL, wc_real_t, "-", "effective kinetic mu = friction torque / (n W Rm), at the slip at the start of the step") \
    X(mu_static, REAL, wc_real_t, "-", "effective static mu = capacity / (n W Rm)")                        \
    X(torque_Nm, REAL, wc_real_t, "N m", "friction + drag torque on the output, signed")                   \
    X(friction_torque_Nm, REAL, wc_real_t, "N m", "friction part, signed")                                 \
    X(drag_torque_Nm, REAL, wc_real_t, "N m", "viscous drag part (open clutch only), signed")              \
    X(film_fraction, REAL, wc_real_t, "-", "share of the face the drag film covers (open clutch; 0 when closed)") \
    X(capacity_Nm, REAL, wc_real_t, "N m", "static torque capacity n mu_static W Rm")                      \
    X(heat_W, REAL, wc_real_t, "W", "mean heat rate generated over the step (friction + drag)")             \
    X(heat_to_oil_W, REAL, wc_real_t, "W", "heat leaving with the oil: convection from the plates + drag heat not taken by them") \
    X(energy_engagement_J, REAL, wc_real_t, "J", "heat of the current or last engagement")                 \
    X(energy_total_J, REAL, wc_real_t, "J", "total heat since init")                                       \
    X(temp_C, REAL, wc_real_t, "degC", "bulk (mass-weighted mean) temperature of the separator plates")    \
    X(temp_surface_C, REAL, wc_real_t, "degC", "mean friction-surface temperature (drives mu(T))")         \
    X(temp_max_C, REAL, wc_real_t, "degC", "hottest surface temperature (the hot spot; drives the flags)")  \
    X(hot_radius_m, REAL, wc_real_t, "m", "mean friction radius of the hottest ring (lumped: Rm)")         \
    X(temp_core_C, REAL, wc_real_t, "degC", "temperature of the friction plates' steel cores")             \
    X(oil_temp_C, REAL, wc_real_t, "degC", "oil (inlet) temperature used in this step")                    \
    X(oil_out_C, REAL, wc_real_t, "degC",                                                                  \
      "oil outlet temperature from the oil energy balance (bounded to the model's temperature range)")     \
    X(eta_Pa_s, REAL, wc_real_t, "Pa s", "oil dynamic viscosity at oil_temp_C")                            \
    X(hersey, REAL, wc_real_t, "-", "Hersey number eta |omega| / p (1e30 when p = 0)")                     \
    X(wear_energy_J_m2, REAL, wc_real_t, "J/m^2", "accumulated friction energy per unit area of one face") \
    X(wear_depth_m, REAL, wc_real_t, "m", "Archard wear depth = wear.coeff_m3_J * wear_energy_J_m2")       \
    X(lining_remaining, REAL, wc_real_t, "-", "max(0, 1 - wear_depth / allowance), in [0, 1]")             \
    X(temp_warn, BOOL, bool, "-", "temp_max_C >= thermal.warn_C")                                          \
    X(temp_crit, BOOL, bool, "-", "temp_max_C >= thermal.crit_C")                                          \
    X(input_fault, BOOL, bool, "-", "an input of this step was replaced or clamped")                       \
    X(engagements, U32, uint32_t, "-", "engagement starts since init")

#endif // WC_OUTPUTS_DEF_H
