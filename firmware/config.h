/* Firmware-wide constants: version, timing and safety limits (units in names). */
#ifndef BOTSON_CONFIG_H
#define BOTSON_CONFIG_H

#define FW_VERSION "1.1.1"
#define PROTO_VERSION 2
#define PROTO_VERSION_TEXT "2"     /* the same, for flash strings */
#define SERIAL_BAUD 115200UL

#define LINE_MAX_CHARS 64          /* longer lines: ERR line too long */
#define MAX_SPEED_DEG_PER_S 300    /* no joint moves faster */
#define MOTION_TICK_MS 5           /* servos are stepped this often */
#define DETACH_IDLE_MS 2000        /* idle at rest this long: no pulses */
#define STREAM_WATCHDOG_MS 500     /* no KF for this long: back to rest */
#define STREAM_QUEUE_DEPTH 8
#define POSE_MAX_MS 10000
#define TRIM_MAX_DEG 30
#define REST_MOVE_MS 400           /* longest move to rest (REST, watchdog); a gesture's own start */
#define REST_DEG_PER_S 150         /* a move to rest lasts what its farthest joint needs at this */
#define REST_MIN_MS 20
#define NECK_JOINT 6               /* the joint NECK moves */

#endif
