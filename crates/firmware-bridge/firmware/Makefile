# cornerbot reference firmware (ATmega64) and its simavr harness.
#   make            firmware: build/cornerbot.elf, build/cornerbot.hex
#   make harness    simavr harness: build/harness (host binary, libsimavr)
#   make check      host-native unit check of crc32.c and cobs.c
#   make size       flash / RAM use
# Needs: gcc-avr avr-libc (firmware), simavr libsimavr-dev (harness), gcc.
MCU      ?= atmega64
F_CPU    ?= 16000000UL
BUILD    ?= build
CC_AVR   ?= avr-gcc
OBJCOPY  ?= avr-objcopy
CC       ?= cc

SRC      := src/main.c src/link.c src/crc32.c src/cobs.c
HDR      := $(wildcard src/*.h)
CFLAGS_AVR := -mmcu=$(MCU) -DF_CPU=$(F_CPU) -Os -std=gnu11 -Wall -Wextra -Werror \
              -ffunction-sections -fdata-sections -Wl,--gc-sections

all: $(BUILD)/cornerbot.elf $(BUILD)/cornerbot.hex

$(BUILD):
	mkdir -p $(BUILD)

$(BUILD)/cornerbot.elf: $(SRC) $(HDR) | $(BUILD)
	$(CC_AVR) $(CFLAGS_AVR) -o $@ $(SRC)

$(BUILD)/cornerbot.hex: $(BUILD)/cornerbot.elf
	$(OBJCOPY) -O ihex -R .eeprom $< $@

harness: $(BUILD)/harness

$(BUILD)/harness: sim/harness.c | $(BUILD)
	$(CC) -O2 -Wall -Wextra -std=gnu11 -I/usr/include/simavr -o $@ sim/harness.c -lsimavr

$(BUILD)/check: sim/check.c src/crc32.c src/cobs.c | $(BUILD)
	$(CC) -O2 -Wall -Wextra -std=gnu11 -Isrc -o $@ sim/check.c src/crc32.c src/cobs.c

check: $(BUILD)/check
	$(BUILD)/check

size: $(BUILD)/cornerbot.elf
	avr-size -C --mcu=$(MCU) $< 2>/dev/null || avr-size $<

clean:
	rm -rf $(BUILD)

.PHONY: all harness check size clean
