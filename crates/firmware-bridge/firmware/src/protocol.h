/* protocol.h - wire constants of the cornerbot board protocol, version 1 (PROTOCOL.md).
 * Must match crates/firmware-bridge/src/message.rs byte for byte. */
#ifndef CORNERBOT_PROTOCOL_H
#define CORNERBOT_PROTOCOL_H

#define PROTOCOL_VERSION     1u

/* Message types: board -> host high bit clear, host -> board high bit set. */
#define MSG_HELLO            0x01u
#define MSG_SENSOR           0x02u
#define MSG_STATUS           0x03u
#define MSG_CONNECT          0x81u
#define MSG_MOTOR            0x82u
#define MSG_HEARTBEAT        0x83u
#define MSG_STOP             0x84u
#define MSG_STATUS_REQUEST   0x85u

/* Payload lengths (type byte and CRC excluded). */
#define LEN_HELLO            19u
#define LEN_SENSOR           35u
#define LEN_STATUS           30u
#define LEN_CONNECT_MIN      1u
#define LEN_MOTOR            8u
#define LEN_HEARTBEAT        4u
#define LEN_STOP             4u
#define LEN_STATUS_REQUEST   0u

/* Hello reasons. */
#define HELLO_BEACON         0u
#define HELLO_ACCEPTED       1u
#define HELLO_REJECTED       2u

/* Sensor flags. */
#define FLAG_MOTORS_ACTIVE   0x01u
#define FLAG_WATCHDOG_STOP   0x02u

/* Status last_error codes. */
#define ERR_NONE             0u
#define ERR_VERSION          1u
#define ERR_LENGTH           2u
#define ERR_TYPE             3u
#define ERR_CRC              4u
#define ERR_FRAMING          5u
#define ERR_OVERRUN          6u

/* Largest stuffed frame accepted between delimiters. */
#define MAX_ENCODED_FRAME    64u

#endif
