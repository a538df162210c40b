/* cobs.h - Consistent Overhead Byte Stuffing with 0x00 as the frame delimiter. */
#ifndef CORNERBOT_COBS_H
#define CORNERBOT_COBS_H
#include <stdint.h>
#include <stddef.h>

/* Encode len bytes of src into dst (room for len + len/254 + 1 bytes). Does not append the
 * delimiter. Returns the number of bytes written. */
size_t cobs_encode(const uint8_t *src, size_t len, uint8_t *dst);

/* Decode len stuffed bytes (no delimiter inside) into dst (room for len bytes).
 * Returns the decoded length, or -1 if the bytes are not valid COBS. */
int cobs_decode(const uint8_t *src, size_t len, uint8_t *dst);
#endif
