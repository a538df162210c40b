/* crc32.c - bitwise CRC-32/ISO-HDLC. No table: 1 KB of flash saved for ~25 cycles a bit,
 * about 0.4 ms per 40-byte frame at 16 MHz, well within the 20 ms frame budget. */
#include "crc32.h"

uint32_t crc32_update(uint32_t crc, const uint8_t *data, size_t len)
{
    while (len--) {
        crc ^= *data++;
        for (uint8_t bit = 0; bit < 8; bit++) {
            if (crc & 1)
                crc = (crc >> 1) ^ 0xEDB88320UL;
            else
                crc >>= 1;
        }
    }
    return crc;
}

uint32_t crc32(const uint8_t *data, size_t len)
{
    return crc32_final(crc32_update(CRC32_INIT, data, len));
}
