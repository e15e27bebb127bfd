# wetclutch: root build. Each part keeps its rules in mk/<part>.mk and appends its
# test target to TEST_TARGETS; `make test` runs every tier in order.
.DEFAULT_GOAL := all
SHELL := /bin/bash

ROOT   := $(abspath .)
BUILD  ?= $(ROOT)/build
VENV   ?= $(ROOT)/.venv
PY     := $(VENV)/bin/python
DBC    := $(ROOT)/dbc/wetclutch.dbc

CC     ?= gcc
STRICT_CFLAGS := -std=c99 -Wall -Wextra -Werror -pedantic -Wconversion -Wsign-conversion \
                 -Wdouble-promotion -Wshadow -Wstrict-prototypes -Wcast-qual -Wfloat-equal -Wundef

ALL_TARGETS  :=
TEST_TARGETS :=

.PHONY: all deps venv test clean
# deps: system packages (apt, only what is missing) and the pinned virtualenv.
deps:
	bash tools/deps.sh

venv: $(VENV)/.stamp
$(VENV)/.stamp: requirements.txt $(wildcard host/pyproject.toml)
	bash tools/deps.sh --python-only
	touch $@

include $(sort $(wildcard mk/*.mk))

all: $(ALL_TARGETS)

test: deps
	@set -e; for t in $(TEST_TARGETS); do echo "=== make $$t ==="; $(MAKE) --no-print-directory $$t; done
	@echo "=== all test tiers passed: $(TEST_TARGETS) ==="

clean:
	rm -rf $(BUILD)
