/* Per-joint trims in degrees (-30..30), kept in EEPROM across resets.
 *
 *   trims_load()       read them from EEPROM at boot (zeros if never saved)
 *   trims_save()       start writing them to EEPROM (SAVE); returns at once
 *   trims_poll()       write the next byte when the EEPROM is ready (call every loop)
 *   trims_set(j, deg)  change one (TRIM), false when out of range
 *   trims_get(j)       one joint's trim
 */
#ifndef BOTSON_TRIMS_H
#define BOTSON_TRIMS_H

#include <stdint.h>

void trims_load();
void trims_save();
void trims_poll();
bool trims_set(uint8_t joint, int8_t trim_deg);
int8_t trims_get(uint8_t joint);

#endif
