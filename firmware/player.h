/* Plays one built-in gesture with its seeded randomization (amplitude, timing, side).
 *
 *   player_start(g, seed)        begin now (moves to rest first if needed); returns planned ms
 *   player_tick(now, reached)    advance; true once the gesture is back at rest
 *   player_name()                the playing gesture's name
 *   player_find(name)            a gesture's index, -1 if there is none by that name
 *   player_gesture_name(g)       gesture g's name
 */
#ifndef BOTSON_PLAYER_H
#define BOTSON_PLAYER_H

#include <stdint.h>

uint16_t player_start(uint8_t gesture, uint16_t seed);
bool player_tick(uint32_t now_ms, bool reached);
const char *player_name();
int8_t player_find(const char *name);
const char *player_gesture_name(uint8_t gesture);

#endif
