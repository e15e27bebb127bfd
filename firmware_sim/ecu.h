/* The ECU core, independent of any bus and of wall-clock time: receive checks, command
 * supervision, the rig + clutch model and the cyclic frames of dbc/wetclutch.dbc.
 * The caller (the real-time loop, or a test) feeds frames and time; times are ns since start. */
#ifndef WETCLUTCH_ECU_ECU_H
#define WETCLUTCH_ECU_ECU_H

#include <stddef.h>
#include <stdint.h>

#include "bus.h"
#include "config.h"
#include "rig.h"
#include "rx.h"
#include "supervisor.h"
#include "torque.h"

/* The ECU's cyclic frames, in DBC order. */
typedef enum {
    ECU_TX_STATUS = 0,
    ECU_TX_SPEEDS,
    ECU_TX_THERMAL,
    ECU_TX_ENERGY_WEAR,
    ECU_TX_THERMAL_DETAIL,
    ECU_TX_ADAPT_STATUS,
    ECU_TX_DIAG_RX,
    ECU_TX_DIAG_RT,
    ECU_TX_DIAG_BUS,
    ECU_TX_COUNT
} ecu_tx_msg_t;

typedef struct {
    const ecu_config_t *cfg;
    ecu_rig_t rig;
    ecu_rx_t rx;
    ecu_supervisor_t sup;
    ecu_torque_t tq;             /* the TorqueCmd's inverse model and adaptation */
    wc_out_t out;                /* outputs of the last step */
    uint64_t steps;
    uint32_t model_faults;       /* steps whose model call returned an error */
    wc_real_t applied_cmd_kPa;   /* the pressure command given to the model (0 in the safe state) */
    bool torque_mode;            /* that command came from a TorqueCmd (through the inverse model) */
    uint8_t status_counter;
    uint64_t next_due_ns[ECU_TX_COUNT];
    uint64_t period_ns[ECU_TX_COUNT];
    uint32_t frames_built;
    /* Filled by the loop (diagnostics only). */
    uint32_t overruns;
    uint64_t worst_lateness_ns;
    ecu_bus_stats_t bus;
} ecu_t;

/// cfg must be validated (ecu_config_load == 0) and outlive the ECU. Returns the library's
/// status; on error *bad names the field.
wc_status_t ecu_init(ecu_t *e, const ecu_config_t *cfg, wc_field_t *bad);

/// One received frame at now_ns: checked, counted, applied if valid.
void ecu_receive(ecu_t *e, const ecu_frame_t *frame, uint64_t now_ns);

/// One model step at now_ns (supervision first, then the rig + clutch model).
void ecu_step(ecu_t *e, uint64_t now_ns);

/// The frames due at now_ns, at most cap of them (ECU_TX_COUNT always suffices).
size_t ecu_tx_due(ecu_t *e, uint64_t now_ns, ecu_frame_t *frames, size_t cap);

/// Builds one frame from the current state (also used by tests).
void ecu_build(ecu_t *e, ecu_tx_msg_t msg, uint64_t now_ns, ecu_frame_t *frame);

/// Loop diagnostics: bus statistics (a new TX drop or a lost bus sets FaultBus), an overrun.
void ecu_note_bus(ecu_t *e, const ecu_bus_stats_t *st, uint64_t now_ns);
void ecu_note_overrun(ecu_t *e, uint64_t lateness_ns, bool overrun, uint64_t now_ns);

#endif
