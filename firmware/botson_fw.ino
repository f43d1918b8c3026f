/* Botson body firmware: 7 servos, 5 gestures, serial protocol v1 (docs/protocol.md).
 *
 * loop() never blocks: each pass reads what serial input has arrived and
 * steps the servos toward their targets by millis().
 */
#include "engine.h"
#include "protocol.h"
#include "servo_driver.h"
#include "trims.h"

void setup() {
  trims_load();
  servo_begin();
  engine_begin(millis());
  protocol_begin();
}

/* Each step reads the clock itself: a command (a gesture's plan) may take milliseconds, and the
 * servos must be stepped at the time they are stepped, not at the time the pass began. */
void loop() {
  protocol_poll(millis());
  engine_tick(millis());
  trims_poll();
}
