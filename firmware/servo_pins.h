/* The 7 servos of the Botson body: pins, joint limits and rest, in protocol order.
 *
 * One table: the firmware drives these pins and the simavr harness watches
 * them. Joint order (protocol index 0..6): left_foot, right_foot, left_leg,
 * right_leg, left_arm, right_arm, neck. Pins are Arduino Uno/Nano digital pin
 * numbers (D2..D7 are PORTD bits 2..7, D8 is PORTB bit 0).
 */
#ifndef BOTSON_SERVO_PINS_H
#define BOTSON_SERVO_PINS_H

#include <stdint.h>

#define JOINT_COUNT 7

/* Otto DIY wiring for feet and legs (D2..D5), then arms and neck. */
static const uint8_t SERVO_PINS[JOINT_COUNT] = {4, 5, 2, 3, 6, 7, 8};

/* Per-joint angle limits in degrees; every target is clamped to them. */
static const uint8_t JOINT_MIN_DEG[JOINT_COUNT] = {60, 60, 50, 50, 0, 0, 45};
static const uint8_t JOINT_MAX_DEG[JOINT_COUNT] = {120, 120, 130, 130, 180, 180, 135};

#define REST_DEG 90
#define MIN_PULSE_US 500
#define MAX_PULSE_US 2500
#define FRAME_US 20000

#endif
