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

# ... and so does the HIL tier (its guest sees build/ read-only: the parse cache must exist).
test-hil: $(A2L)
