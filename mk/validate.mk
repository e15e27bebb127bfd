# Parameter studies and the validation report.
#   make pylib         build/lib/libwetclutch_py.so: lib/*.c as a shared library for ctypes (float, like
#                      the firmware and the ECU), plus the layout probe validation/clib_shim.c;
#                      and build/lib/libwetclutch_py_double.so, the same in double
#   make validate      regenerate docs/validation.md and docs/figures/ (runs the offline ECU, the C
#                      library and the SciPy reference)
#   make test-studies  pytest of host/src/wetclutch/studies (host/tests/studies)

PYLIB      := $(BUILD)/lib/libwetclutch_py.so
PYLIB_DBL  := $(BUILD)/lib/libwetclutch_py_double.so
PYLIB_SRCS  = $(sort $(wildcard $(ROOT)/lib/*.c)) $(ROOT)/validation/clib_shim.c
PYLIB_HDRS  = $(wildcard $(ROOT)/include/*.h)
STUDY_ENV   = PYTHONPATH=$(ROOT)/host/src$${PYTHONPATH:+:$$PYTHONPATH} MPLBACKEND=Agg \
              WETCLUTCH_ECU=$(BUILD)/ecu/wetclutch-ecu WETCLUTCH_PYLIB=$(PYLIB) \
              WETCLUTCH_PYLIB_DOUBLE=$(PYLIB_DBL)

.PHONY: pylib validate test-studies

pylib: $(PYLIB) $(PYLIB_DBL)

$(PYLIB): $(PYLIB_SRCS) $(PYLIB_HDRS) $(ROOT)/mk/validate.mk
	@mkdir -p $(dir $@)
	$(CC) $(STRICT_CFLAGS) -O2 -fPIC -shared -I$(ROOT)/include -o $@ $(PYLIB_SRCS) -lm

# the same sources in double (-DWC_REAL_DOUBLE): the report separates float rounding from the model
$(PYLIB_DBL): $(PYLIB_SRCS) $(PYLIB_HDRS) $(ROOT)/mk/validate.mk
	@mkdir -p $(dir $@)
	$(CC) $(STRICT_CFLAGS) -O2 -fPIC -shared -DWC_REAL_DOUBLE -I$(ROOT)/include -o $@ $(PYLIB_SRCS) -lm

ALL_TARGETS += $(PYLIB) $(PYLIB_DBL)

validate: venv ecu pylib
	$(STUDY_ENV) $(PY) $(ROOT)/validation/run_validation.py --out-dir $(ROOT)/docs

test-studies: venv ecu pylib
	$(STUDY_ENV) $(PY) -m pytest -q -p no:cacheprovider $(ROOT)/host/tests/studies

TEST_TARGETS += test-studies
