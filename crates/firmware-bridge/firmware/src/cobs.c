/* cobs.c - COBS encoder and decoder (Cheshire & Baker, 1999). */
#include "cobs.h"

size_t cobs_encode(const uint8_t *src, size_t len, uint8_t *dst)
{
    size_t out = 1;      /* dst[0] is the first code byte */
    size_t code_at = 0;
    uint8_t code = 1;
    for (size_t i = 0; i < len; i++) {
        if (src[i] == 0) {
            dst[code_at] = code;
            code_at = out++;
            code = 1;
        } else {
            dst[out++] = src[i];
            code++;
            if (code == 0xFF) {
                dst[code_at] = code;
                code_at = out++;
                code = 1;
            }
        }
    }
    dst[code_at] = code;
    return out;
}

int cobs_decode(const uint8_t *src, size_t len, uint8_t *dst)
{
    size_t in = 0, out = 0;
    while (in < len) {
        uint8_t code = src[in++];
        if (code == 0)
            return -1;
        if (in + (size_t)(code - 1) > len)
            return -1;
        for (uint8_t k = 1; k < code; k++) {
            uint8_t b = src[in++];
            if (b == 0)
                return -1;
            dst[out++] = b;
        }
        /* A zero follows every block except a 0xFF block and the last one. */
        if (code != 0xFF && in < len)
            dst[out++] = 0;
    }
    return (int)out;
}
