/* What the body is doing (idle, gesture, pose, stream, rest) and the rules for changing it.
 *
 *   engine_begin(now)                 idle at rest, servos attached
 *   engine_play(g, seed, &ms)         start gesture g now; false = BUSY; ms = planned duration
 *   engine_pose(ms, deg, now)         move to a pose; false = BUSY
 *   engine_kf(ms, deg, now)           queue a stream keyframe; false = BUSY
 *   engine_kf_end(now)                mark the stream's end; false = not streaming
 *   engine_neck(ms, deg, now)         move the neck alone; false = BUSY (gesture, pose, stream, rest)
 *   engine_rest(now) / engine_stop()  always accepted
 *   engine_tick(now)                  step motion, send DONE / ERR watchdog, detach when idle
 *   engine_state_name()               idle|gesture|pose|stream|neck, as STATUS reports it
 */
#ifndef BOTSON_ENGINE_H
#define BOTSON_ENGINE_H

#include <stdint.h>

void engine_begin(uint32_t now_ms);
bool engine_play(uint8_t gesture, uint16_t seed, uint16_t *planned_ms);
bool engine_pose(uint16_t duration_ms, const int16_t deg[], uint32_t now_ms);
bool engine_kf(uint16_t duration_ms, const int16_t deg[], uint32_t now_ms);
bool engine_kf_end(uint32_t now_ms);
bool engine_neck(uint16_t duration_ms, int16_t neck_deg, uint32_t now_ms);
void engine_rest(uint32_t now_ms);
void engine_stop();
void engine_tick(uint32_t now_ms);
const char *engine_state_name();

#endif
