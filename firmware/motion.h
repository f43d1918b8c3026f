/* Joint positions stepped toward their targets by millis(), within limits and speed.
 *
 *   motion_begin()              all joints at rest, pulses set
 *   motion_move_to(deg, ms, t)  linear move from where the joints are, timed from t (targets clamped)
 *   motion_hold()               stop where the joints are
 *   motion_step(now_ms)         one step; true once the target is reached
 *   motion_at_rest()            every joint at 90
 *   motion_angle_deg(j)         a joint's current angle, rounded
 *   motion_target_deg(j)        the angle a joint is moving to (or holds), rounded
 *
 * Positions are centi-degrees. Pulses: 500 + (angle + trim) * 2000 / 180 us.
 */
#ifndef BOTSON_MOTION_H
#define BOTSON_MOTION_H

#include <stdint.h>

void motion_begin(uint32_t now_ms);
void motion_move_to(const int16_t target_deg[], uint16_t duration_ms, uint32_t now_ms);
void motion_hold();
bool motion_step(uint32_t now_ms);
bool motion_at_rest();
uint8_t motion_angle_deg(uint8_t joint);
int16_t motion_target_deg(uint8_t joint);
void motion_refresh_pulses();

#endif
