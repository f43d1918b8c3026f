/* UART0 of the simulated chip bridged to a pty, in the simulation's own thread.
 *
 * Replaces simavr's uart_pty, whose reader thread stalls for good once a host
 * writes more than its 512-byte fifo holds in one go (e.g. an overlong line).
 */
#ifndef BOTSON_SIM_PTY_BRIDGE_H
#define BOTSON_SIM_PTY_BRIDGE_H

#include "sim_avr.h"

/* Open a raw pty and connect it to UART0; the slave's path, or NULL on failure. */
const char *pty_bridge_open(avr_t *avr);
/* Move bytes both ways without blocking; call often (about every simulated ms). */
void pty_bridge_poll(void);

#endif
