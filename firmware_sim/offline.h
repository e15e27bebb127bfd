/* Offline mode: the same rig + clutch model as on the bus, driven by a CSV profile, as fast
 * as possible and deterministically (same input -> same bytes).
 *
 * Profile: a header row with t_s and pressure_kPa plus any of speed_in_rpm, speed_out_rpm,
 * drive_torque_Nm, load_torque_Nm, oil_temp_C (any order); then one row per change, t_s
 * strictly increasing from >= 0; every value is held until the next row. A speed column
 * imposes that side's speed (as SPEED_CONTROL would); without one the side follows the [rig]
 * type. Blank lines and lines starting with # are skipped. Values must be within the DBC
 * ranges of the matching command signals.
 * The run ends at the last t_s, or at duration_s when given (> 0; the last row is held).
 * Trace: a header row, then the state at t = 0 and after every every-th step (and after the
 * last), written to a temporary file beside out and renamed at the end. */
#ifndef WETCLUTCH_ECU_OFFLINE_H
#define WETCLUTCH_ECU_OFFLINE_H

#include <stdint.h>
#include <stdio.h>

#include "config.h"

typedef struct {
    const char *profile_path;
    const char *out_path;
    double duration_s;     /* <= 0: run to the last t_s */
    uint32_t every;        /* >= 1 */
} ecu_offline_opts_t;

typedef struct {
    uint64_t steps;
    uint64_t rows;
    uint32_t model_faults;
    double wall_s;
} ecu_offline_result_t;

enum {
    ECU_OFFLINE_OK = 0,
    ECU_OFFLINE_INPUT = 3,   /* profile problem (reported with file and line) */
    ECU_OFFLINE_IO = 5       /* cannot write the trace */
};

/// Runs the profile; problems go to err as "FILE:LINE: problem". Returns an ECU_OFFLINE_* code.
int ecu_offline_run(const ecu_config_t *cfg, const ecu_offline_opts_t *opts, ecu_offline_result_t *res,
                    FILE *err);

#endif
