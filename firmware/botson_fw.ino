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

void loop() {
  uint32_t now_ms = millis();
  protocol_poll(now_ms);
  engine_tick(now_ms);
  trims_poll();
}
