/* A single-threaded UART0 <-> pty bridge; see pty_bridge.h. */
#include <errno.h>
#include <fcntl.h>
#include <pty.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <termios.h>
#include <unistd.h>

#include "avr_uart.h"
#include "pty_bridge.h"

#define BUF_BYTES 4096

static int master_fd = -1, slave_fd = -1;
static char slave_name[256];
static avr_irq_t *uart_in;
static int xon = 1;
static uint8_t to_host[BUF_BYTES], from_host[BUF_BYTES];
static size_t to_host_len, from_host_len, from_host_done;

static void on_output(struct avr_irq_t *irq, uint32_t value, void *param) {
  (void)irq, (void)param;
  if (to_host_len < BUF_BYTES) to_host[to_host_len++] = (uint8_t)value;
}

static void on_xon(struct avr_irq_t *irq, uint32_t value, void *param) { (void)irq, (void)value, (void)param; xon = 1; }

static void on_xoff(struct avr_irq_t *irq, uint32_t value, void *param) { (void)irq, (void)value, (void)param; xon = 0; }

static void make_raw(int fd) {
  struct termios tio;
  if (tcgetattr(fd, &tio) != 0) return;
  cfmakeraw(&tio);
  tcsetattr(fd, TCSANOW, &tio);
}

const char *pty_bridge_open(avr_t *avr) {
  /* The slave stays open here too, so the master never sees a hang-up when a host closes. */
  if (openpty(&master_fd, &slave_fd, slave_name, NULL, NULL) != 0) return NULL;
  make_raw(master_fd);
  make_raw(slave_fd);
  fcntl(master_fd, F_SETFL, fcntl(master_fd, F_GETFL) | O_NONBLOCK);
  uint32_t flags = 0;
  avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
  flags &= ~AVR_UART_FLAG_STDIO;
  avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
  uart_in = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), on_output, NULL);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON), on_xon, NULL);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF), on_xoff, NULL);
  return slave_name;
}

static void flush_to_host(void) {
  if (!to_host_len) return;
  ssize_t n = write(master_fd, to_host, to_host_len);
  if (n <= 0) return; /* pty full or nobody reading: keep the bytes for later */
  memmove(to_host, to_host + n, to_host_len - (size_t)n);
  to_host_len -= (size_t)n;
}

static void feed_chip(void) {
  if (from_host_done == from_host_len) {
    ssize_t n = read(master_fd, from_host, sizeof(from_host));
    from_host_len = n > 0 ? (size_t)n : 0;
    from_host_done = 0;
  }
  while (xon && from_host_done < from_host_len) avr_raise_irq(uart_in, from_host[from_host_done++]);
}

void pty_bridge_poll(void) {
  if (master_fd < 0) return;
  flush_to_host();
  feed_chip();
}
