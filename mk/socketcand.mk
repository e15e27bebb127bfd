# socketcand backend (firmware_sim/bus_socketcand.c) tests: a backend test driver and the
# pytest tier against the real ECU on the socketcand endpoint (tests/socketcand/).
SCD_BUILD := $(BUILD)/socketcand
SCD_ECHO  := $(SCD_BUILD)/scd_echo
SCD_SRC   := $(ROOT)/firmware_sim/bus_socketcand.c

ALL_TARGETS  += $(SCD_ECHO)
TEST_TARGETS += test-socketcand

.PHONY: socketcand-driver test-socketcand scd-clang-check

socketcand-driver: $(SCD_ECHO)

# the backend's own modules: protocol text and the non-blocking log
SCD_DEPS  := $(ROOT)/firmware_sim/scd_proto.c $(ROOT)/firmware_sim/log.c

$(SCD_ECHO): $(ROOT)/tests/socketcand/scd_echo.c $(SCD_SRC) $(SCD_DEPS) $(wildcard $(ROOT)/firmware_sim/*.h)
	@mkdir -p $(@D)
	$(CC) $(STRICT_CFLAGS) -O2 -g -D_POSIX_C_SOURCE=200809L -I$(ROOT)/firmware_sim -o $@ $(ROOT)/tests/socketcand/scd_echo.c $(SCD_SRC) $(SCD_DEPS)

# The backend must stay clean under both compilers (and a few more warnings than the strict set).
$(SCD_BUILD)/bus_socketcand.%.o: $(SCD_SRC) $(ROOT)/firmware_sim/bus.h $(ROOT)/firmware_sim/scd_proto.h
	@mkdir -p $(@D)
	$* $(STRICT_CFLAGS) -Wswitch-enum -Wcast-align -Wmissing-declarations -O2 -D_POSIX_C_SOURCE=200809L -c -o $@ $<

scd-clang-check: $(SCD_BUILD)/bus_socketcand.gcc.o $(SCD_BUILD)/bus_socketcand.clang.o

test-socketcand: ecu venv $(SCD_ECHO) scd-clang-check
	cd $(ROOT) && WETCLUTCH_SCD_ECHO=$(SCD_ECHO) WETCLUTCH_ECU=$(BUILD)/ecu/wetclutch-ecu \
	  $(PY) -m pytest -q -p no:cacheprovider tests/socketcand
