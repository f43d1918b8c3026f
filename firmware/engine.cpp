/* The body's state machine: who may interrupt whom, the stream queue, watchdog, detach. */
#include <Arduino.h>

#include "config.h"
#include "engine.h"
#include "motion.h"
#include "player.h"
#include "protocol.h"
#include "servo_driver.h"
#include "servo_pins.h"

/* What the body is doing. RESTING is reported as `pose` (a move that ends in DONE rest). */
enum State { ST_IDLE, ST_GESTURE, ST_POSE, ST_STREAM, ST_RESTING, ST_NECK };

/* One queued stream keyframe. */
struct StreamFrame {
  uint16_t ms;
  int16_t deg[JOINT_COUNT];
};

static const int16_t REST_POSE[JOINT_COUNT] = {REST_DEG, REST_DEG, REST_DEG, REST_DEG, REST_DEG, REST_DEG, REST_DEG};

static State state;
static StreamFrame queue[STREAM_QUEUE_DEPTH];
static uint8_t queue_head, queue_len;
static bool stream_ended;
static uint32_t last_kf_ms, idle_at_rest_since_ms, last_tick_ms;

static void set_moving(State next) {
  state = next;
  servo_attach_all(true);
}

void engine_begin(uint32_t now_ms) {
  motion_begin(now_ms);
  state = ST_IDLE;
  queue_head = queue_len = 0;
  idle_at_rest_since_ms = last_tick_ms = now_ms;
  servo_attach_all(true);
}

bool engine_play(uint8_t gesture, uint16_t seed, uint16_t *planned_ms) {
  if (state == ST_GESTURE || state == ST_POSE || state == ST_STREAM) return false;
  set_moving(ST_GESTURE);
  *planned_ms = player_start(gesture, seed);
  return true;
}

bool engine_pose(uint16_t duration_ms, const int16_t deg[], uint32_t now_ms) {
  if (state == ST_GESTURE || state == ST_STREAM) return false;
  set_moving(ST_POSE);
  motion_move_to(deg, duration_ms, now_ms);
  return true;
}

static void start_next_frame(uint32_t now_ms) {
  StreamFrame &f = queue[queue_head];
  motion_move_to(f.deg, f.ms, now_ms);
  queue_head = (queue_head + 1) % STREAM_QUEUE_DEPTH;
  queue_len--;
}

bool engine_kf(uint16_t duration_ms, const int16_t deg[], uint32_t now_ms) {
  if (state == ST_STREAM) last_kf_ms = now_ms;
  if (state == ST_GESTURE || state == ST_POSE) return false;
  if (state == ST_STREAM && (queue_len >= STREAM_QUEUE_DEPTH || stream_ended)) return false;
  StreamFrame &f = queue[(queue_head + queue_len) % STREAM_QUEUE_DEPTH];
  f.ms = duration_ms;
  for (uint8_t j = 0; j < JOINT_COUNT; j++) f.deg[j] = deg[j];
  queue_len++;
  if (state != ST_STREAM) {
    set_moving(ST_STREAM);
    stream_ended = false;
    last_kf_ms = now_ms;
    start_next_frame(now_ms);
  }
  return true;
}

bool engine_kf_end(uint32_t now_ms) {
  if (state != ST_STREAM || stream_ended) return false;
  stream_ended = true;
  last_kf_ms = now_ms;
  return true;
}

/* The neck alone (head tracking): the other joints hold; a new NECK replaces the last; no DONE. */
bool engine_neck(uint16_t duration_ms, int16_t neck_deg, uint32_t now_ms) {
  if (state != ST_IDLE && state != ST_NECK) return false;
  int16_t deg[JOINT_COUNT];
  for (uint8_t j = 0; j < JOINT_COUNT; j++) deg[j] = motion_target_deg(j);
  deg[NECK_JOINT] = neck_deg;
  set_moving(ST_NECK);
  motion_move_to(deg, duration_ms, now_ms);
  return true;
}

/* A move to rest lasts what its farthest joint needs at REST_DEG_PER_S, within REST_MIN_MS..REST_MOVE_MS:
   a gesture cut a few degrees from rest (the voice ended) is back at once; from far it still eases in. */
static uint16_t rest_move_ms() {
  uint16_t farthest_deg = 0;
  for (uint8_t j = 0; j < JOINT_COUNT; j++) {
    int16_t off_deg = (int16_t)motion_angle_deg(j) - REST_DEG;
    uint16_t distance_deg = (uint16_t)(off_deg < 0 ? -off_deg : off_deg);
    if (distance_deg > farthest_deg) farthest_deg = distance_deg;
  }
  uint32_t ms = (uint32_t)farthest_deg * 1000UL / REST_DEG_PER_S;
  if (ms < REST_MIN_MS) ms = REST_MIN_MS;
  return ms > REST_MOVE_MS ? REST_MOVE_MS : (uint16_t)ms;
}

void engine_rest(uint32_t now_ms) {
  queue_len = 0;
  set_moving(ST_RESTING);
  motion_move_to(REST_POSE, rest_move_ms(), now_ms);
}

void engine_stop() {
  queue_len = 0;
  motion_hold();
  state = ST_IDLE;
}

static void finish_stream_step(uint32_t now_ms, bool reached) {
  if (!stream_ended && now_ms - last_kf_ms > STREAM_WATCHDOG_MS) {
    reply(F("ERR watchdog"));
    engine_rest(now_ms);
    return;
  }
  if (!reached) return;
  if (queue_len > 0) {
    start_next_frame(now_ms);
  } else if (stream_ended) {
    state = ST_IDLE;
    reply(F("DONE stream"));
  }
}

static void advance(uint32_t now_ms, bool reached) {
  switch (state) {
    case ST_GESTURE:
      if (player_tick(now_ms, reached)) {
        state = ST_IDLE;
        reply(F("DONE "), player_name());
      }
      break;
    case ST_POSE:
      if (reached) state = ST_IDLE, reply(F("DONE pose"));
      break;
    case ST_RESTING:
      if (reached) state = ST_IDLE, reply(F("DONE rest"));
      break;
    case ST_NECK:
      if (reached) state = ST_IDLE;
      break;
    case ST_STREAM:
      finish_stream_step(now_ms, reached);
      break;
    case ST_IDLE:
      break;
  }
}

static void detach_when_idle(uint32_t now_ms) {
  if (state != ST_IDLE || !motion_at_rest()) {
    idle_at_rest_since_ms = now_ms;
  } else if (servo_attached() && now_ms - idle_at_rest_since_ms >= DETACH_IDLE_MS) {
    servo_attach_all(false);
  }
}

void engine_tick(uint32_t now_ms) {
  if (now_ms - last_tick_ms < MOTION_TICK_MS) return;
  last_tick_ms = now_ms;
  bool reached = motion_step(now_ms);
  advance(now_ms, reached);
  detach_when_idle(now_ms);
}

const char *engine_state_name() {
  switch (state) {
    case ST_GESTURE: return "gesture";
    case ST_POSE: case ST_RESTING: return "pose";
    case ST_STREAM: return "stream";
    case ST_NECK: return "neck";
    default: return "idle";
  }
}
