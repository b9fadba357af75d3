/* unstick CAN end-to-end protection, AUTOSAR Profile 5 style (see include/unstick/can_e2e.h). */
#include "unstick/can_e2e.h"

#define E2E_HAVE_LAST 0x01u

/* One byte of CRC-16 with poly 0x1021, MSB first, without a table: the bit-serial update
 * (8 times: c = (c << 1) ^ (c & 0x8000 ? 0x1021 : 0)) folded into shifts and xors; equal to it
 * for every (crc, byte) pair, checked exhaustively (2^24 cases) when it was written. */
static uint16_t crc16_update(uint16_t crc, uint8_t byte)
{
    unsigned int c = ((unsigned int)crc >> 8) | (((unsigned int)crc << 8) & 0xFF00u);
    c ^= byte;
    c ^= (c & 0xFFu) >> 4;
    c ^= (c << 12) & 0xFFFFu;
    c ^= (c & 0xFFu) << 5;
    return (uint16_t)c;
}

uint16_t unstick_e2e_crc16(const uint8_t *data, size_t len)
{
    uint16_t crc = 0xFFFFu;
    if (data == NULL) {
        return 0u;
    }
    for (size_t i = 0; i < len; ++i) {
        crc = crc16_update(crc, data[i]);
    }
    return crc;
}

uint16_t unstick_e2e_frame_crc(uint16_t data_id, const uint8_t frame[UNSTICK_E2E_FRAME_LEN],
                               const uint8_t *implicit, size_t implicit_len)
{
    uint16_t crc = 0xFFFFu;
    if (frame == NULL || (implicit == NULL && implicit_len > 0u)) {
        return 0u;
    }
    for (size_t i = UNSTICK_E2E_COUNTER_BYTE; i < UNSTICK_E2E_FRAME_LEN; ++i) {
        crc = crc16_update(crc, frame[i]);
    }
    crc = crc16_update(crc, (uint8_t)(data_id & 0xFFu));
    crc = crc16_update(crc, (uint8_t)(data_id >> 8));
    for (size_t i = 0; i < implicit_len; ++i) {
        crc = crc16_update(crc, implicit[i]);
    }
    return crc;
}

int unstick_e2e_protect(uint16_t data_id, uint8_t frame[UNSTICK_E2E_FRAME_LEN], uint8_t counter,
                        const uint8_t *implicit, size_t implicit_len)
{
    if (frame == NULL || (implicit == NULL && implicit_len > 0u)) {
        return UNSTICK_E2E_ERR_NULL;
    }
    frame[UNSTICK_E2E_COUNTER_BYTE] = counter;
    const uint16_t crc = unstick_e2e_frame_crc(data_id, frame, implicit, implicit_len);
    frame[UNSTICK_E2E_CRC_BYTE] = (uint8_t)(crc & 0xFFu);
    frame[UNSTICK_E2E_CRC_BYTE + 1u] = (uint8_t)(crc >> 8);
    return UNSTICK_E2E_OK;
}

int unstick_e2e_tx_init(unstick_e2e_tx_t *tx)
{
    if (tx == NULL) {
        return UNSTICK_E2E_ERR_NULL;
    }
    tx->counter = 0u;
    return UNSTICK_E2E_OK;
}

int unstick_e2e_protect_next(unstick_e2e_tx_t *tx, uint16_t data_id,
                             uint8_t frame[UNSTICK_E2E_FRAME_LEN], const uint8_t *implicit,
                             size_t implicit_len)
{
    if (tx == NULL) {
        return UNSTICK_E2E_ERR_NULL;
    }
    const int rc = unstick_e2e_protect(data_id, frame, tx->counter, implicit, implicit_len);
    if (rc == UNSTICK_E2E_OK) {
        tx->counter = (uint8_t)(tx->counter + 1u); /* 255 wraps to 0 */
    }
    return rc;
}

int unstick_e2e_rx_init(unstick_e2e_rx_t *rx)
{
    if (rx == NULL) {
        return UNSTICK_E2E_ERR_NULL;
    }
    rx->last = 0u;
    rx->candidate = 0u;
    rx->run = 0u;
    rx->flags = 0u;
    return UNSTICK_E2E_OK;
}

uint8_t unstick_e2e_counter_of(const uint8_t frame[UNSTICK_E2E_FRAME_LEN])
{
    if (frame == NULL) {
        return 0u;
    }
    return frame[UNSTICK_E2E_COUNTER_BYTE];
}

int unstick_e2e_verify(uint16_t data_id, const uint8_t *frame, size_t len,
                       const uint8_t *implicit, size_t implicit_len)
{
    if (frame == NULL || (implicit == NULL && implicit_len > 0u)) {
        return UNSTICK_E2E_ERR_NULL;
    }
    if (len != UNSTICK_E2E_FRAME_LEN) {
        return UNSTICK_E2E_ERR_LENGTH;
    }
    const uint16_t got = (uint16_t)((unsigned int)frame[UNSTICK_E2E_CRC_BYTE] |
                                    ((unsigned int)frame[UNSTICK_E2E_CRC_BYTE + 1u] << 8));
    if (got != unstick_e2e_frame_crc(data_id, frame, implicit, implicit_len)) {
        return UNSTICK_E2E_ERR_CRC;
    }
    return UNSTICK_E2E_OK;
}

int unstick_e2e_check_counter(unstick_e2e_rx_t *rx, uint8_t counter)
{
    if (rx == NULL) {
        return UNSTICK_E2E_ERR_NULL;
    }
    if ((rx->flags & E2E_HAVE_LAST) == 0u) {
        rx->last = counter;
        rx->run = 0u;
        rx->flags = E2E_HAVE_LAST;
        return UNSTICK_E2E_OK;
    }
    const uint8_t d = (uint8_t)(counter - rx->last); /* mod 256 */
    if (d == 0u) {
        rx->run = 0u;
        return UNSTICK_E2E_ERR_REPEATED;
    }
    if (d <= UNSTICK_E2E_MAX_DELTA) {
        rx->last = counter;
        rx->run = 0u;
        return UNSTICK_E2E_OK;
    }
    if (rx->run > 0u && (uint8_t)(counter - rx->candidate) == 1u) {
        rx->run++;
    } else {
        rx->run = 1u;
    }
    rx->candidate = counter;
    if (rx->run >= UNSTICK_E2E_RESYNC_RUN) {
        rx->last = counter; /* a restarted sender: adopt its sequence, this frame still dropped */
        rx->run = 0u;
    }
    return UNSTICK_E2E_ERR_WINDOW;
}

int unstick_e2e_check(unstick_e2e_rx_t *rx, uint16_t data_id, const uint8_t *frame, size_t len,
                      const uint8_t *implicit, size_t implicit_len)
{
    if (rx == NULL) {
        return UNSTICK_E2E_ERR_NULL;
    }
    const int rc = unstick_e2e_verify(data_id, frame, len, implicit, implicit_len);
    if (rc != UNSTICK_E2E_OK) {
        return rc;
    }
    return unstick_e2e_check_counter(rx, unstick_e2e_counter_of(frame));
}

int unstick_e2e_time_implicit(uint64_t time_us, uint8_t out[UNSTICK_E2E_TIME_IMPLICIT_LEN])
{
    if (out == NULL) {
        return UNSTICK_E2E_ERR_NULL;
    }
    for (size_t i = 0; i < UNSTICK_E2E_TIME_IMPLICIT_LEN; ++i) {
        out[i] = (uint8_t)((time_us >> (8u * i)) & 0xFFu);
    }
    return UNSTICK_E2E_OK;
}
