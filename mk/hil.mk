# HIL tier: the real wetclutch-ecu and host CLI against a real SocketCAN vcan0, in a QEMU/TCG
# guest booting Debian's stock kernel (tests/hil/vm/run.sh), or natively where the host kernel
# has SocketCAN. HIL_MODE=auto|native|vm, HIL_ARGS="-k flood" passes pytest arguments.
.PHONY: test-hil
TEST_TARGETS += test-hil

test-hil: ecu venv
	bash tests/hil/tier.sh $(HIL_ARGS)
