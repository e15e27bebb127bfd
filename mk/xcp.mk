# The XCP slave's A2L (ASAM MCD-2 MC), generated from the parameter and output tables.
#   make a2l   build/gen/wetclutch.a2l (also built by `make`): every address from build/gen/wc_params.json
A2L := $(BUILD)/gen/wetclutch.a2l

.PHONY: a2l
ALL_TARGETS += $(A2L)
a2l: $(A2L)

# Written, then parsed once with pya2ldb (a malformed A2L fails the build; the parse is cached
# beside it as wetclutch.a2l-info.json for the wetclutch CLI).
$(A2L): $(PARAMS_JSON) $(ROOT)/tools/gen_a2l.py $(DBC) $(ROOT)/host/src/wetclutch/xcp.py | venv
	@mkdir -p $(@D)
	$(PY) $(ROOT)/tools/gen_a2l.py --json $(PARAMS_JSON) --dbc $(DBC) --out $@.new
	PYTHONPATH=$(ROOT)/host/src $(PY) -c 'import sys; from wetclutch import xcp; a = xcp.read_a2l(sys.argv[1]); \
	  print(f"a2l: {sys.argv[1]}: {len(a.characteristics)} characteristics, {len(a.measurements)} measurements")' $@.new
	mv $@.new $@ && mv $@.new-info.json $@-info.json

# The socketcand tier's XCP tests read the A2L.
test-socketcand: $(A2L)

# libFuzzer harness of the command processor (tests/fuzz/fuzz_xcp.c) under ASan+UBSan, with clang.
#   make fuzz-xcp [FUZZ_XCP_S=30]   runs it FUZZ_XCP_S seconds from a fixed seed; findings in build/fuzz-xcp/
FUZZ_XCP_S   ?= 30
FUZZ_XCP_DIR := $(BUILD)/fuzz-xcp
FUZZ_XCP_BIN := $(FUZZ_XCP_DIR)/fuzz_xcp
.PHONY: fuzz-xcp
$(FUZZ_XCP_BIN): $(ROOT)/tests/fuzz/fuzz_xcp.c $(ROOT)/firmware_sim/xcp.c $(ROOT)/firmware_sim/xcp.h $(LIB_SRCS) $(LIB_HDRS)
	@mkdir -p $(@D)
	clang -std=c99 -Wall -Wextra -Werror -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
	  -I$(ROOT)/include -I$(ROOT)/firmware_sim -o $@ $(ROOT)/tests/fuzz/fuzz_xcp.c $(ROOT)/firmware_sim/xcp.c $(LIB_SRCS) -lm
fuzz-xcp: $(FUZZ_XCP_BIN)
	@mkdir -p $(FUZZ_XCP_DIR)/corpus $(FUZZ_XCP_DIR)/artifacts
	cd $(FUZZ_XCP_DIR) && $(FUZZ_XCP_BIN) -seed=1 -max_total_time=$(FUZZ_XCP_S) -max_len=4096 \
	  -artifact_prefix=$(FUZZ_XCP_DIR)/artifacts/ $(FUZZ_XCP_DIR)/corpus
# ... and so does the HIL tier (its guest sees build/ read-only: the parse cache must exist).
test-hil: $(A2L)
