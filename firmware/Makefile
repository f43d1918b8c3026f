# Botson body firmware, built with Debian's arduino-mk (apt: arduino-mk gcc-avr avr-libc arduino-core-avr).
#   make            -> build-uno/botson_fw.elf and .hex
#   make harness    -> simavr/botson-simavr (the firmware in the simulator)
TARGET        = botson_fw
BOARD_TAG     = uno
ARDUINO_DIR   = /usr/share/arduino
ARDUINO_LIBS  =
MONITOR_PORT ?= /dev/ttyUSB0
# Debian's core 1.8.7 with gcc-avr 5.4 needs DECIMAL_DIG defined.
CPPFLAGS     += -DDECIMAL_DIG=9 -Wall -Wextra
CXXFLAGS     += -std=gnu++11

include /usr/share/arduino/Arduino.mk

.PHONY: harness
harness:
	$(MAKE) -C simavr
