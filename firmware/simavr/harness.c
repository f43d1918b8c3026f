/* botson-simavr: the Botson firmware ELF on a simulated ATmega328P @ 16 MHz.
 *
 * UART0 is bridged to a pty (pty_bridge.c); the pty path is printed on stdout as
 * "PTY /dev/pts/N" and linked from --link. The chip is held in reset until
 * the pty is first opened (pyserial flushes input on open, so a banner sent
 * earlier would be lost), like a Nano that resets on DTR. The servo pins'
 * pulse widths go to --pulses as JSON lines; EEPROM is loaded from and saved
 * to --eeprom so trims survive a restart. Runs no faster than real time.
 *
 * usage: botson-simavr --elf FW.elf [--link PATH] [--pulses FILE] [--eeprom FILE] [--no-wait]
 */
#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/inotify.h>
#include <sys/prctl.h>
#include <time.h>
#include <unistd.h>

#include "avr_eeprom.h"
#include "sim_avr.h"
#include "sim_elf.h"
#include "pty_bridge.h"
#include "pulses.h"

#define MCU_HZ 16000000UL
#define EEPROM_BYTES 1024
#define BOOT_DELAY_US 100000

/* Command-line options. */
typedef struct {
  const char *elf, *link, *pulses, *eeprom;
  int wait_open;
} options_t;

static volatile sig_atomic_t stop_requested;
static uint8_t saved_eeprom[EEPROM_BYTES];

static void on_signal(int sig) { (void)sig; stop_requested = 1; }

static int parse_args(int argc, char **argv, options_t *o) {
  memset(o, 0, sizeof(*o));
  o->wait_open = 1;
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    const char *v = i + 1 < argc ? argv[i + 1] : NULL;
    if (!strcmp(a, "--no-wait")) o->wait_open = 0;
    else if (v && !strcmp(a, "--elf")) o->elf = v, i++;
    else if (v && !strcmp(a, "--link")) o->link = v, i++;
    else if (v && !strcmp(a, "--pulses")) o->pulses = v, i++;
    else if (v && !strcmp(a, "--eeprom")) o->eeprom = v, i++;
    else return fprintf(stderr, "botson-simavr: unknown or incomplete option %s\n", a), -1;
  }
  if (!o->elf) return fprintf(stderr, "botson-simavr: --elf FW.elf is required\n"), -1;
  return 0;
}

/* Copy the chip's EEPROM from or to `bytes`. (Debian's libsimavr answers -1
 * to these ioctls even when they worked, so the result is not checked.) */
static void eeprom_io(avr_t *avr, uint8_t *bytes, int set) {
  avr_eeprom_desc_t d = {.ee = bytes, .offset = 0, .size = EEPROM_BYTES};
  avr_ioctl(avr, set ? AVR_IOCTL_EEPROM_SET : AVR_IOCTL_EEPROM_GET, &d);
  if (!set && d.ee && d.ee != bytes) memcpy(bytes, d.ee, EEPROM_BYTES);
}

static void eeprom_load(avr_t *avr, const char *path) {
  memset(saved_eeprom, 0xFF, sizeof(saved_eeprom));
  FILE *f = path ? fopen(path, "rb") : NULL;
  if (f) {
    size_t n = fread(saved_eeprom, 1, sizeof(saved_eeprom), f);
    (void)n;
    fclose(f);
  }
  eeprom_io(avr, saved_eeprom, 1);
}

/* Write the EEPROM file (atomically) when the chip's EEPROM changed. */
static void eeprom_save_if_changed(avr_t *avr, const char *path) {
  uint8_t now[EEPROM_BYTES];
  if (!path) return;
  eeprom_io(avr, now, 0);
  if (!memcmp(now, saved_eeprom, sizeof(now))) return;
  char tmp[4096];
  snprintf(tmp, sizeof(tmp), "%s.tmp", path);
  FILE *f = fopen(tmp, "wb");
  if (!f) return;
  size_t n = fwrite(now, 1, sizeof(now), f);
  fclose(f);
  if (n == sizeof(now) && rename(tmp, path) == 0) memcpy(saved_eeprom, now, sizeof(now));
}

/* Start watching the pty slave for opens; -1 if it can't be watched. */
static int watch_opens(const char *slave) {
  int in = inotify_init1(IN_NONBLOCK);
  if (in >= 0 && inotify_add_watch(in, slave, IN_OPEN) >= 0) return in;
  fprintf(stderr, "botson-simavr: cannot watch %s (%s); booting now\n", slave, strerror(errno));
  if (in >= 0) close(in);
  return -1;
}

/* Block until someone opens the pty slave (or a stop signal), as a DTR reset would. */
static void wait_for_open(int watch) {
  if (watch < 0) return;
  char buf[4096];
  while (!stop_requested && read(watch, buf, sizeof(buf)) <= 0) usleep(2000);
  close(watch);
  usleep(BOOT_DELAY_US);
}

static uint64_t wall_us(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (uint64_t)ts.tv_sec * 1000000u + ts.tv_nsec / 1000u;
}

/* simavr would usleep() through every idle stretch and drift behind the wall
 * clock under load; run() paces against the wall clock instead. */
static void skip_sleep(avr_t *avr, avr_cycle_count_t how_long) { (void)avr, (void)how_long; }

static avr_t *make_avr(const char *elf) {
  elf_firmware_t fw;
  memset(&fw, 0, sizeof(fw));
  if (elf_read_firmware(elf, &fw) != 0) return fprintf(stderr, "botson-simavr: cannot read %s\n", elf), NULL;
  avr_t *avr = avr_make_mcu_by_name("atmega328p");
  if (!avr) return fprintf(stderr, "botson-simavr: no atmega328p core in libsimavr\n"), NULL;
  avr_init(avr);
  avr_load_firmware(avr, &fw);
  avr->frequency = MCU_HZ;
  avr->sleep = skip_sleep;
  return avr;
}

static void link_pty(const char *link, const char *slave) {
  if (!link) return;
  unlink(link);
  if (symlink(slave, link) != 0) fprintf(stderr, "botson-simavr: cannot link %s: %s\n", link, strerror(errno));
}

/* Run the CPU until a signal; never faster than real time. */
static int run(avr_t *avr, const options_t *o) {
  uint64_t t0_us = wall_us();
  avr_cycle_count_t c0 = avr->cycle, next_check = avr->cycle;
  unsigned checks = 0;
  while (!stop_requested) {
    int state = avr_run(avr);
    if (state == cpu_Done || state == cpu_Crashed) {
      fprintf(stderr, "botson-simavr: cpu stopped (state %d)\n", state);
      return 3;
    }
    if (avr->cycle < next_check) continue;
    next_check = avr->cycle + MCU_HZ / 1000;
    uint64_t sim_us = (avr->cycle - c0) / (MCU_HZ / 1000000);
    uint64_t real_us = wall_us() - t0_us;
    if (sim_us > real_us + 1000) usleep((useconds_t)(sim_us - real_us));
    pty_bridge_poll();
    pulses_flush_stale(avr);
    if (++checks % 200 == 0) eeprom_save_if_changed(avr, o->eeprom);
  }
  fprintf(stderr, "botson-simavr: simulated %llu ms in %llu ms\n",
          (unsigned long long)((avr->cycle - c0) / (MCU_HZ / 1000)), (unsigned long long)((wall_us() - t0_us) / 1000));
  return 0;
}

int main(int argc, char **argv) {
  options_t o;
  if (parse_args(argc, argv, &o) != 0) return 2;
  prctl(PR_SET_PDEATHSIG, SIGTERM);
  signal(SIGINT, on_signal);
  signal(SIGTERM, on_signal);
  avr_t *avr = make_avr(o.elf);
  if (!avr) return 1;
  eeprom_load(avr, o.eeprom);
  FILE *pulses = o.pulses ? fopen(o.pulses, "w") : NULL;
  if (o.pulses && !pulses) return fprintf(stderr, "botson-simavr: cannot write %s\n", o.pulses), 1;
  pulses_watch(avr, pulses);
  const char *slave = pty_bridge_open(avr);
  if (!slave) return fprintf(stderr, "botson-simavr: cannot open a pty: %s\n", strerror(errno)), 1;
  link_pty(o.link, slave);
  int watch = o.wait_open ? watch_opens(slave) : -1;
  printf("PTY %s\n", slave);
  fflush(stdout);
  wait_for_open(watch);
  printf("BOOT\n");
  fflush(stdout);
  int rc = run(avr, &o);
  eeprom_save_if_changed(avr, o.eeprom);
  pulses_finish();
  if (pulses) fclose(pulses);
  fflush(stdout);
  _exit(rc); /* nothing to join: the bridge runs in this thread */
}
