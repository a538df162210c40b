/* harness.c - runs the cornerbot firmware on simavr's atmega128 core (same register map and
 * vectors as the ATmega64) and connects it to the outside world:
 *
 *   USART0   <-> a pseudo-terminal (posix_openpt), bytes delivered at the wire rate of the
 *                configured baud, respecting simavr's XON/XOFF;
 *   ADC0..7  <-  voltages set at run time (answers ADC_IRQ_OUT_TRIGGER with millivolts);
 *   PE4..PE7 <-  quadrature pulse trains from cycle timers (left A/B, right A/B);
 *   Timer1   ->  PWM duty read from OCR1A/OCR1B/ICR1/TCCR1A and the direction pins PC0/PC1.
 *
 * Control: line commands on stdin, replies on stdout, every reply line starts with '@'
 * (simavr's own chatter is sent to stderr):
 *   adc <ch> <mV>              set the voltage on ADC<ch>        -> @ok t_us=..
 *   enc <i> <counts> <rate>    queue <counts> (signed) quadrature counts on encoder i (0 left,
 *                              1 right) at <rate> counts per simulated second
 *   get                        -> @state t_us=.. pwm=L,R enc=L,R pending=L,R
 *                                 last_cmd_us=.. last_cmd_rx_us=.. last_cmd_seq=..
 *                                 apply_us=.. stop_us=..
 *                                 cmds=.. rx=.. tx=.. resets=.. stack_used=.. stack_free=..
 *      last_cmd_us: when the last motor command's final byte was put on USART0's input;
 *      last_cmd_rx_us: when simavr completes its reception (RXC), one simavr byte time later;
 *      apply_us: when the PWM last changed to a non-zero duty; stop_us: when it fell to 0.
 *      resets: resets of the MCU after power-on (watchdog, ...); stack_used: deepest stack so
 *      far, bytes below RAMEND; stack_free: bytes between it and the end of .data/.bss/.noinit
 *      (SRAM is painted at start).
 *   quit
 * At start it prints "@pty <path>". Time is paced to the wall clock (--speed 1.0 default;
 * --speed 0 runs as fast as possible). All times reported are simulated time.
 *
 * Usage: harness [--mcu atmega128] [--freq 16000000] [--baud 115200] [--speed 1.0]
 *                [--mv 1000] firmware.elf
 */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "sim_avr.h"
#include "sim_elf.h"
#include "sim_irq.h"
#include "sim_time.h"
#include "sim_cycle_timers.h"
#include "avr_adc.h"
#include "avr_ioport.h"
#include "avr_uart.h"

/* ATmega64/128 data-space addresses (I/O address + 0x20). */
#define A_ICR1L  0x46
#define A_ICR1H  0x47
#define A_OCR1BL 0x48
#define A_OCR1BH 0x49
#define A_OCR1AL 0x4A
#define A_OCR1AH 0x4B
#define A_TCCR1A 0x4F
#define A_PORTC  0x35
#define COM1A1   7
#define COM1B1   5

static avr_t *avr;
static FILE *ctl_out;              /* replies: the original stdout */
static uint32_t adc_mv[8];
static avr_irq_t *adc_irq, *uart_irq;

/* ---- pseudo-terminal ---- */
static int master_fd = -1, slave_keep_fd = -1;
static uint8_t in_ring[1 << 16];   /* host -> AVR */
static uint32_t in_head, in_tail;
static uint8_t out_ring[1 << 16];  /* AVR -> host */
static uint32_t out_head, out_tail;
static int uart_xoff;
static avr_cycle_count_t cycles_per_byte;
static int in_timer_armed;
static uint64_t rx_bytes, tx_bytes;

/* ---- host -> board frame watcher: finds motor commands to time the watchdog ---- */
static uint8_t watch_buf[64];
static unsigned watch_len;
static int watch_overflow;
static avr_cycle_count_t last_cmd_cycle, last_cmd_rx_cycle;
static uint32_t last_cmd_seq;
static uint64_t motor_cmds;

/* ---- encoders ---- */
#define MAX_SEGMENTS 32
struct segment {
    int64_t counts;          /* signed counts still to emit */
    avr_cycle_count_t period;
};
struct encoder {
    avr_irq_t *a, *b;
    int phase;               /* index in the forward Gray sequence */
    struct segment seg[MAX_SEGMENTS]; /* queued pulse trains, run one after the other */
    unsigned seg_head, seg_count;
    int64_t injected;        /* counts emitted so far, signed */
    int armed;
};

static int64_t encoder_pending(const struct encoder *e)
{
    int64_t p = 0;
    for (unsigned k = 0; k < e->seg_count; k++)
        p += e->seg[(e->seg_head + k) % MAX_SEGMENTS].counts < 0
                 ? -e->seg[(e->seg_head + k) % MAX_SEGMENTS].counts
                 : e->seg[(e->seg_head + k) % MAX_SEGMENTS].counts;
    return p;
}
static struct encoder enc[2];
static const uint8_t gray_ab[4] = { 0x3, 0x1, 0x0, 0x2 }; /* A<<1|B: 11 01 00 10, forward */

/* ---- PWM watch ---- */
static int duty_prev[2];
static avr_cycle_count_t stop_cycle, apply_cycle;

/* ---- resets and stack use ---- */
#define PAINT 0xA5
static void (*core_reset)(avr_t *);
static uint64_t resets;
static uint32_t ram_end_of_data; /* first byte after .data/.bss/.noinit */

static void count_reset(avr_t *a)
{
    resets++;
    core_reset(a);
}

/* Deepest stack use: the lowest byte above the static data that no longer holds the paint. */
static uint32_t stack_free(void)
{
    uint32_t a = ram_end_of_data;
    while (a <= avr->ramend && avr->data[a] == PAINT)
        a++;
    return a - ram_end_of_data;
}

static uint64_t cycles_to_us(avr_cycle_count_t c) { return (uint64_t)(c / (avr->frequency / 1000000u)); }

/* ------------------------------------------------------------------------------------------ */

static void adc_trigger(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq; (void)param;
    union { avr_adc_mux_t mux; uint32_t v; } e = { .v = value };
    if (e.mux.kind == ADC_MUX_SINGLE && e.mux.src < 8)
        avr_raise_irq(adc_irq + ADC_IRQ_ADC0 + e.mux.src, adc_mv[e.mux.src]);
}

static avr_cycle_count_t encoder_step(avr_t *a, avr_cycle_count_t when, void *param)
{
    (void)a;
    struct encoder *e = param;
    while (e->seg_count && e->seg[e->seg_head].counts == 0) {
        e->seg_head = (e->seg_head + 1) % MAX_SEGMENTS;
        e->seg_count--;
    }
    if (e->seg_count == 0) {
        e->armed = 0;
        return 0;
    }
    struct segment *sg = &e->seg[e->seg_head];
    int dir = sg->counts > 0 ? 1 : -1;
    uint8_t old = gray_ab[e->phase];
    e->phase = (e->phase + dir) & 3;
    uint8_t now = gray_ab[e->phase];
    if ((old ^ now) & 2)
        avr_raise_irq(e->a, (now >> 1) & 1);
    if ((old ^ now) & 1)
        avr_raise_irq(e->b, now & 1);
    sg->counts -= dir;
    e->injected += dir;
    while (e->seg_count && e->seg[e->seg_head].counts == 0) {
        e->seg_head = (e->seg_head + 1) % MAX_SEGMENTS;
        e->seg_count--;
    }
    if (e->seg_count == 0) {
        e->armed = 0;
        return 0;
    }
    return when + e->seg[e->seg_head].period;
}

static void uart_out(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq; (void)param;
    if (out_head - out_tail < sizeof out_ring) {
        out_ring[out_head++ % sizeof out_ring] = (uint8_t)value;
        tx_bytes++;
    }
}

static void uart_xon(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq; (void)value; (void)param;
    uart_xoff = 0;
}

static void uart_xoff_cb(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq; (void)param;
    uart_xoff = value != 0;
}

static avr_cycle_count_t rx_period(void);

static void watch_byte(uint8_t b)
{
    if (b != 0) {
        if (watch_len < sizeof watch_buf)
            watch_buf[watch_len++] = b;
        else
            watch_overflow = 1;
        return;
    }
    /* minimal COBS decode of the first 6 bytes: enough for type and seq of a motor command */
    if (!watch_overflow && watch_len == 1 + 1 + 8 + 4) {
        uint8_t dec[64];
        unsigned in = 0, out = 0;
        while (in < watch_len && out < sizeof dec) {
            uint8_t code = watch_buf[in++];
            for (uint8_t k = 1; k < code && in < watch_len && out < sizeof dec; k++)
                dec[out++] = watch_buf[in++];
            if (code != 0xFF && in < watch_len && out < sizeof dec)
                dec[out++] = 0;
        }
        if (out >= 5 && dec[0] == 0x82) {
            last_cmd_cycle = avr->cycle;
            last_cmd_rx_cycle = avr->cycle + rx_period(); /* simavr raises RXC a byte later */
            last_cmd_seq = (uint32_t)dec[1] | ((uint32_t)dec[2] << 8) | ((uint32_t)dec[3] << 16) |
                           ((uint32_t)dec[4] << 24);
            motor_cmds++;
        }
    }
    watch_len = 0;
    watch_overflow = 0;
}

/* Byte time of simavr's own UART model. simavr 1.6's atmega128 core ignores U2X and counts
 * 11 bits a byte, so at UBRR 16 it receives a byte every 187 us instead of the wire's 87 us;
 * pacing at the slower of the two keeps its 64-byte fifo from building an artificial backlog
 * (which would delay commands by milliseconds). */
static avr_cycle_count_t rx_period(void)
{
    uint32_t ubrr = avr->data[0x29] | ((uint32_t)(avr->data[0x90] & 0x0F) << 8);
    uint32_t baud = avr->frequency / (ubrr + 1) / 16;
    avr_cycle_count_t simavr_cycles = baud ? (avr_cycle_count_t)avr->frequency * 11u / baud : 0;
    return simavr_cycles > cycles_per_byte ? simavr_cycles + 16 : cycles_per_byte;
}

/* Deliver one host byte to USART0 every byte time, like the wire would. */
static avr_cycle_count_t uart_in_step(avr_t *a, avr_cycle_count_t when, void *param)
{
    (void)a; (void)param;
    if (in_head == in_tail || uart_xoff) {
        in_timer_armed = 0;
        return 0;
    }
    uint8_t b = in_ring[in_tail++ % sizeof in_ring];
    rx_bytes++;
    avr_raise_irq(uart_irq + UART_IRQ_INPUT, b);
    watch_byte(b);
    return when + rx_period();
}

static void arm_uart_in(void)
{
    if (!in_timer_armed && in_head != in_tail && !uart_xoff) {
        in_timer_armed = 1;
        avr_cycle_timer_register(avr, rx_period(), uart_in_step, NULL);
    }
}

static int duty_permille(int right)
{
    uint8_t tccr1a = avr->data[A_TCCR1A];
    if (!(tccr1a & (1 << (right ? COM1B1 : COM1A1))))
        return 0;
    uint16_t top = (uint16_t)(avr->data[A_ICR1L] | (avr->data[A_ICR1H] << 8));
    uint16_t ocr = right ? (uint16_t)(avr->data[A_OCR1BL] | (avr->data[A_OCR1BH] << 8))
                         : (uint16_t)(avr->data[A_OCR1AL] | (avr->data[A_OCR1AH] << 8));
    uint32_t d = ((uint32_t)ocr + 1u) * 1000u / ((uint32_t)top + 1u);
    if (d > 1000)
        d = 1000;
    int forward = (avr->data[A_PORTC] >> (right ? 1 : 0)) & 1;
    return forward ? (int)d : -(int)d;
}

/* Sample the PWM state every 50 us of simulated time: the stop time is known to 50 us. */
static avr_cycle_count_t watch_pwm(avr_t *a, avr_cycle_count_t when, void *param)
{
    (void)param;
    int l = duty_permille(0), r = duty_permille(1);
    if ((duty_prev[0] || duty_prev[1]) && !l && !r)
        stop_cycle = a->cycle;
    if ((l || r) && (l != duty_prev[0] || r != duty_prev[1]))
        apply_cycle = a->cycle; /* a command changed a non-zero duty */
    duty_prev[0] = l;
    duty_prev[1] = r;
    return when + a->frequency / 20000u;
}

static void io_pty(void)
{
    uint8_t buf[4096];
    for (;;) {
        ssize_t n = read(master_fd, buf, sizeof buf);
        if (n <= 0)
            break;
        for (ssize_t i = 0; i < n && in_head - in_tail < sizeof in_ring; i++)
            in_ring[in_head++ % sizeof in_ring] = buf[i];
    }
    while (out_tail != out_head) {
        uint32_t start = out_tail % sizeof out_ring;
        uint32_t len = out_head - out_tail;
        if (len > sizeof out_ring - start)
            len = sizeof out_ring - start;
        ssize_t n = write(master_fd, out_ring + start, len);
        if (n <= 0)
            break; /* nobody reading, or the pty buffer is full: keep the bytes */
        out_tail += (uint32_t)n;
    }
    arm_uart_in();
}

static char line[512];
static size_t line_len;

static void command(char *s)
{
    int ch, i;
    long long counts;
    double v;
    if (sscanf(s, "adc %d %lf", &ch, &v) == 2 && ch >= 0 && ch < 8 && v >= 0) {
        adc_mv[ch] = (uint32_t)(v + 0.5);
        fprintf(ctl_out, "@ok t_us=%llu\n", (unsigned long long)cycles_to_us(avr->cycle));
    } else if (sscanf(s, "enc %d %lld %lf", &i, &counts, &v) == 3 && (i == 0 || i == 1) && v > 0) {
        struct encoder *e = &enc[i];
        if (e->seg_count == MAX_SEGMENTS) {
            fprintf(ctl_out, "@error too many queued pulse trains\n");
            fflush(ctl_out);
            return;
        }
        avr_cycle_count_t period = (avr_cycle_count_t)(avr->frequency / v);
        if (period < 1)
            period = 1;
        e->seg[(e->seg_head + e->seg_count) % MAX_SEGMENTS] = (struct segment){ counts, period };
        e->seg_count++;
        if (!e->armed && counts != 0) {
            e->armed = 1;
            avr_cycle_timer_register(avr, period, encoder_step, e);
        }
        fprintf(ctl_out, "@ok t_us=%llu\n", (unsigned long long)cycles_to_us(avr->cycle));
    } else if (strncmp(s, "get", 3) == 0) {
        fprintf(ctl_out,
                "@state t_us=%llu pwm=%d,%d enc=%lld,%lld pending=%lld,%lld last_cmd_us=%llu "
                "last_cmd_rx_us=%llu last_cmd_seq=%u apply_us=%llu stop_us=%llu cmds=%llu rx=%llu "
                "tx=%llu resets=%llu stack_used=%u stack_free=%u\n",
                (unsigned long long)cycles_to_us(avr->cycle), duty_permille(0), duty_permille(1),
                (long long)enc[0].injected, (long long)enc[1].injected, (long long)encoder_pending(&enc[0]),
                (long long)encoder_pending(&enc[1]), (unsigned long long)cycles_to_us(last_cmd_cycle),
                (unsigned long long)cycles_to_us(last_cmd_rx_cycle),
                last_cmd_seq, (unsigned long long)cycles_to_us(apply_cycle),
                (unsigned long long)cycles_to_us(stop_cycle),
                (unsigned long long)motor_cmds, (unsigned long long)rx_bytes,
                (unsigned long long)tx_bytes, (unsigned long long)resets,
                avr->ramend + 1u - ram_end_of_data - stack_free(), stack_free());
    } else if (strncmp(s, "quit", 4) == 0) {
        fprintf(ctl_out, "@bye\n");
        fflush(ctl_out);
        exit(0);
    } else {
        fprintf(ctl_out, "@error unknown command: %s\n", s);
    }
    fflush(ctl_out);
}

/* Returns 0 at end of input. */
static int io_stdin(void)
{
    char buf[512];
    ssize_t n = read(0, buf, sizeof buf);
    if (n == 0)
        return 0;
    if (n < 0)
        return errno == EAGAIN || errno == EINTR;
    for (ssize_t k = 0; k < n; k++) {
        if (buf[k] == '\n') {
            line[line_len] = 0;
            command(line);
            line_len = 0;
        } else if (line_len + 1 < sizeof line) {
            line[line_len++] = buf[k];
        }
    }
    return 1;
}

static uint64_t wall_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000u + (uint64_t)ts.tv_nsec / 1000u;
}

static void no_sleep(avr_t *a, avr_cycle_count_t how_long) { (void)a; (void)how_long; }

static void open_pty(void)
{
    master_fd = posix_openpt(O_RDWR | O_NOCTTY);
    if (master_fd < 0 || grantpt(master_fd) || unlockpt(master_fd)) {
        perror("harness: posix_openpt");
        exit(2);
    }
    const char *name = ptsname(master_fd);
    /* Keep one slave fd open ourselves so the master never sees a hang-up while the host
     * reconnects, and put the line in raw mode once for everyone. */
    slave_keep_fd = open(name, O_RDWR | O_NOCTTY);
    struct termios t;
    if (slave_keep_fd < 0 || tcgetattr(slave_keep_fd, &t)) {
        perror("harness: slave");
        exit(2);
    }
    cfmakeraw(&t);
    tcsetattr(slave_keep_fd, TCSANOW, &t);
    fcntl(master_fd, F_SETFL, fcntl(master_fd, F_GETFL) | O_NONBLOCK);
    fprintf(ctl_out, "@pty %s\n", name);
    fflush(ctl_out);
}

int main(int argc, char **argv)
{
    const char *mcu = "atmega128", *elf = NULL;
    uint32_t freq = 16000000, baud = 115200, mv = 1000;
    double speed = 1.0;
    for (int k = 1; k < argc; k++) {
        if (!strcmp(argv[k], "--mcu") && k + 1 < argc) mcu = argv[++k];
        else if (!strcmp(argv[k], "--freq") && k + 1 < argc) freq = (uint32_t)atol(argv[++k]);
        else if (!strcmp(argv[k], "--baud") && k + 1 < argc) baud = (uint32_t)atol(argv[++k]);
        else if (!strcmp(argv[k], "--speed") && k + 1 < argc) speed = atof(argv[++k]);
        else if (!strcmp(argv[k], "--mv") && k + 1 < argc) mv = (uint32_t)atol(argv[++k]);
        else elf = argv[k];
    }
    if (!elf) {
        fprintf(stderr, "usage: %s [--mcu atmega128] [--freq HZ] [--baud B] [--speed X] [--mv MV] firmware.elf\n", argv[0]);
        return 2;
    }
    /* Replies go to the real stdout; everything simavr prints goes to stderr. */
    int ctl_fd = dup(1);
    dup2(2, 1);
    ctl_out = fdopen(ctl_fd, "w");

    elf_firmware_t fw;
    memset(&fw, 0, sizeof fw);
    if (elf_read_firmware(elf, &fw)) {
        fprintf(stderr, "harness: cannot read %s\n", elf);
        return 2;
    }
    avr = avr_make_mcu_by_name(mcu);
    if (!avr) {
        fprintf(stderr, "harness: no simavr core %s\n", mcu);
        return 2;
    }
    avr_init(avr);
    avr_load_firmware(avr, &fw);
    avr->frequency = freq;
    /* Paint SRAM above the static data: avr_reset clears only the I/O space, and the C
     * start-up writes only .data and .bss, so every non-paint byte above them is stack. */
    ram_end_of_data = 0x100u + fw.datasize + fw.bsssize;
#if ELF_SYMBOLS
    for (uint32_t k = 0; k < fw.symbolcount; k++)
        if (!strcmp(fw.symbol[k]->symbol, "_end") || !strcmp(fw.symbol[k]->symbol, "__heap_start"))
            ram_end_of_data = fw.symbol[k]->addr & 0xFFFFu;
#endif
    for (uint32_t a = ram_end_of_data; a <= avr->ramend; a++)
        avr->data[a] = PAINT;
    core_reset = avr->reset;
    avr->reset = count_reset;
    avr->vcc = avr->avcc = avr->aref = 5000;
    avr->sleep = no_sleep; /* pacing is ours */
    avr->log = getenv("HARNESS_LOG") ? atoi(getenv("HARNESS_LOG")) : 1;

    for (int c = 0; c < 8; c++)
        adc_mv[c] = mv;
    adc_irq = avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, 0);
    avr_irq_register_notify(adc_irq + ADC_IRQ_OUT_TRIGGER, adc_trigger, NULL);

    uart_irq = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), 0);
    uint32_t flags = 0; /* no stdio echo, no poll-sleep */
    avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
    avr_irq_register_notify(uart_irq + UART_IRQ_OUTPUT, uart_out, NULL);
    avr_irq_register_notify(uart_irq + UART_IRQ_OUT_XON, uart_xon, NULL);
    avr_irq_register_notify(uart_irq + UART_IRQ_OUT_XOFF, uart_xoff_cb, NULL);
    cycles_per_byte = (avr_cycle_count_t)freq * 10u / baud; /* 8N1 = 10 bit times */

    for (int i = 0; i < 2; i++) {
        enc[i].a = avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('E'), IOPORT_IRQ_PIN4 + 2 * i);
        enc[i].b = avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('E'), IOPORT_IRQ_PIN5 + 2 * i);
        enc[i].phase = 0; /* 11: the idle level with pull-ups */
        avr_raise_irq(enc[i].a, 1);
        avr_raise_irq(enc[i].b, 1);
    }

    avr_cycle_timer_register(avr, freq / 20000u, watch_pwm, NULL);
    open_pty();
    fcntl(0, F_SETFL, fcntl(0, F_GETFL) | O_NONBLOCK);

    uint64_t wall0 = wall_us();
    int stdin_open = 1;
    for (;;) {
        /* run 200 us of simulated time, then service the pty, stdin and the pacing */
        avr_cycle_count_t until = avr->cycle + freq / 5000u;
        while (avr->cycle < until) {
            int state = avr_run(avr);
            if (state == cpu_Done || state == cpu_Crashed) {
                fprintf(ctl_out, "@crashed state=%d t_us=%llu\n", state,
                        (unsigned long long)cycles_to_us(avr->cycle));
                fflush(ctl_out);
                return 1;
            }
        }
        io_pty();
        if (stdin_open)
            stdin_open = io_stdin();
        if (!stdin_open)
            return 0; /* the controlling process went away */
        if (speed > 0) {
            uint64_t sim = cycles_to_us(avr->cycle);
            uint64_t wall = (uint64_t)((double)(wall_us() - wall0) * speed);
            if (sim > wall + 1000) {
                struct pollfd p[2] = { { .fd = master_fd, .events = POLLIN }, { .fd = 0, .events = POLLIN } };
                int ms = (int)((sim - wall) / 1000 / speed);
                poll(p, 2, ms > 5 ? 5 : ms);
            }
        }
    }
}
