# Soak run (not part of `make test`): the ECU on the socketcand endpoint under mixed legal,
# illegal, flooding and connect/leave traffic (tests/socketcand/soak.py) for SOAK_S seconds;
# reports Status period percentiles, overruns, step work, RSS and fds (build/soak/report.txt).
#   make soak [SOAK_S=300] [SOAK_FLOODERS=4]
.PHONY: soak
SOAK_S        ?= 300
SOAK_FLOODERS ?= 4

soak: ecu venv
	@mkdir -p $(BUILD)/soak
	$(PY) $(ROOT)/tests/socketcand/soak.py --ecu $(ECU_BIN) --seconds $(SOAK_S) --flooders $(SOAK_FLOODERS) \
	  --out $(BUILD)/soak/report.txt
