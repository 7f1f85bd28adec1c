# Two commands for a newcomer: `make demo` and `make test`. Each sets itself up on a fresh
# machine: a virtual environment, the package with its test extras, and graphviz's `dot`.

VENV   ?= .venv
PYTHON ?= python3
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.mcaframe-installed

.PHONY: demo test lint bench-deps system-deps clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test]'
	touch $@

system-deps:
	@if command -v dot >/dev/null 2>&1; then :; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
		echo "installing graphviz (dot) with apt-get"; \
		apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq graphviz >/dev/null; \
	else echo "note: 'dot' not found; structure graphs will be written as .dot (install graphviz)"; fi

demo: $(STAMP) system-deps
	$(VENV)/bin/mcaframe demo --out out

lint: $(STAMP)
	$(PY) -m ruff check .
	$(PY) -m mypy

test: lint system-deps
	$(PY) -m pytest

bench-deps: $(STAMP)
	$(PY) -m pip install -q -e '.[test,bench]'

clean:
	rm -rf $(VENV) out .pytest_cache .ruff_cache .hypothesis
