/* Trims in EEPROM: magic byte, layout version, 7 trims, checksum. */
#include <avr/eeprom.h>

#include "config.h"
#include "servo_pins.h"
#include "trims.h"

static const uint8_t EEPROM_MAGIC = 0xB7;
static const uint8_t EEPROM_LAYOUT = 1;

/* What sits at EEPROM address 0. */
struct TrimRecord {
  uint8_t magic;
  uint8_t layout;
  int8_t trim_deg[JOINT_COUNT];
  uint8_t checksum;
};

static int8_t trims[JOINT_COUNT];
static TrimRecord pending;
static uint8_t pending_next = sizeof(TrimRecord); /* nothing to write */

static uint8_t checksum_of(const TrimRecord &rec) {
  uint8_t sum = 0x5A;
  for (uint8_t j = 0; j < JOINT_COUNT; j++) sum = (uint8_t)(sum * 31 + (uint8_t)rec.trim_deg[j]);
  return sum;
}

void trims_load() {
  TrimRecord rec;
  eeprom_read_block(&rec, (const void *)0, sizeof(rec));
  bool valid = rec.magic == EEPROM_MAGIC && rec.layout == EEPROM_LAYOUT && rec.checksum == checksum_of(rec);
  for (uint8_t j = 0; j < JOINT_COUNT; j++) {
    int8_t t = valid ? rec.trim_deg[j] : 0;
    trims[j] = (t < -TRIM_MAX_DEG || t > TRIM_MAX_DEG) ? 0 : t;
  }
}

/* A byte takes about 3.4 ms to write: one byte per loop pass keeps the loop from blocking. */
void trims_save() {
  pending.magic = EEPROM_MAGIC;
  pending.layout = EEPROM_LAYOUT;
  for (uint8_t j = 0; j < JOINT_COUNT; j++) pending.trim_deg[j] = trims[j];
  pending.checksum = checksum_of(pending);
  pending_next = 0;
}

void trims_poll() {
  if (pending_next >= sizeof(TrimRecord) || !eeprom_is_ready()) return;
  eeprom_update_byte((uint8_t *)0 + pending_next, ((const uint8_t *)&pending)[pending_next]);
  pending_next++;
}

bool trims_set(uint8_t joint, int8_t trim_deg) {
  if (joint >= JOINT_COUNT || trim_deg < -TRIM_MAX_DEG || trim_deg > TRIM_MAX_DEG) return false;
  trims[joint] = trim_deg;
  return true;
}

int8_t trims_get(uint8_t joint) { return joint < JOINT_COUNT ? trims[joint] : 0; }
