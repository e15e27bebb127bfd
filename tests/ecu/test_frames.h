/* Frames the ECU tests feed to the core, built as a tester builds them: the cantools-generated
 * pack functions and the E2E profile 1 protection with the message's data ID from the DBC. The
 * raw builders take the signals' raw values (to reach values a physical one cannot express);
 * the others encode physical values. Include after <cmocka.h>. */
#ifndef WETCLUTCH_TEST_FRAMES_H
#define WETCLUTCH_TEST_FRAMES_H

#include <stdint.h>
#include <string.h>

#include "ecu.h"
#include "wcf.h"
#include "wcf_meta.h"

/* The E2E alive counter to send next: returns *counter and advances it (0..14). */
static inline uint8_t frames_next(uint8_t *counter)
{
    const uint8_t c = *counter;
    *counter = (uint8_t)((c + 1u) % 15u);
    return c;
}

static inline ecu_frame_t frames_empty(uint32_t id, uint8_t dlc)
{
    ecu_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.dlc = dlc;
    return f;
}

static inline ecu_frame_t frames_pressure_raw(uint8_t counter, uint16_t raw, uint8_t clear)
{
    ecu_frame_t f = frames_empty(WCF_PRESSURE_CMD_FRAME_ID, 8);
    struct wcf_pressure_cmd_t m;
    memset(&m, 0, sizeof m);
    m.pressure_k_pa = raw;
    m.clear_faults = clear;
    assert_int_equal(wcf_pressure_cmd_pack(f.data, &m, 8), 8);
    ecu_e2e_p01_protect(f.data, WCF_META_PRESSURE_CMD_E2E_DATA_ID, counter);
    return f;
}

static inline ecu_frame_t frames_pressure(uint8_t counter, float kPa, uint8_t clear)
{
    return frames_pressure_raw(counter, wcf_pressure_cmd_pressure_k_pa_encode(kPa), clear);
}

static inline ecu_frame_t frames_torque(uint8_t counter, float Nm, uint8_t adapt_mode)
{
    ecu_frame_t f = frames_empty(WCF_TORQUE_CMD_FRAME_ID, 8);
    struct wcf_torque_cmd_t m;
    memset(&m, 0, sizeof m);
    m.torque_target_nm = wcf_torque_cmd_torque_target_nm_encode(Nm);
    m.adapt_mode = adapt_mode;
    assert_int_equal(wcf_torque_cmd_pack(f.data, &m, 8), 8);
    ecu_e2e_p01_protect(f.data, WCF_META_TORQUE_CMD_E2E_DATA_ID, counter);
    return f;
}

static inline ecu_frame_t frames_rig_raw(uint8_t counter, uint8_t mode, int16_t in_raw, int16_t out_raw)
{
    ecu_frame_t f = frames_empty(WCF_RIG_CMD_FRAME_ID, 8);
    struct wcf_rig_cmd_t m;
    memset(&m, 0, sizeof m);
    m.rig_mode = mode;
    m.rig_speed_in_rpm = in_raw;
    m.rig_speed_out_rpm = out_raw;
    assert_int_equal(wcf_rig_cmd_pack(f.data, &m, 8), 8);
    ecu_e2e_p01_protect(f.data, WCF_META_RIG_CMD_E2E_DATA_ID, counter);
    return f;
}

static inline ecu_frame_t frames_rig(uint8_t counter, uint8_t mode, float in_rpm, float out_rpm)
{
    return frames_rig_raw(counter, mode, wcf_rig_cmd_rig_speed_in_rpm_encode(in_rpm),
                          wcf_rig_cmd_rig_speed_out_rpm_encode(out_rpm));
}

static inline ecu_frame_t frames_load_raw(uint8_t counter, int16_t drive, int16_t load, uint8_t oil)
{
    ecu_frame_t f = frames_empty(WCF_RIG_LOAD_CMD_FRAME_ID, 8);
    struct wcf_rig_load_cmd_t m;
    memset(&m, 0, sizeof m);
    m.drive_torque_nm = drive;
    m.load_torque_nm = load;
    m.oil_temp_cmd_c = oil;
    assert_int_equal(wcf_rig_load_cmd_pack(f.data, &m, 8), 8);
    ecu_e2e_p01_protect(f.data, WCF_META_RIG_LOAD_CMD_E2E_DATA_ID, counter);
    return f;
}

/* The Status frame the ECU would send at t, decoded; it must pass a receiver's E2E check. */
static inline struct wcf_status_t frames_status(ecu_t *ecu, uint64_t t)
{
    ecu_frame_t f;
    ecu_build(ecu, ECU_TX_STATUS, t, &f);
    assert_int_equal(f.id, WCF_STATUS_FRAME_ID);
    assert_int_equal(f.dlc, 8);
    ecu_e2e_rx_t rx;
    memset(&rx, 0, sizeof rx);
    assert_int_equal(ecu_e2e_p01_check(&rx, f.data, WCF_META_STATUS_E2E_DATA_ID, NULL), ECU_E2E_INITIAL);
    struct wcf_status_t m;
    assert_int_equal(wcf_status_unpack(&m, f.data, 8), 0);
    return m;
}

#endif /* WETCLUTCH_TEST_FRAMES_H */
