/* crc32.h - CRC-32/ISO-HDLC (zlib, Ethernet): reflected poly 0xEDB88320, init and xorout
 * 0xFFFFFFFF. Check value of "123456789" is 0xCBF43926. */
#ifndef CORNERBOT_CRC32_H
#define CORNERBOT_CRC32_H
#include <stdint.h>
#include <stddef.h>

#define CRC32_INIT 0xFFFFFFFFUL
uint32_t crc32_update(uint32_t crc, const uint8_t *data, size_t len);
static inline uint32_t crc32_final(uint32_t crc) { return crc ^ 0xFFFFFFFFUL; }
uint32_t crc32(const uint8_t *data, size_t len);
#endif
