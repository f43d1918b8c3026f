/* Timer1 servo pulse sequencer; see servo_driver.h. */
#include <Arduino.h>
#include <util/atomic.h>

#include "servo_driver.h"
#include "servo_pins.h"

static const uint16_t TICKS_PER_US = 2;          /* 16 MHz / prescaler 8 */
static const uint16_t FRAME_TICKS = FRAME_US * TICKS_PER_US;
/* The pin rises a few cycles after TCNT1 is read and falls after the ISR
 * prologue; this many ticks come off each width to make up for it. */
static const uint16_t LATENCY_TICKS = 8;

static volatile uint16_t pulse_ticks[JOINT_COUNT];
static volatile uint8_t *pin_ports[JOINT_COUNT];
static uint8_t pin_masks[JOINT_COUNT];
static volatile int8_t channel = -1;
static volatile bool attached = false;

void servo_begin() {
  for (uint8_t j = 0; j < JOINT_COUNT; j++) {
    pinMode(SERVO_PINS[j], OUTPUT);
    digitalWrite(SERVO_PINS[j], LOW);
    pin_ports[j] = portOutputRegister(digitalPinToPort(SERVO_PINS[j]));
    pin_masks[j] = digitalPinToBitMask(SERVO_PINS[j]);
    pulse_ticks[j] = 1500 * TICKS_PER_US;
  }
  TCCR1A = 0;
  TCCR1B = _BV(CS11);   /* normal mode, prescaler 8 */
  TCNT1 = 0;
  OCR1A = FRAME_TICKS;
  TIFR1 = _BV(OCF1A);
  TIMSK1 |= _BV(OCIE1A);
}

void servo_write_us(uint8_t joint, uint16_t pulse_us) {
  if (joint >= JOINT_COUNT) return;
  if (pulse_us < MIN_PULSE_US) pulse_us = MIN_PULSE_US;
  if (pulse_us > MAX_PULSE_US) pulse_us = MAX_PULSE_US;
  uint16_t ticks = pulse_us * TICKS_PER_US - LATENCY_TICKS;
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { pulse_ticks[joint] = ticks; }
}

void servo_attach_all(bool on) { attached = on; }

bool servo_attached() { return attached; }

/* End the current pulse, start the next one, or wait out the frame. */
ISR(TIMER1_COMPA_vect) {
  int8_t ch = channel;
  if (ch < 0) {
    TCNT1 = 0;
  } else {
    *pin_ports[ch] &= ~pin_masks[ch];
  }
  ch++;
  if (ch < JOINT_COUNT) {
    if (attached) *pin_ports[ch] |= pin_masks[ch];
    OCR1A = TCNT1 + pulse_ticks[ch];
  } else {
    uint16_t now = TCNT1 + 8;
    OCR1A = now < FRAME_TICKS ? FRAME_TICKS : now;
    ch = -1;
  }
  channel = ch;
}
