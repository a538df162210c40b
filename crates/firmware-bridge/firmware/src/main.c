/* main.c - cornerbot reference firmware for the ATmega64 (16 MHz): hardware layer.
 *
 *   Timer0   CTC 1 kHz tick: board clock, ADC scheduling, 200 ms motor-command watchdog.
 *   ADC      single conversions started with ADSC, one channel per tick (each ranger every
 *            5 ms; a GP2D12 updates every ~38 ms), AVCC reference.
 *   INT4..7  quadrature encoders, any-change, x4 decoding.
 *   Timer1   fast PWM (mode 14, TOP = ICR1) on OC1A/OC1B for the two motors.
 *   USART0   115200 8N1 with U2X, interrupt driven ring buffers.
 *   WDT      hardware watchdog (500 ms) against a stuck main loop.
 * The protocol itself lives in link.c. */
#include <avr/io.h>
#include <avr/interrupt.h>
#include <avr/sleep.h>
#include <avr/wdt.h>
#include <avr/eeprom.h>
#include <util/atomic.h>
#include "config.h"
#include "hw.h"
#include "link.h"
#include "rx_time.h"

/* ---- reset cause: read MCUCSR before anything clears it, and stop a running WDT ---- */
static uint8_t reset_cause __attribute__((section(".noinit")));
void early_init(void) __attribute__((naked, used, section(".init3")));
void early_init(void)
{
    reset_cause = MCUCSR & 0x1F; /* PORF EXTRF BORF WDRF JTRF */
    MCUCSR = 0;
    wdt_disable();
}

/* ---- clock ---- */
static volatile uint32_t ms_ticks;

uint64_t hw_micros(void)
{
    uint32_t m;
    uint8_t t;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        m = ms_ticks;
        t = TCNT0;
        /* compare match happened but its interrupt has not run yet */
        if ((TIFR & (1 << OCF0)) && t < 125)
            m++;
    }
    return (uint64_t)m * 1000u + (uint16_t)t * 4u; /* 4 us per Timer0 count (clk/64) */
}

static uint32_t millis(void)
{
    uint32_t m;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { m = ms_ticks; }
    return m;
}

/* ---- ADC ---- */
static volatile uint16_t adc_values[NUM_RANGERS];
static volatile uint8_t adc_channel;

ISR(ADC_vect)
{
    adc_values[adc_channel] = ADC; /* ADCL then ADCH */
    adc_channel = (uint8_t)((adc_channel + 1) % NUM_RANGERS);
}

/* ---- encoders ---- */
static volatile int32_t enc_count[2];
static volatile uint8_t enc_state[2];
/* index = old_state << 2 | new_state, state = A << 1 | B; forward: 00 -> 10 -> 11 -> 01 */
static const int8_t qdec[16] = { 0, -1, +1, 0, +1, 0, 0, -1, -1, 0, 0, +1, 0, +1, -1, 0 };

static inline uint8_t enc_read(uint8_t pin_a)
{
    uint8_t pins = PINE;
    return (uint8_t)((((pins >> pin_a) & 1) << 1) | ((pins >> (pin_a + 1)) & 1));
}

ISR(INT4_vect)
{
    uint8_t s = enc_read(PE4);
    enc_count[0] += ENC_LEFT_SIGN * qdec[(enc_state[0] << 2) | s];
    enc_state[0] = s;
}
ISR_ALIAS(INT5_vect, INT4_vect);

ISR(INT6_vect)
{
    uint8_t s = enc_read(PE6);
    enc_count[1] += ENC_RIGHT_SIGN * qdec[(enc_state[1] << 2) | s];
    enc_state[1] = s;
}
ISR_ALIAS(INT7_vect, INT6_vect);

void hw_sample(uint16_t ranges[NUM_RANGERS], int32_t encoders[2])
{
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        for (uint8_t i = 0; i < NUM_RANGERS; i++)
            ranges[i] = adc_values[i];
        encoders[0] = enc_count[0];
        encoders[1] = enc_count[1];
    }
}

/* ---- motors ---- */
static volatile uint8_t motors_active;
static volatile uint8_t watchdog_stopped;
static volatile uint16_t watchdog_stops;
static volatile uint32_t last_cmd_ms;

/* Timer ticks of duty for a set-point: |permille| (saturated) of TOP + 1. Kept out of
 * critical sections: the division costs a few hundred cycles. */
static uint16_t duty_ticks(int16_t permille)
{
    uint16_t mag = permille >= 0 ? (uint16_t)permille : (uint16_t)(0u - (uint16_t)permille);
    if (mag > 1000)
        mag = 1000;
    return (uint16_t)(((uint32_t)mag * (PWM_TOP + 1u)) / 1000u); /* 0..TOP+1 */
}

/* Register writes only; call with interrupts off (the Timer1 TEMP register is shared). */
static void pwm_apply(uint8_t right, uint8_t forward, uint16_t ticks)
{
    uint8_t com = right ? (1 << COM1B1) : (1 << COM1A1);
    uint8_t pwm_pin = right ? PB6 : PB5;
    uint8_t dir_pin = right ? PC1 : PC0;
    if (forward)
        PORTC |= (uint8_t)(1 << dir_pin);
    else
        PORTC &= (uint8_t)~(1 << dir_pin);
    if (ticks == 0) {
        /* fast PWM cannot reach 0 % (OCR = 0 still gives one count high): disconnect */
        TCCR1A &= (uint8_t)~com;
        PORTB &= (uint8_t)~(1 << pwm_pin);
    } else {
        if (right)
            OCR1B = ticks - 1; /* duty = (OCR + 1) / (TOP + 1) */
        else
            OCR1A = ticks - 1;
        TCCR1A |= com;
    }
}

static void motors_off(void)
{
    pwm_apply(0, 1, 0);
    pwm_apply(1, 1, 0);
    motors_active = 0;
}

/* Saturate before the wiring sign: -(-32768) does not fit an int16_t (it would stay -32768,
 * full speed the wrong way on a wheel with sign -1). */
static int16_t saturate(int16_t permille)
{
    return permille > 1000 ? 1000 : permille < -1000 ? -1000 : permille;
}

void hw_motor_command(int16_t left, int16_t right, uint32_t received_ms)
{
    int16_t l = (int16_t)(MOTOR_LEFT_SIGN * saturate(left));
    int16_t r = (int16_t)(MOTOR_RIGHT_SIGN * saturate(right));
    uint16_t lt = duty_ticks(l), rt = duty_ticks(r);
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        last_cmd_ms = received_ms;
        watchdog_stopped = 0;
        pwm_apply(0, l >= 0, lt);
        pwm_apply(1, r >= 0, rt);
        motors_active = (lt != 0) || (rt != 0);
    }
}

void hw_motor_stop(void)
{
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { motors_off(); }
}

uint8_t hw_motors_active(void) { return motors_active; }
uint8_t hw_watchdog_stopped(void) { return watchdog_stopped; }
uint16_t hw_watchdog_stops(void)
{
    uint16_t v;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { v = watchdog_stops; }
    return v;
}

/* ---- 1 kHz tick ---- */
ISR(TIMER0_COMP_vect)
{
    uint32_t now = ++ms_ticks;
    /* The command watchdog lives here, not in the main loop: a stuck main loop cannot
     * keep the motors running. A command whose last byte arrived between ticks k and k+1 is
     * stamped k (in the receive interrupt), so the stop comes 199..200 ms after it arrived. */
    if (motors_active && (uint32_t)(now - last_cmd_ms) >= COMMAND_TIMEOUT_MS) {
        motors_off();
        watchdog_stopped = 1;
        watchdog_stops++;
    }
    if (!(ADCSRA & (1 << ADSC))) {
        ADMUX = (uint8_t)((1 << REFS0) | adc_channel); /* AVCC, right adjusted */
        ADCSRA |= (1 << ADSC);
    }
}

/* ---- USART0 ---- */
#define RX_SIZE 128u
#define TX_SIZE 256u
static volatile uint8_t rx_buf[RX_SIZE];
static volatile uint8_t rx_stamp[RX_SIZE]; /* low byte of the ms tick at reception */
static volatile uint8_t rx_head, rx_tail;
static volatile uint8_t rx_errors;
static volatile uint8_t tx_buf[TX_SIZE];
static volatile uint8_t tx_head, tx_tail; /* 8-bit indices wrap at 256 = TX_SIZE */

ISR(USART0_RX_vect)
{
    uint8_t status = UCSR0A; /* error flags belong to the byte in UDR0: read them first */
    uint8_t b = UDR0;
    if (status & ((1 << FE0) | (1 << DOR0)))
        rx_errors++;
    uint8_t next = (uint8_t)((rx_head + 1) % RX_SIZE);
    if (next == rx_tail)
        rx_errors++;
    else {
        rx_buf[rx_head] = b;
        rx_stamp[rx_head] = (uint8_t)ms_ticks;
        rx_head = next;
    }
    (void)UCSR0A; /* no effect on the chip; lets simavr signal XON when its fifo is empty */
}

ISR(USART0_UDRE_vect)
{
    if (tx_head == tx_tail) {
        UCSR0B &= (uint8_t)~(1 << UDRIE0);
        return;
    }
    UDR0 = tx_buf[tx_tail];
    tx_tail++;
}

/* Single producer (main loop), single consumer (UDRE interrupt), 8-bit indices: no need
 * to block interrupts, so encoder edges are never delayed by a frame being queued. */
uint8_t hw_tx(const uint8_t *bytes, uint8_t len)
{
    uint8_t head = tx_head;
    uint8_t used = (uint8_t)(head - tx_tail);
    if ((uint16_t)used + len >= TX_SIZE)
        return 0;
    for (uint8_t i = 0; i < len; i++)
        tx_buf[head++] = bytes[i];
    tx_head = head;              /* publish */
    UCSR0B |= (1 << UDRIE0);     /* single sbi: atomic */
    return 1;
}

/* ---- init ---- */
static void init_hw(void)
{
    /* JTAG shares PF4..PF7 with ADC4..ADC7: disable it (two writes within four cycles). */
    uint8_t m = MCUCSR | (1 << JTD);
    MCUCSR = m;
    MCUCSR = m;

    /* Timer0: CTC, clk/64, OCR0 = 249 -> 1 kHz. */
    TCCR0 = (1 << WGM01) | (1 << CS02);
    OCR0 = 249;
    TIMSK |= (1 << OCIE0);

    /* ADC: enabled, interrupt, /128. Inputs PF0..PF4 without pull-ups or digital use. */
    DDRF &= (uint8_t)~0x1F;
    PORTF &= (uint8_t)~0x1F;
    ADMUX = (1 << REFS0);
    ADCSRA = (1 << ADEN) | (1 << ADIE) | (1 << ADPS2) | (1 << ADPS1) | (1 << ADPS0);

    /* Encoders: PE4..PE7 inputs with pull-ups, any-change interrupts INT4..INT7. */
    DDRE &= (uint8_t)~0xF0;
    PORTE |= 0xF0;
    EICRB = (1 << ISC40) | (1 << ISC50) | (1 << ISC60) | (1 << ISC70);
    enc_state[0] = enc_read(PE4);
    enc_state[1] = enc_read(PE6);
    EIFR = 0xF0;
    EIMSK |= 0xF0;

    /* Motors: Timer1 mode 14 (fast PWM, TOP = ICR1), clk/1 -> 20 kHz; outputs off. */
    PORTB &= (uint8_t)~((1 << PB5) | (1 << PB6));
    DDRB |= (1 << PB5) | (1 << PB6);
    PORTC &= (uint8_t)~((1 << PC0) | (1 << PC1));
    DDRC |= (1 << PC0) | (1 << PC1);
    ICR1 = PWM_TOP;
    OCR1A = 0;
    OCR1B = 0;
    TCCR1A = (1 << WGM11);
    TCCR1B = (1 << WGM13) | (1 << WGM12) | (1 << CS10);

    /* USART0: 115200 8N1 (U2X). */
    UBRR0H = (uint8_t)(UART_UBRR >> 8);
    UBRR0L = (uint8_t)UART_UBRR;
#if UART_USE_U2X
    UCSR0A = (1 << U2X0);
#else
    UCSR0A = 0;
#endif
    UCSR0C = (1 << UCSZ01) | (1 << UCSZ00);
    UCSR0B = (1 << RXEN0) | (1 << TXEN0) | (1 << RXCIE0);
}

int main(void)
{
    uint16_t boot = eeprom_read_word(EEPROM_BOOT_COUNT) + 1u;
    eeprom_update_word(EEPROM_BOOT_COUNT, boot);

    init_hw();
    link_init(boot, reset_cause);
    wdt_enable(WDTO_500MS);
    sei();

    uint32_t last_step = ~(uint32_t)0;
    for (;;) {
        wdt_reset();
        uint32_t now = millis();
        while (rx_tail != rx_head) {
            uint8_t b = rx_buf[rx_tail];
            uint32_t at = rx_time(now, rx_stamp[rx_tail]);
            rx_tail = (uint8_t)((rx_tail + 1) % RX_SIZE);
            link_rx_byte(b, at);
        }
        uint8_t errors;
        ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { errors = rx_errors; rx_errors = 0; }
        while (errors--)
            link_note_rx_error();
        if (now != last_step) {
            link_step(now);
            last_step = now;
        }
        /* Sleep until the next interrupt unless work arrived meanwhile. */
        cli();
        if (rx_tail == rx_head && millis() == last_step) {
            sleep_enable();
            sei();
            sleep_cpu();
            sleep_disable();
        } else {
            sei();
        }
    }
}
