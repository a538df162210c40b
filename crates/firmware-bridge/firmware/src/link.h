/* link.h - the board side of the protocol (PROTOCOL.md section 5), as in src/board.rs. */
#ifndef CORNERBOT_LINK_H
#define CORNERBOT_LINK_H
#include <stdint.h>

void link_init(uint16_t boot_count, uint8_t reset_cause);
/* One byte from the host, received at tick now_ms (the delimiter's time stamps the frame). */
void link_rx_byte(uint8_t byte, uint32_t now_ms);
/* Run timers and send what is due. Call at least once a millisecond. */
void link_step(uint32_t now_ms);
/* The UART reported an overrun or framing error, or the receive ring overflowed. */
void link_note_rx_error(void);
#endif
