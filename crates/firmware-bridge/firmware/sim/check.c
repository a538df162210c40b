/* check.c - host-native check that the firmware's hand-written CRC-32 and COBS give the
 * values documented in PROTOCOL.md (section 3) and round-trip. Run with `make check`. */
#include <stdio.h>
#include <string.h>
#include "crc32.h"
#include "cobs.h"
#include "rx_time.h"

static int failures;
#define CHECK(c) do { if (!(c)) { printf("FAIL %s:%d: %s\n", __FILE__, __LINE__, #c); failures++; } } while (0)

int main(void)
{
    CHECK(crc32((const uint8_t *)"123456789", 9) == 0xCBF43926UL);

    /* PROTOCOL.md 3.3: Stop { seq = 1 } */
    const uint8_t body[] = { 0x84, 0x01, 0x00, 0x00, 0x00, 0x2A, 0x86, 0xF8, 0x3A };
    CHECK(crc32(body, 5) == 0x3AF8862AUL);
    const uint8_t wire[] = { 0x03, 0x84, 0x01, 0x01, 0x01, 0x05, 0x2A, 0x86, 0xF8, 0x3A };
    uint8_t enc[64], dec[64];
    size_t n = cobs_encode(body, sizeof body, enc);
    CHECK(n == sizeof wire && memcmp(enc, wire, n) == 0);
    int m = cobs_decode(enc, n, dec);
    CHECK(m == (int)sizeof body && memcmp(dec, body, sizeof body) == 0);

    /* round trip of every 0..40-byte pattern with zeros at varying places */
    for (unsigned len = 0; len <= 40; len++) {
        for (unsigned z = 0; z < 3; z++) {
            uint8_t src[40];
            for (unsigned i = 0; i < len; i++)
                src[i] = (uint8_t)((i % (z + 2)) == 0 ? 0 : i + 1);
            n = cobs_encode(src, len, enc);
            CHECK(n == len + 1);
            for (size_t i = 0; i < n; i++)
                CHECK(enc[i] != 0);
            m = cobs_decode(enc, n, dec);
            CHECK(m == (int)len && memcmp(dec, src, len) == 0);
        }
    }
    /* invalid: a code byte pointing past the end */
    const uint8_t bad[] = { 0x05, 0x01, 0x02 };
    CHECK(cobs_decode(bad, sizeof bad, dec) == -1);

    /* receive time stamps: waited 0, 3 ms; arrived after the loop read `now` (stamp ahead);
     * across the wrap of the low byte and of the 32-bit tick */
    CHECK(rx_time(1000, (uint8_t)1000) == 1000);
    CHECK(rx_time(1000, (uint8_t)997) == 997);
    CHECK(rx_time(1000, (uint8_t)1001) == 1001);
    CHECK(rx_time(1000, (uint8_t)1002) == 1002);
    CHECK(rx_time(256, 255) == 255);
    CHECK(rx_time(255, 0) == 256);
    CHECK(rx_time(1, 0xFF) == 0xFFFFFFFFUL);

    printf("%d passed, %d failed\n", failures ? 0 : 1, failures ? 1 : 0);
    return failures ? 1 : 0;
}
