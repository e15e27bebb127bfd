/* The ECU's INI configuration (parsed with inih; the Python side reads the same files with
 * configparser, so only full-line comments, no inline comments, no continuation lines).
 *
 * Sections and keys mirror wc_params_t / wc_rig_params_t field by field ([clutch] faces ->
 * p.clutch.faces); [sim] dt_s and [rig] spinup_rpm_s belong to the ECU. Every key of issue 3 is
 * required; the others are optional and default to the library's wc_params_default() /
 * wc_rig_params_default(). Each error is one line "FILE:LINE: [section] key: problem"
 * (unknown section/key, duplicate key, bad number, out-of-range value, invalid enum, missing
 * required key, a value the library's validator rejects, syntax error). */
#ifndef WETCLUTCH_ECU_CONFIG_H
#define WETCLUTCH_ECU_CONFIG_H

#include <stdio.h>

#include "wc_clutch.h"
#include "wc_params.h"

#define ECU_CONFIG_MAX_KEYS 64
#define ECU_CONFIG_PATH_MAX 512

typedef struct {
    wc_params_t p;
    wc_rig_params_t rig;
    wc_real_t dt_s;          /* [sim] model and loop step, s */
    wc_real_t spinup_rpm_s;  /* [rig] SPIN_UP ramp rate of the rig motor, rpm/s */
    wc_mu_table_t table;     /* [friction] table_* keys, used by model = table */
    wc_real_t table_v_m_s[WC_TABLE_MAX_DIM];
    wc_real_t table_temp_C[WC_TABLE_MAX_DIM];
    wc_real_t table_mu[WC_TABLE_MAX_DIM * WC_TABLE_MAX_DIM];
    unsigned table_mu_n;
    char path[ECU_CONFIG_PATH_MAX];
    int key_line[ECU_CONFIG_MAX_KEYS];   /* line that set each key, 0 = default */
} ecu_config_t;

/// The built-in defaults (what default.ini spells out): library defaults, dt 1 ms, 3000 rpm/s.
void ecu_config_defaults(ecu_config_t *c);

/// Loads path over the defaults and validates the result with the library. Every problem is
/// written as one line to err (if not NULL). Returns the number of problems (0 = usable).
int ecu_config_load(ecu_config_t *c, const char *path, FILE *err);

/// Re-validates after a change (e.g. --step-us overriding dt_s); same reporting as load.
int ecu_config_validate(ecu_config_t *c, FILE *err);

#endif
