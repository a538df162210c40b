/* link.c - board side of the cornerbot protocol v1: deframing, sessions, beacons, the 20 ms
 * frame schedule and the 1 s status. Mirrors crates/firmware-bridge/src/board.rs; the
 * 200 ms motor-command watchdog itself runs in the 1 kHz tick interrupt (main.c) so that a
 * stuck main loop cannot keep the motors running. */
#include <string.h>
#include "link.h"
#include "hw.h"
#include "protocol.h"
#include "cobs.h"
#include "crc32.h"

static struct {
    /* receiver */
    uint8_t rx[MAX_ENCODED_FRAME];
    uint8_t rx_len;
    uint8_t rx_overflow;
    /* session */
    uint8_t session;
    uint32_t last_host_ms;
    uint32_t next_frame_ms;
    uint32_t next_beacon_ms;
    uint32_t next_status_ms;
    uint8_t status_requested;
    uint32_t seq;
    uint32_t applied_cmd_seq;
    /* identity */
    uint16_t boot_count;
    uint8_t reset_cause;
    /* counters (StatusMsg) */
    uint32_t frames_sent, commands_received, crc_errors, malformed;
    uint16_t rx_overruns, sessions;
    uint8_t last_error;
} L;

/* ---- little-endian writers ---- */
static uint8_t *put8(uint8_t *p, uint8_t v) { *p++ = v; return p; }
static uint8_t *put16(uint8_t *p, uint16_t v) { *p++ = (uint8_t)v; *p++ = (uint8_t)(v >> 8); return p; }
static uint8_t *put32(uint8_t *p, uint32_t v)
{
    for (uint8_t i = 0; i < 4; i++) { *p++ = (uint8_t)v; v >>= 8; }
    return p;
}
static uint8_t *put64(uint8_t *p, uint64_t v)
{
    for (uint8_t i = 0; i < 8; i++) { *p++ = (uint8_t)v; v >>= 8; }
    return p;
}
static uint16_t get16(const uint8_t *p) { return (uint16_t)p[0] | ((uint16_t)p[1] << 8); }
static uint32_t get32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

/* Append the CRC to body[0..len), stuff, delimit, queue. */
static void send_body(uint8_t *body, uint8_t len)
{
    uint8_t out[MAX_ENCODED_FRAME + 1];
    put32(body + len, crc32(body, len));
    uint8_t n = (uint8_t)cobs_encode(body, (size_t)len + 4u, out);
    out[n++] = 0x00;
    hw_tx(out, n); /* a full transmit queue drops the frame: the host sees a sequence gap */
}

static void send_hello(uint8_t reason)
{
    uint8_t b[1 + LEN_HELLO + 4];
    uint8_t *p = b;
    p = put8(p, MSG_HELLO);
    p = put8(p, PROTOCOL_VERSION);
    p = put8(p, reason);
    p = put16(p, FIRMWARE_VERSION);
    p = put8(p, NUM_RANGERS);
    p = put8(p, 2);
    p = put8(p, ADC_BITS);
    p = put16(p, ADC_REF_MV);
    p = put16(p, ENC_COUNTS_PER_REV);
    p = put8(p, FRAME_PERIOD_MS);
    p = put16(p, COMMAND_TIMEOUT_MS);
    p = put16(p, SESSION_TIMEOUT_MS);
    p = put16(p, L.boot_count);
    p = put8(p, L.reset_cause);
    send_body(b, (uint8_t)(p - b));
}

static void send_status(uint32_t now_ms)
{
    uint8_t b[1 + LEN_STATUS + 4];
    uint8_t *p = b;
    p = put8(p, MSG_STATUS);
    p = put32(p, now_ms);
    p = put32(p, L.frames_sent);
    p = put32(p, L.commands_received);
    p = put32(p, L.crc_errors);
    p = put32(p, L.malformed);
    p = put16(p, L.rx_overruns);
    p = put16(p, hw_watchdog_stops());
    p = put16(p, L.sessions);
    p = put16(p, L.boot_count);
    p = put8(p, L.reset_cause);
    p = put8(p, L.last_error);
    send_body(b, (uint8_t)(p - b));
}

static void send_sensor(void)
{
    uint16_t ranges[NUM_RANGERS];
    int32_t enc[2];
    uint64_t t = hw_micros();
    hw_sample(ranges, enc);
    uint8_t flags = 0;
    if (hw_motors_active())
        flags |= FLAG_MOTORS_ACTIVE;
    if (hw_watchdog_stopped())
        flags |= FLAG_WATCHDOG_STOP;

    uint8_t b[1 + LEN_SENSOR + 4];
    uint8_t *p = b;
    p = put8(p, MSG_SENSOR);
    p = put32(p, L.seq);
    p = put64(p, t);
    for (uint8_t i = 0; i < NUM_RANGERS; i++)
        p = put16(p, ranges[i]);
    p = put32(p, (uint32_t)enc[0]);
    p = put32(p, (uint32_t)enc[1]);
    p = put32(p, L.applied_cmd_seq);
    p = put8(p, flags);
    send_body(b, (uint8_t)(p - b));
    L.seq++;
    L.frames_sent++;
}

void link_init(uint16_t boot_count, uint8_t reset_cause)
{
    memset(&L, 0, sizeof L);
    L.boot_count = boot_count;
    L.reset_cause = reset_cause;
    static const uint8_t delimiter = 0x00; /* flush whatever the host had half-received */
    hw_tx(&delimiter, 1);
}

void link_note_rx_error(void)
{
    L.rx_overruns++;
    L.last_error = ERR_OVERRUN;
}

static void reject(uint8_t code)
{
    if (code == ERR_CRC)
        L.crc_errors++;
    else
        L.malformed++;
    L.last_error = code;
}

static void handle(const uint8_t *body, uint8_t len, uint32_t now_ms)
{
    uint8_t type = body[0];
    const uint8_t *pl = body + 1;
    uint8_t n = (uint8_t)(len - 1);
    switch (type) {
    case MSG_CONNECT:
        if (n < LEN_CONNECT_MIN) { reject(ERR_LENGTH); return; }
        if (pl[0] != PROTOCOL_VERSION) {
            L.last_error = ERR_VERSION;
            send_hello(HELLO_REJECTED);
            return;
        }
        if (!L.session) {
            L.session = 1;
            L.sessions++;
            L.next_frame_ms = now_ms;
            L.next_status_ms = now_ms;
        }
        L.last_host_ms = now_ms;
        send_hello(HELLO_ACCEPTED);
        return;
    case MSG_MOTOR:
        if (n != LEN_MOTOR) { reject(ERR_LENGTH); return; }
        if (!L.session)
            return; /* the host has not proven it speaks our version */
        L.last_host_ms = now_ms;
        L.applied_cmd_seq = get32(pl);
        L.commands_received++;
        hw_motor_command((int16_t)get16(pl + 4), (int16_t)get16(pl + 6), now_ms);
        return;
    case MSG_HEARTBEAT:
        if (n != LEN_HEARTBEAT) { reject(ERR_LENGTH); return; }
        if (L.session)
            L.last_host_ms = now_ms;
        return;
    case MSG_STOP: /* honoured in every state: it can only make things safer */
        if (n != LEN_STOP) { reject(ERR_LENGTH); return; }
        hw_motor_stop();
        L.applied_cmd_seq = get32(pl);
        if (L.session)
            L.last_host_ms = now_ms;
        return;
    case MSG_STATUS_REQUEST:
        if (n != LEN_STATUS_REQUEST) { reject(ERR_LENGTH); return; }
        L.status_requested = 1;
        if (L.session)
            L.last_host_ms = now_ms;
        return;
    case MSG_HELLO:
    case MSG_SENSOR:
    case MSG_STATUS:
        return; /* our own messages echoed back: ignore (board.rs does the same) */
    default:
        reject(ERR_TYPE);
        return;
    }
}

void link_rx_byte(uint8_t byte, uint32_t now_ms)
{
    if (byte != 0x00) {
        if (L.rx_len < MAX_ENCODED_FRAME)
            L.rx[L.rx_len++] = byte;
        else
            L.rx_overflow = 1;
        return;
    }
    /* delimiter: decide on the frame, then start afresh (resynchronisation) */
    uint8_t len = L.rx_len, overflow = L.rx_overflow;
    L.rx_len = 0;
    L.rx_overflow = 0;
    if (overflow) { reject(ERR_FRAMING); return; }
    if (len == 0)
        return; /* empty frame: a flush, not an error */
    uint8_t body[MAX_ENCODED_FRAME];
    int n = cobs_decode(L.rx, len, body);
    if (n < 5) { reject(ERR_FRAMING); return; }
    uint8_t dlen = (uint8_t)(n - 4);
    if (crc32(body, dlen) != get32(body + dlen)) { reject(ERR_CRC); return; }
    handle(body, dlen, now_ms);
}

void link_step(uint32_t now_ms)
{
    if (L.session && (uint32_t)(now_ms - L.last_host_ms) >= SESSION_TIMEOUT_MS) {
        L.session = 0;
        hw_motor_stop();
        L.next_beacon_ms = now_ms;
    }
    if (!L.session) {
        if ((int32_t)(now_ms - L.next_beacon_ms) >= 0) {
            send_hello(HELLO_BEACON);
            L.next_beacon_ms = now_ms + BEACON_PERIOD_MS;
        }
    } else {
        if ((int32_t)(now_ms - L.next_frame_ms) >= 0) {
            send_sensor();
            L.next_frame_ms += FRAME_PERIOD_MS;
            if ((int32_t)(now_ms - L.next_frame_ms) >= 0)
                L.next_frame_ms = now_ms + FRAME_PERIOD_MS; /* fell behind: never burst */
        }
        if ((int32_t)(now_ms - L.next_status_ms) >= 0) {
            L.status_requested = 1;
            L.next_status_ms = now_ms + STATUS_PERIOD_MS;
        }
    }
    if (L.status_requested) {
        L.status_requested = 0;
        send_status(now_ms);
    }
}
