# Python lint tier: ruff (style, import order, likely bugs) over the host package
# and its tests, and mypy, strict on the package (it ships py.typed), as python-can and cantools
# run them. Settings in host/pyproject.toml. Part of `make test`.
.PHONY: lint-py
lint-py: venv
	cd $(ROOT)/host && $(VENV)/bin/ruff check src tests && $(VENV)/bin/mypy
TEST_TARGETS += lint-py
