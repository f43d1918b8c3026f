/* Line-based ASCII protocol; see docs/protocol.md for the contract. */
#include <Arduino.h>
#include <string.h>

#include "config.h"
#include "engine.h"
#include "motion.h"
#include "player.h"
#include "protocol.h"
#include "servo_driver.h"
#include "servo_pins.h"
#include "trims.h"

static const uint8_t MAX_TOKENS = 10;
static const uint8_t MAX_DIGITS = 6;

static char line[LINE_MAX_CHARS + 1];
static uint8_t line_len;
static bool line_overflow, line_garbage;
static uint16_t entropy;

void reply(const __FlashStringHelper *text, const char *more) {
  Serial.print(text);
  if (more) Serial.print(more);
  Serial.print(F("\r\n"));
}

void protocol_begin() {
  Serial.begin(SERIAL_BAUD);
  Serial.print(F("READY botson-fw " FW_VERSION " proto="));
  Serial.print(PROTO_VERSION);
  Serial.print(F(" joints="));
  Serial.print(JOINT_COUNT);
  Serial.print(F("\r\n"));
}

/* A plain decimal integer: optional '-', 1..6 digits. */
static bool parse_int(const char *tok, long *out) {
  bool negative = *tok == '-';
  if (negative) tok++;
  uint8_t n = 0;
  long value = 0;
  for (; *tok; tok++, n++) {
    if (*tok < '0' || *tok > '9' || n >= MAX_DIGITS) return false;
    value = value * 10 + (*tok - '0');
  }
  if (n == 0) return false;
  *out = negative ? -value : value;
  return true;
}

static uint8_t split(char *text, char *tokens[]) {
  uint8_t n = 0;
  for (char *p = strtok(text, " "); p && n < MAX_TOKENS; p = strtok(0, " ")) tokens[n++] = p;
  return n;
}

static bool parse_all(char *tokens[], uint8_t count, long values[]) {
  for (uint8_t i = 0; i < count; i++)
    if (!parse_int(tokens[i], &values[i])) return false;
  return true;
}

static void send_ok_play(uint8_t g, uint16_t seed, uint16_t planned_ms) {
  Serial.print(F("OK play "));
  Serial.print(player_gesture_name(g));
  Serial.print(' ');
  Serial.print(seed);
  Serial.print(F(" ms="));
  Serial.print(planned_ms);
  Serial.print(F("\r\n"));
}

static void play(uint8_t g, uint16_t seed) {
  uint16_t planned_ms;
  if (engine_play(g, seed, &planned_ms)) send_ok_play(g, seed, planned_ms);
  else reply(F("BUSY"));
}

static void cmd_play(char *tokens[], uint8_t n) {
  if (n < 2 || n > 3) return reply(F("ERR unknown gesture"));
  int8_t g = player_find(tokens[1]);
  if (g < 0) return reply(F("ERR unknown gesture"));
  long seed = entropy;
  if (n == 3 && !parse_int(tokens[2], &seed)) return reply(F("ERR bad number"));
  if (seed < 0 || seed > 65535) return reply(F("ERR bad seed"));
  play(g, (uint16_t)seed);
}

/* POSE and KF: <ms> and 7 angles, checked before anything moves. */
static bool parse_pose(char *tokens[], uint8_t n, uint16_t *ms, int16_t deg[]) {
  long values[1 + JOINT_COUNT];
  if (n != 2 + JOINT_COUNT) return reply(F("ERR need 8 numbers")), false;
  if (!parse_all(tokens + 1, 1 + JOINT_COUNT, values)) return reply(F("ERR bad number")), false;
  if (values[0] < 0 || values[0] > POSE_MAX_MS) return reply(F("ERR bad ms")), false;
  for (uint8_t j = 0; j < JOINT_COUNT; j++) {
    if (values[1 + j] < 0 || values[1 + j] > 180) return reply(F("ERR bad angle")), false;
    deg[j] = (int16_t)values[1 + j];
  }
  *ms = (uint16_t)values[0];
  return true;
}

static void cmd_pose(char *tokens[], uint8_t n, uint32_t now_ms) {
  uint16_t ms;
  int16_t deg[JOINT_COUNT];
  if (!parse_pose(tokens, n, &ms, deg)) return;
  reply(engine_pose(ms, deg, now_ms) ? F("OK pose") : F("BUSY"));
}

static void cmd_kf(char *tokens[], uint8_t n, uint32_t now_ms) {
  if (n == 2 && strcmp(tokens[1], "END") == 0)
    return reply(engine_kf_end(now_ms) ? F("OK kf end") : F("ERR not streaming"));
  uint16_t ms;
  int16_t deg[JOINT_COUNT];
  if (!parse_pose(tokens, n, &ms, deg)) return;
  reply(engine_kf(ms, deg, now_ms) ? F("OK kf") : F("BUSY"));
}

/* NECK <ms> <deg>: the neck alone, for head tracking. */
static void cmd_neck(char *tokens[], uint8_t n, uint32_t now_ms) {
  long values[2];
  if (n != 3) return reply(F("ERR need 2 numbers"));
  if (!parse_all(tokens + 1, 2, values)) return reply(F("ERR bad number"));
  if (values[0] < 0 || values[0] > POSE_MAX_MS) return reply(F("ERR bad ms"));
  if (values[1] < 0 || values[1] > 180) return reply(F("ERR bad angle"));
  reply(engine_neck((uint16_t)values[0], (int16_t)values[1], now_ms) ? F("OK neck") : F("BUSY"));
}

static void cmd_trim(char *tokens[], uint8_t n) {
  long values[2];
  if (n != 3) return reply(F("ERR need 2 numbers"));
  if (!parse_all(tokens + 1, 2, values)) return reply(F("ERR bad number"));
  if (values[0] < 0 || values[0] >= JOINT_COUNT) return reply(F("ERR bad joint"));
  if (values[1] < -TRIM_MAX_DEG || values[1] > TRIM_MAX_DEG) return reply(F("ERR bad trim"));
  trims_set((uint8_t)values[0], (int8_t)values[1]);
  motion_refresh_pulses();
  reply(F("OK trim"));
}

static void send_list(const __FlashStringHelper *head, bool trims) {
  Serial.print(head);
  for (uint8_t j = 0; j < JOINT_COUNT; j++) {
    if (j) Serial.print(',');
    if (trims) Serial.print(trims_get(j));
    else Serial.print(motion_angle_deg(j));
  }
}

static void send_status() {
  Serial.print(F("STATUS state="));
  Serial.print(engine_state_name());
  send_list(F(" angles="), false);
  Serial.print(F(" attached="));
  Serial.print(servo_attached() ? 1 : 0);
  Serial.print(F("\r\n"));
}

static bool cmd_simple(const char *verb, uint32_t now_ms) {
  if (!strcmp(verb, "REST")) engine_rest(now_ms), reply(F("OK rest"));
  else if (!strcmp(verb, "STOP")) engine_stop(), reply(F("OK stop"));
  else if (!strcmp(verb, "SAVE")) trims_save(), reply(F("OK save"));
  else if (!strcmp(verb, "TRIMS")) send_list(F("TRIMS "), true), reply(F(""));
  else if (!strcmp(verb, "VERSION")) reply(F("VERSION botson-fw " FW_VERSION " proto=" PROTO_VERSION_TEXT));
  else if (!strcmp(verb, "STATUS")) send_status();
  else return false;
  return true;
}

static bool is_gesture_letter(const char *tok) { return tok[0] >= 'a' && tok[0] <= 'e' && tok[1] == 0; }

static void run_line(char *text, uint32_t now_ms) {
  char *tokens[MAX_TOKENS];
  uint8_t n = split(text, tokens);
  if (n == 0) return;
  if (n == 1 && is_gesture_letter(tokens[0])) return play(tokens[0][0] - 'a', entropy);
  if (!strcmp(tokens[0], "PLAY")) cmd_play(tokens, n);
  else if (!strcmp(tokens[0], "POSE")) cmd_pose(tokens, n, now_ms);
  else if (!strcmp(tokens[0], "KF")) cmd_kf(tokens, n, now_ms);
  else if (!strcmp(tokens[0], "NECK")) cmd_neck(tokens, n, now_ms);
  else if (!strcmp(tokens[0], "TRIM")) cmd_trim(tokens, n);
  else if (!cmd_simple(tokens[0], now_ms)) reply(F("ERR unknown command"));
}

static void end_line(uint32_t now_ms) {
  line[line_len] = 0;
  if (line_overflow) reply(F("ERR line too long"));
  else if (line_garbage) reply(F("ERR garbage"));
  else if (line_len > 0) run_line(line, now_ms);
  line_len = 0;
  line_overflow = line_garbage = false;
}

static void take_byte(uint8_t c, uint32_t now_ms) {
  if (c == '\r') return;
  if (c == '\n') return end_line(now_ms);
  if (c < 0x20 || c > 0x7E) line_garbage = true;
  if (line_len < LINE_MAX_CHARS) line[line_len++] = (char)c;
  else line_overflow = true;
}

void protocol_poll(uint32_t now_ms) {
  entropy = (uint16_t)(entropy * 31 + micros());
  while (Serial.available() > 0) take_byte((uint8_t)Serial.read(), now_ms);
}
