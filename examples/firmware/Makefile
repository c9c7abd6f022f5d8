# The firmware example against the flexarm-rt C library (README.md beside this file).
#   make                 build the no_std staticlib, export SCENARIO, build and run: out/firmware.csv
#   make SCENARIO=../hw-double-lead-board.toml
# The comparison with `flexarm simulate` is the test `firmware_example_matches_simulate`
# (crates/flexarm-cli/tests/cli/firmware.rs).
ROOT     := ../..
SCENARIO ?= $(ROOT)/examples/hw-fig11-double-lead.toml
OUT      ?= out
TARGET   ?= $(ROOT)/target/firmware
LIB      := $(TARGET)/release/libflexarm_rt_ffi.a
CC       ?= cc
CFLAGS   ?= -std=c99 -Wall -Wextra -Werror -pedantic -O2 -ffunction-sections -fdata-sections
LDFLAGS  ?= -Wl,--gc-sections
FLEXARM  ?= cargo run --locked -q -p flexarm-cli --

all: $(OUT)/firmware.csv

# The firmware build: #![no_std], its own panic handler, panic = "abort".
$(LIB): FORCE
	cd $(ROOT) && cargo rustc --locked -p flexarm-rt-ffi --release --lib --crate-type staticlib \
	    --features panic-handler --config 'profile.release.panic="abort"' \
	    --target-dir $(abspath $(TARGET))

$(OUT)/controller.h $(OUT)/plant.h: $(SCENARIO)
	$(FLEXARM) export $(SCENARIO) --out $(OUT)

$(OUT)/firmware: firmware.c $(OUT)/controller.h $(OUT)/plant.h $(LIB)
	$(CC) $(CFLAGS) -I$(ROOT)/crates/flexarm-rt-ffi/include -I$(OUT) firmware.c $(LIB) -lm $(LDFLAGS) -o $@

$(OUT)/firmware.csv: $(OUT)/firmware
	$(OUT)/firmware > $@

clean:
	rm -rf $(OUT)

FORCE:
.PHONY: all clean FORCE
