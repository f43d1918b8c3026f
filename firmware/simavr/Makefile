# The Botson firmware in simavr: a small harness on libsimavr (apt: simavr libsimavr-dev libsimavrparts1 libelf-dev).
# `pkg-config simavr` fails on Debian, so the flags are spelled out. Output: ../build-sim/botson-simavr
CC      ?= cc
CFLAGS  += -O2 -Wall -Wextra -std=gnu11 -I/usr/include/simavr -I/usr/include/simavr/parts -I..
LDLIBS  += -lsimavr -lsimavrparts -lpthread -lutil -lelf
OUT     := ../build-sim/botson-simavr

$(OUT): harness.c pulses.c pty_bridge.c pulses.h pty_bridge.h ../servo_pins.h
	mkdir -p ../build-sim
	$(CC) $(CFLAGS) -o $@ harness.c pulses.c pty_bridge.c $(LDLIBS)

clean:
	rm -f $(OUT)
