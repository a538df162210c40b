/* hw.h - what the protocol layer (link.c) needs from the hardware layer (main.c).
 * Keeping link.c free of registers lets it follow src/board.rs one to one. */
#ifndef CORNERBOT_HW_H
#define CORNERBOT_HW_H
#include <stdint.h>
#include "config.h"

/* Latest ADC counts of the rangers and cumulative encoder counts (atomic snapshot). */
void hw_sample(uint16_t ranges[NUM_RANGERS], int32_t encoders[2]);
/* Board time in microseconds since boot. */
uint64_t hw_micros(void);
/* A motor command arrived (its last byte at tick received_ms): drive the wheels (permille,
 * saturated to +-1000) and feed the command watchdog. */
void hw_motor_command(int16_t left, int16_t right, uint32_t received_ms);
/* Stop both wheels now (Stop message, session end). Does not feed the watchdog. */
void hw_motor_stop(void);
/* Whether the wheels are being driven / whether the command watchdog stopped them and no
 * command came since; times the command watchdog fired. */
uint8_t hw_motors_active(void);
uint8_t hw_watchdog_stopped(void);
uint16_t hw_watchdog_stops(void);
/* Queue bytes for USART0. Returns 0 (and queues nothing) if they do not fit. */
uint8_t hw_tx(const uint8_t *bytes, uint8_t len);
#endif
