/* Servo pulse widths measured off the 7 simulated pins, one JSON line per 20 ms frame. */
#ifndef BOTSON_SIM_PULSES_H
#define BOTSON_SIM_PULSES_H

#include <stdio.h>
#include "sim_avr.h"

/* Watch the servo pins of servo_pins.h; write frames to `out` (may be NULL: measure nothing). */
void pulses_watch(avr_t *avr, FILE *out);
/* Write the frame in progress once no pulse has come for a frame's time (servos detached). */
void pulses_flush_stale(avr_t *avr);
/* Write the frame in progress, if any (at exit). */
void pulses_finish(void);

#endif
