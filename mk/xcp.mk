# The XCP slave's A2L (ASAM MCD-2 MC), generated from the parameter and output tables.
#   make a2l   build/gen/wetclutch.a2l (also built by `make`): every address from build/gen/wc_params.json
A2L := $(BUILD)/gen/wetclutch.a2l

.PHONY: a2l
ALL_TARGETS += $(A2L)
a2l: $(A2L)

$(A2L): $(PARAMS_JSON) $(ROOT)/tools/gen_a2l.py $(DBC) | venv
	@mkdir -p $(@D)
	$(PY) $(ROOT)/tools/gen_a2l.py --json $(PARAMS_JSON) --dbc $(DBC) --out $@

# The socketcand tier's XCP tests read the A2L.
test-socketcand: $(A2L)
