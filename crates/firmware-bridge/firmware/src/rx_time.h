/* rx_time.h - full ms tick of a received byte from the low byte stamped by the receive
 * interrupt. Header-only so that sim/check.c can test it on the host. */
#ifndef CORNERBOT_RX_TIME_H
#define CORNERBOT_RX_TIME_H
#include <stdint.h>

/* The main loop reads `now` once, then drains the ring: a byte that arrives meanwhile is
 * stamped a tick or two after `now`. The signed difference maps that to now + 1 (an unsigned
 * one gave now - 255, and a Motor so stamped tripped the 200 ms watchdog at once). Bytes wait
 * in the ring far less than the 127 ms this covers. */
static inline uint32_t rx_time(uint32_t now, uint8_t stamp)
{
    return now - (uint32_t)(int32_t)(int8_t)(uint8_t)((uint8_t)now - stamp);
}
#endif
