/* Non-blocking Timer1 servo driver for the 7 joints (Debian has no Servo library).
 *
 *   servo_begin()                  set up the pins and Timer1 (prescaler 8: 0.5 us ticks)
 *   servo_write_us(joint, pulse)   set a joint's pulse width, 500..2500 us (clamped)
 *   servo_attach_all(on)           start (true) or stop (false) sending pulses
 *   servo_attached()               true while pulses go out
 *
 * The Timer1 compare-A interrupt sequences the pulses one joint after the
 * other, then waits for the end of the 20 ms frame: nothing here blocks.
 */
#ifndef BOTSON_SERVO_DRIVER_H
#define BOTSON_SERVO_DRIVER_H

#include <stdint.h>

void servo_begin();
void servo_write_us(uint8_t joint, uint16_t pulse_us);
void servo_attach_all(bool on);
bool servo_attached();

#endif
