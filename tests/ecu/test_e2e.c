/* E2E Profile 1: CRC-8 J1850 check value, vectors from autosar-e2e, receiver counter logic. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "e2e_p01.h"
#include "e2e_vectors.h"

#define N_ELEMS(a) (sizeof(a) / sizeof((a)[0]))

static void crc8_check_value(void **state)
{
    (void)state;
    const uint8_t msg[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
    assert_int_equal(ecu_crc8_j1850(msg, sizeof msg, 0x00u, true), 0x4B);
    /* AUTOSAR chaining: two calls give the same result as one. */
    const uint8_t first = ecu_crc8_j1850(msg, 4, 0x00u, true);
    assert_int_equal(ecu_crc8_j1850(msg + 4, 5, first, false), 0x4B);
}

static void crc8_vectors_from_autosar_e2e(void **state)
{
    (void)state;
    assert_true(N_ELEMS(crc8_vecs) >= 10u);
    for (size_t i = 0; i < N_ELEMS(crc8_vecs); ++i) {
        const crc8_vec_t *v = &crc8_vecs[i];
        assert_int_equal(ecu_crc8_j1850(v->data, v->len, v->start, v->first), v->crc);
    }
}

static void protect_vectors_from_autosar_e2e(void **state)
{
    (void)state;
    assert_true(N_ELEMS(e2e_protect_vecs) >= 60u);
    for (size_t i = 0; i < N_ELEMS(e2e_protect_vecs); ++i) {
        const e2e_protect_vec_t *v = &e2e_protect_vecs[i];
        uint8_t buf[8];
        memcpy(buf, v->in, 8);
        ecu_e2e_p01_protect(buf, v->data_id, v->counter);
        assert_memory_equal(buf, v->out, 8);
        assert_int_equal(ecu_e2e_p01_crc(v->out, v->data_id), v->out[0]);
    }
}

static void check_crc_agrees_with_autosar_e2e(void **state)
{
    (void)state;
    size_t n_ok = 0, n_bad = 0;
    for (size_t i = 0; i < N_ELEMS(e2e_check_vecs); ++i) {
        const e2e_check_vec_t *v = &e2e_check_vecs[i];
        ecu_e2e_rx_t rx = {0};
        const ecu_e2e_status_t st = ecu_e2e_p01_check(&rx, v->frame, v->data_id, NULL);
        const int accepted = st == ECU_E2E_INITIAL;
        assert_int_equal(accepted, v->ok ? 1 : 0);
        if (v->ok) {
            ++n_ok;
        } else {
            ++n_bad;
            assert_true(st == ECU_E2E_WRONGCRC || st == ECU_E2E_BADCOUNTER);
        }
    }
    /* The vector set holds both kinds, so this test can fail either way. */
    assert_true(n_ok > 20u && n_bad > 20u);
}

static void frame_with(uint8_t *buf, uint16_t data_id, uint8_t counter, uint8_t payload)
{
    memset(buf, 0, 8);
    buf[2] = payload;
    ecu_e2e_p01_protect(buf, data_id, counter);
}

static void receiver_sequence(void **state)
{
    (void)state;
    const uint16_t id = 0x1100u;
    ecu_e2e_rx_t rx = {0};
    uint8_t f[8];
    uint8_t lost = 99;

    frame_with(f, id, 5, 1);
    assert_int_equal(ecu_e2e_p01_check(&rx, f, id, &lost), ECU_E2E_INITIAL);
    assert_int_equal(lost, 0);
    frame_with(f, id, 6, 2);
    assert_int_equal(ecu_e2e_p01_check(&rx, f, id, &lost), ECU_E2E_OK);
    /* same counter again (even with other payload) -> repeated, state unchanged */
    frame_with(f, id, 6, 3);
    assert_int_equal(ecu_e2e_p01_check(&rx, f, id, &lost), ECU_E2E_REPEATED);
    frame_with(f, id, 7, 3);
    assert_int_equal(ecu_e2e_p01_check(&rx, f, id, &lost), ECU_E2E_OK);
    /* jump 7 -> 10: accepted, 2 lost */
    frame_with(f, id, 10, 4);
    assert_int_equal(ecu_e2e_p01_check(&rx, f, id, &lost), ECU_E2E_OKSOMELOST);
    assert_int_equal(lost, 2);
    /* wrap 14 -> 0 is a step of one */
    frame_with(f, id, 14, 4);
    assert_int_equal(ecu_e2e_p01_check(&rx, f, id, &lost), ECU_E2E_OKSOMELOST);
    assert_int_equal(lost, 3);
    frame_with(f, id, 0, 4);
    assert_int_equal(ecu_e2e_p01_check(&rx, f, id, &lost), ECU_E2E_OK);
    /* jump across the wrap: 0 -> 13 is 12 lost; 13 -> 1 is 2 lost */
    frame_with(f, id, 13, 4);
    assert_int_equal(ecu_e2e_p01_check(&rx, f, id, &lost), ECU_E2E_OKSOMELOST);
    assert_int_equal(lost, 12);
    frame_with(f, id, 1, 4);
    assert_int_equal(ecu_e2e_p01_check(&rx, f, id, &lost), ECU_E2E_OKSOMELOST);
    assert_int_equal(lost, 2);
    /* corrupt payload -> wrong CRC, state unchanged (next counter 2 is OK) */
    frame_with(f, id, 2, 4);
    f[5] ^= 0x10u;
    assert_int_equal(ecu_e2e_p01_check(&rx, f, id, &lost), ECU_E2E_WRONGCRC);
    frame_with(f, id, 2, 4);
    assert_int_equal(ecu_e2e_p01_check(&rx, f, id, &lost), ECU_E2E_OK);
    /* right frame, wrong data ID -> wrong CRC */
    frame_with(f, 0x1110u, 3, 4);
    assert_int_equal(ecu_e2e_p01_check(&rx, f, id, &lost), ECU_E2E_WRONGCRC);
    /* counter 15 with a matching CRC -> bad counter */
    memset(f, 0, 8);
    f[1] = 0x0Fu;
    f[0] = ecu_e2e_p01_crc(f, id);
    assert_int_equal(ecu_e2e_p01_check(&rx, f, id, &lost), ECU_E2E_BADCOUNTER);
    /* resync: the next frame is INITIAL whatever its counter */
    ecu_e2e_rx_resync(&rx);
    frame_with(f, id, 2, 4);
    assert_int_equal(ecu_e2e_p01_check(&rx, f, id, &lost), ECU_E2E_INITIAL);
}

static void protect_keeps_high_nibble(void **state)
{
    (void)state;
    uint8_t f[8] = {0, 0xA0u, 1, 2, 3, 4, 5, 6};
    ecu_e2e_p01_protect(f, 0x1200u, 16u); /* 16 mod 15 = 1 */
    assert_int_equal(f[1], 0xA1u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(crc8_check_value),
        cmocka_unit_test(crc8_vectors_from_autosar_e2e),
        cmocka_unit_test(protect_vectors_from_autosar_e2e),
        cmocka_unit_test(check_crc_agrees_with_autosar_e2e),
        cmocka_unit_test(receiver_sequence),
        cmocka_unit_test(protect_keeps_high_nibble),
    };
    return cmocka_run_group_tests_name("e2e", tests, NULL, NULL);
}
