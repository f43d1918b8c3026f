/* Gesture playback from the tables in gestures.h; see player.h. */
#include <math.h>
#include <string.h>

#include "config.h"
#include "gestures.h"
#include "motion.h"
#include "player.h"

/* Where a play is: moving to rest first, keyframes, oscillating, settling back. */
enum Phase { PH_PRE_REST, PH_FRAMES, PH_OSC, PH_SETTLE };

static const int16_t REST_POSE[JOINT_COUNT] = {REST_DEG, REST_DEG, REST_DEG, REST_DEG, REST_DEG, REST_DEG, REST_DEG};
static const uint8_t MIRROR_OF[JOINT_COUNT] = {1, 0, 3, 2, 5, 4, 6};

static const Gesture *gesture;
static Phase phase;
static uint8_t frame_index;
static uint8_t amp_pct, time_pct;
static bool mirrored;
static uint32_t osc_start_ms;

static uint32_t rng_state;

static uint16_t rng_next() {
  rng_state ^= rng_state << 13;
  rng_state ^= rng_state >> 17;
  rng_state ^= rng_state << 5;
  return (uint16_t)(rng_state >> 8);
}

static void randomize(uint16_t seed) {
  rng_state = (uint32_t)seed * 2654435761UL + 0x9E3779B9UL;
  for (uint8_t i = 0; i < 4; i++) rng_next();
  amp_pct = 70 + rng_next() % 31;
  time_pct = 85 + rng_next() % 31;
  mirrored = rng_next() & 1;
}

/* The offset of joint j on this play's side (mirrored: partner's offset, reflected). */
static int16_t sided(const int8_t offsets[], uint8_t j) {
  if (!mirrored) return offsets[j];
  uint8_t partner = MIRROR_OF[j];
  return partner == j ? -offsets[j] : -offsets[partner];
}

static uint16_t scaled_ms(uint16_t ms) { return (uint16_t)((uint32_t)ms * time_pct / 100); }

static void start_frame(uint32_t now_ms) {
  Keyframe kf;
  memcpy_P(&kf, &gesture->frames[frame_index], sizeof(kf));
  int16_t pose[JOINT_COUNT];
  for (uint8_t j = 0; j < JOINT_COUNT; j++) pose[j] = REST_DEG + sided(kf.offset_deg, j) * amp_pct / 100;
  motion_move_to(pose, scaled_ms(kf.ms), now_ms);
}

static uint16_t planned_ms() {
  if (gesture->oscillators) return (uint16_t)scaled_ms(gesture->period_ms) * gesture->cycles;
  uint32_t total = 0;
  for (uint8_t i = 0; i < gesture->frame_count; i++) total += scaled_ms(pgm_read_word(&gesture->frames[i].ms));
  return (uint16_t)total;
}

static void begin_body(uint32_t now_ms) {
  if (gesture->oscillators) {
    phase = PH_OSC;
    osc_start_ms = now_ms;
  } else {
    phase = PH_FRAMES;
    frame_index = 0;
    start_frame(now_ms);
  }
}

uint16_t player_start(uint8_t g, uint16_t seed, uint32_t now_ms) {
  gesture = &GESTURES[g];
  randomize(seed);
  if (motion_at_rest()) {
    begin_body(now_ms);
  } else {
    phase = PH_PRE_REST;
    motion_move_to(REST_POSE, REST_MOVE_MS, now_ms);
  }
  return planned_ms();
}

/* Oscillator targets at time t: an envelope ramps in and out over one period. */
static void track_oscillators(uint32_t t_ms, uint16_t period_ms, uint32_t total_ms) {
  uint32_t edge = t_ms < total_ms - t_ms ? t_ms : total_ms - t_ms;
  float env = edge >= period_ms ? 1.0f : (float)edge / period_ms;
  float turn = 2.0f * (float)M_PI * (float)(t_ms % period_ms) / period_ms;
  int8_t amps[JOINT_COUNT], offsets[JOINT_COUNT];
  int16_t phases[JOINT_COUNT], target[JOINT_COUNT];
  for (uint8_t j = 0; j < JOINT_COUNT; j++) {
    Oscillator osc;
    memcpy_P(&osc, &gesture->oscillators[j], sizeof(osc));
    amps[j] = osc.amp_deg, offsets[j] = osc.offset_deg, phases[j] = osc.phase_deg;
  }
  for (uint8_t j = 0; j < JOINT_COUNT; j++) {
    uint8_t src = mirrored ? MIRROR_OF[j] : j;
    float sign = mirrored ? -1.0f : 1.0f;
    float wave = offsets[src] + amps[src] * sinf(turn + phases[src] * (float)M_PI / 180.0f);
    target[j] = (int16_t)(REST_DEG * 100 + sign * env * wave * amp_pct);
  }
  motion_track(target);
}

static bool tick_oscillators(uint32_t now_ms) {
  uint16_t period_ms = scaled_ms(gesture->period_ms);
  uint32_t total_ms = (uint32_t)period_ms * gesture->cycles;
  uint32_t t_ms = now_ms - osc_start_ms;
  if (t_ms >= total_ms) {
    phase = PH_SETTLE;
    motion_move_to(REST_POSE, 0, now_ms);
    return false;
  }
  track_oscillators(t_ms, period_ms, total_ms);
  return false;
}

bool player_tick(uint32_t now_ms, bool reached) {
  switch (phase) {
    case PH_PRE_REST:
      if (reached) begin_body(now_ms);
      return false;
    case PH_FRAMES:
      if (!reached) return false;
      if (++frame_index >= gesture->frame_count) return true;
      start_frame(now_ms);
      return false;
    case PH_OSC:
      return tick_oscillators(now_ms);
    case PH_SETTLE:
      return reached;
  }
  return false;
}

const char *player_name() { return gesture ? gesture->name : ""; }

int8_t player_find(const char *name) {
  for (uint8_t g = 0; g < GESTURE_COUNT; g++)
    if (!strcmp(name, GESTURES[g].name)) return (int8_t)g;
  return -1;
}

const char *player_gesture_name(uint8_t g) { return g < GESTURE_COUNT ? GESTURES[g].name : ""; }
