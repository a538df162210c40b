/* config.h - board constants of the cornerbot reference firmware (ATmega64, 16 MHz).
 * Pin map, rates and capabilities announced in the hello (PROTOCOL.md section 4.1). */
#ifndef CORNERBOT_CONFIG_H
#define CORNERBOT_CONFIG_H

#ifndef F_CPU
#define F_CPU 16000000UL
#endif

#define FIRMWARE_VERSION     0x0100u  /* major << 8 | minor */

/* Serial: USART0 (PE0 RXD0, PE1 TXD0), 8N1.
 * 16 MHz / (8 * 115200) - 1 = 16.36 -> UBRR 16 with U2X: 117647 baud, +2.1 % error.
 * (Without U2X: UBRR 8 -> 111111 baud, -3.5 %, too far off.) */
#define UART_BAUD            115200UL
#define UART_UBRR            16u
#define UART_USE_U2X         1

/* Rangers: five GP2D12 on ADC0..ADC4 (PF0..PF4). AVCC reference (5 V), right adjusted,
 * prescaler /128 -> 125 kHz ADC clock, 13 ADC clocks = 104 us per conversion. */
#define NUM_RANGERS          5
#define ADC_REF_MV           5000u
#define ADC_BITS             10u

/* Encoders: quadrature, x4 decoded on INT4..INT7 (any logical change).
 * Left A = PE4/INT4, left B = PE5/INT5, right A = PE6/INT6, right B = PE7/INT7.
 * Forward = channel A leads channel B. Flip a sign here if a wheel is wired the other way. */
#define ENC_COUNTS_PER_REV   256u
#define ENC_LEFT_SIGN        (+1)
#define ENC_RIGHT_SIGN       (+1)

/* Motors: sign-magnitude to an H-bridge. Timer1 fast PWM, TOP = ICR1 = 799 -> 20 kHz.
 * Left PWM = OC1A (PB5), right PWM = OC1B (PB6); direction left = PC0, right = PC1
 * (high = forward). */
#define PWM_TOP              799u
#define MOTOR_LEFT_SIGN      (+1)
#define MOTOR_RIGHT_SIGN     (+1)

/* Protocol timing (PROTOCOL.md section 5). */
#define FRAME_PERIOD_MS      20u
#define COMMAND_TIMEOUT_MS   200u
#define SESSION_TIMEOUT_MS   1000u
#define BEACON_PERIOD_MS     500u
#define STATUS_PERIOD_MS     1000u

/* EEPROM: boot counter (uint16) at address 0. */
#define EEPROM_BOOT_COUNT    ((uint16_t *)0)

#endif
