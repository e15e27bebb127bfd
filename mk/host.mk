# Host Python package and CLI `wetclutch`.
#   make test-py   pytest of host/ (fake ECU on python-can's virtual bus and a socketcand bridge;
#                  no real CAN needed). host/tests/studies runs in test-studies.
.PHONY: test-py
test-py: venv
	cd $(ROOT)/host && PYTHONPATH=$(ROOT)/host/src MPLBACKEND=Agg $(PY) -m pytest -q -p no:cacheprovider --ignore=tests/studies tests
TEST_TARGETS += test-py
