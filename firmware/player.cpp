/* Gesture playback from the tables in gestures.h; see player.h.
 *
 * The same algorithm as the host's botson/body/table.py (draw, expand), line
 * for line, so a seed plays the same keyframes on the board and in the
 * simulated body: xorshift32 seeded from the 16-bit seed; amplitude %, timing %
 * and side drawn in that order, then one cycle count per repeat block; angles
 * 90 + round(offset_ddeg * amp_pct / 1000); time scaled on the running total;
 * a frame faster than GESTURE_SPEED_DEG_PER_S
 * (90 % of the speed limit) lengthened. Each frame starts when the
 * previous one was due (not when a 5 ms tick noticed it), so ticks never add up.
 */
#include <Arduino.h>
#include <string.h>

#include "config.h"
#include "gestures.h"
#include "motion.h"
#include "player.h"

/* Where a play is: moving to rest first, then the keyframes. */
enum Phase { PH_PRE_REST, PH_FRAMES };

/* A position in the play's frame sequence, with the pose and time reached so far. */
struct Cursor {
  uint8_t frame, repeat, cycle;
  uint32_t nominal_ms, scaled_ms;
  int16_t pose[JOINT_COUNT];
};

static const int16_t REST_POSE[JOINT_COUNT] = {REST_DEG, REST_DEG, REST_DEG, REST_DEG, REST_DEG, REST_DEG, REST_DEG};
static const uint8_t MIRROR_OF[JOINT_COUNT] = {1, 0, 3, 2, 5, 4, 6};

static const Gesture *gesture;
static Phase phase;
static Cursor cursor;
static uint8_t amp_pct, time_pct;
static uint8_t cycles[GESTURE_MAX_REPEATS];
static bool mirrored;
static uint32_t next_start_ms;

static uint32_t rng_state;

static uint16_t rng_next() {
  rng_state ^= rng_state << 13;
  rng_state ^= rng_state >> 17;
  rng_state ^= rng_state << 5;
  return (uint16_t)(rng_state >> 8);
}

static uint8_t rng_between(uint8_t low, uint8_t high) { return low + rng_next() % (high - low + 1); }

static Repeat repeat_at(uint8_t r) {
  Repeat rep;
  memcpy_P(&rep, &gesture->repeats[r], sizeof(rep));
  return rep;
}

/* This seed's draws, in the host's order: amplitude, timing, side, cycles per repeat block. */
static void randomize(uint16_t seed) {
  rng_state = (uint32_t)seed * 2654435761UL + 0x9E3779B9UL;
  for (uint8_t i = 0; i < 4; i++) rng_next();
  amp_pct = rng_between(gesture->amp_pct_min, gesture->amp_pct_max);
  time_pct = rng_between(gesture->time_pct_min, gesture->time_pct_max);
  mirrored = (rng_next() & 1) && gesture->mirror;
  for (uint8_t r = 0; r < gesture->repeat_count && r < GESTURE_MAX_REPEATS; r++) {
    Repeat rep = repeat_at(r);
    cycles[r] = rng_between(rep.cycles_min, rep.cycles_max);
  }
}

/* a / b rounded half away from zero (b > 0). */
static int32_t div_round(int32_t a, int32_t b) { return a >= 0 ? (a + b / 2) / b : -((-a + b / 2) / b); }

/* The offset of joint j on this play's side (mirrored: partner's offset, reflected). */
static int16_t sided(const int16_t offsets[], uint8_t j) { return mirrored ? -offsets[MIRROR_OF[j]] : offsets[j]; }

static void cursor_begin(Cursor &c) {
  c.frame = c.repeat = c.cycle = 0;
  c.nominal_ms = c.scaled_ms = 0;
  for (uint8_t j = 0; j < JOINT_COUNT; j++) c.pose[j] = REST_DEG;
}

/* Step past frame c.frame, going back to a block's start while it has cycles left. */
static void cursor_advance(Cursor &c) {
  c.frame++;
  if (c.repeat >= gesture->repeat_count) return;
  Repeat rep = repeat_at(c.repeat);
  if (c.frame != rep.first + rep.count) return;
  if (++c.cycle < cycles[c.repeat]) {
    c.frame = rep.first;
  } else {
    c.cycle = 0;
    c.repeat++;
  }
}

/* The next keyframe of this play into c.pose, its duration into *ms; false once the table is done. */
static bool cursor_next(Cursor &c, uint16_t *ms) {
  if (c.frame >= gesture->frame_count) return false;
  Keyframe kf;
  memcpy_P(&kf, &gesture->frames[c.frame], sizeof(kf));
  cursor_advance(c);
  c.nominal_ms += kf.ms;
  uint32_t end_ms = (c.nominal_ms * time_pct + 50) / 100;
  uint16_t span_ms = (uint16_t)(end_ms - c.scaled_ms);
  c.scaled_ms = end_ms;
  int16_t largest_deg = 0;
  for (uint8_t j = 0; j < JOINT_COUNT; j++) {
    int16_t angle = REST_DEG + (int16_t)div_round((int32_t)sided(kf.offset_ddeg, j) * amp_pct, 1000);
    int16_t moved = angle > c.pose[j] ? angle - c.pose[j] : c.pose[j] - angle;
    if (moved > largest_deg) largest_deg = moved;
    c.pose[j] = angle;
  }
  uint16_t fastest_ms = (uint16_t)(((uint32_t)largest_deg * 1000 + GESTURE_SPEED_DEG_PER_S - 1) / GESTURE_SPEED_DEG_PER_S);
  *ms = span_ms > fastest_ms ? span_ms : fastest_ms;
  return true;
}

/* Start the next frame at the time the previous one was due; false once the table is done. */
static bool start_next_frame() {
  uint16_t ms;
  if (!cursor_next(cursor, &ms)) return false;
  motion_move_to(cursor.pose, ms, next_start_ms);
  next_start_ms += ms;
  return true;
}

static uint16_t planned_ms() {
  Cursor c;
  cursor_begin(c);
  uint32_t total = 0;
  uint16_t ms;
  while (cursor_next(c, &ms)) total += ms;
  return (uint16_t)total;
}

static void begin_body(uint32_t now_ms) {
  phase = PH_FRAMES;
  cursor_begin(cursor);
  next_start_ms = now_ms;
  start_next_frame();
}

/* The plan is computed first (it walks every frame: about 17 ms of 32-bit divisions for the
 * dance), and the play's clock starts after it, so the first frame doesn't begin in the past
 * and jump to catch up. */
uint16_t player_start(uint8_t g, uint16_t seed) {
  gesture = &GESTURES[g];
  randomize(seed);
  uint16_t total_ms = planned_ms();
  uint32_t start_ms = millis();
  if (motion_at_rest()) {
    begin_body(start_ms);
  } else {
    phase = PH_PRE_REST;
    motion_move_to(REST_POSE, REST_MOVE_MS, start_ms);
  }
  return total_ms;
}

bool player_tick(uint32_t now_ms, bool reached) {
  if (!reached) return false;
  if (phase == PH_PRE_REST) {
    begin_body(now_ms);
    return false;
  }
  return !start_next_frame();
}

const char *player_name() { return gesture ? gesture->name : ""; }

int8_t player_find(const char *name) {
  for (uint8_t g = 0; g < GESTURE_COUNT; g++)
    if (!strcmp(name, GESTURES[g].name)) return (int8_t)g;
  return -1;
}

const char *player_gesture_name(uint8_t g) { return g < GESTURE_COUNT ? GESTURES[g].name : ""; }
