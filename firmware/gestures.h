/* The five built-in gestures (the paper's a..e) as keyframe and oscillator tables.
 *
 * Angles are offsets in degrees from rest (90), in joint order left_foot,
 * right_foot, left_leg, right_leg, left_arm, right_arm, neck. The arms are
 * mounted mirror-imaged: a positive right_arm offset and a negative left_arm
 * offset both raise the arm. Each play scales the offsets by 70..100 % and the
 * times by 85..115 % and, one time in two, mirrors left and right (seeded).
 * Keyframe tables end at rest; the oscillator's envelope starts and ends at 0.
 *
 * Nominal durations (timing 100 %): greeting 1700 ms, happy 1400 ms,
 * sad 2500 ms, serious 1800 ms, dance 2400 ms.
 */
#ifndef BOTSON_GESTURES_H
#define BOTSON_GESTURES_H

#include <avr/pgmspace.h>
#include <stdint.h>

#include "servo_pins.h"

/* Reach these offsets `ms` milliseconds after the previous keyframe. */
struct Keyframe {
  uint16_t ms;
  int8_t offset_deg[JOINT_COUNT];
};

/* Otto-DIY style oscillator for one joint: offset + amp * sin(2 pi t / period + phase). */
struct Oscillator {
  int8_t amp_deg;
  int8_t offset_deg;
  int16_t phase_deg;
};

/* A gesture: a keyframe table, or an oscillator set played for `cycles` periods. */
struct Gesture {
  const char *name;
  const Keyframe *frames;
  uint8_t frame_count;
  const Oscillator *oscillators;
  uint16_t period_ms;
  uint8_t cycles;
};

/* a: a wave with one arm, head turned towards it. */
static const Keyframe GREETING_FRAMES[] PROGMEM = {
    {350, {0, 0, 0, 0, 0, 80, 15}},
    {250, {0, 0, 0, 0, 0, 45, 15}},
    {250, {0, 0, 0, 0, 0, 80, 15}},
    {250, {0, 0, 0, 0, 0, 45, 15}},
    {250, {0, 0, 0, 0, 0, 80, 15}},
    {350, {0, 0, 0, 0, 0, 0, 0}},
};

/* b: both arms up, bouncing on the toes, head wagging. */
static const Keyframe HAPPY_FRAMES[] PROGMEM = {
    {300, {10, -10, 0, 0, -60, 60, 0}},
    {200, {0, 0, 0, 0, -30, 30, 10}},
    {200, {10, -10, 0, 0, -60, 60, -10}},
    {200, {0, 0, 0, 0, -30, 30, 10}},
    {200, {10, -10, 0, 0, -60, 60, 0}},
    {300, {0, 0, 0, 0, 0, 0, 0}},
};

/* c: slow, head down, arms and knees drooping. */
static const Keyframe SAD_FRAMES[] PROGMEM = {
    {600, {0, 0, 10, -10, 10, -10, -35}},
    {800, {0, 0, 10, -10, 10, -10, -40}},
    {400, {0, 0, 10, -10, 10, -10, -30}},
    {700, {0, 0, 0, 0, 0, 0, 0}},
};

/* d: arms held in, two slow nods. */
static const Keyframe SERIOUS_FRAMES[] PROGMEM = {
    {400, {0, 0, 0, 0, 20, -20, -15}},
    {300, {0, 0, 0, 0, 20, -20, 10}},
    {300, {0, 0, 0, 0, 20, -20, -15}},
    {300, {0, 0, 0, 0, 20, -20, 10}},
    {500, {0, 0, 0, 0, 0, 0, 0}},
};

/* e: every joint oscillating, feet and legs a quarter period apart. Amplitudes
 * keep the peak speed (amp * 2 pi / period) under the 300 deg/s limit even at
 * the fastest timing (85 %). */
static const Oscillator DANCE_OSCILLATORS[JOINT_COUNT] PROGMEM = {
    {18, 0, 0}, {18, 0, 180}, {15, 0, 90}, {15, 0, 270},
    {30, -10, 0}, {30, 10, 0}, {20, 0, 90},
};

#define GESTURE_COUNT 5

static const Gesture GESTURES[GESTURE_COUNT] = {
    {"greeting", GREETING_FRAMES, sizeof(GREETING_FRAMES) / sizeof(Keyframe), 0, 0, 0},
    {"happy", HAPPY_FRAMES, sizeof(HAPPY_FRAMES) / sizeof(Keyframe), 0, 0, 0},
    {"sad", SAD_FRAMES, sizeof(SAD_FRAMES) / sizeof(Keyframe), 0, 0, 0},
    {"serious", SERIOUS_FRAMES, sizeof(SERIOUS_FRAMES) / sizeof(Keyframe), 0, 0, 0},
    {"dance", 0, 0, DANCE_OSCILLATORS, 800, 3},
};

#endif
