# `make demo`: one engagement against the virtual ECU (vcan0 where SocketCAN works, the
# socketcand endpoint otherwise). tools/demo.sh installs what it needs and builds first.
.PHONY: demo
demo:
	bash $(ROOT)/tools/demo.sh
