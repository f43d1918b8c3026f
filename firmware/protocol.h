/* The serial protocol v2 (docs/protocol.md): line reader, parser, replies.
 *
 *   protocol_begin()        open Serial and send the READY banner
 *   protocol_poll(now)      read what has arrived (never waits), run each full line
 *   reply(F("a"), b)        send one line "a" + "b" + CRLF (text kept in flash)
 */
#ifndef BOTSON_PROTOCOL_H
#define BOTSON_PROTOCOL_H

#include <WString.h>
#include <stdint.h>

void protocol_begin();
void protocol_poll(uint32_t now_ms);
void reply(const __FlashStringHelper *text, const char *more = 0);

#endif
