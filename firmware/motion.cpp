/* Linear moves with a per-joint speed limit; see motion.h. */
#include "config.h"
#include "motion.h"
#include "servo_driver.h"
#include "servo_pins.h"
#include "trims.h"

static const int16_t CDEG = 100;
static const int16_t MAX_CDEG_PER_MS = MAX_SPEED_DEG_PER_S * CDEG / 1000;

static int16_t current_cdeg[JOINT_COUNT];
static int16_t from_cdeg[JOINT_COUNT];
static int16_t to_cdeg[JOINT_COUNT];
static uint32_t start_ms;
static uint16_t span_ms;
static uint32_t last_step_ms;

static int16_t clamp_cdeg(uint8_t j, int32_t cdeg) {
  int32_t lo = (int32_t)JOINT_MIN_DEG[j] * CDEG, hi = (int32_t)JOINT_MAX_DEG[j] * CDEG;
  return (int16_t)(cdeg < lo ? lo : (cdeg > hi ? hi : cdeg));
}

static uint16_t pulse_us_of(uint8_t j) {
  int32_t cdeg = clamp_cdeg(j, (int32_t)current_cdeg[j] + (int32_t)trims_get(j) * CDEG);
  return (uint16_t)(MIN_PULSE_US + (cdeg * 2000L + 9000L) / 18000L);
}

void motion_refresh_pulses() {
  for (uint8_t j = 0; j < JOINT_COUNT; j++) servo_write_us(j, pulse_us_of(j));
}

void motion_begin(uint32_t now_ms) {
  for (uint8_t j = 0; j < JOINT_COUNT; j++) current_cdeg[j] = from_cdeg[j] = to_cdeg[j] = REST_DEG * CDEG;
  start_ms = last_step_ms = now_ms;
  span_ms = 0;
  motion_refresh_pulses();
}

void motion_move_to(const int16_t target_deg[], uint16_t duration_ms, uint32_t now_ms) {
  for (uint8_t j = 0; j < JOINT_COUNT; j++) {
    from_cdeg[j] = current_cdeg[j];
    to_cdeg[j] = clamp_cdeg(j, (int32_t)target_deg[j] * CDEG);
  }
  start_ms = now_ms;
  span_ms = duration_ms;
}

void motion_hold() {
  for (uint8_t j = 0; j < JOINT_COUNT; j++) from_cdeg[j] = to_cdeg[j] = current_cdeg[j];
  span_ms = 0;
}

static int16_t planned_cdeg(uint8_t j, uint32_t elapsed_ms) {
  if (elapsed_ms >= span_ms) return to_cdeg[j];
  int32_t delta = (int32_t)to_cdeg[j] - from_cdeg[j];
  return (int16_t)(from_cdeg[j] + delta * (int32_t)elapsed_ms / (int32_t)span_ms);
}

bool motion_step(uint32_t now_ms) {
  uint32_t dt_ms = now_ms - last_step_ms;
  last_step_ms = now_ms;
  int32_t max_step = (int32_t)MAX_CDEG_PER_MS * (int32_t)(dt_ms > 100 ? 100 : dt_ms);
  bool reached = true;
  for (uint8_t j = 0; j < JOINT_COUNT; j++) {
    int32_t step = (int32_t)planned_cdeg(j, now_ms - start_ms) - current_cdeg[j];
    if (step > max_step) step = max_step;
    if (step < -max_step) step = -max_step;
    current_cdeg[j] = (int16_t)(current_cdeg[j] + step);
    if (current_cdeg[j] != to_cdeg[j]) reached = false;
  }
  motion_refresh_pulses();
  return reached && now_ms - start_ms >= span_ms;
}

bool motion_at_rest() {
  for (uint8_t j = 0; j < JOINT_COUNT; j++)
    if (current_cdeg[j] != REST_DEG * CDEG || to_cdeg[j] != REST_DEG * CDEG) return false;
  return true;
}

uint8_t motion_angle_deg(uint8_t joint) { return (uint8_t)((current_cdeg[joint] + CDEG / 2) / CDEG); }

int16_t motion_target_deg(uint8_t joint) { return (int16_t)((to_cdeg[joint] + CDEG / 2) / CDEG); }
