/* Edges of the servo pins, timed by the cycle counter; see pulses.h. */
#include <stdint.h>
#include <string.h>

#include "avr_ioport.h"
#include "pulses.h"
#include "servo_pins.h"

static avr_t *sim;
static FILE *frames_out;
static avr_cycle_count_t rise_cycle[JOINT_COUNT];
static int level[JOINT_COUNT];
static double width_us[JOINT_COUNT];
static avr_cycle_count_t frame_start;
static int frame_open;

static double cycles_to_us(avr_cycle_count_t cycles) { return (double)cycles * 1e6 / (double)sim->frequency; }

static void write_frame(void) {
  fprintf(frames_out, "{\"t_ms\": %.3f, \"us\": [", cycles_to_us(frame_start) / 1000.0);
  for (int j = 0; j < JOINT_COUNT; j++) {
    if (width_us[j] > 0) fprintf(frames_out, "%s%.2f", j ? ", " : "", width_us[j]);
    else fprintf(frames_out, "%snull", j ? ", " : "");
  }
  fprintf(frames_out, "]}\n");
  fflush(frames_out);
  memset(width_us, 0, sizeof(width_us));
  frame_open = 0;
}

static void on_edge(struct avr_irq_t *irq, uint32_t value, void *param) {
  (void)irq;
  int j = (int)(intptr_t)param;
  int high = value != 0;
  if (high == level[j]) return;
  level[j] = high;
  if (high) {
    if (j == 0) {
      if (frame_open) write_frame();
      frame_start = sim->cycle;
      frame_open = 1;
    }
    rise_cycle[j] = sim->cycle;
  } else if (rise_cycle[j]) {
    width_us[j] = cycles_to_us(sim->cycle - rise_cycle[j]);
    frame_open = 1;
  }
}

/* Arduino Uno/Nano digital pin -> AVR port letter and bit. */
static void pin_port(uint8_t pin, char *port, int *bit) {
  if (pin < 8) *port = 'D', *bit = pin;
  else if (pin < 14) *port = 'B', *bit = pin - 8;
  else *port = 'C', *bit = pin - 14;
}

void pulses_watch(avr_t *avr, FILE *out) {
  sim = avr;
  frames_out = out;
  if (!out) return;
  for (int j = 0; j < JOINT_COUNT; j++) {
    char port;
    int bit;
    pin_port(SERVO_PINS[j], &port, &bit);
    avr_irq_t *irq = avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(port), bit);
    avr_irq_register_notify(irq, on_edge, (void *)(intptr_t)j);
  }
}

void pulses_finish(void) {
  if (frames_out && frame_open) write_frame();
}

void pulses_flush_stale(avr_t *avr) {
  if (!frames_out || !frame_open) return;
  if (cycles_to_us(avr->cycle - frame_start) > FRAME_US * 1.25) write_frame();
}
